#include "mocap/testing/testing.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <random>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace mocap {
namespace testing {

namespace fs = std::filesystem;

std::string SourceDir() {
  const char* dir = std::getenv("MOCAP_SOURCE_DIR");
  return dir ? std::string(dir) : fs::current_path().string();
}

std::string BinaryDir() {
  const char* dir = std::getenv("MOCAP_BINARY_DIR");
  return dir ? std::string(dir) : (fs::current_path() / "build").string();
}

std::string SharedDataDir() {
  if (const char* dir = std::getenv("MOCAP_SHARED_DATA")) {
    return fs::is_directory(dir) ? std::string(dir) : std::string();
  }
  const fs::path path = fs::path(SourceDir()) / ".." / "shared" / "data";
  return fs::is_directory(path) ? fs::canonical(path).string() : std::string();
}

namespace {

// The directories this process made, removed when it exits normally (a test that crashes
// leaves its files for a look). MOCAP_KEEP_TEST_DIRS=1 keeps them all.
struct TempDirs {
  std::mutex mutex;
  std::vector<fs::path> paths;
  pid_t owner = 0;  // a forked child that exits must not remove its parent's directories
};

TempDirs& MadeTempDirs() {
  static TempDirs* dirs = new TempDirs();  // never destroyed: the exit handler still needs it
  return *dirs;
}

void RemoveMadeTempDirs() {
  const char* keep = std::getenv("MOCAP_KEEP_TEST_DIRS");
  if (keep != nullptr && std::string(keep) != "0") return;
  TempDirs& dirs = MadeTempDirs();
  std::lock_guard<std::mutex> lock(dirs.mutex);
  if (dirs.owner != getpid()) return;
  for (const fs::path& path : dirs.paths) {
    std::error_code ignored;  // a test may have removed or locked it; nothing to report at exit
    fs::remove_all(path, ignored);
  }
  dirs.paths.clear();
}

}  // namespace

std::string MakeTempDir(const std::string& prefix) {
  std::random_device device;
  const fs::path path = fs::temp_directory_path() /
                        (prefix + "_" + std::to_string(device()) + std::to_string(device()));
  fs::create_directories(path);
  TempDirs& dirs = MadeTempDirs();
  std::lock_guard<std::mutex> lock(dirs.mutex);
  if (dirs.owner == 0) {
    dirs.owner = getpid();
    std::atexit(RemoveMadeTempDirs);
  }
  dirs.paths.push_back(path);
  return path.string();
}

}  // namespace testing
}  // namespace mocap
