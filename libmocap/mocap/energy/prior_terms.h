#pragma once

// The terms on the state alone (docs/energy.md): constant velocity (previous), the polynomial
// prediction (temporal) and the camera-correction prior. Their residuals are linear in the
// state, so the Jacobians are constant.

#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/energy/polynomial_predictor.h"
#include "mocap/energy/term.h"

namespace mocap {

// r = q_i - 2 q_{i-1} + q_{i-2} over the 36 body DoFs (radians and metres), dr/dq_i = I. Needs two
// history states; with fewer it adds nothing. The root's rotation vectors of the history are
// re-expressed nearest each other (and the constant nearest the state at BeginFrame), so a root
// turning through 180 degrees does not jump by 2 pi.
class PreviousTerm : public Term {
 public:
  explicit PreviousTerm(double weight = 1.0, std::string name = "previous");

  Status BeginFrame(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  bool active() const { return active_; }

 private:
  bool active_ = false;
  BodyPose target_ = BodyPose::Zero();  // 2 q_{i-1} - q_{i-2}: r = q_i - target
};

struct TemporalTermOptions {
  // Polynomial order of the prediction (TemporalModelOrder: 1 linear, 2 quadratic, the paper's).
  int order = 2;
  // The m previous poses fitted, q_{i-m} .. q_{i-1} (the paper's 5); fewer at the start of a
  // sequence, which lowers the order (PolynomialPredictor).
  int window = 5;
  // Whether q_i, the pose being solved, is fitted too (m + 1 poses). Then the prediction is
  // p(q_i) = sum_k w_k q_k with the predictor's weights and dr/dq_i = (w_i - 2) I: -0.5 I for the
  // quadratic over 5 + 1 equally spaced frames (w_i = 1.5). Without it q_{i+1} is extrapolated
  // two frames ahead from the history alone, a constant, and dr/dq_i = -2 I.
  bool fit_current = true;

  Status Validate() const;
};

// r = q_{i+1} - 2 q_i + q_{i-1} over the 36 body DoFs, with q_{i+1} predicted at the next frame's
// time by a least-squares polynomial (PolynomialPredictor). Needs one history state (with only
// q_{i-1} and q_i the linear prediction makes r identically zero); with none it adds nothing.
class TemporalTerm : public Term {
 public:
  explicit TemporalTerm(TemporalTermOptions options = {}, double weight = 1.0,
                        std::string name = "temporal");

  bool needs_prediction() const override { return true; }

  const TemporalTermOptions& options() const { return options_; }

  Status BeginFrame(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  bool active() const { return active_; }
  // r = constant + slope * q_i (per DoF): the affine form fixed at BeginFrame.
  double slope() const { return slope_; }
  const BodyPose& constant() const { return constant_; }

 private:
  TemporalTermOptions options_;
  bool active_ = false;
  double slope_ = -2.0;
  BodyPose constant_ = BodyPose::Zero();
};

struct CameraPriorTermOptions {
  // Scales of the corrections: residuals are r_c / sigma_rotation_rad and t_c /
  // sigma_translation_m, so with weight 1 a correction of one sigma per component costs 1, as
  // much as 10 000 full-resolution depth pixels 1 cm off at depth weight 1.
  double sigma_rotation_rad = 0.02;
  double sigma_translation_m = 0.02;

  Status Validate() const;
};

// Keeps the camera corrections (r_c, t_c), c > 0, small: six residuals per extra camera.
class CameraPriorTerm : public Term {
 public:
  explicit CameraPriorTerm(CameraPriorTermOptions options = {}, double weight = 1.0,
                           std::string name = "camera_prior");

  int min_cameras() const override { return 2; }

  const CameraPriorTermOptions& options() const { return options_; }

  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

 private:
  CameraPriorTermOptions options_;
};

}  // namespace mocap
