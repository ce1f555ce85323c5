#include "mocap/geometry/absolute_orientation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"

namespace mocap {
namespace {

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return VectorFromRotation(a.transpose() * b).norm() * 180.0 / M_PI;
}

Eigen::Isometry3d TrueTransform() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = RotationFromVector(Eigen::Vector3d(0.3, -1.4, 0.2));
  t.translation() = Eigen::Vector3d(2.1, -0.3, 1.7);
  return t;
}

// Points spread like a person walking about a room: 1.8 m high, a few metres wide.
Eigen::Matrix3Xd RandomPoints(int n, std::mt19937* rng) {
  std::uniform_real_distribution<double> x(-1.0, 1.0), y(0.0, 1.8), z(2.0, 3.5);
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) points.col(i) = Eigen::Vector3d(x(*rng), y(*rng), z(*rng));
  return points;
}

TEST(FitAbsoluteOrientation, ExactOnNoiseFreePointsIncludingCoplanar) {
  std::mt19937 rng(3);
  Eigen::Matrix3Xd source = RandomPoints(20, &rng);
  source.row(2).setConstant(2.5);  // coplanar: the det correction must keep it a rotation
  const Eigen::Isometry3d truth = TrueTransform();
  const Eigen::Matrix3Xd target = truth * source;
  Eigen::Isometry3d fitted;
  ASSERT_TRUE(FitAbsoluteOrientation(source, target, {}, {}, &fitted).ok());
  EXPECT_LT((fitted.matrix() - truth.matrix()).norm(), 1e-9);
  EXPECT_NEAR(fitted.linear().determinant(), 1.0, 1e-12);
}

TEST(FitAbsoluteOrientation, RecoversScaleWhenAsked) {
  std::mt19937 rng(4);
  const Eigen::Matrix3Xd source = RandomPoints(10, &rng);
  const Eigen::Isometry3d truth = TrueTransform();
  const Eigen::Matrix3Xd target =
      (1.25 * (truth.linear() * source)).colwise() + truth.translation();
  AbsoluteOrientationOptions options;
  options.estimate_scale = true;
  Eigen::Isometry3d fitted;
  double scale = 0.0;
  ASSERT_TRUE(FitAbsoluteOrientation(source, target, {}, options, &fitted, &scale).ok());
  EXPECT_NEAR(scale, 1.25, 1e-9);
  EXPECT_LT(AngleDeg(fitted.linear(), truth.linear()), 1e-6);
  EXPECT_LT((fitted.translation() - truth.translation()).norm(), 1e-9);
}

TEST(FitAbsoluteOrientation, WeightsSilenceOutliers) {
  std::mt19937 rng(5);
  const Eigen::Matrix3Xd source = RandomPoints(12, &rng);
  const Eigen::Isometry3d truth = TrueTransform();
  Eigen::Matrix3Xd target = truth * source;
  target.col(0) += Eigen::Vector3d(1.0, 2.0, 3.0);
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(12);
  Eigen::Isometry3d fitted;
  ASSERT_TRUE(FitAbsoluteOrientation(source, target, weights, {}, &fitted).ok());
  EXPECT_GT(AngleDeg(fitted.linear(), truth.linear()), 1.0);
  weights(0) = 0.0;
  ASSERT_TRUE(FitAbsoluteOrientation(source, target, weights, {}, &fitted).ok());
  EXPECT_LT((fitted.matrix() - truth.matrix()).norm(), 1e-9);
}

TEST(FitAbsoluteOrientation, RejectsBadAndDegenerateInput) {
  Eigen::Isometry3d fitted;
  Eigen::Matrix3Xd line(3, 10);
  for (int i = 0; i < 10; ++i) line.col(i) = Eigen::Vector3d(0.1 * i, 0.2 * i, 1.0 + 0.05 * i);
  Status status = FitAbsoluteOrientation(line, line, {}, {}, &fitted);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("collinear"), std::string::npos) << status.message();

  std::mt19937 rng(6);
  const Eigen::Matrix3Xd points = RandomPoints(5, &rng);
  EXPECT_FALSE(FitAbsoluteOrientation(points, points.leftCols(4), {}, {}, &fitted).ok());
  EXPECT_FALSE(
      FitAbsoluteOrientation(points.leftCols(2), points.leftCols(2), {}, {}, &fitted).ok());
  Eigen::Matrix3Xd with_nan = points;
  with_nan(1, 2) = std::nan("");
  status = FitAbsoluteOrientation(with_nan, points, {}, {}, &fitted);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("finite"), std::string::npos);
  EXPECT_FALSE(FitAbsoluteOrientation(points, points, -Eigen::VectorXd::Ones(5), {}, &fitted).ok());
}

TEST(RansacAbsoluteOrientation, RecoversTransformWithThirtyPercentOutliers) {
  std::mt19937 rng(7);
  const int n = 600;
  const Eigen::Matrix3Xd source = RandomPoints(n, &rng);
  const Eigen::Isometry3d truth = TrueTransform();
  Eigen::Matrix3Xd target = truth * source;
  std::normal_distribution<double> noise(0.0, 0.01);  // 1 cm per axis: joint detector noise
  std::uniform_real_distribution<double> gross(-1.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<bool> is_outlier(n, false);
  Eigen::VectorXd weights(n);
  for (int i = 0; i < n; ++i) {
    target.col(i) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    weights(i) = 0.5 + 0.5 * unit(rng);
    if (i % 10 < 3) {  // 30 %: swapped or confused joints, 20 cm to 1.7 m off
      is_outlier[i] = true;
      Eigen::Vector3d offset(gross(rng), gross(rng), gross(rng));
      offset = offset.normalized() * (0.2 + 1.5 * unit(rng));
      target.col(i) += offset;
    }
  }
  Eigen::Isometry3d fitted;
  RansacOrientationSummary summary;
  const Status status = RansacAbsoluteOrientation(source, target, weights, {}, &fitted, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  const double angle = AngleDeg(fitted.linear(), truth.linear());
  const double offset = (fitted.translation() - truth.translation()).norm();
  // Error at the points' centre is the figure that matters for a rig; translation alone mixes in
  // the lever arm of the rotation error.
  const Eigen::Vector3d centre = source.rowwise().mean();
  const double centre_error = (fitted * centre - truth * centre).norm();
  std::printf("ransac: %.4f deg, %.2f mm translation, %.2f mm at the centre; %s\n", angle,
              1000 * offset, 1000 * centre_error, summary.BriefReport().c_str());
  EXPECT_LT(angle, 0.5);
  EXPECT_LT(offset, 0.005);
  EXPECT_LT(centre_error, 0.005);
  int outliers_kept = 0;
  for (int i = 0; i < n; ++i) outliers_kept += is_outlier[i] && summary.inliers[i];
  EXPECT_LT(outliers_kept, 0.02 * n);
  EXPECT_NEAR(summary.inlier_fraction, 0.7, 0.03);

  // A plain least-squares fit over everything is far worse: the RANSAC is what does the work.
  Eigen::Isometry3d plain;
  ASSERT_TRUE(FitAbsoluteOrientation(source, target, weights, {}, &plain).ok());
  EXPECT_GT((plain.translation() - truth.translation()).norm(), 2 * offset);
}

TEST(RansacAbsoluteOrientation, ErrorsForDegenerateOrInconsistentInput) {
  Eigen::Isometry3d fitted;
  Eigen::Matrix3Xd line(3, 30);
  for (int i = 0; i < 30; ++i) line.col(i) = Eigen::Vector3d(0.0, 0.06 * i, 2.0);
  Status status = RansacAbsoluteOrientation(line, line, {}, {}, &fitted);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("collinear"), std::string::npos) << status.message();

  // Pure noise: no transform explains most of it.
  std::mt19937 rng(8);
  const Eigen::Matrix3Xd a = RandomPoints(100, &rng);
  const Eigen::Matrix3Xd b = RandomPoints(100, &rng);
  RansacOrientationOptions options;
  options.min_inlier_fraction = 0.5;
  status = RansacAbsoluteOrientation(a, b, {}, options, &fitted);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("consensus"), std::string::npos) << status.message();

  options.inlier_threshold_m = -1.0;
  EXPECT_FALSE(RansacAbsoluteOrientation(a, b, {}, options, &fitted).ok());
}

// A 15-joint "person" in a given pose, stepping about: frames x joints.
std::vector<Eigen::Vector3d> Person(const Eigen::Vector3d& position, double heading) {
  std::vector<Eigen::Vector3d> joints;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitY()).matrix();
  const double heights[5] = {1.65, 1.45, 1.2, 0.95, 0.5};
  for (int j = 0; j < 15; ++j) {
    const double side = (j % 3 - 1) * 0.2;
    joints.push_back(position + r * Eigen::Vector3d(side, heights[j / 3], 0.05 * (j % 2)));
  }
  return joints;
}

TEST(AbsoluteOrientationFromJoints, RecoversRigFromAWalkAndRejectsAStatue) {
  const Eigen::Isometry3d truth = TrueTransform();
  std::vector<std::vector<Eigen::Vector3d>> source, target;
  std::vector<std::vector<double>> confidence;
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int f = 0; f < 60; ++f) {
    const double t = f / 60.0;
    source.push_back(Person(Eigen::Vector3d(std::sin(3 * t), 0.0, 2.5 + std::cos(2 * t)), 2 * t));
    std::vector<Eigen::Vector3d> seen;
    std::vector<double> c;
    for (const Eigen::Vector3d& p : source.back()) {
      seen.push_back(truth * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      c.push_back(f % 7 == 0 ? 0.0 : 1.0);  // some undetected frames
    }
    std::swap(seen[1], seen[2]);  // a left/right confusion in every frame
    target.push_back(seen);
    confidence.push_back(c);
  }
  Eigen::Isometry3d fitted;
  RansacOrientationSummary summary;
  Status status = AbsoluteOrientationFromJoints(source, target, confidence, {}, &fitted, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_LT(AngleDeg(fitted.linear(), truth.linear()), 0.5);
  EXPECT_LT((fitted.translation() - truth.translation()).norm(), 0.01);

  // The same pose in every frame: refused, with the reason.
  std::vector<std::vector<Eigen::Vector3d>> statue(60, source[0]), statue_seen(60, target[0]);
  status = AbsoluteOrientationFromJoints(statue, statue_seen, {}, {}, &fitted);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("does not move"), std::string::npos) << status.message();

  target.pop_back();
  EXPECT_FALSE(AbsoluteOrientationFromJoints(source, target, {}, {}, &fitted).ok());
}

}  // namespace
}  // namespace mocap
