#include "mocap/shape/scan.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/core/limits.h"
#include "mocap/io/sequence.h"
#include "mocap/shape/rest_pose.h"

namespace mocap {

ScanOptions::ScanOptions() {
  turn_shape.sweeps = 2;
  turn_shape.initial_step = 0.04;
  // The height stays the still cloud's top: single turning frames are noisier there.
  turn_shape.parameters.clear();
  for (const std::string& name : BodyShapeParameterNames()) {
    if (name != "height") turn_shape.parameters.push_back(name);
  }
}

Status ScanOptions::Validate() const {
  if (use_range && end_frame >= 0 && end_frame <= begin_frame) {
    return Status::Error("the frame range is empty");
  }
  MOCAP_RETURN_IF_ERROR(still.Validate());
  MOCAP_RETURN_IF_ERROR(cloud.Validate());
  MOCAP_RETURN_IF_ERROR(shape.Validate());
  MOCAP_RETURN_IF_ERROR(turn.Validate());
  MOCAP_RETURN_IF_ERROR(turn_shape.Validate());
  MOCAP_RETURN_IF_ERROR(nonrigid.Validate());
  if (refine_rounds < 0) return Status::Error("refine_rounds must be >= 0");
  if (template_vertices < 2000 || template_vertices > 100000) {
    return Status::Error("template_vertices must be in [2000, 100000]");
  }
  if (joint_neighbours < 1 || !(joint_band_weight > 0 && joint_band_weight <= 0.5)) {
    return Status::Error("joint_neighbours must be >= 1 and joint_band_weight in (0, 0.5]");
  }
  if (!(reference_sigma_m > 0 && min_cos_incidence > 0 && min_cos_incidence <= 1 &&
        unseen_confidence >= 0 && unseen_confidence <= 1)) {
    return Status::Error("confidence settings out of range");
  }
  if (num_threads < 0 || num_threads > kMaxThreads) {
    return Status::Error("num_threads must be in [0, " + std::to_string(kMaxThreads) + "]");
  }
  return Status::Ok();
}

std::string ScanSummary::Text() const {
  std::ostringstream out;
  out << "frames: " << frames.size();
  if (!frames.empty()) out << " (" << frames.front() << ".." << frames.back() << ")";
  out << (detected_still ? ", detected as still" : ", as given") << "\n";
  out << "cloud: " << cloud_points << " points\n";
  if (turn.frames_tried > 0) {
    out << "turning frames: " << turn.frames_used.size() << " of " << turn.frames_tried
        << " registered, " << turn.points_added << " points added\n";
  }
  out << "shape: " << shape_fit.shape.ToString() << " (" << shape_fit.template_builds
      << " coarse templates, pose fit rms " << 1000.0 * shape_fit.rms_m << " mm)\n";
  out << "refined pose fit rms: " << 1000.0 * refine_rms_m << " mm\n";
  out << "deformation: mean distance " << 1000.0 * mean_distance_before_m << " -> "
      << 1000.0 * mean_distance_after_m << " mm over the seen vertices (" << 100.0 * seen_fraction
      << " % of the mesh)\n";
  return out.str();
}

namespace {

// The shape search from `start`, then the full template of the found shape with its pose refined.
// With `start_pose` the search starts from that pose (of the template of `start`).
Status FitTemplate(const ScanCloud& cloud, const ScanOptions& options, const BodyShape& start,
                   const ShapeFitOptions& search, const BodyPose* start_pose, BodyModel* fitted,
                   BodyPose* pose, ScanSummary* summary) {
  ShapeFitOptions shape_options = search;
  shape_options.num_threads = options.num_threads;
  MOCAP_RETURN_IF_ERROR(
      FitShapeAndPose(cloud, start, shape_options, &summary->shape_fit, start_pose));
  MOCAP_RETURN_IF_ERROR(MakeShapeTemplate(summary->shape_fit.shape, options.template_vertices,
                                          options.num_threads, fitted));
  *pose = summary->shape_fit.pose;
  if (options.refine_rounds > 0) {
    PoseFitOptions refine = options.shape.pose;
    refine.rounds = options.refine_rounds;
    PoseFitSummary refine_summary;
    MOCAP_RETURN_IF_ERROR(FitPoseToCloud(*fitted, cloud, refine, pose, &refine_summary));
    summary->refine_rms_m = refine_summary.rms_m;
  }
  return Status::Ok();
}

// The steps after the template fit: deformation, rest pose, joints, confidence.
Status FinishScan(const ScanCloud& cloud, const ScanOptions& options, const BodyModel& fitted,
                  const BodyPose& pose, BodyModel* body, ScanSummary* summary) {
  PosedSkeleton posed;
  posed.Compute(fitted.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(fitted, posed, &vertices);
  NonrigidFitResult deformed;
  MOCAP_RETURN_IF_ERROR(
      FitNonrigid(vertices, fitted.triangles, cloud, options.nonrigid, &deformed));
  summary->mean_distance_before_m = deformed.mean_distance_before_m;
  summary->mean_distance_after_m = deformed.mean_distance_after_m;

  Eigen::Matrix3Xd rest;
  InverseSkinVertices(fitted, posed, deformed.vertices, &rest);
  BodyModel result = fitted;
  result.rest_vertices = rest;
  if (options.move_joints_with_surface) {
    result.skeleton =
        MoveJointsWithSurface(fitted, rest, options.joint_band_weight, options.joint_neighbours);
  }

  // The same pose on the new skeleton: the joint angles carry over, the root is where the moved
  // pelvis joint lands.
  summary->pose = pose;
  const Eigen::Vector3d pelvis =
      posed.world_from_rest(Part::kPelvis) * result.skeleton.rest_joint_centre(Part::kPelvis);
  summary->pose.head<3>() = pelvis;

  int seen = 0;
  result.confidence.assign(result.num_vertices(), static_cast<float>(options.unseen_confidence));
  for (int v = 0; v < result.num_vertices(); ++v) {
    const int point = deformed.match[v];
    if (point < 0) continue;
    ++seen;
    const double cos_incidence =
        std::max<double>(options.min_cos_incidence, cloud.cos_incidence[point]);
    const double sigma = cloud.depth_sigma[point] / cos_incidence;
    const double ratio = sigma / options.reference_sigma_m;
    result.confidence[v] =
        static_cast<float>(std::clamp(1.0 / (1.0 + ratio * ratio), options.unseen_confidence, 1.0));
  }
  summary->seen_fraction = static_cast<double>(seen) / result.num_vertices();
  MOCAP_RETURN_IF_ERROR(result.Validate().WithContext("the scanned body"));
  *body = std::move(result);
  return Status::Ok();
}

bool SeenByEveryCamera(const SequenceReader& reader, int frame_index) {
  for (int c = 1; c < reader.num_cameras(); ++c) {
    if (reader.FindFrame(c, frame_index) < 0) return false;
  }
  return true;
}

// ScanFromCloud on the still frames' cloud, with the turning frames (if any) registered by the
// still fit and added to *cloud, and the shape search run again on the completed cloud.
Status ScanWithTurningFrames(const SequenceReader& reader, const std::vector<int>& turning,
                             const ScanOptions& options, ScanCloud* cloud, BodyModel* body,
                             ScanSummary* summary) {
  auto stage = [&](const char* name, int step) {
    if (options.progress) options.progress(name, step, kScanSteps);
  };
  summary->cloud_points = cloud->size();
  BodyModel fitted;
  BodyPose pose;
  stage("fitting the shape and pose", 2);
  MOCAP_RETURN_IF_ERROR(
      FitTemplate(*cloud, options, BodyShape(), options.shape, nullptr, &fitted, &pose, summary));
  stage("adding the turning frames", 3);
  if (!turning.empty()) {
    MOCAP_RETURN_IF_ERROR(AddTurnFrames(reader, turning, options.cloud, fitted, pose, options.turn,
                                        cloud, &summary->turn));
  }
  if (!summary->turn.frames_used.empty()) {
    // From the still fit's shape and its pose on the coarse template (the search's templates
    // are coarse).
    const BodyShape still_shape = summary->shape_fit.shape;
    const BodyPose still_pose = summary->shape_fit.pose;
    const int still_builds = summary->shape_fit.template_builds;
    stage("fitting the shape again with them", 4);
    MOCAP_RETURN_IF_ERROR(FitTemplate(*cloud, options, still_shape, options.turn_shape, &still_pose,
                                      &fitted, &pose, summary));
    summary->shape_fit.template_builds += still_builds;
  }
  stage("deforming onto the cloud", 5);
  MOCAP_RETURN_IF_ERROR(FinishScan(*cloud, options, fitted, pose, body, summary));
  stage("done", kScanSteps);
  return Status::Ok();
}

}  // namespace

Status ScanFromCloud(const ScanCloud& cloud, const ScanOptions& options, BodyModel* body,
                     ScanSummary* summary) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("scan options"));
  summary->cloud_points = cloud.size();
  BodyModel fitted;
  BodyPose pose;
  MOCAP_RETURN_IF_ERROR(
      FitTemplate(cloud, options, BodyShape(), options.shape, nullptr, &fitted, &pose, summary));
  return FinishScan(cloud, options, fitted, pose, body, summary);
}

Status ScanSubject(const SequenceReader& reader, const ScanOptions& options, BodyModel* body,
                   ScanSummary* summary, ScanCloud* cloud_out) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("scan options"));
  summary->frames.clear();
  if (options.progress) options.progress("finding the still frames", 0, kScanSteps);
  if (options.use_range) {
    for (const SequenceFrame& frame : reader.frames(0)) {
      if (frame.index < options.begin_frame) continue;
      if (options.end_frame >= 0 && frame.index >= options.end_frame) continue;
      if (SeenByEveryCamera(reader, frame.index)) summary->frames.push_back(frame.index);
    }
    if (summary->frames.empty()) {
      return Status::Error(reader.dir() + ": no frame in the range " +
                           std::to_string(options.begin_frame) + ":" +
                           (options.end_frame >= 0 ? std::to_string(options.end_frame) : "") +
                           " is seen by every camera");
    }
    summary->detected_still = false;
  } else {
    MOCAP_RETURN_IF_ERROR(FindStillFrames(reader, options.still, &summary->frames));
    summary->detected_still = true;
  }
  ScanCloud cloud;
  if (options.progress) options.progress("fusing the still frames", 1, kScanSteps);
  MOCAP_RETURN_IF_ERROR(FuseStillFrames(reader, summary->frames, options.cloud, &cloud));

  // The frames after the still ones that every camera has, every frame_step-th.
  std::vector<int> turning;
  if (options.turn.frame_step > 0) {
    int since = options.turn.frame_step - 1;
    for (const SequenceFrame& frame : reader.frames(0)) {
      if (frame.index <= summary->frames.back()) continue;
      if (static_cast<int>(turning.size()) >= options.turn.max_frames) break;
      if (!SeenByEveryCamera(reader, frame.index) || ++since < options.turn.frame_step) continue;
      since = 0;
      turning.push_back(frame.index);
    }
  }
  MOCAP_RETURN_IF_ERROR(ScanWithTurningFrames(reader, turning, options, &cloud, body, summary)
                            .WithContext(reader.dir()));
  if (cloud_out != nullptr) *cloud_out = std::move(cloud);
  return Status::Ok();
}

}  // namespace mocap
