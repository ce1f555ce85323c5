#include "mocap/tracking/failure_detector.h"

#include <gtest/gtest.h>

namespace mocap {
namespace {

// A 20 x 10 camera: the observed person covers columns 0-11, the rendered model columns 4-15.
// Columns 4-7 agree in depth (region 1), 8-11 are 10 cm off (region 2), 12-15 are rendered only
// (region 3) and 0-3 observed only (region 4). Each column has 10 pixels.
struct Frame {
  LabelImage mask{20, 10, 0};
  FloatImage observed{20, 10, 0.0f};
  FloatImage rendered{20, 10, 0.0f};
  LabelImage silhouette{20, 10, 0};
};

Frame MakeFrame() {
  Frame f;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      if (x < 12) {
        f.mask(x, y) = 1;
        f.observed(x, y) = 2.0f;
      } else {
        f.observed(x, y) = 3.5f;  // the wall behind: depth, but not foreground
      }
      if (x >= 4 && x < 16) {
        f.silhouette(x, y) = 1;
        f.rendered(x, y) = x < 8 ? 2.02f : (x < 12 ? 2.10f : 2.0f);
      }
    }
  }
  return f;
}

TEST(FailureDetectorTest, CountsEachRegion) {
  const Frame f = MakeFrame();
  RegionCounts counts;
  ASSERT_TRUE(CountRegions(f.mask, f.observed, f.rendered, f.silhouette, 0.05, &counts).ok());
  EXPECT_EQ(counts.r1, 40);
  EXPECT_EQ(counts.r2, 40);
  EXPECT_EQ(counts.r3, 40);
  EXPECT_EQ(counts.r4, 40);
  EXPECT_DOUBLE_EQ(counts.effective_ratio(), 0.25);

  // Without a silhouette the rendered depth decides: the same here.
  RegionCounts depth_only;
  ASSERT_TRUE(CountRegions(f.mask, f.observed, f.rendered, LabelImage(), 0.05, &depth_only).ok());
  EXPECT_EQ(depth_only.r1, 40);
  EXPECT_EQ(depth_only.r3, 40);

  // The same observation in millimetres.
  DepthImage millimetres(20, 10, 0);
  for (size_t i = 0; i < millimetres.size(); ++i) {
    millimetres.data()[i] = static_cast<uint16_t>(1000 * f.observed.data()[i] + 0.5f);
  }
  RegionCounts from_mm;
  ASSERT_TRUE(CountRegions(f.mask, millimetres, f.rendered, f.silhouette, 0.05, &from_mm).ok());
  EXPECT_EQ(from_mm.r1, 40);
  EXPECT_EQ(from_mm.r2, 40);
  EXPECT_EQ(from_mm.r3, 40);
  EXPECT_EQ(from_mm.r4, 40);
}

TEST(FailureDetectorTest, ToleranceAndSpecialPixels) {
  Frame f = MakeFrame();
  // Just inside and just outside 5 cm.
  f.rendered(4, 0) = 2.049f;
  f.rendered(5, 0) = 2.051f;
  // A silhouette pixel the renderer gave no depth is not rendered; a mask pixel without depth is
  // not observed.
  f.rendered(6, 0) = 0.0f;  // observed only now
  f.observed(7, 0) = 0.0f;  // rendered only now
  f.silhouette(13, 0) = 0;  // depth but no silhouette: not rendered
  RegionCounts counts;
  ASSERT_TRUE(CountRegions(f.mask, f.observed, f.rendered, f.silhouette, 0.05, &counts).ok());
  EXPECT_EQ(counts.r1, 40 - 3);  // (5,0) moved to r2, (6,0) to r4, (7,0) to r3
  EXPECT_EQ(counts.r2, 41);
  EXPECT_EQ(counts.r3, 40 - 1 + 1);
  EXPECT_EQ(counts.r4, 41);
}

TEST(FailureDetectorTest, RejectsImagesOfDifferentSizes) {
  const Frame f = MakeFrame();
  RegionCounts counts;
  const Status status =
      CountRegions(f.mask, FloatImage(10, 10, 1.0f), f.rendered, f.silhouette, 0.05, &counts);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("10x10"), std::string::npos) << status.message();
  EXPECT_FALSE(
      CountRegions(f.mask, f.observed, f.rendered, LabelImage(3, 3, 0), 0.05, &counts).ok());
}

RegionCounts WithRatio(int64_t r1, int64_t rest) {
  RegionCounts c;
  c.r1 = r1;
  c.r2 = rest;
  return c;
}

TEST(FailureDetectorTest, EffectiveRatioThreshold) {
  FailureDetector detector;  // 15 %, any camera
  EXPECT_FALSE(detector.Decide({WithRatio(16, 84)}).failed);
  EXPECT_FALSE(detector.Decide({WithRatio(15, 85)}).failed);  // 15 % is not below 15 %
  const FailureReport report = detector.Decide({WithRatio(90, 10), WithRatio(14, 86)});
  EXPECT_TRUE(report.failed);
  EXPECT_EQ(report.cameras.size(), 2u);
  EXPECT_NE(report.reason.find("camera 1"), std::string::npos) << report.reason;
  EXPECT_NE(report.reason.find("0.140"), std::string::npos) << report.reason;

  FailureDetectorOptions all;
  all.camera_rule = CameraRule::kAll;
  FailureDetector all_detector(all);
  EXPECT_FALSE(all_detector.Decide({WithRatio(90, 10), WithRatio(14, 86)}).failed);
  EXPECT_TRUE(all_detector.Decide({WithRatio(10, 90), WithRatio(14, 86)}).failed);
}

TEST(FailureDetectorTest, CamerasThatSeeNothingAreLeftOut) {
  FailureDetector detector;
  // Camera 1 sees neither the person nor the model: no evidence either way.
  EXPECT_FALSE(detector.Decide({WithRatio(90, 10), WithRatio(0, 5)}).failed);
  // No camera sees anything: the body is lost.
  const FailureReport lost = detector.Decide({WithRatio(0, 0), WithRatio(0, 5)});
  EXPECT_TRUE(lost.failed);
  EXPECT_NE(lost.reason.find("no camera"), std::string::npos) << lost.reason;
  EXPECT_TRUE(detector.Decide({}).failed);
}

TEST(FailureDetectorTest, PoseOutsideTheJointLimits) {
  const Skeleton skeleton;
  FailureDetector detector;
  const std::vector<RegionCounts> good = {WithRatio(90, 10)};
  BodyPose pose = skeleton.RestPose();
  ASSERT_TRUE(skeleton.WithinLimits(pose));
  EXPECT_FALSE(detector.Decide(good, skeleton, pose).failed);

  const int knee = skeleton.DofIndex("left_knee_flexion");
  ASSERT_GE(knee, 0);
  const Dof& dof = skeleton.dof(knee);
  ASSERT_TRUE(std::isfinite(dof.upper));
  pose[knee] = dof.upper + 0.3;
  FailureReport report = detector.Decide(good, skeleton, pose);
  EXPECT_TRUE(report.failed);
  EXPECT_NE(report.reason.find("left_knee_flexion"), std::string::npos) << report.reason;

  // Both reasons at once.
  report = detector.Decide({WithRatio(1, 99)}, skeleton, pose);
  EXPECT_TRUE(report.failed);
  EXPECT_NE(report.reason.find("effective ratio"), std::string::npos) << report.reason;
  EXPECT_NE(report.reason.find("left_knee_flexion"), std::string::npos) << report.reason;

  // NaN is outside every limit.
  pose = skeleton.RestPose();
  pose[7] = std::nan("");
  EXPECT_TRUE(detector.Decide(good, skeleton, pose).failed);

  FailureDetectorOptions no_limits;
  no_limits.check_joint_limits = false;
  pose[7] = 0.0;
  pose[knee] = dof.upper + 0.3;
  EXPECT_FALSE(FailureDetector(no_limits).Decide(good, skeleton, pose).failed);
}

}  // namespace
}  // namespace mocap
