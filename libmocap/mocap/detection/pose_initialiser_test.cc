#include "mocap/detection/pose_initialiser.h"

#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/detection/part_forest.h"
#include "mocap/detection/testing/detection_test_scene.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"

namespace mocap {
namespace {

using detection_test::RandomPose;
using detection_test::Scene;
using detection_test::SharedBody;
using detection_test::TwoCameras;

// Mean distance of the 15 evaluation joints (skeleton sites) between two poses.
double MeanJointError(const Skeleton& skeleton, const BodyPose& a, const BodyPose& b) {
  PosedSkeleton posed_a, posed_b;
  posed_a.Compute(skeleton, a);
  posed_b.Compute(skeleton, b);
  double sum = 0;
  int count = 0;
  for (const std::string& name : EvaluationJointNames()) {
    const int index = skeleton.SiteIndex(name);
    EXPECT_GE(index, 0) << name;
    if (index < 0) continue;
    const Site& site = skeleton.sites()[index];
    sum += (posed_a.SitePosition(site) - posed_b.SitePosition(site)).norm();
    ++count;
  }
  return count > 0 ? sum / count : 0;
}

struct FitStats {
  double mean_joint_error = 0;     // fitted pose, 15 evaluation joints (metres)
  double mean_proposal_error = 0;  // confident proposals vs the true part centres
  double worst_joint_error = 0;
  double ms_per_frame = 0;  // proposals + fit
  bool all_within_limits = true;
  int poses_under_50mm = 0;
};

// Proposals and fit over random poses; `corrupt` replaces that share of the labels, `mirror`
// swaps the left and right arms in the first camera.
FitStats FitRandomPoses(int poses, unsigned seed, double corrupt, bool mirror = false,
                        double amplitude = 0.5,
                        const PoseInitOptions& init_options = PoseInitOptions()) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  const std::vector<Camera> cameras = TwoCameras();
  Scene scene(body);
  JointProposer proposer;
  JointProposals proposals;
  std::mt19937 rng(seed);
  FitStats stats;
  double seconds = 0;
  int proposal_count = 0;
  for (int i = 0; i < poses; ++i) {
    const BodyPose truth = RandomPose(body.skeleton, amplitude, M_PI, &rng);
    scene.Render(truth, cameras);
    if (corrupt > 0) scene.CorruptLabels(corrupt, &rng);
    if (mirror) scene.MirrorArmLabels(0);
    const std::vector<LabelledView> views = scene.Views(cameras);
    const auto start = std::chrono::steady_clock::now();
    EXPECT_TRUE(proposer.Propose(views, JointProposalOptions(), &proposals).ok());
    BodyPose fitted;
    PoseInitSummary summary;
    const Status status =
        InitialisePose(body.skeleton, rest, proposals, init_options, &fitted, &summary);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_TRUE(status.ok()) << status.message();
    if (!status.ok()) continue;
    const double error = MeanJointError(body.skeleton, truth, fitted);
    stats.poses_under_50mm += error < 0.05;
    stats.mean_joint_error += error / poses;
    stats.worst_joint_error = std::max(stats.worst_joint_error, error);
    stats.all_within_limits &= body.skeleton.WithinLimits(fitted, 1e-6);
    const PartCentres centres = PosedPartCentres(body.skeleton, rest, truth);
    for (int p = 0; p < kNumParts; ++p) {
      if (proposals.parts[p].confidence <= 0) continue;
      stats.mean_proposal_error += (proposals.parts[p].position - centres[p]).norm();
      ++proposal_count;
    }
  }
  stats.mean_proposal_error /= std::max(proposal_count, 1);
  stats.ms_per_frame = 1000 * seconds / poses;
  return stats;
}

TEST(PoseInitialiserTest, FitsRandomPosesFromTrueLabels) {
  const FitStats stats = FitRandomPoses(20, 3, 0.0);
  std::printf(
      "true labels, 20 poses: proposals %.1f mm, fitted joints mean %.1f mm (worst pose "
      "%.1f mm), %.1f ms per frame (proposals + fit)\n",
      1000 * stats.mean_proposal_error, 1000 * stats.mean_joint_error,
      1000 * stats.worst_joint_error, stats.ms_per_frame);
  EXPECT_LT(stats.mean_joint_error, 0.03);
  EXPECT_EQ(stats.poses_under_50mm, 20);
  EXPECT_TRUE(stats.all_within_limits);
}

TEST(PoseInitialiserTest, ToleratesWrongLabels) {
  const FitStats stats = FitRandomPoses(20, 5, 0.25);
  std::printf(
      "25%% wrong labels, 20 poses: proposals %.1f mm, fitted joints mean %.1f mm (worst "
      "pose %.1f mm), %.1f ms per frame\n",
      1000 * stats.mean_proposal_error, 1000 * stats.mean_joint_error,
      1000 * stats.worst_joint_error, stats.ms_per_frame);
  EXPECT_LT(stats.mean_joint_error, 0.035);
  EXPECT_TRUE(stats.all_within_limits);
}

TEST(PoseInitialiserTest, MirroredArmsInOneCamera) {
  PoseInitOptions init_options;
  const FitStats stats = FitRandomPoses(20, 9, 0.0, /*mirror=*/true, 0.5, init_options);
  std::printf(
      "arms mirrored in camera 0, 20 poses: proposals %.1f mm, fitted joints mean %.1f mm "
      "(worst pose %.1f mm), %d poses under 50 mm\n",
      1000 * stats.mean_proposal_error, 1000 * stats.mean_joint_error,
      1000 * stats.worst_joint_error, stats.poses_under_50mm);
  // The arms' points form two clusters per part; the fit matches the one its kinematics reaches,
  // but a wrong heading still wins now and then (docs/detection.md).
  EXPECT_GE(stats.poses_under_50mm, 15);
  EXPECT_LT(stats.mean_joint_error, 0.1);
  EXPECT_TRUE(stats.all_within_limits);
}

TEST(PoseInitialiserTest, WiderPoses) {
  const FitStats stats = FitRandomPoses(20, 13, 0.0, false, /*amplitude=*/0.9);
  std::printf(
      "amplitude 0.9 rad, 20 poses: proposals %.1f mm, fitted joints mean %.1f mm (worst "
      "pose %.1f mm)\n",
      1000 * stats.mean_proposal_error, 1000 * stats.mean_joint_error,
      1000 * stats.worst_joint_error);
  EXPECT_LT(stats.mean_joint_error, 0.04);
  EXPECT_TRUE(stats.all_within_limits);
}

TEST(PoseInitialiserTest, ExactProposalsRecoverThePose) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  std::mt19937 rng(17);
  for (int i = 0; i < 5; ++i) {
    const BodyPose truth = RandomPose(body.skeleton, 0.4, M_PI, &rng);
    const PartCentres centres = PosedPartCentres(body.skeleton, rest, truth);
    JointProposals proposals;
    for (int p = 0; p < kNumParts; ++p) {
      proposals.parts[p].position = centres[p];
      proposals.parts[p].confidence = 1.0;
      proposals.parts[p].num_points = 100;
    }
    BodyPose fitted;
    PoseInitSummary summary;
    ASSERT_TRUE(InitialisePose(body, proposals, PoseInitOptions(), &fitted, &summary).ok());
    EXPECT_EQ(summary.num_proposals_used, kNumParts);
    EXPECT_EQ(summary.num_candidates, 2);
    EXPECT_LT(summary.mean_residual, 0.02) << summary.BriefReport();
    // Twists the centres cannot see stay near neutral (the prior), so allow a centimetre or two.
    const double error = MeanJointError(body.skeleton, truth, fitted);
    std::printf("exact proposals, pose %d: joint error %.1f mm, %s\n", i, 1000 * error,
                summary.BriefReport().c_str());
    EXPECT_LT(error, 0.015) << summary.BriefReport();
    EXPECT_TRUE(body.skeleton.WithinLimits(fitted, 1e-6));
  }
}

TEST(PoseInitialiserTest, TooFewProposalsIsAnError) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  const PartCentres centres = PosedPartCentres(body.skeleton, rest, body.skeleton.RestPose());
  JointProposals proposals;
  for (int p = 0; p < 4; ++p) {
    proposals.parts[p].position = centres[p];
    proposals.parts[p].confidence = 0.8;
  }
  proposals.parts[5].position = centres[5];
  proposals.parts[5].confidence = 0.01;  // below min_confidence
  BodyPose pose = BodyPose::Constant(7.0);
  const Status status = InitialisePose(body.skeleton, rest, proposals, PoseInitOptions(), &pose);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("only 4"), std::string::npos) << status.message();
  EXPECT_EQ(pose, BodyPose::Constant(7.0));  // unchanged
  PoseInitOptions options;
  options.loss_scale = -1;
  EXPECT_FALSE(InitialisePose(body.skeleton, rest, proposals, options, &pose).ok());
}

// A measurement, not a check (run it by hand: --gtest_also_run_disabled_tests
// --gtest_filter=*WithATrainedForest*, about a minute): trains a small forest on noise-free
// renders of random poses from all around, then classifies two-camera views of other random
// poses and fits the skeleton to proposals from the classifier's labels and probabilities.
TEST(PoseInitialiserTest, DISABLED_WithATrainedForest) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  Scene scene(body);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PartForestOptions forest_options;
  forest_options.num_trees = 2;
  forest_options.max_depth = 18;
  forest_options.candidate_features = 100;
  forest_options.candidate_thresholds = 12;
  forest_options.pixels_per_image = 1000;
  forest_options.threads = 1;
  PartForestTrainer trainer(forest_options);
  for (int i = 0; i < 200; ++i) {
    const BodyPose pose = RandomPose(body.skeleton, 0.5, M_PI, &rng);
    const double azimuth = 2 * M_PI * unit(rng), distance = 1.8 + 1.7 * unit(rng);
    Camera camera;
    camera.intrinsics = CameraIntrinsics::KinectV1();
    const Eigen::Vector3d centre(pose[0], 0.9, pose[2]);
    camera.world_from_camera = MakeLookAtCamera(
        centre + Eigen::Vector3d(distance * std::sin(azimuth), 0.6 * unit(rng) - 0.1,
                                 distance * std::cos(azimuth)),
        centre);
    scene.Render(pose, {camera});
    ASSERT_TRUE(trainer.AddImage(scene.maps()[0].depth, scene.maps()[0].part).ok());
  }
  PartForest forest;
  ASSERT_TRUE(trainer.Train(&forest).ok());

  const std::vector<Camera> cameras = TwoCameras();
  PartClassifier classifier(&forest);
  std::vector<LabelImage> labels(2), foreground(2);
  std::vector<PartProbabilityImage> probabilities(2);
  JointProposer proposer;
  JointProposals proposals;
  double accuracy = 0, joint_error = 0, proposal_error = 0, seconds = 0, classify_seconds = 0;
  int proposal_count = 0, failures = 0, under_50mm = 0, best_candidate_under_50mm = 0;
  double best_candidate_error = 0;
  const int poses = 20;
  for (int i = 0; i < poses; ++i) {
    const BodyPose truth = RandomPose(body.skeleton, 0.5, M_PI, &rng);
    scene.Render(truth, cameras);
    std::vector<LabelledView> views = scene.Views(cameras);
    const auto start = std::chrono::steady_clock::now();
    for (int c = 0; c < 2; ++c) {
      const RenderMaps& maps = scene.maps()[c];
      foreground[c] = maps.silhouette;
      classifier.ClassifyPixels(maps.depth, foreground[c], 2, &labels[c], &probabilities[c]);
      views[c].labels = &labels[c];
      views[c].probabilities = &probabilities[c];
    }
    const auto classified = std::chrono::steady_clock::now();
    ASSERT_TRUE(proposer.Propose(views, JointProposalOptions(), &proposals).ok());
    BodyPose fitted;
    PoseInitSummary summary;
    const Status status =
        InitialisePose(body.skeleton, rest, proposals, PoseInitOptions(), &fitted, &summary);
    const auto end = std::chrono::steady_clock::now();
    classify_seconds += std::chrono::duration<double>(classified - start).count();
    seconds += std::chrono::duration<double>(end - classified).count();
    for (int c = 0; c < 2; ++c) accuracy += PartAccuracy(scene.maps()[c].part, labels[c]) / 2;
    if (!status.ok()) {
      ++failures;
      continue;
    }
    const double error = MeanJointError(body.skeleton, truth, fitted);
    double best_candidate = error;
    for (const BodyPose& candidate : summary.candidate_poses) {
      best_candidate = std::min(best_candidate, MeanJointError(body.skeleton, truth, candidate));
    }
    best_candidate_error += best_candidate;
    best_candidate_under_50mm += best_candidate < 0.05;
    joint_error += error;
    under_50mm += error < 0.05;
    const PartCentres centres = PosedPartCentres(body.skeleton, rest, truth);
    for (int p = 0; p < kNumParts; ++p) {
      if (proposals.parts[p].confidence <= 0) continue;
      proposal_error += (proposals.parts[p].position - centres[p]).norm();
      ++proposal_count;
    }
  }
  std::printf(
      "trained forest (%lld nodes), %d poses: pixel accuracy %.3f, proposals %.1f mm, "
      "fitted joints mean %.1f mm, %d poses under 50 mm, %d failures; %.1f ms classify "
      "+ %.1f ms proposals and fit per frame\n",
      static_cast<long long>(forest.num_nodes()), poses, accuracy / poses,
      1000 * proposal_error / std::max(proposal_count, 1),
      1000 * joint_error / std::max(poses - failures, 1), under_50mm, failures,
      1000 * classify_seconds / poses, 1000 * seconds / poses);
  std::printf("  the better of the heading candidates: %.1f mm, %d poses under 50 mm\n",
              1000 * best_candidate_error / std::max(poses - failures, 1),
              best_candidate_under_50mm);
}

}  // namespace
}  // namespace mocap
