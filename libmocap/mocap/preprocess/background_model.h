#pragma once

// A depth background learned from the scene itself, without masks (docs/preprocessing.md).

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

struct BackgroundModelOptions {
  // Frames kept for learning; further AddFrame() calls are ignored. Subsample a long sequence
  // evenly (every k-th frame) so that the person has moved between the kept frames.
  int max_frames = 64;
  // A depth is "stable" at a pixel when at least this many kept frames saw it (within the
  // tolerance below). Rejects single-frame outliers such as flying pixels behind edges. Capped
  // at the number of frames added.
  int min_support = 3;
  // Samples within tolerance_m + relative_tolerance * z of each other count as the same surface.
  double tolerance_m = 0.02;
  double relative_tolerance = 0.01;

  Status Validate() const;
};

// "Background = the farthest stable depth seen at a pixel": while the person moves through the
// scene, every pixel of the floor and the walls is seen in some frames, and nothing static is
// ever behind it. A pixel the person covers in (nearly) every kept frame gets the person's depth,
// so learn over frames in which the person moves, or over an empty scene.
class BackgroundModel {
 public:
  explicit BackgroundModel(BackgroundModelOptions options = {});

  // Adds a depth frame (uint16 millimetres, 0 = none). The first frame fixes the size; a frame
  // of another size is an error. Frames beyond max_frames are ignored (ok).
  Status AddFrame(const DepthImage& depth_mm);
  int num_frames() const { return num_frames_; }
  int width() const { return width_; }
  int height() const { return height_; }

  // Per pixel the farthest depth (metres) seen in at least min(min_support, num_frames())
  // frames, the mean of those samples; 0 where no depth is stable. Empty with no frames.
  void Build(FloatImage* background_m) const;

 private:
  BackgroundModelOptions options_;
  int width_ = 0;
  int height_ = 0;
  int num_frames_ = 0;
  std::vector<uint16_t> frames_;  // num_frames_ images of width_ * height_, frame after frame
};

}  // namespace mocap
