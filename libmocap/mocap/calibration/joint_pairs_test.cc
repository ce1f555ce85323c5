#include "mocap/calibration/joint_pairs.h"

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(PairJointTracks, MatchesFramesByNumberAndJointsByName) {
  JointTrack a, b;
  a.joint_names = {"head", "neck", "torso", "left_hip"};
  b.joint_names = {"left_hip", "torso", "head", "neck", "right_hip"};
  for (int f = 0; f < 5; ++f) {
    std::vector<Eigen::Vector3d> pa, pb;
    for (int j = 0; j < 4; ++j) pa.push_back(Eigen::Vector3d(f, j, 0));
    a.AddFrame(f, f / 30.0, pa);
    if (f == 2) continue;  // the target camera missed frame 2
    for (const std::string& name : b.joint_names) {
      const int j = a.JointIndex(name);
      pb.push_back(j < 0 ? Eigen::Vector3d(-1, -1, -1) : Eigen::Vector3d(f, j, 1));
    }
    b.AddFrame(f, f / 30.0, pb);
  }
  std::vector<std::vector<Eigen::Vector3d>> sa, sb;
  std::vector<std::string> names;
  ASSERT_TRUE(PairJointTracks(a, b, &sa, &sb, &names).ok());
  ASSERT_EQ(sa.size(), 4u);
  ASSERT_EQ(sb.size(), 4u);
  EXPECT_EQ(names, a.joint_names);
  for (size_t f = 0; f < sa.size(); ++f) {
    for (size_t j = 0; j < names.size(); ++j) {
      EXPECT_TRUE(sa[f][j].head<2>() == sb[f][j].head<2>()) << f << " " << j;
      EXPECT_EQ(sb[f][j].z(), 1.0);
    }
  }
  EXPECT_EQ(sa[2][0].x(), 3.0);  // frame 2 was skipped

  JointTrack few;
  few.joint_names = {"head", "neck", "right_hip"};
  few.AddFrame(0, 0.0, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  const Status status = PairJointTracks(a, few, &sa, &sb);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("in common"), std::string::npos);
  JointTrack later = b;
  for (int& f : later.frames) f += 100;
  EXPECT_FALSE(PairJointTracks(a, later, &sa, &sb).ok());
}

}  // namespace
}  // namespace mocap
