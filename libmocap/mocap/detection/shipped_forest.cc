#include "mocap/detection/shipped_forest.h"

#include <cstdlib>
#include <filesystem>

namespace mocap {

std::string FindShippedForest() {
  namespace fs = std::filesystem;
  std::error_code error;
  if (const char* path = std::getenv("MOCAP_DETECTOR"); path != nullptr && *path != '\0') {
    return path;
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path beside =
        exe.parent_path().parent_path() / "share" / "mocap" / kShippedForestFileName;
    if (fs::is_regular_file(beside, error)) return beside.string();
  }
  for (const char* dir : {MOCAP_INSTALL_DATA_DIR, MOCAP_SOURCE_DATA_DIR "/detector"}) {
    const fs::path candidate = fs::path(dir) / kShippedForestFileName;
    if (fs::is_regular_file(candidate, error)) return candidate.string();
  }
  return "";
}

}  // namespace mocap
