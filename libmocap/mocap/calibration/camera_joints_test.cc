#include "mocap/calibration/camera_joints.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/template_body.h"
#include "mocap/core/rotation.h"
#include "mocap/detection/part_forest.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/synth/simulator.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// The world made from a camera's floor puts the floor at y = 0 with +Y up, the camera above the
// origin, and the camera's optical axis in the world's y-z plane, pointing along +Z.
TEST(WorldFromFloorTest, FloorAtZeroUpAlongTheNormalCameraAboveTheOrigin) {
  // A camera 1.3 m above the floor, pitched down by 20 degrees: the floor's normal in the camera
  // frame (x right, y down, z forward) is up = -y rotated by the pitch.
  const double pitch = 20.0 * M_PI / 180.0;
  const Eigen::Vector3d up(0.0, -std::cos(pitch), -std::sin(pitch));
  const double height = 1.3;
  Plane floor;
  floor << up, height;  // up . p + 1.3 = 0 on the floor
  const Eigen::Isometry3d world_from_camera = WorldFromFloor(floor);
  EXPECT_TRUE(world_from_camera.linear().isUnitary(1e-12));
  EXPECT_NEAR(world_from_camera.linear().determinant(), 1.0, 1e-12);
  EXPECT_LT((world_from_camera.translation() - Eigen::Vector3d(0, height, 0)).norm(), 1e-12);
  EXPECT_LT((world_from_camera.linear() * up - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // Points of the floor land at y = 0, wherever they are.
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(0.3, 0.5, 1.0), Eigen::Vector3d(-0.4, 0.6, 1.0),
        Eigen::Vector3d(0, 1, 2)}) {
    const double t = -height / up.dot(direction);  // ray meets the floor
    ASSERT_GT(t, 0.0);
    EXPECT_NEAR((world_from_camera * (t * direction)).y(), 0.0, 1e-12);
  }
  // The optical axis points along +Z, pitched down: no sideways component.
  const Eigen::Vector3d axis = world_from_camera.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.x(), 0.0, 1e-12);
  EXPECT_GT(axis.z(), 0.9);
  EXPECT_NEAR(axis.y(), -std::sin(pitch), 1e-12);
}

// A camera 1.8 m from a person who stays in place (a wave), 0.6 m high and looking up: it sees the
// wall 1.5 m behind the person and hardly any floor. The learned background holds the torso, and
// the detection's background-free foreground (the capture cylinder of a single camera is centred
// 2.5 m ahead, 1.2 m wide) holds the wall as its largest part: the body was fitted to the wall,
// 1.7 m behind the person, on the robustness bench's near, low camera. Tracked alone, the camera
// must give the person's joints.
TEST(TrackCameraJointsTest, ANearCameraTracksAStillPersonNotTheWallBehind) {
  TemplateBodyOptions body_options;
  body_options.target_vertices = 6000;
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("wave", body.skeleton, &motion).ok());
  CameraRig rig = TwoKinectRig();
  rig.cameras.resize(1);
  rig.cameras[0].camera.world_from_camera =
      MakeLookAtCamera(Eigen::Vector3d(0.0, 0.6, 1.8), Eigen::Vector3d(0.0, 1.0, 0.0));
  SimulatorOptions options;
  options.frames = 30;
  options.write_color = false;
  const std::string dir = testing::MakeTempDir("near_camera") + "/seq";
  Status status = SimulateSequence(body, motion, rig, options, dir);
  ASSERT_TRUE(status.ok()) << status.message();

  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  PartForest forest;
  status = forest.Read(testing::SourceDir() + "/data/detector/parts.forest");
  ASSERT_TRUE(status.ok()) << status.message();
  PoseDetector detector(&forest, &body);
  JointTrack joints;
  CameraJointsSummary summary;
  status = TrackCameraJoints(&source, 0, body, &detector, CameraJointsOptions(), &joints, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  ASSERT_GE(joints.num_frames(), 25);

  JointTrack truth;
  ASSERT_TRUE(ReadJointsCsv(dir + "/truth/joints.csv", &truth).ok());
  const Eigen::Isometry3d camera_from_world = rig.cameras[0].camera.world_from_camera.inverse();
  double sum = 0.0;
  for (int k = 0; k < joints.num_frames(); ++k) {
    const int row = truth.FindFrame(joints.frames[k]);
    ASSERT_GE(row, 0);
    const Eigen::Vector3d pelvis = 0.5 * (joints.positions[k][joints.JointIndex("left_hip")] +
                                          joints.positions[k][joints.JointIndex("right_hip")]);
    const Eigen::Vector3d true_pelvis =
        camera_from_world * (0.5 * (truth.positions[row][truth.JointIndex("left_hip")] +
                                    truth.positions[row][truth.JointIndex("right_hip")]));
    sum += (pelvis - true_pelvis).norm();
  }
  EXPECT_LT(sum / joints.num_frames(), 0.08);
}

// The refinement by tracking on two cameras facing each other (180 degrees, 2.6 m, 0.8 m high:
// they share only the floor, so the person alone can show their relative heading). cam1 starts
// turned 0.5 degrees about the vertical through the person, which moves it 23 mm sideways: the
// error the skeleton stage leaves on such rigs. The passes (until converged) must bring it within
// 0.2 degrees and 10 mm; with the tracking default for the camera prior a pass moves it by a
// fraction of that.
class RefineRigByTrackingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TemplateBodyOptions body_options;
    body_options.target_vertices = 6000;
    body_ = new BodyModel();
    ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, body_).ok());
    Motion motion;
    ASSERT_TRUE(MakeBuiltinMotion("swing", body_->skeleton, &motion).ok());
    truth_ = new CameraRig(TwoKinectRig());
    const Eigen::Vector3d centre(0, 1.0, 0);
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d position(c == 0 ? -2.6 : 2.6, 0.8, 0.0);
      truth_->cameras[c].camera.world_from_camera = MakeLookAtCamera(position, centre);
    }
    SimulatorOptions options;
    options.frames = 60;
    options.write_color = false;
    dir_ = new std::string(testing::MakeTempDir("rig_refinement") + "/seq");
    const Status status = SimulateSequence(*body_, motion, *truth_, options, *dir_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() {
    delete body_;
    delete truth_;
    delete dir_;
  }

  // cam1's pose relative to cam0, compared with the truth: rotation (degrees) and the offset of
  // its centre (metres).
  static void RelativeError(const CameraRig& rig, double* degrees, double* metres) {
    const Eigen::Isometry3d truth = truth_->cameras[0].camera.world_from_camera.inverse() *
                                    truth_->cameras[1].camera.world_from_camera;
    const Eigen::Isometry3d found =
        rig.cameras[0].camera.world_from_camera.inverse() * rig.cameras[1].camera.world_from_camera;
    *degrees = VectorFromRotation(truth.linear().transpose() * found.linear()).norm() * 180 / M_PI;
    *metres = (truth.translation() - found.translation()).norm();
  }

  static CameraRig TurnedRig() {
    CameraRig rig = *truth_;
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitY()).matrix();
    rig.cameras[1].camera.world_from_camera = turn * rig.cameras[1].camera.world_from_camera;
    return rig;
  }

  static BodyModel* body_;
  static CameraRig* truth_;
  static std::string* dir_;
};

BodyModel* RefineRigByTrackingTest::body_ = nullptr;
CameraRig* RefineRigByTrackingTest::truth_ = nullptr;
std::string* RefineRigByTrackingTest::dir_ = nullptr;

TEST_F(RefineRigByTrackingTest, RecoversTheHeadingOfOppositeCameras) {
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(*dir_).ok());
  PartForest forest;
  const Status read = forest.Read(testing::SourceDir() + "/data/detector/parts.forest");
  ASSERT_TRUE(read.ok()) << read.message();
  PoseDetector detector(&forest, body_);

  CameraRig rig = TurnedRig();
  double degrees = 0, metres = 0;
  RelativeError(rig, &degrees, &metres);
  ASSERT_NEAR(degrees, 0.5, 1e-6);
  ASSERT_GT(metres, 0.02);

  RigRefinementOptions options;
  RigRefinementSummary summary;
  // The progress callback: every frame of each pass in order, of the source's total.
  std::vector<std::vector<int>> done_per_pass(options.passes);
  options.progress = [&](int pass, int done, int total) {
    ASSERT_TRUE(pass >= 0 && pass < options.passes);
    EXPECT_EQ(total, 60);
    done_per_pass[pass].push_back(done);
  };
  Status status = RefineRigByTracking(&source, *body_, &detector, options, &rig, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  // Passes until one moves cam1 by less than the convergence threshold.
  ASSERT_GE(summary.passes.size(), 2u);
  ASSERT_LE(summary.passes.size(), static_cast<size_t>(options.passes));
  EXPECT_TRUE(summary.converged);
  EXPECT_LT(summary.passes.back().correction_deg[1], options.converged_deg);
  EXPECT_LT(summary.passes.back().correction_m[1], options.converged_m);
  for (size_t pass = 0; pass < summary.passes.size(); ++pass) {
    const std::vector<int>& done = done_per_pass[pass];
    ASSERT_EQ(done.size(), 60u);
    for (int i = 0; i < 60; ++i) EXPECT_EQ(done[i], i + 1);
  }
  options.progress = nullptr;
  EXPECT_GT(summary.passes[0].frames_used, 40);
  RelativeError(rig, &degrees, &metres);
  EXPECT_LT(degrees, 0.2);
  EXPECT_LT(metres, 0.010);
  EXPECT_EQ(summary.passes[0].correction_deg[0], 0.0);  // the reference does not move
  const double first_pass_deg = summary.passes[0].correction_deg[1];
  EXPECT_GT(first_pass_deg, 0.3);

  // The tracking default of the camera prior holds the corrections near zero.
  CameraRig held = TurnedRig();
  options.passes = 1;
  options.camera_prior_weight = 1.0;
  status = RefineRigByTracking(&source, *body_, &detector, options, &held, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_LT(summary.passes[0].correction_deg[1], 0.3 * first_pass_deg);
}

}  // namespace
}  // namespace mocap
