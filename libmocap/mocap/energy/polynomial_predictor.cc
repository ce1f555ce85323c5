#include "mocap/energy/polynomial_predictor.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>
#include <Eigen/QR>

namespace mocap {

const char* TemporalModelName(TemporalModel model) {
  switch (model) {
    case TemporalModel::kNone:
      return "none";
    case TemporalModel::kLinear:
      return "linear";
    case TemporalModel::kQuadratic:
      return "quadratic";
  }
  return "none";
}

bool TemporalModelFromName(const std::string& name, TemporalModel* model) {
  for (TemporalModel m :
       {TemporalModel::kNone, TemporalModel::kLinear, TemporalModel::kQuadratic}) {
    if (name == TemporalModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

int TemporalModelOrder(TemporalModel model) {
  switch (model) {
    case TemporalModel::kNone:
      return -1;
    case TemporalModel::kLinear:
      return 1;
    case TemporalModel::kQuadratic:
      return 2;
  }
  return -1;
}

Status PolynomialPredictorOptions::Validate() const {
  if (order < 0) return Status::Error("order must be >= 0, got " + std::to_string(order));
  if (window < 1) return Status::Error("window must be >= 1, got " + std::to_string(window));
  if (states_per_order < 1) {
    return Status::Error("states_per_order must be >= 1, got " + std::to_string(states_per_order));
  }
  for (int offset : rotation_vector_offsets) {
    if (offset < 0) {
      return Status::Error("rotation vector offset must be >= 0, got " + std::to_string(offset));
    }
  }
  return Status::Ok();
}

Eigen::Vector3d NearestEquivalentRotationVector(const Eigen::Vector3d& rotation_vector,
                                                const Eigen::Vector3d& reference) {
  constexpr double kTwoPi = 2.0 * M_PI;
  const double angle = rotation_vector.norm();
  Eigen::Vector3d axis;
  double along;  // the reference's component along the axis
  if (angle < 1e-12) {
    // The identity is 2 pi k about any axis; only worth it when the reference is far from zero.
    const double reference_norm = reference.norm();
    if (reference_norm < M_PI) return rotation_vector;
    axis = reference / reference_norm;
    along = reference_norm;
  } else {
    axis = rotation_vector / angle;
    along = axis.dot(reference);
  }
  // The equivalents are (angle + 2 pi k) * axis; the nearest to the reference is the one nearest
  // to its projection on the axis.
  const double k = std::round((along - angle) / kTwoPi);
  return (angle + kTwoPi * k) * axis;
}

PolynomialPredictor::PolynomialPredictor(PolynomialPredictorOptions options)
    : options_(std::move(options)) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

void PolynomialPredictor::Reset() {
  times_.clear();
  unwrapped_.clear();
  state_size_ = 0;
  last_input_.resize(0);
}

Status PolynomialPredictor::Add(double time, const Eigen::VectorXd& state) {
  if (!std::isfinite(time)) return Status::Error("predictor: non-finite time");
  if (!times_.empty() && !(time > times_.back())) {
    return Status::Error("predictor: time " + std::to_string(time) + " is not after the previous " +
                         std::to_string(times_.back()));
  }
  if (state.size() == 0) return Status::Error("predictor: empty state");
  if (state_size_ != 0 && state.size() != state_size_) {
    return Status::Error("predictor: state of size " + std::to_string(state.size()) +
                         ", expected " + std::to_string(state_size_));
  }
  if (!state.allFinite()) return Status::Error("predictor: non-finite state value");
  for (int offset : options_.rotation_vector_offsets) {
    if (offset + 3 > state.size()) {
      return Status::Error("predictor: rotation vector at " + std::to_string(offset) +
                           " beyond a state of size " + std::to_string(state.size()));
    }
  }

  Eigen::VectorXd unwrapped = state;
  if (!unwrapped_.empty()) {
    const Eigen::VectorXd& previous = unwrapped_.back();
    for (int offset : options_.rotation_vector_offsets) {
      unwrapped.segment<3>(offset) =
          NearestEquivalentRotationVector(state.segment<3>(offset), previous.segment<3>(offset));
    }
  }
  state_size_ = static_cast<int>(state.size());
  times_.push_back(time);
  unwrapped_.push_back(std::move(unwrapped));
  last_input_ = state;
  while (static_cast<int>(times_.size()) > options_.window) {
    times_.pop_front();
    unwrapped_.pop_front();
  }
  return Status::Ok();
}

int PolynomialPredictor::effective_order() const {
  if (times_.empty()) return -1;
  return std::min(options_.order, (history_size() - 1) / options_.states_per_order);
}

bool PolynomialPredictor::PredictionWeights(double time, Eigen::VectorXd* weights) const {
  const int h = history_size();
  if (h == 0) return false;
  const int n = effective_order();
  if (n == 0) {
    // The least-squares constant is the mean.
    weights->setConstant(h, 1.0 / h);
    return true;
  }
  // Centre and scale time: powers of raw timestamps (1e5 s and up) would make the fit singular.
  double centre = 0.0;
  for (double t : times_) centre += t;
  centre /= h;
  double scale = 0.0;
  for (double t : times_) scale = std::max(scale, std::abs(t - centre));
  CHECK_GT(scale, 0.0);  // times are strictly increasing and h >= 2 here

  Eigen::MatrixXd vandermonde(h, n + 1);
  for (int k = 0; k < h; ++k) {
    const double tau = (times_[k] - centre) / scale;
    double power = 1.0;
    for (int j = 0; j <= n; ++j, power *= tau) vandermonde(k, j) = power;
  }
  Eigen::VectorXd basis(n + 1);
  const double tau = (time - centre) / scale;
  double power = 1.0;
  for (int j = 0; j <= n; ++j, power *= tau) basis(j) = power;

  // prediction = basis' (V'V)^-1 V' Q, so weights = V (V'V)^-1 basis = Q1 R^-T basis (V = Q1 R).
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(vandermonde);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(n + 1).triangularView<Eigen::Upper>();
  const Eigen::VectorXd y = r.transpose().triangularView<Eigen::Lower>().solve(basis);
  const Eigen::MatrixXd q1 = qr.householderQ() * Eigen::MatrixXd::Identity(h, n + 1);
  *weights = q1 * y;
  return true;
}

bool PolynomialPredictor::Predict(double time, Eigen::VectorXd* prediction) const {
  Eigen::VectorXd weights;
  if (!PredictionWeights(time, &weights)) return false;
  Eigen::VectorXd result = Eigen::VectorXd::Zero(state_size_);
  for (int k = 0; k < history_size(); ++k) result += weights(k) * unwrapped_[k];
  // Give rotations in the representation the caller used last, so that differences such as
  // q_{i+1} - 2 q_i + q_{i-1} against the caller's states are small where the motion is.
  for (int offset : options_.rotation_vector_offsets) {
    result.segment<3>(offset) =
        NearestEquivalentRotationVector(result.segment<3>(offset), last_input_.segment<3>(offset));
  }
  *prediction = std::move(result);
  return true;
}

}  // namespace mocap
