// Retarget maps (body/retarget.h): ParseRetargetMapYaml on the bytes; a map that reads is checked
// and held against a BVH skeleton, as mocap-synth does before retargeting.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/body/retarget.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  RetargetMap map;
  const Status status =
      ParseRetargetMapYaml(std::string(fuzz::Bytes(data, size)), "map.yaml", &map);
  fuzz::CheckMessage(status, "map.yaml");
  if (!status.ok()) return 0;
  static_cast<void>(map.Validate());  // must not crash; its messages name no file
  BvhSkeleton skeleton;
  BvhJoint root;
  root.name = "Hips";
  skeleton.joints.push_back(root);
  static_cast<void>(map.CheckSkeleton(skeleton));
  return 0;
}
