#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/energy/term.h"
#include "mocap/geometry/point_grid.h"

namespace mocap {

struct ExtraTermOptions {
  // An observed point is the depth term's (and not used here) when its pixel is rendered with a
  // depth within this of the observed one (metres); the paper's 5 cm. The rest — observed-only
  // pixels and |difference| >= this — are the extra term's (regions 2 and 4 of DESIGN.md §1.4).
  double min_difference_m = 0.05;
  // Use the observed points whose pixel x and y are multiples of this; it must be a multiple of
  // the render stride (0 = the render stride). Residuals are weighted by stride^2.
  int stride = 0;
  // Nearest model vertices examined per point (within max_distance_m, from a uniform grid over
  // the skinned vertices); the nearest whose normal is compatible is taken.
  int neighbours = 8;
  // Cell size of that grid (metres): only speed depends on it (the search is exact).
  double grid_cell_m = 0.03;
  // The tree is rebuilt at an Associate only when some vertex has moved more than this (metres)
  // since it was built; otherwise the neighbours are searched among the vertices' positions at
  // the build, so a found vertex is at most 2x this farther than the true nearest one. 0 =
  // rebuild every time. Within a frame the solver's later steps move the body by millimetres,
  // so this saves most builds (docs/energy.md).
  double tree_rebuild_distance_m = 0.0;
  // Compatible: the model normal (seen in the camera) and the observed normal (towards the
  // camera) differ by at most this angle, which keeps points off the far side of a limb.
  double max_normal_angle_deg = 60.0;
  // Points farther than this from their vertex are not associated (clutter the foreground kept).
  double max_distance_m = 0.5;

  Status Validate() const;
};

// Point-to-plane distance of the observed points the depth term does not explain to the model
// (docs/energy.md), per camera: each point p (camera frame) is associated with its nearest
// compatible skinned vertex v and that vertex's normal n (in the camera frame, held), and
//   r(q) = n . (x_v(q) - p),   x_v(q) = camera transform applied to the skinned vertex,
// with dr/dq = n^T d(x_v)/dq (skinning Jacobian rotated into the camera, plus the camera
// correction columns).
class ExtraTerm : public Term {
 public:
  explicit ExtraTerm(ExtraTermOptions options = {}, double weight = 1.0,
                     std::string name = "extra");
  ~ExtraTerm() override;

  const ExtraTermOptions& options() const { return options_; }

  Status BeginFrame(const EnergyContext& context) override;
  void Associate(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  // Points associated at the last Associate(), over all cameras and per camera.
  int num_points() const { return static_cast<int>(matches_.size()); }
  int num_points(int camera) const;
  // Points of the extra term's regions examined at the last Associate (associated or not).
  int num_candidates() const { return num_candidates_; }
  // kd-tree builds since construction (for tests and tuning).
  int num_tree_builds() const { return num_tree_builds_; }

 private:
  struct Match {
    Eigen::Vector3d point;   // observed, camera frame
    Eigen::Vector3d normal;  // model vertex normal at association, camera frame
    int32_t camera = 0;
    int32_t vertex = 0;
    float confidence = 1.0f;  // BodyModel::VertexConfidence of the vertex: scales the weight
  };
  int Stride(const CameraData& camera) const;

  ExtraTermOptions options_;
  PointGrid grid_;  // over the skinned vertices that have a normal
  std::vector<Match> matches_;
  int num_candidates_ = 0;
  int num_tree_builds_ = 0;
  // Reused buffers: tree points and their vertex ids, queries, and results.
  std::vector<float> tree_points_;
  std::vector<int> tree_vertices_;
  int tree_body_vertices_ = -1;  // the body's vertex count at the build
  std::vector<float> queries_;
  std::vector<int> query_camera_, query_point_;
  std::vector<int> knn_indices_;
  std::vector<float> knn_distances_;
  ParallelAccumulator accumulator_;
  void AccumulateMatches(const EnergyContext& context, int begin, int end, NormalEquations* system,
                         AccumulateScratch* scratch) const;
};

}  // namespace mocap
