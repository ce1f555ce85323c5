#pragma once

// The whole checkerboard-free calibration of a rig from a sequence (DESIGN.md §1.1,
// docs/calibration.md): per camera, the skeleton stage (robust absolute orientation of its joints
// onto the reference camera's), then point-to-plane ICP of its depth clouds onto the reference's
// over several frames, then the world frame from the reference camera's floor and the person's
// hips at the first used frame.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/geometry/absolute_orientation.h"
#include "mocap/geometry/depth_cloud.h"
#include "mocap/calibration/icp.h"
#include "mocap/calibration/world_frame.h"
#include "mocap/core/status.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/preprocess/floor_plane.h"

namespace mocap {

class SequenceReader;

struct RigCalibrationOptions {
  int reference = 0;  // rig index of the camera that anchors the others
  // Frames used (frame indices, begin <= index < end; end < 0 = to the end).
  int begin_frame = 0;
  int end_frame = -1;
  JointOrientationOptions joints;
  // ICP over this many frames spread evenly over the frames both cameras have; 0 skips the ICP
  // stage (cameras that share little static scene: docs/calibration.md).
  int icp_frames = 6;
  DepthCloudOptions source_cloud;  // the camera being calibrated (stride 3 by default)
  DepthCloudOptions target_cloud;  // the reference (stride 2)
  IcpOptions icp;
  // The ICP refinement is kept only when it converged and moved the skeleton estimate by at most
  // this much (about twice the skeleton stage's error on biased joints): on rigs of 120 degrees
  // and more, whole-view ICP was seen to slide far from an exact start without converging
  // (docs/calibration.md), and then the skeleton estimate is the better answer.
  double max_icp_change_deg = 5.0;
  double max_icp_change_m = 0.15;
  // Fitted to the reference's up-facing pixels only; inliers within 1.5 cm, 1000 hypotheses.
  FloorFitOptions floor;
  // Fallbacks when the reference's first frame shows too little floor (a low camera sees it only
  // far away, at grazing angles; docs/calibration.md, "Fallbacks"), each reported as a weak
  // stage: (1) all pixels of every camera over floor_frames frames spread over the range, moved
  // into the reference frame by the stages before, fitted together, needing
  // all_points_floor_fraction of those points and at least min_floor_points (the first frame's
  // fit needs as many); (2) with
  // floor_from_feet, the floor from the person's trunk and ankles in the reference's joints
  // (FloorFromFeet; no gravity from the depth at all).
  int floor_frames = 6;
  int min_floor_points = 100;
  double all_points_floor_fraction = 0.01;
  // Every floor fit's inliers must spread this far (standard deviation) both ways along it.
  double min_floor_spread_m = 0.2;
  bool floor_from_feet = true;
  FeetFloorOptions feet;
  // For (2): the cameras are mounted level (no roll), so their x axes are horizontal
  // (FeetFloorOptions::level_axes); false trusts the person alone.
  bool level_cameras = true;
  // Fallback (1) is refused when its floor's normal is further than this from the up of (2).
  double max_floor_feet_disagreement_deg = 12.0;
  WorldFrameOptions world;

  RigCalibrationOptions();
  Status Validate() const;
};

struct CameraCalibrationReport {
  std::string camera;
  bool reference = false;
  int skeleton_frames = 0;  // frames with joints in this camera and the reference
  RansacOrientationSummary skeleton;
  Eigen::Isometry3d reference_from_camera_skeleton = Eigen::Isometry3d::Identity();
  int icp_frames = 0;
  IcpSummary icp;
  // False when the ICP result was not used: it did not converge, or it moved the skeleton
  // estimate by more than max_icp_change_deg / max_icp_change_m.
  bool icp_accepted = false;
  Eigen::Isometry3d reference_from_camera = Eigen::Isometry3d::Identity();  // the result
};

enum class WorldFloorSource {
  kReferenceFrame,  // the reference's up-facing pixels of the first frame (the normal case)
  kAllCameras,      // fallback 1: every camera's pixels over several frames
  kFeet,            // fallback 2: the person's trunk and ankles (no gravity from the depth)
};

struct RigCalibrationReport {
  std::vector<CameraCalibrationReport> cameras;  // rig order
  int world_frame_index = -1;                    // the frame whose floor and hips fixed the world
  WorldFloorSource floor_source = WorldFloorSource::kReferenceFrame;
  int floor_inliers = 0;  // points on the floor found (not for kFeet)
  int floor_points = 0;   // points it was fitted to (up-facing ones for kReferenceFrame)
  // One line per stage that fell back or whose result was not used ("world frame: ...",
  // "cam1: ICP stage: ..."); empty when every stage did its normal work.
  std::vector<std::string> weak_stages;
  // Several lines: per camera the frames used and residuals of each stage.
  std::string Text() const;
};

// Calibrates every camera of reader.rig(): joints[c] are camera c's joints per frame in its own
// camera frame (JointTrack positions in metres; frames by number), e.g. from a body tracker or
// mocap-track on that camera alone; they must include left_hip and right_hip in the reference.
// *rig becomes reader.rig() with every world_from_camera set (has_extrinsics = true). Errors name
// the camera and the stage: too few frames both cameras saw, a person who does not move,
// no consensus, ICP without enough overlap, no floor in the reference view.
Status CalibrateRig(const SequenceReader& reader, const std::vector<JointTrack>& joints,
                    const RigCalibrationOptions& options, CameraRig* rig,
                    RigCalibrationReport* report);

}  // namespace mocap
