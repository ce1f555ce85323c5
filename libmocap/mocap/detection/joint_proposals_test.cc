#include "mocap/detection/joint_proposals.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/detection/testing/detection_test_scene.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

using detection_test::RandomPose;
using detection_test::Scene;
using detection_test::SharedBody;
using detection_test::TwoCameras;

struct ErrorStats {
  std::vector<double> errors;  // metres, one per confident proposal
  std::array<double, kNumParts> part_sum{};
  std::array<int, kNumParts> part_count{};
  double Mean() const {
    double sum = 0;
    for (double e : errors) sum += e;
    return errors.empty() ? 0 : sum / errors.size();
  }
  double Median() const {
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    return sorted.empty() ? 0 : sorted[sorted.size() / 2];
  }
};

// Proposals over `poses` random poses against the true part centres.
ErrorStats ProposalErrors(const JointProposalOptions& options, int poses, unsigned seed,
                          double* ms_per_frame = nullptr) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  const std::vector<Camera> cameras = TwoCameras();
  Scene scene(body);
  JointProposer proposer;
  JointProposals proposals;
  std::mt19937 rng(seed);
  ErrorStats stats;
  double seconds = 0;
  for (int i = 0; i < poses; ++i) {
    const BodyPose pose = RandomPose(body.skeleton, 0.5, M_PI, &rng);
    scene.Render(pose, cameras);
    const auto start = std::chrono::steady_clock::now();
    EXPECT_TRUE(proposer.Propose(scene.Views(cameras), options, &proposals).ok());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const PartCentres truth = PosedPartCentres(body.skeleton, rest, pose);
    for (int p = 0; p < kNumParts; ++p) {
      if (proposals.parts[p].confidence > 0) {
        stats.errors.push_back((proposals.parts[p].position - truth[p]).norm());
        stats.part_sum[p] += stats.errors.back();
        ++stats.part_count[p];
      }
    }
  }
  if (ms_per_frame != nullptr) *ms_per_frame = 1000 * seconds / poses;
  return stats;
}

TEST(JointProposalsTest, ProposalsLieNearTheTruePartCentres) {
  double ms = 0;
  const ErrorStats stats = ProposalErrors(JointProposalOptions(), 20, 7, &ms);
  std::printf(
      "proposals: %zu confident over 20 poses, error mean %.1f mm, median %.1f mm, "
      "%.2f ms per frame (2 cameras 640x480, stride 2)\n",
      stats.errors.size(), 1000 * stats.Mean(), 1000 * stats.Median(), ms);
  for (int p = 0; p < kNumParts; ++p) {
    std::printf("  %-16s %2d proposals, mean error %5.1f mm\n", PartName(PartFromIndex(p)),
                stats.part_count[p], 1000 * stats.part_sum[p] / std::max(stats.part_count[p], 1));
  }
  EXPECT_GT(stats.errors.size(), 20u * 12);  // most parts are seen by one camera at least
  EXPECT_LT(stats.Median(), 0.03);
  EXPECT_LT(stats.Mean(), 0.04);
}

TEST(JointProposalsTest, LearnedOffsetsReduceTheError) {
  const BodyModel& body = SharedBody();
  const PartCentres rest = RestPartCentres(body);
  const std::vector<Camera> cameras = TwoCameras();
  std::mt19937 rng(11);
  // Learn on 30 poses (one scene each, kept alive for the samples' pointers).
  std::vector<std::unique_ptr<Scene>> scenes;
  std::vector<DepthOffsetSample> samples;
  for (int i = 0; i < 30; ++i) {
    const BodyPose pose = RandomPose(body.skeleton, 0.5, M_PI, &rng);
    scenes.push_back(std::make_unique<Scene>(body));
    scenes.back()->Render(pose, cameras);
    samples.push_back({scenes.back()->Views(cameras), PosedPartCentres(body.skeleton, rest, pose)});
  }
  JointProposalOptions options;
  std::array<double, kNumParts> learned;
  ASSERT_TRUE(LearnDepthOffsets(samples, options, &learned).ok());
  std::printf("learned depth offsets (m):");
  for (double offset : learned) std::printf(" %.3f", offset);
  std::printf("\n");
  for (int p = 0; p < kNumParts; ++p) {
    EXPECT_GT(learned[p], 0.0) << PartName(PartFromIndex(p));  // the centre lies behind the surface
    EXPECT_LT(learned[p], 0.2) << PartName(PartFromIndex(p));
  }
  // Evaluate on other poses: learned offsets beat none.
  JointProposalOptions none = options;
  none.depth_offset.fill(0.0);
  options.depth_offset = learned;
  const double with_offsets = ProposalErrors(options, 8, 99).Mean();
  const double without = ProposalErrors(none, 8, 99).Mean();
  std::printf("mean proposal error: learned offsets %.1f mm, no offsets %.1f mm\n",
              1000 * with_offsets, 1000 * without);
  EXPECT_LT(with_offsets, 0.03);
  EXPECT_LT(with_offsets, without - 0.01);
}

// A plane through (0, 0, 2), its normal turned by `angle` from the optical axis about the
// camera's y axis, labelled chest within `radius` of that point.
void PlaneView(double angle, double radius, Camera* camera, FloatImage* depth, LabelImage* labels) {
  camera->intrinsics = CameraIntrinsics::KinectV1().Scaled(0.25);
  const CameraIntrinsics& k = camera->intrinsics;
  depth->Resize(k.width, k.height, 0.0f);
  labels->Resize(k.width, k.height, kNoPart);
  // Plane n . X = n . (0, 0, 2) with n = (sin a, 0, -cos a).
  const Eigen::Vector3d n(std::sin(angle), 0, -std::cos(angle));
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d ray((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0);
      const double z = n.dot(Eigen::Vector3d(0, 0, 2)) / n.dot(ray);
      if (z > 0.5 && z < 6) {
        (*depth)(x, y) = static_cast<float>(z);
        if ((ray * z - Eigen::Vector3d(0, 0, 2)).norm() < radius) {
          (*labels)(x, y) = PartIndex(Part::kChest);
        }
      }
    }
  }
}

TEST(JointProposalsTest, GrazingSurfacesAreDropped) {
  Camera camera;
  FloatImage depth;
  LabelImage labels;
  JointProposalOptions options;
  options.max_depth_jump = 1.0;  // the steep plane's neighbours are far apart in depth
  JointProposals facing, grazing, grazing_kept;
  PlaneView(0.0, 1e9, &camera, &depth, &labels);
  ASSERT_TRUE(ProposeJoints({{&camera, &depth, &labels}}, options, &facing).ok());
  const int all = (camera.intrinsics.width / 2) * (camera.intrinsics.height / 2);
  EXPECT_GT(facing[Part::kChest].num_points, all * 9 / 10);
  // At 85 degrees the cosine exceeds 0.2 only where the ray leans towards the normal.
  PlaneView(85 * M_PI / 180, 1e9, &camera, &depth, &labels);
  ASSERT_TRUE(ProposeJoints({{&camera, &depth, &labels}}, options, &grazing).ok());
  options.min_normal_cos = -1;
  ASSERT_TRUE(ProposeJoints({{&camera, &depth, &labels}}, options, &grazing_kept).ok());
  EXPECT_GT(grazing_kept[Part::kChest].num_points, all / 5);
  EXPECT_LT(grazing[Part::kChest].num_points, grazing_kept[Part::kChest].num_points / 2);

  // A frontal disc: the mode is its centre on the optical axis, pushed in by the chest's offset.
  options = JointProposalOptions();
  PlaneView(0.0, 0.1, &camera, &depth, &labels);
  ASSERT_TRUE(ProposeJoints({{&camera, &depth, &labels}}, options, &facing).ok());
  EXPECT_GT(facing[Part::kChest].confidence, 0.3);
  EXPECT_NEAR(facing[Part::kChest].position.z(),
              2.0 + options.depth_offset[PartIndex(Part::kChest)], 0.01);
  EXPECT_NEAR(facing[Part::kChest].position.x(), 0.0, 0.01);
}

TEST(JointProposalsTest, FewPointsGiveZeroConfidenceAndProbabilitiesWeigh) {
  Camera camera;
  FloatImage depth;
  LabelImage labels;
  PlaneView(0.0, 0.15, &camera, &depth, &labels);
  // Only 3 x 3 stride-2 pixels of the head; the rest stays chest.
  for (int y = 20; y < 26; y += 2) {
    for (int x = 20; x < 26; x += 2) labels(x, y) = PartIndex(Part::kHead);
  }
  JointProposals proposals;
  JointProposalOptions options;
  ASSERT_TRUE(ProposeJoints({{&camera, &depth, &labels}}, options, &proposals).ok());
  EXPECT_EQ(proposals[Part::kHead].num_points, 9);
  EXPECT_EQ(proposals[Part::kHead].confidence, 0.0);
  EXPECT_EQ(proposals[Part::kLeftFoot].num_points, 0);
  EXPECT_EQ(proposals[Part::kLeftFoot].confidence, 0.0);

  // Probabilities: the left half of the image is sure, the right half nearly not: the mode moves
  // left of the centre.
  PartProbabilityImage probabilities(depth.width(), depth.height());
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      probabilities(x, y).fill(0.0f);
      probabilities(x, y)[PartIndex(Part::kChest)] = x < depth.width() / 2 ? 1.0f : 0.01f;
    }
  }
  LabelledView view{&camera, &depth, &labels, &probabilities};
  ASSERT_TRUE(ProposeJoints({view}, options, &proposals).ok());
  EXPECT_LT(proposals[Part::kChest].position.x(), -0.03);
}

TEST(JointProposalsTest, BadInputIsAnError) {
  Camera camera;
  FloatImage depth(640, 480);
  LabelImage labels(320, 240);
  JointProposals proposals;
  Status status = ProposeJoints({{&camera, &depth, &labels}}, JointProposalOptions(), &proposals);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("view 0"), std::string::npos) << status.message();
  EXPECT_FALSE(
      ProposeJoints({{&camera, nullptr, &labels}}, JointProposalOptions(), &proposals).ok());
  JointProposalOptions options;
  options.bandwidth[3] = 0;
  labels.Resize(640, 480);
  status = ProposeJoints({{&camera, &depth, &labels}}, options, &proposals);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("head"), std::string::npos) << status.message();
  // No views at all: nothing proposed, not an error.
  ASSERT_TRUE(ProposeJoints({}, JointProposalOptions(), &proposals).ok());
  EXPECT_EQ(proposals.num_points, 0);
}

}  // namespace
}  // namespace mocap
