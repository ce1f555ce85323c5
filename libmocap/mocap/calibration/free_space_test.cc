// The free-space check and the floor search on a simulated capture: the default subject swinging
// a bat, seen by the built-in two-Kinect rig with the Kinect v1 noise model. The true rig must
// violate free space far less than poses turned off it, and the search must find it from nothing
// but the two floors and roughly placed person centres.

#include "mocap/calibration/free_space.h"

#include <cmath>
#include <cstdio>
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

double AngleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return VectorFromRotation(a.linear().transpose() * b.linear()).norm() * 180.0 / M_PI;
}

double DistanceM(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

class FreeSpaceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TemplateBodyOptions body_options;
    body_options.target_vertices = 6000;
    BodyModel body;
    ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
    Motion motion;
    ASSERT_TRUE(MakeBuiltinMotion("swing", body.skeleton, &motion).ok());
    SimulatorOptions options;
    options.frames = 60;
    options.write_color = false;
    dir_ = new std::string(testing::MakeTempDir("free_space") + "/seq");
    const Status status = SimulateSequence(body, motion, TwoKinectRig(), options, *dir_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() { delete dir_; }

  void SetUp() override {
    ASSERT_TRUE(reader_.Open(*dir_).ok());
    const CameraRig& rig = reader_.rig();
    reference_world_ = rig.cameras[0].camera.world_from_camera;
    camera_world_ = rig.cameras[1].camera.world_from_camera;
    truth_ = reference_world_.inverse() * camera_world_;
    ASSERT_TRUE(reader_.ReadTruth(&joints_).ok());
  }

  // The pelvis of truth row k in world metres.
  Eigen::Vector3d Pelvis(int k) const {
    return 0.5 * (joints_.positions[k][joints_.JointIndex("left_hip")] +
                  joints_.positions[k][joints_.JointIndex("right_hip")]);
  }

  // A check over 6 frames spread over the sequence, the person's centre the true pelvis moved
  // by `centre_error` (metres, in opposite directions for the two cameras).
  std::unique_ptr<FreeSpaceCheck> MakeCheck(double centre_error = 0.0) const {
    const CameraRig& rig = reader_.rig();
    auto check = std::make_unique<FreeSpaceCheck>(
        rig.cameras[0].camera.intrinsics, rig.cameras[1].camera.intrinsics,
        FloorPlaneFromExtrinsics(reference_world_), FloorPlaneFromExtrinsics(camera_world_),
        FreeSpaceOptions());
    const Eigen::Vector3d offset(centre_error, 0.0, -centre_error);
    for (int k = 0; k < 6; ++k) {
      const int row = k * (joints_.num_frames() - 1) / 5;
      FloatImage reference_depth, camera_depth;
      ReadMetres(0, joints_.frames[row], &reference_depth);
      ReadMetres(1, joints_.frames[row], &camera_depth);
      EXPECT_TRUE(check
                      ->AddFrame(reference_depth, camera_depth,
                                 reference_world_.inverse() * (Pelvis(row) + offset),
                                 camera_world_.inverse() * (Pelvis(row) - offset))
                      .ok());
    }
    return check;
  }

  void ReadMetres(int camera, int frame, FloatImage* depth) const {
    DepthImage depth_mm;
    ASSERT_TRUE(reader_.ReadDepth(camera, frame, &depth_mm).ok());
    depth->Resize(depth_mm.width(), depth_mm.height());
    for (size_t i = 0; i < depth_mm.size(); ++i) depth->data()[i] = 0.001f * depth_mm.data()[i];
  }

  // The true pose with the camera turned by `deg` about the vertical through the first pelvis.
  Eigen::Isometry3d Turned(double deg) const {
    Eigen::Isometry3d about = Eigen::Isometry3d::Identity();
    about.translation() = Pelvis(0);
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() =
        Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    return reference_world_.inverse() * about * turn * about.inverse() * camera_world_;
  }

  static std::string* dir_;
  SequenceReader reader_;
  Eigen::Isometry3d reference_world_, camera_world_, truth_;
  JointTrack joints_;
};

std::string* FreeSpaceTest::dir_ = nullptr;

TEST_F(FreeSpaceTest, TheTruePoseViolatesFreeSpaceFarLessThanTurnedOnes) {
  const std::unique_ptr<FreeSpaceCheck> check = MakeCheck();
  const FreeSpaceScore truth = check->Score(truth_);
  EXPECT_GT(truth.tested, 10000);
  EXPECT_LT(truth.violation_fraction(), 0.03);
  EXPECT_LT(truth.person_violation_fraction(), 0.08);
  EXPECT_GT(truth.agreeing, truth.tested / 2);
  std::printf("true pose: %.2f %% violations (person %.2f %%), cost %.3f\n",
              100 * truth.violation_fraction(), 100 * truth.person_violation_fraction(),
              FreeSpaceCost(truth));
  for (double deg : {2.0, 5.0}) {  // the near turns docs/calibration.md quotes
    std::printf("turned %.0f deg: cost %.3f\n", deg, FreeSpaceCost(check->Score(Turned(deg))));
  }
  for (double deg : {-180.0, -90.0, -45.0, -10.0, 10.0, 45.0, 90.0}) {
    const FreeSpaceScore turned = check->Score(Turned(deg));
    std::printf("turned %.0f deg: %.2f %% violations, cost %.3f\n", deg,
                100 * turned.violation_fraction(), FreeSpaceCost(turned));
    EXPECT_GT(turned.violation_fraction(), 0.08) << deg << " deg";
    EXPECT_GT(FreeSpaceCost(turned), FreeSpaceCost(truth) + 0.2) << deg << " deg";
  }
  // A pose that turns the camera's view away from the reference's (the camera's points behind
  // the reference or out of its image) has almost nothing to violate but the person's samples,
  // which both cameras saw: they count as violations.
  Eigen::Isometry3d away = truth_;
  away.translation() += Eigen::Vector3d(0.0, 0.0, -6.0);
  EXPECT_GT(check->Score(away).person_violation_fraction(), 0.5);
  // Every other sample, for a quick look, scores alike.
  EXPECT_NEAR(check->Score(truth_, 2).violation_fraction(), truth.violation_fraction(), 0.01);
}

TEST_F(FreeSpaceTest, TheFloorSearchFindsThePoseFromTheFloorsAndRoughPersonCentres) {
  // The person's centres 7 cm off in each camera (as a camera tracking the person alone places
  // the pelvis), no other hint of the pose: every turn about the vertical is tried.
  const std::unique_ptr<FreeSpaceCheck> check = MakeCheck(0.05);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.03);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> anchors;
  for (int k = 0; k < joints_.num_frames(); k += 5) {
    const Eigen::Vector3d error(noise(rng), noise(rng), noise(rng));
    anchors.emplace_back(reference_world_.inverse() * (Pelvis(k) + error),
                         camera_world_.inverse() * (Pelvis(k) - error));
  }
  Eigen::Isometry3d found;
  FreeSpaceScore score;
  const Status status = SearchRigOnFloor(*check, anchors, {}, &found, &score);
  ASSERT_TRUE(status.ok()) << status.message();
  std::printf("floor search: %.2f deg, %.1f mm from the true pose\n", AngleDeg(found, truth_),
              1000 * DistanceM(found, truth_));
  EXPECT_LT(AngleDeg(found, truth_), 2.5);
  EXPECT_LT(DistanceM(found, truth_), 0.12);
  EXPECT_LT(score.person_violation_fraction(), 0.05);
}

TEST_F(FreeSpaceTest, TheRefinementBringsATurnedPoseBackNearTheTruth) {
  const std::unique_ptr<FreeSpaceCheck> check = MakeCheck();
  Eigen::Isometry3d pose = Turned(5.0);
  pose.translation() += Eigen::Vector3d(0.06, -0.03, 0.0);
  ASSERT_GT(AngleDeg(pose, truth_), 4.9);
  FreeSpaceScore score;
  const Eigen::Vector3d pivot = reference_world_.inverse() * Pelvis(0);
  ASSERT_TRUE(RefineByFreeSpace(*check, pivot, {}, &pose, &score).ok());
  std::printf("refined from 5 deg: %.2f deg, %.1f mm from the true pose\n", AngleDeg(pose, truth_),
              1000 * DistanceM(pose, truth_));
  // Where the cost's own minimum lies: refined from the true pose itself (printed, not asserted
  // beyond the bound below; docs/calibration.md quotes it).
  Eigen::Isometry3d from_truth = truth_;
  FreeSpaceScore from_truth_score;
  ASSERT_TRUE(RefineByFreeSpace(*check, pivot, {}, &from_truth, &from_truth_score).ok());
  std::printf("refined from the true pose: %.2f deg, %.1f mm from it\n",
              AngleDeg(from_truth, truth_), 1000 * DistanceM(from_truth, truth_));
  EXPECT_LT(AngleDeg(from_truth, truth_), 2.0);
  // The cost's own optimum on Kinect v1 depth lies about a degree from the truth
  // (docs/calibration.md): within 2 degrees and 12 cm, from 5 degrees and 7 cm.
  EXPECT_LT(AngleDeg(pose, truth_), 2.0);
  EXPECT_LT(DistanceM(pose, truth_), 0.12);
  EXPECT_LE(FreeSpaceCost(score), FreeSpaceCost(check->Score(truth_)) + 0.01);
}

TEST_F(FreeSpaceTest, BadInputIsRefused) {
  const CameraRig& rig = reader_.rig();
  const Plane floor = FloorPlaneFromExtrinsics(reference_world_);
  FreeSpaceCheck check(rig.cameras[0].camera.intrinsics, rig.cameras[1].camera.intrinsics, floor,
                       floor, FreeSpaceOptions());
  FloatImage small(320, 240, 2.0f), full(640, 480, 2.0f);
  EXPECT_FALSE(check.AddFrame(small, full, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(
      check.AddFrame(full, full, Eigen::Vector3d::Constant(NAN), Eigen::Vector3d::Zero()).ok());
  EXPECT_EQ(check.num_frames(), 0);
  Eigen::Isometry3d pose = truth_;
  FreeSpaceScore score;
  EXPECT_FALSE(SearchRigOnFloor(check, {{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}}, {},
                                &pose, &score)
                   .ok());  // no frames
  ASSERT_TRUE(check.AddFrame(full, full, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(SearchRigOnFloor(check, {}, {}, &pose, &score).ok());  // no anchors
  FloorSearchOptions bad_search;
  bad_search.yaw_step_deg = 0.0;
  EXPECT_FALSE(bad_search.Validate().ok());
  FreeSpaceRefineOptions bad_refine;
  bad_refine.final_step_deg = 2.0;  // above the start step
  EXPECT_FALSE(bad_refine.Validate().ok());
  EXPECT_FALSE(RefineByFreeSpace(check, Eigen::Vector3d::Constant(NAN), {}, &pose, &score).ok());
  FreeSpaceOptions bad_options;
  bad_options.stride = 0;
  EXPECT_FALSE(bad_options.Validate().ok());
  EXPECT_EQ(FreeSpaceCost(FreeSpaceScore()), 3.0);  // nothing tested
}

}  // namespace
}  // namespace mocap
