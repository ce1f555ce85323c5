#include "mocap/calibration/icp.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include <glog/logging.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "mocap/core/rotation.h"
#include "mocap/geometry/point_index.h"

namespace mocap {
namespace {

struct Correspondence {
  float distance_sq = 0.0f;
  int frame = 0;
  int source = 0;
  int target = 0;
};

// Per-frame search structures, built once: the target cloud's kd-tree, and buffers for the
// transformed source points and their nearest neighbours.
struct FrameIndex {
  PointIndex tree;
  std::vector<float> queries;
  std::vector<int> nearest;
  std::vector<float> distances_sq;
};

Status CheckFrames(const std::vector<IcpFrame>& frames, int* num_source) {
  *num_source = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    const IcpFrame& frame = frames[f];
    const std::string where = "ICP frame " + std::to_string(f) + ": ";
    if (frame.source_normals.cols() != 0 &&
        frame.source_normals.cols() != frame.source_points.cols()) {
      return Status::Error(where + std::to_string(frame.source_points.cols()) +
                           " source points but " + std::to_string(frame.source_normals.cols()) +
                           " normals");
    }
    if (frame.target_normals.cols() != frame.target_points.cols()) {
      return Status::Error(where + std::to_string(frame.target_points.cols()) +
                           " target points but " + std::to_string(frame.target_normals.cols()) +
                           " normals");
    }
    if (!frame.source_points.allFinite() || !frame.target_points.allFinite() ||
        !frame.target_normals.allFinite() || !frame.source_normals.allFinite()) {
      return Status::Error(where + "a point or normal is not finite");
    }
    if (frame.source_points.cols() > 0 && frame.target_points.cols() == 0) {
      return Status::Error(where + "source points but an empty target cloud");
    }
    *num_source += static_cast<int>(frame.source_points.cols());
  }
  if (*num_source == 0) return Status::Error("ICP: no source points");
  return Status::Ok();
}

}  // namespace

Status IcpOptions::Validate() const {
  if (max_iterations < 1) return Status::Error("max_iterations must be >= 1");
  if (!(max_distance_m > 0.0)) return Status::Error("max_distance_m must be > 0");
  if (!(trim_fraction > 0.0 && trim_fraction <= 1.0)) {
    return Status::Error("trim_fraction must be in (0, 1]");
  }
  if (!(max_normal_angle_deg >= 0.0 && max_normal_angle_deg <= 180.0)) {
    return Status::Error("max_normal_angle_deg must be in [0, 180]");
  }
  if (!(min_rotation_step_rad >= 0.0) || !(min_translation_step_m >= 0.0)) {
    return Status::Error("step thresholds must be >= 0");
  }
  if (min_correspondences < 6) return Status::Error("min_correspondences must be >= 6");
  if (!(min_conditioning >= 0.0)) return Status::Error("min_conditioning must be >= 0");
  return Status::Ok();
}

std::string IcpSummary::BriefReport() const {
  std::ostringstream out;
  out << "ICP: " << iterations << " iterations"
      << (converged ? (cycled ? " (converged to a 2-cycle)" : " (converged)") : "") << ", rmse "
      << 1000.0 * rmse_before_m << " -> " << 1000.0 * rmse_after_m << " mm, " << num_correspondences
      << " / " << num_source_points << " correspondences (" << 100.0 * inlier_fraction << " %)";
  return out.str();
}

Status AlignPointToPlane(const std::vector<IcpFrame>& frames, const IcpOptions& options,
                         Eigen::Isometry3d* target_from_source, IcpSummary* summary) {
  CHECK(target_from_source != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("ICP options"));
  int num_source = 0;
  MOCAP_RETURN_IF_ERROR(CheckFrames(frames, &num_source));

  std::vector<FrameIndex> index(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    const IcpFrame& frame = frames[f];
    FrameIndex& fi = index[f];
    const int n_source = static_cast<int>(frame.source_points.cols());
    fi.queries.resize(3 * static_cast<size_t>(n_source));
    fi.nearest.resize(n_source);
    fi.distances_sq.resize(n_source);
    if (n_source == 0) continue;
    fi.tree.Build(frame.target_points, /*leaf_size=*/10);
  }

  std::vector<Correspondence> matches;
  matches.reserve(num_source);
  const float max_distance_sq = static_cast<float>(options.max_distance_m * options.max_distance_m);
  const double min_normal_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const int trim_count =
      std::max(1, static_cast<int>(std::floor(options.trim_fraction * num_source)));

  // Nearest target point of every transformed source point; keeps the closest trim_count within
  // max_distance_m.
  auto find_matches = [&](const Eigen::Isometry3d& transform) {
    matches.clear();
    for (size_t f = 0; f < frames.size(); ++f) {
      FrameIndex& fi = index[f];
      const Eigen::Matrix3Xd& source = frames[f].source_points;
      const int n = static_cast<int>(source.cols());
      if (n == 0) continue;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p = transform * source.col(i).eval();
        for (int k = 0; k < 3; ++k) fi.queries[3 * i + k] = static_cast<float>(p(k));
      }
      fi.tree.NearestOfEach(fi.queries.data(), n, 1, &fi.nearest, &fi.distances_sq);
      const bool check_normals = frames[f].source_normals.cols() != 0;
      for (int i = 0; i < n; ++i) {
        if (fi.distances_sq[i] > max_distance_sq) continue;
        if (check_normals &&
            (transform.linear() * frames[f].source_normals.col(i))
                    .dot(frames[f].target_normals.col(fi.nearest[i])) < min_normal_cos) {
          continue;
        }
        matches.push_back({fi.distances_sq[i], static_cast<int>(f), i, fi.nearest[i]});
      }
    }
    if (static_cast<int>(matches.size()) > trim_count) {
      std::nth_element(matches.begin(), matches.begin() + trim_count, matches.end(),
                       [](const Correspondence& a, const Correspondence& b) {
                         return a.distance_sq < b.distance_sq;
                       });
      matches.resize(trim_count);
    }
  };
  auto residual = [&](const Eigen::Isometry3d& transform, const Correspondence& m,
                      Eigen::Vector3d* moved, Eigen::Vector3d* normal) {
    const IcpFrame& frame = frames[m.frame];
    *moved = transform * frame.source_points.col(m.source).eval();
    *normal = frame.target_normals.col(m.target);
    return normal->dot(*moved - frame.target_points.col(m.target));
  };
  auto rmse = [&](const Eigen::Isometry3d& transform) {
    double sum = 0.0;
    Eigen::Vector3d moved, normal;
    for (const Correspondence& m : matches) {
      const double r = residual(transform, m, &moved, &normal);
      sum += r * r;
    }
    return matches.empty() ? 0.0 : std::sqrt(sum / matches.size());
  };
  auto too_few = [&]() {
    return Status::Error("ICP: only " + std::to_string(matches.size()) +
                         " correspondences within " + std::to_string(options.max_distance_m) +
                         " m, at least " + std::to_string(options.min_correspondences) +
                         " needed (no overlap, or the start is too far off)");
  };

  Eigen::Isometry3d transform = *target_from_source;
  // The transforms one and two iterations back: trimmed nearest-neighbour matching can settle into
  // a 2-cycle, alternating between two correspondence sets whose solutions lie a few hundredths of
  // a millimetre apart (seen: 0.0017 degrees and 0.05 mm, 40 iterations long); returning to
  // the transform of two iterations before within the step thresholds is convergence too, to the
  // midpoint of the cycle.
  Eigen::Isometry3d previous = transform, before_previous = transform;
  IcpSummary result;
  result.num_source_points = num_source;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    find_matches(transform);
    if (static_cast<int>(matches.size()) < options.min_correspondences) return too_few();
    if (iteration == 0) result.rmse_before_m = rmse(transform);

    // Linearise about the centroid of the moved points so that rotation and translation are
    // decoupled and the conditioning test below means something.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    Eigen::Vector3d moved, normal;
    for (const Correspondence& m : matches) {
      residual(transform, m, &moved, &normal);
      centre += moved;
    }
    centre /= static_cast<double>(matches.size());
    Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Matrix<double, 6, 1> jacobian;
    for (const Correspondence& m : matches) {
      const double r = residual(transform, m, &moved, &normal);
      // r(w, v) = n . (exp(w) (p - c) + c + v - q): dr/dw = (p - c) x n, dr/dv = n.
      jacobian.head<3>() = (moved - centre).cross(normal);
      jacobian.tail<3>() = normal;
      hessian.selfadjointView<Eigen::Lower>().rankUpdate(jacobian);
      gradient += jacobian * r;
    }
    hessian = hessian.selfadjointView<Eigen::Lower>();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(hessian);
    const double largest = eigen.eigenvalues()(5);
    if (!(largest > 0.0) || eigen.eigenvalues()(0) < options.min_conditioning * largest) {
      std::ostringstream out;
      out << "ICP: the overlapping surfaces do not constrain all 6 degrees of freedom "
          << "(conditioning " << eigen.eigenvalues()(0) / largest << " < "
          << options.min_conditioning << "): e.g. only a plane is seen by both cameras";
      return Status::Error(out.str());
    }
    const Eigen::Matrix<double, 6, 1> step = -hessian.ldlt().solve(gradient);
    const Eigen::Matrix3d rotation = RotationFromVector(step.head<3>());
    Eigen::Isometry3d update = Eigen::Isometry3d::Identity();
    update.linear() = rotation;
    update.translation() = centre - rotation * centre + step.tail<3>();
    before_previous = previous;
    previous = transform;
    transform = update * transform;
    result.iterations = iteration + 1;
    if (step.head<3>().norm() < options.min_rotation_step_rad &&
        step.tail<3>().norm() < options.min_translation_step_m) {
      result.converged = true;
      break;
    }
    const Eigen::Isometry3d back = before_previous.inverse() * transform;
    if (iteration >= 2 &&
        Eigen::AngleAxisd(back.linear()).angle() < options.min_rotation_step_rad &&
        back.translation().norm() < options.min_translation_step_m) {
      const Eigen::Quaterniond from(previous.linear()), to(transform.linear());
      transform.linear() = from.slerp(0.5, to).toRotationMatrix();
      transform.translation() = 0.5 * (previous.translation() + transform.translation());
      result.converged = true;
      result.cycled = true;
      break;
    }
  }
  find_matches(transform);
  if (static_cast<int>(matches.size()) < options.min_correspondences) return too_few();
  result.rmse_after_m = rmse(transform);
  result.num_correspondences = static_cast<int>(matches.size());
  result.inlier_fraction = static_cast<double>(matches.size()) / num_source;
  // Re-orthonormalise: many small updates multiply up rounding.
  const Eigen::Quaterniond q(transform.linear());
  transform.linear() = q.normalized().toRotationMatrix();
  *target_from_source = transform;
  if (summary != nullptr) *summary = result;
  return Status::Ok();
}

}  // namespace mocap
