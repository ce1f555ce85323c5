// Speed of per-pixel part classification (detection/part_forest.h) on held-out synthetic Kinect v1
// images. Needs a trained forest: MOCAP_FOREST=FILE part_forest_bench (docs/detection.md).
#include <cstdlib>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "mocap/detection/part_forest.h"
#include "mocap/render/renderer.h"
#include "mocap/synth/part_training_data.h"

namespace mocap {
namespace {

struct Frames {
  PartForest forest;
  std::vector<FloatImage> depth;
  std::vector<LabelImage> foreground;
  double foreground_pixels = 0;
  bool ok = false;
};

const Frames& GetFrames() {
  static const Frames frames = [] {
    Frames f;
    const char* path = std::getenv("MOCAP_FOREST");
    if (path == nullptr || !f.forest.Read(path).ok()) return f;
    PartTrainingDataOptions options;
    options.num_shapes = 2;
    std::unique_ptr<PartTrainingData> data;
    if (!PartTrainingData::Create(options, &data).ok()) return f;
    for (int i = 0; i < 16; ++i) {
      FloatImage depth;
      LabelImage labels, fg;
      data->Generate((uint64_t{1} << 41) + i, &depth, &labels);
      fg.Resize(labels.width(), labels.height());
      for (size_t p = 0; p < labels.size(); ++p) {
        fg.data()[p] = labels.data()[p] != kNoPart;
        f.foreground_pixels += fg.data()[p];
      }
      f.depth.push_back(std::move(depth));
      f.foreground.push_back(std::move(fg));
    }
    f.foreground_pixels /= f.depth.size();
    f.ok = true;
    return f;
  }();
  return frames;
}

void BM_ClassifyPixels(benchmark::State& state) {
  const Frames& f = GetFrames();
  if (!f.ok) {
    state.SkipWithError("set MOCAP_FOREST to a forest file written by mocap-train-detector");
    return;
  }
  const int stride = static_cast<int>(state.range(0));
  PartClassifier classifier(&f.forest);
  LabelImage labels;
  size_t i = 0;
  for (auto _ : state) {
    classifier.ClassifyPixels(f.depth[i], f.foreground[i], stride, &labels);
    benchmark::DoNotOptimize(labels.data());
    i = (i + 1) % f.depth.size();
  }
  state.counters["fg_pixels"] = f.foreground_pixels;
  state.counters["trees"] = f.forest.num_trees();
  state.counters["ns_per_pixel_tree"] = benchmark::Counter(
      f.foreground_pixels / (stride * stride) * f.forest.num_trees(),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ClassifyPixels)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mocap

BENCHMARK_MAIN();
