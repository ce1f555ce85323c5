#include "mocap/preprocess/capture_cylinder.h"

#include <algorithm>

#include <glog/logging.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace mocap {

Eigen::Vector3d CaptureCentre(const std::vector<Camera>& cameras) {
  CHECK(!cameras.empty());
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Camera& camera : cameras) {
    const Eigen::Vector3d origin = camera.world_from_camera.translation();
    const Eigen::Vector3d axis = camera.world_from_camera.linear().col(2).normalized();
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    a += projector;
    b += projector * origin;
  }
  const Eigen::Vector3d ahead = cameras[0].world_from_camera * Eigen::Vector3d(0, 0, 2.5);
  // a is symmetric positive semi-definite: singular (one camera, parallel axes) when its smallest
  // eigenvalue vanishes against the largest.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(a, Eigen::EigenvaluesOnly);
  const double condition = eigen.eigenvalues()(0) / std::max(eigen.eigenvalues()(2), 1e-12);
  const Eigen::Vector3d centre = condition > 1e-3 ? Eigen::Vector3d(a.ldlt().solve(b)) : ahead;
  return centre.allFinite() ? centre : ahead;
}

void KeepInsideCaptureCylinder(const Camera& camera, const Eigen::Vector3d& centre, double radius_m,
                               DepthImage* depth_mm) {
  const CameraIntrinsics& k = camera.intrinsics;
  CHECK(depth_mm->width() == k.width && depth_mm->height() == k.height);
  const double radius2 = radius_m * radius_m;
  for (int y = 0; y < k.height; ++y) {
    uint16_t* row = depth_mm->row(y);
    for (int x = 0; x < k.width; ++x) {
      if (row[x] == 0) continue;
      const Eigen::Vector3d p =
          camera.world_from_camera * k.Unproject(Eigen::Vector2d(x, y), 0.001 * row[x]);
      const double dx = p.x() - centre.x(), dz = p.z() - centre.z();
      if (dx * dx + dz * dz > radius2) row[x] = 0;
    }
  }
}

}  // namespace mocap
