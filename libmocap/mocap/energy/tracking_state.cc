#include "mocap/energy/tracking_state.h"

#include <glog/logging.h>

#include "mocap/core/rotation.h"
#include "mocap/energy/twist_accumulator.h"

namespace mocap {

Eigen::VectorXd StateFromBodyPose(const StateLayout& layout, const BodyPose& pose) {
  Eigen::VectorXd state = Eigen::VectorXd::Zero(layout.size());
  state.head<kNumBodyDofs>() = pose;
  return state;
}

Eigen::Isometry3d CameraCorrection(const StateLayout& layout, const Eigen::VectorXd& state,
                                   int camera, const Eigen::Vector3d& pivot) {
  CHECK_EQ(state.size(), layout.size());
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
  const int offset = layout.CameraOffset(camera);
  if (offset < 0) return correction;
  CHECK_LT(camera, layout.num_cameras);
  const Eigen::Matrix3d rotation = RotationFromVector(state.segment<3>(offset));
  correction.linear() = rotation;
  correction.translation() = pivot + state.segment<3>(offset + 3) - rotation * pivot;
  return correction;
}

void ChangeCorrectionPivot(const StateLayout& layout, const Eigen::Vector3d& old_pivot,
                           const Eigen::Vector3d& new_pivot, Eigen::VectorXd* state) {
  CHECK_EQ(state->size(), layout.size());
  for (int c = 1; c < layout.num_cameras; ++c) {
    const int offset = layout.CameraOffset(c);
    const Eigen::Matrix3d rotation = RotationFromVector(state->segment<3>(offset));
    state->segment<3>(offset + 3) +=
        (rotation - Eigen::Matrix3d::Identity()) * (new_pivot - old_pivot);
  }
}

CameraTransform MakeCameraTransform(const StateLayout& layout, const Eigen::VectorXd& state,
                                    int camera_index, const Camera& camera,
                                    const Eigen::Vector3d& pivot) {
  CHECK_EQ(state.size(), layout.size());
  CHECK_GE(camera_index, 0);
  CHECK_LT(camera_index, layout.num_cameras);
  CameraTransform t;
  t.state_size = layout.size();
  const Eigen::Isometry3d camera_from_world = camera.camera_from_world();
  t.correction_offset = layout.CameraOffset(camera_index);
  t.camera_rotation = camera_from_world.linear();
  t.pivot = pivot;
  if (t.correction_offset >= 0) {
    const Eigen::Vector3d r = state.segment<3>(t.correction_offset);
    t.correction_rotation = RotationFromVector(r);
    t.correction_left_jacobian = SO3LeftJacobian(r);
  }
  t.camera_from_body_world =
      camera_from_world * CameraCorrection(layout, state, camera_index, pivot);
  t.rotation = t.camera_from_body_world.linear();
  t.translation = t.camera_from_body_world.translation();
  return t;
}

Camera RenderCamera(const Camera& camera, const CameraTransform& transform) {
  Camera render = camera;
  render.world_from_camera = transform.camera_from_body_world.inverse();
  return render;
}

void CameraPointJacobian(const CameraTransform& transform, const Eigen::Vector3d& world_point,
                         const PointJacobian& world_jacobian,
                         Eigen::Matrix<double, 3, Eigen::Dynamic>* jacobian) {
  const int size = transform.state_size;
  if (jacobian->cols() != size) jacobian->resize(3, size);
  jacobian->setZero();
  jacobian->leftCols<kNumBodyDofs>().noalias() = transform.rotation * world_jacobian;
  const int offset = transform.correction_offset;
  if (offset < 0) return;
  const Eigen::Vector3d arm = transform.correction_rotation * (world_point - transform.pivot);
  jacobian->block<3, 3>(0, offset).noalias() =
      -transform.camera_rotation * Skew(arm) * transform.correction_left_jacobian;
  jacobian->block<3, 3>(0, offset + 3) = transform.camera_rotation;
}

void CameraPointRow(const CameraTransform& transform, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& world_point, const PointJacobian& world_jacobian,
                    double* row) {
  // a^T R J = (R^T a)^T J: one 3-vector, then 36 three-term dot products.
  const Eigen::Vector3d world_a = transform.rotation.transpose() * a;
  Eigen::Map<Eigen::Matrix<double, 1, kNumBodyDofs>> body(row);
  body.noalias() = world_a.transpose() * world_jacobian;
  for (int k = kNumBodyDofs; k < transform.state_size; ++k) row[k] = 0.0;
  const int offset = transform.correction_offset;
  if (offset < 0) return;
  const Eigen::Vector3d camera_a = transform.camera_rotation.transpose() * a;
  const Eigen::Vector3d arm = transform.correction_rotation * (world_point - transform.pivot);
  // a^T (-R_cw Skew(arm) J_l) = (arm x camera_a)^T J_l, since -b^T Skew(arm) = (arm x b)^T.
  const Eigen::Vector3d rotation_row =
      transform.correction_left_jacobian.transpose() * arm.cross(camera_a);
  for (int k = 0; k < 3; ++k) {
    row[offset + k] = rotation_row[k];
    row[offset + 3 + k] = camera_a[k];
  }
}

void SurfacePointJacobian(const BodyModel& body, const PosedSkeleton& posed, const int* vertices,
                          const double* barycentric, int count, PointJacobian* jacobian) {
  // Per distinct part its share (SkinnedVertexJacobian's rule: each part's Jacobian at its own
  // point, here the share's weighted mean).
  PartShares shares;
  SurfacePointShares(body, posed, vertices, barycentric, count, &shares);
  jacobian->setZero();
  for (int s = 0; s < shares.count; ++s) {
    if (shares.weight[s] == 0) continue;
    posed.AddJacobian(PartFromIndex(shares.part[s]), shares.point[s] / shares.weight[s],
                      shares.weight[s], jacobian);
  }
}

}  // namespace mocap
