#include "mocap/detection/pose_initialiser.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>

namespace mocap {

Status PoseInitOptions::Validate() const {
  auto error = [](const std::string& what) { return Status::Error("PoseInitOptions: " + what); };
  if (!(loss_scale > 0) || !std::isfinite(loss_scale)) {
    return error("loss_scale must be positive");
  }
  if (!(prior_weight >= 0) || !std::isfinite(prior_weight)) {
    return error("prior_weight must be >= 0");
  }
  if (!(min_confidence >= 0 && min_confidence <= 1)) {
    return error("min_confidence must be in [0, 1]");
  }
  if (min_proposals < 1) return error("min_proposals must be >= 1");
  if (num_headings < 1 || fallback_headings < 1) return error("headings must be >= 1");
  if (max_iterations < 1) return error("max_iterations must be >= 1");
  return Status::Ok();
}

std::string PoseInitSummary::BriefReport() const {
  std::ostringstream out;
  out << "pose init: " << num_proposals_used << " proposals, " << num_candidates
      << " headings, cost " << final_cost << ", mean residual " << mean_residual * 1000 << " mm, "
      << iterations << " iterations";
  return out.str();
}

namespace {

// Forward kinematics shared by the residual blocks of one problem: Ceres (one thread) evaluates
// them one after the other at the same parameters, so the pose is computed once per evaluation.
class KinematicsCache {
 public:
  explicit KinematicsCache(const Skeleton* skeleton) : skeleton_(skeleton) {}
  const PosedSkeleton& At(const double* q) {
    const Eigen::Map<const BodyPose> pose(q);
    if (!valid_ || pose != pose_) {
      pose_ = pose;
      posed_.Compute(*skeleton_, pose_);
      valid_ = true;
    }
    return posed_;
  }

 private:
  const Skeleton* skeleton_;
  PosedSkeleton posed_;
  BodyPose pose_ = BodyPose::Zero();
  bool valid_ = false;
};

// posed centre of a part - the nearest of its candidate modes (3 residuals) over the 36 DoFs,
// analytic Jacobian (the choice of the mode is held fixed in the derivative, as in ICP).
class ProposalCost : public ceres::SizedCostFunction<3, kNumBodyDofs> {
 public:
  ProposalCost(KinematicsCache* cache, Part part, const Eigen::Vector3d& rest_centre,
               const std::vector<Eigen::Vector3d>& candidates)
      : cache_(cache), part_(part), rest_centre_(rest_centre), candidates_(candidates) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const PosedSkeleton& posed = cache_->At(parameters[0]);
    const Eigen::Vector3d point = posed.world_from_rest(part_) * rest_centre_;
    const Eigen::Vector3d* nearest = &candidates_[0];
    for (const Eigen::Vector3d& candidate : candidates_) {
      if ((candidate - point).squaredNorm() < (*nearest - point).squaredNorm()) {
        nearest = &candidate;
      }
    }
    Eigen::Map<Eigen::Vector3d> residual(residuals);
    residual = point - *nearest;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      PointJacobian jacobian;
      posed.Jacobian(part_, point, &jacobian);
      Eigen::Map<Eigen::Matrix<double, 3, kNumBodyDofs, Eigen::RowMajor>> out(jacobians[0]);
      out = jacobian;
    }
    return true;
  }

 private:
  KinematicsCache* cache_;
  Part part_;
  Eigen::Vector3d rest_centre_;
  std::vector<Eigen::Vector3d> candidates_;  // the proposal first, then its alternatives
};

// weight * (q_k - neutral_k) for the joint DoFs.
class PriorCost : public ceres::SizedCostFunction<kNumJointDofs, kNumBodyDofs> {
 public:
  PriorCost(double weight, const BodyPose& neutral) : weight_(weight), neutral_(neutral) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    for (int k = 0; k < kNumJointDofs; ++k) {
      residuals[k] = weight_ * (parameters[0][kNumRootDofs + k] - neutral_[kNumRootDofs + k]);
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, kNumJointDofs, kNumBodyDofs, Eigen::RowMajor>> jacobian(
          jacobians[0]);
      jacobian.setZero();
      for (int k = 0; k < kNumJointDofs; ++k) jacobian(k, kNumRootDofs + k) = weight_;
    }
    return true;
  }

 private:
  double weight_;
  BodyPose neutral_;
};

Eigen::Matrix3d Yaw(double heading) {
  return Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

}  // namespace

Status InitialisePose(const Skeleton& skeleton, const PartCentres& rest_part_centres,
                      const JointProposals& proposals, const PoseInitOptions& options,
                      BodyPose* pose, PoseInitSummary* summary) {
  CHECK(pose != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate());
  std::array<bool, kNumParts> used{};
  int num_used = 0;
  for (int p = 0; p < kNumParts; ++p) {
    const JointProposal& proposal = proposals.parts[p];
    used[p] = proposal.confidence >= options.min_confidence && proposal.confidence > 0 &&
              proposal.position.allFinite();
    num_used += used[p];
  }
  if (num_used < options.min_proposals) {
    return Status::Error("pose initialisation: only " + std::to_string(num_used) +
                         " confident part proposals (need " +
                         std::to_string(options.min_proposals) + ")");
  }
  auto proposal = [&](Part part) -> const Eigen::Vector3d& {
    return proposals.parts[PartIndex(part)].position;
  };
  auto confidence = [&](Part part) {
    return used[PartIndex(part)] ? proposals.parts[PartIndex(part)].confidence : 0.0;
  };

  // Heading: the subject's left is +X at rest, so R_y(h) * X = (cos h, 0, -sin h) should point
  // along the horizontal left-right vector of the hips (thighs), shoulders (upper arms) and knees
  // (shanks). The thighs weigh most: their centres move least with the limbs' own DoFs.
  Eigen::Vector3d left_right = Eigen::Vector3d::Zero();
  struct Pair {
    Part left, right;
    double weight;
  };
  const Pair pairs[] = {{Part::kLeftThigh, Part::kRightThigh, 1.0},
                        {Part::kLeftUpperArm, Part::kRightUpperArm, 0.5},
                        {Part::kLeftShank, Part::kRightShank, 0.25}};
  for (const Pair& pair : pairs) {
    const double weight = pair.weight * std::min(confidence(pair.left), confidence(pair.right));
    if (weight > 0) left_right += weight * (proposal(pair.left) - proposal(pair.right));
  }
  left_right.y() = 0;
  std::vector<double> headings;
  if (left_right.norm() > 1e-3) {
    const double base = std::atan2(-left_right.z(), left_right.x());
    for (int i = 0; i < options.num_headings; ++i) {
      headings.push_back(base + 2 * M_PI * i / options.num_headings);
    }
  } else {
    for (int i = 0; i < options.fallback_headings; ++i) {
      headings.push_back(2 * M_PI * i / options.fallback_headings);
    }
  }

  // Root translation: the torso proposals (else all) minus their rest offsets from the root.
  const Eigen::Vector3d rest_root = skeleton.rest_joint_centre(Part::kPelvis);
  const Part torso[] = {Part::kPelvis, Part::kAbdomen, Part::kChest, Part::kLeftThigh,
                        Part::kRightThigh};
  double torso_weight = 0;
  for (Part part : torso) torso_weight += confidence(part);
  auto root_translation = [&](const Eigen::Matrix3d& rotation) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double total = 0;
    for (int p = 0; p < kNumParts; ++p) {
      const Part part = PartFromIndex(p);
      const bool in_torso = std::find(std::begin(torso), std::end(torso), part) != std::end(torso);
      if (!used[p] || (torso_weight > 0 && !in_torso)) continue;
      const double w = proposals.parts[p].confidence;
      sum += w * (proposals.parts[p].position - rotation * (rest_part_centres[p] - rest_root));
      total += w;
    }
    return Eigen::Vector3d(sum / total);
  };

  BodyPose neutral = skeleton.RestPose();
  skeleton.ClampToLimits(&neutral);

  PoseInitSummary result;
  result.num_proposals_used = num_used;
  result.num_candidates = static_cast<int>(headings.size());
  double best_cost = std::numeric_limits<double>::infinity();
  BodyPose best_pose = neutral;

  for (double heading : headings) {
    BodyPose q = neutral;
    const Eigen::Matrix3d rotation = Yaw(heading);
    q.segment<3>(0) = root_translation(rotation);
    // The root rotation vector, its angle wrapped into [-pi, pi].
    const double wrapped = std::remainder(heading, 2 * M_PI);
    q.segment<3>(3) = Eigen::Vector3d::UnitY() * wrapped;

    KinematicsCache cache(&skeleton);
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    double* parameters = q.data();
    for (int p = 0; p < kNumParts; ++p) {
      if (!used[p]) continue;
      ceres::LossFunction* robust =
          options.loss == PoseInitOptions::Loss::kHuber
              ? static_cast<ceres::LossFunction*>(new ceres::HuberLoss(options.loss_scale))
              : static_cast<ceres::LossFunction*>(new ceres::CauchyLoss(options.loss_scale));
      const JointProposal& part_proposal = proposals.parts[p];
      std::vector<Eigen::Vector3d> candidates = {part_proposal.position};
      for (int a = 0; options.use_alternatives && a < part_proposal.num_alternatives; ++a) {
        if (part_proposal.alternatives[a].allFinite()) {
          candidates.push_back(part_proposal.alternatives[a]);
        }
      }
      problem.AddResidualBlock(
          new ProposalCost(&cache, PartFromIndex(p), rest_part_centres[p], candidates),
          new ceres::ScaledLoss(robust, proposals.parts[p].confidence, ceres::TAKE_OWNERSHIP),
          parameters);
    }
    if (options.prior_weight > 0) {
      problem.AddResidualBlock(new PriorCost(options.prior_weight, neutral), nullptr, parameters);
    }
    for (int k = 0; k < kNumBodyDofs; ++k) {
      const Dof& dof = skeleton.dof(k);
      if (std::isfinite(dof.lower)) problem.SetParameterLowerBound(parameters, k, dof.lower);
      if (std::isfinite(dof.upper)) problem.SetParameterUpperBound(parameters, k, dof.upper);
    }

    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.num_threads = 1;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary solver_summary;
    ceres::Solve(solver_options, &problem, &solver_summary);
    const double cost = solver_summary.final_cost;
    skeleton.ClampToLimits(&q);  // bounds hold already; this only removes round-off
    result.candidate_costs.push_back(cost);
    result.candidate_poses.push_back(q);
    if (std::isfinite(cost) && cost < best_cost) {
      best_cost = cost;
      best_pose = q;
      result.heading = heading;
      result.iterations = static_cast<int>(solver_summary.iterations.size());
    }
  }
  if (!std::isfinite(best_cost)) {
    return Status::Error("pose initialisation: the fit did not converge to a finite cost");
  }

  const PartCentres fitted = PosedPartCentres(skeleton, rest_part_centres, best_pose);
  double residual_sum = 0;
  for (int p = 0; p < kNumParts; ++p) {
    if (!used[p]) continue;
    const JointProposal& part_proposal = proposals.parts[p];
    double nearest = (fitted[p] - part_proposal.position).norm();
    for (int a = 0; options.use_alternatives && a < part_proposal.num_alternatives; ++a) {
      nearest = std::min(nearest, (fitted[p] - part_proposal.alternatives[a]).norm());
    }
    residual_sum += nearest;
  }
  result.final_cost = best_cost;
  result.mean_residual = residual_sum / num_used;
  *pose = best_pose;
  if (summary != nullptr) *summary = std::move(result);
  return Status::Ok();
}

Status InitialisePose(const BodyModel& body, const JointProposals& proposals,
                      const PoseInitOptions& options, BodyPose* pose, PoseInitSummary* summary) {
  return InitialisePose(body.skeleton, RestPartCentres(body), proposals, options, pose, summary);
}

}  // namespace mocap
