// BVH (io/bvh.h): ParseBvh on the bytes; a file that parses is also run through forward
// kinematics, written and read back, and, when a built-in retarget map fits its joint names,
// retargeted onto our skeleton (its first frames: what mocap-synth --frames does with it).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_util.h"
#include "mocap/body/retarget.h"
#include "mocap/body/skeleton.h"
#include "mocap/io/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string text(fuzz::Bytes(data, size));
  BvhSkeleton skeleton;
  BvhMotion motion;
  const Status status = ParseBvh(text, "in.bvh", &skeleton, &motion);
  fuzz::CheckMessage(status, "in.bvh");
  if (!status.ok()) return 0;
  if (motion.frames.cols() != skeleton.num_channels()) std::abort();
  BvhRestPositions(skeleton);
  if (motion.num_frames() > 0) BvhGlobalPositions(skeleton, motion.frames.row(0).transpose());
  if (skeleton.Validate().ok()) {
    // What we write must read back.
    BvhSkeleton again;
    BvhMotion again_motion;
    const Status reread = ParseBvh(FormatBvh(skeleton, motion), "out.bvh", &again, &again_motion);
    if (!reread.ok()) {
      std::fprintf(stderr, "fuzz: written BVH does not read back: %s\n", reread.message().c_str());
      std::abort();
    }
  }
  RetargetMap map;
  if (DetectRetargetMap(skeleton, &map).ok()) {
    static const Skeleton target;
    RetargetOptions options;
    options.max_frames = 3;
    options.max_iterations = 2;
    Motion result;
    fuzz::CheckMessage(
        RetargetBvh(skeleton, motion, map, target, options, &result).WithContext("in.bvh"),
        "in.bvh");
  }
  return 0;
}
