#pragma once

// Edge-preserving temporal denoising of depth images (docs/preprocessing.md).

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

// Axial depth noise of a Kinect v1 at depth z (metres): 0.0012 + 0.0019 (z - 0.4)^2 (Nguyen,
// Izadi, Lovell 2012; DESIGN.md §8). Used to scale thresholds with depth.
inline double KinectAxialNoiseSigma(double z) {
  const double d = z - 0.4;
  return 0.0012 + 0.0019 * d * d;
}

struct TemporalFilterOptions {
  // A pixel is averaged with its history while the new measurement stays within
  // max(min_threshold_m, sigma_factor * KinectAxialNoiseSigma(z)) of the filtered depth; a
  // larger change restarts the pixel's history, so moving edges are not smeared.
  double min_threshold_m = 0.01;
  double sigma_factor = 3.0;
  // Running mean over at most this many frames; beyond, an exponential average with weight
  // 1 / max_frames (so a surface that creeps slowly lags by at most ~ a threshold).
  int max_frames = 8;

  Status Validate() const;
};

// Per-pixel running mean over the frames in which the pixel's depth stayed put. A pixel with no
// measurement (0) gives 0 and forgets its history: no depth is ever invented.
class TemporalFilter {
 public:
  explicit TemporalFilter(TemporalFilterOptions options = {});

  // Forgets every pixel's history (e.g. after a jump in the sequence).
  void Reset();

  // Filters one frame of depth in metres (0 = none) into *filtered (resized; may not alias
  // depth). The first frame, and the first after a size change, pass through unchanged.
  void Apply(const FloatImage& depth, FloatImage* filtered);

  // The same inside `region` (pixels, both corners inclusive, clipped to the image; empty = the
  // whole image); outside it the depth is passed through unfiltered and the history forgotten,
  // so a later, larger region never averages with a stale mean.
  void Apply(const FloatImage& depth, const Eigen::AlignedBox2i& region, FloatImage* filtered);

  const TemporalFilterOptions& options() const { return options_; }

 private:
  // Filters pixels [begin, end) of the flat image.
  void FilterSpan(const float* in, size_t begin, size_t end, float* out);
  // Passes pixels [begin, end) through and forgets their history.
  void PassSpan(const float* in, size_t begin, size_t end, float* out);

  TemporalFilterOptions options_;
  std::vector<float> inverse_count_;  // 1 / c for the running means
  FloatImage mean_;                   // filtered depth of the previous frame
  Image<uint16_t> count_;             // frames in the running mean, capped at max_frames
};

}  // namespace mocap
