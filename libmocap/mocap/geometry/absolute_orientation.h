#pragma once

// Absolute orientation: the rigid transform (optionally with scale) that best maps one set of 3-D
// points onto another, in closed form (weighted Umeyama / Kabsch), and a RANSAC wrapper for
// correspondences with outliers, e.g. the same skeleton joints seen by two cameras over many
// frames.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/status.h"

namespace mocap {

struct AbsoluteOrientationOptions {
  // Also fit a uniform scale (target = s R source + t). Off: two depth cameras measure metres.
  bool estimate_scale = false;
  // The weighted point set must not be (nearly) collinear: the second principal standard
  // deviation of the source and of the target points must be at least this. 3 cm is far below a
  // person's shoulder width, far above joint noise.
  double min_spread_m = 0.03;

  Status Validate() const;
};

// Weighted least squares: minimises sum_i w_i |target_i - (s R source_i + t)|^2 with R a rotation
// (det +1, so coplanar points are fine). `weights` may be empty (all 1); weights must be finite
// and >= 0, points finite. Errors (never a wrong transform) for fewer than 3 points with positive
// weight, mismatched sizes, non-finite input or a degenerate (collinear) point set. `scale` may be
// null; it is 1 unless options.estimate_scale.
Status FitAbsoluteOrientation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const Eigen::VectorXd& weights,
                              const AbsoluteOrientationOptions& options,
                              Eigen::Isometry3d* target_from_source, double* scale = nullptr);

struct RansacOrientationOptions {
  // The closed-form fit (scale, collinearity threshold) used for samples and refits.
  AbsoluteOrientationOptions fit;
  // Most hypotheses drawn; fewer when the adaptive bound for `confidence` is reached first.
  int max_iterations = 2000;
  // Stop once the chance of never having drawn an all-inlier sample is below 1 - confidence.
  double confidence = 0.9999;
  // A correspondence is an inlier when |target - T source| is below this. 10 cm: a detected joint
  // is off by a few centimetres, a confused joint (left for right, a limb for the torso) by 20+.
  double inlier_threshold_m = 0.10;
  // A minimal sample's triangle must be at least this high (its smallest height), in both clouds,
  // so nearly collinear triples are redrawn instead of giving a wild rotation.
  double min_sample_height_m = 0.05;
  // The consensus must hold at least this many correspondences and this share of them.
  int min_inliers = 6;
  double min_inlier_fraction = 0.2;
  // Refits on the inliers (the inlier set is recomputed after each).
  int refit_rounds = 3;
  // Correspondences with a weight below this are ignored (e.g. undetected joints with weight 0).
  double min_weight = 1e-6;
  // Seed of the sampler: the same input gives the same answer.
  uint32_t seed = 1;

  Status Validate() const;
};

struct RansacOrientationSummary {
  int iterations = 0;  // hypotheses drawn
  int num_used = 0;    // correspondences with weight >= min_weight
  int num_inliers = 0;
  double inlier_fraction = 0.0;  // num_inliers / num_used
  double inlier_rmse_m = 0.0;    // weighted RMS residual of the inliers after the refit
  double scale = 1.0;
  std::vector<bool> inliers;  // per correspondence

  std::string BriefReport() const;
};

// RANSAC over minimal samples of 3 non-collinear correspondences, scored by the summed weight of
// the inliers, then weighted refits on the inliers. Errors for invalid options, bad input (as
// FitAbsoluteOrientation), too few usable correspondences, a degenerate point set (collinear, or
// all correspondences at nearly one place) or a consensus below min_inliers / min_inlier_fraction.
// `summary` may be null.
Status RansacAbsoluteOrientation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                 const Eigen::VectorXd& weights,
                                 const RansacOrientationOptions& options,
                                 Eigen::Isometry3d* target_from_source,
                                 RansacOrientationSummary* summary = nullptr);

struct JointOrientationOptions {
  RansacOrientationOptions ransac;
  // The person must move: some joint's positions over the frames must spread (RMS about its mean)
  // by at least this, in the source camera. One pose gives 15 points whose detector biases differ
  // per camera and never average out; walking about gives a well spread, well averaged set.
  double min_motion_m = 0.15;

  Status Validate() const;
};

// Joints x frames: source[f][j] and target[f][j] are joint j at frame f in the two cameras,
// confidence[f][j] its weight (0 = not detected; an empty `confidence` means all 1). Sizes must
// agree (else an error). Checks that the person moves, then runs RansacAbsoluteOrientation over
// all (frame, joint) pairs.
Status AbsoluteOrientationFromJoints(const std::vector<std::vector<Eigen::Vector3d>>& source,
                                     const std::vector<std::vector<Eigen::Vector3d>>& target,
                                     const std::vector<std::vector<double>>& confidence,
                                     const JointOrientationOptions& options,
                                     Eigen::Isometry3d* target_from_source,
                                     RansacOrientationSummary* summary = nullptr);

}  // namespace mocap
