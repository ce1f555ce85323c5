#include "mocap/calibration/camera_joints.h"

#include <cmath>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "mocap/io/sequence.h"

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

Status TrackCameraJoints(const SequenceReader& reader, int camera, const BodyModel& body,
                         PoseDetector* detector, const CameraJointsOptions& options,
                         JointTrack* joints, CameraJointsSummary* summary) {
  CHECK(detector != nullptr && joints != nullptr);
  CHECK(camera >= 0 && camera < reader.num_cameras());
  CameraJointsSummary local;
  CameraJointsSummary& report = summary != nullptr ? *summary : local;
  report = CameraJointsSummary();
  const RigCamera& rig_camera = reader.rig().cameras[camera];
  const std::string name = "camera " + rig_camera.camera.name;

  std::vector<FloatImage> backgrounds;
  MOCAP_RETURN_IF_ERROR(LearnBackgrounds(reader, {camera}, options.tracker.background, &backgrounds)
                            .WithContext(name));
  Plane floor;
  MOCAP_RETURN_IF_ERROR(
      FitFloorPlane(backgrounds[0], rig_camera.camera.intrinsics, options.floor, &floor)
          .WithContext(name + ": floor of the learned background"));
  report.floor_in_camera = floor;

  Camera own = rig_camera.camera;
  own.world_from_camera = WorldFromFloor(floor);
  const Eigen::Isometry3d camera_from_world = own.world_from_camera.inverse();
  Tracker tracker(body, {own}, options.tracker);
  MOCAP_RETURN_IF_ERROR(tracker.Init().WithContext(name));
  tracker.SetDetector(detector);
  MOCAP_RETURN_IF_ERROR(tracker.SetBackground(0, backgrounds[0]).WithContext(name));

  JointTrack track;
  track.joint_names = EvaluationJointNames();
  const std::vector<SequenceFrame>& frames = reader.frames(camera);
  DepthImage depth;
  TrackerFrameResult result;
  for (size_t position = 0; position < frames.size(); ++position) {
    const int index = frames[position].index;
    if (index < options.begin_frame || (options.end_frame >= 0 && index >= options.end_frame))
      continue;
    MOCAP_RETURN_IF_ERROR(reader.ReadDepthAt(camera, static_cast<int>(position), &depth));
    const double time = 1e-6 * static_cast<double>(frames[position].timestamp_us);
    MOCAP_RETURN_IF_ERROR(tracker.Track(time, {&depth}, &result).WithContext(name));
    ++report.frames_tracked;
    report.reinitialised += result.detected;
    if (result.failure.failed || result.joints.size() != track.joint_names.size()) {
      ++report.frames_failed;
      continue;
    }
    std::vector<Eigen::Vector3d> positions;
    for (const Eigen::Vector3d& joint : result.joints)
      positions.push_back(camera_from_world * joint);
    track.AddFrame(index, time, std::move(positions));
  }
  if (track.num_frames() == 0) {
    return Status::Error(name + ": the person was tracked in none of " +
                         std::to_string(report.frames_tracked) + " frames");
  }
  *joints = std::move(track);
  return Status::Ok();
}

namespace {

// One pass of RefineRigByTracking: tracks the frames with *rig and folds the averaged corrections
// into it.
Status RefineRigOnce(const SequenceReader& reader, const BodyModel& body, PoseDetector* detector,
                     const RigRefinementOptions& options, const TrackerOptions& tracker_options,
                     const std::vector<FloatImage>& backgrounds, CameraRig* rig,
                     RigRefinementPass* pass) {
  const int num_cameras = static_cast<int>(rig->cameras.size());
  *pass = RigRefinementPass();
  pass->correction_deg.assign(num_cameras, 0.0);
  pass->correction_m.assign(num_cameras, 0.0);
  std::vector<Camera> cameras;
  for (int c = 0; c < num_cameras; ++c) cameras.push_back(rig->cameras[c].camera);
  Tracker tracker(body, cameras, tracker_options);
  MOCAP_RETURN_IF_ERROR(tracker.Init());
  tracker.SetDetector(detector);
  for (int c = 0; c < num_cameras; ++c) {
    MOCAP_RETURN_IF_ERROR(tracker.SetBackground(c, backgrounds[c]));
  }

  // Sums of the corrections' rotation vectors and translations per camera.
  std::vector<Eigen::Vector3d> rotation_sum(num_cameras, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> translation_sum(num_cameras, Eigen::Vector3d::Zero());
  std::vector<DepthImage> depths(num_cameras);
  std::vector<const DepthImage*> pointers(num_cameras);
  TrackerFrameResult result;
  int since_detection = 0;
  for (const SequenceFrame& frame : reader.frames(0)) {
    if (frame.index < options.begin_frame ||
        (options.end_frame >= 0 && frame.index >= options.end_frame)) {
      continue;
    }
    bool complete = true;
    for (int c = 0; c < num_cameras && complete; ++c) {
      complete = reader.FindFrame(c, frame.index) >= 0;
      if (complete) MOCAP_RETURN_IF_ERROR(reader.ReadDepth(c, frame.index, &depths[c]));
      pointers[c] = &depths[c];
    }
    if (!complete) continue;
    MOCAP_RETURN_IF_ERROR(
        tracker.Track(1e-6 * static_cast<double>(frame.timestamp_us), pointers, &result));
    since_detection = result.detected ? 0 : since_detection + 1;
    if (result.failure.failed || since_detection < options.settle_frames) continue;
    for (int c = 1; c < num_cameras; ++c) {
      const Eigen::AngleAxisd angle_axis(result.camera_corrections[c].linear());
      rotation_sum[c] += angle_axis.angle() * angle_axis.axis();
      translation_sum[c] += result.camera_corrections[c].translation();
    }
    ++pass->frames_used;
  }
  if (pass->frames_used == 0) {
    return Status::Error("rig refinement: no frame was tracked without failure");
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

Status RefineRigByTracking(const SequenceReader& reader, const BodyModel& body,
                           PoseDetector* detector, const RigRefinementOptions& options,
                           CameraRig* rig, RigRefinementSummary* summary) {
  CHECK(detector != nullptr && rig != nullptr);
  CHECK_GE(options.passes, 0);
  CHECK_GE(options.camera_prior_weight, 0.0);
  const int num_cameras = static_cast<int>(rig->cameras.size());
  CHECK_EQ(num_cameras, reader.num_cameras());
  RigRefinementSummary local;
  RigRefinementSummary& report = summary != nullptr ? *summary : local;
  report = RigRefinementSummary();
  if (num_cameras < 2 || options.passes == 0) return Status::Ok();

  TrackerOptions tracker_options = options.tracker;
  for (TermConfig& term : tracker_options.terms) {
    if (term.name == "camera_prior") term.weight = options.camera_prior_weight;
  }
  std::vector<int> all;
  for (int c = 0; c < num_cameras; ++c) all.push_back(c);
  std::vector<FloatImage> backgrounds;
  MOCAP_RETURN_IF_ERROR(LearnBackgrounds(reader, all, options.tracker.background, &backgrounds));
  for (int pass = 0; pass < options.passes; ++pass) {
    report.passes.emplace_back();
    MOCAP_RETURN_IF_ERROR(RefineRigOnce(reader, body, detector, options, tracker_options,
                                        backgrounds, rig, &report.passes.back()));
  }
  return Status::Ok();
}

}  // namespace mocap
