#pragma once

// Binary image morphology without OpenCV in the hot paths (the tracker's background clearing,
// the sensor model's edge band).

#include <vector>

#include "mocap/core/image.h"

namespace mocap {

// Square dilation of a binary mask (non-zero = set) by `radius` pixels, a (2 radius + 1)^2
// window, as two sliding-window passes (O(pixels) whatever the radius). Keeps its scratch
// between calls: no allocation once the image size is known.
class SquareDilation {
 public:
  void Apply(const LabelImage& mask, int radius, LabelImage* out);

 private:
  LabelImage rows_;                // horizontal pass
  std::vector<int> column_count_;  // set pixels per column in the vertical window
};

}  // namespace mocap
