#pragma once

// The whole checkerboard-free calibration of a rig from a sequence (DESIGN.md §1.1,
// docs/calibration.md): per camera, the skeleton stage (robust absolute orientation of its joints
// onto the reference camera's), checked against the depth by free space (and replaced by the
// free-space floor search where it contradicts it), then point-to-plane ICP of its depth clouds
// onto the reference's over several frames, then the world frame from the reference camera's
// floor and the person's hips at the first used frame.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/calibration/free_space.h"
#include "mocap/calibration/icp.h"
#include "mocap/calibration/world_frame.h"
#include "mocap/core/status.h"
#include "mocap/geometry/absolute_orientation.h"
#include "mocap/geometry/depth_cloud.h"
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
  // The free-space check of each camera's pose (docs/calibration.md, section 8) over this many
  // frames both cameras have joints in, spread over the range; 0 skips it. It needs both
  // cameras' floors (CalibrateRig's camera_floors, else fitted to their up-facing pixels) and at
  // least min_free_space_frames such frames (two frames of a person say too little about a turn
  // about them). The floor search (SearchRigOnFloor) then finds the pose that violates free
  // space least; it replaces the skeleton stage's when that one failed or its FreeSpaceCost
  // exceeds the search's by more than max_skeleton_excess_cost. A replaced pose is refined by
  // free space in all six degrees of freedom (RefineByFreeSpace about the person's mean pelvis),
  // and the ICP result from it is kept only when it does not raise the cost by more than
  // max_icp_excess_cost (gross slides: the cost's minima lie up to a degree or so from the true
  // pose on Kinect v1 depth, so it does not judge finer than that).
  int free_space_frames = 8;
  int min_free_space_frames = 4;
  FreeSpaceOptions free_space;
  FloorSearchOptions floor_search;
  FreeSpaceRefineOptions free_space_refine;
  double max_skeleton_excess_cost = 0.15;
  double max_icp_excess_cost = 0.1;
  // For the refinement by tracking (after CalibrateRig, in mocap-calibrate): with the template
  // body on a subject of another build its per-frame camera corrections can be biased, and passes
  // that do not converge walk the rig away (a 0.14-degree rig walked to 3.3 degrees). A refined rig
  // that raises a camera's FreeSpaceCost by more than this is not used; nor is one whose passes
  // did not converge and that raised any camera's cost at all (RefinedRigIsRefused).
  double max_refinement_excess_cost = 0.1;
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
  bool skeleton_ok = false;  // false when the skeleton stage failed (the search stood in)
  Eigen::Isometry3d reference_from_camera_skeleton = Eigen::Isometry3d::Identity();
  // The free-space check: frames used (0 = not run), the skeleton stage's pose and the floor
  // search's (searched = false when no floors were known or the search failed), and whether the
  // search's pose replaced the skeleton's as the start of the ICP stage.
  int free_space_frames = 0;
  FreeSpaceScore skeleton_free_space;
  bool searched = false;
  FreeSpaceScore search_free_space;
  Eigen::Isometry3d reference_from_camera_search = Eigen::Isometry3d::Identity();
  bool search_used = false;
  // How far RefineByFreeSpace moved the chosen pose (degrees, metres; 0 when not run).
  double free_space_refine_deg = 0.0;
  double free_space_refine_m = 0.0;
  FreeSpaceScore result_free_space;  // of reference_from_camera (after the ICP stage)
  // The pose the ICP stage started from (the skeleton's or the search's, refined by free space).
  Eigen::Isometry3d reference_from_camera_start = Eigen::Isometry3d::Identity();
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
  // The frame whose hips gave the heading and origin: world_frame_index unless the person stood
  // side-on there (then the first later frame that gives one, reported as a weak stage).
  int heading_frame_index = -1;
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
// camera_floors (optional: empty, or one per camera with Plane::Zero() for unknown) are each
// camera's floor in its own frame, normal up (CameraJointsSummary::floor_in_camera); with the
// reference's and a camera's floor the free-space floor search can stand in for that camera's
// skeleton stage.
Status CalibrateRig(const SequenceReader& reader, const std::vector<JointTrack>& joints,
                    const RigCalibrationOptions& options, CameraRig* rig,
                    RigCalibrationReport* report, const std::vector<Plane>& camera_floors = {});

// The free-space score of every camera of `rig` against options.reference (their relative poses
// in `rig`), with the floors, frames and person centres CalibrateRig's check uses; (*scores)[c]
// is empty (tested = 0) for the reference and where the check cannot run. For comparing rigs of
// one sequence, e.g. before and after the refinement by tracking (mocap-calibrate keeps the one
// before when the refinement raised a camera's FreeSpaceCost by more than
// max_refinement_excess_cost). Errors: joints, rig and sequence with different cameras, unreadable
// frames.
Status ScoreRigByFreeSpace(const SequenceReader& reader, const std::vector<JointTrack>& joints,
                           const CameraRig& rig, const RigCalibrationOptions& options,
                           std::vector<FreeSpaceScore>* scores,
                           const std::vector<Plane>& camera_floors = {});

// Whether mocap-calibrate keeps the rig before the refinement by tracking, from the refined rig's
// and the earlier rig's FreeSpaceCost per camera (cameras the check did not test left out by the
// caller): when the refinement raised a camera's cost by more than max_refinement_excess_cost, or
// when its passes did not converge (the last still moved the rig) and it raised any camera's cost
// at all. Passes that walk the rig may end anywhere; they are trusted only where the depth agrees
// better (docs/calibration.md, "The refined rig, checked").
bool RefinedRigIsRefused(const std::vector<double>& cost_before,
                         const std::vector<double>& cost_after, bool converged,
                         const RigCalibrationOptions& options);

}  // namespace mocap
