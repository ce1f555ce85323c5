#pragma once

// A term's analytic Jacobian against central differences of its own residuals (after Ceres'
// GradientChecker): every term of the library is held to it in its tests, and a user's own term
// can be (examples/custom_term).

#include <string>

#include "mocap/core/status.h"
#include "mocap/energy/term.h"

namespace mocap {

struct TermCheckOptions {
  // Central-difference step per state entry (radians or metres).
  double step = 1e-6;
  // Largest allowed |analytic - numeric| / (1 + |numeric|) per Jacobian entry.
  double tolerance = 1e-5;
  // Also check that Cost() is the weighted sum of squares of the recorded residuals.
  bool check_cost = true;
};

struct TermCheckReport {
  int residuals = 0;
  double worst_error = 0.0;  // the largest scaled difference found
  int worst_residual = -1;
  int worst_entry = -1;  // state index
  double analytic = 0.0, numeric = 0.0;

  std::string ToString() const;
};

// Checks the term at context->state with the associations the term holds (call BeginFrame and
// Associate first, as the solver does): records every residual and Jacobian row (Accumulate with
// a ResidualRecorder), then steps every state entry by +-step and compares. Restores the state.
// Errors: no residuals, a residual count that changes under a step, a difference above the
// tolerance, a Cost() that is not the recorded sum; each names the residual and state entry.
Status CheckTermJacobian(Term* term, EnergyContext* context, const TermCheckOptions& options = {},
                         TermCheckReport* report = nullptr);

}  // namespace mocap
