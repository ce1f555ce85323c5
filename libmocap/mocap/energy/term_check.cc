#include "mocap/energy/term_check.h"

#include <cmath>
#include <sstream>

#include <glog/logging.h>

namespace mocap {
namespace {

ResidualRecorder Record(Term* term, const EnergyContext& context) {
  ResidualRecorder recorder;
  NormalEquations system;
  system.Reset(context.layout.size());
  system.recorder = &recorder;
  term->Accumulate(context, &system);
  return recorder;
}

}  // namespace

std::string TermCheckReport::ToString() const {
  std::ostringstream out;
  out << residuals << " residuals, worst scaled difference " << worst_error;
  if (worst_residual >= 0) {
    out << " (residual " << worst_residual << ", state entry " << worst_entry << ": analytic "
        << analytic << ", numeric " << numeric << ")";
  }
  return out.str();
}

Status CheckTermJacobian(Term* term, EnergyContext* context, const TermCheckOptions& options,
                         TermCheckReport* report) {
  CHECK(term != nullptr && context != nullptr);
  TermCheckReport local;
  TermCheckReport& out = report != nullptr ? *report : local;
  out = TermCheckReport();
  const std::string name = "term " + term->name() + ": ";
  const ResidualRecorder base = Record(term, *context);
  out.residuals = static_cast<int>(base.residuals.size());
  if (base.residuals.empty()) return Status::Error(name + "no residuals to check");
  if (options.check_cost) {
    double cost = 0.0;
    for (size_t i = 0; i < base.residuals.size(); ++i) {
      cost += base.weights[i] * base.residuals[i] * base.residuals[i];
    }
    const double reported = term->Cost(*context);
    if (!(std::abs(reported - cost) <= 1e-9 * (1.0 + std::abs(cost)))) {
      std::ostringstream message;
      message << name << "Cost() is " << reported << ", the recorded residuals give " << cost;
      return Status::Error(message.str());
    }
  }
  const Eigen::VectorXd state = context->state;
  const double h = options.step;
  Status status = Status::Ok();
  for (int j = 0; j < context->layout.size() && status.ok(); ++j) {
    Eigen::VectorXd shifted = state;
    shifted[j] = state[j] + h;
    context->SetState(shifted);
    const ResidualRecorder plus = Record(term, *context);
    shifted[j] = state[j] - h;
    context->SetState(shifted);
    const ResidualRecorder minus = Record(term, *context);
    if (plus.residuals.size() != base.residuals.size() ||
        minus.residuals.size() != base.residuals.size()) {
      status = Status::Error(name + "the number of residuals changes when state entry " +
                             std::to_string(j) + " moves (associations not held?)");
      break;
    }
    for (size_t i = 0; i < base.residuals.size(); ++i) {
      const double numeric = (plus.residuals[i] - minus.residuals[i]) / (2 * h);
      const double analytic = base.rows[i][j];
      const double error = std::abs(analytic - numeric) / (1.0 + std::abs(numeric));
      if (error > out.worst_error || !std::isfinite(error)) {
        out.worst_error = std::isfinite(error) ? error : HUGE_VAL;
        out.worst_residual = static_cast<int>(i);
        out.worst_entry = j;
        out.analytic = analytic;
        out.numeric = numeric;
      }
    }
    if (out.worst_error > options.tolerance) {
      status = Status::Error(name + "Jacobian differs from central differences: " + out.ToString());
    }
  }
  context->SetState(state);
  return status;
}

}  // namespace mocap
