#include "mocap/energy/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <glog/logging.h>
#include <Eigen/Cholesky>

#include "mocap/core/parallel.h"

namespace mocap {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

MeshBodyRenderer::MeshBodyRenderer(Renderer* renderer, int body_mesh_id, RenderOptions options)
    : renderer_(renderer), mesh_id_(body_mesh_id), options_(options) {
  CHECK(renderer_ != nullptr);
  CHECK_GE(mesh_id_, 0);
  CHECK_LT(mesh_id_, renderer_->num_meshes());
  options_.dynamic_only = true;
  options_.output_depth = true;
  options_.output_labels = true;
  options_.output_triangles = true;
}

void MeshBodyRenderer::UpdateBody(const Eigen::Matrix3Xd& world_vertices) {
  renderer_->UpdateVertices(mesh_id_, world_vertices);
  renderer_->Commit();
}

void MeshBodyRenderer::Render(const Camera& camera, int stride, RenderMaps* maps) {
  RenderOptions options = options_;
  options.stride = stride;
  renderer_->Render(camera, options, maps);
}

Status SolverOptions::Validate() const {
  const auto fail = [](const std::string& message) { return Status::Error("solver: " + message); };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(lambda >= 0) || !std::isfinite(lambda)) return fail("lambda must be finite and >= 0");
  if (!(lambda_increase > 1) || !std::isfinite(lambda_increase))
    return fail("lambda_increase must be > 1");
  if (!(lambda_decrease > 0 && lambda_decrease <= 1))
    return fail("lambda_decrease must be in (0, 1]");
  if (!(min_lambda >= 0) || !(max_lambda > min_lambda) || !std::isfinite(max_lambda))
    return fail("need 0 <= min_lambda < max_lambda < inf");
  if (levenberg_marquardt && !(lambda > 0)) return fail("Levenberg-Marquardt needs lambda > 0");
  if (!(min_diagonal > 0) || !std::isfinite(min_diagonal)) return fail("min_diagonal must be > 0");
  if (!(step_tolerance >= 0) || !(cost_tolerance >= 0)) return fail("tolerances must be >= 0");
  if (render_stride < 1) return fail("render_stride must be >= 1");
  if (coarse_render_stride < 0 ||
      (coarse_render_stride > 0 && coarse_render_stride % render_stride != 0)) {
    return fail("coarse_render_stride must be 0 or a multiple of render_stride");
  }
  if (coarse_render_stride > 0 && (coarse_iterations < 1 || coarse_iterations >= max_iterations)) {
    return fail("coarse_iterations must be in [1, max_iterations)");
  }
  return Status::Ok();
}

const char* SolverTerminationName(SolverTermination termination) {
  switch (termination) {
    case SolverTermination::kConverged:
      return "converged";
    case SolverTermination::kMaxIterations:
      return "max_iterations";
    case SolverTermination::kNoProgress:
      return "no_progress";
    case SolverTermination::kNoResiduals:
      return "no_residuals";
    case SolverTermination::kDeadline:
      return "deadline";
  }
  return "unknown";
}

std::string SolverSummary::BriefReport() const {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer),
                "%d iterations (%d accepted, %d rejected), cost %.6g -> %.6g, %s, %d residuals; "
                "ms: render %.2f, skin %.2f, terms %.2f, solve %.2f, total %.2f",
                iterations, accepted_steps, rejected_steps, initial_cost, final_cost,
                SolverTerminationName(termination), residuals, render_ms, skin_ms, terms_ms,
                solve_ms, total_ms);
  return buffer;
}

Status SolvePose(const SolverOptions& options, const std::vector<Term*>& terms,
                 BodyRenderer* renderer, EnergyContext* context, SolverSummary* summary) {
  CHECK(renderer != nullptr);
  CHECK(context != nullptr);
  CHECK(summary != nullptr);
  const Clock::time_point solve_start = Clock::now();
  *summary = SolverSummary();
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(context->Validate());
  for (const Term* term : terms) {
    CHECK(term != nullptr);
    summary->terms.push_back({term->name(), 0, 0.0, 0.0});
  }
  const int size = context->layout.size();
  const int num_terms = static_cast<int>(terms.size());

  const auto set_state = [&](const Eigen::VectorXd& state) {
    const Clock::time_point start = Clock::now();
    context->SetState(state);
    summary->skin_ms += MillisecondsSince(start);
  };
  const auto timed_term = [&](int t, auto&& work) {
    const Clock::time_point start = Clock::now();
    work(terms[t]);
    const double ms = MillisecondsSince(start);
    summary->terms[t].time_ms += ms;
    summary->terms_ms += ms;
  };
  // Coarse to fine: the stride of the current linearisation.
  bool coarse = options.coarse_render_stride > options.render_stride;
  int coarse_steps = 0;
  int stride = coarse ? options.coarse_render_stride : options.render_stride;
  // The maps at the current state. Alone (without a new association) for the solve's last
  // state, whose associations only the reported cost would use (see SolvePose in solver.h).
  const auto render = [&]() {
    const Clock::time_point start = Clock::now();
    renderer->UpdateBody(context->vertices);
    for (CameraData& camera : context->cameras) {
      camera.render_stride = stride;
      renderer->Render(camera.render_camera, stride, &camera.maps);
    }
    summary->render_ms += MillisecondsSince(start);
  };
  // Render at the current state and re-associate: a new linearisation point. With two or more
  // threads the terms associate at once (each reads the context and writes only its own
  // associations, so the results are those of one thread). The renders are already parallel
  // over image rows; rendering the cameras at once instead, one thread each, measured slower
  // (render stage 10.6 -> 11.4 ms per frame on cmu-punch, two threads).
  const auto relinearise = [&]() {
    render();
    if (context->threads <= 1 || num_terms <= 1) {
      for (int t = 0; t < num_terms; ++t)
        timed_term(t, [&](Term* term) { term->Associate(*context); });
      return;
    }
    const Clock::time_point associate_start = Clock::now();
    ParallelForEach(num_terms, context->threads, [&](int t) {
      const Clock::time_point term_start = Clock::now();
      terms[t]->Associate(*context);
      summary->terms[t].time_ms += MillisecondsSince(term_start);  // its own entry only
    });
    summary->terms_ms += MillisecondsSince(associate_start);  // wall time, as for one thread
  };
  // Each term's cost at the last trial state (summary->terms holds those at the current
  // linearisation point, from its Accumulate).
  std::vector<double> trial_term_cost(num_terms, 0.0);
  const auto total_cost = [&]() {
    double cost = 0.0;
    for (int t = 0; t < num_terms; ++t)
      timed_term(t, [&](Term* term) {
        trial_term_cost[t] = term->Cost(*context);
        cost += trial_term_cost[t];
      });
    return cost;
  };

  for (CameraData& camera : context->cameras) camera.render_stride = stride;
  Eigen::VectorXd state = context->state;
  set_state(state);
  for (int t = 0; t < num_terms; ++t) {
    Status status = Status::Ok();
    timed_term(t, [&](Term* term) { status = term->BeginFrame(*context); });
    MOCAP_RETURN_IF_ERROR(status);
  }
  relinearise();

  NormalEquations system;
  Eigen::MatrixXd damped(size, size);
  Eigen::VectorXd diagonal(size), delta(size), trial(size);
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Upper> ldlt(size);
  double lambda = options.lambda;
  double cost = 0.0;
  bool linearised = false;  // whether `system` is at the current linearisation point
  bool cost_known = false;
  summary->termination = SolverTermination::kMaxIterations;
  // From the coarse linearisations to the fine ones at the current state, with the initial
  // damping: costs at different strides do not compare.
  const auto refine = [&]() {
    coarse = false;
    stride = options.render_stride;
    lambda = options.lambda;
    relinearise();
    linearised = false;
    cost_known = false;
  };
  const bool has_deadline = options.deadline != Clock::time_point::max() && !coarse;
  while (summary->iterations < options.max_iterations) {
    // The last system is always solved at the fine stride.
    if (coarse && summary->iterations + 1 >= options.max_iterations) refine();
    if (has_deadline && summary->iterations > 0) {
      // The state is a linearisation point here (its maps rendered), as at any other stop.
      const Clock::time_point now = Clock::now();
      const auto per_iteration = (now - solve_start) / summary->iterations;
      if (now + per_iteration > options.deadline) {
        summary->termination = SolverTermination::kDeadline;
        break;
      }
    }
    if (!linearised) {
      system.Reset(size);
      for (int t = 0; t < num_terms; ++t) {
        const double cost_before = system.cost;
        const int residuals_before = system.residuals;
        timed_term(t, [&](Term* term) { term->Accumulate(*context, &system); });
        summary->terms[t].cost = system.cost - cost_before;
        summary->terms[t].residuals = system.residuals - residuals_before;
      }
      cost = system.cost;
      cost_known = true;
      summary->costs.push_back(cost);
      summary->residuals = system.residuals;
      if (summary->costs.size() == 1) summary->initial_cost = cost;
      linearised = true;
      if (system.residuals == 0) {
        if (coarse) {
          refine();
          continue;
        }
        summary->termination = SolverTermination::kNoResiduals;
        break;
      }
    }

    const Clock::time_point solve_start_time = Clock::now();
    damped = system.jtj;  // upper triangle, as accumulated
    diagonal = system.jtj.diagonal().cwiseMax(options.min_diagonal);
    damped.diagonal() += lambda * diagonal;
    ldlt.compute(damped);
    delta = ldlt.solve(-system.jtr);
    summary->solve_ms += MillisecondsSince(solve_start_time);
    ++summary->iterations;

    const bool finite = ldlt.info() == Eigen::Success && delta.allFinite();
    trial = state;
    if (finite) trial += delta;
    if (options.clamp_to_limits) {
      BodyPose pose = trial.head<kNumBodyDofs>();
      context->body->skeleton.ClampToLimits(&pose);
      trial.head<kNumBodyDofs>() = pose;
    }
    set_state(trial);

    double trial_cost = 0.0;
    bool accept = finite;
    if (options.levenberg_marquardt && finite) {
      trial_cost = total_cost();
      accept = trial_cost < cost;
    }
    if (!accept) {
      ++summary->rejected_steps;
      set_state(state);  // back to the linearisation point (its maps and associations hold)
      if (!options.levenberg_marquardt) {
        summary->termination = SolverTermination::kNoProgress;
        break;
      }
      lambda *= options.lambda_increase;
      if (lambda > options.max_lambda) {
        if (coarse) {
          refine();
          continue;
        }
        summary->termination = SolverTermination::kNoProgress;
        break;
      }
      continue;
    }

    ++summary->accepted_steps;
    const double step = (trial - state).cwiseAbs().maxCoeff();
    const bool small_decrease =
        options.levenberg_marquardt && cost - trial_cost <= options.cost_tolerance * cost;
    state = trial;
    if (options.levenberg_marquardt)
      lambda = std::max(lambda * options.lambda_decrease, options.min_lambda);
    const bool converged = step < options.step_tolerance || small_decrease;
    if (coarse && (converged || ++coarse_steps >= options.coarse_iterations)) {
      refine();
      continue;
    }
    // The last state of the solve is rendered (the caller checks the fit on its maps) but not
    // associated: its energy is reported with the associations of the step's linearisation
    // point, the cost that accepted the step. Not with a deadline, whose stop is decided at the
    // top of the loop, at a linearisation point, nor without Levenberg-Marquardt, which takes a
    // step without costing it.
    if (options.levenberg_marquardt && !has_deadline &&
        (converged || summary->iterations >= options.max_iterations)) {
      render();
      cost = trial_cost;
      for (int t = 0; t < num_terms; ++t) summary->terms[t].cost = trial_term_cost[t];
      summary->costs.push_back(cost);
      linearised = false;
      cost_known = true;
      summary->termination =
          converged ? SolverTermination::kConverged : SolverTermination::kMaxIterations;
      break;
    }
    relinearise();
    linearised = false;
    cost_known = false;
    if (converged) {
      summary->termination = SolverTermination::kConverged;
      break;
    }
  }

  // The energy at the final state. Known unless the solve stopped at a linearisation point it
  // has not accumulated (a deadline, a coarse-to-fine switch on the last iteration): then with
  // that point's own associations.
  if (!cost_known) {
    cost = 0.0;
    summary->residuals = 0;
    NormalEquations final_system;
    final_system.cost_only = true;
    for (int t = 0; t < num_terms; ++t) {
      final_system.Reset(size);
      timed_term(t, [&](Term* term) { term->Accumulate(*context, &final_system); });
      summary->terms[t].cost = final_system.cost;
      summary->terms[t].residuals = final_system.residuals;
      cost += final_system.cost;
      summary->residuals += final_system.residuals;
    }
    summary->costs.push_back(cost);
  }
  if (summary->costs.size() == 1) summary->initial_cost = cost;
  summary->final_cost = cost;
  summary->total_ms = MillisecondsSince(solve_start);
  return Status::Ok();
}

}  // namespace mocap
