#pragma once

// Prediction of the next state from the previous ones by a least-squares polynomial in time
// (DESIGN.md §1, the "temporal" term: q_{i+1} is predicted from the m previous poses).

#include <deque>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"

namespace mocap {

// The temporal prediction models the tracker can be asked for (`--temporal none|linear|quadratic`).
// kNone means the tracker adds no temporal term at all; the predictor is then not used.
enum class TemporalModel { kNone, kLinear, kQuadratic };

// "none", "linear", "quadratic".
const char* TemporalModelName(TemporalModel model);
// False for any other name.
bool TemporalModelFromName(const std::string& name, TemporalModel* model);
// Polynomial order of a model: -1 for kNone, 1 linear, 2 quadratic.
int TemporalModelOrder(TemporalModel model);

struct PolynomialPredictorOptions {
  // Polynomial degree n of the least-squares fit (0 = constant, the window's mean). The paper's
  // default is quadratic (2).
  int order = 2;
  // Number m of previous states fitted. Must be at least 1; a window smaller than order + 1 caps
  // the order (the fit is never under-determined).
  int window = 5;
  // With fewer than window states (after a start or a reset) the order is also capped at
  // (states - 1) / states_per_order: 1 fits a quadratic through the first three states exactly,
  // which extrapolates their jitter 4.4-fold (the weights 1, -3, 3); 2 waits for five states
  // (a least-squares quadratic, 2.1-fold) and fits a line over three (1.5-fold) before that.
  int states_per_order = 1;
  // Start indices of 3-vectors that hold rotation vectors (axis * angle). Each new sample of
  // such a block is unwrapped to the representation nearest the previous sample (angles past pi
  // are allowed) so that the fit sees a continuous curve, and the prediction is given in the
  // representation nearest the latest sample as it was passed in. 3 is the body root's rotation
  // (DoFs 3-5); the tracker adds the rotation blocks of the extra cameras' roots.
  std::vector<int> rotation_vector_offsets = {3};

  Status Validate() const;
};

// Fits, per state component, a polynomial of degree n in time to the last m states (times
// centred on their mean and scaled by their half-span, so that the normal equations stay well
// conditioned for timestamps such as 1e5 s) and evaluates it at a new time. With h < m stored
// states the order is reduced to min(n, h - 1): one state predicts itself, two a straight line.
// The state size is set by the first Add() and may be anything (36 for the body, + 6 per extra
// camera for the tracked state).
class PolynomialPredictor {
 public:
  explicit PolynomialPredictor(PolynomialPredictorOptions options = {});

  const PolynomialPredictorOptions& options() const { return options_; }

  // Forgets the history (e.g. after a re-initialisation); the state size may change afterwards.
  void Reset();

  // Appends a state. Errors (the history is left unchanged): a time not after the previous one,
  // a size different from the earlier states, a non-finite value, a rotation block beyond the
  // state's end.
  Status Add(double time, const Eigen::VectorXd& state);

  int history_size() const { return static_cast<int>(times_.size()); }
  int state_size() const { return state_size_; }
  // The order the next Predict() uses: min(order, history_size() - 1), or -1 with no history.
  int effective_order() const;

  // The fitted polynomial at `time` (usually after the last stored time). False, with
  // *prediction untouched, when there is no history.
  bool Predict(double time, Eigen::VectorXd* prediction) const;

  // The prediction as a linear combination of the stored states, newest last: prediction =
  // sum_k weights[k] * state_k (before the rotation blocks are re-expressed). Exposed for the
  // tracker's Jacobians and for tests. False with no history.
  bool PredictionWeights(double time, Eigen::VectorXd* weights) const;

 private:
  PolynomialPredictorOptions options_;
  int state_size_ = 0;
  std::deque<double> times_;
  std::deque<Eigen::VectorXd> unwrapped_;  // rotation blocks made continuous
  Eigen::VectorXd last_input_;             // the latest state as passed in
};

// The rotation vector equivalent to `rotation_vector` (same rotation: the axis times angle + 2 pi
// k, either sign of the axis) that is nearest to `reference`. Zero stays zero.
Eigen::Vector3d NearestEquivalentRotationVector(const Eigen::Vector3d& rotation_vector,
                                                const Eigen::Vector3d& reference);

}  // namespace mocap
