#include "mocap/io/atomic_output.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>  // renameat2
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <glog/logging.h>

#include "mocap/io/file_util.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

// Inside every temporary folder: what makes it ours when its writer is gone.
constexpr const char* kTemporaryMarker = ".mocap-temporary";

std::string Reason() { return std::strerror(errno); }

// A file name as a message may show it: control and non-ASCII bytes as '?', at most 60 chars.
std::string PrintableName(const std::string& name) {
  std::string out;
  for (char c : name.substr(0, 60)) out += (c >= 32 && c < 127) ? c : '?';
  return name.size() > 60 ? out + "..." : out;
}

fs::path ParentOf(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

// The nearest folder at or above `path` that exists.
fs::path ExistingAncestor(fs::path path) {
  std::error_code error;
  while (!path.empty() && !fs::exists(path, error)) {
    const fs::path parent = path.parent_path();
    if (parent == path) break;
    path = parent;
  }
  return path.empty() ? fs::path(".") : path;
}

// ".NAME.mocap-tmp.PID.N" -> PID when `entry` is a temporary of NAME, else -1.
long TemporaryPid(const std::string& entry, const std::string& name) {
  const std::string prefix = "." + name + TemporarySuffixMarker();
  if (entry.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string rest = entry.substr(prefix.size());
  const size_t dot = rest.find('.');
  if (dot == 0 || dot == std::string::npos || dot > 9) return -1;
  const std::string pid = rest.substr(0, dot);
  if (pid.find_first_not_of("0123456789") != std::string::npos) return -1;
  if (rest.find_first_not_of("0123456789", dot + 1) != std::string::npos) return -1;
  return std::stol(pid);
}

bool ProcessRuns(long pid) { return pid == getpid() || kill(pid, 0) == 0 || errno != ESRCH; }

// Flushes everything under `folder` (one syncfs for the whole file system) and the folder itself.
Status SyncFolder(const fs::path& folder) {
  const int fd = open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Status::IoError(folder.string() + ": cannot open (" + Reason() + ")");
  const bool synced = syncfs(fd) == 0;
  const std::string reason = synced ? "" : Reason();
  close(fd);
  if (!synced) return Status::IoError(folder.string() + ": cannot flush (" + reason + ")");
  return Status::Ok();
}

void SyncParent(const fs::path& path) {
  const int fd = open(ParentOf(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  fsync(fd);  // best effort: the rename is atomic either way, this makes it durable
  close(fd);
}

// Puts `temporary` in place of `target`: a rename when the target is absent, else an exchange
// (then `temporary` holds the old output and is removed). Falls back to move-aside-and-rename
// where the file system has no RENAME_EXCHANGE, putting the old output back on failure.
Status SwapIntoPlace(const fs::path& temporary, const fs::path& target, bool exists) {
  std::error_code error;
  if (!exists) {
    if (renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, target.c_str(), RENAME_NOREPLACE) == 0 ||
        ((errno == EINVAL || errno == ENOSYS) && rename(temporary.c_str(), target.c_str()) == 0)) {
      SyncParent(target);
      return Status::Ok();
    }
    return Status::IoError(target.string() + ": cannot move the new output into place (" +
                           Reason() + ")");
  }
  if (renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
    SyncParent(target);
    fs::remove_all(temporary, error);
    return Status::Ok();
  }
  if (errno != EINVAL && errno != ENOSYS) {
    return Status::IoError(target.string() + ": cannot replace (" + Reason() + ")");
  }
  const fs::path old = TemporarySibling(target.string());
  fs::rename(target, old, error);
  if (error) return Status::IoError(target.string() + ": cannot replace (" + error.message() + ")");
  fs::rename(temporary, target, error);
  if (error) {
    std::error_code ignored;
    fs::rename(old, target, ignored);  // put the old output back
    return Status::IoError(target.string() + ": cannot replace (" + error.message() + ")");
  }
  SyncParent(target);
  fs::remove_all(old, error);
  return Status::Ok();
}

// The checks of CheckOutput that must hold again just before the swap.
Status CheckTarget(const fs::path& target, const OutputKind& kind, bool* exists) {
  std::error_code error;
  const fs::file_status status = fs::symlink_status(target, error);
  *exists = fs::exists(status);
  if (!*exists) return Status::Ok();
  const std::string name = target.string();
  if (fs::is_symlink(status)) {
    return Status::Error(name + ": is a symbolic link; refusing to replace it (give the " +
                         kind.description + " a path of its own)");
  }
  if (kind.folder && !fs::is_directory(status)) {
    return Status::Error(name + ": exists and is not a folder; refusing to replace it");
  }
  if (!kind.folder && fs::is_directory(status)) {
    return Status::Error(name + ": is a folder; expected a " + kind.description + " file");
  }
  return kind.is_ours(name);
}

}  // namespace

std::string WithoutTrailingSlashes(const std::string& path) {
  std::string out = path;
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

int RemoveStaleTemporaries(const std::string& path) {
  const fs::path target(WithoutTrailingSlashes(path));
  const std::string name = target.filename().string();
  if (name.empty()) return 0;
  std::error_code error;
  int removed = 0;
  for (fs::directory_iterator it(ParentOf(target), error), end; !error && it != end;
       it.increment(error)) {
    const std::string entry = it->path().filename().string();
    const long pid = TemporaryPid(entry, name);
    if (pid <= 0 || ProcessRuns(pid)) continue;
    std::error_code ignored;
    const fs::file_status status = it->symlink_status(ignored);
    if (fs::is_directory(status)) {
      if (!fs::exists(it->path() / kTemporaryMarker, ignored)) continue;
      removed += fs::remove_all(it->path(), ignored) > 0;
    } else if (fs::is_regular_file(status)) {
      removed += fs::remove(it->path(), ignored);
    }
  }
  return removed;
}

Status CheckOutput(const std::string& path, const OutputKind& kind) {
  if (path.empty()) return Status::Error("no " + kind.description + " path given");
  const fs::path target(WithoutTrailingSlashes(path));
  bool exists = false;
  MOCAP_RETURN_IF_ERROR(CheckTarget(target, kind, &exists));
  const fs::path ancestor = ExistingAncestor(ParentOf(target));
  std::error_code error;
  if (!fs::is_directory(ancestor, error)) {
    return Status::Error(path + ": cannot be created: " + ancestor.string() + " is not a folder");
  }
  if (access(ancestor.c_str(), W_OK | X_OK) != 0) {
    return Status::IoError(path + ": cannot be written: " + ancestor.string() + " (" + Reason() +
                           ")");
  }
  RemoveStaleTemporaries(target.string());
  return Status::Ok();
}

StagedFolder::~StagedFolder() { Abandon(); }

void StagedFolder::Abandon() {
  if (temporary_.empty()) return;
  std::error_code ignored;
  fs::remove_all(temporary_, ignored);
  temporary_.clear();
}

Status StagedFolder::Begin(const std::string& path, const OutputKind& kind) {
  Abandon();
  if (!kind.folder) return Status::Error(path + ": a staged output must be a folder kind");
  MOCAP_RETURN_IF_ERROR(CheckOutput(path, kind));
  const fs::path target(WithoutTrailingSlashes(path));
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(ParentOf(target).string()));
  const fs::path temporary = TemporarySibling(target.string());
  std::error_code error;
  if (!fs::create_directory(temporary, error)) {
    return Status::IoError(target.string() + ": cannot create a temporary folder beside it (" +
                           (error ? error.message() : std::string("it exists")) + ")");
  }
  temporary_ = temporary.string();
  target_ = target.string();
  kind_ = kind;
  // The marker says "a temporary of ours" to RemoveStaleTemporaries should this process die.
  const Status marked = WriteFileAtomically((temporary / kTemporaryMarker).string(),
                                            std::to_string(static_cast<long>(getpid())) + "\n");
  if (!marked.ok()) Abandon();
  return marked;
}

Status StagedFolder::Commit() {
  CHECK(!temporary_.empty()) << "StagedFolder::Commit without Begin";
  const fs::path temporary(temporary_);
  std::error_code ignored;
  fs::remove(temporary / kTemporaryMarker, ignored);
  auto swap = [&]() -> Status {
    MOCAP_RETURN_IF_ERROR(SyncFolder(temporary));
    bool exists = false;
    MOCAP_RETURN_IF_ERROR(CheckTarget(target_, kind_, &exists));
    return SwapIntoPlace(temporary, target_, exists);
  };
  const Status status = swap();
  if (status.ok()) {
    temporary_.clear();  // swapped in: nothing left to remove
  } else {
    Abandon();
  }
  return status;
}

Status ReplaceFolderAtomically(const std::string& path, const OutputKind& kind,
                               const std::function<Status(const std::string& folder)>& write) {
  StagedFolder staged;
  MOCAP_RETURN_IF_ERROR(staged.Begin(path, kind));
  MOCAP_RETURN_IF_ERROR(write(staged.folder()));
  return staged.Commit();
}

Status ReplaceFileAtomically(const std::string& path, const OutputKind& kind,
                             const std::string& contents) {
  if (kind.folder) return Status::Error(path + ": ReplaceFileAtomically needs a file kind");
  MOCAP_RETURN_IF_ERROR(CheckOutput(path, kind));
  const fs::path target(path);
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(ParentOf(target).string()));
  bool exists = false;
  MOCAP_RETURN_IF_ERROR(CheckTarget(target, kind, &exists));
  return WriteFileAtomically(path, contents, /*durable=*/true);
}

OutputKind FileKindByPrefix(const std::string& description, const std::string& marker) {
  OutputKind kind;
  kind.description = description;
  kind.folder = false;
  kind.is_ours = [description, marker](const std::string& path) {
    std::string head(marker.size(), '\0');
    std::FILE* file = std::fopen(path.c_str(), "rb");
    const bool ours = file != nullptr &&
                      std::fread(head.data(), 1, head.size(), file) == head.size() &&
                      head == marker;
    if (file != nullptr) std::fclose(file);
    if (ours) return Status::Ok();
    return Status::Error(path + ": exists and is not a " + description +
                         " of ours; refusing to overwrite it (choose another name)");
  };
  return kind;
}

Status CheckOwnedFolder(const std::string& path, const std::string& tool,
                        const std::vector<std::string>& own_names,
                        const std::function<Status(const std::string& path)>& marker_check) {
  std::error_code error;
  bool empty = true;
  for (fs::directory_iterator it(path, error), end; !error && it != end; it.increment(error)) {
    empty = false;
    const std::string name = it->path().filename().string();
    bool own = false;
    for (const std::string& pattern : own_names) {
      own = own || (pattern.back() == '*'
                        ? name.compare(0, pattern.size() - 1, pattern, 0, pattern.size() - 1) == 0
                        : name == pattern);
    }
    if (!own) {
      return Status::Error(path + ": holds '" + PrintableName(name) + "', which " + tool +
                           " did not write; refusing to replace the folder (move that away or "
                           "choose another output)");
    }
  }
  if (error) return Status::IoError(path + ": cannot list (" + error.message() + ")");
  if (empty) return Status::Ok();
  return marker_check(path);
}

}  // namespace mocap
