#include "mocap/synth/part_training_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "mocap/render/renderer.h"

namespace mocap {
namespace {

PartTrainingDataOptions SmallOptions() {
  PartTrainingDataOptions o;
  o.num_shapes = 2;
  o.body_vertices = 6000;  // coarser meshes do not always close (template_body.h)
  o.motions = {"builtin:wave", "builtin:squat-stand"};
  o.seed = 5;
  return o;
}

struct Generated {
  FloatImage depth;
  LabelImage labels;
  PartTrainingSampleInfo info;
};

Generated Make(PartTrainingData* data, uint64_t index) {
  Generated g;
  data->Generate(index, &g.depth, &g.labels, &g.info);
  return g;
}

// Built once for the tests that only read it.
PartTrainingData* SharedData() {
  static std::unique_ptr<PartTrainingData> data = [] {
    std::unique_ptr<PartTrainingData> d;
    const Status status = PartTrainingData::Create(SmallOptions(), &d);
    CHECK(status.ok()) << status.message();
    return d;
  }();
  return data.get();
}

bool Same(const Generated& a, const Generated& b) {
  return std::equal(a.depth.data(), a.depth.data() + a.depth.size(), b.depth.data()) &&
         std::equal(a.labels.data(), a.labels.data() + a.labels.size(), b.labels.data());
}

TEST(PartTrainingDataTest, ImagesAreReproducibleAndVaried) {
  PartTrainingData* data = SharedData();
  std::unique_ptr<PartTrainingData> again;
  ASSERT_TRUE(PartTrainingData::Create(SmallOptions(), &again).ok());
  EXPECT_EQ(data->num_shapes(), 2);
  EXPECT_EQ(data->motion_names().size(), 2u);
  EXPECT_NE(data->shape(1).ToString(), data->shape(0).ToString());
  const Generated a = Make(data, 3), b = Make(data, 4);
  // The same index from another object, and after other images, is the same image.
  Make(again.get(), 9);
  EXPECT_TRUE(Same(a, Make(again.get(), 3)));
  EXPECT_FALSE(Same(a, b));
}

TEST(PartTrainingDataTest, LabelsMatchTheNoisyDepthAndCamerasStayInRange) {
  PartTrainingData* data = SharedData();
  const PartTrainingDataOptions o = SmallOptions();
  std::array<int, kNumParts> seen{};
  for (uint64_t i = 0; i < 12; ++i) {
    const Generated g = Make(data, i);
    const Eigen::Vector3d eye = g.info.camera.world_from_camera.translation();
    EXPECT_GE(eye.y(), o.min_camera_height - 1e-9);
    EXPECT_LE(eye.y(), o.max_camera_height + 1e-9);
    int foreground = 0, off_grid = 0;
    for (size_t p = 0; p < g.labels.size(); ++p) {
      const uint8_t l = g.labels.data()[p];
      const float d = g.depth.data()[p];
      if (l == kNoPart) continue;
      ASSERT_LT(l, kNumParts);
      ASSERT_GT(d, 0.0f);  // a label only where the sensor measured something
      ++seen[l];
      ++foreground;
      // Kinect noise: depths are whole millimetres, most of them off the ideal render's.
      off_grid += std::abs(d * 1000.0f - std::round(d * 1000.0f)) > 1e-2f;
      EXPECT_GT(d, 0.5f);
      EXPECT_LT(d, 4.5f);
    }
    EXPECT_GT(foreground, 1000) << "image " << i;
    EXPECT_EQ(off_grid, 0);
  }
  // Across a dozen views every part shows up somewhere.
  for (int k = 0; k < kNumParts; ++k) EXPECT_GT(seen[k], 0) << PartName(PartFromIndex(k));
}

TEST(PartTrainingDataTest, NoiseChangesTheDepth) {
  PartTrainingDataOptions o = SmallOptions();
  o.num_shapes = 1;
  std::unique_ptr<PartTrainingData> noisy, ideal;
  ASSERT_TRUE(PartTrainingData::Create(o, &noisy).ok());
  o.kinect_noise = false;
  ASSERT_TRUE(PartTrainingData::Create(o, &ideal).ok());
  const Generated a = Make(noisy.get(), 2), b = Make(ideal.get(), 2);
  int both = 0, differ = 0, only_ideal = 0;
  for (size_t p = 0; p < a.depth.size(); ++p) {
    if (b.labels.data()[p] == kNoPart) continue;
    if (a.labels.data()[p] == kNoPart) {
      ++only_ideal;
      continue;
    }
    ++both;
    differ += std::abs(a.depth.data()[p] - b.depth.data()[p]) > 0.0015f;
  }
  ASSERT_GT(both, 1000);
  EXPECT_GT(differ, both / 10);  // axial noise and quantisation
  EXPECT_GT(only_ideal, 0);      // dropouts (shadows, holes, edges)
}

TEST(PartTrainingDataTest, BadOptionsAreErrors) {
  PartTrainingDataOptions o = SmallOptions();
  o.min_distance = 5;
  std::unique_ptr<PartTrainingData> data;
  EXPECT_FALSE(PartTrainingData::Create(o, &data).ok());
  o = SmallOptions();
  o.motion_dir = "/nonexistent/clips";
  const Status status = PartTrainingData::Create(o, &data);
  EXPECT_NE(status.message().find("/nonexistent/clips"), std::string::npos);
  o = SmallOptions();
  o.motions = {"builtin:no-such-motion"};
  EXPECT_FALSE(PartTrainingData::Create(o, &data).ok());
  EXPECT_EQ(data, nullptr);
}

}  // namespace
}  // namespace mocap
