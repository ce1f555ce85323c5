#include "mocap/geometry/morphology.h"

#include <algorithm>

#include <glog/logging.h>

namespace mocap {

void SquareDilation::Apply(const LabelImage& mask, int radius, LabelImage* out) {
  CHECK_GE(radius, 0);
  CHECK(out != &mask);
  const int w = mask.width(), h = mask.height();
  const int r = radius;
  rows_.ResizeKeep(w, h);
  out->ResizeKeep(w, h);
  // Horizontal pass: a running count of set pixels in [x - r, x + r].
  for (int y = 0; y < h; ++y) {
    const uint8_t* in = mask.row(y);
    uint8_t* row = rows_.row(y);
    int count = 0;
    for (int x = 0; x < std::min(r, w); ++x) count += in[x] != 0;
    for (int x = 0; x < w; ++x) {
      if (x + r < w) count += in[x + r] != 0;
      if (x - r - 1 >= 0) count -= in[x - r - 1] != 0;
      row[x] = count > 0 ? 1 : 0;
    }
  }
  // Vertical pass row by row (cache friendly): a running count per column.
  column_count_.assign(w, 0);
  for (int y = 0; y < std::min(r, h); ++y) {
    const uint8_t* in = rows_.row(y);
    for (int x = 0; x < w; ++x) column_count_[x] += in[x];
  }
  for (int y = 0; y < h; ++y) {
    if (y + r < h) {
      const uint8_t* in = rows_.row(y + r);
      for (int x = 0; x < w; ++x) column_count_[x] += in[x];
    }
    if (y - r - 1 >= 0) {
      const uint8_t* in = rows_.row(y - r - 1);
      for (int x = 0; x < w; ++x) column_count_[x] -= in[x];
    }
    uint8_t* row = out->row(y);
    for (int x = 0; x < w; ++x) row[x] = column_count_[x] > 0 ? 1 : 0;
  }
}

}  // namespace mocap
