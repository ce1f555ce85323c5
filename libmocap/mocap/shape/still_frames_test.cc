#include "mocap/shape/still_frames.h"

#include <random>

#include <gtest/gtest.h>

namespace mocap {
namespace {

// Scores as the scan-pose motion gives them: the noise floor while the subject stands, then a
// rise as the turn speeds up; single noise spikes and one frame missing in a camera.
TEST(StillFramesTest, LongestRunOfQuietFrames) {
  std::mt19937 random(4);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::vector<double> scores;
  for (int t = 0; t < 120; ++t) {
    const double motion = t < 60 ? 0.0 : 0.002 * (t - 60) * (t - 60) / 10.0;
    scores.push_back(0.085 + noise(random) + motion);
  }
  scores[20] = 0.2;  // a spike: removed by the running median
  StillFrameOptions options;
  int begin = -1, end = -1;
  ASSERT_TRUE(LongestStillRun(scores, options, &begin, &end).ok());
  EXPECT_EQ(begin, 0);
  EXPECT_GE(end, 55);
  EXPECT_LE(end, 70);

  scores[30] = -1.0;  // frame 30 missing in a camera: the run is cut there
  ASSERT_TRUE(LongestStillRun(scores, options, &begin, &end).ok());
  EXPECT_EQ(begin, 31);
  EXPECT_GE(end, 55);

  // Moving all the time except a few frames: no run long enough.
  std::vector<double> moving;
  for (int t = 0; t < 50; ++t) moving.push_back(t % 4 == 0 ? 0.08 : 0.3);
  const Status status = LongestStillRun(moving, options, &begin, &end);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("still frames"), std::string::npos) << status.message();
  EXPECT_FALSE(LongestStillRun({}, options, &begin, &end).ok());
}

TEST(StillFramesTest, DepthChangeScoreCountsChangedPersonPixels) {
  DepthImage a(64, 48, 2500), b(64, 48, 2500);
  LabelImage person(64, 48, 1);
  StillFrameOptions options;
  options.stride = 1;
  EXPECT_EQ(DepthChangeScore(a, b, person, options), 0.0);
  // Noise-sized differences do not count; a 10 cm step over a quarter of the image does.
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) b(x, y) = static_cast<uint16_t>(2500 + ((x + y) % 2 ? 10 : -10));
  }
  EXPECT_EQ(DepthChangeScore(a, b, person, options), 0.0);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 32; ++x) b(x, y) = 2400;
  }
  EXPECT_NEAR(DepthChangeScore(a, b, person, options), 0.25, 1e-9);
  // A pixel the person left (no depth any more) changed too; pixels outside the person do not
  // count at all.
  b(40, 40) = 0;
  person(0, 0) = 0;
  EXPECT_NEAR(DepthChangeScore(a, b, person, options), (24.0 * 32 - 1 + 1) / (64 * 48 - 1), 1e-9);
}

}  // namespace
}  // namespace mocap
