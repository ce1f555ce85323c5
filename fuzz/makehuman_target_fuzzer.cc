// MakeHuman morph targets (body/makehuman_import.h): ReadMakeHumanTarget on the bytes as a
// `.target` file, as `mocap-body import-makehuman --target FILE` reads it, against a base mesh of
// the MakeHuman 1.x size (19 158 vertices).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "fuzz_util.h"
#include "mocap/body/makehuman_import.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string path = fuzz::WriteScratchFile("morph.target", fuzz::Bytes(data, size));
  std::vector<std::pair<int, Eigen::Vector3d>> offsets;
  const Status status = ReadMakeHumanTarget(path, 19158, &offsets);
  fuzz::CheckMessage(status, "morph.target");
  return 0;
}
