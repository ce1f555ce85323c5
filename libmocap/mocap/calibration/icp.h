#pragma once

// Point-to-plane ICP of one camera's depth clouds onto another's, to refine the rig found from the
// skeleton joints (absolute_orientation.h). Trimmed, because two cameras 90 degrees apart see only
// part of each other's surfaces.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/status.h"

namespace mocap {

// One synchronised frame: the source camera's points and the target camera's points with unit
// normals, each in its own frame. Correspondences are searched only within a frame, since the
// person moves between frames. Source normals are optional (empty = none); with them, pairs whose
// normals disagree are dropped: where only the source camera sees a surface (the side of the body
// facing it), its nearest target points lie on a neighbouring surface and would pull sideways.
// Normals of both clouds must be oriented alike, e.g. towards their cameras as the preprocessor's
// are (the rotated source normal is compared with the target normal, sign included).
struct IcpFrame {
  Eigen::Matrix3Xd source_points;
  Eigen::Matrix3Xd source_normals;
  Eigen::Matrix3Xd target_points;
  Eigen::Matrix3Xd target_normals;
};

struct IcpOptions {
  // Gauss-Newton iterations at most (each one re-finds the correspondences).
  int max_iterations = 40;
  // Correspondences farther apart than this are never used. It must cover the start error at the
  // farthest points: 3 degrees and 5 cm off (a joint-based rig) move a wall 4 m away by 0.2 m;
  // 5 cm there leaves only the near points and fails. The trimming rejects the rest.
  double max_distance_m = 0.15;
  // Trimmed ICP: of all source points, keep at most this share, the closest ones (among those
  // within max_distance_m). Keep it below the true overlap: 0.3 for the default rig (two Kinects
  // 90 degrees apart; at 0.5 the edge of the overlap biases the result, docs/calibration.md);
  // 1 = no trimming.
  double trim_fraction = 0.3;
  // Pairs whose normals (when the source has them) differ by more than this are dropped. 30
  // degrees: above the normal noise of a depth camera, small enough that matches slipping over
  // the edge of the overlap on a curved surface (the body) are mostly refused.
  double max_normal_angle_deg = 30.0;
  // Stop when an update rotates by less than this and moves by less than that.
  // (1e-5: 0.0006 degrees and 0.01 mm, far below the noise; nearest neighbours keep changing
  // below that.)
  double min_rotation_step_rad = 1e-5;
  double min_translation_step_m = 1e-5;
  // Fewer kept correspondences than this is an error (no overlap, or a bad start).
  int min_correspondences = 100;
  // The normal equations must constrain all 6 DoF: their smallest eigenvalue over the largest (in
  // metres and radians about the cloud centre) must exceed this, else a plane or a cylinder would
  // let the clouds slide and the result would be arbitrary.
  double min_conditioning = 1e-6;

  Status Validate() const;
};

struct IcpSummary {
  int iterations = 0;
  // The last step was below both step thresholds, or the iteration came back to the transform of
  // two iterations before within them (`cycled`: two correspondence sets alternating; the result
  // is the midpoint of the two).
  bool converged = false;
  bool cycled = false;
  // RMS point-to-plane residual of the kept correspondences at the start and at the end.
  double rmse_before_m = 0.0;
  double rmse_after_m = 0.0;
  // Kept correspondences at the end over all source points.
  double inlier_fraction = 0.0;
  int num_correspondences = 0;
  int num_source_points = 0;

  std::string BriefReport() const;
};

// Refines *target_from_source (in: the start, out: the result) so that the source points land on
// the target surfaces. Errors for invalid options, bad input (sizes, NaN, an empty target in a
// frame with source points), too few correspondences, or geometry that does not constrain the
// transform; *target_from_source is then left unchanged. `summary` may be null.
Status AlignPointToPlane(const std::vector<IcpFrame>& frames, const IcpOptions& options,
                         Eigen::Isometry3d* target_from_source, IcpSummary* summary = nullptr);

}  // namespace mocap
