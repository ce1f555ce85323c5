#pragma once

// Tracking failure detection (DESIGN.md §1, item 4): the effective ratio of rendered against
// observed pixels per camera, and the anatomical joint limits.

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/body/skeleton.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

// Pixel counts of one camera. A pixel is "observed" when the observed foreground mask is set
// and the observed depth is valid, "rendered" when the rendered silhouette is set (or, without
// a silhouette, the rendered depth is > 0).
struct RegionCounts {
  int64_t r1 = 0;  // observed and rendered, |observed - rendered depth| < tolerance (5 cm)
  int64_t r2 = 0;  // observed and rendered, difference >= tolerance
  int64_t r3 = 0;  // rendered only
  int64_t r4 = 0;  // observed only

  int64_t total() const { return r1 + r2 + r3 + r4; }
  // R1 / (R1 + R2 + R3 + R4); 0 when no pixel is observed or rendered.
  double effective_ratio() const {
    return total() > 0 ? static_cast<double>(r1) / static_cast<double>(total()) : 0.0;
  }
};

enum class CameraRule {
  kAny,  // failure when any camera that sees the body is below the threshold (the default)
  kAll,  // failure only when every camera that sees the body is below it
};

struct FailureDetectorOptions {
  // Depth agreement of region 1 (the paper's 5 cm).
  double depth_tolerance_m = 0.05;
  // Failure below this effective ratio (the paper's 15 %).
  double min_effective_ratio = 0.15;
  // How the per-camera verdicts combine. kAny: a wrong pose shows in the camera that sees it
  // wrong, and the other camera may simply not see the wrong part (docs/metrics.md).
  CameraRule camera_rule = CameraRule::kAny;
  // A camera with fewer observed-or-rendered pixels than this carries no evidence (the person
  // is out of its view and the model renders outside it too) and is left out of the decision.
  // When every camera is left out, tracking has failed (the body is lost).
  int64_t min_pixels = 100;
  // Check Skeleton::WithinLimits on the pose, with this tolerance (radians / metres).
  bool check_joint_limits = true;
  double joint_limit_tolerance = 1e-6;

  Status Validate() const;
};

struct FailureReport {
  std::vector<RegionCounts> cameras;
  bool failed = false;
  // Why it failed, one line ("camera 1: effective ratio 0.08 < 0.15",
  // "left_knee_flexion = 2.9 outside [0, 2.6]"); "" when it did not.
  std::string reason;
};

// Counts the four regions of one camera. Images must have the same size (an error otherwise);
// `rendered_silhouette` may be empty (then the rendered depth alone decides). Observed depth in
// metres (0 = none) or, in the overload, uint16 millimetres as the sensor gives it. Rendered
// depth is RenderMaps::depth (metres along z, 0 = none) and the silhouette RenderMaps::silhouette.
// With `stride` > 1 only pixels whose x and y are multiples of it are compared (maps rendered at
// that stride) and each counts for stride^2 pixels, so the counts keep their scale.
Status CountRegions(const LabelImage& observed_mask, const FloatImage& observed_depth_m,
                    const FloatImage& rendered_depth_m, const LabelImage& rendered_silhouette,
                    double depth_tolerance_m, RegionCounts* counts, int stride = 1);
Status CountRegions(const LabelImage& observed_mask, const DepthImage& observed_depth_mm,
                    const FloatImage& rendered_depth_m, const LabelImage& rendered_silhouette,
                    double depth_tolerance_m, RegionCounts* counts, int stride = 1);

class FailureDetector {
 public:
  explicit FailureDetector(FailureDetectorOptions options = {});
  const FailureDetectorOptions& options() const { return options_; }

  // The decision from per-camera counts (CountRegions with options().depth_tolerance_m) alone.
  FailureReport Decide(const std::vector<RegionCounts>& cameras) const;
  // The same plus the joint limits of `pose` (when options().check_joint_limits).
  FailureReport Decide(const std::vector<RegionCounts>& cameras, const Skeleton& skeleton,
                       const BodyPose& pose) const;

 private:
  FailureDetectorOptions options_;
};

}  // namespace mocap
