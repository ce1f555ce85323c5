// Replacing outputs (atomic_output.h): a foreign folder or file is never touched, our own output
// is swapped whole, a failed write leaves the old output, stale temporaries of dead writers go.
#include "mocap/io/atomic_output.h"

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::string text;
  EXPECT_TRUE(ReadFile(path, &text).ok()) << path;
  return text;
}

void Write(const std::string& path, const std::string& text) {
  ASSERT_TRUE(WriteFileAtomically(path, text).ok()) << path;
}

// Folders of "notes": only notes.txt and index.txt, marked by index.txt saying "ours".
OutputKind NotesKind() {
  OutputKind kind;
  kind.description = "notes folder";
  kind.is_ours = [](const std::string& path) {
    return CheckOwnedFolder(
        path, "the notes tool", {"notes.txt", "index.txt", "page_*"}, [](const std::string& dir) {
          std::string text;
          if (ReadFile(JoinPath(dir, "index.txt"), &text).ok() && text == "ours") {
            return Status::Ok();
          }
          return Status::Error(dir + ": no marker");
        });
  };
  return kind;
}

Status WriteNotes(const std::string& folder, const std::string& notes) {
  MOCAP_RETURN_IF_ERROR(WriteFileAtomically(JoinPath(folder, "notes.txt"), notes));
  return WriteFileAtomically(JoinPath(folder, "index.txt"), "ours");
}

// Entries of `dir` whose name starts with '.': what a writer left beside its target.
int HiddenEntries(const std::string& dir) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    count += entry.path().filename().string()[0] == '.';
  }
  return count;
}

TEST(AtomicOutputTest, WritesReplacesAndLeavesNothingBeside) {
  const std::string dir = testing::MakeTempDir("atomic_replace");
  const std::string target = JoinPath(dir, "notes");
  auto write = [](const std::string& text) {
    return [text](const std::string& folder) { return WriteNotes(folder, text); };
  };
  ASSERT_TRUE(ReplaceFolderAtomically(target, NotesKind(), write("first")).ok());
  EXPECT_EQ(Read(JoinPath(target, "notes.txt")), "first");
  ASSERT_TRUE(ReplaceFolderAtomically(target + "/", NotesKind(), write("second")).ok());
  EXPECT_EQ(Read(JoinPath(target, "notes.txt")), "second");
  EXPECT_FALSE(fs::exists(JoinPath(target, ".mocap-temporary")));
  EXPECT_EQ(HiddenEntries(dir), 0);
}

TEST(AtomicOutputTest, RefusesWhatItDidNotWrite) {
  const std::string dir = testing::MakeTempDir("atomic_refuse");
  // Ours, but the user added a file: nothing may be lost.
  const std::string target = JoinPath(dir, "notes");
  ASSERT_TRUE(ReplaceFolderAtomically(target, NotesKind(), [](const std::string& folder) {
                return WriteNotes(folder, "mine");
              }).ok());
  Write(JoinPath(target, "thesis.tex"), "x");
  Status status = CheckOutput(target, NotesKind());
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("thesis.tex"), std::string::npos) << status.message();
  status = ReplaceFolderAtomically(
      target, NotesKind(), [](const std::string& folder) { return WriteNotes(folder, "new"); });
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(Read(JoinPath(target, "thesis.tex")), "x");
  EXPECT_EQ(Read(JoinPath(target, "notes.txt")), "mine");
  // Only our file names, but no marker: not ours either.
  const std::string unmarked = JoinPath(dir, "unmarked");
  fs::create_directory(unmarked);
  Write(JoinPath(unmarked, "notes.txt"), "someone else's");
  EXPECT_FALSE(CheckOutput(unmarked, NotesKind()).ok());
  // A file where a folder goes, and a symbolic link to one of ours.
  Write(JoinPath(dir, "plain"), "x");
  EXPECT_FALSE(CheckOutput(JoinPath(dir, "plain"), NotesKind()).ok());
  fs::create_directory_symlink(target, JoinPath(dir, "link"));
  EXPECT_FALSE(CheckOutput(JoinPath(dir, "link"), NotesKind()).ok());
  // Empty folders and absent paths are fine, also under missing parents.
  fs::create_directory(JoinPath(dir, "empty"));
  EXPECT_TRUE(CheckOutput(JoinPath(dir, "empty"), NotesKind()).ok());
  EXPECT_TRUE(CheckOutput(JoinPath(dir, "a/b/c"), NotesKind()).ok());
  EXPECT_FALSE(fs::exists(JoinPath(dir, "a")));  // a check creates nothing
}

TEST(AtomicOutputTest, AFailedWriteLeavesTheOldOutput) {
  const std::string dir = testing::MakeTempDir("atomic_fail");
  const std::string target = JoinPath(dir, "notes");
  ASSERT_TRUE(ReplaceFolderAtomically(target, NotesKind(), [](const std::string& folder) {
                return WriteNotes(folder, "old");
              }).ok());
  const Status status =
      ReplaceFolderAtomically(target, NotesKind(), [](const std::string& folder) -> Status {
        MOCAP_RETURN_IF_ERROR(WriteNotes(folder, "half"));
        return Status::IoError("disk full");
      });
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(Read(JoinPath(target, "notes.txt")), "old");
  EXPECT_EQ(HiddenEntries(dir), 0);
  // A staged folder abandoned (e.g. by an exception) leaves nothing either.
  {
    StagedFolder staged;
    ASSERT_TRUE(staged.Begin(target, NotesKind()).ok());
    ASSERT_TRUE(WriteNotes(staged.folder(), "never").ok());
  }
  EXPECT_EQ(Read(JoinPath(target, "notes.txt")), "old");
  EXPECT_EQ(HiddenEntries(dir), 0);
}

TEST(AtomicOutputTest, RemovesTheTemporariesOfDeadWritersOnly) {
  const std::string dir = testing::MakeTempDir("atomic_stale");
  const std::string target = JoinPath(dir, "notes");
  // A pid that no longer runs: a child that has exited and been reaped.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  waitpid(child, nullptr, 0);
  const std::string dead = JoinPath(dir, ".notes.mocap-tmp." + std::to_string(child) + ".0");
  const std::string alive = JoinPath(dir, ".notes.mocap-tmp." + std::to_string(getpid()) + ".7");
  const std::string unmarked = JoinPath(dir, ".notes.mocap-tmp." + std::to_string(child) + ".1");
  for (const std::string& folder : {dead, alive, unmarked}) fs::create_directory(folder);
  Write(JoinPath(dead, ".mocap-temporary"), "x");
  Write(JoinPath(alive, ".mocap-temporary"), "x");
  const std::string dead_file = JoinPath(dir, ".notes.mocap-tmp." + std::to_string(child) + ".2");
  Write(dead_file, "partial");
  EXPECT_EQ(RemoveStaleTemporaries(target), 2);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_FALSE(fs::exists(dead_file));
  EXPECT_TRUE(fs::exists(alive));     // a writer still at work
  EXPECT_TRUE(fs::exists(unmarked));  // no marker: maybe not ours
}

TEST(AtomicOutputTest, ReplacesOnlyItsOwnFiles) {
  const std::string dir = testing::MakeTempDir("atomic_file");
  OutputKind kind;
  kind.description = "report";
  kind.folder = false;
  kind.is_ours = [](const std::string& path) {
    std::string text;
    if (ReadFile(path, &text).ok() && text.rfind("REPORT", 0) == 0) return Status::Ok();
    return Status::Error(path + ": not a report of ours");
  };
  const std::string path = JoinPath(dir, "r.txt");
  ASSERT_TRUE(ReplaceFileAtomically(path, kind, "REPORT 1").ok());
  ASSERT_TRUE(ReplaceFileAtomically(path, kind, "REPORT 2").ok());
  EXPECT_EQ(Read(path), "REPORT 2");
  Write(JoinPath(dir, "notes.txt"), "my notes");
  EXPECT_FALSE(ReplaceFileAtomically(JoinPath(dir, "notes.txt"), kind, "REPORT").ok());
  EXPECT_EQ(Read(JoinPath(dir, "notes.txt")), "my notes");
  EXPECT_FALSE(ReplaceFileAtomically(dir, kind, "REPORT").ok());  // a folder
}

TEST(AtomicOutputTest, TrailingSlashes) {
  EXPECT_EQ(WithoutTrailingSlashes("R/"), "R");
  EXPECT_EQ(WithoutTrailingSlashes("a/b//"), "a/b");
  EXPECT_EQ(WithoutTrailingSlashes("/"), "/");
  EXPECT_EQ(WithoutTrailingSlashes("R"), "R");
}

}  // namespace
}  // namespace mocap
