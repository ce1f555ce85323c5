#pragma once

// The tracked state (DESIGN.md §1.3, docs/energy.md): the 36 body DoFs followed, for every camera
// beyond the first, by a 6-DoF correction of how that camera sees the body (the paper's 42 for two
// cameras). Camera c > 0 sees the world point x at
//   x_in_camera_c = camera_from_world_c * C_c * x,   C_c x = R(r_c) (x - p0) + p0 + t_c,
// with r_c (rotation vector, radians) then t_c (metres) in the state and p0 a pivot near the body
// (its position at the start of the frame), so that r_c and t_c are nearly decoupled. Camera 0
// has no correction (C_0 = identity): it fixes the world.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/camera.h"

namespace mocap {

constexpr int kNumCameraCorrectionDofs = 6;

struct StateLayout {
  int num_cameras = 1;

  // 36 + 6 (num_cameras - 1).
  int size() const {
    return kNumBodyDofs + kNumCameraCorrectionDofs * (num_cameras > 1 ? num_cameras - 1 : 0);
  }
  // State index of camera c's r_c (t_c follows at +3); -1 for camera 0, which has none.
  int CameraOffset(int camera) const {
    return camera <= 0 ? -1 : kNumBodyDofs + kNumCameraCorrectionDofs * (camera - 1);
  }
};

// The body pose part of a state (its first 36 entries).
inline BodyPose BodyPoseOfState(const Eigen::VectorXd& state) {
  return state.head<kNumBodyDofs>();
}

// A state for the layout: the body pose and zero corrections.
Eigen::VectorXd StateFromBodyPose(const StateLayout& layout, const BodyPose& pose);

// C_c as a world-to-world transform (identity for camera 0).
Eigen::Isometry3d CameraCorrection(const StateLayout& layout, const Eigen::VectorXd& state,
                                   int camera, const Eigen::Vector3d& pivot);

// Re-expresses every correction of *state for a new pivot so that the transforms C_c do not
// change: t' = t + (R(r) - I)(new_pivot - old_pivot).
void ChangeCorrectionPivot(const StateLayout& layout, const Eigen::Vector3d& old_pivot,
                           const Eigen::Vector3d& new_pivot, Eigen::VectorXd* state);

// How camera c sees the body at one state: x_in_camera = rotation * x_world + translation, with
// what the Jacobian needs. Built once per camera and linearisation point (MakeCameraTransform).
struct CameraTransform {
  int state_size = kNumBodyDofs;  // StateLayout::size()
  int correction_offset = -1;     // StateLayout::CameraOffset, -1 = no correction
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R_cw R(r_c)
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Matrix3d camera_rotation = Eigen::Matrix3d::Identity();      // R_cw
  Eigen::Matrix3d correction_rotation = Eigen::Matrix3d::Identity();  // R(r_c)
  Eigen::Matrix3d correction_left_jacobian = Eigen::Matrix3d::Identity();  // J_l(r_c)
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  // camera_from_world * C_c as one transform; its inverse is the world_from_camera to render with.
  Eigen::Isometry3d camera_from_body_world = Eigen::Isometry3d::Identity();

  Eigen::Vector3d Apply(const Eigen::Vector3d& world) const {
    return rotation * world + translation;
  }
  // World point (as the body model has it) that camera c sees at `in_camera`.
  Eigen::Vector3d Unapply(const Eigen::Vector3d& in_camera) const {
    return rotation.transpose() * (in_camera - translation);
  }
};

CameraTransform MakeCameraTransform(const StateLayout& layout, const Eigen::VectorXd& state,
                                    int camera_index, const Camera& camera,
                                    const Eigen::Vector3d& pivot);

// The camera to render the body with so that the render shows what camera c sees through C_c:
// the same intrinsics, world_from_camera = C_c^-1 * world_from_camera_c.
Camera RenderCamera(const Camera& camera, const CameraTransform& transform);

// d(x_in_camera)/d(state), 3 x layout size, for a body point at `world_point` whose world
// Jacobian (over the 36 body DoFs) is `world_jacobian`: the body columns are
// rotation * world_jacobian, the correction columns -R_cw Skew(R(r_c)(x - p0)) J_l(r_c) (rotation)
// and R_cw (translation). *jacobian is resized (3 x state_size) when its size differs.
void CameraPointJacobian(const CameraTransform& transform, const Eigen::Vector3d& world_point,
                         const PointJacobian& world_jacobian,
                         Eigen::Matrix<double, 3, Eigen::Dynamic>* jacobian);

// The same contracted with a 3-vector: row = a^T d(x_in_camera)/d(state), written into `row`
// (state_size entries, every entry written). The per-pixel form: a residual a . x_in_camera + b.
void CameraPointRow(const CameraTransform& transform, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& world_point, const PointJacobian& world_jacobian,
                    double* row);

// World Jacobian of the surface point sum_k b_k x_{v_k}(q) of a triangle (skinned vertices v_k,
// barycentric weights b summing to 1): the rigid Jacobians of the parts involved, each taken once
// at its blended point (rigid Jacobians are affine in the point), so it costs one chain walk per
// distinct part rather than one per vertex and weight. Exact: equals sum_k b_k
// SkinnedVertexJacobian(v_k).
void SurfacePointJacobian(const BodyModel& body, const PosedSkeleton& posed, const int* vertices,
                          const double* barycentric, int count, PointJacobian* jacobian);

}  // namespace mocap
