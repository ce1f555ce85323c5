#include "mocap/geometry/depth_cloud.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mocap {
namespace {

CameraIntrinsics SmallCamera() {
  CameraIntrinsics k;
  k.width = 80;
  k.height = 60;
  k.fx = k.fy = 70.0;
  k.cx = 39.5;
  k.cy = 29.5;
  return k;
}

// A plane n . x = d seen by the camera: depth z of pixel (u, v) where the ray meets it.
FloatImage PlaneDepth(const CameraIntrinsics& k, const Eigen::Vector3d& n, double d) {
  FloatImage depth(k.width, k.height, 0.0f);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d ray = k.Unproject(Eigen::Vector2d(x, y), 1.0);
      depth(x, y) = static_cast<float>(d / n.dot(ray));
    }
  }
  return depth;
}

TEST(DepthCloudTest, PointsLieOnAPlaneWithItsNormalFacingTheCamera) {
  const CameraIntrinsics k = SmallCamera();
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();  // faces the camera
  const double d = -2.0;                                                    // plane 2 m away
  const FloatImage depth = PlaneDepth(k, n, d);
  DepthCloudOptions options;
  Eigen::Matrix3Xd points, normals;
  ASSERT_TRUE(DepthCloud(depth, k, options, &points, &normals).ok());
  EXPECT_EQ(points.cols(), 40 * 30);  // every stride-2 pixel (edges use one-sided differences)
  for (int i = 0; i < points.cols(); ++i) {
    EXPECT_NEAR(n.dot(points.col(i)), d, 1e-5);
    EXPECT_GT(normals.col(i).dot(n), 1.0 - 1e-6) << i;  // float depths: ~1e-7 rad
    EXPECT_LT(normals.col(i).dot(points.col(i)), 0.0);
  }
}

TEST(DepthCloudTest, DropsInvalidDepthsAndIsolatedPixels) {
  const CameraIntrinsics k = SmallCamera();
  FloatImage depth(k.width, k.height, 0.0f);
  // A 20 x 20 square at 1.5 m, one far pixel (beyond max_depth), one isolated valid pixel.
  for (int y = 10; y < 30; ++y) {
    for (int x = 10; x < 30; ++x) depth(x, y) = 1.5f;
  }
  depth(50, 40) = 9.0f;
  depth(60, 50) = 2.0f;
  DepthCloudOptions options;
  Eigen::Matrix3Xd points, normals;
  ASSERT_TRUE(DepthCloud(depth, k, options, &points, &normals).ok());
  EXPECT_EQ(points.cols(), 10 * 10);
  for (int i = 0; i < points.cols(); ++i) EXPECT_NEAR(points(2, i), 1.5, 1e-6);
}

TEST(DepthCloudTest, Errors) {
  const CameraIntrinsics k = SmallCamera();
  Eigen::Matrix3Xd points, normals;
  const Status size = DepthCloud(FloatImage(10, 10, 1.0f), k, {}, &points, &normals);
  ASSERT_FALSE(size.ok());
  EXPECT_NE(size.message().find("10x10"), std::string::npos) << size.message();
  DepthCloudOptions bad;
  bad.stride = 0;
  EXPECT_FALSE(DepthCloud(FloatImage(k.width, k.height, 1.0f), k, bad, &points, &normals).ok());
}

}  // namespace
}  // namespace mocap
