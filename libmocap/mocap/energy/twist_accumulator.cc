#include "mocap/energy/twist_accumulator.h"

#include <algorithm>

#include <glog/logging.h>

#include "mocap/energy/term.h"

namespace mocap {

Eigen::Vector3d PartShares::Position() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int s = 0; s < count; ++s) sum += point[s];
  return sum;
}

void SurfacePointShares(const BodyModel& body, const PosedSkeleton& posed, const int* vertices,
                        const double* barycentric, int count, PartShares* shares) {
  shares->count = 0;
  for (int k = 0; k < count; ++k) {
    if (barycentric[k] == 0) continue;
    const int v = vertices[k];
    DCHECK(v >= 0 && v < body.num_vertices());
    const SkinWeights& w = body.weights[v];
    const double sum =
        static_cast<double>(w.weights[0]) + w.weights[1] + w.weights[2] + w.weights[3];
    if (sum <= 0) continue;
    const Eigen::Vector3d rest = body.rest_vertices.col(v);
    for (int i = 0; i < 4; ++i) {
      if (w.weights[i] == 0) continue;
      const int p = w.parts[i];
      const double weight = barycentric[k] * w.weights[i] / sum;
      int slot = 0;
      while (slot < shares->count && shares->part[slot] != p) ++slot;
      if (slot == shares->count) {
        ++shares->count;
        shares->part[slot] = p;
        shares->weight[slot] = 0;
        shares->point[slot].setZero();
      }
      shares->weight[slot] += weight;
      shares->point[slot].noalias() += weight * (posed.world_from_rest(PartFromIndex(p)) * rest);
    }
  }
}

void TwistAccumulator::Begin(const EnergyContext& context) {
  const int size = context.layout.size();
  const int cameras = static_cast<int>(context.cameras.size());
  if (size != state_size_ || cameras != num_cameras_) {
    state_size_ = size;
    num_cameras_ = cameras;
    world_from_camera_rotation_.assign(cameras, Eigen::Matrix3d::Identity());
    columns_.assign(static_cast<size_t>(cameras) * kNumParts, PartColumns());
    blocks_.assign(static_cast<size_t>(cameras) * kNumParts * kNumParts, Matrix6::Zero());
    gradients_.assign(static_cast<size_t>(cameras) * kNumParts, Vector6::Zero());
    used_.assign(blocks_.size(), 0);
    used_slots_.clear();
    used_slots_.reserve(blocks_.size());
    full_.setZero(size, size);
  }
  cost_ = 0.0;
  residuals_ = 0;
  for (int c = 0; c < cameras; ++c) {
    const CameraTransform& transform = context.cameras[c].transform;
    world_from_camera_rotation_[c] = transform.rotation.transpose();
    // The correction C_c x = R(r)(x - p0) + p0 + t seen in the uncorrected world: rotation DoF k
    // has w = R^T J_l e_k, v = p0 x w; translation DoF k has w = 0, v = R^T e_k (docs/energy.md).
    const int offset = transform.correction_offset;
    for (int p = 0; p < kNumParts; ++p) {
      PartColumns& columns = columns_[c * kNumParts + p];
      const std::vector<int>& moving = context.posed.DofsMoving(PartFromIndex(p));
      const int n = static_cast<int>(moving.size()) + (offset >= 0 ? kNumCameraCorrectionDofs : 0);
      columns.indices.resize(n);
      columns.twists.resize(6, n);
      int column = 0;
      for (int dof : moving) {
        columns.indices[column] = dof;
        columns.twists.col(column++) = context.posed.DofTwist(dof);
      }
      if (offset < 0) continue;
      const Eigen::Matrix3d back = transform.correction_rotation.transpose();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d angular = back * transform.correction_left_jacobian.col(k);
        columns.indices[column] = offset + k;
        columns.twists.col(column++) << angular, transform.pivot.cross(angular);
      }
      for (int k = 0; k < 3; ++k) {
        columns.indices[column] = offset + 3 + k;
        columns.twists.col(column++) << Eigen::Vector3d::Zero(), back.col(k);
      }
    }
  }
}

TwistAccumulator::Vector6 TwistAccumulator::Phi(const Eigen::Vector3d& world_gradient,
                                                const PartShares& shares, int s) const {
  Vector6 phi;
  phi << shares.point[s].cross(world_gradient), shares.weight[s] * world_gradient;
  return phi;
}

void TwistAccumulator::Add(int camera, double residual, double weight,
                           const Eigen::Vector3d& gradient_in_camera, const PartShares& shares) {
  DCHECK(camera >= 0 && camera < num_cameras_) << "Begin() was not called";
  cost_ += weight * residual * residual;
  ++residuals_;
  const Eigen::Vector3d g = world_from_camera_rotation_[camera] * gradient_in_camera;
  Vector6 phi[PartShares::kMaxShares];
  for (int s = 0; s < shares.count; ++s) {
    phi[s] = Phi(g, shares, s);
    gradients_[camera * kNumParts + shares.part[s]].noalias() += (weight * residual) * phi[s];
  }
  for (int s = 0; s < shares.count; ++s) {
    const Vector6 weighted = weight * phi[s];
    for (int t = 0; t < shares.count; ++t) {
      const int p = shares.part[s], q = shares.part[t];
      if (p > q) continue;  // upper blocks only: (p, q) with p <= q holds phi_p phi_q^T
      const int slot = Slot(camera, p, q);
      if (!used_[slot]) {
        used_[slot] = 1;
        used_slots_.push_back(slot);
      }
      if (p == q) {
        // The upper triangle only (Eigen's triangular rank update is slow at this size).
        Matrix6& block = blocks_[slot];
        for (int j = 0; j < 6; ++j) {
          for (int i = 0; i <= j; ++i) block(i, j) += weighted[i] * phi[t][j];
        }
      } else {
        blocks_[slot].noalias() += weighted * phi[t].transpose();
      }
    }
  }
}

void TwistAccumulator::Row(int camera, const Eigen::Vector3d& gradient_in_camera,
                           const PartShares& shares, double* row) const {
  DCHECK(camera >= 0 && camera < num_cameras_) << "Begin() was not called";
  std::fill(row, row + state_size_, 0.0);
  const Eigen::Vector3d g = world_from_camera_rotation_[camera] * gradient_in_camera;
  for (int s = 0; s < shares.count; ++s) {
    const Vector6 phi = Phi(g, shares, s);
    const PartColumns& columns = columns_[camera * kNumParts + shares.part[s]];
    for (int k = 0; k < static_cast<int>(columns.indices.size()); ++k) {
      row[columns.indices[k]] += columns.twists.col(k).dot(phi);
    }
  }
}

void TwistAccumulator::AddTo(NormalEquations* system) {
  CHECK_EQ(system->size(), state_size_);
  system->cost += cost_;
  system->residuals += residuals_;
  cost_ = 0.0;
  residuals_ = 0;
  if (system->cost_only) {
    for (int slot : used_slots_) {
      blocks_[slot].setZero();
      used_[slot] = 0;
    }
    used_slots_.clear();
    for (Vector6& gradient : gradients_) gradient.setZero();
    return;
  }
  for (int c = 0; c < num_cameras_; ++c) {
    for (int p = 0; p < kNumParts; ++p) {
      Vector6& gradient = gradients_[c * kNumParts + p];
      if (gradient.isZero(0)) continue;
      const PartColumns& columns = columns_[c * kNumParts + p];
      for (int k = 0; k < static_cast<int>(columns.indices.size()); ++k) {
        system->jtr[columns.indices[k]] += columns.twists.col(k).dot(gradient);
      }
      gradient.setZero();
    }
  }
  // J^T J = sum over part pairs of Xi_p^T A_pq Xi_q (and its transpose for p != q), summed into
  // a full symmetric scratch whose upper triangle then goes into the system.
  bool any = false;
  for (int slot : used_slots_) {
    const int c = slot / (kNumParts * kNumParts);
    const int p = (slot / kNumParts) % kNumParts, q = slot % kNumParts;
    Matrix6 block = blocks_[slot];
    if (p == q) block.triangularView<Eigen::StrictlyLower>() = block.transpose();
    const PartColumns& a = columns_[c * kNumParts + p];
    const PartColumns& b = columns_[c * kNumParts + q];
    half_.noalias() = block * b.twists;
    product_.noalias() = a.twists.transpose() * half_;
    const auto& product = product_;
    for (int j = 0; j < static_cast<int>(b.indices.size()); ++j) {
      for (int i = 0; i < static_cast<int>(a.indices.size()); ++i) {
        full_(a.indices[i], b.indices[j]) += product(i, j);
        if (p != q) full_(b.indices[j], a.indices[i]) += product(i, j);
      }
    }
    blocks_[slot].setZero();
    used_[slot] = 0;
    any = true;
  }
  used_slots_.clear();
  if (!any) return;
  system->jtj.triangularView<Eigen::Upper>() += full_;
  full_.setZero();
}

}  // namespace mocap
