// rig.yaml (io/rig_io.h): ParseRigYaml on the bytes, with and without the options that relax it;
// a rig that reads is written and read back.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_util.h"
#include "mocap/io/rig_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string text(fuzz::Bytes(data, size));
  for (const bool relaxed : {false, true}) {
    RigReadOptions options;
    options.require_extrinsics = !relaxed;
    options.default_intrinsics = relaxed;
    CameraRig rig;
    const Status status = ParseRigYaml("rig.yaml", text, &rig, options);
    fuzz::CheckMessage(status, "rig.yaml");
    if (!status.ok()) continue;
    CameraRig again;
    const Status reread = ParseRigYaml("out.yaml", RigToYaml(rig), &again, options);
    if (!reread.ok()) {
      std::fprintf(stderr, "fuzz: written rig does not read back: %s\n", reread.message().c_str());
      std::abort();
    }
  }
  return 0;
}
