#include "mocap/tracking/tracker.h"
#include "mocap/tracking/sequence_tracker.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/core/rotation.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/energy/testing/energy_test_scene.h"
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/sequence.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// The body at `pose` rendered (noise-free) into every camera.
std::vector<RenderMaps> RenderAll(const BodyModel& body, const BodyPose& pose,
                                  const std::vector<Camera>& cameras) {
  auto renderer = energy_test::MakeBodyRenderer(body);
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(body, posed, &vertices);
  renderer->UpdateVertices(0, vertices);
  renderer->Commit();
  std::vector<RenderMaps> all(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    renderer->Render(cameras[c], RenderOptions(), &all[c]);
  }
  return all;
}

// Noise-free depth images (uint16 mm) of the body at `pose` in every camera.
std::vector<DepthImage> RenderDepths(const BodyModel& body, const BodyPose& pose,
                                     const std::vector<Camera>& cameras) {
  std::vector<DepthImage> depths;
  for (const RenderMaps& maps : RenderAll(body, pose, cameras)) depths.push_back(maps.depth_mm);
  return depths;
}

// Colour images of the body at `pose`: a 5 cm checkerboard over the rest-pose surface (so the
// texture moves with the body and has corners to track), grey background.
std::vector<ColorImage> RenderColors(const BodyModel& body, const BodyPose& pose,
                                     const std::vector<Camera>& cameras) {
  const std::vector<RenderMaps> all = RenderAll(body, pose, cameras);
  std::vector<ColorImage> colors;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const RenderMaps& maps = all[c];
    ColorImage image(cameras[c].intrinsics.width, cameras[c].intrinsics.height, Rgb8{90, 90, 90});
    for (int y = 0; y < image.height(); ++y) {
      for (int x = 0; x < image.width(); ++x) {
        const int triangle = maps.triangle(x, y);
        if (triangle < 0) continue;
        const Eigen::Vector2f uv = maps.barycentric(x, y);
        const Eigen::Vector3d rest =
            (1.0 - uv.x() - uv.y()) * body.rest_vertices.col(body.triangles(0, triangle)) +
            uv.x() * body.rest_vertices.col(body.triangles(1, triangle)) +
            uv.y() * body.rest_vertices.col(body.triangles(2, triangle));
        const Eigen::Vector3i cell = (rest / 0.05).array().floor().cast<int>();
        const uint8_t g = (cell.sum() & 1) ? 40 : 210;
        image(x, y) = Rgb8{g, g, g};
      }
    }
    colors.push_back(std::move(image));
  }
  return colors;
}

const TermSummary* FindTerm(const SolverSummary& summary, const std::string& name) {
  for (const TermSummary& term : summary.terms) {
    if (term.name == name) return &term;
  }
  return nullptr;
}

std::vector<Eigen::Vector3d> Sites(const BodyModel& body, const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  std::vector<Eigen::Vector3d> sites;
  for (const std::string& name : EvaluationJointNames()) {
    sites.push_back(posed.SitePosition(body.skeleton.sites()[body.skeleton.SiteIndex(name)]));
  }
  return sites;
}

// A wall wall_depth_m from each camera wherever its depth shows nothing (the body stands in
// front of it), and that wall as each camera's learned background.
std::vector<FloatImage> PutWallBehind(double wall_depth_m, std::vector<DepthImage>* depths) {
  std::vector<FloatImage> walls;
  for (DepthImage& depth : *depths) {
    walls.emplace_back(depth.width(), depth.height(), static_cast<float>(wall_depth_m));
    for (int y = 0; y < depth.height(); ++y) {
      for (int x = 0; x < depth.width(); ++x) {
        if (depth(x, y) == 0) depth(x, y) = static_cast<uint16_t>(1000 * wall_depth_m);
      }
    }
  }
  return walls;
}

double MeanError(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]).norm();
  return sum / a.size();
}

TEST(TrackerOptionsTest, Validates) {
  TrackerOptions options;
  EXPECT_TRUE(options.Validate().ok()) << options.Validate().message();
  options.terms.push_back({"no_such_term", 1.0});
  const Status status = options.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("no_such_term"), std::string::npos) << status.message();
  TrackerOptions bad_threads;
  bad_threads.threads = 0;
  EXPECT_FALSE(bad_threads.Validate().ok());
  TrackerOptions no_terms;
  no_terms.terms.clear();
  EXPECT_FALSE(no_terms.Validate().ok());
  TrackerOptions heading;
  heading.heading_check_frames = -1;
  EXPECT_FALSE(heading.Validate().ok());
  heading = TrackerOptions();
  heading.heading_clear_margin = heading.heading_switch_margin / 2;  // below the switch margin
  const Status margins = heading.Validate();
  ASSERT_FALSE(margins.ok());
  EXPECT_NE(margins.message().find("heading"), std::string::npos) << margins.message();
  heading = TrackerOptions();
  heading.detection_polish_solves = -1;
  EXPECT_FALSE(heading.Validate().ok());
  TrackerOptions poor_fit;
  poor_fit.poor_fit_redetect_interval = 0;
  EXPECT_FALSE(poor_fit.Validate().ok());
  poor_fit = TrackerOptions();
  poor_fit.poor_fit_redetect_below_ratio = 1.5;
  EXPECT_FALSE(poor_fit.Validate().ok());
}

TEST(TrackerTest, RejectsBadCalls) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  std::unique_ptr<Tracker> tracker_ptr;
  ASSERT_TRUE(Tracker::Create(body, cameras, TrackerOptions(), &tracker_ptr).ok());
  Tracker& tracker = *tracker_ptr;
  const std::vector<DepthImage> depths = RenderDepths(body, body.skeleton.RestPose(), cameras);
  TrackerFrameResult result;
  EXPECT_FALSE(tracker.Track(0.0, {&depths[0], &depths[1]}, &result).ok());  // not initialised
  tracker.Initialise(body.skeleton.RestPose());
  EXPECT_FALSE(tracker.Track(0.0, {&depths[0]}, &result).ok());  // one image for two cameras
  EXPECT_FALSE(tracker.SetBackground(0, FloatImage(10, 10, 0.0f)).ok());  // wrong size
  ASSERT_TRUE(tracker.Track(0.0, {&depths[0], &depths[1]}, &result).ok());
  EXPECT_FALSE(tracker.Track(0.0, {&depths[0], &depths[1]}, &result).ok());  // same time again
}

// From a perturbed start the tracker recovers the rendered pose, sees it with a high effective
// ratio and reports no failure, with one and with two cameras.
TEST(TrackerTest, RecoversRenderedPose) {
  const BodyModel& body = energy_test::SharedTestBody();
  std::mt19937 rng(7);
  const BodyPose truth = energy_test::RandomPose(body.skeleton, 0.25, &rng);
  BodyPose start = truth;
  start[0] += 0.03;
  start[2] -= 0.02;
  start[12] += 0.12;  // left shoulder flexion
  start[27] += 0.15;  // left knee flexion
  body.skeleton.ClampToLimits(&start);
  const std::vector<Eigen::Vector3d> true_sites = Sites(body, truth);
  const double start_error = MeanError(Sites(body, start), true_sites);

  for (int num_cameras : {1, 2}) {
    std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
    cameras.resize(num_cameras);
    const std::vector<DepthImage> depths = RenderDepths(body, truth, cameras);
    TrackerOptions options;
    options.solver.max_iterations = 20;
    std::unique_ptr<Tracker> tracker_ptr;
    ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker_ptr).ok());
    Tracker& tracker = *tracker_ptr;
    tracker.Initialise(start);
    std::vector<const DepthImage*> pointers;
    for (const DepthImage& depth : depths) pointers.push_back(&depth);
    TrackerFrameResult result;
    ASSERT_TRUE(tracker.Track(0.0, pointers, &result).ok());
    ASSERT_EQ(result.joints.size(), EvaluationJointNames().size());
    ASSERT_EQ(result.state.size(), tracker.layout().size());
    const double error = MeanError(result.joints, true_sites);
    EXPECT_LT(error, 0.5 * start_error) << num_cameras << " cameras, start " << start_error;
    EXPECT_LT(error, 0.015) << num_cameras << " cameras";
    ASSERT_EQ(result.effective_ratio.size(), static_cast<size_t>(num_cameras));
    for (double ratio : result.effective_ratio) EXPECT_GT(ratio, 0.8);
    EXPECT_FALSE(result.failure.failed) << result.failure.reason;
    EXPECT_GT(result.times.render, 0.0);
  }
}

// With an "rgb" term the tracker tracks features from the previous frame's colour image: none on
// the first frame after Initialise, some on the next; colour of the wrong size is an error.
TEST(TrackerTest, FeedsColourToTheRgbTerm) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  TrackerOptions options;
  options.terms.push_back({"rgb", 0.05});
  std::unique_ptr<Tracker> tracker_ptr;
  ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker_ptr).ok());
  Tracker& tracker = *tracker_ptr;
  EXPECT_TRUE(tracker.uses_color());
  std::mt19937 rng(3);
  const BodyPose first = energy_test::RandomPose(body.skeleton, 0.2, &rng);
  BodyPose second = first;
  second[0] += 0.02;
  second[12] += 0.05;
  body.skeleton.ClampToLimits(&second);
  const std::vector<DepthImage> depths0 = RenderDepths(body, first, cameras);
  const std::vector<DepthImage> depths1 = RenderDepths(body, second, cameras);
  const std::vector<ColorImage> colors0 = RenderColors(body, first, cameras);
  const std::vector<ColorImage> colors1 = RenderColors(body, second, cameras);
  tracker.Initialise(first);
  TrackerFrameResult result;
  ASSERT_TRUE(
      tracker.Track(0.0, {&depths0[0], &depths0[1]}, {&colors0[0], &colors0[1]}, &result).ok());
  const TermSummary* rgb = FindTerm(result.solver, "rgb");
  ASSERT_NE(rgb, nullptr);
  EXPECT_EQ(rgb->residuals, 0);  // no previous colour yet
  ASSERT_TRUE(
      tracker.Track(1.0 / 30, {&depths1[0], &depths1[1]}, {&colors1[0], &colors1[1]}, &result)
          .ok());
  rgb = FindTerm(result.solver, "rgb");
  ASSERT_NE(rgb, nullptr);
  EXPECT_GT(rgb->residuals, 40);  // two per feature, both cameras
  const double error = MeanError(result.joints, Sites(body, second));
  EXPECT_LT(error, 0.01);

  const ColorImage small(10, 10, Rgb8{});
  const Status status =
      tracker.Track(2.0 / 30, {&depths1[0], &depths1[1]}, {&small, nullptr}, &result);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("colour image is 10x10"), std::string::npos) << status.message();
  // Without an rgb term colour is not needed.
  std::unique_ptr<Tracker> depth_only_ptr;
  ASSERT_TRUE(Tracker::Create(body, cameras, TrackerOptions(), &depth_only_ptr).ok());
  Tracker& depth_only = *depth_only_ptr;
  EXPECT_FALSE(depth_only.uses_color());
}

// Issue 12: the observed left arm hangs by the side while the tracked one starts swung up and
// forward, off the person: the arm's distal parts are seen through (the wall behind them is in
// view), so the limb is lost although the whole-body ratio stays high. Without the limb search
// the solver does not bring it back; with it the arm is searched for alone and found.
// The partner limb mirrored across the template's sagittal plane (x = 0 at rest): every joint
// of the limb lands at its partner's mirror image, for arms and legs, with all their DoFs off
// rest (a wrong sign on a twist moves the wrist by centimetres).
TEST(LimbCheckTest, MirrorPartnerLimbGivesTheMirrorImage) {
  const Skeleton& skeleton = energy_test::SharedTestBody().skeleton;
  BodyPose pose = skeleton.RestPose();
  const double arm[] = {0.7, 0.4, 0.5, 1.1, 0.3, 0.4};    // shoulder 3, elbow 2, wrist 1
  const double leg[] = {0.6, 0.2, 0.3, 0.9, 0.15, -0.3};  // hip 3, knee 2, ankle 1
  int first = 0, count = 0;
  LimbDofs(Limb::kRightArm, &first, &count);
  for (int k = 0; k < count; ++k) pose[first + k] = arm[k];
  LimbDofs(Limb::kRightLeg, &first, &count);
  for (int k = 0; k < count; ++k) pose[first + k] = leg[k];
  skeleton.ClampToLimits(&pose);
  ASSERT_TRUE(skeleton.WithinLimits(pose));
  MirrorPartnerLimb(skeleton, Limb::kLeftArm, &pose);
  MirrorPartnerLimb(skeleton, Limb::kLeftLeg, &pose);
  PosedSkeleton posed;
  posed.Compute(skeleton, pose);
  const Eigen::Vector3d centre = posed.joint_position(Part::kPelvis);
  auto mirrored = [&](Part part) {
    Eigen::Vector3d p = posed.joint_position(part);
    p.x() = 2.0 * centre.x() - p.x();
    return p;
  };
  const std::pair<Part, Part> pairs[] = {{Part::kLeftForearm, Part::kRightForearm},
                                         {Part::kLeftHand, Part::kRightHand},
                                         {Part::kLeftShank, Part::kRightShank},
                                         {Part::kLeftFoot, Part::kRightFoot}};
  for (const auto& [left, right] : pairs) {
    EXPECT_LT((posed.joint_position(left) - mirrored(right)).norm(), 1e-3) << PartName(left);
  }
  // The far end of the hand and foot (their sites) too: the wrist and ankle DoFs.
  for (const Site& site : skeleton.sites()) {
    if (site.part != Part::kRightHand && site.part != Part::kRightFoot) continue;
    const Part left = site.part == Part::kRightHand ? Part::kLeftHand : Part::kLeftFoot;
    Eigen::Vector3d rest = site.rest_position;
    rest.x() = 2.0 * skeleton.rest_joint_centre(Part::kPelvis).x() - rest.x();
    Eigen::Vector3d image = posed.SitePosition(site);
    image.x() = 2.0 * centre.x() - image.x();
    EXPECT_LT((posed.world_from_rest(left) * rest - image).norm(), 1e-3) << site.name;
  }
  EXPECT_EQ(PartnerLimb(Limb::kLeftArm), Limb::kRightArm);
  EXPECT_EQ(PartnerLimb(Limb::kRightLeg), Limb::kLeftLeg);
}

// The limb search's acceptance rules, each on its own and at its edge: the limb's own gain
// (exclusive share up, free share down) with the views explained no worse; a smaller gain with
// the views better explained; no loss with the views much better explained (a tenth more: the
// robustness bench's MakeHuman woman, both hands lost together); never a limb seen through.
TEST(LimbCheckTest, ACandidateIsBetterByItsOwnEvidenceOrByTheViews) {
  const LimbSearchOptions options;
  const double max_free = LimbCheckOptions().max_free_fraction;
  LimbFit tracked;
  tracked.ratio = 0.65;
  tracked.exclusive = 0.44;
  tracked.free = 0.14;
  tracked.distal_free = 0.2;
  // A candidate with gain `gain` (all in the exclusive share) and the ratio up by `rise`.
  auto candidate = [&](double gain, double rise) {
    LimbFit fit = tracked;
    fit.exclusive += gain;
    fit.ratio += rise;
    return fit;
  };
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, tracked));
  // A large gain, the views explained as well, or a little worse.
  EXPECT_TRUE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.3, 0.0)));
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.3, -0.005)));
  // The free share counts as the exclusive one does, with its sign turned.
  LimbFit seen_less = tracked;
  seen_less.free -= 0.3;
  EXPECT_TRUE(LimbCandidateIsBetter(options, max_free, tracked, seen_less));
  // A smaller gain needs the views better explained.
  EXPECT_TRUE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.15, 0.03)));
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.15, 0.01)));
  // No gain needs the views much better explained, and no loss of the limb's own evidence.
  EXPECT_TRUE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.05, 0.2)));
  EXPECT_TRUE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.0, 0.12)));
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, candidate(0.05, 0.08)));
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, candidate(-0.02, 0.3)));
  LimbSearchOptions without_views = options;
  without_views.large_ratio_gain = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(without_views.Validate().ok());
  EXPECT_FALSE(LimbCandidateIsBetter(without_views, max_free, tracked, candidate(0.05, 0.2)));
  EXPECT_TRUE(LimbCandidateIsBetter(without_views, max_free, tracked, candidate(0.3, 0.0)));
  // A candidate whose distal parts are seen through is never better.
  LimbFit lost = candidate(0.5, 0.3);
  lost.distal_free = max_free;
  EXPECT_FALSE(LimbCandidateIsBetter(options, max_free, tracked, lost));
  LimbSearchOptions negative = options;
  negative.large_ratio_gain = -0.1;
  EXPECT_FALSE(negative.Validate().ok());
}

// A hand or foot turned over about its forearm or shank: the joints stay where they are (the
// twist is about the segment's own axis), the rest of the hand or foot moves, and turning it
// over again gives the pose back.
TEST(LimbCheckTest, FlipLimbEndTurnsTheEndOverAboutItsSegment) {
  const Skeleton& skeleton = energy_test::SharedTestBody().skeleton;
  BodyPose pose = skeleton.RestPose();
  pose[skeleton.DofIndex("right_shoulder_flexion")] = 0.8;
  pose[skeleton.DofIndex("right_elbow_flexion")] = 1.2;
  pose[skeleton.DofIndex("right_elbow_twist")] = 0.4;
  pose[skeleton.DofIndex("right_wrist_flexion")] = 0.5;
  pose[skeleton.DofIndex("left_knee_flexion")] = 0.9;
  pose[skeleton.DofIndex("left_knee_twist")] = 0.2;
  pose[skeleton.DofIndex("left_ankle_flexion")] = 0.3;
  skeleton.ClampToLimits(&pose);
  ASSERT_TRUE(skeleton.WithinLimits(pose));
  for (const auto& [limb, end] :
       {std::pair{Limb::kRightArm, Part::kRightHand}, std::pair{Limb::kLeftLeg, Part::kLeftFoot}}) {
    SCOPED_TRACE(LimbName(limb));
    BodyPose flipped = pose;
    FlipLimbEnd(skeleton, limb, &flipped);
    int first = 0, count = 0;
    LimbDofs(limb, &first, &count);
    EXPECT_DOUBLE_EQ(flipped[first + 4], -pose[first + 4]);
    EXPECT_DOUBLE_EQ(flipped[first + 5], -pose[first + 5]);
    for (int k = 0; k < kNumBodyDofs; ++k) {
      if (k != first + 4 && k != first + 5) {
        EXPECT_EQ(flipped[k], pose[k]) << k;
      }
    }
    PosedSkeleton before, after;
    before.Compute(skeleton, pose);
    after.Compute(skeleton, flipped);
    for (Part part : LimbParts(limb)) {
      EXPECT_LT((after.joint_position(part) - before.joint_position(part)).norm(), 1e-9)
          << PartName(part);
    }
    // A point of the hand or foot off the joint (a finger tip, a toe) moves.
    const Eigen::Vector3d point =
        skeleton.rest_joint_centre(end) + Eigen::Vector3d(0.05, -0.05, 0.05);
    EXPECT_GT((after.world_from_rest(end) * point - before.world_from_rest(end) * point).norm(),
              0.02);
    FlipLimbEnd(skeleton, limb, &flipped);
    EXPECT_EQ(flipped, pose);
  }
}

// The rest pose with the left elbow a little bent: the arm the lost-limb tests lose and find.
BodyPose LeftElbowBent(const Skeleton& skeleton) {
  BodyPose pose = skeleton.RestPose();
  pose[skeleton.DofIndex("left_elbow_flexion")] = 0.3;
  skeleton.ClampToLimits(&pose);
  return pose;
}

TEST(TrackerTest, FindsALostArmAlone) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const Skeleton& skeleton = body.skeleton;
  const BodyPose truth = LeftElbowBent(skeleton);

  // The person in front of a wall 1.5 m behind them; the wall is the learned background.
  std::vector<DepthImage> depths = RenderDepths(body, truth, cameras);
  const std::vector<FloatImage> walls = PutWallBehind(4.0, &depths);  // cameras 2.5 m away
  const std::vector<Eigen::Vector3d> true_sites = Sites(body, truth);
  const std::vector<std::string>& names = EvaluationJointNames();
  const int left_wrist = EvaluationJointIndex("left_wrist");
  ASSERT_GE(left_wrist, 0);
  auto has = [](const std::vector<Limb>& limbs, Limb limb) {
    return std::find(limbs.begin(), limbs.end(), limb) != limbs.end();
  };

  // Shoulder flexion and abduction added to the truth: up and forward, out sideways, up and in.
  const double starts[][2] = {{1.5, 0.0}, {0.0, 1.5}, {2.0, -0.5}};
  for (const auto& offset : starts) {
    BodyPose start = truth;
    start[skeleton.DofIndex("left_shoulder_flexion")] += offset[0];
    start[skeleton.DofIndex("left_shoulder_abduction")] += offset[1];
    skeleton.ClampToLimits(&start);
    for (bool search : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "start +" << offset[0] << " flexion +" << offset[1]
                                        << " abduction, limb search " << search);
      TrackerOptions options;
      options.limb_search.enabled = search;
      options.limb_search.global.refine_passes = 2;  // coarse to fine
      std::unique_ptr<Tracker> tracker;
      ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker).ok());
      for (int c = 0; c < 2; ++c) ASSERT_TRUE(tracker->SetBackground(c, walls[c]).ok());
      tracker->Initialise(start);
      TrackerFrameResult result;
      ASSERT_TRUE(tracker->Track(0.0, {&depths[0], &depths[1]}, &result).ok());
      const double wrist_error = (result.joints[left_wrist] - true_sites[left_wrist]).norm();
      const int right_wrist = EvaluationJointIndex("right_wrist");
      ASSERT_EQ(result.joint_confidence.size(), names.size());
      if (!search) {
        // The solver alone leaves the arm off the person, and the check says so; so does the
        // wrist's confidence.
        EXPECT_GT(wrist_error, 0.3);
        EXPECT_LT(result.joint_confidence[left_wrist], 0.3);
        EXPECT_GT(result.joint_confidence[right_wrist], 0.7);
        EXPECT_TRUE(has(result.lost_limbs, Limb::kLeftArm));
        EXPECT_TRUE(result.searched_limbs.empty());
      } else {
        EXPECT_LT(wrist_error, 0.03);
        EXPECT_GT(result.joint_confidence[left_wrist], 0.5);
        EXPECT_TRUE(has(result.searched_limbs, Limb::kLeftArm));
        EXPECT_TRUE(has(result.recovered_limbs, Limb::kLeftArm));
        EXPECT_TRUE(result.lost_limbs.empty());
        EXPECT_LT(MeanError(result.joints, true_sites), 0.01);
        EXPECT_FALSE(result.failure.failed) << result.failure.reason;
      }
    }
  }
}

// A person walking sideways drops their raised arm in one frame: the solver cannot follow it and
// the limb search finds it. The next frame's prediction keeps the walk (the rest of the body's
// velocity) and holds the recovered arm where it was found; a history restarted at the recovery
// predicted "stay here" for the whole body.
TEST(TrackerTest, ALimbRecoveryKeepsTheRestOfTheBodysMotion) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const Skeleton& skeleton = body.skeleton;
  const BodyPose down = LeftElbowBent(skeleton);
  BodyPose up = down;
  up[skeleton.DofIndex("left_shoulder_flexion")] += 1.5;
  skeleton.ClampToLimits(&up);
  const double step_m = 0.04;  // sideways per frame
  const int drop_frame = 3;

  TrackerOptions options;
  ASSERT_EQ(options.temporal, TemporalModel::kLinear);
  options.limb_search.global.refine_passes = 2;
  std::unique_ptr<Tracker> tracker;
  ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker).ok());
  auto at = [&](int frame) {
    BodyPose pose = frame < drop_frame ? up : down;
    pose[0] += step_m * frame;
    return pose;
  };
  TrackerFrameResult result;
  Eigen::VectorXd recovered_state;
  for (int frame = 0; frame <= drop_frame + 1; ++frame) {
    SCOPED_TRACE(::testing::Message() << "frame " << frame);
    std::vector<DepthImage> depths = RenderDepths(body, at(frame), cameras);
    const std::vector<FloatImage> walls = PutWallBehind(4.0, &depths);
    if (frame == 0) {
      for (int c = 0; c < 2; ++c) ASSERT_TRUE(tracker->SetBackground(c, walls[c]).ok());
      tracker->Initialise(at(0));
    }
    ASSERT_TRUE(tracker->Track(frame / 30.0, {&depths[0], &depths[1]}, &result).ok());
    ASSERT_FALSE(result.failure.failed) << result.failure.reason;
    EXPECT_LT(MeanError(result.joints, Sites(body, at(frame))), 0.01);
    if (frame < drop_frame) {
      EXPECT_TRUE(result.recovered_limbs.empty());
    }
    if (frame == drop_frame) {
      ASSERT_EQ(result.recovered_limbs, std::vector<Limb>{Limb::kLeftArm});
      recovered_state = result.state;
    }
  }
  // The frame after the recovery starts a step further along the walk ...
  ASSERT_EQ(result.start_state.size(), recovered_state.size());
  EXPECT_NEAR(result.start_state[0] - recovered_state[0], step_m, 0.01);
  // ... with the recovered arm where it was found, not extrapolated from where it was lost.
  int first = 0, count = 0;
  LimbDofs(Limb::kLeftArm, &first, &count);
  EXPECT_LT((result.start_state.segment(first, count) - recovered_state.segment(first, count))
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
}

// A body lost in a fast turn: the tracked state faces a quarter turn away from the person, and
// the fit explains less than half of the views while each camera stays above the failure
// detector's 15 %. The turn search solves the tracked body turned about its pelvis and keeps the
// turn that explains the views; without it the solver stays near the tracked heading.
TEST(TrackerTest, TurnSearchFollowsABodyThatTurnedAway) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const Skeleton& skeleton = body.skeleton;
  // Arms reaching forward, so that front and back differ in depth.
  BodyPose facing = skeleton.RestPose();
  facing[skeleton.DofIndex("left_shoulder_flexion")] = 1.0;
  facing[skeleton.DofIndex("right_shoulder_flexion")] = 0.6;
  facing[skeleton.DofIndex("right_elbow_flexion")] = 0.8;
  skeleton.ClampToLimits(&facing);
  BodyPose truth = facing;
  truth.segment<3>(3) = VectorFromRotation(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()) *
                                           RotationFromVector(facing.segment<3>(3)));
  std::vector<DepthImage> depths = RenderDepths(body, truth, cameras);
  const std::vector<FloatImage> walls = PutWallBehind(4.0, &depths);
  const std::vector<Eigen::Vector3d> true_sites = Sites(body, truth);
  for (bool search : {false, true}) {
    SCOPED_TRACE(::testing::Message() << "turn search " << search);
    TrackerOptions options;
    if (!search) options.turn_search_angles.clear();
    std::unique_ptr<Tracker> tracker;
    ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker).ok());
    for (int c = 0; c < 2; ++c) ASSERT_TRUE(tracker->SetBackground(c, walls[c]).ok());
    tracker->Initialise(facing);
    TrackerFrameResult result;
    ASSERT_TRUE(tracker->Track(0.0, {&depths[0], &depths[1]}, &result).ok());
    const double error = MeanError(result.joints, true_sites);
    std::printf("turn search %d: %.1f mm mean joint error, mean effective ratio %.2f\n", search,
                1000 * error, (result.effective_ratio[0] + result.effective_ratio[1]) / 2);
    EXPECT_FALSE(result.failure.failed) << result.failure.reason;
    EXPECT_EQ(result.turn_searched, search);
    EXPECT_EQ(result.heading_switched, search);
    if (search) {
      EXPECT_LT(error, 0.02);
    } else {
      EXPECT_GT(error, 0.1);
    }
  }
}

// The heading check: a body started facing away, with the true heading as its rival, is
// switched to the rival within heading_check_frames; started right with the facing-away rival,
// it stays; without the check, the facing-away start is kept (and is wrong).
// Both hands held together in front of the chest, the left arm started hanging by the side (a
// detection's typical miss): the grids around the hanging arm and over the whole range do not
// find it in one frame, the right arm mirrored does.
TEST(TrackerTest, FindsALostArmByItsPartnerMirrored) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const Skeleton& skeleton = body.skeleton;
  BodyPose truth = skeleton.RestPose();
  for (const char* side : {"left", "right"}) {
    const std::string prefix = side;
    truth[skeleton.DofIndex(prefix + "_shoulder_flexion")] = 1.2;
    truth[skeleton.DofIndex(prefix + "_shoulder_abduction")] = -0.35;
    truth[skeleton.DofIndex(prefix + "_elbow_flexion")] = 0.9;
  }
  skeleton.ClampToLimits(&truth);
  std::vector<DepthImage> depths = RenderDepths(body, truth, cameras);
  const std::vector<FloatImage> walls = PutWallBehind(4.0, &depths);
  const std::vector<Eigen::Vector3d> true_sites = Sites(body, truth);
  const int left_wrist = EvaluationJointIndex("left_wrist");
  ASSERT_GE(left_wrist, 0);
  BodyPose start = truth;
  for (const char* dof :
       {"left_shoulder_flexion", "left_shoulder_abduction", "left_elbow_flexion"}) {
    start[skeleton.DofIndex(dof)] = skeleton.RestPose()[skeleton.DofIndex(dof)];
  }
  for (bool mirror : {false, true}) {
    SCOPED_TRACE(::testing::Message() << "mirrored candidate " << mirror);
    TrackerOptions options;
    options.limb_search.mirror_candidate = mirror;
    std::unique_ptr<Tracker> tracker;
    ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker).ok());
    for (int c = 0; c < 2; ++c) ASSERT_TRUE(tracker->SetBackground(c, walls[c]).ok());
    tracker->Initialise(start);
    TrackerFrameResult result;
    ASSERT_TRUE(tracker->Track(0.0, {&depths[0], &depths[1]}, &result).ok());
    const double wrist_error = (result.joints[left_wrist] - true_sites[left_wrist]).norm();
    std::printf("mirrored candidate %d: left wrist %.1f mm off\n", mirror, 1000 * wrist_error);
    if (mirror) {
      EXPECT_LT(wrist_error, 0.03);
    } else {
      EXPECT_GT(wrist_error, 0.1);
    }
  }
}

TEST(TrackerTest, HeadingCheckSwitchesToTheRivalThatExplainsTheViews) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const Skeleton& skeleton = body.skeleton;
  // An asymmetric pose (one elbow bent, the other arm out, one knee bent), its elbow moving.
  const int num_frames = 8;
  std::vector<BodyPose> truths;
  std::vector<std::vector<DepthImage>> depths;
  for (int i = 0; i < num_frames; ++i) {
    BodyPose truth = skeleton.RestPose();
    truth[skeleton.DofIndex("left_elbow_flexion")] = 1.0 + 0.03 * i;
    truth[skeleton.DofIndex("right_shoulder_abduction")] = 0.9;
    truth[skeleton.DofIndex("left_knee_flexion")] = 0.5;
    skeleton.ClampToLimits(&truth);
    truths.push_back(truth);
    depths.push_back(RenderDepths(body, truth, cameras));
  }
  BodyPose near = truths[0];
  near[0] += 0.02;
  near[skeleton.DofIndex("left_elbow_flexion")] -= 0.1;
  // The same pose turned half round about the vertical through the pelvis.
  BodyPose away = near;
  const double angle = near.segment<3>(3).norm();
  const Eigen::Matrix3d root =
      angle > 0.0 ? Eigen::AngleAxisd(angle, near.segment<3>(3) / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
  const Eigen::AngleAxisd turned(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()) * root);
  away.segment<3>(3) = turned.angle() * turned.axis();

  struct Case {
    const char* name;
    int check_frames;
    const BodyPose* start;
    const BodyPose* rival;
    bool switches;
  };
  const Case cases[] = {{"away, rival right", 5, &away, &near, true},
                        {"right, rival away", 5, &near, &away, false},
                        {"away, no check", 0, &away, &near, false}};
  for (const Case& test : cases) {
    SCOPED_TRACE(test.name);
    TrackerOptions options;
    options.heading_check_frames = test.check_frames;
    // The check alone: the turn search would also find the half turn (a body facing away
    // explains less than half of the views; TurnSearchFollowsABodyThatTurnedAway).
    options.turn_search_angles.clear();
    std::unique_ptr<Tracker> tracker;
    ASSERT_TRUE(Tracker::Create(body, cameras, options, &tracker).ok());
    tracker->Initialise(*test.start, *test.rival);
    int switches = 0, checked = 0;
    double last_error = 0.0;
    for (int i = 0; i < num_frames; ++i) {
      TrackerFrameResult result;
      ASSERT_TRUE(tracker->Track(i / 30.0, {&depths[i][0], &depths[i][1]}, &result).ok());
      switches += result.heading_switched;
      checked += result.heading_checked;
      last_error = MeanError(result.joints, Sites(body, truths[i]));
    }
    EXPECT_EQ(switches, test.switches ? 1 : 0);
    if (test.check_frames == 0) {
      EXPECT_EQ(checked, 0);
      EXPECT_GT(last_error, 0.1);  // facing away: left and right swapped
    } else {
      EXPECT_GE(checked, std::min(options.heading_early_frames, test.check_frames));
      EXPECT_LE(checked, test.check_frames);
      EXPECT_LT(last_error, 0.02);
    }
  }
}

// A detector that proposes the poses it was given, one per call in turn (the last from then
// on), and counts its calls.
class FixedPoseDetector : public PoseDetector {
 public:
  explicit FixedPoseDetector(std::vector<BodyPose> poses) : poses_(std::move(poses)) {}
  Status Detect(const std::vector<Camera>& /*cameras*/,
                const std::vector<const FloatImage*>& /*depths*/,
                const std::vector<const LabelImage*>& /*foregrounds*/,
                PoseDetection* detection) override {
    *detection = PoseDetection();
    detection->candidates = {poses_[std::min<size_t>(calls_, poses_.size() - 1)]};
    detection->costs = {0.0};
    ++calls_;
    return Status::Ok();
  }
  int calls() const { return calls_; }

 private:
  std::vector<BodyPose> poses_;
  int calls_ = 0;
};

// A still, asymmetric pose (one elbow bent, the other arm out, one knee bent), rendered into
// both cameras for `frames` frames; `near` is a detection of it a little off.
struct StillScene {
  explicit StillScene(int frames) {
    const Skeleton& skeleton = body.skeleton;
    truth = skeleton.RestPose();
    truth[skeleton.DofIndex("left_elbow_flexion")] = 1.0;
    truth[skeleton.DofIndex("right_shoulder_abduction")] = 0.9;
    truth[skeleton.DofIndex("left_knee_flexion")] = 0.5;
    skeleton.ClampToLimits(&truth);
    near = truth;
    near[0] += 0.02;
    near[skeleton.DofIndex("left_elbow_flexion")] -= 0.1;
    depths.assign(frames, RenderDepths(body, truth, cameras));
  }
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  BodyPose truth, near;
  std::vector<std::vector<DepthImage>> depths;
};

// After a detection whose views stay below min_detected_ratio the detector runs again, for at
// most redetect_frames frames counted from that detection: re-detections do not restart the
// count (they did, and a track whose views never reached the ratio was re-detected on every
// frame of a bench cell).
TEST(TrackerTest, ReDetectionsStopRedetectFramesAfterTheDetection) {
  StillScene scene(8);
  TrackerOptions options;
  options.min_detected_ratio = 1.0;  // no fit reaches it: every frame asks for another
  options.redetect_frames = 3;
  options.track_competes_with_detection = false;  // every re-detection re-initialises
  std::unique_ptr<Tracker> tracker;
  ASSERT_TRUE(Tracker::Create(scene.body, scene.cameras, options, &tracker).ok());
  FixedPoseDetector detector({scene.near});
  tracker->SetDetector(&detector);
  std::vector<int> detected;
  for (int i = 0; i < 8; ++i) {
    TrackerFrameResult result;
    ASSERT_TRUE(tracker->Track(i / 30.0, {&scene.depths[i][0], &scene.depths[i][1]}, &result).ok());
    if (result.detected) detected.push_back(i);
    EXPECT_LT(MeanError(result.joints, Sites(scene.body, scene.truth)), 0.02) << "frame " << i;
  }
  EXPECT_EQ(detected, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(detector.calls(), 4);
}

// A re-initialisation of a tracked body solves the track's prediction too, and a detection
// replaces the track only when it explains more of the views. Here the re-detections propose
// the body a quarter turn away: with the track competing it stays right; without, the frame
// starts from the wrong detection and stays wrong (the turn search and the heading check, which
// would find the turn, are off).
TEST(TrackerTest, AReDetectionReplacesTheTrackOnlyWhenItExplainsMore) {
  StillScene scene(4);
  BodyPose away = scene.near;
  const Eigen::AngleAxisd turned(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()) *
                                 RotationFromVector(scene.near.segment<3>(3)));
  away.segment<3>(3) = turned.angle() * turned.axis();
  const std::vector<Eigen::Vector3d> true_sites = Sites(scene.body, scene.truth);
  for (bool competes : {true, false}) {
    SCOPED_TRACE(::testing::Message() << "track competes " << competes);
    TrackerOptions options;
    options.min_detected_ratio = 1.0;
    options.redetect_frames = 3;
    options.track_competes_with_detection = competes;
    options.turn_search_angles.clear();
    options.heading_check_frames = 0;
    std::unique_ptr<Tracker> tracker;
    ASSERT_TRUE(Tracker::Create(scene.body, scene.cameras, options, &tracker).ok());
    FixedPoseDetector detector({scene.near, away});
    tracker->SetDetector(&detector);
    int detected = 0, kept = 0;
    double error = 0.0;
    for (int i = 0; i < 4; ++i) {
      TrackerFrameResult result;
      ASSERT_TRUE(
          tracker->Track(i / 30.0, {&scene.depths[i][0], &scene.depths[i][1]}, &result).ok());
      EXPECT_FALSE(result.detected && result.detection_kept_track);
      detected += result.detected;
      kept += result.detection_kept_track;
      error = MeanError(result.joints, true_sites);
      std::printf("track competes %d, frame %d: %.1f mm, detected %d, kept the track %d\n",
                  competes, i, 1000 * error, result.detected, result.detection_kept_track);
    }
    EXPECT_EQ(detector.calls(), 4);
    if (competes) {
      EXPECT_EQ(detected, 1);  // the start only
      EXPECT_EQ(kept, 3);
      EXPECT_LT(error, 0.02);
    } else {
      EXPECT_EQ(detected, 4);
      EXPECT_EQ(kept, 0);
      EXPECT_GT(error, 0.1);
    }
  }
}

// A track that explains the views poorly without failing (started a quarter turn away, with the
// turn search and the heading check off) asks the detector again, at most once in
// poor_fit_redetect_interval frames; the track competes, so a detector that proposes only the
// wrong pose again changes nothing. Without the rule the track stays a quarter turn off.
TEST(TrackerTest, APoorFitAsksTheDetectorAgain) {
  const int frames = 14;
  StillScene scene(frames);
  BodyPose away = scene.near;
  const Eigen::AngleAxisd turned(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()) *
                                 RotationFromVector(scene.near.segment<3>(3)));
  away.segment<3>(3) = turned.angle() * turned.axis();
  const std::vector<Eigen::Vector3d> true_sites = Sites(scene.body, scene.truth);
  struct Case {
    double below_ratio;
    std::vector<BodyPose> detections;
    std::vector<int> detector_frames;  // the frames that ran the detector
    bool right_at_the_end;
  };
  const std::vector<Case> cases = {
      {0.5, {away, scene.near}, {0, 1}, true},  // found again on the next frame
      {0.0, {away, scene.near}, {0}, false},    // off: the start is tracked as it is
      {0.5, {away}, {0, 1, 5, 9, 13}, false},   // nothing better: every 4th frame asks
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message() << "below ratio " << c.below_ratio << ", "
                                      << c.detections.size() << " detections");
    TrackerOptions options;
    options.min_detected_ratio = 0.0;  // no re-detection window after the start
    options.poor_fit_redetect_below_ratio = c.below_ratio;
    options.poor_fit_redetect_interval = 4;
    options.turn_search_angles.clear();
    options.heading_check_frames = 0;
    std::unique_ptr<Tracker> tracker;
    ASSERT_TRUE(Tracker::Create(scene.body, scene.cameras, options, &tracker).ok());
    FixedPoseDetector detector(c.detections);
    tracker->SetDetector(&detector);
    std::vector<int> detector_frames;
    double error = 0.0, ratio = 0.0;
    for (int i = 0; i < frames; ++i) {
      const int calls = detector.calls();
      TrackerFrameResult result;
      ASSERT_TRUE(
          tracker->Track(i / 30.0, {&scene.depths[i][0], &scene.depths[i][1]}, &result).ok());
      if (detector.calls() > calls) detector_frames.push_back(i);
      EXPECT_FALSE(result.failure.failed) << "frame " << i;
      error = MeanError(result.joints, true_sites);
      ratio = 0.0;
      for (double r : result.effective_ratio) ratio += r / result.effective_ratio.size();
    }
    EXPECT_EQ(detector_frames, c.detector_frames);
    if (c.right_at_the_end) {
      EXPECT_LT(error, 0.02);
      EXPECT_GT(ratio, 0.5);
    } else {
      EXPECT_GT(error, 0.1);
      EXPECT_LT(ratio, 0.5);
    }
  }
}

// A detector that proposes all its poses at once.
class AllPosesDetector : public PoseDetector {
 public:
  explicit AllPosesDetector(std::vector<BodyPose> poses) : poses_(std::move(poses)) {}
  Status Detect(const std::vector<Camera>& /*cameras*/,
                const std::vector<const FloatImage*>& /*depths*/,
                const std::vector<const LabelImage*>& /*foregrounds*/,
                PoseDetection* detection) override {
    *detection = PoseDetection();
    detection->candidates = poses_;
    detection->costs.assign(poses_.size(), 0.0);
    return Status::Ok();
  }

 private:
  std::vector<BodyPose> poses_;
};

// With two threads the detection's candidates are solved two at a time (the second of each pair
// in a copy of the solver's state); the chosen start and every frame after it are the same bit
// for bit as with one thread, for an odd and an even number of candidates.
TEST(TrackerTest, DetectionCandidatesSolvedInParallelGiveTheSameResults) {
  StillScene scene(3);
  BodyPose away = scene.near, other = scene.near;
  const Eigen::AngleAxisd turned(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()) *
                                 RotationFromVector(scene.near.segment<3>(3)));
  away.segment<3>(3) = turned.angle() * turned.axis();
  other.head<3>() += Eigen::Vector3d(0.1, 0.0, -0.05);
  for (int count : {2, 3}) {
    std::vector<BodyPose> poses = {away, scene.near, other};
    poses.resize(count);
    std::vector<std::vector<Eigen::VectorXd>> states(2);
    for (int threads : {1, 2}) {
      TrackerOptions options;
      options.threads = threads;
      options.detection_candidates = count;
      options.turn_search_angles.clear();
      std::unique_ptr<Tracker> tracker;
      ASSERT_TRUE(Tracker::Create(scene.body, scene.cameras, options, &tracker).ok());
      AllPosesDetector detector(poses);
      tracker->SetDetector(&detector);
      for (int i = 0; i < 3; ++i) {
        TrackerFrameResult result;
        ASSERT_TRUE(
            tracker->Track(i / 30.0, {&scene.depths[i][0], &scene.depths[i][1]}, &result).ok());
        if (i == 0) {
          EXPECT_TRUE(result.detected);
          EXPECT_EQ(result.detection_candidates, count);
        }
        states[threads - 1].push_back(result.state);
      }
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(states[0][i], states[1][i]) << count << " candidates, frame " << i;
    }
  }
}

// Issue 15: a camera whose frames.csv holds only its header gave "background of camera cam0 is
// 0x0" from the tracker; learning its background says what is wrong and where.
TEST(LearnBackgroundsTest, ACameraWithoutFramesIsAnErrorNamingItsFramesCsv) {
  CameraRig rig;
  for (const char* name : {"cam0", "cam1"}) {
    RigCamera camera;
    camera.camera.name = name;
    camera.camera.intrinsics.width = 8;
    camera.camera.intrinsics.height = 6;
    camera.camera.intrinsics.fx = camera.camera.intrinsics.fy = 8;
    camera.camera.intrinsics.cx = 3.5;
    camera.camera.intrinsics.cy = 2.5;
    rig.cameras.push_back(camera);
  }
  const std::string dir = JoinPath(testing::MakeTempDir("learn_backgrounds"), "seq");
  SequenceWriter writer;
  ASSERT_TRUE(writer.Open(dir, rig).ok());
  ASSERT_TRUE(writer.AddFrame(1, 0, 0, DepthImage(8, 6, 1500)).ok());
  ASSERT_TRUE(writer.Close().ok());
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  std::vector<FloatImage> backgrounds;
  EXPECT_EQ(LearnBackgrounds(&source, {0, 1}, BackgroundModelOptions(), &backgrounds).message(),
            JoinPath(dir, "cam0/frames.csv") +
                ": camera 'cam0' has no frames (the file holds only its header)");
  ASSERT_TRUE(LearnBackgrounds(&source, {1}, BackgroundModelOptions(), &backgrounds).ok());
  ASSERT_EQ(backgrounds.size(), 1u);
  EXPECT_EQ(backgrounds[0].width(), 8);
}

}  // namespace
}  // namespace mocap
