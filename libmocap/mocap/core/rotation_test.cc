#include "mocap/core/rotation.h"

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(Rotation, ExpLogRoundTrip) {
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d w = Eigen::Vector3d::Random() * 1.7;
    if (i == 0) w.setZero();
    const Eigen::Matrix3d r = RotationFromVector(w);
    EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_LT((VectorFromRotation(r) - w).norm(), 1e-9);
  }
}

TEST(Rotation, LeftJacobianMatchesNumericDerivative) {
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d w = Eigen::Vector3d::Random() * 2.0;
    const Eigen::Vector3d x = Eigen::Vector3d::Random();
    const Eigen::Matrix3d analytic = -Skew(RotationFromVector(w) * x) * SO3LeftJacobian(w);
    Eigen::Matrix3d numeric;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
      numeric.col(k) = (RotationFromVector(w + d) * x - RotationFromVector(w - d) * x) / (2 * h);
    }
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(Rotation, RowMajorRoundTripAndRigidCheck) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = RotationFromVector({0.1, -0.4, 0.9});
  t.translation() = Eigen::Vector3d(1, 2, 3);
  double values[16];
  RowMajorFromIsometry(t, values);
  EXPECT_DOUBLE_EQ(values[3], 1.0);  // translation x is row 0, column 3
  EXPECT_TRUE(IsometryFromRowMajor(values).isApprox(t));
  EXPECT_TRUE(IsRigidTransform(t.matrix()));
  Eigen::Matrix4d scaled = t.matrix();
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_FALSE(IsRigidTransform(scaled));
}

}  // namespace
}  // namespace mocap
