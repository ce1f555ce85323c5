#include "mocap/calibration/camera_joints.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "mocap/calibration/world_frame.h"
#include "mocap/tracking/sequence_tracker.h"

namespace mocap {

Eigen::Isometry3d WorldFromFloor(const Plane& floor_in_camera) {
  const Eigen::Vector3d up = floor_in_camera.head<3>().normalized();
  Eigen::Vector3d ahead = Eigen::Vector3d::UnitZ() - up * up.z();
  if (ahead.norm() < 1e-6) ahead = Eigen::Vector3d::UnitY() - up * up.y();  // looking down
  ahead.normalize();
  const Eigen::Vector3d side = up.cross(ahead);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().row(0) = side.transpose();
  world_from_camera.linear().row(1) = up.transpose();
  world_from_camera.linear().row(2) = ahead.transpose();
  world_from_camera.translation() =
      Eigen::Vector3d(0.0, floor_in_camera(3) / floor_in_camera.head<3>().norm(), 0.0);
  return world_from_camera;
}

Status FloorFromWall(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                     const FloorFitOptions& floor_options, int min_points, Plane* floor) {
  // The wall: the dominant plane facing the camera (normal within max_tilt_deg of -z).
  FloorFitOptions wall_options = floor_options;
  wall_options.up_in_camera = Eigen::Vector3d(0.0, 0.0, -1.0);
  std::vector<Eigen::Vector3d> facing;
  AppendUpFacingPoints(depth_m, intrinsics, wall_options, Eigen::Isometry3d::Identity(), &facing);
  Plane wall;
  MOCAP_RETURN_IF_ERROR(FitFloorToPoints(facing, wall_options, min_points, &wall)
                            .WithContext("no wall facing the camera either"));
  Eigen::Vector3d up = wall.head<3>().cross(Eigen::Vector3d::UnitX());
  if (up.y() > 0) up = -up;  // up is -y for an upright camera (OpenCV axes)
  if (!(up.norm() > 0.5)) return Status::Error("the wall facing the camera gives no up");
  up.normalize();
  std::vector<double> heights;
  for (int y = 0; y < depth_m.height(); y += floor_options.stride) {
    for (int x = 0; x < depth_m.width(); x += floor_options.stride) {
      const float z = depth_m(x, y);
      if (z > 0.0f && std::isfinite(z)) {
        heights.push_back(up.dot(intrinsics.Unproject(Eigen::Vector2d(x, y), z)));
      }
    }
  }
  if (heights.size() < static_cast<size_t>(min_points)) {
    return Status::Error("too few background points for the wall's foot");
  }
  // The 1st percentile, not the minimum: a few noisy points lie below the floor.
  const size_t low = heights.size() / 100;
  std::nth_element(heights.begin(), heights.begin() + low, heights.end());
  if (!(heights[low] < 0.0)) return Status::Error("the wall's foot is above the camera");
  *floor << up, -heights[low];
  return Status::Ok();
}

Status TrackCameraJoints(FrameSource* source, int camera, const BodyModel& body,
                         PoseDetector* detector, const CameraJointsOptions& options,
                         JointTrack* joints, CameraJointsSummary* summary) {
  CHECK(source != nullptr && detector != nullptr && joints != nullptr);
  CHECK(camera >= 0 && camera < static_cast<int>(source->rig().cameras.size()));
  CameraJointsSummary local;
  CameraJointsSummary& report = summary != nullptr ? *summary : local;
  report = CameraJointsSummary();
  const RigCamera& rig_camera = source->rig().cameras[camera];
  const std::string name = "camera " + rig_camera.camera.name;

  SequenceTrackerOptions tracking;
  tracking.tracker = options.tracker;
  tracking.cameras = {camera};
  MOCAP_RETURN_IF_ERROR(
      LearnBackgrounds(source, {camera}, options.tracker.background, &tracking.backgrounds)
          .WithContext(name));
  Plane floor;
  Status fitted =
      FitFloorPlane(tracking.backgrounds[0], rig_camera.camera.intrinsics, options.floor, &floor);
  if (!fitted.ok()) {
    // A low camera sees the floor only far away and at grazing angles: too little of its view
    // for the share asked of all pixels, but most of its up-facing ones.
    std::vector<Eigen::Vector3d> points;
    AppendUpFacingPoints(tracking.backgrounds[0], rig_camera.camera.intrinsics, options.floor,
                         Eigen::Isometry3d::Identity(), &points);
    const Status up_facing =
        FitFloorToPoints(points, options.floor, options.min_floor_points, &floor);
    if (up_facing.ok()) {
      report.floor_fallback = fitted.message() + "; fitted to the up-facing pixels alone";
    } else {
      // No floor in view at all (a low camera near the person looks up past it): the wall
      // behind the person and a level camera (no roll) give up = wall normal x camera x axis;
      // the floor lies at the lowest background points along it (the wall's foot). Good enough
      // for a world the camera is tracked in alone; the rig's world is fixed later.
      Status walled = FloorFromWall(tracking.backgrounds[0], rig_camera.camera.intrinsics,
                                    options.floor, options.min_floor_points, &floor);
      if (!walled.ok()) {
        return walled.WithContext(name + ": floor of the learned background (" + fitted.message() +
                                  "; among the up-facing pixels: " + up_facing.message() + ")");
      }
      report.floor_fallback = fitted.message() + "; " + up_facing.message() +
                              " among the up-facing pixels; up from the wall facing the camera "
                              "and the camera's level x axis, the floor at the wall's foot";
    }
  }
  report.floor_in_camera = floor;
  // The camera in a world of its own: up and height from its floor, the heading its own.
  tracking.rig = source->rig();
  Camera& own = tracking.rig->cameras[camera].camera;
  own.world_from_camera = WorldFromFloor(floor);
  const Eigen::Isometry3d camera_from_world = own.world_from_camera.inverse();

  JointTrack track;
  track.joint_names = EvaluationJointNames();
  auto keep_joints = [&](const SequenceFrameReport& frame) {
    if (options.progress) options.progress(frame.frames_done, frame.frames_total);
    if (frame.result == nullptr) return Status::Ok();
    ++report.frames_tracked;
    report.reinitialised += frame.result->detected;
    if (frame.result->failure.failed) {
      ++report.frames_failed;
      return Status::Ok();
    }
    std::vector<Eigen::Vector3d> positions;
    for (const Eigen::Vector3d& joint : frame.result->joints) {
      positions.push_back(camera_from_world * joint);
    }
    track.AddFrame(frame.frame->index, 1e-6 * static_cast<double>(frame.frame->timestamp_us),
                   std::move(positions));
    return Status::Ok();
  };
  MOCAP_RETURN_IF_ERROR(source->Rewind().WithContext(name));
  SequenceTrackingResult result;
  const Status tracked = TrackSequence(source, body, tracking, keep_joints, &result, detector);
  if (!tracked.ok() && tracked.code() != StatusCode::kNotFound) return tracked.WithContext(name);
  if (track.num_frames() == 0) {
    return Status::NotFound(name + ": the person was tracked in none of " +
                            std::to_string(report.frames_tracked) + " frames");
  }
  *joints = std::move(track);
  return Status::Ok();
}

namespace {

// One pass of RefineRigByTracking: tracks the frames with *rig and folds the averaged corrections
// into it.
Status RefineRigOnce(FrameSource* source, const BodyModel& body, PoseDetector* detector,
                     const RigRefinementOptions& options, SequenceTrackerOptions tracking,
                     int pass_index, CameraRig* rig, RigRefinementPass* pass) {
  const int num_cameras = static_cast<int>(rig->cameras.size());
  *pass = RigRefinementPass();
  pass->correction_deg.assign(num_cameras, 0.0);
  pass->correction_m.assign(num_cameras, 0.0);
  tracking.rig = *rig;

  // Sums of the corrections' rotation vectors and translations per camera.
  std::vector<Eigen::Vector3d> rotation_sum(num_cameras, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> translation_sum(num_cameras, Eigen::Vector3d::Zero());
  int since_detection = 0;
  auto sum_corrections = [&](const SequenceFrameReport& frame) {
    if (options.progress) options.progress(pass_index, frame.frames_done, frame.frames_total);
    const TrackerFrameResult* result = frame.result;
    if (result == nullptr) return Status::Ok();
    since_detection = result->detected ? 0 : since_detection + 1;
    if (result->failure.failed || since_detection < options.settle_frames) return Status::Ok();
    for (int c = 1; c < num_cameras; ++c) {
      const Eigen::AngleAxisd angle_axis(result->camera_corrections[c].linear());
      rotation_sum[c] += angle_axis.angle() * angle_axis.axis();
      translation_sum[c] += result->camera_corrections[c].translation();
    }
    ++pass->frames_used;
    return Status::Ok();
  };
  MOCAP_RETURN_IF_ERROR(source->Rewind());
  SequenceTrackingResult result;
  const Status tracked = TrackSequence(source, body, tracking, sum_corrections, &result, detector);
  if (!tracked.ok() && tracked.code() != StatusCode::kNotFound) return tracked;
  if (pass->frames_used == 0) {
    return Status::NotFound("rig refinement: no frame was tracked without failure");
  }
  for (int c = 1; c < num_cameras; ++c) {
    // The corrections are small rotations: their rotation vectors average well.
    const Eigen::Vector3d rotation = rotation_sum[c] / pass->frames_used;
    Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
    if (rotation.norm() > 0) {
      correction.linear() = Eigen::AngleAxisd(rotation.norm(), rotation.normalized()).matrix();
    }
    correction.translation() = translation_sum[c] / pass->frames_used;
    pass->correction_deg[c] = rotation.norm() * 180.0 / M_PI;
    pass->correction_m[c] = correction.translation().norm();
    rig->cameras[c].camera.world_from_camera =
        correction.inverse() * rig->cameras[c].camera.world_from_camera;
  }
  return Status::Ok();
}

}  // namespace

Status RefineRigByTracking(FrameSource* source, const BodyModel& body, PoseDetector* detector,
                           const RigRefinementOptions& options, CameraRig* rig,
                           RigRefinementSummary* summary) {
  CHECK(source != nullptr && detector != nullptr && rig != nullptr);
  CHECK_GE(options.passes, 0);
  CHECK_GE(options.camera_prior_weight, 0.0);
  CHECK_GT(options.converged_deg, 0.0);
  CHECK_GT(options.converged_m, 0.0);
  const int num_cameras = static_cast<int>(rig->cameras.size());
  CHECK_EQ(num_cameras, static_cast<int>(source->rig().cameras.size()));
  RigRefinementSummary local;
  RigRefinementSummary& report = summary != nullptr ? *summary : local;
  report = RigRefinementSummary();
  if (num_cameras < 2 || options.passes == 0) return Status::Ok();

  SequenceTrackerOptions tracking;
  tracking.tracker = options.tracker;
  for (TermConfig& term : tracking.tracker.terms) {
    if (term.name == "camera_prior") term.weight = options.camera_prior_weight;
  }
  for (int c = 0; c < num_cameras; ++c) tracking.cameras.push_back(c);
  MOCAP_RETURN_IF_ERROR(LearnBackgrounds(source, tracking.cameras, options.tracker.background,
                                         &tracking.backgrounds));
  for (int pass = 0; pass < options.passes && !report.converged; ++pass) {
    report.passes.emplace_back();
    const RigRefinementPass& done = report.passes.back();
    MOCAP_RETURN_IF_ERROR(
        RefineRigOnce(source, body, detector, options, tracking, pass, rig, &report.passes.back()));
    report.converged = true;
    for (int c = 0; c < num_cameras; ++c) {
      if (done.correction_deg[c] >= options.converged_deg ||
          done.correction_m[c] >= options.converged_m) {
        report.converged = false;
      }
    }
  }
  return Status::Ok();
}

}  // namespace mocap
