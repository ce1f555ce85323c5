// Test helper for body/motion_bvh_threejs_test: writes every built-in motion as a BVH of our
// skeleton (WriteMotionBvh, in metres and in centimetres) with NAME.json beside it holding what
// three.js's BVHLoader must find (io/bvh_threejs_check.mjs).
// Usage: motion_bvh_threejs_writer OUT_DIR

#include <cstdio>
#include <string>

#include <glog/logging.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/motion.h"
#include "mocap/io/file_util.h"
#include "mocap/testing/bvh_threejs_expectation.h"

namespace mocap {
namespace {

Status WriteAll(const std::string& dir) {
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(dir));
  const Skeleton skeleton;
  for (const std::string& name : BuiltinMotionNames()) {
    Motion motion;
    MOCAP_RETURN_IF_ERROR(MakeBuiltinMotion(name, skeleton, &motion));
    for (double units : {1.0, 100.0}) {
      MotionBvhOptions options;
      options.units_per_metre = units;
      const std::string base = JoinPath(dir, name + (units == 1.0 ? "_m" : "_cm"));
      MOCAP_RETURN_IF_ERROR(WriteMotionBvh(base + ".bvh", skeleton, motion, options));
      // The expectation comes from reading our file back, so it checks the file as written.
      BvhSkeleton bvh;
      BvhMotion bvh_motion;
      MOCAP_RETURN_IF_ERROR(ReadBvh(base + ".bvh", &bvh, &bvh_motion));
      MOCAP_RETURN_IF_ERROR(
          WriteFileAtomically(base + ".json", BvhThreejsExpectation(bvh, bvh_motion)));
    }
  }
  return Status::Ok();
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const mocap::Status status = mocap::WriteAll(argv[1]);
  if (!status.ok()) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 1;
  }
  return 0;
}
