// Test helper for io/bvh_threejs_test: writes BVH files with our writer into a folder, each with a
// NAME.json holding what an independent importer must find in it (joint count including end
// sites, frame count, frame time, and our forward-kinematics joint positions on a few frames).
// Usage: bvh_threejs_writer [INPUT.bvh ...] OUT_DIR (inputs are read and written again; the
// folder comes last because bvh_threejs_test.sh appends it).

#include <cstdio>
#include <random>
#include <string>

#include <glog/logging.h>

#include "mocap/io/bvh.h"
#include "mocap/io/file_util.h"
#include "mocap/testing/bvh_threejs_expectation.h"

namespace mocap {
namespace {

// Mixed channel orders, 6 channels on a non-root joint and several end sites.
void MakeSample(BvhSkeleton* skeleton, BvhMotion* motion) {
  using C = BvhChannel;
  auto add = [&](const std::string& name, int parent, Eigen::Vector3d offset,
                 std::vector<C> channels) {
    BvhJoint joint;
    joint.name = name;
    joint.parent = parent;
    joint.offset = offset;
    joint.end_site = channels.empty() && parent >= 0;
    joint.channels = std::move(channels);
    skeleton->joints.push_back(joint);
  };
  add("Hips", -1, {0, 0, 0},
      {C::kXposition, C::kYposition, C::kZposition, C::kZrotation, C::kXrotation, C::kYrotation});
  add("Spine", 0, {0, 10, 0}, {C::kYrotation, C::kXrotation, C::kZrotation});
  add("Head", 1, {0, 20, 1},
      {C::kXrotation, C::kYrotation, C::kZrotation, C::kXposition, C::kYposition, C::kZposition});
  add("Head_end", 2, {0, 8, 0}, {});
  add("LeftArm", 1, {15, 18, 0}, {C::kXrotation, C::kZrotation, C::kYrotation});
  add("LeftArm_end", 4, {25, 0, 0}, {});
  add("LeftLeg", 0, {9, -2, 0}, {C::kZrotation, C::kYrotation, C::kXrotation});
  add("LeftLeg_end", 6, {0, -45, 0}, {});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-170, 170);
  motion->frame_time = 1.0 / 30.0;
  motion->frames.resize(24, skeleton->num_channels());
  for (int f = 0; f < motion->frames.rows(); ++f) {
    for (int c = 0; c < motion->frames.cols(); ++c) motion->frames(f, c) = angle(rng);
  }
}

Status WriteCase(const std::string& dir, const std::string& name, const BvhSkeleton& skeleton,
                 const BvhMotion& motion) {
  MOCAP_RETURN_IF_ERROR(WriteBvh(JoinPath(dir, name + ".bvh"), skeleton, motion));
  return WriteFileAtomically(JoinPath(dir, name + ".json"),
                             BvhThreejsExpectation(skeleton, motion));
}

int Run(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s [INPUT.bvh ...] OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[argc - 1];
  Status status = EnsureDirectory(dir);
  BvhSkeleton skeleton;
  BvhMotion motion;
  MakeSample(&skeleton, &motion);
  if (status.ok()) status = WriteCase(dir, "sample", skeleton, motion);
  for (int k = 1; k + 1 < argc && status.ok(); ++k) {
    status = ReadBvh(argv[k], &skeleton, &motion);
    if (status.ok()) status = WriteCase(dir, "input" + std::to_string(k), skeleton, motion);
  }
  if (!status.ok()) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  return mocap::Run(argc, argv);
}
