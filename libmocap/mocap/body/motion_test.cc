#include "mocap/body/motion.h"

#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"
#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

BodyPose RandomPose(const Skeleton& skeleton, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0, 1);
  BodyPose pose;
  for (int i = 0; i < kNumBodyDofs; ++i) {
    const Dof& dof = skeleton.dof(i);
    if (dof.type == DofType::kTranslation) {
      pose[i] = 4 * unit(*rng) - 2;
    } else if (dof.type == DofType::kRootRotation) {
      pose[i] = 6 * unit(*rng) - 3;
    } else {
      pose[i] = dof.lower + (dof.upper - dof.lower) * unit(*rng);
    }
  }
  return pose;
}

Motion RandomMotion(const Skeleton& skeleton, int frames, std::mt19937* rng) {
  Motion motion;
  motion.fps = 25;
  for (int f = 0; f < frames; ++f) motion.poses.push_back(RandomPose(skeleton, rng));
  return motion;
}

TEST(MotionTest, CsvRoundTrip) {
  const Skeleton skeleton;
  std::mt19937 rng(1);
  const Motion motion = RandomMotion(skeleton, 12, &rng);
  const std::string path = testing::MakeTempDir("motion_csv") + "/poses.csv";
  ASSERT_TRUE(WriteMotionCsv(path, skeleton, motion).ok());
  std::string text;
  ASSERT_TRUE(ReadFile(path, &text).ok());
  EXPECT_EQ(text.substr(0, text.find('\n')).substr(0, 34), "frame,time,root_tx,root_ty,root_tz");
  Motion read;
  const Status status = ReadMotionCsv(path, skeleton, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_NEAR(read.fps, 25, 1e-9);
  ASSERT_EQ(read.num_frames(), 12);
  for (int f = 0; f < 12; ++f) EXPECT_EQ(read.poses[f], motion.poses[f]);
}

TEST(MotionTest, CsvErrors) {
  const Skeleton skeleton;
  const std::string dir = testing::MakeTempDir("motion_csv_errors");
  std::string header = "frame,time";
  for (const Dof& dof : skeleton.dofs()) header += "," + dof.name;
  std::string row0 = "0,0", row1 = "1,0.04";
  for (int i = 0; i < kNumBodyDofs; ++i) {
    row0 += ",0.1";
    row1 += ",0.2";
  }
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    EXPECT_TRUE(WriteFileAtomically(path, text).ok());
    return path;
  };
  Motion motion;
  // Extra columns (a tracking result's extra cameras) are ignored; columns in any order.
  const std::string extra =
      write("extra.csv", header + ",cam1_tx\n" + row0 + ",5\n" + row1 + ",6\n");
  ASSERT_TRUE(ReadMotionCsv(extra, skeleton, &motion).ok());
  EXPECT_NEAR(motion.fps, 25, 1e-9);
  EXPECT_DOUBLE_EQ(motion.poses[1][35], 0.2);

  std::string missing_header = header.substr(0, header.rfind(','));
  std::string missing_row = row0.substr(0, row0.rfind(','));
  Status status = ReadMotionCsv(write("missing.csv", missing_header + "\n" + missing_row + "\n"),
                                skeleton, &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("missing column 'right_ankle_flexion'"), std::string::npos)
      << status.message();
  const std::string uneven =
      header + "\n" + row0 + "\n" + row1 + "\n" + "2,0.2" + row1.substr(row1.find(',', 2)) + "\n";
  status = ReadMotionCsv(write("uneven.csv", uneven), skeleton, &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("evenly spaced"), std::string::npos) << status.message();
  std::string nan_row = row0;
  nan_row.replace(nan_row.rfind("0.1"), 3, "nan");
  status = ReadMotionCsv(write("nan.csv", header + "\n" + nan_row + "\n"), skeleton, &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("nan.csv:2"), std::string::npos) << status.message();
  status = ReadMotionCsv(dir + "/absent.csv", skeleton, &motion);
  EXPECT_FALSE(status.ok());
}

// BVH forward kinematics of the written channels reproduces our joint positions exactly, for
// any pose, including root rotations beyond pi.
TEST(MotionTest, BvhReproducesJointPositions) {
  std::mt19937 rng(2);
  for (const Skeleton& skeleton :
       {Skeleton(), [] {
          // A T-pose skeleton (other rest directions, other DoF axes).
          std::array<Eigen::Vector3d, kNumParts> joints = Skeleton().rest_joint_centres();
          for (int side = 0; side < 2; ++side) {
            const double x = side == 0 ? 1 : -1;
            const int arm = PartIndex(side == 0 ? Part::kLeftUpperArm : Part::kRightUpperArm);
            joints[arm + 1] = joints[arm] + Eigen::Vector3d(0.3 * x, 0, 0);
            joints[arm + 2] = joints[arm + 1] + Eigen::Vector3d(0.26 * x, 0, 0);
          }
          return Skeleton::FromJointCentres(joints, Eigen::Vector3d(0, 1.63, 0));
        }()}) {
    const Motion motion = RandomMotion(skeleton, 40, &rng);
    for (double units : {1.0, 100.0}) {
      MotionBvhOptions options;
      options.units_per_metre = units;
      BvhSkeleton bvh;
      BvhMotion bvh_motion;
      MakeMotionBvh(skeleton, motion, options, &bvh, &bvh_motion);
      ASSERT_TRUE(bvh.Validate().ok()) << bvh.Validate().message();
      EXPECT_EQ(bvh.num_joints(), kNumParts + 5);  // 5 end sites: head, hands, feet
      EXPECT_EQ(bvh.num_channels(), 6 + 3 * (kNumParts - 1));
      EXPECT_NEAR(bvh_motion.frame_time, 1.0 / 25, 1e-15);
      PosedSkeleton posed;
      double worst = 0;
      for (int f = 0; f < motion.num_frames(); ++f) {
        posed.Compute(skeleton, motion.poses[f]);
        std::vector<Eigen::Isometry3d> world;
        BvhForwardKinematics(bvh, bvh_motion.frames.row(f).transpose(), &world);
        for (int p = 0; p < kNumParts; ++p) {
          const int j = bvh.FindJoint(PartName(PartFromIndex(p)));
          ASSERT_GE(j, 0);
          worst = std::max(
              worst,
              (world[j].translation() / units - posed.joint_position(PartFromIndex(p))).norm());
          EXPECT_LT((world[j].linear() - posed.world_from_rest(PartFromIndex(p)).linear()).norm(),
                    1e-9);
        }
      }
      EXPECT_LT(worst, 1e-9);
      // Euler channels are continuous between frames of a smooth motion (tested below) and the
      // file round trip keeps positions to 1e-6 m.
      const std::string path = testing::MakeTempDir("motion_bvh") + "/m.bvh";
      ASSERT_TRUE(WriteMotionBvh(path, skeleton, motion, options).ok());
      BvhSkeleton read;
      BvhMotion read_motion;
      ASSERT_TRUE(ReadBvh(path, &read, &read_motion).ok());
      for (int f = 0; f < motion.num_frames(); f += 7) {
        posed.Compute(skeleton, motion.poses[f]);
        const Eigen::Matrix3Xd positions =
            BvhGlobalPositions(read, read_motion.frames.row(f).transpose());
        for (int p = 0; p < kNumParts; ++p) {
          EXPECT_LT((positions.col(read.FindJoint(PartName(PartFromIndex(p)))) / units -
                     posed.joint_position(PartFromIndex(p)))
                        .norm(),
                    1e-6);
        }
      }
    }
  }
}

// A smooth motion (here a slow full turn with swinging limbs) gives continuous channels.
TEST(MotionTest, BvhChannelsAreContinuous) {
  const Skeleton skeleton;
  Motion motion;
  motion.fps = 30;
  for (int f = 0; f <= 300; ++f) {
    const double t = f / 300.0;
    BodyPose pose = skeleton.RestPose();
    pose[4] = 2 * M_PI * t;  // root_ry up to a full turn
    pose[skeleton.DofIndex("left_shoulder_flexion")] = 1.5 * std::sin(2 * M_PI * t);
    pose[skeleton.DofIndex("left_shoulder_abduction")] = 1.0 + std::sin(4 * M_PI * t);
    pose[skeleton.DofIndex("right_hip_flexion")] = 1.2 * std::sin(2 * M_PI * t) + 0.5;
    pose[skeleton.DofIndex("right_knee_flexion")] = 1.0 + std::sin(2 * M_PI * t);
    motion.poses.push_back(pose);
  }
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, motion, MotionBvhOptions(), &bvh, &bvh_motion);
  for (int f = 1; f < bvh_motion.num_frames(); ++f) {
    const double jump = (bvh_motion.frames.row(f) - bvh_motion.frames.row(f - 1))
                            .rightCols(bvh_motion.frames.cols() - 3)
                            .cwiseAbs()
                            .maxCoeff();
    EXPECT_LT(jump, 10.0) << "frame " << f;
  }
  // The root yaw channel covers the full turn.
  const int yaw = 3;  // Xposition Yposition Zposition Yrotation ...
  EXPECT_EQ(bvh.joints[0].channels[yaw], BvhChannel::kYrotation);
  EXPECT_NEAR(bvh_motion.frames(300, yaw) - bvh_motion.frames(0, yaw), 360, 1e-6);
}

TEST(MotionTest, FootContactPointsAreOnTheFloorAtRest) {
  const Skeleton skeleton;
  EXPECT_NEAR(LowestFootHeight(skeleton, skeleton.RestPose()), 0.0, 1e-12);
  for (bool left : {true, false}) {
    for (const Eigen::Vector3d& p : FootContactPoints(skeleton, left)) {
      EXPECT_NEAR(p.y(), 0.0, 1e-12);
      EXPECT_EQ(p.x() > 0, left);
    }
  }
  BodyPose raised = skeleton.RestPose();
  raised[1] += 0.1;
  EXPECT_NEAR(LowestFootHeight(skeleton, raised), 0.1, 1e-12);
}

TEST(MotionTest, ValidateAndLimits) {
  const Skeleton skeleton;
  Motion motion;
  EXPECT_FALSE(ValidateMotion(motion).ok());
  motion.poses.push_back(skeleton.RestPose());
  EXPECT_TRUE(ValidateMotion(motion).ok());
  EXPECT_TRUE(MotionWithinLimits(skeleton, motion));
  motion.poses.push_back(skeleton.RestPose());
  motion.poses[1][skeleton.DofIndex("left_knee_flexion")] = -0.5;
  int bad = -2;
  EXPECT_FALSE(MotionWithinLimits(skeleton, motion, 1e-9, &bad));
  EXPECT_EQ(bad, 1);
  motion.fps = 0;
  EXPECT_FALSE(ValidateMotion(motion).ok());
  motion.fps = 30;
  motion.poses[0][3] = std::nan("");
  EXPECT_FALSE(ValidateMotion(motion).ok());
  EXPECT_FALSE(
      WriteMotionBvh(testing::MakeTempDir("motion_bad") + "/x.bvh", skeleton, motion).ok());
}

TEST(MotionTest, CenterMotionHorizontallyCentresTheRootsBoundingBox) {
  const Skeleton skeleton;
  Motion motion;
  for (int f = 0; f < 10; ++f) {
    BodyPose pose = skeleton.RestPose();
    pose.head<3>() = Eigen::Vector3d(1.0 + 0.1 * f, 0.9 + 0.01 * f, -2.0 - 0.3 * f);
    motion.poses.push_back(pose);
  }
  // Frames 2..5 only: x 1.2..1.5, z -2.6..-3.5.
  const Eigen::Vector3d shift = CenterMotionHorizontally(2, 6, &motion);
  EXPECT_NEAR(shift.x(), -1.35, 1e-12);
  EXPECT_EQ(shift.y(), 0.0);
  EXPECT_NEAR(shift.z(), 3.05, 1e-12);
  EXPECT_NEAR(motion.poses[2].x(), -0.15, 1e-12);
  EXPECT_NEAR(motion.poses[5].x(), 0.15, 1e-12);
  EXPECT_NEAR(motion.poses[5][1], 0.95, 1e-12);  // height untouched
  EXPECT_NEAR(motion.poses[0].z(), 1.05, 1e-12);  // every frame moves alike
  // An empty or out-of-range window changes nothing.
  EXPECT_EQ(CenterMotionHorizontally(20, 30, &motion), Eigen::Vector3d::Zero());
  EXPECT_NEAR(motion.poses[2].x(), -0.15, 1e-12);
}

}  // namespace
}  // namespace mocap
