#include "mocap/preprocess/floor_plane.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>

namespace mocap {

Plane FloorPlaneFromExtrinsics(const Eigen::Isometry3d& world_from_camera) {
  // y_world = e_y . (R p + t) = (R' e_y) . p + t_y.
  Plane plane;
  plane.head<3>() = world_from_camera.linear().row(1).transpose();
  plane(3) = world_from_camera.translation().y();
  return plane;
}

Status FloorFitOptions::Validate() const {
  if (iterations < 1 || stride < 1) {
    return Status::Error("floor fit: iterations and stride must be >= 1");
  }
  if (!(inlier_distance_m > 0.0)) return Status::Error("floor fit: inlier_distance_m must be > 0");
  if (!(max_tilt_deg >= 0.0 && max_tilt_deg <= 90.0)) {
    return Status::Error("floor fit: max_tilt_deg must be in [0, 90]");
  }
  if (!(up_in_camera.norm() > 0.0) || !up_in_camera.allFinite()) {
    return Status::Error("floor fit: up_in_camera must be a non-zero vector");
  }
  return Status::Ok();
}

namespace {

int CountInliers(const std::vector<Eigen::Vector3d>& points, const Plane& plane, double distance) {
  int count = 0;
  for (const Eigen::Vector3d& p : points) count += std::abs(SignedDistance(plane, p)) < distance;
  return count;
}

// Least squares on the inliers of `reference`: their centroid and smallest principal axis.
// *spread (if given) becomes the inliers' standard deviation along the plane's narrower direction.
Plane FitPlane(const std::vector<Eigen::Vector3d>& points, const Plane& reference, double distance,
               double* spread = nullptr) {
  if (spread != nullptr) *spread = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int n = 0;
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(SignedDistance(reference, p)) < distance) {
      centroid += p;
      ++n;
    }
  }
  if (n < 3) return reference;
  centroid /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(SignedDistance(reference, p)) < distance) {
      const Eigen::Vector3d q = p - centroid;
      scatter += q * q.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (normal.dot(reference.head<3>()) < 0) normal = -normal;
  if (spread != nullptr) *spread = std::sqrt(std::max(0.0, solver.eigenvalues()(1) / n));
  Plane plane;
  plane << normal, -normal.dot(centroid);
  return plane;
}

}  // namespace

Status FitFloorPlane(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                     const FloorFitOptions& options, Plane* plane, int* num_inliers) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  if (depth_m.width() != intrinsics.width || depth_m.height() != intrinsics.height) {
    return Status::Error("floor fit: depth image is " + std::to_string(depth_m.width()) + "x" +
                         std::to_string(depth_m.height()) + ", the camera " +
                         std::to_string(intrinsics.width) + "x" +
                         std::to_string(intrinsics.height));
  }
  std::vector<Eigen::Vector3d> points;
  points.reserve(depth_m.size() / (options.stride * options.stride) + 1);
  for (int y = 0; y < depth_m.height(); y += options.stride) {
    for (int x = 0; x < depth_m.width(); x += options.stride) {
      const float z = depth_m(x, y);
      if (z > 0.0f && std::isfinite(z)) points.push_back(intrinsics.Unproject({x, y}, z));
    }
  }
  if (points.size() < 3) return Status::Error("floor fit: fewer than 3 depth points");
  return FitFloorToPoints(points, options, 0, plane, num_inliers);
}

Status FitFloorToPoints(const std::vector<Eigen::Vector3d>& points, const FloorFitOptions& floor,
                        int min_points, Plane* plane, int* num_inliers, double min_spread_m) {
  MOCAP_RETURN_IF_ERROR(floor.Validate());
  if (points.size() < 3) return Status::Error("floor fit: fewer than 3 up-facing points");
  const Eigen::Vector3d up = floor.up_in_camera.normalized();
  const double min_cos = std::cos(floor.max_tilt_deg * M_PI / 180.0);
  std::mt19937 rng(floor.seed);
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  Plane best = Plane::Zero();
  int best_count = 0;
  for (int it = 0; it < floor.iterations; ++it) {
    const Eigen::Vector3d& a = points[pick(rng)];
    const Eigen::Vector3d& b = points[pick(rng)];
    const Eigen::Vector3d& c = points[pick(rng)];
    Eigen::Vector3d normal = (b - a).cross(c - a);
    const double norm = normal.norm();
    if (norm < 1e-9) continue;
    normal /= norm;
    if (normal.dot(up) < 0) normal = -normal;
    if (normal.dot(up) < min_cos) continue;
    Plane candidate;
    candidate << normal, -normal.dot(a);
    if (candidate(3) <= 0.0) continue;  // the camera must be above its floor (not a ceiling)
    const int count = CountInliers(points, candidate, floor.inlier_distance_m);
    if (count > best_count) {
      best_count = count;
      best = candidate;
    }
  }
  const int min_count = std::max({3, min_points,
                                  static_cast<int>(std::ceil(floor.min_inlier_fraction *
                                                             static_cast<double>(points.size())))});
  if (best_count < min_count) {
    return Status::Error("floor fit: no up-facing plane with enough support (best " +
                         std::to_string(best_count) + " of " + std::to_string(points.size()) +
                         " points, need " + std::to_string(min_count) + ")");
  }
  // Two refinement rounds: the inliers of the refined plane are a little different.
  double spread = 0.0;
  for (int round = 0; round < 2; ++round) {
    best = FitPlane(points, best, floor.inlier_distance_m, &spread);
  }
  if (spread < min_spread_m) {
    std::ostringstream out;
    out << "floor fit: the best up-facing plane (" << best_count << " of " << points.size()
        << " points) spreads only " << spread << " m, need " << min_spread_m << " m";
    return Status::Error(out.str());
  }
  *plane = best;
  if (num_inliers != nullptr) *num_inliers = CountInliers(points, best, floor.inlier_distance_m);
  return Status::Ok();
}

}  // namespace mocap
