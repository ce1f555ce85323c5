#include "mocap/shape/turn_frames.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glog/logging.h>
#include <Eigen/LU>

#include "mocap/body/skinning.h"
#include "mocap/io/sequence.h"
#include "mocap/geometry/point_index.h"
#include "mocap/shape/rest_pose.h"

namespace mocap {

TurnFrameOptions::TurnFrameOptions() { pose.rounds = 4; }

Status TurnFrameOptions::Validate() const {
  if (frame_step < 0 || max_frames < 0 || points_per_frame < 1) {
    return Status::Error("frame_step and max_frames must be >= 0, points_per_frame >= 1");
  }
  if (!(max_rms_m > 0) || !(max_distance_m > 0) || !(fill_distance_m >= 0)) {
    return Status::Error("max_rms_m and max_distance_m must be positive, fill_distance_m >= 0");
  }
  return pose.Validate();
}

Status AddTurnFrames(const SequenceReader& reader, const std::vector<int>& frames,
                     const ScanCloudOptions& cloud_options, const BodyModel& body,
                     const BodyPose& still_pose, const TurnFrameOptions& options, ScanCloud* cloud,
                     TurnFrameSummary* summary) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("turn frame options"));
  *summary = TurnFrameSummary();
  std::vector<Camera> cameras;
  for (int c = 0; c < reader.num_cameras(); ++c) cameras.push_back(reader.rig().cameras[c].camera);

  PosedSkeleton still;
  still.Compute(body.skeleton, still_pose);
  std::vector<VertexSkinMap> to_still(body.num_vertices());
  for (int v = 0; v < body.num_vertices(); ++v) to_still[v] = BlendedSkinMap(body, still, v);
  const Eigen::Isometry3d still_pelvis = still.world_from_rest(Part::kPelvis);

  PointIndex given;
  if (cloud->size() > 0) given.Build(cloud->points);
  const double fill_sq = options.fill_distance_m * options.fill_distance_m;
  std::vector<int> given_nearest;
  std::vector<float> given_distance_sq;

  BodyPose pose = still_pose;
  std::vector<DepthImage> depths(cameras.size());
  ScanCloud frame_cloud;
  PosedSkeleton posed;
  Eigen::Matrix3Xd vertices, queries, carried, carried_normals;
  PointIndex index;
  std::vector<int> nearest, kept;
  std::vector<float> distance_sq;
  const double max_sq = options.max_distance_m * options.max_distance_m;
  for (int f : frames) {
    for (size_t c = 0; c < cameras.size(); ++c) {
      MOCAP_RETURN_IF_ERROR(reader.ReadDepth(static_cast<int>(c), f, &depths[c]));
    }
    ++summary->frames_tried;
    // A camera that lost the person in this frame (or a frame the fit does not explain) is left
    // out: the still cloud already has what the scan needs.
    if (!FuseAveragedDepths(cameras, depths, cloud_options, &frame_cloud).ok()) continue;
    BodyPose frame_pose = pose;
    PoseFitSummary fit;
    if (!FitPoseToCloud(body, frame_cloud, options.pose, &frame_pose, &fit).ok() ||
        fit.rms_m > options.max_rms_m) {
      VLOG(1) << "turn frame " << f << " left out: pose fit rms " << 1000 * fit.rms_m << " mm";
      continue;
    }
    pose = frame_pose;
    posed.Compute(body.skeleton, pose);
    SkinVertices(body, posed, &vertices);
    index.Build(vertices);

    // Each camera of this frame is a new viewpoint of the person in the still pose.
    const Eigen::Isometry3d still_from_frame =
        still_pelvis * posed.world_from_rest(Part::kPelvis).inverse();
    const int first_camera = static_cast<int>(cloud->camera_centres.size());
    for (const Eigen::Vector3d& centre : frame_cloud.camera_centres) {
      cloud->camera_centres.push_back(still_from_frame * centre);
    }
    // The frame's points near the posed body (evenly subsampled), carried into the still pose.
    const int step = std::max(1, frame_cloud.size() / options.points_per_frame);
    const int count = (frame_cloud.size() + step - 1) / step;
    queries.resize(3, count);
    for (int k = 0; k < count; ++k) queries.col(k) = frame_cloud.points.col(k * step);
    index.NearestOfAll(queries, &nearest, &distance_sq);
    kept.clear();
    for (int k = 0; k < count; ++k) {
      if (distance_sq[k] <= max_sq) kept.push_back(k);
    }
    carried.resize(3, kept.size());
    carried_normals.resize(3, kept.size());
    for (size_t j = 0; j < kept.size(); ++j) {
      const int i = kept[j] * step;
      const int v = nearest[kept[j]];
      const VertexSkinMap from = BlendedSkinMap(body, posed, v);
      const Eigen::Matrix3d rest_from_frame = from.linear.inverse();
      const Eigen::Vector3d rest = rest_from_frame * (frame_cloud.points.col(i) - from.translation);
      carried.col(j) = to_still[v].linear * rest + to_still[v].translation;
      carried_normals.col(j) =
          (to_still[v].linear * rest_from_frame * frame_cloud.normals.col(i)).normalized();
    }
    // Left out where the given cloud already is.
    given_distance_sq.assign(kept.size(), std::numeric_limits<float>::infinity());
    if (given.size() > 0 && !kept.empty()) {
      given.NearestOfAll(carried, &given_nearest, &given_distance_sq);
    }
    const int start = cloud->size();
    cloud->points.conservativeResize(3, start + static_cast<int>(kept.size()));
    cloud->normals.conservativeResize(3, start + static_cast<int>(kept.size()));
    int added = 0;
    for (size_t j = 0; j < kept.size(); ++j) {
      if (given_distance_sq[j] < fill_sq) continue;
      const int i = kept[j] * step;
      const int column = start + added++;
      cloud->points.col(column) = carried.col(j);
      cloud->normals.col(column) = carried_normals.col(j);
      cloud->camera.push_back(first_camera + frame_cloud.camera[i]);
      cloud->depth_sigma.push_back(frame_cloud.depth_sigma[i]);
      cloud->cos_incidence.push_back(frame_cloud.cos_incidence[i]);
    }
    cloud->points.conservativeResize(3, start + added);
    cloud->normals.conservativeResize(3, start + added);
    summary->frames_used.push_back(f);
    summary->points_added += added;
    VLOG(1) << "turn frame " << f << ": rms " << 1000 * fit.rms_m << " mm, " << added << " points";
  }
  return Status::Ok();
}

}  // namespace mocap
