#include "mocap/core/camera.h"

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(CameraIntrinsics, ProjectUnprojectRoundTrip) {
  CameraIntrinsics intrinsics;
  intrinsics.distortion = {0.05, -0.1, 0.001, -0.002, 0.01};
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p = Eigen::Vector3d::Random().cwiseProduct(Eigen::Vector3d(1, 0.8, 0)) +
                              Eigen::Vector3d(0, 0, 2.0 + i * 0.01);
    Eigen::Vector2d pixel;
    ASSERT_TRUE(intrinsics.Project(p, &pixel));
    const Eigen::Vector3d back = intrinsics.Unproject(pixel, p.z());
    EXPECT_LT((back - p).norm(), 1e-9);
  }
}

TEST(CameraIntrinsics, PrincipalPointIsImageCentre) {
  const CameraIntrinsics intrinsics = CameraIntrinsics::KinectV1();
  Eigen::Vector2d pixel;
  ASSERT_TRUE(intrinsics.Project({0, 0, 1}, &pixel));
  EXPECT_DOUBLE_EQ(pixel.x(), 319.5);
  EXPECT_DOUBLE_EQ(pixel.y(), 239.5);
  EXPECT_FALSE(intrinsics.Project({0, 0, -1}, &pixel));
}

TEST(CameraIntrinsics, ValidationNamesTheProblem) {
  CameraIntrinsics intrinsics;
  EXPECT_TRUE(intrinsics.Validate().ok());
  intrinsics.fx = std::nan("");
  Status status = intrinsics.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("focal"), std::string::npos);
  // Issue 15: every image of a camera is allocated from its size, which comes from a file.
  intrinsics = CameraIntrinsics();
  intrinsics.width = 100000;
  status = intrinsics.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.message(), "image size 100000x480 is larger than 16384 pixels a side");
  intrinsics.width = 16384;
  EXPECT_TRUE(intrinsics.Validate().ok()) << intrinsics.Validate().message();
}

TEST(CameraIntrinsics, ScaledKeepsRays) {
  const CameraIntrinsics full = CameraIntrinsics::KinectV1();
  const CameraIntrinsics half = full.Scaled(0.5);
  EXPECT_EQ(half.width, 320);
  Eigen::Vector2d a, b;
  ASSERT_TRUE(full.Project({0.3, -0.2, 2.0}, &a));
  ASSERT_TRUE(half.Project({0.3, -0.2, 2.0}, &b));
  EXPECT_NEAR((a.x() + 0.5) * 0.5 - 0.5, b.x(), 1e-12);
}

}  // namespace
}  // namespace mocap
