#pragma once

// The whole subject scan (mocap-scan, docs/shape.md): still frames -> fused cloud -> shape
// vector and pose of the template -> the turning frames after the still ones registered and
// added to the cloud -> shape search again from there -> non-rigid deformation -> rest pose by
// inverse skinning -> per-vertex confidence.

#include <functional>
#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/body/body_shape.h"
#include "mocap/core/status.h"
#include "mocap/shape/nonrigid_fit.h"
#include "mocap/shape/scan_cloud.h"
#include "mocap/shape/shape_fit.h"
#include "mocap/shape/still_frames.h"
#include "mocap/shape/turn_frames.h"

namespace mocap {

class SequenceReader;

constexpr int kScanSteps = 6;

struct ScanOptions {
  // Frames begin_frame <= index < end_frame (end < 0: to the end) are used as they are when
  // use_range is set; otherwise the still frames are detected over the whole sequence.
  bool use_range = false;
  int begin_frame = 0;
  int end_frame = -1;
  StillFrameOptions still;
  ScanCloudOptions cloud;
  ShapeFitOptions shape;
  // The frames after the still ones (the subject turning, as in scan-pose) and the shape search
  // on the cloud they complete, from the still cloud's shape (finer steps: 0.04, then 0.02).
  // turn.frame_step = 0 scans from the still frames alone.
  TurnFrameOptions turn;
  ShapeFitOptions turn_shape;
  // Pose refinement on the full-resolution template before the deformation.
  int refine_rounds = 3;
  NonrigidFitOptions nonrigid;
  // Vertices of the scanned body (the full template of the fitted shape).
  int template_vertices = 12000;
  // Whether the joint centres follow the mean displacement of their band of blended vertices
  // (or of joint_neighbours nearest rest vertices), rest_pose.h, or stay those of the template
  // of the fitted shape. Off: on the subjects of bench/scan_results.sh the fitted template's
  // joints were far nearer the truth (mean 2.3 / 5.5 / 27.1 mm for tall / short-wide /
  // MakeHuman against 10.0 / 10.9 / 31.8 mm moved): the deformation's displacement of a band is
  // the local surface error, not where the joint inside it lies (docs/shape.md).
  bool move_joints_with_surface = false;
  double joint_band_weight = 0.2;
  int joint_neighbours = 48;
  // Confidence of a seen vertex: 1 / (1 + (sigma / reference_sigma_m)^2), sigma the sensor's
  // axial depth error at the matched point divided by the cosine of its incidence (at least
  // min_cos_incidence); vertices no camera saw get unseen_confidence.
  double reference_sigma_m = 0.01;
  double min_cos_incidence = 0.25;
  double unseen_confidence = 0.2;
  int num_threads = 0;  // template generation; 0 = TBB's default
  // ScanSubject calls it as each of its kScanSteps stages starts (step = stages done before it,
  // a skipped stage counted as done) and once at the end ("done", kScanSteps).
  std::function<void(const std::string& stage, int step, int steps)> progress;

  ScanOptions();
  Status Validate() const;
};

struct ScanSummary {
  std::vector<int> frames;  // frame indices fused
  bool detected_still = false;
  int cloud_points = 0;   // the still frames' fused cloud
  TurnFrameSummary turn;  // frames added while the subject turns
  ShapeFitSummary shape_fit;
  // The scanned body's pose in the fused frames (its own skeleton).
  BodyPose pose = BodyPose::Zero();
  double refine_rms_m = 0.0;
  double mean_distance_before_m = 0.0;  // deformation, over the vertices the cameras saw
  double mean_distance_after_m = 0.0;
  double seen_fraction = 0.0;  // of the vertices
  std::string Text() const;
};

// Scans the subject of the sequence. The cloud is returned for pictures when `cloud` is set.
// Errors: invalid options, unreadable or missing frames, no still frames, nobody in view.
Status ScanSubject(const SequenceReader& reader, const ScanOptions& options, BodyModel* body,
                   ScanSummary* summary, ScanCloud* cloud = nullptr);

// The steps after the cloud (for tests and callers with a cloud of their own; no turning
// frames).
Status ScanFromCloud(const ScanCloud& cloud, const ScanOptions& options, BodyModel* body,
                     ScanSummary* summary);

}  // namespace mocap
