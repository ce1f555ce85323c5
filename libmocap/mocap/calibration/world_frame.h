#pragma once

// The world frame of a rig calibrated without a checkerboard (DESIGN.md §3, §6): +Y up with the
// floor at y = 0 from the reference camera's floor plane, the heading from the person's first
// pose: the subject faces +Z with its left along +X, as in the skeleton's rest frame.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/motion_csv.h"
#include "mocap/preprocess/floor_plane.h"

namespace mocap {

enum class WorldOrigin {
  kBelowPerson,           // on the floor below the midpoint of the left and right joints
  kBelowReferenceCamera,  // on the floor below the reference camera's centre
};

struct WorldFrameOptions {
  WorldOrigin origin = WorldOrigin::kBelowPerson;
  // The left-to-right joint vector (hips or shoulders), projected on the floor, must be at least
  // this long: a person seen side-on or lying down gives no heading. Hips are ~20 cm apart.
  double min_side_length_m = 0.08;
  // ... and tilted from the floor by at most this, else the joints or the floor are wrong.
  double max_side_tilt_deg = 40.0;

  Status Validate() const;
};

// world_from_reference from the floor in the reference camera (normal up, as FitFloorPlane gives
// it) and the person's left and right joints (e.g. left_hip / right_hip at the first frame) in the
// same camera. Errors for a non-unit or non-finite plane, non-finite joints, or joints that give
// no heading (see the options).
Status WorldFromReference(const Plane& floor_in_reference, const Eigen::Vector3d& left_in_reference,
                          const Eigen::Vector3d& right_in_reference,
                          const WorldFrameOptions& options,
                          Eigen::Isometry3d* world_from_reference);

// As above, with the floor fitted to the reference camera's depth image (metres, 0 = none), then
// every camera placed through its reference_from_camera (the identity for the reference itself)
// from the absolute orientation / ICP: world_from_camera[i] = world_from_reference *
// reference_from_camera[i].
Status WorldFromCameras(const FloatImage& reference_depth_m,
                        const CameraIntrinsics& reference_intrinsics,
                        const FloorFitOptions& floor_options,
                        const Eigen::Vector3d& left_in_reference,
                        const Eigen::Vector3d& right_in_reference,
                        const std::vector<Eigen::Isometry3d>& reference_from_camera,
                        const WorldFrameOptions& options,
                        std::vector<Eigen::Isometry3d>* world_from_camera);

// Keeps only the pixels of a depth image (metres, 0 = none) whose surface normal (differences at
// +-radius pixels) is within floor.max_tilt_deg of floor.up_in_camera (either sign); the others
// become 0. The floor is a few per cent of a Kinect's view, too few for RANSAC over everything;
// among the up-facing pixels it is the majority.
void KeepUpFacing(const CameraIntrinsics& intrinsics, const FloorFitOptions& floor, int radius,
                  FloatImage* depth);

// The up-facing pixels of a depth image (KeepUpFacing, then every floor.stride-th pixel) as
// points in the frame `to_from_camera` maps the camera into, appended to *points.
void AppendUpFacingPoints(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                          const FloorFitOptions& floor, const Eigen::Isometry3d& to_from_camera,
                          std::vector<Eigen::Vector3d>* points);

// FitFloorToPoints (preprocess/floor_plane.h) fits the floor to points of several views.

struct FeetFloorOptions {
  // Height of the ankle joint above the sole when standing (the template body's is ~8 cm).
  double ankle_height_m = 0.08;
  // Frames with the trunk's joints and both ankles needed.
  int min_frames = 10;
  // Directions known to be horizontal, in the joints' frame (the x axes of cameras mounted level,
  // without roll: a tripod's usual error is a degree or two, far below the person's). Up is the
  // unit u minimising sum (a . u)^2 + person_weight |u - u_person|^2: the person's estimate only
  // fills in the directions the axes leave free (all of them without axes; one for two opposite
  // cameras; none for two cameras 90 degrees apart).
  std::vector<Eigen::Vector3d> level_axes;
  double person_weight = 0.05;

  Status Validate() const;
};

// A gravity-free floor from the person alone, for a rig whose cameras see too little floor: up is
// the mean direction from the ankles' midpoint to the trunk's centroid (neck, torso, hips,
// shoulders) over the frames: a balanced person keeps the centre of mass above the feet however
// the trunk leans, so this is good to a few degrees for standing, swinging or walking people,
// worse for a person who bends or jumps. The floor lies ankle_height_m below the median over the
// frames of the lower ankle along that up (blended with options.level_axes when given). `joints`
// in one camera's frame; the plane in the same frame, normal up. Errors: missing joints, too few
// frames, a camera below the floor so found.
Status FloorFromFeet(const JointTrack& joints, const FeetFloorOptions& options, Plane* plane);

}  // namespace mocap
