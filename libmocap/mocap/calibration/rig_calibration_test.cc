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
#include "mocap/io/rig_io.h"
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

// Camera 1's skeletons turned by 90 degrees about the vertical through the person (a tracker
// that has the person's heading wrong the whole time): the joints agree perfectly among
// themselves, so the skeleton stage finds full consensus for a pose 90 degrees off. The free-space
// check sees that pose put the person where the reference sees empty space, and the floor search
// (floors fitted by CalibrateRig itself, no floors given) finds the right one.
TEST_F(RigCalibrationTest, ASkeletonStageThatContradictsTheDepthIsReplacedByTheFloorSearch) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  const CameraRig& truth = reader.rig();
  std::vector<JointTrack> joints = CameraJoints(reader, 3);
  {
    JointTrack world;
    ASSERT_TRUE(reader.ReadTruth(&world).ok());
    const int left = world.JointIndex("left_hip"), right = world.JointIndex("right_hip");
    const Eigen::Vector3d pivot = 0.5 * (world.positions[0][left] + world.positions[0][right]);
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    turn.translation() = pivot - turn.linear() * pivot;
    const Eigen::Isometry3d world_to_1 = truth.cameras[1].camera.camera_from_world();
    const Eigen::Isometry3d turned = world_to_1 * turn * truth.cameras[1].camera.world_from_camera;
    for (auto& frame : joints[1].positions) {
      for (Eigen::Vector3d& p : frame) p = turned * p;
    }
  }
  CameraRig rig;
  RigCalibrationReport report;
  const Status status = CalibrateRig(reader, joints, RigCalibrationOptions(), &rig, &report);
  ASSERT_TRUE(status.ok()) << status.message();
  std::printf("%s", report.Text().c_str());
  const CameraCalibrationReport& camera = report.cameras[1];
  ASSERT_TRUE(camera.skeleton_ok);
  EXPECT_GT(camera.skeleton.inlier_fraction, 0.5);
  EXPECT_GT(camera.free_space_frames, 0);
  ASSERT_TRUE(camera.searched);
  EXPECT_TRUE(camera.search_used);
  EXPECT_GT(camera.skeleton_free_space.violation_fraction(), 0.1);
  const Eigen::Isometry3d true_0_from_1 =
      truth.cameras[0].camera.camera_from_world() * truth.cameras[1].camera.world_from_camera;
  const double skeleton_angle =
      AngleDeg(camera.reference_from_camera_skeleton.linear(), true_0_from_1.linear());
  const double angle = AngleDeg(camera.reference_from_camera.linear(), true_0_from_1.linear());
  const double offset =
      (camera.reference_from_camera.translation() - true_0_from_1.translation()).norm();
  std::printf("skeleton stage %.1f deg off; result %.2f deg, %.1f mm\n", skeleton_angle, angle,
              1000 * offset);
  EXPECT_GT(skeleton_angle, 80.0);
  EXPECT_LT(angle, 2.0);
  EXPECT_LT(offset, 0.1);
  bool named = false;
  for (const std::string& weak : report.weak_stages) {
    named |= weak.find("contradicts the depth") != std::string::npos;
  }
  EXPECT_TRUE(named) << report.Text();

  // The same joints with the check off: the skeleton stage's wrong pose stands, unnoticed.
  RigCalibrationOptions unchecked;
  unchecked.free_space_frames = 0;
  ASSERT_TRUE(CalibrateRig(reader, joints, unchecked, &rig, &report).ok());
  EXPECT_FALSE(report.cameras[1].searched);
  EXPECT_GT(AngleDeg(report.cameras[1].reference_from_camera.linear(), true_0_from_1.linear()),
            10.0);
}

// ScoreRigByFreeSpace tells a rig from one with camera 1 turned by 4 degrees about the person
// (what mocap-calibrate uses to refuse a refinement by tracking that walked the rig away).
TEST_F(RigCalibrationTest, TheFreeSpaceScoreOfARigTellsATurnedCameraApart) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  const CameraRig& truth = reader.rig();
  const std::vector<JointTrack> joints = CameraJoints(reader, 3);
  std::vector<FreeSpaceScore> scores;
  ASSERT_TRUE(ScoreRigByFreeSpace(reader, joints, truth, RigCalibrationOptions(), &scores).ok());
  ASSERT_EQ(scores.size(), 2u);
  EXPECT_EQ(scores[0].tested, 0);  // the reference
  EXPECT_GT(scores[1].tested, 10000);
  CameraRig turned = truth;
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  turned.cameras[1].camera.world_from_camera = turn * truth.cameras[1].camera.world_from_camera;
  std::vector<FreeSpaceScore> turned_scores;
  ASSERT_TRUE(
      ScoreRigByFreeSpace(reader, joints, turned, RigCalibrationOptions(), &turned_scores).ok());
  std::printf("free-space cost: true rig %.3f, cam1 turned 4 deg %.3f\n", FreeSpaceCost(scores[1]),
              FreeSpaceCost(turned_scores[1]));
  EXPECT_GT(FreeSpaceCost(turned_scores[1]),
            FreeSpaceCost(scores[1]) + RigCalibrationOptions().max_refinement_excess_cost);
  // The check off: nothing scored. Mismatched cameras: an error.
  RigCalibrationOptions off;
  off.free_space_frames = 0;
  ASSERT_TRUE(ScoreRigByFreeSpace(reader, joints, truth, off, &scores).ok());
  EXPECT_EQ(scores[1].tested, 0);
  EXPECT_FALSE(ScoreRigByFreeSpace(reader, {joints[0]}, truth, off, &scores).ok());
}

// The refined rig is refused when it raised a camera's free-space cost by more than the margin,
// or, when its passes did not converge, by anything at all.
TEST(RefinedRigIsRefusedTest, AnUnconvergedRefinementMustLowerTheCost) {
  const RigCalibrationOptions options;
  const double margin = options.max_refinement_excess_cost;
  const std::vector<double> before = {-0.40, -0.30};
  EXPECT_FALSE(RefinedRigIsRefused(before, {-0.45, -0.30}, true, options));
  EXPECT_FALSE(RefinedRigIsRefused(before, {-0.45, -0.30}, false, options));
  // Worse within the margin: kept when converged, refused when not.
  EXPECT_FALSE(RefinedRigIsRefused(before, {-0.40, -0.30 + margin / 2}, true, options));
  EXPECT_TRUE(RefinedRigIsRefused(before, {-0.45, -0.30 + margin / 2}, false, options));
  // Worse beyond the margin: refused either way.
  EXPECT_TRUE(RefinedRigIsRefused(before, {-0.40 + 2 * margin, -0.35}, true, options));
  EXPECT_TRUE(RefinedRigIsRefused(before, {-0.40 + 2 * margin, -0.35}, false, options));
  // No camera tested: nothing to refuse it by.
  EXPECT_FALSE(RefinedRigIsRefused({}, {}, false, options));
}

// The hips of the first frame give no heading (the person side-on): the world's heading comes from
// the first later frame that gives one, and the report says so.
TEST_F(RigCalibrationTest, NoHeadingAtTheFirstFrameTakesItFromALaterOne) {
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(*dir_).ok());
  std::vector<JointTrack> joints = CameraJoints(reader, 3);
  const int left = joints[0].JointIndex("left_hip"), right = joints[0].JointIndex("right_hip");
  for (int k = 0; k < 3; ++k) {  // both hips at their midpoint in the reference's first frames
    const Eigen::Vector3d mid =
        0.5 * (joints[0].positions[k][left] + joints[0].positions[k][right]);
    joints[0].positions[k][left] = joints[0].positions[k][right] = mid;
  }
  CameraRig rig;
  RigCalibrationReport report;
  const Status status = CalibrateRig(reader, joints, RigCalibrationOptions(), &rig, &report);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(report.world_frame_index, joints[0].frames[0]);
  EXPECT_EQ(report.heading_frame_index, joints[0].frames[3]);
  bool named = false;
  for (const std::string& weak : report.weak_stages) {
    named |= weak.find("give no heading") != std::string::npos;
  }
  EXPECT_TRUE(named) << report.Text();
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
  // Without the free-space check that stops the skeleton stage; with it (the default) the floor
  // search stands in, and the report names the skeleton stage's failure.
  RigCalibrationOptions unchecked;
  unchecked.free_space_frames = 0;
  Status status = CalibrateRig(reader, still, unchecked, &rig, &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("does not move"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("cam1"), std::string::npos) << status.message();
  status = CalibrateRig(reader, still, RigCalibrationOptions(), &rig, &report);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_FALSE(report.cameras[1].skeleton_ok);
  EXPECT_TRUE(report.cameras[1].search_used);
  ASSERT_FALSE(report.weak_stages.empty());
  EXPECT_NE(report.weak_stages[0].find("does not move"), std::string::npos)
      << report.weak_stages[0];

  // A camera that never sees the person.
  std::vector<JointTrack> blind = joints;
  blind[1] = JointTrack();
  blind[1].joint_names = joints[1].joint_names;
  status = CalibrateRig(reader, blind, RigCalibrationOptions(), &rig, &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("never sees"), std::string::npos) << status.message();

  // Too few frames in the range (for the skeleton stage, and below min_free_space_frames for the
  // floor search to stand in), a wrong number of tracks, a reference not in the rig.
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

// Issue 12 (a): two cameras facing each other 0.6 m above the floor, looking slightly up at the
// person: the reference's first frame shows the floor only far away and at grazing angles, too
// little for the floor fit (mocap-calibrate used to stop with "no up-facing plane with enough
// support"). The calibration must fall back (every camera's up-facing points over several frames,
// else the person's feet), say so as a weak stage, and still give the world's up and heights.
TEST(RigCalibrationFallbackTest, LowOppositeCamerasFallBackForTheFloor) {
  TemplateBodyOptions body_options;
  body_options.target_vertices = 6000;
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("swing", body.skeleton, &motion).ok());
  CameraRig truth = TwoKinectRig();
  for (int c = 0; c < 2; ++c) {
    truth.cameras[c].camera.world_from_camera =
        MakeLookAtCamera(Eigen::Vector3d(c == 0 ? -2.6 : 2.6, 0.6, 0.0), {0, 1.0, 0});
  }
  SimulatorOptions sim;
  sim.frames = 90;  // 3 s of the swing: the hands sweep the 15 cm the skeleton stage needs
  sim.write_color = false;
  const std::string dir = testing::MakeTempDir("rig_calibration_low") + "/seq";
  Status status = SimulateSequence(body, motion, truth, sim, dir);
  ASSERT_TRUE(status.ok()) << status.message();
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());

  // Per-camera joints as a tracker would give them (noise, pulled towards the camera).
  JointTrack joints;
  ASSERT_TRUE(reader.ReadTruth(&joints).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.015);
  std::vector<JointTrack> tracks;
  for (const RigCamera& camera : truth.cameras) {
    JointTrack track;
    track.joint_names = joints.joint_names;
    for (int f = 0; f < joints.num_frames(); ++f) {
      std::vector<Eigen::Vector3d> seen;
      for (const Eigen::Vector3d& p : joints.positions[f]) {
        Eigen::Vector3d q = camera.camera.camera_from_world() * p;
        q -= 0.03 * q.normalized();
        seen.push_back(q + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      }
      track.AddFrame(joints.frames[f], joints.times[f], seen);
    }
    tracks.push_back(track);
  }

  // The first frame alone holds too little floor: the plain fit fails as before.
  FloatImage depth;
  {
    DepthImage depth_mm;
    ASSERT_TRUE(reader.ReadDepth(0, joints.frames[0], &depth_mm).ok());
    depth.Resize(depth_mm.width(), depth_mm.height());
    for (size_t i = 0; i < depth_mm.size(); ++i) depth.data()[i] = 0.001f * depth_mm.data()[i];
  }
  const RigCalibrationOptions options;
  std::vector<Eigen::Vector3d> points;
  AppendUpFacingPoints(depth, truth.cameras[0].camera.intrinsics, options.floor,
                       Eigen::Isometry3d::Identity(), &points);
  Plane plane;
  int inliers = 0;
  const bool first_frame_ok = FitFloorToPoints(points, options.floor, 3, &plane, &inliers).ok();
  std::printf("first frame: %zu up-facing points, %d on the plane found\n", points.size(), inliers);

  // The default falls back to every camera's points over several frames (the grazing floor's
  // normals are too noisy for the up-facing test, its points are not). With that refused too,
  // the feet: with level cameras (no roll) fixing what they constrain, or the person alone
  // (6.5 degrees off here: the swing's stance). Before the fallbacks, a plane through 12
  // up-facing points was taken for the floor, 34 degrees and 1.9 m off.
  for (int variant = 0; variant < 3; ++variant) {
    RigCalibrationOptions run = options;
    if (variant > 0) {
      run.all_points_floor_fraction = 1.0;  // refuse fallback 1
      run.icp_frames = 0;                   // (not used here anyway: saves time)
    }
    run.level_cameras = variant < 2;
    CameraRig rig;
    RigCalibrationReport report;
    status = CalibrateRig(reader, tracks, run, &rig, &report);
    ASSERT_TRUE(status.ok()) << status.message();
    std::printf("%s", report.Text().c_str());
    // The first frame is not enough, and the report says which stage fell back.
    EXPECT_TRUE(!first_frame_ok || inliers < options.min_floor_points);
    EXPECT_EQ(report.floor_source,
              variant == 0 ? WorldFloorSource::kAllCameras : WorldFloorSource::kFeet);
    ASSERT_FALSE(report.weak_stages.empty());
    EXPECT_NE(report.Text().find("weak stage: world frame"), std::string::npos) << report.Text();
    // Within 1 degree and 3 cm from the depth or level cameras, 8 degrees and 5 cm from the
    // person alone.
    const bool person = variant == 2;
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d up = rig.cameras[c].camera.world_from_camera.linear().row(1);
      const Eigen::Vector3d true_up = truth.cameras[c].camera.world_from_camera.linear().row(1);
      const double up_error = std::acos(std::min(1.0, up.dot(true_up))) * 180 / M_PI;
      const double height_error = rig.cameras[c].camera.world_from_camera.translation().y() -
                                  truth.cameras[c].camera.world_from_camera.translation().y();
      std::printf("variant %d camera %d: up %.3f deg off, height %.1f mm off\n", variant, c,
                  up_error, 1000 * height_error);
      EXPECT_LT(up_error, person ? 8.0 : 1.0) << c;
      EXPECT_LT(std::abs(height_error), person ? 0.05 : 0.03) << c;
    }
  }
}

// The floor from the person alone: the trunk leaning forward over feet apart, the ankles 8 cm
// above the floor; the trunk's centroid stays above the feet's midpoint.
TEST(FloorFromFeetTest, UpFromTheFeetToTheTrunkFloorBelowTheAnkles) {
  const Eigen::Isometry3d camera_from_world =
      MakeLookAtCamera(Eigen::Vector3d(2.0, 0.6, 1.0), {0, 1.0, 0}).inverse();
  JointTrack track;
  track.joint_names = {"neck",          "torso",          "left_hip",   "right_hip",
                       "left_shoulder", "right_shoulder", "left_ankle", "right_ankle"};
  for (int f = 0; f < 20; ++f) {
    const double x = 0.02 * f, lift = (f % 4 == 0) ? 0.2 : 0.0;  // one foot raised now and then
    auto at = [&](double px, double py, double pz) {
      return camera_from_world * Eigen::Vector3d(x + px, py, pz);
    };
    // Leaning forward (+z) at the top, back at the hips: centroid above the feet (z = 0).
    track.AddFrame(f, f / 30.0,
                   {at(0, 1.45, 0.15), at(0, 1.2, 0.05), at(0.1, 0.95, -0.1), at(-0.1, 0.95, -0.1),
                    at(0.18, 1.4, 0.0), at(-0.18, 1.4, 0.0), at(0.15, 0.08 + lift, 0.0),
                    at(-0.15, 0.08, 0.0)});
  }
  Plane floor;
  ASSERT_TRUE(FloorFromFeet(track, FeetFloorOptions(), &floor).ok());
  const Plane truth = FloorPlaneFromExtrinsics(camera_from_world.inverse());
  EXPECT_LT((floor - truth).norm(), 1e-9) << floor.transpose() << " vs " << truth.transpose();
  track.positions.resize(3);
  track.frames.resize(3);
  track.times.resize(3);
  EXPECT_FALSE(FloorFromFeet(track, FeetFloorOptions(), &floor).ok());  // too few frames
}

}  // namespace
}  // namespace mocap
