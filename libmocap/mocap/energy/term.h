#pragma once

// The pluggable energy terms of the tracker (DESIGN.md §1.3, docs/energy.md), after DART's priors:
// a term adds its weighted block to the small dense normal equations of the state, so the
// per-frame solve stays a 42 x 42 LDLT whatever the number of pixels.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/body/skinning.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/energy/tracking_state.h"
#include "mocap/energy/twist_accumulator.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/render/renderer.h"

namespace mocap {

// For tests and diagnostics: every residual a term adds, with its weight and dense Jacobian row.
struct ResidualRecorder {
  std::vector<double> residuals;
  std::vector<double> weights;
  std::vector<Eigen::VectorXd> rows;  // state size each

  void Clear() {
    residuals.clear();
    weights.clear();
    rows.clear();
  }
};

// Sum over residuals of weight * (J^T J, J^T r, r^2): the Gauss-Newton system of the energy
// E(q) = sum_terms weight_t sum_j r_j(q)^2 (the step solves jtj dq = -jtr).
struct NormalEquations {
  Eigen::MatrixXd jtj;  // UPPER triangle only while accumulating; Symmetrize() fills the lower
  Eigen::VectorXd jtr;
  double cost = 0.0;  // sum of weight * r^2
  int residuals = 0;
  // When set, terms need only the cost: AddResidual ignores the Jacobian, and terms may skip
  // computing it (Term::Cost uses this).
  bool cost_only = false;
  ResidualRecorder* recorder = nullptr;  // tests: records every residual when set

  // Zeroes everything for a state of `size` (allocates only when the size changes).
  void Reset(int size);
  int size() const { return static_cast<int>(jtr.size()); }

  // Adds one residual r with weight w whose Jacobian row is `values` at the state indices
  // `indices` (count entries, distinct; zero elsewhere): O(count^2), no allocation.
  void AddResidual(double residual, double weight, const int* indices, const double* values,
                   int count);
  // The same from a dense row (size() entries): only its non-zero entries are used.
  // `index_buffer` / `value_buffer` hold size() entries of scratch.
  void AddDenseResidual(double residual, double weight, const double* row, int* index_buffer,
                        double* value_buffer);

  // Adds another system of the same size (e.g. per-camera or per-thread partial sums).
  void Add(const NormalEquations& other);
  // Copies the upper triangle of jtj into the lower one.
  void Symmetrize();
};

// The poses of the frames before the current one, oldest first (tracked states or at least the
// 36 body DoFs each), with their times in seconds.
struct PoseHistory {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> states;

  int size() const { return static_cast<int>(states.size()); }
  void Clear() {
    times.clear();
    states.clear();
  }
  // Appends a state and keeps at most `max_size` (dropping the oldest).
  void Push(double time, const Eigen::VectorXd& state, int max_size);
};

// What one camera contributes: the observation (set by the caller every frame) and the model's
// view of it at the current linearisation point (set by EnergyContext::SetState and the solver).
struct CameraData {
  Camera camera;  // intrinsics and the calibrated world_from_camera
  const PreprocessedFrame* observation = nullptr;  // required by the data terms
  // Optional inputs of the image-based terms (RGB by KLT features): the colour images of this and
  // the previous frame (registered to depth), and the previous frame's final render, whose
  // triangle / barycentric maps name the model point under each tracked feature.
  const ColorImage* color = nullptr;
  const ColorImage* previous_color = nullptr;
  const RenderMaps* previous_maps = nullptr;

  // --- At the current state (EnergyContext::SetState) ---
  CameraTransform transform;  // how the camera sees the body: x_in_camera = transform.Apply(x)
  Camera render_camera;       // the camera to render the body with (includes C_c)
  // --- At the current linearisation point (the solver renders) ---
  RenderMaps maps;        // depth, silhouette, part, triangle, barycentric of the body alone
  int render_stride = 1;  // maps hold only pixels whose x and y are multiples of this
};

// Everything a term may read. The caller fills the inputs (body, layout, cameras' observations,
// times, history, pivot); SetState computes the model at a state; the solver renders the maps.
// The contour pixels a silhouette term needs come from observation->foreground and
// maps.silhouette; terms extract them in Associate().
struct EnergyContext {
  // --- Inputs ---
  const BodyModel* body = nullptr;
  StateLayout layout;
  std::vector<CameraData> cameras;  // layout.num_cameras of them
  // p0 of the camera corrections (tracking_state.h): the body's position at the frame start.
  // Change it with SetCorrectionPivot so that the corrections keep their meaning.
  Eigen::Vector3d correction_pivot = Eigen::Vector3d::Zero();
  double time = 0.0;  // of the current frame, seconds
  // Time of the next frame for the temporal term's prediction; NaN = time + the last frame
  // interval of the history.
  double next_time = std::numeric_limits<double>::quiet_NaN();
  PoseHistory history;
  Eigen::VectorXd predicted_state;  // optional (empty = none): the tracker's prediction of q_i
  // Threads a term may use for its per-residual work (ParallelAccumulator); 1 = the caller's.
  int threads = 1;

  // --- The model at `state` (SetState) ---
  Eigen::VectorXd state;
  BodyPose pose = BodyPose::Zero();  // state.head<36>()
  PosedSkeleton posed;
  Eigen::Matrix3Xd vertices;  // skinned, world frame
  Eigen::Matrix3Xd normals;   // unit vertex normals, world frame
  // New at every SetState, and never the same in two contexts (0: no state set yet): what a
  // term keys a cache of the model at the current state on.
  uint64_t state_serial = 0;
  // SetState's scratch for skinning on `threads` threads (built for the body on first use).
  VertexTriangles vertex_triangles;
  Eigen::Matrix3Xd triangle_normals;

  // Sets the state and recomputes pose, skeleton, skinned vertices, normals and every camera's
  // transform and render camera (not the maps). CHECKs the sizes; allocates nothing after the
  // first call.
  void SetState(const Eigen::VectorXd& new_state);
  // Moves the pivot, re-expressing the corrections of `state` (and of nothing else) so that the
  // transforms do not change; call SetState afterwards if the model is needed.
  void SetCorrectionPivot(const Eigen::Vector3d& pivot);

  // The inputs a solve needs: a valid body, one camera per layout camera with an observation of
  // the camera's size, a finite state of the layout's size, finite history states of at least 36
  // entries with increasing times before `time`. The message names the problem.
  Status Validate() const;
};

// Per-chunk scratch of ParallelAccumulator: a dense row and the sparse buffers of
// AddDenseResidual, a world point Jacobian, and the twist sums of body-point residuals.
struct AccumulateScratch {
  std::vector<double> row, values;
  std::vector<int> indices;
  PointJacobian jacobian;
  PartShares shares;
  TwistAccumulator twists;
};

// Runs a term's per-residual loop over items [0, count) in fixed contiguous chunks, each into its
// own NormalEquations, on up to `threads` threads, then adds the chunks to the system in chunk
// order: the result does not depend on the thread count's scheduling (the chunking depends only
// on count and threads). With one thread, few items or a residual recorder, runs serially into
// the system itself. Buffers are kept between calls.
class ParallelAccumulator {
 public:
  using Work =
      std::function<void(int begin, int end, NormalEquations* system, AccumulateScratch* scratch)>;
  void Run(int count, int threads, NormalEquations* system, const Work& work);

 private:
  std::vector<NormalEquations> partials_;
  std::vector<AccumulateScratch> scratch_;
};

// One term as listed in the options: a registered name and its weight (the lambda multiplying
// the term's sum of squared residuals; docs/energy.md gives the units and the paper's values).
struct TermConfig {
  std::string name;
  double weight = 1.0;
};

// Applies "name=weight,name=weight" (e.g. "extra=0.3,previous=5"; 0 turns a term off) to
// `terms`: a listed name gets the weight, a new one is appended (its name is checked when the
// terms are created). Errors: a malformed item, a weight that is negative or not a finite number.
Status ParseTermWeights(const std::string& text, std::vector<TermConfig>* terms);

class Term {
 public:
  Term(std::string name, double weight) : name_(std::move(name)), weight_(weight) {}
  virtual ~Term() = default;
  Term(const Term&) = delete;
  Term& operator=(const Term&) = delete;

  const std::string& name() const { return name_; }
  double weight() const { return weight_; }
  void set_weight(double weight) { weight_ = weight; }

  // What the term needs of the tracker, so that the tracker never special-cases terms by name:
  // colour images of this and the previous frame (CameraData::color, previous_color,
  // previous_maps); the tracker's polynomial prediction (a term without it is dropped when the
  // tracker predicts nothing, TemporalModel::kNone); at least this many cameras (a term that
  // acts between cameras is dropped with fewer).
  virtual bool needs_color() const { return false; }
  virtual bool needs_prediction() const { return false; }
  virtual int min_cameras() const { return 1; }

  // Once per frame, before the first Associate(): per-frame setup (pixel rays, the prediction
  // weights of the temporal term). Errors for inputs the term cannot use.
  virtual Status BeginFrame(const EnergyContext& /*context*/) { return Status::Ok(); }

  // At every linearisation point, after the maps were rendered: the data associations (pixel to
  // triangle, point to vertex and normal, contour correspondences). They are held until the next
  // call, so Accumulate() and Cost() evaluate the same residual functions at any state; this is
  // what the step acceptance compares and what the Jacobian tests differentiate.
  virtual void Associate(const EnergyContext& /*context*/) {}

  // Adds weight() * (J^T J, J^T r, r^2) of every residual at context.state to *system (via
  // AddResidual, which honours system->cost_only and system->recorder).
  virtual void Accumulate(const EnergyContext& context, NormalEquations* system) = 0;

  // weight() * sum r^2 at context.state with the held associations (for the LM step acceptance).
  // The default runs Accumulate on a cost-only system.
  virtual double Cost(const EnergyContext& context);

 private:
  std::string name_;
  double weight_;
  NormalEquations cost_system_;
};

// Name -> factory, so that users add their own terms next to the built-in ones
// (RegisterBuiltinTerms, builtin_terms.h). No static registration: the libraries are static.
class TermRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Term>(const TermConfig& config)>;

  // Error when the name is empty or taken.
  Status Register(const std::string& name, Factory factory);
  bool Contains(const std::string& name) const { return factories_.count(name) > 0; }
  std::vector<std::string> Names() const;  // sorted

  // Errors: an unknown name (the message lists the known ones), a weight that is negative or not
  // finite.
  Status Create(const TermConfig& config, std::unique_ptr<Term>* term) const;
  Status CreateAll(const std::vector<TermConfig>& configs,
                   std::vector<std::unique_ptr<Term>>* terms) const;

 private:
  std::map<std::string, Factory> factories_;
};

}  // namespace mocap
