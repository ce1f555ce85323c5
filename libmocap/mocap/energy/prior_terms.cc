#include "mocap/energy/prior_terms.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

namespace mocap {
namespace {

constexpr int kRootRotation = 3;  // the root's rotation vector: DoFs 3-5

// The last `count` history body poses, oldest first, with their root rotation vectors made
// continuous back from `reference` (the state at the frame start).
std::vector<BodyPose> RecentBodyPoses(const EnergyContext& context, int count,
                                      const BodyPose& reference) {
  const int n = std::min(count, context.history.size());
  std::vector<BodyPose> poses(n);
  Eigen::Vector3d next = reference.segment<3>(kRootRotation);
  for (int k = n - 1; k >= 0; --k) {
    poses[k] = context.history.states[context.history.size() - n + k].head<kNumBodyDofs>();
    poses[k].segment<3>(kRootRotation) =
        NearestEquivalentRotationVector(poses[k].segment<3>(kRootRotation), next);
    next = poses[k].segment<3>(kRootRotation);
  }
  return poses;
}

// Adds r_k = constant_k + slope * q_k for the 36 body DoFs (each its own residual).
void AddBodyResiduals(const BodyPose& constant, double slope, const BodyPose& pose,
                      double weight, NormalEquations* system) {
  for (int k = 0; k < kNumBodyDofs; ++k) {
    system->AddResidual(constant[k] + slope * pose[k], weight, &k, &slope, 1);
  }
}

}  // namespace

PreviousTerm::PreviousTerm(double weight, std::string name) : Term(std::move(name), weight) {}

Status PreviousTerm::BeginFrame(const EnergyContext& context) {
  active_ = context.history.size() >= 2;
  if (!active_) return Status::Ok();
  const std::vector<BodyPose> poses = RecentBodyPoses(context, 2, context.pose);
  target_ = 2.0 * poses[1] - poses[0];
  return Status::Ok();
}

void PreviousTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  if (!active_) return;
  AddBodyResiduals(-target_, 1.0, context.pose, weight(), system);
}

// ---------------------------------------------------------------------------------------------

Status TemporalTermOptions::Validate() const {
  if (order < 0 || order > 4) {
    return Status::Error("temporal term: order must be in [0, 4], got " + std::to_string(order));
  }
  if (window < 1 || window > 30) {
    return Status::Error("temporal term: window must be in [1, 30], got " + std::to_string(window));
  }
  return Status::Ok();
}

TemporalTerm::TemporalTerm(TemporalTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

Status TemporalTerm::BeginFrame(const EnergyContext& context) {
  active_ = context.history.size() >= 1;
  if (!active_) return Status::Ok();
  double next_time = context.next_time;
  if (!std::isfinite(next_time)) {
    next_time = context.time + (context.time - context.history.times.back());
  }
  if (!(next_time > context.time)) {
    return Status::Error(name() + " term: the next frame's time must follow the current one");
  }
  const std::vector<BodyPose> poses = RecentBodyPoses(context, options_.window, context.pose);

  PolynomialPredictorOptions predictor_options;
  predictor_options.order = options_.order;
  predictor_options.window = options_.window + (options_.fit_current ? 1 : 0);
  predictor_options.rotation_vector_offsets = {kRootRotation};
  PolynomialPredictor predictor(predictor_options);
  const int first = context.history.size() - static_cast<int>(poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    MOCAP_RETURN_IF_ERROR(predictor.Add(context.history.times[first + k], poses[k])
                              .WithContext(name() + " term: history"));
  }
  if (options_.fit_current && !(context.time > context.history.times.back())) {
    return Status::Error(name() + " term: the current time must follow the history");
  }
  if (options_.fit_current) {
    MOCAP_RETURN_IF_ERROR(predictor.Add(context.time, context.pose).WithContext(name() + " term"));
  }
  Eigen::VectorXd weights, prediction;
  CHECK(predictor.PredictionWeights(next_time, &weights));
  CHECK(predictor.Predict(next_time, &prediction));
  const BodyPose& previous = poses.back();  // q_{i-1}
  // prediction(q) = prediction(q_start) + w_i (q - q_start) when q_i is fitted.
  const double current_weight = options_.fit_current ? weights[weights.size() - 1] : 0.0;
  slope_ = current_weight - 2.0;
  constant_ = prediction - current_weight * context.pose + previous;
  return Status::Ok();
}

void TemporalTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  if (!active_) return;
  AddBodyResiduals(constant_, slope_, context.pose, weight(), system);
}

// ---------------------------------------------------------------------------------------------

Status CameraPriorTermOptions::Validate() const {
  if (!(sigma_rotation_rad > 0) || !std::isfinite(sigma_rotation_rad) ||
      !(sigma_translation_m > 0) || !std::isfinite(sigma_translation_m)) {
    return Status::Error("camera prior term: sigmas must be positive");
  }
  return Status::Ok();
}

CameraPriorTerm::CameraPriorTerm(CameraPriorTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

void CameraPriorTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  for (int c = 1; c < context.layout.num_cameras; ++c) {
    const int offset = context.layout.CameraOffset(c);
    for (int k = 0; k < kNumCameraCorrectionDofs; ++k) {
      const int index = offset + k;
      const double scale =
          1.0 / (k < 3 ? options_.sigma_rotation_rad : options_.sigma_translation_m);
      system->AddResidual(scale * context.state[index], weight(), &index, &scale, 1);
    }
  }
}

}  // namespace mocap
