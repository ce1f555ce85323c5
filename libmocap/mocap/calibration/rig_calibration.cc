#include "mocap/calibration/rig_calibration.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include <glog/logging.h>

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

bool KnownPlane(const Plane& plane) { return plane.allFinite() && plane.head<3>().norm() > 0.5; }

// The midpoint of the hips at row k of a track (the person's centre for the free-space check).
Eigen::Vector3d Pelvis(const JointTrack& track, int k) {
  const int left = track.JointIndex("left_hip"), right = track.JointIndex("right_hip");
  return 0.5 * (track.positions[k][left] + track.positions[k][right]);
}

// Up to `count` of `frames`, spread evenly from the first to the last.
std::vector<int> SpreadEvenly(const std::vector<int>& frames, int count) {
  count = std::min<int>(count, static_cast<int>(frames.size()));
  std::vector<int> spread;
  for (int k = 0; k < count; ++k) {
    spread.push_back(
        frames[count > 1 ? static_cast<size_t>(k) * (frames.size() - 1) / (count - 1) : 0]);
  }
  return spread;
}

// Up to `count` frame numbers spread evenly over the frames both tracks have and both cameras
// recorded depth for.
std::vector<int> SpreadCommonFrames(const SequenceReader& reader, int camera, int reference,
                                    const JointTrack& camera_track,
                                    const JointTrack& reference_track, int count) {
  std::vector<int> common;
  for (int frame : camera_track.frames) {
    if (reference_track.FindFrame(frame) >= 0 && reader.FindFrame(camera, frame) >= 0 &&
        reader.FindFrame(reference, frame) >= 0) {
      common.push_back(frame);
    }
  }
  return SpreadEvenly(common, count);
}

// The free-space check of camera against reference over `frames`, each with both tracks' pelvis
// as the person's centre.
Status BuildFreeSpaceCheck(const SequenceReader& reader, int camera, int reference,
                           const JointTrack& camera_track, const JointTrack& reference_track,
                           const Plane& camera_floor, const Plane& reference_floor,
                           const std::vector<int>& frames, const FreeSpaceOptions& options,
                           std::unique_ptr<FreeSpaceCheck>* check) {
  const CameraRig& rig = reader.rig();
  *check = std::make_unique<FreeSpaceCheck>(rig.cameras[reference].camera.intrinsics,
                                            rig.cameras[camera].camera.intrinsics, reference_floor,
                                            camera_floor, options);
  FloatImage reference_depth, camera_depth;
  for (int frame : frames) {
    MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, reference, frame, &reference_depth));
    MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, camera, frame, &camera_depth));
    MOCAP_RETURN_IF_ERROR((*check)->AddFrame(
        reference_depth, camera_depth, Pelvis(reference_track, reference_track.FindFrame(frame)),
        Pelvis(camera_track, camera_track.FindFrame(frame))));
  }
  return Status::Ok();
}

// A camera's floor from its up-facing pixels at one frame (for the free-space check when no
// floor was given). Errors as FitFloorToPoints.
Status FloorOfCamera(const SequenceReader& reader, int camera, int frame,
                     const RigCalibrationOptions& options, Plane* floor) {
  FloatImage depth;
  MOCAP_RETURN_IF_ERROR(ReadDepthMetres(reader, camera, frame, &depth));
  std::vector<Eigen::Vector3d> points;
  AppendUpFacingPoints(depth, reader.rig().cameras[camera].camera.intrinsics, options.floor,
                       Eigen::Isometry3d::Identity(), &points);
  return FitFloorToPoints(points, options.floor, options.min_floor_points, floor, nullptr,
                          options.min_floor_spread_m);
}

// Each camera's floor for the free-space check: given, or fitted to its up-facing pixels at its
// first frame with joints; unknown (zero) when neither worked, when the check is off, or when a
// track has no hips (no person centre).
std::vector<Plane> FloorsForCheck(const SequenceReader& reader,
                                  const std::vector<JointTrack>& tracks,
                                  const std::vector<Plane>& camera_floors,
                                  const RigCalibrationOptions& options) {
  const int num_cameras = static_cast<int>(tracks.size());
  std::vector<Plane> floors(num_cameras, Plane::Zero());
  for (const JointTrack& track : tracks) {
    if (track.num_frames() == 0 || track.JointIndex("left_hip") < 0 ||
        track.JointIndex("right_hip") < 0) {
      return floors;
    }
  }
  if (options.free_space_frames == 0) return floors;
  for (int c = 0; c < num_cameras; ++c) {
    if (static_cast<int>(camera_floors.size()) == num_cameras && KnownPlane(camera_floors[c])) {
      floors[c] = camera_floors[c] / camera_floors[c].head<3>().norm();
    } else if (reader.FindFrame(c, tracks[c].frames[0]) >= 0 &&
               !FloorOfCamera(reader, c, tracks[c].frames[0], options, &floors[c]).ok()) {
      floors[c] = Plane::Zero();
    }
  }
  return floors;
}

std::string FreeSpaceText(const FreeSpaceScore& score) {
  std::ostringstream text;
  text.precision(3);
  text << 100.0 * score.violation_fraction() << " % of the samples in the other view's free space"
       << " (person " << 100.0 * score.person_violation_fraction() << " %), cost "
       << FreeSpaceCost(score);
  return text.str();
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
  if (free_space_frames < 0 || min_free_space_frames < 1) {
    return Status::Error("free_space_frames must be >= 0 and min_free_space_frames >= 1");
  }
  if (!(max_skeleton_excess_cost >= 0) || !(max_icp_excess_cost >= 0) ||
      !(max_refinement_excess_cost >= 0)) {
    return Status::Error(
        "max_skeleton_excess_cost, max_icp_excess_cost and max_refinement_excess_cost must be "
        ">= 0");
  }
  MOCAP_RETURN_IF_ERROR(free_space.Validate());
  MOCAP_RETURN_IF_ERROR(floor_search.Validate());
  MOCAP_RETURN_IF_ERROR(free_space_refine.Validate());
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
         << (camera.skeleton_ok ? camera.skeleton.BriefReport() : std::string("failed")) << "\n";
    if (camera.free_space_frames > 0) {
      text << camera.camera << ": free-space check: " << camera.free_space_frames << " frames";
      if (camera.skeleton_ok)
        text << "; skeleton pose: " << FreeSpaceText(camera.skeleton_free_space);
      if (camera.searched) {
        text << "; floor search: " << FreeSpaceText(camera.search_free_space);
        if (camera.skeleton_ok) {
          const Eigen::Isometry3d apart =
              camera.reference_from_camera_skeleton.inverse() * camera.reference_from_camera_search;
          text << ", " << AngleDeg(apart.linear()) << " deg and "
               << 1000.0 * apart.translation().norm() << " mm from the skeleton pose";
        }
        text << (camera.search_used ? "; the search's pose is used"
                                    : "; the skeleton pose is used");
      }
      if (camera.search_used) {
        text << ", refined by free space by " << camera.free_space_refine_deg << " deg, "
             << 1000.0 * camera.free_space_refine_m << " mm";
      }
      text << "\n";
    }
    text << camera.camera << ": ICP stage: ";
    if (camera.icp_frames == 0) {
      text << "skipped\n";
      continue;
    }
    text << camera.icp_frames << " frames, " << camera.icp.BriefReport();
    if (camera.icp_accepted) {
      const Eigen::Isometry3d change =
          camera.reference_from_camera_start.inverse() * camera.reference_from_camera;
      text << "; moved the estimate by " << AngleDeg(change.linear()) << " deg, "
           << 1000.0 * change.translation().norm() << " mm";
    } else {
      text << "; not used (did not converge, moved too far or against free space): the estimate "
              "before it stands";
    }
    if (camera.free_space_frames > 0) {
      text << "; result: " << FreeSpaceText(camera.result_free_space);
    }
    text << "\n";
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
                    RigCalibrationReport* report, const std::vector<Plane>& camera_floors) {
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
  if (!camera_floors.empty() && static_cast<int>(camera_floors.size()) != num_cameras) {
    return Status::Error("expected floors for " + std::to_string(num_cameras) + " cameras, got " +
                         std::to_string(camera_floors.size()));
  }
  const std::vector<Plane> floors = FloorsForCheck(reader, tracks, camera_floors, options);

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
    const Status skeleton_status = status;
    camera_report.skeleton_ok = status.ok();
    if (status.ok()) camera_report.reference_from_camera_skeleton = estimate;

    // Free-space check: is the skeleton stage's pose consistent with what both cameras saw? With
    // both floors known, the floor search looks for the pose that is, and stands in for a
    // skeleton stage that failed or is clearly worse (a subject far from the template tracked by
    // one camera alone gives skeletons that disagree, docs/calibration.md).
    std::unique_ptr<FreeSpaceCheck> check;
    const bool floors_known = KnownPlane(floors[c]) && KnownPlane(floors[ref]);
    if (floors_known) {
      const std::vector<int> check_frames =
          SpreadCommonFrames(reader, c, ref, tracks[c], tracks[ref], options.free_space_frames);
      if (static_cast<int>(check_frames.size()) >= options.min_free_space_frames) {
        MOCAP_RETURN_IF_ERROR(BuildFreeSpaceCheck(reader, c, ref, tracks[c], tracks[ref], floors[c],
                                                  floors[ref], check_frames, options.free_space,
                                                  &check));
        camera_report.free_space_frames = static_cast<int>(check_frames.size());
      }
    }
    if (check != nullptr) {
      if (camera_report.skeleton_ok) camera_report.skeleton_free_space = check->Score(estimate);
      std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> anchors;
      for (int k = 0; k < tracks[c].num_frames(); ++k) {
        const int row = tracks[ref].FindFrame(tracks[c].frames[k]);
        if (row >= 0) anchors.emplace_back(Pelvis(tracks[ref], row), Pelvis(tracks[c], k));
      }
      Eigen::Isometry3d found;
      camera_report.searched = SearchRigOnFloor(*check, anchors, options.floor_search, &found,
                                                &camera_report.search_free_space)
                                   .ok();
      if (camera_report.searched) {
        camera_report.reference_from_camera_search = found;
        camera_report.search_used =
            !camera_report.skeleton_ok ||
            FreeSpaceCost(camera_report.skeleton_free_space) >
                FreeSpaceCost(camera_report.search_free_space) + options.max_skeleton_excess_cost;
      }
      if (camera_report.search_used) {
        estimate = found;
        report->weak_stages.push_back(
            input.cameras[c].camera.name + ": skeleton stage: " +
            (camera_report.skeleton_ok ? "its pose contradicts the depth (" +
                                             FreeSpaceText(camera_report.skeleton_free_space) + ")"
                                       : skeleton_status.message()) +
            "; the free-space floor search's pose is used (" +
            FreeSpaceText(camera_report.search_free_space) + ")");
      }
    }
    if (!camera_report.skeleton_ok && !camera_report.search_used) {
      return skeleton_status.WithContext(where + "skeleton stage");
    }
    if (camera_report.search_used) {
      // The search held each camera's floor fixed (a floor from a wall or a grazing view is a
      // degree or more off): the free-space refinement frees all six degrees of freedom, turning
      // about the person. Only here: on the Kinect v1 simulator the cost's minima lie up to a
      // degree from the true pose (docs/calibration.md), worse than a skeleton stage that agrees
      // with the depth.
      Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
      int pivots = 0;
      for (int k = 0; k < tracks[c].num_frames(); ++k) {
        const int row = tracks[ref].FindFrame(tracks[c].frames[k]);
        if (row >= 0) pivot += Pelvis(tracks[ref], row), ++pivots;
      }
      pivot /= std::max(1, pivots);
      const Eigen::Isometry3d before = estimate;
      MOCAP_RETURN_IF_ERROR(RefineByFreeSpace(*check, pivot, options.free_space_refine, &estimate,
                                              &camera_report.result_free_space)
                                .WithContext(where + "free-space refinement"));
      const Eigen::Isometry3d change = before.inverse() * estimate;
      camera_report.free_space_refine_deg = AngleDeg(change.linear());
      camera_report.free_space_refine_m = change.translation().norm();
    }
    if (check != nullptr && !camera_report.search_used) {
      camera_report.result_free_space = check->Score(estimate);
    }
    const Eigen::Isometry3d start = estimate;
    camera_report.reference_from_camera_start = estimate;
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
    const std::vector<int> icp_frames = SpreadEvenly(common, options.icp_frames);
    const int count = static_cast<int>(icp_frames.size());
    std::vector<IcpFrame> frames(count);
    FloatImage depth;
    for (int k = 0; k < count; ++k) {
      const int frame = icp_frames[k];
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
      // the person): a weak stage, not a failed calibration; the estimate before it stands.
      camera_report.icp_accepted = false;
      report->weak_stages.push_back(input.cameras[c].camera.name + ": ICP stage: " +
                                    status.message() + "; not used, the estimate before it stands");
      continue;
    }
    const Eigen::Isometry3d change = start.inverse() * estimate;
    const bool moved_too_far = AngleDeg(change.linear()) > options.max_icp_change_deg ||
                               change.translation().norm() > options.max_icp_change_m;
    // Whole-view ICP can converge to a floor-dominated minimum that puts the person in the other
    // camera's free space; the check catches it.
    FreeSpaceScore icp_free_space;
    if (check != nullptr) icp_free_space = check->Score(estimate);
    const bool against_free_space =
        camera_report.search_used &&
        FreeSpaceCost(icp_free_space) >
            FreeSpaceCost(camera_report.result_free_space) + options.max_icp_excess_cost;
    camera_report.icp_accepted =
        camera_report.icp.converged && !moved_too_far && !against_free_space;
    if (!camera_report.icp_accepted) {
      estimate = start;
      report->weak_stages.push_back(input.cameras[c].camera.name + ": ICP stage: " +
                                    (!camera_report.icp.converged ? std::string("did not converge")
                                     : moved_too_far              ? std::string("moved too far")
                                                     : "its pose contradicts the depth (" +
                                                           FreeSpaceText(icp_free_space) + ")") +
                                    ", not used; the estimate before it stands");
    } else if (check != nullptr) {
      camera_report.result_free_space = icp_free_space;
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
    const std::vector<int> floor_frames = SpreadEvenly(spread, options.floor_frames);
    const int count = static_cast<int>(floor_frames.size());
    points.clear();
    for (int index : floor_frames) {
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
    // The person turned side-on or leant at the first frame: the heading (and the origin below
    // the hips) from the first later frame whose hips give one. The heading is a convention of
    // the world frame (DESIGN.md §3), not a measurement, so a later frame is as good.
    const std::string first_try = status.message();
    for (int k = 1; k < ref_track.num_frames() && !status.ok(); ++k) {
      status =
          WorldFromReference(floor, ref_track.positions[k][left], ref_track.positions[k][right],
                             options.world, &world_from_reference);
      if (status.ok()) {
        report->heading_frame_index = ref_track.frames[k];
        report->weak_stages.push_back("world frame: the hips of frame " + std::to_string(frame) +
                                      " give no heading (" + first_try + "); heading from frame " +
                                      std::to_string(ref_track.frames[k]));
      }
    }
    if (!status.ok()) {
      return Status::Error(first_try).WithContext("camera " + ref_name + ": world frame (frame " +
                                                  std::to_string(frame) + " and every later one)");
    }
  } else {
    report->heading_frame_index = frame;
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

Status ScoreRigByFreeSpace(const SequenceReader& reader, const std::vector<JointTrack>& joints,
                           const CameraRig& rig, const RigCalibrationOptions& options,
                           std::vector<FreeSpaceScore>* scores,
                           const std::vector<Plane>& camera_floors) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("calibration options"));
  const int num_cameras = reader.num_cameras();
  if (static_cast<int>(joints.size()) != num_cameras ||
      static_cast<int>(rig.cameras.size()) != num_cameras || options.reference >= num_cameras) {
    return Status::Error("free-space score: joints, rig and sequence disagree on the cameras");
  }
  std::vector<JointTrack> tracks;
  for (const JointTrack& track : joints) {
    tracks.push_back(FramesInRange(track, options.begin_frame, options.end_frame));
  }
  const std::vector<Plane> floors = FloorsForCheck(reader, tracks, camera_floors, options);
  const int ref = options.reference;
  scores->assign(num_cameras, FreeSpaceScore());
  for (int c = 0; c < num_cameras; ++c) {
    if (c == ref || !KnownPlane(floors[c]) || !KnownPlane(floors[ref])) continue;
    const std::vector<int> frames =
        SpreadCommonFrames(reader, c, ref, tracks[c], tracks[ref], options.free_space_frames);
    if (static_cast<int>(frames.size()) < options.min_free_space_frames) continue;
    std::unique_ptr<FreeSpaceCheck> check;
    MOCAP_RETURN_IF_ERROR(BuildFreeSpaceCheck(reader, c, ref, tracks[c], tracks[ref], floors[c],
                                              floors[ref], frames, options.free_space, &check));
    (*scores)[c] = check->Score(rig.cameras[ref].camera.camera_from_world() *
                                rig.cameras[c].camera.world_from_camera);
  }
  return Status::Ok();
}

bool RefinedRigIsRefused(const std::vector<double>& cost_before,
                         const std::vector<double>& cost_after, bool converged,
                         const RigCalibrationOptions& options) {
  CHECK_EQ(cost_before.size(), cost_after.size());
  for (size_t c = 0; c < cost_before.size(); ++c) {
    const double excess = cost_after[c] - cost_before[c];
    if (excess > options.max_refinement_excess_cost || (!converged && excess > 0.0)) return true;
  }
  return false;
}

}  // namespace mocap
