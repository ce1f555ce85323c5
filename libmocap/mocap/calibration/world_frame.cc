#include "mocap/calibration/world_frame.h"

#include <cmath>
#include <sstream>

#include <glog/logging.h>

namespace mocap {

bool WorldFrameOptions::IsValid(std::string* error) const {
  if (!(min_side_length_m > 0.0)) {
    *error = "min_side_length_m must be > 0";
  } else if (!(max_side_tilt_deg > 0.0 && max_side_tilt_deg < 90.0)) {
    *error = "max_side_tilt_deg must be in (0, 90)";
  } else {
    return true;
  }
  return false;
}

Status WorldFromReference(const Plane& floor_in_reference, const Eigen::Vector3d& left_in_reference,
                          const Eigen::Vector3d& right_in_reference,
                          const WorldFrameOptions& options,
                          Eigen::Isometry3d* world_from_reference) {
  CHECK(world_from_reference != nullptr);
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("world frame options: " + error);
  if (!floor_in_reference.allFinite() ||
      std::abs(floor_in_reference.head<3>().norm() - 1.0) > 1e-6) {
    return Status::Error("world frame: the floor plane is not finite with a unit normal");
  }
  if (!left_in_reference.allFinite() || !right_in_reference.allFinite()) {
    return Status::Error("world frame: a left / right joint is not finite");
  }
  const Eigen::Vector3d up = floor_in_reference.head<3>();
  const Eigen::Vector3d side = left_in_reference - right_in_reference;
  const Eigen::Vector3d side_flat = side - side.dot(up) * up;
  const double tilt_deg = std::atan2(std::abs(side.dot(up)), side_flat.norm()) * 180.0 / M_PI;
  if (side_flat.norm() < options.min_side_length_m || tilt_deg > options.max_side_tilt_deg) {
    std::ostringstream out;
    out << "world frame: the left and right joints give no heading (" << side_flat.norm()
        << " m apart along the floor, tilted " << tilt_deg
        << " deg from it; need >= " << options.min_side_length_m
        << " m and <= " << options.max_side_tilt_deg
        << " deg): the person should stand upright facing the cameras at the start";
    return Status::Error(out.str());
  }
  // World axes in the reference frame: +X the subject's left, +Y up, +Z = X x Y its facing.
  const Eigen::Vector3d x = side_flat.normalized();
  const Eigen::Vector3d z = x.cross(up);
  Eigen::Matrix3d world_from_reference_rotation;
  world_from_reference_rotation.row(0) = x.transpose();
  world_from_reference_rotation.row(1) = up.transpose();
  world_from_reference_rotation.row(2) = z.transpose();
  const Eigen::Vector3d above =
      options.origin == WorldOrigin::kBelowPerson
          ? Eigen::Vector3d(0.5 * (left_in_reference + right_in_reference))
          : Eigen::Vector3d::Zero();
  const Eigen::Vector3d origin = above - SignedDistance(floor_in_reference, above) * up;
  world_from_reference->setIdentity();
  world_from_reference->linear() = world_from_reference_rotation;
  world_from_reference->translation() = -world_from_reference_rotation * origin;
  return Status::Ok();
}

Status WorldFromCameras(const FloatImage& reference_depth_m,
                        const CameraIntrinsics& reference_intrinsics,
                        const FloorFitOptions& floor_options,
                        const Eigen::Vector3d& left_in_reference,
                        const Eigen::Vector3d& right_in_reference,
                        const std::vector<Eigen::Isometry3d>& reference_from_camera,
                        const WorldFrameOptions& options,
                        std::vector<Eigen::Isometry3d>* world_from_camera) {
  CHECK(world_from_camera != nullptr);
  for (size_t i = 0; i < reference_from_camera.size(); ++i) {
    if (!reference_from_camera[i].matrix().allFinite()) {
      return Status::Error("world frame: reference_from_camera " + std::to_string(i) +
                           " is not finite");
    }
  }
  Plane floor;
  MOCAP_RETURN_IF_ERROR(
      FitFloorPlane(reference_depth_m, reference_intrinsics, floor_options, &floor)
          .WithContext("world frame: reference camera floor"));
  Eigen::Isometry3d world_from_reference;
  MOCAP_RETURN_IF_ERROR(WorldFromReference(floor, left_in_reference, right_in_reference, options,
                                           &world_from_reference));
  world_from_camera->clear();
  for (const Eigen::Isometry3d& transform : reference_from_camera) {
    world_from_camera->push_back(world_from_reference * transform);
  }
  return Status::Ok();
}

}  // namespace mocap
