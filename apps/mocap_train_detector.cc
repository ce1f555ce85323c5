// mocap-train-detector: trains the per-pixel body-part forest of detection/part_forest.h on
// synthetic Kinect v1 images of the generated body (docs/detection.md) and reports its accuracy on
// held-out images.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "app_util.h"
#include "mocap/detection/part_forest.h"
#include "mocap/render/renderer.h"
#include "mocap/synth/part_training_data.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocap;
  InitTool(argv[0]);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines show up at once, also in a log
  const std::string tool = "mocap-train-detector";
  CLI::App app{
      "Trains the body-part decision forest on synthetic depth images (random body shapes, "
      "poses and camera placements, Kinect v1 noise) and reports the held-out accuracy.",
      tool};
  std::string out;
  int images = 2000, test_images = 0, threads = 0;
  std::string motion_dir = "auto";
  bool no_noise = false;
  PartForestOptions forest_options;
  PartTrainingDataOptions data_options;
  app.add_option("--out", out, "output forest file")->required();
  app.add_option("--images", images, "training images")
      ->check(PositiveInt())
      ->capture_default_str();
  app.add_option("--test-images", test_images, "held-out images (0 = images / 10, at least 10)")
      ->check(NonNegativeInt());
  app.add_option("--trees", forest_options.num_trees, "trees")->capture_default_str();
  app.add_option("--depth", forest_options.max_depth, "maximum tree depth")->capture_default_str();
  app.add_option("--features", forest_options.candidate_features, "candidate features per node")
      ->capture_default_str();
  app.add_option("--thresholds", forest_options.candidate_thresholds,
                 "candidate thresholds per feature")
      ->capture_default_str();
  app.add_option("--pixels", forest_options.pixels_per_image, "training pixels per image")
      ->capture_default_str();
  app.add_option("--min-leaf", forest_options.min_samples_leaf, "minimum samples per leaf")
      ->capture_default_str();
  app.add_option("--max-offset", forest_options.max_offset, "offset range (pixel-metres)")
      ->capture_default_str();
  app.add_option("--shapes", data_options.num_shapes, "distinct random body shapes")
      ->capture_default_str();
  app.add_option("--motion-dir", motion_dir,
                 "folder of .bvh clips to add to the built-in motions ('auto' = "
                 "../shared/data/motion/cmu when present, 'none')")
      ->capture_default_str();
  app.add_flag("--no-noise", no_noise, "train on the ideal depth (no Kinect noise)");
  app.add_option("--seed", forest_options.seed, "random seed (images and forest)")
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(ThreadCount());
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  forest_options.threads = threads;
  Status status = forest_options.Validate();
  if (!status.ok()) return ReportStatus(tool, status);
  // Fail now rather than after the training.
  const Status output = CheckOutput(out, PartForestFileKind());  // before hours of training
  if (!output.ok()) return ReportStatus(tool, output);
  std::unique_ptr<tbb::global_control> parallelism;
  if (threads > 0)
    parallelism = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, threads);
  if (motion_dir == "auto") {
    const std::string shared = "../shared/data/motion/cmu";
    motion_dir = std::filesystem::is_directory(shared) ? shared : "";
  } else if (motion_dir == "none") {
    motion_dir.clear();
  }
  data_options.motion_dir = motion_dir;
  data_options.kinect_noise = !no_noise;
  data_options.seed = forest_options.seed;
  if (test_images == 0) test_images = std::max(10, images / 10);

  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<PartTrainingData> data;
  status = PartTrainingData::Create(data_options, &data);
  if (!status.ok()) return ReportStatus(tool, status);
  std::printf("%d body shapes, %zu motions (%s), %.1f s\n", data->num_shapes(),
              data->motion_names().size(),
              motion_dir.empty() ? "built-in only" : motion_dir.c_str(), Seconds(start));

  PartForestTrainer trainer(forest_options);
  FloatImage depth;
  LabelImage labels;
  auto generating = std::chrono::steady_clock::now();
  {
    ProgressLine progress(tool, "images", images, quiet);
    progress.Stage("generating", "images", images);
    for (int i = 0; i < images; ++i) {
      data->Generate(static_cast<uint64_t>(i), &depth, &labels);
      status = trainer.AddImage(depth, labels);
      if (!status.ok()) return ReportStatus(tool, status);
      progress.Update(i + 1);
    }
    progress.Finish("");
  }
  std::printf("%d training images, %lld samples, %.1f s\n", trainer.num_images(),
              static_cast<long long>(trainer.num_samples()), Seconds(generating));

  auto training = std::chrono::steady_clock::now();
  PartForest forest;
  status = trainer.Train(&forest, [&](int done, int total) {
    std::printf("tree %d/%d trained, %.1f s\n", done, total, Seconds(training));
  });
  if (!status.ok()) return ReportStatus(tool, status);
  for (int t = 0; t < forest.num_trees(); ++t)
    std::printf("tree %d: %zu nodes, %d leaves, depth %d\n", t, forest.tree(t).nodes.size(),
                forest.tree(t).num_leaves(), forest.tree(t).Depth());
  status = CheckOutput(out, PartForestFileKind());
  if (status.ok()) status = forest.Write(out);
  if (!status.ok()) return ReportStatus(tool, status);

  // Held-out images: indices far from the training ones (image i depends only on seed and i).
  constexpr uint64_t kTestBase = uint64_t{1} << 40;
  std::vector<int64_t> confusion;
  LabelImage foreground, predicted;
  PartClassifier classifier(&forest);
  double classify_seconds = 0;
  int64_t classified = 0;
  ProgressLine testing(tool, "images", test_images, quiet);
  testing.Stage("held-out", "images", test_images);
  for (int i = 0; i < test_images; ++i) {
    data->Generate(kTestBase + i, &depth, &labels);
    foreground.Resize(labels.width(), labels.height());
    for (size_t p = 0; p < labels.size(); ++p) foreground.data()[p] = labels.data()[p] != kNoPart;
    const auto t0 = std::chrono::steady_clock::now();
    classifier.ClassifyPixels(depth, foreground, 1, &predicted);
    classify_seconds += Seconds(t0);
    PartAccuracy(labels, predicted, &confusion);
    testing.Update(i + 1);
  }
  testing.Finish("");
  int64_t right = 0, largest = 0;
  std::printf("held-out per part (recall):");
  for (int t = 0; t < kNumParts; ++t) {
    int64_t row = 0;
    for (int p = 0; p < kNumParts; ++p) row += confusion[t * kNumParts + p];
    right += confusion[t * kNumParts + t];
    classified += row;
    largest = std::max(largest, row);
    std::printf(" %s %.2f", PartName(PartFromIndex(t)),
                row > 0 ? static_cast<double>(confusion[t * kNumParts + t]) / row : 0.0);
  }
  std::printf(
      "\nheld-out accuracy %.4f over %d images (%lld pixels); classification %.2f ms per "
      "image (%.0f foreground pixels), one thread\n",
      classified > 0 ? static_cast<double>(right) / classified : 0.0, test_images,
      static_cast<long long>(classified), 1000.0 * classify_seconds / test_images,
      static_cast<double>(classified) / test_images);
  std::printf("(always answering the most frequent part would score %.4f)\n",
              classified > 0 ? static_cast<double>(largest) / classified : 0.0);
  std::printf("wrote %s (%lld nodes), %.1f s in all\n", out.c_str(),
              static_cast<long long>(forest.num_nodes()), Seconds(start));
  return kExitOk;
}
