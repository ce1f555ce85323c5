#pragma once

// Per-camera skeletons for the skeleton stage of calibration without an outside body tracker
// (docs/calibration.md): each camera alone, uncalibrated, is tracked by the library's own tracker
// (one camera, automatic initialisation by the body-part forest) in a world of its own, fixed by
// the floor fitted to the camera's learned background (up and height are all the tracker needs
// of a world; the heading is the camera's). The joints go back into the camera's frame.

#include <functional>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/preprocess/floor_plane.h"
#include "mocap/tracking/tracker.h"

namespace mocap {

class FrameSource;

struct CameraJointsOptions {
  FloorFitOptions floor;
  // When the learned background holds too little floor for `floor` (floor.min_inlier_fraction of
  // all its pixels: a low camera sees the floor only far away, at grazing angles), the floor is
  // fitted again to its up-facing pixels alone (KeepUpFacing), needing floor.min_inlier_fraction
  // of those and at least this many points; failing that, from the wall (FloorFromWall).
  // Reported in the summary (docs/calibration.md).
  int min_floor_points = 150;
  TrackerOptions tracker;
  // Called after every frame: frames read so far and the source's total (-1: unknown).
  std::function<void(int done, int total)> progress;
};

struct CameraJointsSummary {
  int frames_tracked = 0;
  int frames_failed = 0;  // flagged by the failure detector: left out of the track
  int reinitialised = 0;
  Plane floor_in_camera = Plane::Zero();
  // Non-empty when the floor needed a fallback (up-facing pixels alone, or the wall): why, and
  // what was done.
  std::string floor_fallback;
};

// Tracks `camera` (rig index of source->rig(), which need not be calibrated) alone over the
// source's frames (TrackSequence; the source is rewound first) and returns its 15 evaluation
// joints per frame that did not fail, in the camera's own frame (metres). `detector` initialises
// and re-initialises the tracker; `body` is the body tracked (the subject's if known, else the
// template). Errors: unreadable frames, a source that cannot be read ahead or rewound, no floor
// in the learned background, no frame tracked.
Status TrackCameraJoints(FrameSource* source, int camera, const BodyModel& body,
                         PoseDetector* detector, const CameraJointsOptions& options,
                         JointTrack* joints, CameraJointsSummary* summary = nullptr);

// For a camera that sees no floor: up from the dominant plane facing it (a wall behind the person;
// normal within floor_options.max_tilt_deg of -z, at least min_points) and the camera's x axis,
// assumed level (no roll): up = wall normal x x, pointing to -y; the floor (normal up) through the
// 1st percentile of the background points along up, the wall's foot. Errors: no wall, a foot
// above the camera.
Status FloorFromWall(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                     const FloorFitOptions& floor_options, int min_points, Plane* floor);

// A world for an uncalibrated camera from its floor (camera frame, normal up): +Y along the
// normal, the floor at y = 0, the camera above the origin looking along +Z (its optical axis
// projected on the floor).
Eigen::Isometry3d WorldFromFloor(const Plane& floor_in_camera);

struct RigRefinementOptions {
  // The first frames after an initialisation are left out of the average (the fit settles).
  int settle_frames = 10;
  // At most this many passes over the frames, each tracking with the rig the previous one
  // refined; they stop early once a pass moved every camera by less than converged_deg and
  // converged_m (converged). 0 skips the refinement.
  int passes = 6;
  double converged_deg = 0.05;
  double converged_m = 0.002;
  // Weight of the tracker's camera_prior term while refining. At the tracking default (1) the
  // prior held the per-frame corrections near zero: of a 0.5-degree yaw of cam1 about the person
  // (180-degree rig) a pass recovered only 0.05 degrees. At 0.01 the first pass recovers it
  // (docs/calibration.md).
  double camera_prior_weight = 0.01;
  TrackerOptions tracker;
  // Called after every frame: the pass (0-based), frames read so far in it and the source's total
  // (-1: unknown).
  std::function<void(int pass, int done, int total)> progress;
};

struct RigRefinementPass {
  int frames_used = 0;
  // Per camera the averaged correction that was folded into the rig (angle in degrees and
  // translation in metres of C_c; zero for the reference).
  std::vector<double> correction_deg;
  std::vector<double> correction_m;
};

struct RigRefinementSummary {
  std::vector<RigRefinementPass> passes;
  // The last pass moved every camera by less than converged_deg and converged_m.
  bool converged = false;
};

// Tracks the source with every camera of *rig together (TrackSequence with *rig in place of the
// source's own; the tracker refines each camera's pose beyond the first, as a 6-DoF correction,
// every frame) and folds the corrections' average into rig: world_from_camera_c <- C_c^-1
// world_from_camera_c; pass after pass (rewinding the source before each) until converged or
// options.passes were run (summary->converged says which). Camera 0 of the
// rig anchors the world. Errors: unreadable frames, a source that cannot be rewound, a pass
// without a frame tracked without failure.
Status RefineRigByTracking(FrameSource* source, const BodyModel& body, PoseDetector* detector,
                           const RigRefinementOptions& options, CameraRig* rig,
                           RigRefinementSummary* summary = nullptr);

}  // namespace mocap
