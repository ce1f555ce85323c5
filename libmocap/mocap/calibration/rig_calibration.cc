#include "mocap/calibration/rig_calibration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mocap/calibration/joint_pairs.h"
#include "mocap/core/rotation.h"
#include "mocap/io/sequence.h"

namespace mocap {
namespace {

// The frames of `track` with begin <= frame < end (end < 0: no upper bound).
JointTrack FramesInRange(const JointTrack& track, int begin, int end) {
  JointTrack range;
  range.joint_names = track.joint_names;
  for (int k = 0; k < track.num_frames(); ++k) {
    const int frame = track.frames[k];
    if (frame < begin || (end >= 0 && frame >= end)) continue;
    range.AddFrame(frame, track.times[k], track.positions[k]);
  }
  return range;
}

Status ReadDepthMetres(const SequenceReader& reader, int camera, int frame, FloatImage* depth) {
  DepthImage depth_mm;
  MOCAP_RETURN_IF_ERROR(reader.ReadDepth(camera, frame, &depth_mm));
  depth->Resize(depth_mm.width(), depth_mm.height());
  for (size_t i = 0; i < depth_mm.size(); ++i) depth->data()[i] = 0.001f * depth_mm.data()[i];
  return Status::Ok();
}

double AngleDeg(const Eigen::Matrix3d& rotation) {
  return VectorFromRotation(rotation).norm() * 180.0 / M_PI;
}

}  // namespace

RigCalibrationOptions::RigCalibrationOptions() {
  source_cloud.stride = 3;
  // The floor is fitted among the reference's up-facing pixels only (KeepUpFacing), where it
  // is most of the samples; a tighter band than the 2 cm default keeps the Kinect's depth steps
  // at the far floor (2-3 cm at 3-4 m) from tilting it.
  floor.inlier_distance_m = 0.015;
  floor.iterations = 1000;
}

Status RigCalibrationOptions::Validate() const {
  if (reference < 0) return Status::Error("reference camera index must be >= 0");
  if (begin_frame < 0 || (end_frame >= 0 && end_frame <= begin_frame)) {
    return Status::Error("frame range must have 0 <= begin < end");
  }
  if (!(max_icp_change_deg > 0) || !(max_icp_change_m > 0)) {
    return Status::Error("max_icp_change_deg and max_icp_change_m must be positive");
  }
  if (icp_frames < 0) return Status::Error("icp_frames must be >= 0");
  if (floor_frames < 1 || min_floor_points < 3 || !(min_floor_spread_m >= 0.0)) {
    return Status::Error(
        "floor_frames must be >= 1, min_floor_points >= 3, min_floor_spread_m >= 0");
  }
  MOCAP_RETURN_IF_ERROR(joints.Validate());
  MOCAP_RETURN_IF_ERROR(feet.Validate());
  MOCAP_RETURN_IF_ERROR(floor.Validate());
  MOCAP_RETURN_IF_ERROR(source_cloud.Validate());
  MOCAP_RETURN_IF_ERROR(target_cloud.Validate());
  MOCAP_RETURN_IF_ERROR(icp.Validate());
  return world.Validate();
}

std::string RigCalibrationReport::Text() const {
  std::ostringstream text;
  for (const CameraCalibrationReport& camera : cameras) {
    if (camera.reference) {
      text << camera.camera << ": reference\n";
      continue;
    }
    text << camera.camera << ": skeleton stage: " << camera.skeleton_frames << " frames, "
         << camera.skeleton.BriefReport() << "\n"
         << camera.camera << ": ICP stage: ";
    if (camera.icp_frames == 0) {
      text << "skipped\n";
      continue;
    }
    text << camera.icp_frames << " frames, " << camera.icp.BriefReport();
    if (camera.icp_accepted) {
      const Eigen::Isometry3d change =
          camera.reference_from_camera_skeleton.inverse() * camera.reference_from_camera;
      text << "; moved the skeleton estimate by " << AngleDeg(change.linear()) << " deg, "
           << 1000.0 * change.translation().norm() << " mm\n";
    } else {
      text << "; not used (did not converge or moved too far): the skeleton estimate stands\n";
    }
  }
  if (world_frame_index >= 0) {
    switch (floor_source) {
      case WorldFloorSource::kReferenceFrame:
        text << "world frame: floor and hips of frame " << world_frame_index << " ("
             << floor_inliers << " of " << floor_points << " up-facing points on the floor)\n";
        break;
      case WorldFloorSource::kAllCameras:
        text << "world frame: floor of every camera's points over several frames (" << floor_inliers
             << " of " << floor_points << " on the floor), hips of frame " << world_frame_index
             << "\n";
        break;
      case WorldFloorSource::kFeet:
        text << "world frame: floor from the person's feet and trunk, hips of frame "
             << world_frame_index << "\n";
        break;
    }
  }
  for (const std::string& weak : weak_stages) text << "weak stage: " << weak << "\n";
  return text.str();
}

Status CalibrateRig(const SequenceReader& reader, const std::vector<JointTrack>& joints,
                    const RigCalibrationOptions& options, CameraRig* rig,
                    RigCalibrationReport* report) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("calibration options"));
  const CameraRig& input = reader.rig();
  const int num_cameras = reader.num_cameras();
  if (num_cameras < 2) return Status::Error(reader.dir() + ": the rig has only one camera");
  if (options.reference >= num_cameras) {
    return Status::Error("reference camera " + std::to_string(options.reference) +
                         " is not in the rig (" + std::to_string(num_cameras) + " cameras)");
  }
  if (static_cast<int>(joints.size()) != num_cameras) {
    return Status::Error("expected joints for " + std::to_string(num_cameras) + " cameras, got " +
                         std::to_string(joints.size()));
  }
  const int ref = options.reference;
  const std::string& ref_name = input.cameras[ref].camera.name;
  *report = RigCalibrationReport();
  report->cameras.resize(num_cameras);
  std::vector<JointTrack> tracks;
  for (int c = 0; c < num_cameras; ++c) {
    tracks.push_back(FramesInRange(joints[c], options.begin_frame, options.end_frame));
    report->cameras[c].camera = input.cameras[c].camera.name;
    report->cameras[c].reference = c == ref;
    if (tracks[c].num_frames() == 0) {
      return Status::Error("camera " + input.cameras[c].camera.name +
                           ": no joints in the frame range (the camera never sees the person?)");
    }
  }

  std::vector<Eigen::Isometry3d> reference_from_camera(num_cameras, Eigen::Isometry3d::Identity());
  for (int c = 0; c < num_cameras; ++c) {
    if (c == ref) continue;
    CameraCalibrationReport& camera_report = report->cameras[c];
    const std::string where = "camera " + input.cameras[c].camera.name + ": ";
    // Skeleton stage: camera c's joints (source) onto the reference's (target).
    std::vector<std::vector<Eigen::Vector3d>> source, target;
    Status status = PairJointTracks(tracks[c], tracks[ref], &source, &target);
    if (!status.ok()) {
      return status.WithContext(where + "skeleton stage (frames seen by it and " + ref_name + ")");
    }
    camera_report.skeleton_frames = static_cast<int>(source.size());
    Eigen::Isometry3d estimate;
    status = AbsoluteOrientationFromJoints(source, target, {}, options.joints, &estimate,
                                           &camera_report.skeleton);
    if (!status.ok() && status.message().find("no consensus") != std::string::npos) {
      // One camera's skeletons were often wrong (a near camera that sees the feet or the head
      // only part of the time re-detects the person again and again): the frames it tracked
      // well still agree, fewer of them. Half the share of inliers and 1.5 times the threshold,
      // reported as a weak stage; ICP and the refinement by tracking refine it.
      const std::string first_try = status.message();
      JointOrientationOptions loose = options.joints;
      loose.ransac.min_inlier_fraction *= 0.5;
      loose.ransac.inlier_threshold_m *= 1.5;
      status = AbsoluteOrientationFromJoints(source, target, {}, loose, &estimate,
                                             &camera_report.skeleton);
      if (status.ok()) {
        report->weak_stages.push_back(
            input.cameras[c].camera.name + ": skeleton stage: " + first_try +
            "; refitted with looser consensus (" + camera_report.skeleton.BriefReport() + ")");
      }
    }
    if (!status.ok()) return status.WithContext(where + "skeleton stage");
    camera_report.reference_from_camera_skeleton = estimate;
    camera_report.reference_from_camera = estimate;
    reference_from_camera[c] = estimate;
    if (options.icp_frames == 0) continue;  // ICP stage skipped

    // ICP stage over frames both cameras recorded (by frame number), spread over the range.
    std::vector<int> common;
    for (const SequenceFrame& frame : reader.frames(c)) {
      if (frame.index < options.begin_frame ||
          (options.end_frame >= 0 && frame.index >= options.end_frame)) {
        continue;
      }
      if (reader.FindFrame(ref, frame.index) >= 0) common.push_back(frame.index);
    }
    if (common.empty()) {
      return Status::Error(where + "ICP stage: no depth frame shared with " + ref_name +
                           " in the range");
    }
    const int count = std::min<int>(options.icp_frames, static_cast<int>(common.size()));
    std::vector<IcpFrame> frames(count);
    FloatImage depth;
    for (int k = 0; k < count; ++k) {
      const int frame =
          common[count > 1 ? static_cast<size_t>(k) * (common.size() - 1) / (count - 1) : 0];
      MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, c, frame, &depth));
      MOCAP_RETURN_IF_ERROR(DepthCloud(depth, input.cameras[c].camera.intrinsics,
                                       options.source_cloud, &frames[k].source_points,
                                       &frames[k].source_normals));
      MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, ref, frame, &depth));
      MOCAP_RETURN_IF_ERROR(DepthCloud(depth, input.cameras[ref].camera.intrinsics,
                                       options.target_cloud, &frames[k].target_points,
                                       &frames[k].target_normals));
    }
    camera_report.icp_frames = count;
    status = AlignPointToPlane(frames, options.icp, &estimate, &camera_report.icp);
    if (!status.ok()) {
      // Cameras far apart share too little of the scene (opposite, low cameras see little but
      // the person): a weak stage, not a failed calibration; the skeleton estimate stands.
      camera_report.icp_accepted = false;
      report->weak_stages.push_back(input.cameras[c].camera.name + ": ICP stage: " +
                                    status.message() + "; not used, the skeleton estimate stands");
      continue;
    }
    const Eigen::Isometry3d change =
        camera_report.reference_from_camera_skeleton.inverse() * estimate;
    camera_report.icp_accepted = camera_report.icp.converged &&
                                 AngleDeg(change.linear()) <= options.max_icp_change_deg &&
                                 change.translation().norm() <= options.max_icp_change_m;
    if (!camera_report.icp_accepted) {
      estimate = camera_report.reference_from_camera_skeleton;
      report->weak_stages.push_back(
          input.cameras[c].camera.name +
          ": ICP stage: " + (camera_report.icp.converged ? "moved too far" : "did not converge") +
          ", not used; the skeleton estimate stands");
    }
    camera_report.reference_from_camera = estimate;
    reference_from_camera[c] = estimate;
  }

  // World frame: the reference camera's floor and the person's hips at its first frame that has
  // both hips.
  const JointTrack& ref_track = tracks[ref];
  const int left = ref_track.JointIndex("left_hip"), right = ref_track.JointIndex("right_hip");
  if (left < 0 || right < 0) {
    return Status::Error("camera " + ref_name +
                         ": world frame: the reference joints have no left_hip / right_hip");
  }
  const int frame = ref_track.frames[0];
  FloatImage depth;
  MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, ref, frame, &depth));
  const CameraIntrinsics& ref_intrinsics = input.cameras[ref].camera.intrinsics;
  std::vector<Eigen::Vector3d> points;
  AppendUpFacingPoints(depth, ref_intrinsics, options.floor, Eigen::Isometry3d::Identity(),
                       &points);
  Plane floor;
  // At least min_floor_points on the floor, not just a share of the up-facing points: a low
  // camera may see a few dozen up-facing points only (the person's shoulders, the far floor's
  // depth steps), and a plane through a dozen of them was seen 34 degrees off.
  Status status = FitFloorToPoints(points, options.floor, options.min_floor_points, &floor,
                                   &report->floor_inliers, options.min_floor_spread_m);
  report->floor_points = static_cast<int>(points.size());
  if (!status.ok()) {
    // Fallback 1: every camera's up-facing pixels over several frames, in the reference frame.
    const std::string first_try = status.message();
    std::vector<int> spread;
    for (const SequenceFrame& sequence_frame : reader.frames(ref)) {
      if (sequence_frame.index < options.begin_frame ||
          (options.end_frame >= 0 && sequence_frame.index >= options.end_frame)) {
        continue;
      }
      spread.push_back(sequence_frame.index);
    }
    const int count = std::min<int>(options.floor_frames, static_cast<int>(spread.size()));
    points.clear();
    for (int k = 0; k < count; ++k) {
      const int index =
          spread[count > 1 ? static_cast<size_t>(k) * (spread.size() - 1) / (count - 1) : 0];
      for (int c = 0; c < num_cameras; ++c) {
        if (reader.FindFrame(c, index) < 0) continue;
        MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, c, index, &depth));
        // Every pixel, not only the up-facing ones: a floor seen at grazing angles far away has
        // normals too noisy for KeepUpFacing (on the 180-degree rig 0.6 m high only a 13 cm patch
        // of it passed), while its points still lie on one plane.
        const CameraIntrinsics& intrinsics = input.cameras[c].camera.intrinsics;
        for (int y = 0; y < depth.height(); y += options.floor.stride) {
          for (int x = 0; x < depth.width(); x += options.floor.stride) {
            const float z = depth(x, y);
            if (z > 0.0f && std::isfinite(z)) {
              points.push_back(reference_from_camera[c] *
                               intrinsics.Unproject(Eigen::Vector2d(x, y), z));
            }
          }
        }
      }
    }
    report->floor_points = static_cast<int>(points.size());
    // The share asked of all points is 1 % (the floor was 3.6 % of a low camera's view), with
    // the absolute count and the spread as in the first try.
    FloorFitOptions all_points = options.floor;
    all_points.min_inlier_fraction = options.all_points_floor_fraction;
    status = FitFloorToPoints(points, all_points, options.min_floor_points, &floor,
                              &report->floor_inliers, options.min_floor_spread_m);
    // The person's feet and the level cameras (fallback 2) must roughly agree: over all pixels a
    // tilted plane through the walls' feet and floor strips was seen to pass (17.5 degrees off).
    FeetFloorOptions feet = options.feet;
    if (options.level_cameras) {
      for (const Eigen::Isometry3d& transform : reference_from_camera) {
        feet.level_axes.push_back(transform.linear().col(0));
      }
    }
    Plane feet_floor;
    const bool have_feet =
        options.floor_from_feet && FloorFromFeet(ref_track, feet, &feet_floor).ok();
    if (status.ok() && have_feet) {
      const double disagree_deg =
          std::acos(std::min(1.0, floor.head<3>().dot(feet_floor.head<3>()))) * 180.0 / M_PI;
      if (disagree_deg > options.max_floor_feet_disagreement_deg) {
        std::ostringstream out;
        out << "floor fit: the plane found over every camera's points (" << report->floor_inliers
            << " of " << points.size() << ") is " << disagree_deg
            << " deg from the up of the person's feet and the level cameras";
        status = Status::Error(out.str());
      }
    }
    if (status.ok()) {
      report->floor_source = WorldFloorSource::kAllCameras;
      report->weak_stages.push_back(
          "world frame: too little floor in " + ref_name + "'s frame " + std::to_string(frame) +
          " (" + first_try + "); the floor is fitted to every camera's points over " +
          std::to_string(count) + " frames through the pairwise calibration");
    } else if (options.floor_from_feet) {
      // Fallback 2: the person's trunk and feet; gravity from the person, not the depth.
      const std::string second_try = status.message();
      status = FloorFromFeet(ref_track, feet, &floor);
      if (!status.ok()) {
        return status.WithContext("camera " + ref_name + ": world frame: no floor in the views (" +
                                  second_try + ")");
      }
      report->floor_source = WorldFloorSource::kFeet;
      report->floor_inliers = 0;
      report->weak_stages.push_back(
          "world frame: no floor in any camera's view (" + second_try + "); up from " +
          (options.level_cameras ? "level cameras (no roll) and " : "") +
          "the feet to the trunk, the floor below the ankles: expect degrees of tilt");
    } else {
      return status.WithContext("camera " + ref_name + ": world frame (every camera, " +
                                std::to_string(count) + " frames)");
    }
  }
  std::vector<Eigen::Isometry3d> world_from_camera;
  Eigen::Isometry3d world_from_reference;
  status = WorldFromReference(floor, ref_track.positions[0][left], ref_track.positions[0][right],
                              options.world, &world_from_reference);
  if (!status.ok()) {
    return status.WithContext("camera " + ref_name + ": world frame (frame " +
                              std::to_string(frame) + ")");
  }
  for (const Eigen::Isometry3d& transform : reference_from_camera) {
    world_from_camera.push_back(world_from_reference * transform);
  }
  report->world_frame_index = frame;
  *rig = input;
  for (int c = 0; c < num_cameras; ++c) {
    rig->cameras[c].camera.world_from_camera = world_from_camera[c];
    rig->cameras[c].has_extrinsics = true;
  }
  return Status::Ok();
}

}  // namespace mocap
