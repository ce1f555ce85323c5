#pragma once

// Normal equations of body-point residuals in twist form (docs/energy.md, "Twists"). Every DoF
// moves a point x rigidly attached to a part it moves by dx/dq_j = w_j x x + v_j (its twist,
// PosedSkeleton::DofTwist; the camera corrections too), so a residual r(x_in_camera) with world
// gradient g has the Jacobian entry dr/dq_j = xi_j . phi with phi = (x x g, g), whatever the DoF.
// A skinned point is a sum of part points (one per part of its skinning weights), and its row is
// sum_p Xi_p^T phi_p. The accumulator sums the 6x6 outer products phi_p phi_q^T per part pair and
// forms J^T J = sum_pq Xi_p^T A_pq Xi_q once at the end: per residual 21-36 multiply-adds per part
// pair instead of the (DoFs moving the point)^2 of a dense row, with the same result.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"

namespace mocap {

struct EnergyContext;
struct NormalEquations;

// A body point as the sum of its parts' shares: x = sum_s point[s], where point[s] is the
// weighted sum of part[s]'s own transforms of the rest vertices involved and weight[s] their total
// weight (the shares' weights sum to 1). Parts are distinct.
struct PartShares {
  static constexpr int kMaxShares = 12;  // 3 vertices x 4 skinning weights
  int count = 0;
  std::array<int, kMaxShares> part;
  std::array<double, kMaxShares> weight;
  std::array<Eigen::Vector3d, kMaxShares> point;

  Eigen::Vector3d Position() const;
};

// The shares of the surface point sum_k b_k x_{v_k}(q) of skinned vertices v_k with barycentric
// weights b (count <= 3). Skinning weights are divided by their sum, as SkinVertices does.
void SurfacePointShares(const BodyModel& body, const PosedSkeleton& posed, const int* vertices,
                        const double* barycentric, int count, PartShares* shares);

class TwistAccumulator {
 public:
  // Sets up the DoF twists at the context's state (its posed skeleton and camera transforms) and
  // clears the sums. Allocates only on the first call or when the layout changes.
  void Begin(const EnergyContext& context);

  // One residual of camera `camera` whose value depends on a body point with the given shares:
  // `gradient_in_camera` is dr/d(x_in_camera) (the point as the camera sees it, through the
  // camera's transform). Adds weight * (phi phi^T, r phi, r^2).
  void Add(int camera, double residual, double weight, const Eigen::Vector3d& gradient_in_camera,
           const PartShares& shares);

  // The residual's dense Jacobian row over the state (layout size entries, all written), for
  // tests and the residual recorder.
  void Row(int camera, const Eigen::Vector3d& gradient_in_camera, const PartShares& shares,
           double* row) const;

  // Adds the sums to `system` (upper triangle of jtj, jtr, cost, residuals) and clears them.
  void AddTo(NormalEquations* system);

 private:
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  // The state columns that move a part's points as one camera sees them, and their twists.
  struct PartColumns {
    std::vector<int> indices;
    Eigen::Matrix<double, 6, Eigen::Dynamic> twists;
  };
  int Slot(int camera, int p, int q) const { return (camera * kNumParts + p) * kNumParts + q; }
  Vector6 Phi(const Eigen::Vector3d& world_gradient, const PartShares& shares, int s) const;

  int state_size_ = 0;
  int num_cameras_ = 0;
  std::vector<Eigen::Matrix3d> world_from_camera_rotation_;  // transform.rotation^T per camera
  std::vector<PartColumns> columns_;                         // camera * kNumParts + part
  std::vector<Matrix6> blocks_;     // Slot(camera, p, q), p <= q: sum of w phi_p phi_q^T
  std::vector<Vector6> gradients_;  // camera * kNumParts + part: sum of w r phi_p
  std::vector<char> used_;          // per block
  std::vector<int> used_slots_;
  double cost_ = 0.0;
  int residuals_ = 0;
  // Assembly scratch; a part's columns are at most 36 body DoFs + 6 of its camera.
  static constexpr int kMaxColumns = kNumBodyDofs + 6;
  Eigen::MatrixXd full_;
  Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxColumns> half_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxColumns, kMaxColumns>
      product_;
};

}  // namespace mocap
