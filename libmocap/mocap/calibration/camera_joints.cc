#include "mocap/calibration/camera_joints.h"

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

}  // namespace mocap
