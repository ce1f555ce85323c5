#include "mocap/detection/pose_detector.h"

#include <algorithm>
#include <chrono>
#include <numeric>

#include <glog/logging.h>

namespace mocap {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

Status PoseDetectorOptions::Validate() const {
  if (stride < 1) return Status::Error("pose detector: stride must be >= 1");
  JointProposalOptions proposal_options = proposals;
  proposal_options.stride = stride;
  MOCAP_RETURN_IF_ERROR(proposal_options.Validate());
  return fit.Validate();
}

PoseDetector::PoseDetector(const PartForest* forest, const BodyModel* body,
                           PoseDetectorOptions options)
    : forest_(forest), body_(body), options_(std::move(options)) {
  CHECK(forest_ != nullptr && body_ != nullptr);
  options_.proposals.stride = options_.stride;
  rest_centres_ = RestPartCentres(*body_);
}

void PoseDetector::PrepareCameras(int num_cameras) {
  while (static_cast<int>(classifiers_.size()) < num_cameras) {
    classifiers_.push_back(std::make_unique<PartClassifier>(forest_));
  }
  labels_.resize(num_cameras);
  probabilities_.resize(num_cameras);
}

void PoseDetector::Reserve(const std::vector<Camera>& cameras) {
  if (forest_ == nullptr) return;  // a detector of another kind
  const int num_cameras = static_cast<int>(cameras.size());
  PrepareCameras(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    const CameraIntrinsics& k = cameras[c].intrinsics;
    classifiers_[c]->Reserve(k.width, k.height);
    labels_[c].Resize(k.width, k.height, 255);  // kNoPart (render/renderer.h)
    probabilities_[c].Resize(k.width, k.height);
  }
}

Status PoseDetector::Detect(const std::vector<Camera>& cameras,
                            const std::vector<const FloatImage*>& depths,
                            const std::vector<const LabelImage*>& foregrounds,
                            PoseDetection* detection) {
  MOCAP_RETURN_IF_ERROR(options_.Validate());
  const int num_cameras = static_cast<int>(cameras.size());
  if (static_cast<int>(depths.size()) != num_cameras ||
      static_cast<int>(foregrounds.size()) != num_cameras) {
    return Status::Error("pose detector: expected a depth image and a mask per camera");
  }
  PrepareCameras(num_cameras);
  *detection = PoseDetection();
  std::vector<LabelledView> views(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    const CameraIntrinsics& k = cameras[c].intrinsics;
    if (depths[c] == nullptr || foregrounds[c] == nullptr || depths[c]->width() != k.width ||
        depths[c]->height() != k.height || foregrounds[c]->width() != k.width ||
        foregrounds[c]->height() != k.height) {
      return Status::Error("pose detector: camera " + cameras[c].name +
                           ": depth or mask missing or not the camera's size");
    }
    const Clock::time_point classify_start = Clock::now();
    classifiers_[c]->ClassifyPixels(*depths[c], *foregrounds[c], options_.stride, &labels_[c],
                                    &probabilities_[c]);
    detection->classify_ms += MillisecondsSince(classify_start);
    for (size_t i = 0; i < labels_[c].size(); ++i) {
      detection->labelled_pixels += labels_[c].data()[i] != 255;  // kNoPart (render/renderer.h)
    }
    views[c].camera = &cameras[c];
    views[c].depth = depths[c];
    views[c].labels = &labels_[c];
    views[c].probabilities = &probabilities_[c];
  }
  const Clock::time_point propose_start = Clock::now();
  MOCAP_RETURN_IF_ERROR(proposer_.Propose(views, options_.proposals, &detection->proposals));
  detection->propose_ms = MillisecondsSince(propose_start);
  const Clock::time_point fit_start = Clock::now();
  BodyPose pose;
  PoseInitSummary summary;
  MOCAP_RETURN_IF_ERROR(InitialisePose(body_->skeleton, rest_centres_, detection->proposals,
                                       options_.fit, &pose, &summary));
  detection->fit_ms = MillisecondsSince(fit_start);
  // Every heading's fit, lowest cost first (the chosen one is among them).
  std::vector<int> order(summary.candidate_poses.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return summary.candidate_costs[a] < summary.candidate_costs[b]; });
  for (int k : order) {
    detection->candidates.push_back(summary.candidate_poses[k]);
    detection->costs.push_back(summary.candidate_costs[k]);
  }
  if (detection->candidates.empty()) {
    detection->candidates.push_back(pose);
    detection->costs.push_back(summary.final_cost);
  }
  return Status::Ok();
}

}  // namespace mocap
