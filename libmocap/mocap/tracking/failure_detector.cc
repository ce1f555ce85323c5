#include "mocap/tracking/failure_detector.h"

#include <cmath>
#include <cstdio>

#include <glog/logging.h>

namespace mocap {

Status FailureDetectorOptions::Validate() const {
  if (!(depth_tolerance_m > 0.0)) {
    return Status::Error("failure detector: depth_tolerance_m must be > 0");
  }
  if (!(min_effective_ratio >= 0.0 && min_effective_ratio <= 1.0)) {
    return Status::Error("failure detector: min_effective_ratio must be in [0, 1]");
  }
  if (min_pixels < 0) return Status::Error("failure detector: min_pixels must be >= 0");
  if (!(joint_limit_tolerance >= 0.0)) {
    return Status::Error("failure detector: joint_limit_tolerance must be >= 0");
  }
  return Status::Ok();
}

namespace {

template <typename Depth>
Status CountRegionsImpl(const LabelImage& observed_mask, const Image<Depth>& observed_depth,
                        double to_metres, const FloatImage& rendered_depth_m,
                        const LabelImage& rendered_silhouette, double depth_tolerance_m,
                        RegionCounts* counts, int stride) {
  CHECK_GE(stride, 1);
  const int width = observed_mask.width();
  const int height = observed_mask.height();
  auto same_size = [&](int w, int h) { return w == width && h == height; };
  if (!same_size(observed_depth.width(), observed_depth.height()) ||
      !same_size(rendered_depth_m.width(), rendered_depth_m.height()) ||
      (!rendered_silhouette.empty() &&
       !same_size(rendered_silhouette.width(), rendered_silhouette.height()))) {
    return Status::Error(
        "failure detector: image sizes differ (mask " + std::to_string(width) + "x" +
        std::to_string(height) + ", observed depth " + std::to_string(observed_depth.width()) +
        "x" + std::to_string(observed_depth.height()) + ", rendered depth " +
        std::to_string(rendered_depth_m.width()) + "x" + std::to_string(rendered_depth_m.height()) +
        ", silhouette " + std::to_string(rendered_silhouette.width()) + "x" +
        std::to_string(rendered_silhouette.height()) + ")");
  }
  RegionCounts c;
  const bool has_silhouette = !rendered_silhouette.empty();
  for (int y = 0; y < height; y += stride) {
    for (int x = 0; x < width; x += stride) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const double observed_z = to_metres * static_cast<double>(observed_depth.data()[i]);
      const float rendered_z = rendered_depth_m.data()[i];
      // A mask pixel without depth carries nothing to compare: it is not an observation.
      const bool observed =
          observed_mask.data()[i] != 0 && observed_z > 0.0 && std::isfinite(observed_z);
      const bool rendered =
          has_silhouette ? rendered_silhouette.data()[i] != 0 && rendered_z > 0 : rendered_z > 0;
      if (observed && rendered) {
        if (std::abs(observed_z - rendered_z) < depth_tolerance_m) {
          ++c.r1;
        } else {
          ++c.r2;
        }
      } else if (rendered) {
        ++c.r3;
      } else if (observed) {
        ++c.r4;
      }
    }
  }
  const int64_t scale = static_cast<int64_t>(stride) * stride;
  c.r1 *= scale;
  c.r2 *= scale;
  c.r3 *= scale;
  c.r4 *= scale;
  *counts = c;
  return Status::Ok();
}

std::string FormatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f", value);
  return buffer;
}

}  // namespace

Status CountRegions(const LabelImage& observed_mask, const FloatImage& observed_depth_m,
                    const FloatImage& rendered_depth_m, const LabelImage& rendered_silhouette,
                    double depth_tolerance_m, RegionCounts* counts, int stride) {
  return CountRegionsImpl(observed_mask, observed_depth_m, 1.0, rendered_depth_m,
                          rendered_silhouette, depth_tolerance_m, counts, stride);
}

Status CountRegions(const LabelImage& observed_mask, const DepthImage& observed_depth_mm,
                    const FloatImage& rendered_depth_m, const LabelImage& rendered_silhouette,
                    double depth_tolerance_m, RegionCounts* counts, int stride) {
  return CountRegionsImpl(observed_mask, observed_depth_mm, 0.001, rendered_depth_m,
                          rendered_silhouette, depth_tolerance_m, counts, stride);
}

FailureDetector::FailureDetector(FailureDetectorOptions options) : options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

FailureReport FailureDetector::Decide(const std::vector<RegionCounts>& cameras) const {
  FailureReport report;
  report.cameras = cameras;
  int informative = 0;
  int below = 0;
  std::string first_below;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].total() < options_.min_pixels) continue;
    ++informative;
    const double ratio = cameras[i].effective_ratio();
    if (ratio < options_.min_effective_ratio) {
      if (below == 0) {
        first_below = "camera " + std::to_string(i) + ": effective ratio " + FormatNumber(ratio) +
                      " < " + FormatNumber(options_.min_effective_ratio);
      }
      ++below;
    }
  }
  if (informative == 0) {
    report.failed = true;
    report.reason = "no camera sees the body (fewer than " + std::to_string(options_.min_pixels) +
                    " observed or rendered pixels in each)";
  } else if (options_.camera_rule == CameraRule::kAny ? below > 0 : below == informative) {
    report.failed = true;
    report.reason = first_below;
    if (below > 1) report.reason += " (and " + std::to_string(below - 1) + " more)";
  }
  return report;
}

FailureReport FailureDetector::Decide(const std::vector<RegionCounts>& cameras,
                                      const Skeleton& skeleton, const BodyPose& pose) const {
  FailureReport report = Decide(cameras);
  if (!options_.check_joint_limits || skeleton.WithinLimits(pose, options_.joint_limit_tolerance)) {
    return report;
  }
  // Name the first DoF that is out (WithinLimits says only whether one is).
  std::string limit = "pose outside the joint limits";
  for (int i = 0; i < kNumBodyDofs && i < static_cast<int>(skeleton.dofs().size()); ++i) {
    const Dof& dof = skeleton.dof(i);
    const double q = pose[i];
    if (!std::isfinite(q) || q < dof.lower - options_.joint_limit_tolerance ||
        q > dof.upper + options_.joint_limit_tolerance) {
      limit = dof.name + " = " + FormatNumber(q) + " outside [" + FormatNumber(dof.lower) + ", " +
              FormatNumber(dof.upper) + "]";
      break;
    }
  }
  report.reason = report.failed ? report.reason + "; " + limit : limit;
  report.failed = true;
  return report;
}

}  // namespace mocap
