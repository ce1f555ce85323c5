#pragma once

// Fits the 36-DoF skeleton to part-centre proposals (joint_proposals.h) for automatic
// (re-)initialisation (DESIGN.md §1.5; docs/detection.md, "Part proposals and skeleton fit").
//
// Minimises over the pose q, within the DoF limits (bounds of the solver),
//   sum_p  c_p * rho(|world_from_rest_p(q) * rest_centre_p - proposal_p|^2)
// (proposal_p being the mode of the part nearest to the posed centre, see use_alternatives)
//   + prior_weight^2 * sum_k (q_k - neutral_k)^2   over the joint DoFs k,
// where c_p is the proposal's confidence, rho a robust loss (Huber or Cauchy, scale loss_scale)
// and neutral the rest pose (all joint DoFs zero). The Jacobians are PosedSkeleton's analytic
// ones. The root starts upright at the torso proposals, once per candidate heading (from the
// left-right vector of the shoulders and hips, and its opposite, ...); the lowest final cost wins.

#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"
#include "mocap/detection/joint_proposals.h"

namespace mocap {

struct PoseInitOptions {
  enum class Loss { kHuber, kCauchy };
  Loss loss = Loss::kCauchy;
  // Residual distance (metres) beyond which a proposal counts as an outlier.
  double loss_scale = 0.05;
  // Weight (metres per radian) of the prior pulling every joint DoF towards the neutral pose, so
  // that DoFs the proposals do not constrain (twists, wrists, ankles) stay neutral.
  double prior_weight = 0.03;
  // Proposals with a confidence below this are not used.
  double min_confidence = 0.05;
  // Fewer usable proposals than this is an error.
  int min_proposals = 5;
  // Candidate headings: the one from the left-right vector, then evenly spaced turns from it
  // (2 = it and its opposite; 4 adds the quarter turns). Without a left-right pair,
  // fallback_headings evenly spaced headings are tried.
  int num_headings = 2;
  int fallback_headings = 8;
  // Match each posed part centre to the nearest of its proposal's modes (the densest and the
  // alternatives) instead of the densest alone: robust to a camera that confuses left and right.
  bool use_alternatives = true;
  // Levenberg-Marquardt iterations per candidate.
  int max_iterations = 50;

  Status Validate() const;
};

struct PoseInitSummary {
  double final_cost = 0.0;     // Ceres' cost (1/2 the objective above) of the chosen candidate
  int num_proposals_used = 0;  // proposals with confidence >= min_confidence
  int num_candidates = 0;      // headings tried
  double heading = 0.0;        // initial heading (radians about +Y) of the chosen candidate
  // Every candidate's fitted pose and final cost, in the order of the headings tried. A
  // classifier that confuses the left and right of the whole body makes the body facing away
  // (rotated by pi) fit as well as the true one; a caller with other evidence (the previous
  // tracked heading, the depth energy of each candidate) can choose among these.
  std::vector<BodyPose> candidate_poses;
  std::vector<double> candidate_costs;
  int iterations = 0;  // of the chosen candidate
  // Mean distance (metres) between the fitted part centres and the used proposals.
  double mean_residual = 0.0;

  std::string BriefReport() const;
};

// Fits `skeleton` whose parts carry the rest centres `rest_part_centres` (RestPartCentres of its
// body) to the proposals. Fails when the options are invalid or fewer than min_proposals
// proposals are confident enough; *pose is then unchanged. The pose is within the limits.
Status InitialisePose(const Skeleton& skeleton, const PartCentres& rest_part_centres,
                      const JointProposals& proposals, const PoseInitOptions& options,
                      BodyPose* pose, PoseInitSummary* summary = nullptr);
// The same with the centres of the body's mesh (RestPartCentres(body); computing them costs a
// pass over the triangles: keep them with the body and call the overload above per frame).
Status InitialisePose(const BodyModel& body, const JointProposals& proposals,
                      const PoseInitOptions& options, BodyPose* pose,
                      PoseInitSummary* summary = nullptr);

}  // namespace mocap
