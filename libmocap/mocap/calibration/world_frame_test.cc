#include "mocap/calibration/world_frame.h"

#include <cmath>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"
#include "mocap/io/rig_io.h"

namespace mocap {
namespace {

// Depth (metres) of the world floor y = 0 as a camera sees it, 0 where the ray misses it or is
// beyond 6 m.
FloatImage FloorDepth(const Camera& camera) {
  const CameraIntrinsics& k = camera.intrinsics;
  FloatImage depth(k.width, k.height, 0.0f);
  const Plane floor = FloorPlaneFromExtrinsics(camera.world_from_camera);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d ray = k.Unproject(Eigen::Vector2d(x, y), 1.0);  // z = 1
      const double denominator = floor.head<3>().dot(ray);
      if (std::abs(denominator) < 1e-9) continue;
      const double z = -floor(3) / denominator;
      if (z > 0.0 && z < 6.0) depth(x, y) = static_cast<float>(z);
    }
  }
  return depth;
}

double MaxDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

// The rig's world: the subject stands at the origin facing +Z; its hips are at x = +-0.1 (left is
// +X). A second run puts the subject elsewhere, turned: the recovered world then follows the
// subject (origin below it, +Z its facing), which is the convention.
TEST(WorldFrame, RecoversTheRigWorldFromFloorAndHips) {
  const CameraRig rig = TwoKinectRig();
  ASSERT_EQ(rig.cameras.size(), 2u);
  const Camera& reference = rig.cameras[0].camera;
  const Camera& other = rig.cameras[1].camera;
  const Eigen::Isometry3d reference_from_other =
      reference.camera_from_world() * other.world_from_camera;

  for (const double heading_deg : {0.0, 35.0}) {
    Eigen::Isometry3d world_from_person = Eigen::Isometry3d::Identity();
    world_from_person.linear() =
        Eigen::AngleAxisd(heading_deg * M_PI / 180, Eigen::Vector3d::UnitY()).matrix();
    if (heading_deg != 0.0) world_from_person.translation() = Eigen::Vector3d(0.4, 0.0, -0.3);
    // Hips uneven in height (weight on one leg): only their floor projection gives the heading.
    const Eigen::Vector3d left =
        reference.camera_from_world() * world_from_person * Eigen::Vector3d(0.1, 0.97, 0.0);
    const Eigen::Vector3d right =
        reference.camera_from_world() * world_from_person * Eigen::Vector3d(-0.1, 0.93, 0.0);
    std::vector<Eigen::Isometry3d> world_from_camera;
    const Status status = WorldFromCameras(
        FloorDepth(reference), reference.intrinsics, {}, left, right,
        {Eigen::Isometry3d::Identity(), reference_from_other}, {}, &world_from_camera);
    ASSERT_TRUE(status.ok()) << status.message();
    ASSERT_EQ(world_from_camera.size(), 2u);
    const Eigen::Isometry3d person_from_world = world_from_person.inverse();
    EXPECT_LT(MaxDifference(world_from_camera[0], person_from_world * reference.world_from_camera),
              1e-4)
        << heading_deg;
    EXPECT_LT(MaxDifference(world_from_camera[1], person_from_world * other.world_from_camera),
              1e-4)
        << heading_deg;
    // Up is +Y: camera heights (1 m in the rig) come out exactly.
    EXPECT_NEAR(world_from_camera[0].translation().y(), 1.0, 1e-4);
    EXPECT_NEAR(world_from_camera[1].translation().y(), 1.0, 1e-4);
  }
}

TEST(WorldFrame, OriginBelowTheReferenceCamera) {
  const Camera reference = TwoKinectRig().cameras[0].camera;
  const Plane floor = FloorPlaneFromExtrinsics(reference.world_from_camera);
  WorldFrameOptions options;
  options.origin = WorldOrigin::kBelowReferenceCamera;
  Eigen::Isometry3d world_from_reference;
  const Eigen::Vector3d left = reference.camera_from_world() * Eigen::Vector3d(0.1, 1.0, 0.0);
  const Eigen::Vector3d right = reference.camera_from_world() * Eigen::Vector3d(-0.1, 1.0, 0.0);
  ASSERT_TRUE(WorldFromReference(floor, left, right, options, &world_from_reference).ok());
  // The camera centre lands 1 m above the origin.
  EXPECT_LT((world_from_reference.translation() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-9);
  EXPECT_LT(MaxDifference(Eigen::Isometry3d(world_from_reference.linear()),
                          Eigen::Isometry3d(reference.world_from_camera.linear())),
            1e-9);
}

TEST(WorldFrame, RefusesInputWithoutAHeading) {
  const Camera reference = TwoKinectRig().cameras[0].camera;
  const Plane floor = FloorPlaneFromExtrinsics(reference.world_from_camera);
  Eigen::Isometry3d world_from_reference;
  // Lying down / one joint above the other.
  const Eigen::Vector3d top = reference.camera_from_world() * Eigen::Vector3d(0.0, 1.3, 0.0);
  const Eigen::Vector3d bottom = reference.camera_from_world() * Eigen::Vector3d(0.02, 0.9, 0.0);
  Status status = WorldFromReference(floor, top, bottom, {}, &world_from_reference);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("no heading"), std::string::npos) << status.message();
  status = WorldFromReference(floor, top, top, {}, &world_from_reference);
  EXPECT_FALSE(status.ok());
  Eigen::Vector3d nan_joint = top;
  nan_joint.x() = std::nan("");
  EXPECT_FALSE(WorldFromReference(floor, nan_joint, bottom, {}, &world_from_reference).ok());
  EXPECT_FALSE(WorldFromReference(Plane(0, 2, 0, 1), top, bottom, {}, &world_from_reference).ok());

  // A camera that sees no floor.
  FloatImage empty(640, 480, 0.0f);
  std::vector<Eigen::Isometry3d> world_from_camera;
  status = WorldFromCameras(empty, reference.intrinsics, {}, top, bottom,
                            {Eigen::Isometry3d::Identity()}, {}, &world_from_camera);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("floor"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace mocap
