#include "mocap/detection/part_forest.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct View {
  FloatImage depth;
  LabelImage labels;
  LabelImage foreground;
};

LabelImage ForegroundOf(const LabelImage& labels) {
  LabelImage fg(labels.width(), labels.height(), 0);
  for (size_t i = 0; i < labels.size(); ++i) fg.data()[i] = labels.data()[i] != kNoPart;
  return fg;
}

// Renders of the default body (a coarse mesh, which builds fast) in poses of the built-in motions,
// seen from around it at 1.8 - 3.2 m, at half the Kinect's resolution. No sensor noise: the
// forest's machinery is under test here, not its robustness.
class PartForestTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TemplateBodyOptions body_options;
    body_options.target_vertices =
        6000;  // quicker than the default 12000; coarser meshes may not close
    ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body_).ok());
    renderer_ = new Renderer;
    renderer_->AddMesh(body_.rest_vertices, body_.triangles, MeshKind::kDynamic, &body_.labels);
    renderer_->Commit();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const std::vector<std::string> names = BuiltinMotionNames();
    for (int i = 0; i < 48; ++i) {
      Motion motion;
      ASSERT_TRUE(MakeBuiltinMotion(names[i % names.size()], body_.skeleton, &motion).ok());
      const BodyPose pose = motion.poses[(i * 37) % motion.num_frames()];
      const double azimuth = 2 * kPi * unit(rng), distance = 1.8 + 1.4 * unit(rng);
      const Eigen::Vector3d centre(pose[0], 1.0, pose[2]);
      const Eigen::Vector3d eye =
          centre + Eigen::Vector3d(distance * std::sin(azimuth), 0.3 * unit(rng),
                                   distance * std::cos(azimuth));
      (i < 40 ? train_ : test_).push_back(RenderView(pose, eye, centre));
    }
  }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }

  static View RenderView(
      const BodyPose& pose, const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
      const CameraIntrinsics& intrinsics = CameraIntrinsics::KinectV1().Scaled(0.5)) {
    PosedSkeleton posed;
    posed.Compute(body_.skeleton, pose);
    Eigen::Matrix3Xd vertices;
    SkinVertices(body_, posed, &vertices);
    renderer_->UpdateVertices(0, vertices);
    renderer_->Commit();
    Camera camera;
    camera.intrinsics = intrinsics;
    camera.world_from_camera = MakeLookAtCamera(eye, target);
    RenderOptions options;
    options.output_triangles = false;
    RenderMaps maps;
    renderer_->Render(camera, options, &maps);
    View view;
    view.depth = maps.depth;
    view.labels = maps.part;
    view.foreground = ForegroundOf(maps.part);
    return view;
  }

  static PartForestOptions TinyOptions() {
    PartForestOptions o;
    o.num_trees = 2;
    o.max_depth = 14;
    o.candidate_features = 80;
    o.candidate_thresholds = 12;
    o.min_samples_leaf = 5;
    o.max_offset = 100;  // pixel-metres at half resolution (f = 290 px): 0.34 m
    o.pixels_per_image = 600;
    o.seed = 3;
    return o;
  }

  static PartForest Train(const PartForestOptions& options) {
    PartForestTrainer trainer(options);
    for (const View& v : train_) EXPECT_TRUE(trainer.AddImage(v.depth, v.labels).ok());
    PartForest forest;
    EXPECT_TRUE(trainer.Train(&forest).ok());
    return forest;
  }

  static const PartForest& TinyForest() {
    static const PartForest forest = Train(TinyOptions());
    return forest;
  }

  static BodyModel body_;
  static Renderer* renderer_;
  static std::vector<View> train_, test_;
};

BodyModel PartForestTest::body_;
Renderer* PartForestTest::renderer_ = nullptr;
std::vector<View> PartForestTest::train_, PartForestTest::test_;

TEST_F(PartForestTest, LearnsThePartsOfHeldOutViews) {
  const PartForest& forest = TinyForest();
  ASSERT_EQ(forest.num_trees(), 2);
  EXPECT_LE(forest.tree(0).Depth(), 14);
  std::vector<int64_t> confusion;
  std::array<int64_t, kNumParts> truth_counts{};
  LabelImage predicted;
  for (const View& v : test_) {
    forest.ClassifyPixels(v.depth, v.foreground, 1, &predicted);
    for (size_t i = 0; i < v.labels.size(); ++i) {
      // Every foreground pixel gets a part, every other pixel none.
      ASSERT_EQ(predicted.data()[i] == kNoPart, v.labels.data()[i] == kNoPart);
      if (v.labels.data()[i] != kNoPart) ++truth_counts[v.labels.data()[i]];
    }
    PartAccuracy(v.labels, predicted, &confusion);
  }
  int64_t right = 0, total = 0;
  for (int t = 0; t < kNumParts; ++t)
    for (int p = 0; p < kNumParts; ++p) {
      total += confusion[t * kNumParts + p];
      if (t == p) right += confusion[t * kNumParts + p];
    }
  const double accuracy = static_cast<double>(right) / total;
  const double majority =
      static_cast<double>(*std::max_element(truth_counts.begin(), truth_counts.end())) / total;
  std::printf("held-out accuracy %.3f (majority class %.3f, %lld pixels, %lld nodes)\n", accuracy,
              majority, static_cast<long long>(total), static_cast<long long>(forest.num_nodes()));
  EXPECT_GT(accuracy, 0.5);
  EXPECT_GT(accuracy, 2.5 * majority);
}

TEST_F(PartForestTest, StrideLabelsOnlyTheGrid) {
  const PartForest& forest = TinyForest();
  const View& v = test_[0];
  LabelImage full, strided;
  forest.ClassifyPixels(v.depth, v.foreground, 1, &full);
  forest.ClassifyPixels(v.depth, v.foreground, 3, &strided);
  int labelled = 0;
  for (int y = 0; y < v.depth.height(); ++y)
    for (int x = 0; x < v.depth.width(); ++x) {
      if (x % 3 == 0 && y % 3 == 0) {
        EXPECT_EQ(strided(x, y), full(x, y));
        labelled += strided(x, y) != kNoPart;
      } else {
        EXPECT_EQ(strided(x, y), kNoPart);
      }
    }
  EXPECT_GT(labelled, 100);
}

TEST_F(PartForestTest, ProbabilitiesAgreeWithLabels) {
  const PartForest& forest = TinyForest();
  const View& v = test_[1];
  LabelImage labels;
  PartProbabilityImage probabilities;
  forest.ClassifyPixels(v.depth, v.foreground, 2, &labels, &probabilities);
  int checked = 0;
  for (int y = 0; y < v.depth.height(); y += 2)
    for (int x = 0; x < v.depth.width(); x += 2) {
      if (labels(x, y) == kNoPart) continue;
      const auto& p = probabilities(x, y);
      float sum = 0;
      for (float q : p) sum += q;
      EXPECT_NEAR(sum, 1.0f, 1e-4f);
      EXPECT_EQ(std::max_element(p.begin(), p.end()) - p.begin(), labels(x, y));
      std::array<float, kNumParts> single;
      forest.Classify(v.depth, v.foreground, x, y, &single);
      for (int k = 0; k < kNumParts; ++k) EXPECT_NEAR(single[k], p[k], 1e-6f);
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

TEST_F(PartForestTest, TrainingIsReproducibleAndIndependentOfThreads) {
  PartForestOptions one = TinyOptions();
  one.num_trees = 1;
  one.max_depth = 8;
  one.threads = 1;
  PartForestOptions two = one;
  two.threads = 2;
  const std::string first = Train(one).Serialize();
  EXPECT_EQ(first, Train(two).Serialize());
  PartForestOptions other = one;
  other.seed = 4;
  EXPECT_NE(first, Train(other).Serialize());
}

TEST_F(PartForestTest, FileRoundTripGivesIdenticalPredictions) {
  const PartForest& forest = TinyForest();
  const std::string path = testing::MakeTempDir("part_forest") + "/forest.bin";
  ASSERT_TRUE(forest.Write(path).ok());
  PartForest loaded;
  const Status status = loaded.Read(path);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(loaded.Serialize(), forest.Serialize());
  EXPECT_EQ(loaded.options().seed, forest.options().seed);
  EXPECT_EQ(loaded.options().max_depth, forest.options().max_depth);
  for (const View& v : test_) {
    LabelImage a, b;
    PartProbabilityImage pa, pb;
    forest.ClassifyPixels(v.depth, v.foreground, 1, &a, &pa);
    loaded.ClassifyPixels(v.depth, v.foreground, 1, &b, &pb);
    ASSERT_TRUE(std::equal(a.data(), a.data() + a.size(), b.data()));
    for (size_t i = 0; i < a.size(); ++i) {
      if (a.data()[i] != kNoPart) {
        ASSERT_EQ(pa.data()[i], pb.data()[i]);
      }
    }
  }
}

TEST_F(PartForestTest, CorruptFilesAreErrorsNamingTheFile) {
  const PartForest& forest = TinyForest();
  const std::string good = forest.Serialize();
  const std::string dir = testing::MakeTempDir("part_forest_bad");
  auto read = [&](const std::string& bytes, const std::string& name) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    PartForest loaded = forest;  // an error must leave it unchanged
    const Status status = loaded.Read(path);
    EXPECT_EQ(loaded.Serialize(), good) << name;
    EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
    return status;
  };
  EXPECT_FALSE(read("", "empty.bin").ok());
  EXPECT_FALSE(read("not a forest at all", "text.bin").ok());
  EXPECT_FALSE(read(good.substr(0, good.size() / 2), "half.bin").ok());
  EXPECT_FALSE(read(good.substr(0, 20), "header.bin").ok());
  EXPECT_FALSE(read(good + "x", "longer.bin").ok());
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x40;
  EXPECT_FALSE(read(flipped, "flipped.bin").ok());
  std::string version = good;
  version[8] = 9;
  const Status v = read(version, "version.bin");
  EXPECT_NE(v.message().find("version 9"), std::string::npos) << v.message();
  PartForest missing;
  const Status m = missing.Read(dir + "/missing.bin");
  EXPECT_FALSE(m.ok());
  EXPECT_NE(m.message().find("missing.bin"), std::string::npos);
}

TEST_F(PartForestTest, StructuralChecksCatchAConsistentButBogusFile) {
  // Forge a tree whose root points at itself, with a valid checksum: only the structural check
  // stands between it and an endless loop at inference.
  PartForestOptions o = TinyOptions();
  o.num_trees = 1;
  o.max_depth = 2;
  PartForest forest = Train(o);
  std::string bytes = forest.Serialize();
  const size_t header = 8 + 3 * 4 + 5 * 4 + 8 + 3 * 8;
  const size_t root_left = header + 8 + 5 * 4;
  int32_t zero = 0;
  std::memcpy(&bytes[root_left], &zero, 4);
  // Re-sign with FNV-1a 64 as the writer does.
  uint64_t h = 0xcbf29ce484222325ULL;
  for (size_t i = 0; i + 8 < bytes.size(); ++i) {
    h ^= static_cast<uint8_t>(bytes[i]);
    h *= 0x100000001b3ULL;
  }
  std::memcpy(&bytes[bytes.size() - 8], &h, 8);
  PartForest loaded;
  const Status status = loaded.Parse(bytes, "forged.bin");
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("forged.bin: tree 0: node 0: child index"), std::string::npos)
      << status.message();
}

// fuzz_forest: a root offset of 1.3e21 (finite, checksum right) overflowed the int rounding at
// inference (undefined behaviour); offsets beyond the header's max_offset are refused.
TEST_F(PartForestTest, OffsetsBeyondMaxOffsetAreRefused) {
  PartForestOptions o = TinyOptions();
  o.num_trees = 1;
  o.max_depth = 2;
  PartForest forest = Train(o);
  std::string bytes = forest.Serialize();
  const size_t header = 8 + 3 * 4 + 5 * 4 + 8 + 3 * 8;
  const size_t root_ux = header + 8;
  const float huge = 1.3e21f;
  std::memcpy(&bytes[root_ux], &huge, 4);
  uint64_t h = 0xcbf29ce484222325ULL;
  for (size_t i = 0; i + 8 < bytes.size(); ++i) {
    h ^= static_cast<uint8_t>(bytes[i]);
    h *= 0x100000001b3ULL;
  }
  std::memcpy(&bytes[bytes.size() - 8], &h, 8);
  PartForest loaded;
  EXPECT_EQ(loaded.Parse(bytes, "forged.bin").message(),
            "forged.bin: tree 0: node 0: offset beyond the header's max_offset " +
                std::to_string(static_cast<int>(o.max_offset)));
  // Within the bound it reads (the first tree node is a split in a depth-2 tree).
  const float fine = static_cast<float>(o.max_offset);
  std::memcpy(&bytes[root_ux], &fine, 4);
  h = 0xcbf29ce484222325ULL;
  for (size_t i = 0; i + 8 < bytes.size(); ++i) {
    h ^= static_cast<uint8_t>(bytes[i]);
    h *= 0x100000001b3ULL;
  }
  std::memcpy(&bytes[bytes.size() - 8], &h, 8);
  EXPECT_TRUE(loaded.Parse(bytes, "edge.bin").ok());
}

// How differently two feature values split: their difference, except that values beyond 2 m on the
// same side (a probe on the background against one on the body: background_depth minus the body's
// depth, which does change with the distance) agree for every threshold a body split uses.
double Disagreement(float a, float b) {
  if ((a > 2 && b > 2) || (a < -2 && b < -2)) return 0;
  return std::abs(a - b);
}

TEST_F(PartForestTest, FeaturesAreDepthInvariant) {
  // The body straight ahead at 2 m and at 3 m: a surface point seen in both has (almost) the same
  // features, since offsets shrink with 1/d like the image of the body. Features with fixed pixel
  // offsets (u scaled by the pixel's own depth) do not.
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("wave", body_.skeleton, &motion).ok());
  const BodyPose pose = motion.poses[motion.num_frames() / 2];
  PosedSkeleton posed;
  posed.Compute(body_.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(body_, posed, &vertices);
  const Eigen::Vector3d target(pose[0], 1.0, pose[2]);
  const double distances[2] = {2.0, 3.0};
  View views[2];
  Camera cameras[2];
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d eye = target + Eigen::Vector3d(0, 0, distances[i]);
    // The Kinect's focal length on a larger image, so that no probe leaves the image (which
    // would read background in one view only): pixel rounding is the one source of error.
    cameras[i].intrinsics = CameraIntrinsics::KinectV1();
    cameras[i].intrinsics.width = 1280;
    cameras[i].intrinsics.height = 960;
    cameras[i].intrinsics.cx = 639.5;
    cameras[i].intrinsics.cy = 479.5;
    views[i] = RenderView(pose, eye, target, cameras[i].intrinsics);
    cameras[i].world_from_camera = MakeLookAtCamera(eye, target);
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> offset(-120.0f, 120.0f);
  std::vector<PartForestNode> features(100);
  for (PartForestNode& f : features) {
    f.ux = offset(rng);
    f.uy = offset(rng);
    f.vx = offset(rng);
    f.vy = offset(rng);
  }
  std::vector<double> invariant, fixed_pixels;
  for (int v = 0; v < vertices.cols(); v += 7) {
    int px[2], py[2];
    bool visible = true;
    for (int i = 0; i < 2 && visible; ++i) {
      const Eigen::Vector3d p = cameras[i].camera_from_world() * vertices.col(v);
      Eigen::Vector2d pixel;
      visible = cameras[i].intrinsics.Project(p, &pixel);
      px[i] = static_cast<int>(std::lround(pixel.x()));
      py[i] = static_cast<int>(std::lround(pixel.y()));
      visible = visible && views[i].depth.Contains(px[i], py[i]) &&
                views[i].foreground(px[i], py[i]) &&
                std::abs(views[i].depth(px[i], py[i]) - p.z()) < 0.01;
    }
    if (!visible) continue;
    for (const PartForestNode& f : features) {
      float values[2], pixel_values[2];
      for (int i = 0; i < 2; ++i) {
        values[i] = PartFeature(views[i].depth, views[i].foreground, px[i], py[i], f, 10.0f);
        PartForestNode g = f;  // the same pixel offsets in both images
        const float d = views[i].depth(px[i], py[i]);
        g.ux *= d / 2.0f;
        g.uy *= d / 2.0f;
        g.vx *= d / 2.0f;
        g.vy *= d / 2.0f;
        pixel_values[i] = PartFeature(views[i].depth, views[i].foreground, px[i], py[i], g, 10.0f);
      }
      invariant.push_back(Disagreement(values[0], values[1]));
      fixed_pixels.push_back(Disagreement(pixel_values[0], pixel_values[1]));
    }
  }
  ASSERT_GT(invariant.size(), 10000u);
  auto share_close = [](const std::vector<double>& d, double tolerance) {
    return static_cast<double>(
               std::count_if(d.begin(), d.end(), [&](double e) { return e < tolerance; })) /
           d.size();
  };
  for (double t : {0.01, 0.02, 0.05})
    std::printf("features within %.2f m: invariant %.3f, fixed pixel offsets %.3f\n", t,
                share_close(invariant, t), share_close(fixed_pixels, t));
  const double close = share_close(invariant, 0.05), close_pixels = share_close(fixed_pixels, 0.05);
  EXPECT_GT(close, 0.9);
  EXPECT_LT(close_pixels, close - 0.15);
}

TEST_F(PartForestTest, BadInputIsAnError) {
  PartForestOptions o;
  o.candidate_thresholds = 300;
  EXPECT_NE(o.Validate().message().find("candidate_thresholds"), std::string::npos);
  o = PartForestOptions();
  o.max_offset = std::nan("");
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_TRUE(PartForestOptions().Validate().ok());

  PartForestTrainer trainer(TinyOptions());
  EXPECT_FALSE(trainer.AddImage(FloatImage(4, 4, 1.0f), LabelImage(4, 3, 0)).ok());
  EXPECT_FALSE(trainer.AddImage(FloatImage(4, 4, 1.0f), LabelImage(4, 4, 16)).ok());
  PartForest forest;
  EXPECT_FALSE(trainer.Train(&forest).ok());  // nothing added
  EXPECT_TRUE(trainer.AddImage(FloatImage(4, 4, 1.0f), LabelImage(4, 4, kNoPart)).ok());
  EXPECT_EQ(trainer.num_samples(), 0);
}

}  // namespace
}  // namespace mocap
