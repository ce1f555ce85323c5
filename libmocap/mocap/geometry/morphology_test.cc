// Square dilation against its definition: a pixel is set when any pixel of its window is.
#include "mocap/geometry/morphology.h"

#include <random>

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(MorphologyTest, SquareDilationMatchesTheDefinition) {
  std::mt19937 rng(5);
  LabelImage mask(37, 23, 0);
  for (int i = 0; i < 12; ++i) mask(rng() % 37, rng() % 23) = static_cast<uint8_t>(1 + rng() % 3);
  SquareDilation dilation;
  for (int radius : {0, 1, 2, 5, 40}) {
    LabelImage out;
    dilation.Apply(mask, radius, &out);
    ASSERT_EQ(out.width(), 37);
    for (int y = 0; y < 23; ++y) {
      for (int x = 0; x < 37; ++x) {
        bool any = false;
        for (int v = y - radius; v <= y + radius; ++v) {
          for (int u = x - radius; u <= x + radius; ++u)
            any = any || (mask.Contains(u, v) && mask(u, v));
        }
        ASSERT_EQ(out(x, y), any ? 1 : 0) << "radius " << radius << " at " << x << "," << y;
      }
    }
  }
}

}  // namespace
}  // namespace mocap
