#pragma once

// Replacing a tool's output without ever losing what a user owns (docs/architecture.md,
// "Outputs"). Every tool writes its folder or file through these:
//  - before the work starts, CheckOutput() refuses a target that is not an output of the tool's
//    kind (judged by a marker of ours inside it, never by one file name) or cannot be written;
//  - the new output is written beside the target, flushed to disk, then swapped in with one
//    renameat2(RENAME_EXCHANGE) (or renamed in with RENAME_NOREPLACE when there is none), so at
//    every instant the target is the complete old or the complete new output; the old one is
//    removed only after the swap, and on any error the target is left as it was;
//  - temporaries carry the writer's pid; those of a process that no longer runs are removed by
//    the next writer of the same target.

#include <functional>
#include <string>
#include <vector>

#include "mocap/core/status.h"

namespace mocap {

// What a tool writes and how it recognises one of its own outputs.
struct OutputKind {
  std::string description;  // "result folder", "rig file": for messages
  bool folder = true;       // a folder (true) or a single file
  // Whether an existing `path` is an output of this kind that may be replaced: Ok, or an error
  // saying why not ("holds thesis.tex, which mocap-track did not write"). Required.
  std::function<Status(const std::string& path)> is_ours;
};

// Before the work: `path` is absent or accepted by kind.is_ours; it is not a symbolic link; its
// parent folder exists (or can be created) and is writable. Also removes stale temporaries of
// `path` left by writers that died. Errors name the path and the problem, and say what to do.
Status CheckOutput(const std::string& path, const OutputKind& kind);

// A folder output written over the course of a run: Begin() checks the target (CheckOutput) and
// makes the temporary folder beside it, the caller writes into folder() as it goes (e.g. one
// overlay picture per frame, joints.csv row by row), Commit() swaps it into place. Destroyed
// without Commit() (an error, an exception), the temporary is removed and the target untouched.
class StagedFolder {
 public:
  StagedFolder() = default;
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder();

  Status Begin(const std::string& path, const OutputKind& kind);
  const std::string& folder() const { return temporary_; }
  // Flushes the folder to disk, checks the target again and swaps the folder in.
  Status Commit();
  // Removes the temporary (also what the destructor does before Commit).
  void Abandon();

 private:
  std::string target_;
  std::string temporary_;
  OutputKind kind_;
};

// Writes a new folder with `write(temporary_folder)` beside `path` and swaps it into place
// (checking `path` again just before). The temporary is removed on any error.
Status ReplaceFolderAtomically(const std::string& path, const OutputKind& kind,
                               const std::function<Status(const std::string& folder)>& write);

// The same for one file with these contents.
Status ReplaceFileAtomically(const std::string& path, const OutputKind& kind,
                             const std::string& contents);

// Removes the temporaries of `path` whose writer process no longer runs (ours by their name
// pattern, the pid in it, and for folders the marker file inside). Returns how many it removed.
int RemoveStaleTemporaries(const std::string& path);

// A file kind recognised by how it starts: an existing file is ours when its first bytes are
// `marker` (e.g. "# libmocap camera rig, written by mocap-calibrate").
OutputKind FileKindByPrefix(const std::string& description, const std::string& marker);

// `path` without trailing slashes ("R/" -> "R"; "/" stays "/").
std::string WithoutTrailingSlashes(const std::string& path);

// The folder kinds' common check: every entry of the folder at `path` is one of `own_names`
// (exact names, or prefixes ending in '*': "color_*"), and `marker_check` accepts it. An empty
// folder is accepted. `tool` names the writer in messages.
Status CheckOwnedFolder(const std::string& path, const std::string& tool,
                        const std::vector<std::string>& own_names,
                        const std::function<Status(const std::string& path)>& marker_check);

}  // namespace mocap
