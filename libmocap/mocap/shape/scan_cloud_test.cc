#include "mocap/shape/scan_cloud.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mocap {
namespace {

// The per-pixel robust mean: outliers far from the median are dropped, a pixel seen in fewer
// than half the frames has no depth.
TEST(ScanCloudTest, AverageDepthsIsARobustMean) {
  const uint16_t values[6] = {2000, 2012, 1990, 2006, 3000, 0};
  std::vector<DepthImage> frames;
  for (uint16_t v : values) {
    DepthImage frame(4, 3, 1500);
    frame(1, 1) = v;
    frame(2, 1) = 0;                             // seen in no frame
    frame(3, 2) = frames.size() < 2 ? 1800 : 0;  // in 2 of 6 frames
    frames.push_back(frame);
  }
  DepthImage average;
  AverageDepths(frames, ScanCloudOptions(), &average);
  EXPECT_EQ(average(0, 0), 1500);
  EXPECT_EQ(average(1, 1), 2002);  // (2000 + 2012 + 1990 + 2006) / 4; 3000 is an outlier
  EXPECT_EQ(average(2, 1), 0);
  EXPECT_EQ(average(3, 2), 0);
}

}  // namespace
}  // namespace mocap
