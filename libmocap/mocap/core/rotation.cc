#include "mocap/core/rotation.h"

#include <cmath>

namespace mocap {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(rotation_vector);
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);
  return angle_axis.angle() * angle_axis.axis();
}

Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d K = Skew(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * K +
         (theta - std::sin(theta)) / (t2 * theta) * K * K;
}

Eigen::Isometry3d IsometryFromRowMajor(const double* values16) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = values16[4 * r + c];
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = m.topLeftCorner<3, 3>();
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

void RowMajorFromIsometry(const Eigen::Isometry3d& transform, double* values16) {
  const Eigen::Matrix4d m = transform.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) values16[4 * r + c] = m(r, c);
}

bool IsRigidTransform(const Eigen::Matrix4d& m, double tolerance) {
  if (!m.allFinite()) return false;
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (!(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), tolerance)) {
    if (((r.transpose() * r) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tolerance)
      return false;
  }
  if (std::abs(r.determinant() - 1.0) > tolerance) return false;
  return std::abs(m(3, 0)) <= tolerance && std::abs(m(3, 1)) <= tolerance &&
         std::abs(m(3, 2)) <= tolerance && std::abs(m(3, 3) - 1.0) <= tolerance;
}

}  // namespace mocap
