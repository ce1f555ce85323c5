#pragma once

// Per-frame pose solve (docs/energy.md): Gauss-Newton / Levenberg-Marquardt over the tracked
// state with the pluggable terms, re-rendering the body at every accepted step.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/energy/term.h"
#include "mocap/render/renderer.h"

namespace mocap {

// How the solver renders the body: the caller owns the renderer (its lifecycle, meshes and
// threads); the solver only moves the body and asks for maps.
class BodyRenderer {
 public:
  virtual ~BodyRenderer() = default;
  // New world positions of the body's vertices (the body model's order), before the renders.
  virtual void UpdateBody(const Eigen::Matrix3Xd& world_vertices) = 0;
  // Renders the body alone into `camera` (the context's render_camera, which includes the
  // camera correction) at `stride`: depth, silhouette, part, triangle and barycentric maps.
  virtual void Render(const Camera& camera, int stride, RenderMaps* maps) = 0;
};

// BodyRenderer over a Renderer that holds the body as mesh `body_mesh_id` (not owned). Renders
// with `options` (stride replaced, static meshes skipped: a correction moves the camera relative
// to the room, so only the body may be rendered through it).
class MeshBodyRenderer : public BodyRenderer {
 public:
  MeshBodyRenderer(Renderer* renderer, int body_mesh_id, RenderOptions options = {});
  void UpdateBody(const Eigen::Matrix3Xd& world_vertices) override;
  void Render(const Camera& camera, int stride, RenderMaps* maps) override;

 private:
  Renderer* renderer_;
  int mesh_id_;
  RenderOptions options_;
};

struct SolverOptions {
  // Linearisations (renders) at most; each solves one damped normal-equation system.
  int max_iterations = 10;
  // Levenberg-Marquardt: a step is taken only when it lowers the energy (the terms' Cost with the
  // associations of the linearisation point); the damping grows after a rejected step and
  // shrinks after an accepted one. Without it: plain Gauss-Newton with `lambda` fixed, every
  // step taken.
  bool levenberg_marquardt = true;
  // Damping: (J^T J + lambda D) dq = -J^T r with D = diag(J^T J) floored at min_diagonal
  // (Marquardt's scaling: invariant to the units of each DoF).
  double lambda = 1e-3;
  double lambda_increase = 10.0;
  double lambda_decrease = 0.3;
  double min_lambda = 1e-9;
  double max_lambda = 1e6;  // LM gives up (no progress) beyond this
  // Floor of D, which keeps DoFs that no residual sees (a hidden hand) where they are.
  double min_diagonal = 1e-6;
  // Converged when the largest |dq| entry (radians or metres) of an accepted step is below this.
  double step_tolerance = 1e-4;
  // ... or when an accepted step lowers the energy by less than this fraction.
  double cost_tolerance = 1e-6;
  // Clamp the body DoFs into their joint limits after every step.
  bool clamp_to_limits = true;
  // Render stride for the maps (DepthTermOptions::stride and the like must be multiples of it).
  int render_stride = 2;
  // Coarse to fine (docs/tracking.md, "Speed"): with coarse_render_stride > render_stride the
  // first linearisations render (and the terms that follow the render stride sample) at that
  // stride, until a step converges, the steps make no progress or coarse_iterations steps were
  // taken; then the solve goes on at render_stride, where it always ends (the maps it leaves are
  // at render_stride). 0 = off. Must be a multiple of render_stride, and the terms' own strides
  // multiples of it.
  int coarse_render_stride = 0;
  int coarse_iterations = 3;
  // Live capture (docs/live.md, "A deadline per frame"): no system is solved that would, at the
  // mean time of the solve's iterations so far, end after this time; the solve stops at its last
  // linearisation point (at least one system is always solved). The default never stops a
  // solve, so recorded sequences do not depend on the machine's speed. Not with coarse to fine.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();

  Status Validate() const;
};

enum class SolverTermination { kConverged, kMaxIterations, kNoProgress, kNoResiduals, kDeadline };
const char* SolverTerminationName(SolverTermination termination);

struct TermSummary {
  std::string name;
  int residuals = 0;     // at the final linearisation point
  double cost = 0.0;     // weighted, at the final state (see final_cost)
  double time_ms = 0.0;  // Associate + Accumulate + Cost over the solve
};

struct SolverSummary {
  int iterations = 0;  // systems solved
  int accepted_steps = 0;
  int rejected_steps = 0;
  double initial_cost = 0.0;
  // At the final state, with the associations of the last linearisation point (the cost that
  // accepted the last step; SolvePose does not associate again at the state it stops at).
  double final_cost = 0.0;
  // At each linearisation point, the first being initial_cost, and last final_cost.
  std::vector<double> costs;
  SolverTermination termination = SolverTermination::kMaxIterations;
  int residuals = 0;  // at the final linearisation point
  // Milliseconds per stage over the solve.
  double render_ms = 0.0;  // UpdateBody + Render of every camera
  double skin_ms = 0.0;    // SetState: skinning, normals, camera transforms
  double terms_ms = 0.0;   // BeginFrame, Associate, Accumulate and Cost of all terms
  double solve_ms = 0.0;   // damping and LDLT
  double total_ms = 0.0;
  std::vector<TermSummary> terms;

  std::string BriefReport() const;
};

// Solves the pose of one frame: from context->state (the initial guess), iterates render ->
// associate -> linearise -> solve (LDLT of the damped normal equations) -> clamp to the joint
// limits -> skin, until convergence. Calls every term's BeginFrame first. On return
// context->state is the solution and the context's maps are rendered at it (unless no step was
// accepted, when they already were). The terms' associations are those of the last
// linearisation point: after the last step the state is rendered but not associated again, since
// only the reported cost would use those associations (a render-and-associate less per solve;
// the next solve associates afresh). Errors: an invalid context (EnergyContext::Validate) or
// options, a term's BeginFrame error. A frame whose terms see no residual at all is not an
// error: the state stays and summary->termination says kNoResiduals.
Status SolvePose(const SolverOptions& options, const std::vector<Term*>& terms,
                 BodyRenderer* renderer, EnergyContext* context, SolverSummary* summary);

}  // namespace mocap
