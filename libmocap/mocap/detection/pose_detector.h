#pragma once

// Whole-body pose detection from one frame of one or more depth cameras (DESIGN.md §1.5,
// docs/detection.md): per camera the forest labels the foreground pixels, the labelled points of
// all cameras are fused into part proposals (mean shift), and the skeleton is fitted to them.
// The result is a short list of candidate poses (the fit's headings, best first) for the tracker
// to choose from by how well each explains the depth.

#include <memory>
#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/detection/joint_proposals.h"
#include "mocap/detection/part_forest.h"
#include "mocap/detection/pose_initialiser.h"

namespace mocap {

struct PoseDetectorOptions {
  // Classification and proposal pixel stride. 3 rather than 2: on the 7 tracking clips the mean
  // detection error was the same (56.6 against 56.8 mm) at two thirds of the time
  // (docs/detection.md).
  int stride = 3;
  JointProposalOptions proposals;
  PoseInitOptions fit;

  Status Validate() const;
};

struct PoseDetection {
  // Fitted poses, lowest skeleton-fit cost first (at least one on success).
  std::vector<BodyPose> candidates;
  std::vector<double> costs;
  JointProposals proposals;
  int labelled_pixels = 0;  // over the cameras
  // Milliseconds per stage: the forest over every camera's pixels, the joint proposals (mean
  // shift), the skeleton fit (every heading tried).
  double classify_ms = 0.0;
  double propose_ms = 0.0;
  double fit_ms = 0.0;
};

// Not thread-safe (keeps per-camera buffers); the forest and the body must outlive it.
class PoseDetector {
 public:
  PoseDetector(const PartForest* forest, const BodyModel* body, PoseDetectorOptions options = {});
  virtual ~PoseDetector() = default;

  // One depth image (metres, 0 = none) and person mask per camera, the cameras' calibration in
  // `cameras`. Errors: sizes that differ from a camera's, too few labelled points or proposals
  // for a fit (e.g. nobody in view).
  virtual Status Detect(const std::vector<Camera>& cameras,
                        const std::vector<const FloatImage*>& depths,
                        const std::vector<const LabelImage*>& foregrounds,
                        PoseDetection* detection);

  // Allocates and touches Detect's per-camera buffers for these cameras ahead of the first
  // detection, which otherwise pays for them (first-touch page faults of ~20 MB of part
  // probabilities per 640x480 camera: ~100 ms of a live run's first frame). Optional.
  void Reserve(const std::vector<Camera>& cameras);

  // The labels of camera c from the last Detect (PartIndex per pixel on the stride grid).
  const LabelImage& labels(int camera) const { return labels_[camera]; }

 protected:
  // For detectors of other kinds (and test doubles) that override Detect without a forest.
  PoseDetector() = default;

 private:
  const PartForest* forest_ = nullptr;
  const BodyModel* body_ = nullptr;
  PoseDetectorOptions options_;
  PartCentres rest_centres_;
  // One classifier and label / probability image per camera (sized on use).
  void PrepareCameras(int num_cameras);
  std::vector<std::unique_ptr<PartClassifier>> classifiers_;
  std::vector<LabelImage> labels_;
  std::vector<PartProbabilityImage> probabilities_;
  JointProposer proposer_;
};

}  // namespace mocap
