#include "mocap/geometry/depth_cloud.h"

#include <cmath>
#include <string>
#include <vector>

#include "mocap/geometry/depth_normals.h"

namespace mocap {

Status DepthCloudOptions::Validate() const {
  if (stride < 1) return Status::Error("depth cloud: stride must be >= 1");
  if (!(min_depth_m >= 0 && max_depth_m > min_depth_m)) {
    return Status::Error("depth cloud: need 0 <= min_depth_m < max_depth_m");
  }
  if (normal_radius < 1) return Status::Error("depth cloud: normal_radius must be >= 1");
  if (!(max_depth_jump_m > 0)) {
    return Status::Error("depth cloud: max_depth_jump_m must be positive");
  }
  return Status::Ok();
}

Status DepthCloud(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                  const DepthCloudOptions& options, Eigen::Matrix3Xd* points,
                  Eigen::Matrix3Xd* normals) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  const int width = intrinsics.width, height = intrinsics.height;
  if (depth_m.width() != width || depth_m.height() != height) {
    return Status::Error("depth cloud: depth image is " + std::to_string(depth_m.width()) + "x" +
                         std::to_string(depth_m.height()) + ", the camera " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  const float min_z = static_cast<float>(options.min_depth_m);
  const float max_z = static_cast<float>(options.max_depth_m);
  const int r = options.normal_radius;
  const float max_jump = static_cast<float>(options.max_depth_jump_m * r);
  auto valid = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= width || y >= height) return false;
    const float z = depth_m(x, y);
    return z >= min_z && z <= max_z;
  };
  std::vector<Eigen::Vector3d> p, n;
  p.reserve(static_cast<size_t>(width / options.stride + 1) * (height / options.stride + 1));
  n.reserve(p.capacity());
  for (int y = 0; y < height; y += options.stride) {
    for (int x = 0; x < width; x += options.stride) {
      if (!valid(x, y)) continue;
      const float z = depth_m(x, y);
      // Neighbours on the same surface: within max_jump in depth.
      auto usable = [&](int u, int v) {
        return valid(u, v) && std::abs(depth_m(u, v) - z) <= max_jump;
      };
      auto point = [&](int u, int v) {
        return intrinsics.Unproject(Eigen::Vector2d(u, v), depth_m(u, v));
      };
      Eigen::Vector3d normal;
      if (!NormalFromNeighbours(x, y, r, usable, point, &normal)) continue;
      const Eigen::Vector3d centre = point(x, y);
      if (normal.dot(centre) > 0) normal = -normal;  // towards the camera
      p.push_back(centre);
      n.push_back(normal);
    }
  }
  points->resize(3, static_cast<Eigen::Index>(p.size()));
  normals->resize(3, static_cast<Eigen::Index>(n.size()));
  for (size_t i = 0; i < p.size(); ++i) {
    points->col(static_cast<Eigen::Index>(i)) = p[i];
    normals->col(static_cast<Eigen::Index>(i)) = n[i];
  }
  return Status::Ok();
}

}  // namespace mocap
