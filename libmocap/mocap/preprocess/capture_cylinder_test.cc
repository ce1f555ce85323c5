#include "mocap/preprocess/capture_cylinder.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mocap {
namespace {

Camera LookingAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  Camera camera;
  camera.intrinsics = CameraIntrinsics::KinectV1();
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  camera.world_from_camera.linear() << x, z.cross(x), z;
  camera.world_from_camera.translation() = eye;
  return camera;
}

TEST(CaptureCylinderTest, CentreAndCut) {
  const Eigen::Vector3d target(0.2, 1.0, -0.1);
  const std::vector<Camera> cameras = {LookingAt({1.77, 1.0, 1.77}, target),
                                       LookingAt({-1.77, 1.0, 1.77}, target)};
  EXPECT_LT((CaptureCentre(cameras) - target).norm(), 1e-9);
  // One camera: 2.5 m ahead of it.
  const Eigen::Vector3d ahead = CaptureCentre({cameras[0]});
  EXPECT_NEAR((ahead - cameras[0].world_from_camera.translation()).norm(), 2.5, 1e-9);

  // A wall 4 m away goes, the centre pixel at the target's distance stays.
  const Camera& camera = cameras[0];
  DepthImage depth(camera.intrinsics.width, camera.intrinsics.height, 4000);
  const double distance = (target - camera.world_from_camera.translation()).norm();
  const int cx = camera.intrinsics.width / 2, cy = camera.intrinsics.height / 2;
  depth(cx, cy) = static_cast<uint16_t>(std::lround(1000 * distance));
  KeepInsideCaptureCylinder(camera, target, 1.2, &depth);
  EXPECT_GT(depth(cx, cy), 0);
  EXPECT_EQ(depth(0, 0), 0);
  EXPECT_EQ(depth(cx + 5, cy), 0);
}

}  // namespace
}  // namespace mocap
