// CalibrateRig on a simulated capture: a subject swinging a bat seen by the built-in two-Kinect
// rig with the sensor noise model; the joints come from the truth seen through each camera with
// the biases and noise of a skeleton tracker. The recovered rig must match the true one.

#include "mocap/calibration/rig_calibration.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/template_body.h"
#include "mocap/core/rotation.h"
#include "mocap/io/sequence.h"
#include "mocap/synth/simulator.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return VectorFromRotation(a.transpose() * b).norm() * 180.0 / M_PI;
}

// One simulated sequence for all tests (simulating takes a few seconds).
class RigCalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TemplateBodyOptions body_options;
    body_options.target_vertices = 6000;
    BodyModel body;
    ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
    Motion motion;
    ASSERT_TRUE(MakeBuiltinMotion("swing", body.skeleton, &motion).ok());
    SimulatorOptions options;
    options.frames = 120;  // 4 s of the swing: the hands sweep far enough for the skeleton stage
    options.write_color = false;
    dir_ = new std::string(testing::MakeTempDir("rig_calibration") + "/seq");
    const Status status = SimulateSequence(body, motion, TwoKinectRig(), options, *dir_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() { delete dir_; }

  // The truth joints in each camera's frame, as a tracker of that camera would report them:
  // 1.5 cm noise and pulled 3 cm towards the camera (it sees the body's surface).
  static std::vector<JointTrack> CameraJoints(const SequenceReader& reader, int seed) {
    JointTrack truth;
    EXPECT_TRUE(reader.ReadTruth(&truth).ok());
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.015);
    std::vector<JointTrack> tracks;
    for (const RigCamera& camera : reader.rig().cameras) {
      JointTrack track;
      track.joint_names = truth.joint_names;
      for (int f = 0; f < truth.num_frames(); ++f) {
        std::vector<Eigen::Vector3d> seen;
        for (const Eigen::Vector3d& p : truth.positions[f]) {
          Eigen::Vector3d q = camera.camera.camera_from_world() * p;
          q -= 0.03 * q.normalized();
          seen.push_back(q + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
        }
        track.AddFrame(truth.frames[f], truth.times[f], seen);
      }
      tracks.push_back(track);
    }
    return tracks;
  }

  static std::string* dir_;
};

std::string* RigCalibrationTest::dir_ = nullptr;

TEST_F(RigCalibrationTest, RecoversTheRigFromJointsAndDepth) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  const CameraRig& truth = reader.rig();
  CameraRig rig;
  RigCalibrationReport report;
  const Status status =
      CalibrateRig(reader, CameraJoints(reader, 3), RigCalibrationOptions(), &rig, &report);
  ASSERT_TRUE(status.ok()) << status.message();
  std::printf("%s", report.Text().c_str());
  ASSERT_EQ(report.cameras.size(), 2u);
  EXPECT_TRUE(report.cameras[0].reference);
  EXPECT_EQ(report.cameras[1].skeleton_frames, 120);
  EXPECT_GT(report.cameras[1].icp.num_correspondences, 1000);
  EXPECT_TRUE(report.cameras[1].icp_accepted);

  // The relative pose: the skeleton stage within 3 deg / 50 mm, after ICP 0.5 deg / 10 mm.
  const Eigen::Isometry3d true_0_from_1 =
      truth.cameras[0].camera.camera_from_world() * truth.cameras[1].camera.world_from_camera;
  const Eigen::Isometry3d& skeleton = report.cameras[1].reference_from_camera_skeleton;
  const Eigen::Isometry3d& icp = report.cameras[1].reference_from_camera;
  const double skeleton_angle = AngleDeg(skeleton.linear(), true_0_from_1.linear());
  const double skeleton_offset = (skeleton.translation() - true_0_from_1.translation()).norm();
  const double icp_angle = AngleDeg(icp.linear(), true_0_from_1.linear());
  const double icp_offset = (icp.translation() - true_0_from_1.translation()).norm();
  std::printf("skeleton stage %.3f deg %.1f mm; after ICP %.4f deg %.2f mm\n", skeleton_angle,
              1000 * skeleton_offset, icp_angle, 1000 * icp_offset);
  EXPECT_LT(skeleton_angle, 3.0);
  EXPECT_LT(skeleton_offset, 0.05);
  EXPECT_LT(icp_angle, 0.5);
  EXPECT_LT(icp_offset, 0.010);

  // The world frame: +Y up and the floor at y = 0, so every camera's up direction and height
  // match the truth's (the heading and the origin on the floor are the person's, not the rig's).
  const Eigen::Isometry3d relative =
      rig.cameras[0].camera.camera_from_world() * rig.cameras[1].camera.world_from_camera;
  EXPECT_LT(AngleDeg(relative.linear(), icp.linear()), 1e-6);
  for (int c = 0; c < 2; ++c) {
    ASSERT_TRUE(rig.cameras[c].has_extrinsics);
    const Eigen::Vector3d up = rig.cameras[c].camera.world_from_camera.linear().row(1);
    const Eigen::Vector3d true_up = truth.cameras[c].camera.world_from_camera.linear().row(1);
    const double up_error = std::acos(std::min(1.0, up.dot(true_up))) * 180 / M_PI;
    std::printf("camera %d: up %.3f deg off, height %.1f mm off\n", c, up_error,
                1000 * (rig.cameras[c].camera.world_from_camera.translation().y() -
                        truth.cameras[c].camera.world_from_camera.translation().y()));
    EXPECT_LT(up_error, 0.5) << c;
    EXPECT_NEAR(rig.cameras[c].camera.world_from_camera.translation().y(),
                truth.cameras[c].camera.world_from_camera.translation().y(), 0.01)
        << c;
  }
}

// An ICP refinement that moves the skeleton estimate further than allowed is not used.
TEST_F(RigCalibrationTest, IcpMovingTooFarKeepsTheSkeletonEstimate) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  RigCalibrationOptions options;
  options.max_icp_change_m = 0.001;  // the biased joints leave ~4 cm for ICP to correct
  CameraRig rig;
  RigCalibrationReport report;
  ASSERT_TRUE(CalibrateRig(reader, CameraJoints(reader, 3), options, &rig, &report).ok());
  EXPECT_FALSE(report.cameras[1].icp_accepted);
  EXPECT_TRUE(report.cameras[1].reference_from_camera.isApprox(
      report.cameras[1].reference_from_camera_skeleton));
  EXPECT_NE(report.Text().find("not used"), std::string::npos) << report.Text();
}

TEST_F(RigCalibrationTest, BadInputGivesAClearError) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  const std::vector<JointTrack> joints = CameraJoints(reader, 4);
  CameraRig rig;
  RigCalibrationReport report;

  // A person who does not move: one frame's joints repeated.
  std::vector<JointTrack> still = joints;
  for (JointTrack& track : still) {
    for (auto& positions : track.positions) positions = track.positions[0];
  }
  Status status = CalibrateRig(reader, still, RigCalibrationOptions(), &rig, &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("does not move"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("cam1"), std::string::npos) << status.message();

  // A camera that never sees the person.
  std::vector<JointTrack> blind = joints;
  blind[1] = JointTrack();
  blind[1].joint_names = joints[1].joint_names;
  status = CalibrateRig(reader, blind, RigCalibrationOptions(), &rig, &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("never sees"), std::string::npos) << status.message();

  // Too few frames in the range, a wrong number of tracks, a reference not in the rig.
  RigCalibrationOptions few;
  few.begin_frame = 30;
  few.end_frame = 32;
  status = CalibrateRig(reader, joints, few, &rig, &report);
  EXPECT_FALSE(status.ok());
  EXPECT_FALSE(CalibrateRig(reader, {joints[0]}, RigCalibrationOptions(), &rig, &report).ok());
  RigCalibrationOptions no_camera;
  no_camera.reference = 5;
  EXPECT_FALSE(CalibrateRig(reader, joints, no_camera, &rig, &report).ok());
}

}  // namespace
}  // namespace mocap
