// The RGB (KLT feature) term: feature tracking on images with a known shift, the term on
// rendered textured bodies (zero residual at the true motion), and its analytic Jacobian against
// central differences.
#include "mocap/energy/rgb_term.h"
#include "mocap/energy/term_check.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/energy/builtin_terms.h"
#include "mocap/energy/testing/energy_test_scene.h"

namespace mocap {
namespace {

using energy_test::SharedTestBody;

constexpr double kPi = 3.14159265358979323846;

// A smooth, non-periodic grey texture: a sum of plane waves with random directions and
// wavelengths in [min_wavelength, 3 min_wavelength] (pixels or metres), fixed by `seed`.
class Texture {
 public:
  Texture(double min_wavelength, int seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> uniform(0, 1);
    for (int i = 0; i < 16; ++i) {
      const Eigen::Vector3d direction =
          Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      waves_.push_back(direction * 2 * kPi / (min_wavelength * (1 + 2 * uniform(rng))));
      phases_.push_back(2 * kPi * uniform(rng));
    }
  }
  uint8_t operator()(const Eigen::Vector3d& point) const {
    double value = 128.0;
    for (size_t i = 0; i < waves_.size(); ++i) {
      value += 22.0 * std::sin(waves_[i].dot(point) + phases_[i]);
    }
    return static_cast<uint8_t>(std::clamp(value, 0.0, 255.0));
  }

 private:
  std::vector<Eigen::Vector3d> waves_;
  std::vector<double> phases_;
};

ColorImage ShiftedTexture(int width, int height, double dx, double dy) {
  const Texture texture(8.0, 11);
  ColorImage image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const uint8_t g = texture(Eigen::Vector3d(x - dx, y - dy, 0.0));
      image(x, y) = Rgb8{g, g, g};
    }
  }
  return image;
}

TEST(TrackFeaturesTest, RecoversAKnownShiftAndHonoursTheMask) {
  const ColorImage previous = ShiftedTexture(200, 150, 0, 0);
  const ColorImage current = ShiftedTexture(200, 150, 3.0, -2.0);
  RgbTermOptions options;
  std::vector<TrackedFeature> features;
  // Away from the borders, where LK's window would see content the shift brought in.
  LabelImage inner(200, 150, 0);
  for (int y = 16; y < 150 - 16; ++y)
    for (int x = 16; x < 200 - 16; ++x) inner(x, y) = 255;
  TrackFeatures(previous, current, inner, options, &features);
  ASSERT_GT(features.size(), 50u);
  for (const TrackedFeature& feature : features) {
    const Eigen::Vector2f flow = feature.current - feature.previous;
    EXPECT_NEAR(flow.x(), 3.0, 0.05);
    EXPECT_NEAR(flow.y(), -2.0, 0.05);
  }
  // Only the left half.
  LabelImage mask(200, 150, 0);
  for (int y = 16; y < 150 - 16; ++y)
    for (int x = 16; x < 100; ++x) mask(x, y) = 255;
  TrackFeatures(previous, current, mask, options, &features);
  ASSERT_GT(features.size(), 20u);
  for (const TrackedFeature& feature : features) {
    EXPECT_LT(feature.previous.x(), 100.0f);
    EXPECT_NEAR(feature.current.x() - feature.previous.x(), 3.0, 0.05);
  }
  // A current image without the texture: the forward-backward check rejects what LK finds.
  const ColorImage flat(200, 150, Rgb8{90, 90, 90});
  TrackFeatures(previous, flat, LabelImage(), options, &features);
  EXPECT_EQ(features.size(), 0u);
}

// Renders the body skinned at `pose` with a texture fixed to its surface (a function of the rest
// pose point), over a flat background; *maps gets the render.
void RenderTextured(const BodyModel& body, const BodyPose& pose, const Camera& camera,
                    Renderer* renderer, RenderMaps* maps, ColorImage* image) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(body, posed, &vertices);
  renderer->UpdateVertices(0, vertices);
  renderer->Commit();
  renderer->Render(camera, RenderOptions(), maps);
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  const Texture texture(0.04, 13);
  image->Resize(width, height, Rgb8{70, 70, 70});
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int triangle = maps->triangle(x, y);
      if (triangle < 0) continue;
      const Eigen::Vector2f uv = maps->barycentric(x, y);
      const Eigen::Vector3d rest =
          (1.0 - uv.x() - uv.y()) * body.rest_vertices.col(body.triangles(0, triangle)) +
          uv.x() * body.rest_vertices.col(body.triangles(1, triangle)) +
          uv.y() * body.rest_vertices.col(body.triangles(2, triangle));
      const uint8_t g = texture(rest);
      (*image)(x, y) = Rgb8{g, g, static_cast<uint8_t>(g / 2)};
    }
  }
}

// Two cameras (320 x 240) seeing the textured body at `previous_pose` and then `pose`: the
// context (at `pose`, camera 1 with no correction) has both colour images and the previous maps.
struct RgbScene {
  std::vector<Camera> cameras;
  std::unique_ptr<Renderer> renderer;
  std::vector<PreprocessedFrame> observations;
  std::vector<ColorImage> previous_color, color;
  std::vector<RenderMaps> previous_maps;
  EnergyContext context;
  BodyPose previous_pose, pose;

  explicit RgbScene(int seed) {
    const BodyModel& body = SharedTestBody();
    std::mt19937 rng(seed);
    cameras = energy_test::TwoCameras(0.5);
    renderer = energy_test::MakeBodyRenderer(body);
    previous_pose = energy_test::RandomPose(body.skeleton, 0.2, &rng);
    // The motion: the root moved by ~2 cm and turned slightly, a few joints bent.
    pose = previous_pose;
    pose.head<3>() += Eigen::Vector3d(0.02, 0.01, -0.015);
    pose[4] += 0.03;
    std::uniform_real_distribution<double> angle(-0.04, 0.04);
    for (int k = kNumRootDofs; k < kNumBodyDofs; ++k) pose[k] += angle(rng);
    body.skeleton.ClampToLimits(&pose);
    observations.resize(2);
    previous_color.resize(2);
    color.resize(2);
    previous_maps.resize(2);
    RenderMaps maps;
    for (int c = 0; c < 2; ++c) {
      energy_test::RenderObservation(body, pose, cameras[c], renderer.get(), &observations[c]);
      RenderTextured(body, previous_pose, cameras[c], renderer.get(), &previous_maps[c],
                     &previous_color[c]);
      RenderTextured(body, pose, cameras[c], renderer.get(), &maps, &color[c]);
    }
    StateLayout layout{2};
    energy_test::MakeContext(body, cameras, observations, StateFromBodyPose(layout, pose),
                             &context);
    for (int c = 0; c < 2; ++c) {
      context.cameras[c].color = &color[c];
      context.cameras[c].previous_color = &previous_color[c];
      context.cameras[c].previous_maps = &previous_maps[c];
    }
  }
};

ResidualRecorder Record(Term* term, const EnergyContext& context) {
  ResidualRecorder recorder;
  NormalEquations system;
  system.Reset(context.layout.size());
  system.recorder = &recorder;
  term->Accumulate(context, &system);
  return recorder;
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

std::vector<double> AbsoluteResiduals(const ResidualRecorder& recorder) {
  std::vector<double> values;
  for (double r : recorder.residuals) values.push_back(std::abs(r));
  return values;
}

TEST(RgbTermTest, ResidualsVanishAtTheTrueMotion) {
  RgbScene scene(3);
  RgbTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  ASSERT_GT(term.num_features(), 60);
  int in_camera_1 = 0;
  for (const RgbTerm::Feature& feature : term.features()) in_camera_1 += feature.camera == 1;
  EXPECT_GT(in_camera_1, 20);
  EXPECT_LT(in_camera_1, term.num_features() - 20);

  const std::vector<double> at_truth = AbsoluteResiduals(Record(&term, scene.context));
  ASSERT_EQ(at_truth.size(), 2u * term.num_features());
  const double median_truth = Median(at_truth);
  // At the previous pose the model points sit where the features were: about the motion.
  EnergyContext previous = scene.context;
  previous.SetState(StateFromBodyPose(previous.layout, scene.previous_pose));
  const double median_previous = Median(AbsoluteResiduals(Record(&term, previous)));
  std::vector<double> sorted = at_truth;
  std::sort(sorted.begin(), sorted.end());
  LOG(INFO) << term.num_features() << " features; median |r| " << median_truth
            << " px at the true motion (90%: " << sorted[sorted.size() * 9 / 10] << "), "
            << median_previous << " px at the previous pose";
  EXPECT_LT(median_truth, 0.15);
  EXPECT_LT(sorted[sorted.size() * 9 / 10], 0.5);
  EXPECT_GT(median_previous, 1.0);
  EXPECT_LT(term.Cost(scene.context), 0.1 * term.Cost(previous));
}

TEST(RgbTermTest, AnalyticJacobianMatchesCentralDifferences) {
  RgbScene scene(5);
  RgbTerm term(RgbTermOptions(), 0.7);
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  ASSERT_GT(term.num_features(), 20);
  // Away from the truth, with a camera correction and a distorting lens on both cameras.
  EnergyContext& context = scene.context;
  for (CameraData& camera : context.cameras) {
    camera.camera.intrinsics.distortion = {0.08, -0.05, 0.002, -0.001, 0.01};
  }
  Eigen::VectorXd state = context.state;
  state.segment<3>(36) = Eigen::Vector3d(0.01, -0.02, 0.015);
  state.segment<3>(39) = Eigen::Vector3d(-0.01, 0.02, 0.01);
  state[10] += 0.05;
  context.correction_pivot = state.head<3>() + Eigen::Vector3d(0.02, 0.1, -0.03);
  context.SetState(state);
  const ResidualRecorder base = Record(&term, context);
  ASSERT_EQ(base.residuals.size(), 2u * term.num_features());
  for (double w : base.weights) EXPECT_DOUBLE_EQ(w, 0.7);
  // The Jacobian against central differences, and Cost() as the weighted sum of squares.
  TermCheckOptions check;
  check.tolerance = 1e-4;
  TermCheckReport report;
  const Status status = CheckTermJacobian(&term, &context, check, &report);
  EXPECT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(report.residuals, static_cast<int>(base.residuals.size()));
}

TEST(RgbTermTest, MissingImagesGiveNoFeaturesAndWrongSizesAnError) {
  RgbScene scene(7);
  RgbTerm term;
  EnergyContext context = scene.context;
  context.cameras[0].previous_color = nullptr;  // camera 0 on its first frame
  ASSERT_TRUE(term.BeginFrame(context).ok());
  ASSERT_GT(term.num_features(), 0);
  for (const RgbTerm::Feature& feature : term.features()) EXPECT_EQ(feature.camera, 1);
  const ColorImage small(10, 10);
  context.cameras[1].color = &small;
  const Status status = term.BeginFrame(context);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("camera 1"), std::string::npos) << status.message();

  TermRegistry registry;
  ASSERT_TRUE(RegisterBuiltinTerms(BuiltinTermOptions(), &registry).ok());
  std::unique_ptr<Term> created;
  ASSERT_TRUE(registry.Create({"rgb", 0.05}, &created).ok());
  EXPECT_EQ(created->name(), "rgb");
  BuiltinTermOptions bad;
  bad.rgb.lk_window_px = 4;
  TermRegistry other;
  EXPECT_FALSE(RegisterBuiltinTerms(bad, &other).ok());
}

}  // namespace
}  // namespace mocap
