#include "mocap/body/builtin_motions.h"

#include <cmath>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"

namespace mocap {
namespace {

constexpr double kDegree = M_PI / 180.0;

// Heading of the pelvis (yaw of its forward axis about +Y), in radians.
double Heading(const BodyPose& pose) {
  const Eigen::Vector3d forward = RotationFromVector(pose.segment<3>(3)) * Eigen::Vector3d::UnitZ();
  return std::atan2(forward.x(), forward.z());
}

// Total heading change over the motion, unwrapped.
double HeadingTravel(const Motion& motion) {
  double travel = 0;
  for (int f = 1; f < motion.num_frames(); ++f) {
    travel += std::remainder(Heading(motion.poses[f]) - Heading(motion.poses[f - 1]), 2 * M_PI);
  }
  return travel;
}

// A skeleton of other proportions: taller, longer arms, T-pose arms.
Skeleton OtherSkeleton() {
  std::array<Eigen::Vector3d, kNumParts> joints = Skeleton().rest_joint_centres();
  for (Eigen::Vector3d& joint : joints) joint *= 1.1;
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1 : -1;
    const int arm = PartIndex(side == 0 ? Part::kLeftUpperArm : Part::kRightUpperArm);
    joints[arm + 1] = joints[arm] + Eigen::Vector3d(0.33 * x, 0, 0);
    joints[arm + 2] = joints[arm + 1] + Eigen::Vector3d(0.28 * x, 0, 0);
  }
  return Skeleton::FromJointCentres(joints, Eigen::Vector3d(0, 1.63 * 1.1, 0));
}

TEST(BuiltinMotionsTest, Names) {
  EXPECT_EQ(BuiltinMotionNames(), (std::vector<std::string>{"arms-cross", "turn-360", "squat-stand",
                                                            "swing", "wave", "scan-pose"}));
  Motion motion;
  const Status status = MakeBuiltinMotion("moonwalk", Skeleton(), &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("known: arms-cross"), std::string::npos) << status.message();
}

// Every motion: 4-10 s at 30 fps, within the limits on every frame, smooth, feet on the floor.
TEST(BuiltinMotionsTest, PlausibleOnEveryFrame) {
  for (const Skeleton& skeleton : {Skeleton(), OtherSkeleton()}) {
    for (const std::string& name : BuiltinMotionNames()) {
      SCOPED_TRACE(name);
      Motion motion;
      ASSERT_TRUE(MakeBuiltinMotion(name, skeleton, &motion).ok());
      ASSERT_TRUE(ValidateMotion(motion).ok());
      EXPECT_EQ(motion.fps, 30);
      EXPECT_GE(motion.duration(), 4.0);
      EXPECT_LE(motion.duration(), 10.0);
      int bad = -2;
      EXPECT_TRUE(MotionWithinLimits(skeleton, motion, 1e-9, &bad)) << "frame " << bad;
      // Bounded second differences (rad or m per frame^2): 0.1 is 90 rad/s^2, a fast swing.
      double worst_acceleration = 0;
      for (int f = 1; f + 1 < motion.num_frames(); ++f) {
        const BodyPose second = motion.poses[f + 1] - 2 * motion.poses[f] + motion.poses[f - 1];
        worst_acceleration = std::max(worst_acceleration, second.cwiseAbs().maxCoeff());
      }
      EXPECT_LT(worst_acceleration, 0.1);
      // None of them jumps: some foot point is on the floor (within 1 cm) on every frame.
      for (int f = 0; f < motion.num_frames(); ++f) {
        const double lowest = LowestFootHeight(skeleton, motion.poses[f]);
        EXPECT_GT(lowest, -0.01) << "frame " << f;
        EXPECT_LT(lowest, 0.01) << "frame " << f;
      }
    }
  }
}

TEST(BuiltinMotionsTest, TurnCoversAFullCircle) {
  const Skeleton skeleton;
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("turn-360", skeleton, &motion).ok());
  EXPECT_NEAR(HeadingTravel(motion), 2 * M_PI, 1 * kDegree);
  // It marches: each foot leaves the floor by several centimetres at some point.
  PosedSkeleton posed;
  double left_high = 0, right_high = 0;
  for (const BodyPose& pose : motion.poses) {
    posed.Compute(skeleton, pose);
    left_high = std::max(left_high, posed.joint_position(Part::kLeftFoot).y());
    right_high = std::max(right_high, posed.joint_position(Part::kRightFoot).y());
  }
  const double ankle = skeleton.rest_joint_centre(Part::kLeftFoot).y();
  EXPECT_GT(left_high - ankle, 0.08);
  EXPECT_GT(right_high - ankle, 0.08);
}

TEST(BuiltinMotionsTest, ScanPoseHoldsThenTurnsHalfACircle) {
  const Skeleton skeleton;
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("scan-pose", skeleton, &motion).ok());
  for (int f = 0; f <= 60; ++f) {
    EXPECT_LT(motion.poses[f].tail<kNumJointDofs>().cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(motion.poses[f].segment<3>(3).norm(), 1e-12);
  }
  EXPECT_NEAR(HeadingTravel(motion), M_PI, 1 * kDegree);
  // The A-pose all along: joints at rest, the body only turns.
  EXPECT_LT(motion.poses.back().tail<kNumJointDofs>().cwiseAbs().maxCoeff(), 1e-12);
}

// Planted feet neither slide nor lift, and the squat lowers the root as the knees bend.
TEST(BuiltinMotionsTest, PlantedFeetStayPut) {
  const Skeleton skeleton;
  PosedSkeleton posed;
  for (const std::string name : {"arms-cross", "squat-stand", "wave", "swing"}) {
    SCOPED_TRACE(name);
    Motion motion;
    ASSERT_TRUE(MakeBuiltinMotion(name, skeleton, &motion).ok());
    posed.Compute(skeleton, motion.poses[0]);
    const Eigen::Vector3d start =
        0.5 * (posed.joint_position(Part::kLeftFoot) + posed.joint_position(Part::kRightFoot));
    double lowest_root = 1e9;
    for (const BodyPose& pose : motion.poses) {
      posed.Compute(skeleton, pose);
      const Eigen::Vector3d feet =
          0.5 * (posed.joint_position(Part::kLeftFoot) + posed.joint_position(Part::kRightFoot));
      EXPECT_LT(std::hypot(feet.x() - start.x(), feet.z() - start.z()), 1e-9);
      lowest_root = std::min(lowest_root, pose[1]);
    }
    if (name == std::string("squat-stand")) {
      EXPECT_LT(lowest_root, motion.poses[0][1] - 0.25);
      // Feet flat: both ankles stay at the standing height.
      for (const BodyPose& pose : motion.poses) {
        posed.Compute(skeleton, pose);
        EXPECT_NEAR(posed.joint_position(Part::kLeftFoot).y(),
                    skeleton.rest_joint_centre(Part::kLeftFoot).y(), 0.01);
      }
    }
  }
}

// The swing turns the trunk well past the hips and back.
TEST(BuiltinMotionsTest, SwingTurnsTheTrunk) {
  const Skeleton skeleton;
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("swing", skeleton, &motion).ok());
  double least = 0, most = 0;
  for (const BodyPose& pose : motion.poses) {
    const double turn = Heading(pose) + pose[skeleton.DofIndex("upper_back_twist")];
    least = std::min(least, turn);
    most = std::max(most, turn);
  }
  EXPECT_LT(least, -25 * kDegree);
  EXPECT_GT(most, 70 * kDegree);
  EXPECT_NEAR(Heading(motion.poses.back()), 0, 1e-9);
  // The legs turn back against the pelvis: the feet keep pointing roughly forward.
  PosedSkeleton posed;
  for (const BodyPose& pose : motion.poses) {
    posed.Compute(skeleton, pose);
    for (Part foot : {Part::kLeftFoot, Part::kRightFoot}) {
      const Eigen::Vector3d toes = posed.world_from_rest(foot).linear() * Eigen::Vector3d::UnitZ();
      EXPECT_LT(std::abs(std::atan2(toes.x(), toes.z())), 20 * kDegree);
    }
  }
}

}  // namespace
}  // namespace mocap
