#include "mocap/geometry/absolute_orientation.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include <glog/logging.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace mocap {
namespace {

// Weighted first and second moments of a correspondence set.
struct Moments {
  double weight = 0.0;
  Eigen::Vector3d source_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();  // sum w s s^T
  Eigen::Matrix3d tt = Eigen::Matrix3d::Zero();  // sum w t t^T
  Eigen::Matrix3d ts = Eigen::Matrix3d::Zero();  // sum w t s^T

  void Add(const Eigen::Vector3d& s, const Eigen::Vector3d& t, double w) {
    weight += w;
    source_sum += w * s;
    target_sum += w * t;
    ss += w * s * s.transpose();
    tt += w * t * t.transpose();
    ts += w * t * s.transpose();
  }
};

// Second-largest principal standard deviation of a covariance: small for collinear points.
double SecondSpread(const Eigen::Matrix3d& covariance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  return std::sqrt(std::max(0.0, solver.eigenvalues()(1)));  // ascending order
}

// Umeyama's closed form from the moments. Returns false when degenerate.
bool FitFromMoments(const Moments& m, const AbsoluteOrientationOptions& options,
                    Eigen::Isometry3d* target_from_source, double* scale, std::string* error) {
  if (!(m.weight > 0.0)) {
    *error = "total weight is zero";
    return false;
  }
  const Eigen::Vector3d mu_s = m.source_sum / m.weight;
  const Eigen::Vector3d mu_t = m.target_sum / m.weight;
  const Eigen::Matrix3d cov_ss = m.ss / m.weight - mu_s * mu_s.transpose();
  const Eigen::Matrix3d cov_tt = m.tt / m.weight - mu_t * mu_t.transpose();
  const Eigen::Matrix3d cov_ts = m.ts / m.weight - mu_t * mu_s.transpose();
  const double spread_s = SecondSpread(cov_ss);
  const double spread_t = SecondSpread(cov_tt);
  if (spread_s < options.min_spread_m || spread_t < options.min_spread_m) {
    std::ostringstream out;
    out << "degenerate correspondences: the points are nearly collinear or all at one place "
        << "(second principal spread " << spread_s << " m / " << spread_t << " m < "
        << options.min_spread_m << " m), so the rotation is not determined";
    *error = out.str();
    return false;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov_ts, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d signs(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) signs(2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();
  double s = 1.0;
  if (options.estimate_scale) {
    const double variance = cov_ss.trace();
    s = svd.singularValues().dot(signs) / variance;
    if (!(s > 0.0) || !std::isfinite(s)) {
      *error = "degenerate correspondences: the fitted scale is not positive";
      return false;
    }
  }
  target_from_source->setIdentity();
  target_from_source->linear() = rotation;
  target_from_source->translation() = mu_t - s * rotation * mu_s;
  if (scale != nullptr) *scale = s;
  return true;
}

double Residual(const Eigen::Isometry3d& transform, double scale, const Eigen::Vector3d& s,
                const Eigen::Vector3d& t) {
  return (t - (scale * (transform.linear() * s) + transform.translation())).norm();
}

// Smallest height of the triangle (a, b, c): twice its area over its longest side.
double SmallestHeight(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      const Eigen::Vector3d& c) {
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  if (longest <= 0.0) return 0.0;
  return (b - a).cross(c - a).norm() / longest;
}

Status CheckInput(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                  const Eigen::VectorXd& weights) {
  if (source.cols() != target.cols()) {
    return Status::Error("absolute orientation: " + std::to_string(source.cols()) +
                         " source points but " + std::to_string(target.cols()) + " target points");
  }
  if (weights.size() != 0 && weights.size() != source.cols()) {
    return Status::Error("absolute orientation: " + std::to_string(weights.size()) +
                         " weights for " + std::to_string(source.cols()) + " correspondences");
  }
  if (!source.allFinite() || !target.allFinite()) {
    return Status::Error("absolute orientation: a point is not finite");
  }
  if (weights.size() != 0 && (!weights.allFinite() || (weights.array() < 0.0).any())) {
    return Status::Error("absolute orientation: a weight is negative or not finite");
  }
  return Status::Ok();
}

}  // namespace

Status AbsoluteOrientationOptions::Validate() const {
  if (!(min_spread_m >= 0.0)) return Status::Error("min_spread_m must be >= 0");
  return Status::Ok();
}

Status FitAbsoluteOrientation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const Eigen::VectorXd& weights,
                              const AbsoluteOrientationOptions& options,
                              Eigen::Isometry3d* target_from_source, double* scale) {
  CHECK(target_from_source != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("absolute orientation options"));
  MOCAP_RETURN_IF_ERROR(CheckInput(source, target, weights));
  Moments moments;
  int count = 0;
  for (int i = 0; i < source.cols(); ++i) {
    const double w = weights.size() == 0 ? 1.0 : weights(i);
    if (w <= 0.0) continue;
    moments.Add(source.col(i), target.col(i), w);
    ++count;
  }
  if (count < 3) {
    return Status::Error("absolute orientation: " + std::to_string(count) +
                         " correspondences with positive weight, at least 3 needed");
  }
  std::string error;
  if (!FitFromMoments(moments, options, target_from_source, scale, &error)) {
    return Status::Error("absolute orientation: " + error);
  }
  return Status::Ok();
}

Status RansacOrientationOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(fit.Validate());
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (!(confidence > 0.0 && confidence < 1.0)) return Status::Error("confidence must be in (0, 1)");
  if (!(inlier_threshold_m > 0.0)) return Status::Error("inlier_threshold_m must be > 0");
  if (!(min_sample_height_m >= 0.0)) return Status::Error("min_sample_height_m must be >= 0");
  if (min_inliers < 3) return Status::Error("min_inliers must be >= 3");
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0)) {
    return Status::Error("min_inlier_fraction must be in [0, 1]");
  }
  if (refit_rounds < 1) return Status::Error("refit_rounds must be >= 1");
  if (!(min_weight > 0.0)) return Status::Error("min_weight must be > 0");
  return Status::Ok();
}

std::string RansacOrientationSummary::BriefReport() const {
  std::ostringstream out;
  out << "RANSAC absolute orientation: " << num_inliers << " / " << num_used << " inliers ("
      << 100.0 * inlier_fraction << " %), inlier rmse " << 1000.0 * inlier_rmse_m << " mm, "
      << iterations << " hypotheses";
  if (scale != 1.0) out << ", scale " << scale;
  return out.str();
}

Status RansacAbsoluteOrientation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                 const Eigen::VectorXd& weights,
                                 const RansacOrientationOptions& options,
                                 Eigen::Isometry3d* target_from_source,
                                 RansacOrientationSummary* summary) {
  CHECK(target_from_source != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("RANSAC orientation options"));
  MOCAP_RETURN_IF_ERROR(CheckInput(source, target, weights));
  std::string error;  // of FitFromMoments
  auto weight = [&](int i) { return weights.size() == 0 ? 1.0 : weights(i); };

  std::vector<int> used;
  used.reserve(source.cols());
  for (int i = 0; i < source.cols(); ++i) {
    if (weight(i) >= options.min_weight) used.push_back(i);
  }
  const int n = static_cast<int>(used.size());
  if (n < std::max(3, options.min_inliers)) {
    return Status::Error("absolute orientation: only " + std::to_string(n) +
                         " usable correspondences, at least " +
                         std::to_string(std::max(3, options.min_inliers)) + " needed");
  }
  // The whole set must span more than a line, else no sample can be accepted.
  {
    Moments all;
    for (int i : used) all.Add(source.col(i), target.col(i), weight(i));
    Eigen::Isometry3d unused;
    if (!FitFromMoments(all, options.fit, &unused, nullptr, &error)) {
      return Status::Error("absolute orientation: " + error);
    }
  }

  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  AbsoluteOrientationOptions sample_fit = options.fit;
  sample_fit.min_spread_m = 0.0;  // the height test below already rejects collinear samples
  Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
  double best_scale = 1.0;
  double best_score = -1.0;
  int best_count = 0;
  int iterations = 0;
  int needed = options.max_iterations;
  int degenerate_samples = 0;
  const double threshold = options.inlier_threshold_m;
  for (int draw = 0; draw < 50 * options.max_iterations && iterations < needed; ++draw) {
    const int a = used[pick(rng)];
    const int b = used[pick(rng)];
    const int c = used[pick(rng)];
    if (a == b || b == c || a == c) continue;
    if (SmallestHeight(source.col(a), source.col(b), source.col(c)) < options.min_sample_height_m ||
        SmallestHeight(target.col(a), target.col(b), target.col(c)) < options.min_sample_height_m) {
      ++degenerate_samples;
      continue;
    }
    ++iterations;
    Moments sample;
    sample.Add(source.col(a), target.col(a), 1.0);
    sample.Add(source.col(b), target.col(b), 1.0);
    sample.Add(source.col(c), target.col(c), 1.0);
    Eigen::Isometry3d hypothesis;
    double s = 1.0;
    if (!FitFromMoments(sample, sample_fit, &hypothesis, &s, &error)) continue;
    double score = 0.0;
    int count = 0;
    for (int i : used) {
      if (Residual(hypothesis, s, source.col(i), target.col(i)) < threshold) {
        score += weight(i);
        ++count;
      }
    }
    if (score > best_score) {
      best_score = score;
      best_count = count;
      best = hypothesis;
      best_scale = s;
      // Adaptive bound on the hypotheses: P(no all-inlier triple in k draws) < 1 - confidence.
      const double inlier_ratio = static_cast<double>(count) / n;
      const double p_good = inlier_ratio * inlier_ratio * inlier_ratio;
      if (p_good >= 1.0 - 1e-12) {
        needed = iterations;
      } else if (p_good > 0.0) {
        const double k = std::log(1.0 - options.confidence) / std::log(1.0 - p_good);
        needed = static_cast<int>(std::min<double>(options.max_iterations, std::ceil(k)));
      }
    }
  }
  if (best_score < 0.0) {
    return Status::Error("absolute orientation: every minimal sample was nearly collinear (" +
                         std::to_string(degenerate_samples) +
                         " tried): the correspondences do not span a plane");
  }

  // Refit on the consensus, re-select the inliers, repeat.
  std::vector<bool> inliers(source.cols(), false);
  for (int round = 0; round < options.refit_rounds; ++round) {
    Moments consensus;
    int count = 0;
    for (int i : used) {
      if (Residual(best, best_scale, source.col(i), target.col(i)) < threshold) {
        consensus.Add(source.col(i), target.col(i), weight(i));
        ++count;
      }
    }
    if (count < 3) break;
    Eigen::Isometry3d refit;
    double s = 1.0;
    if (!FitFromMoments(consensus, options.fit, &refit, &s, &error)) {
      return Status::Error("absolute orientation: the inliers are degenerate: " + error);
    }
    best = refit;
    best_scale = s;
  }
  best_count = 0;
  double weight_sum = 0.0, squared_sum = 0.0;
  for (int i : used) {
    const double r = Residual(best, best_scale, source.col(i), target.col(i));
    if (r < threshold) {
      inliers[i] = true;
      ++best_count;
      weight_sum += weight(i);
      squared_sum += weight(i) * r * r;
    }
  }
  const double rmse = weight_sum > 0.0 ? std::sqrt(squared_sum / weight_sum) : 0.0;
  const double fraction = static_cast<double>(best_count) / n;
  if (summary != nullptr) {
    summary->iterations = iterations;
    summary->num_used = n;
    summary->num_inliers = best_count;
    summary->inlier_fraction = fraction;
    summary->inlier_rmse_m = rmse;
    summary->scale = best_scale;
    summary->inliers = inliers;
  }
  if (best_count < options.min_inliers || fraction < options.min_inlier_fraction) {
    std::ostringstream out;
    out << "absolute orientation: no consensus: the best transform explains only " << best_count
        << " of " << n << " correspondences within " << threshold << " m";
    return Status::Error(out.str());
  }
  *target_from_source = best;
  return Status::Ok();
}

Status JointOrientationOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(ransac.Validate());
  if (!(min_motion_m >= 0.0)) return Status::Error("min_motion_m must be >= 0");
  return Status::Ok();
}

Status AbsoluteOrientationFromJoints(const std::vector<std::vector<Eigen::Vector3d>>& source,
                                     const std::vector<std::vector<Eigen::Vector3d>>& target,
                                     const std::vector<std::vector<double>>& confidence,
                                     const JointOrientationOptions& options,
                                     Eigen::Isometry3d* target_from_source,
                                     RansacOrientationSummary* summary) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("joint orientation options"));
  const size_t num_frames = source.size();
  if (target.size() != num_frames || (!confidence.empty() && confidence.size() != num_frames)) {
    return Status::Error("joint correspondences: frame counts differ (" +
                         std::to_string(num_frames) + " source, " + std::to_string(target.size()) +
                         " target, " + std::to_string(confidence.size()) + " confidence)");
  }
  if (num_frames == 0) return Status::Error("joint correspondences: no frames");
  const size_t num_joints = source[0].size();
  for (size_t f = 0; f < num_frames; ++f) {
    if (source[f].size() != num_joints || target[f].size() != num_joints ||
        (!confidence.empty() && confidence[f].size() != num_joints)) {
      return Status::Error("joint correspondences: frame " + std::to_string(f) +
                           " has a different number of joints than frame 0");
    }
  }
  const int total = static_cast<int>(num_frames * num_joints);
  Eigen::Matrix3Xd src(3, total), dst(3, total);
  Eigen::VectorXd w(total);
  for (size_t f = 0; f < num_frames; ++f) {
    for (size_t j = 0; j < num_joints; ++j) {
      const int i = static_cast<int>(f * num_joints + j);
      src.col(i) = source[f][j];
      dst.col(i) = target[f][j];
      w(i) = confidence.empty() ? 1.0 : confidence[f][j];
    }
  }
  MOCAP_RETURN_IF_ERROR(CheckInput(src, dst, w).WithContext("joint correspondences"));

  // Motion check: the largest per-joint RMS spread over the frames (weighted, source camera).
  double motion = 0.0;
  for (size_t j = 0; j < num_joints; ++j) {
    double weight_sum = 0.0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double squared = 0.0;
    for (size_t f = 0; f < num_frames; ++f) {
      const double wi = w(f * num_joints + j);
      if (wi < options.ransac.min_weight) continue;
      weight_sum += wi;
      sum += wi * source[f][j];
      squared += wi * source[f][j].squaredNorm();
    }
    if (weight_sum <= 0.0) continue;
    const Eigen::Vector3d mean = sum / weight_sum;
    motion = std::max(motion, std::sqrt(std::max(0.0, squared / weight_sum - mean.squaredNorm())));
  }
  if (motion < options.min_motion_m) {
    std::ostringstream out;
    out << "joint correspondences: the person does not move enough (largest joint spread " << motion
        << " m over " << num_frames << " frames < " << options.min_motion_m
        << " m): walk about during calibration";
    return Status::Error(out.str());
  }
  return RansacAbsoluteOrientation(src, dst, w, options.ransac, target_from_source, summary);
}

}  // namespace mocap
