#include "mocap/calibration/world_frame.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glog/logging.h>

namespace mocap {

Status WorldFrameOptions::Validate() const {
  if (!(min_side_length_m > 0.0)) return Status::Error("min_side_length_m must be > 0");
  if (!(max_side_tilt_deg > 0.0 && max_side_tilt_deg < 90.0)) {
    return Status::Error("max_side_tilt_deg must be in (0, 90)");
  }
  return Status::Ok();
}

Status WorldFromReference(const Plane& floor_in_reference, const Eigen::Vector3d& left_in_reference,
                          const Eigen::Vector3d& right_in_reference,
                          const WorldFrameOptions& options,
                          Eigen::Isometry3d* world_from_reference) {
  CHECK(world_from_reference != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("world frame options"));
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

void KeepUpFacing(const CameraIntrinsics& intrinsics, const FloorFitOptions& floor, int radius,
                  FloatImage* depth) {
  const FloatImage input = *depth;
  const double min_cos = std::cos(floor.max_tilt_deg * M_PI / 180.0);
  const Eigen::Vector3d up = floor.up_in_camera.normalized();
  const int width = input.width(), height = input.height();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float& out = (*depth)(x, y);
      if (!(input(x, y) > 0.0f)) continue;
      if (x < radius || y < radius || x + radius >= width || y + radius >= height ||
          !(input(x - radius, y) > 0.0f) || !(input(x + radius, y) > 0.0f) ||
          !(input(x, y - radius) > 0.0f) || !(input(x, y + radius) > 0.0f)) {
        out = 0.0f;
        continue;
      }
      auto point = [&](int u, int v) {
        return intrinsics.Unproject(Eigen::Vector2d(u, v), input(u, v));
      };
      Eigen::Vector3d normal = (point(x + radius, y) - point(x - radius, y))
                                   .cross(point(x, y + radius) - point(x, y - radius));
      const double length = normal.norm();
      if (!(length > 0) || std::abs(normal.dot(up)) < min_cos * length) out = 0.0f;
    }
  }
}

void AppendUpFacingPoints(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                          const FloorFitOptions& floor, const Eigen::Isometry3d& to_from_camera,
                          std::vector<Eigen::Vector3d>* points) {
  FloatImage up_facing = depth_m;
  KeepUpFacing(intrinsics, floor, 3, &up_facing);
  for (int y = 0; y < up_facing.height(); y += floor.stride) {
    for (int x = 0; x < up_facing.width(); x += floor.stride) {
      const float z = up_facing(x, y);
      if (z > 0.0f && std::isfinite(z)) {
        points->push_back(to_from_camera * intrinsics.Unproject(Eigen::Vector2d(x, y), z));
      }
    }
  }
}

Status FeetFloorOptions::Validate() const {
  if (!(ankle_height_m >= 0.0 && ankle_height_m < 0.5)) {
    return Status::Error("ankle_height_m must be in [0, 0.5)");
  }
  if (!(person_weight > 0.0)) return Status::Error("person_weight must be > 0");
  if (min_frames < 1) return Status::Error("min_frames must be >= 1");
  return Status::Ok();
}

Status FloorFromFeet(const JointTrack& joints, const FeetFloorOptions& options, Plane* plane) {
  CHECK(plane != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("floor from the feet"));
  // The trunk's joints (most of the body's mass) and the ankles.
  const std::vector<std::string> trunk_names = {"neck",      "torso",         "left_hip",
                                                "right_hip", "left_shoulder", "right_shoulder"};
  std::vector<int> trunk;
  for (const std::string& name : trunk_names) trunk.push_back(joints.JointIndex(name));
  const int left_ankle = joints.JointIndex("left_ankle");
  const int right_ankle = joints.JointIndex("right_ankle");
  if (*std::min_element(trunk.begin(), trunk.end()) < 0 || left_ankle < 0 || right_ankle < 0) {
    return Status::Error(
        "floor from the feet: the joints need neck, torso, left_/right_ hip, shoulder and ankle");
  }
  // A person who keeps their balance holds the centre of mass above the feet, however the trunk
  // leans (a batting stance leans ~20 degrees): up is the mean direction from the ankles'
  // midpoint to the trunk's centroid.
  Eigen::Vector3d up_sum = Eigen::Vector3d::Zero();
  std::vector<int> used;
  for (int k = 0; k < joints.num_frames(); ++k) {
    const std::vector<Eigen::Vector3d>& p = joints.positions[k];
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const int j : trunk) centroid += p[j] / static_cast<double>(trunk.size());
    const Eigen::Vector3d rise = centroid - 0.5 * (p[left_ankle] + p[right_ankle]);
    if (!rise.allFinite() || !(rise.norm() > 0.3)) continue;
    up_sum += rise.normalized();
    used.push_back(k);
  }
  if (static_cast<int>(used.size()) < options.min_frames) {
    return Status::Error("floor from the feet: " + std::to_string(used.size()) +
                         " frames with the trunk and both ankles, need " +
                         std::to_string(options.min_frames));
  }
  Eigen::Vector3d up = up_sum.normalized();
  if (!options.level_axes.empty()) {
    Eigen::Matrix3d normal = options.person_weight * Eigen::Matrix3d::Identity();
    for (const Eigen::Vector3d& axis : options.level_axes) {
      const Eigen::Vector3d a = axis.normalized();
      normal += a * a.transpose();
    }
    const Eigen::Vector3d level = normal.ldlt().solve(options.person_weight * up);
    if (level.allFinite() && level.norm() > 0) up = level.normalized();
  }
  std::vector<double> lower_ankle;
  for (const int k : used) {
    const std::vector<Eigen::Vector3d>& p = joints.positions[k];
    lower_ankle.push_back(std::min(up.dot(p[left_ankle]), up.dot(p[right_ankle])));
  }
  std::nth_element(lower_ankle.begin(), lower_ankle.begin() + lower_ankle.size() / 2,
                   lower_ankle.end());
  const double floor_along_up = lower_ankle[lower_ankle.size() / 2] - options.ankle_height_m;
  // up . p + d = 0 on the floor; the camera (origin) must be above it: d > 0.
  if (!(floor_along_up < 0.0)) {
    return Status::Error("floor from the feet: the camera would be below the feet");
  }
  *plane << up, -floor_along_up;
  return Status::Ok();
}

}  // namespace mocap
