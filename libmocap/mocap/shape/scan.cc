#include "mocap/shape/scan.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/io/sequence.h"
#include "mocap/shape/rest_pose.h"

namespace mocap {

bool ScanOptions::IsValid(std::string* error) const {
  if (use_range && end_frame >= 0 && end_frame <= begin_frame) {
    return *error = "the frame range is empty", false;
  }
  if (!still.IsValid(error) || !cloud.IsValid(error) || !shape.IsValid(error) ||
      !nonrigid.IsValid(error)) {
    return false;
  }
  if (refine_rounds < 0) return *error = "refine_rounds must be >= 0", false;
  if (template_vertices < 2000 || template_vertices > 100000) {
    return *error = "template_vertices must be in [2000, 100000]", false;
  }
  if (joint_neighbours < 1 || !(joint_band_weight > 0 && joint_band_weight <= 0.5)) {
    return *error = "joint_neighbours must be >= 1 and joint_band_weight in (0, 0.5]", false;
  }
  if (!(reference_sigma_m > 0 && min_cos_incidence > 0 && min_cos_incidence <= 1 &&
        unseen_confidence >= 0 && unseen_confidence <= 1)) {
    return *error = "confidence settings out of range", false;
  }
  if (num_threads < 0) return *error = "num_threads must be >= 0", false;
  return true;
}

std::string ScanSummary::Text() const {
  std::ostringstream out;
  out << "frames: " << frames.size();
  if (!frames.empty()) out << " (" << frames.front() << ".." << frames.back() << ")";
  out << (detected_still ? ", detected as still" : ", as given") << "\n";
  out << "cloud: " << cloud_points << " points\n";
  out << "shape: " << shape_fit.shape.ToString() << " (" << shape_fit.template_builds
      << " coarse templates, pose fit rms " << 1000.0 * shape_fit.rms_m << " mm)\n";
  out << "refined pose fit rms: " << 1000.0 * refine_rms_m << " mm\n";
  out << "deformation: mean distance " << 1000.0 * mean_distance_before_m << " -> "
      << 1000.0 * mean_distance_after_m << " mm over the seen vertices (" << 100.0 * seen_fraction
      << " % of the mesh)\n";
  return out.str();
}

Status ScanFromCloud(const ScanCloud& cloud, const ScanOptions& options, BodyModel* body,
                     ScanSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("scan options: " + error);
  summary->cloud_points = cloud.size();
  ShapeFitOptions shape_options = options.shape;
  shape_options.num_threads = options.num_threads;
  MOCAP_RETURN_IF_ERROR(FitShapeAndPose(cloud, BodyShape(), shape_options, &summary->shape_fit));

  BodyModel fitted;
  MOCAP_RETURN_IF_ERROR(MakeShapeTemplate(summary->shape_fit.shape, options.template_vertices,
                                          options.num_threads, &fitted));
  BodyPose pose = summary->shape_fit.pose;
  if (options.refine_rounds > 0) {
    PoseFitOptions refine = options.shape.pose;
    refine.rounds = options.refine_rounds;
    PoseFitSummary refine_summary;
    MOCAP_RETURN_IF_ERROR(FitPoseToCloud(fitted, cloud, refine, &pose, &refine_summary));
    summary->refine_rms_m = refine_summary.rms_m;
  }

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

Status ScanSubject(const SequenceReader& reader, const ScanOptions& options, BodyModel* body,
                   ScanSummary* summary, ScanCloud* cloud_out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("scan options: " + error);
  summary->frames.clear();
  if (options.use_range) {
    for (const SequenceFrame& frame : reader.frames(0)) {
      if (frame.index < options.begin_frame) continue;
      if (options.end_frame >= 0 && frame.index >= options.end_frame) continue;
      bool everywhere = true;
      for (int c = 1; c < reader.num_cameras(); ++c) {
        everywhere = everywhere && reader.FindFrame(c, frame.index) >= 0;
      }
      if (everywhere) summary->frames.push_back(frame.index);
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
  MOCAP_RETURN_IF_ERROR(FuseStillFrames(reader, summary->frames, options.cloud, &cloud));
  MOCAP_RETURN_IF_ERROR(ScanFromCloud(cloud, options, body, summary).WithContext(reader.dir()));
  if (cloud_out != nullptr) *cloud_out = std::move(cloud);
  return Status::Ok();
}

}  // namespace mocap
