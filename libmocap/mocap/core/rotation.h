#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mocap {

// Cross-product matrix: Skew(a) * b == a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// SO(3) exponential of a rotation vector (axis * angle) and its inverse, the logarithm, which
// returns the vector with angle in [0, pi].
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& rotation_vector);
Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation);

// Left Jacobian of SO(3): for R = exp(w) and a fixed x, d(R x)/dw = -Skew(R x) * LeftJacobian(w).
Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& rotation_vector);

// Rigid transforms as 4x4 row-major arrays (the file form of DESIGN.md §3).
Eigen::Isometry3d IsometryFromRowMajor(const double* values16);
void RowMajorFromIsometry(const Eigen::Isometry3d& transform, double* values16);

// True when the 3x3 block is a rotation (orthonormal, det +1) within tolerance and the last row is
// (0 0 0 1).
bool IsRigidTransform(const Eigen::Matrix4d& matrix, double tolerance = 1e-6);

}  // namespace mocap
