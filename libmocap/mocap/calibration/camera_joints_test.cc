#include "mocap/calibration/camera_joints.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mocap {
namespace {

// The world made from a camera's floor puts the floor at y = 0 with +Y up, the camera above the
// origin, and the camera's optical axis in the world's y-z plane, pointing along +Z.
TEST(WorldFromFloorTest, FloorAtZeroUpAlongTheNormalCameraAboveTheOrigin) {
  // A camera 1.3 m above the floor, pitched down by 20 degrees: the floor's normal in the camera
  // frame (x right, y down, z forward) is up = -y rotated by the pitch.
  const double pitch = 20.0 * M_PI / 180.0;
  const Eigen::Vector3d up(0.0, -std::cos(pitch), -std::sin(pitch));
  const double height = 1.3;
  Plane floor;
  floor << up, height;  // up . p + 1.3 = 0 on the floor
  const Eigen::Isometry3d world_from_camera = WorldFromFloor(floor);
  EXPECT_TRUE(world_from_camera.linear().isUnitary(1e-12));
  EXPECT_NEAR(world_from_camera.linear().determinant(), 1.0, 1e-12);
  EXPECT_LT((world_from_camera.translation() - Eigen::Vector3d(0, height, 0)).norm(), 1e-12);
  EXPECT_LT((world_from_camera.linear() * up - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // Points of the floor land at y = 0, wherever they are.
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(0.3, 0.5, 1.0), Eigen::Vector3d(-0.4, 0.6, 1.0),
        Eigen::Vector3d(0, 1, 2)}) {
    const double t = -height / up.dot(direction);  // ray meets the floor
    ASSERT_GT(t, 0.0);
    EXPECT_NEAR((world_from_camera * (t * direction)).y(), 0.0, 1e-12);
  }
  // The optical axis points along +Z, pitched down: no sideways component.
  const Eigen::Vector3d axis = world_from_camera.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.x(), 0.0, 1e-12);
  EXPECT_GT(axis.z(), 0.9);
  EXPECT_NEAR(axis.y(), -std::sin(pitch), 1e-12);
}

}  // namespace
}  // namespace mocap
