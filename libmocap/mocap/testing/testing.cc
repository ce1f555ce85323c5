#include "mocap/testing/testing.h"

#include <cstdlib>
#include <filesystem>
#include <random>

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

std::string MakeTempDir(const std::string& prefix) {
  std::random_device device;
  const fs::path path = fs::temp_directory_path() /
                        (prefix + "_" + std::to_string(device()) + std::to_string(device()));
  fs::create_directories(path);
  return path.string();
}

}  // namespace testing
}  // namespace mocap
