#pragma once

// Free-space consistency of a camera pair (docs/calibration.md, section 8): a depth
// camera that measures depth d along a pixel's ray has seen that the space in front of d is
// empty. Under the right relative pose, no point another camera measured can lie there (up to
// depth noise): it is on the surface this camera sees, behind it (occluded), or outside its view.
// Under a wrong pose, the other camera's person and walls land in this camera's free space. The
// check needs nothing of the person's shape or skeleton, so it holds for any subject, and it
// scores a rig by the share of points that violate free space, both ways (FreeSpaceCost).
//
// SearchRigOnFloor uses it where the skeleton stage is not trusted: with each camera's floor known
// (up and height), a relative pose has three degrees of freedom left (a turn about the vertical
// and a shift along the floor), few enough to search exhaustively.

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/preprocess/floor_plane.h"

namespace mocap {

struct FreeSpaceOptions {
  // Every stride-th pixel in x and y of each view becomes a sample point.
  int stride = 8;
  // Depths outside this range are not sampled (and not trusted as free space).
  double min_depth_m = 0.4;
  double max_depth_m = 6.0;
  // Samples in an upright cylinder about a frame's person centre (AddFrame) are the person's:
  // within person_radius_m of its axis (along the floor's normal), person_min_height_m to
  // person_max_height_m above the floor (0.15 m: the floor's noisy depth around the feet, up to
  // 5 cm off at 2.5 m, is not the person). Both cameras saw the person, so a person sample that
  // lands behind the other camera or outside its image counts as a violation too: otherwise a
  // pose that turns the other camera's points out of view would have nothing left to violate.
  // Where the other camera measured nothing (a projector shadow, out of range) no sample counts.
  double person_radius_m = 0.8;
  double person_min_height_m = 0.15;
  double person_max_height_m = 2.3;
  // A point is compared with the nearest measured depth within this many pixels (a min filter):
  // at a silhouette's rim a point seen by the other camera lands a pixel or two beside the
  // person as often as on it (noise-free, 6 % of the person's samples at the true pose did so).
  int edge_margin_px = 2;
  // A point violates free space when it lies in front of the measured depth d by more than
  // tolerance_m + tolerance_per_m2 * d^2 (the Kinect v1's depth error grows with d^2: ~1.5 cm at
  // 3 m; the constant also absorbs a pixel's footprint at depth edges).
  double tolerance_m = 0.04;
  double tolerance_per_m2 = 0.005;

  Status Validate() const;
};

struct FreeSpaceScore {
  // Sample points that fell where the other camera measured depth, and the person's samples it
  // cannot have seen (counted as violations).
  int64_t tested = 0;
  int64_t violations = 0;  // of those, in front of the measured surface (in its free space)
  int64_t agreeing = 0;    // of those, on the measured surface (within the tolerance)
  // Over the agreeing samples, the sum of 1 - (d / band)^2 with d the difference to the pixel's
  // own depth: how closely they agree (a truncated quadratic, as in projective ICP).
  double agreement = 0.0;
  // The same for the person's samples alone (included above).
  int64_t person_tested = 0;
  int64_t person_violations = 0;
  double violation_fraction() const {
    return tested > 0 ? static_cast<double>(violations) / tested : 1.0;
  }
  double person_violation_fraction() const {
    return person_tested > 0 ? static_cast<double>(person_violations) / person_tested : 1.0;
  }
};

// The depth of several synchronised frames of a reference camera and another camera.
class FreeSpaceCheck {
 public:
  // The floors are planes in each camera's frame, normal up (they say where the person's cylinder
  // stands; SearchRigOnFloor keeps them together).
  FreeSpaceCheck(const CameraIntrinsics& reference, const CameraIntrinsics& camera,
                 const Plane& reference_floor, const Plane& camera_floor,
                 const FreeSpaceOptions& options);

  // One synchronised frame (depth in metres, 0 = none) and the person's centre in each camera's
  // frame (e.g. the pelvis as each camera tracked it alone). Errors: sizes that do not match the
  // intrinsics, a centre that is not finite.
  Status AddFrame(const FloatImage& reference_depth_m, const FloatImage& camera_depth_m,
                  const Eigen::Vector3d& reference_person, const Eigen::Vector3d& camera_person);
  int num_frames() const { return static_cast<int>(frames_.size()); }
  const Plane& reference_floor() const { return reference_floor_; }
  const Plane& camera_floor() const { return camera_floor_; }

  // The camera's samples in the reference's view and the reference's samples in the camera's,
  // summed over the frames; every sample_step-th sample only for a quick look.
  FreeSpaceScore Score(const Eigen::Isometry3d& reference_from_camera, int sample_step = 1) const;

 private:
  struct View {
    FloatImage depth;
    // The nearest valid depth within edge_margin_px of each pixel (0 = none).
    FloatImage nearest;
    // Stride-sampled points in that camera's frame, the person's (within person_radius_m of its
    // centre) first.
    Eigen::Matrix3Xf samples;
    Eigen::Index person_samples = 0;
  };
  void Sample(const FloatImage& depth, const CameraIntrinsics& intrinsics, const Plane& floor,
              const Eigen::Vector3d& person, View* view) const;
  // Adds to *score the samples `from` seen by a camera with `intrinsics` and depth `to`.
  void ScoreInto(const View& from, const Eigen::Isometry3d& to_from_from,
                 const CameraIntrinsics& intrinsics, const View& to, int sample_step,
                 FreeSpaceScore* score) const;

  CameraIntrinsics reference_;
  CameraIntrinsics camera_;
  Plane reference_floor_;
  Plane camera_floor_;
  FreeSpaceOptions options_;
  std::vector<std::pair<View, View>> frames_;  // (reference, camera)
};

// The cost SearchRigOnFloor and RefineByFreeSpace minimise (lower is better; on the Kinect v1
// simulator about -0.4 for the right pose, -0.3 for one turned 2 degrees about the person, -0.1
// for 5 degrees, 0.05-0.7 for 10-180 degrees; calibration/free_space_test prints them): the violation fraction
// of all samples plus that of the person's, minus half the mean agreement of the agreeing samples
// (how closely they agree, not how many: rewarding overlap pulled the pose towards wherever more
// of one view lands on the other's surfaces). 3 when fewer than min_tested samples were tested.
double FreeSpaceCost(const FreeSpaceScore& score, int64_t min_tested = 1);

struct FloorSearchOptions {
  // Turns about the vertical tried, every yaw_step_deg over the full circle, each with shifts
  // along the floor within +-shift_range_m of the anchors' alignment every coarse_shift_step_m,
  // scored on every coarse_sample_step-th sample. Then, for the best keep_yaws turns, the shifts
  // every shift_step_m on all samples; then a local descent of all three to refine_step_deg /
  // refine_step_m. The cost is FreeSpaceCost: the person's violations count on their own because
  // a symmetric room lets the walls and floor agree under a wrong turn; the person does not.
  double yaw_step_deg = 2.0;
  double coarse_shift_step_m = 0.1;
  int coarse_sample_step = 4;
  int keep_yaws = 6;
  double shift_range_m = 0.4;
  double shift_step_m = 0.05;
  double refine_step_deg = 0.25;
  double refine_step_m = 0.005;
  // A pose must test at least this many samples to be scored (a pose that moves the other
  // camera's points out of view would have nothing to violate).
  int64_t min_tested = 500;

  Status Validate() const;
};

// The pose of a camera relative to the reference that keeps the check's two floors together and
// violates free space least: reference_from_camera = ref_world^-1 * [R_y(yaw), (x, 0, z)] *
// cam_world with each camera's world from its floor (WorldFromFloor). `anchors` are pairs of points
// in the reference's and the camera's frame that should roughly coincide (e.g. the person's pelvis
// as each camera tracked it alone; their offsets centre the shift search for each turn); at least
// one. Errors: no anchors, no frames, no pose tested min_tested samples.
Status SearchRigOnFloor(const FreeSpaceCheck& check,
                        const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& anchors,
                        const FloorSearchOptions& options, Eigen::Isometry3d* reference_from_camera,
                        FreeSpaceScore* score);

struct FreeSpaceRefineOptions {
  // Coordinate descent of FreeSpaceCost over the six degrees of freedom (turns about the
  // reference's axes through a pivot, shifts along them), from these steps halved down to the
  // final ones. It frees what the floor search held fixed: a floor fitted from a wall or a
  // grazing view is a degree or more off.
  double start_step_deg = 1.0;
  double start_step_m = 0.04;
  double final_step_deg = 0.06;
  double final_step_m = 0.0025;
  int max_rounds = 20;  // per step size
  int64_t min_tested = 500;

  Status Validate() const;
};

// Refines *reference_from_camera by the descent above, turning about `pivot` (reference frame;
// e.g. the person's centre, where a turn moves the person least). *score is the result's.
Status RefineByFreeSpace(const FreeSpaceCheck& check, const Eigen::Vector3d& pivot,
                         const FreeSpaceRefineOptions& options,
                         Eigen::Isometry3d* reference_from_camera, FreeSpaceScore* score);

}  // namespace mocap
