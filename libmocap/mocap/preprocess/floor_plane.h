#pragma once

// The floor plane in a camera's frame, from the rig's extrinsics or fitted to the depth cloud.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

// A plane n . p + d = 0 stored as (n, d) with |n| = 1. Floor planes are oriented with n
// pointing up, into the room, so the signed height of a point above the floor is n . p + d.
using Plane = Eigen::Vector4d;

inline double SignedDistance(const Plane& plane, const Eigen::Vector3d& point) {
  return plane.head<3>().dot(point) + plane(3);
}

// The world floor y = 0 (DESIGN.md §3) expressed in the camera frame, normal up.
Plane FloorPlaneFromExtrinsics(const Eigen::Isometry3d& world_from_camera);

struct FloorFitOptions {
  // RANSAC hypotheses (three-point planes).
  int iterations = 300;
  // Points within this distance of a plane are its inliers.
  double inlier_distance_m = 0.02;
  // Only planes whose normal is within this angle of `up_in_camera` are floor candidates, so a
  // wall is never taken for the floor.
  double max_tilt_deg = 35.0;
  // The room's up direction as the camera sees it: -y for a camera held upright (OpenCV axes).
  Eigen::Vector3d up_in_camera = Eigen::Vector3d(0.0, -1.0, 0.0);
  // Every stride-th pixel in x and y is used.
  int stride = 4;
  // A floor must have at least this share of the sampled points as inliers.
  double min_inlier_fraction = 0.05;
  // Seed of the hypothesis sampler: the same input gives the same plane.
  uint32_t seed = 1;

  Status Validate() const;
};

// RANSAC fit of the dominant up-facing plane to a depth image (metres, 0 = none), refined by
// least squares on its inliers. Errors when no candidate plane has enough inliers (e.g. the
// camera does not see the floor).
Status FitFloorPlane(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                     const FloorFitOptions& options, Plane* plane, int* num_inliers = nullptr);

// The RANSAC floor of FitFloorPlane (floor.iterations three-point planes within floor.max_tilt_deg
// of floor.up_in_camera, inliers within floor.inlier_distance_m, the origin above it, refined by
// least squares) fitted to points (camera-frame metres; of any number of views in one frame). The
// floor needs floor.min_inlier_fraction of the points and at least min_points, and its inliers must
// spread at least min_spread_m (standard deviation) along both directions of the plane: a plane
// through a small patch (the person's shoulders, one tile) is not determined well enough to be the
// floor. Errors say the best support.
Status FitFloorToPoints(const std::vector<Eigen::Vector3d>& points, const FloorFitOptions& floor,
                        int min_points, Plane* plane, int* num_inliers = nullptr,
                        double min_spread_m = 0.0);

}  // namespace mocap
