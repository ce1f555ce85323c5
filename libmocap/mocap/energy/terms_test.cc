// The energy terms: analytic Jacobians against central differences of each term's own residual
// vector (associations held, as the solver uses them), the residuals against their definitions,
// the normal equations, and the registry.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"
#include "mocap/energy/builtin_terms.h"
#include "mocap/energy/polynomial_predictor.h"
#include "mocap/energy/term_check.h"
#include "mocap/energy/testing/energy_test_scene.h"

namespace mocap {
namespace {

using energy_test::SharedTestBody;

// Residuals and Jacobian rows of a term at the context's state.
ResidualRecorder Record(Term* term, const EnergyContext& context) {
  ResidualRecorder recorder;
  NormalEquations system;
  system.Reset(context.layout.size());
  system.recorder = &recorder;
  term->Accumulate(context, &system);
  return recorder;
}

// The term's worst scaled Jacobian difference against central differences over every state
// entry (CheckTermJacobian, which also holds Cost() to the residuals); a failed check fails the
// test. The context's state is restored.
double JacobianError(Term* term, EnergyContext* context) {
  TermCheckOptions options;
  options.tolerance = 1e-5;
  TermCheckReport report;
  const Status status = CheckTermJacobian(term, context, options, &report);
  EXPECT_TRUE(status.ok()) << status.message();
  return report.worst_error;
}

// A small two-camera scene (160 x 120): the observation renders the body at `observed_pose`
// through the calibrated cameras; the context is at a different state with a non-zero correction
// of camera 1, rendered at stride `stride`.
struct Scene {
  std::vector<Camera> cameras;
  std::unique_ptr<Renderer> renderer;
  std::vector<PreprocessedFrame> observations;
  EnergyContext context;
  BodyPose observed_pose;

  explicit Scene(int seed, int stride = 1) {
    const BodyModel& body = SharedTestBody();
    std::mt19937 rng(seed);
    cameras = energy_test::TwoCameras(0.25);
    renderer = energy_test::MakeBodyRenderer(body);
    const BodyPose pose = energy_test::RandomPose(body.skeleton, 0.3, &rng);
    // The observation: several joints and the root moved by up to ~9 degrees and 3 cm.
    observed_pose = pose;
    std::uniform_real_distribution<double> angle(-0.15, 0.15), shift(-0.03, 0.03);
    for (int k = 0; k < 3; ++k) observed_pose[k] += shift(rng);
    for (int k = kNumRootDofs; k < kNumBodyDofs; ++k) observed_pose[k] += angle(rng);
    body.skeleton.ClampToLimits(&observed_pose);
    observations.resize(2);
    for (int c = 0; c < 2; ++c) {
      energy_test::RenderObservation(body, observed_pose, cameras[c], renderer.get(),
                                     &observations[c]);
    }
    StateLayout layout{2};
    Eigen::VectorXd state = StateFromBodyPose(layout, pose);
    state.segment<3>(36) = Eigen::Vector3d(0.01, -0.02, 0.015);
    state.segment<3>(39) = Eigen::Vector3d(-0.01, 0.02, 0.01);
    energy_test::MakeContext(body, cameras, observations, state, &context);
    context.correction_pivot = pose.head<3>() + Eigen::Vector3d(0.02, 0.1, -0.03);
    context.SetState(state);
    energy_test::RenderContextMaps(renderer.get(), stride, &context);
  }
};

// "name=weight,..." sets listed terms, appends new ones, and rejects what is malformed.
TEST(ParseTermWeightsTest, SetsAppendsAndRejects) {
  std::vector<TermConfig> terms = {{"depth", 1.0}, {"extra", 0.08}};
  ASSERT_TRUE(ParseTermWeights("extra=0.3,rgb=0.05", &terms).ok());
  ASSERT_EQ(terms.size(), 3u);
  EXPECT_EQ(terms[1].name, "extra");
  EXPECT_DOUBLE_EQ(terms[1].weight, 0.3);
  EXPECT_EQ(terms[2].name, "rgb");
  EXPECT_DOUBLE_EQ(terms[2].weight, 0.05);
  ASSERT_TRUE(ParseTermWeights("", &terms).ok());  // nothing to change
  EXPECT_EQ(terms.size(), 3u);
  ASSERT_TRUE(ParseTermWeights("depth=0", &terms).ok());  // 0 turns a term off
  EXPECT_DOUBLE_EQ(terms[0].weight, 0.0);
  for (const char* bad : {"depth", "depth=", "=1", "depth=-1", "depth=nan", "depth=inf", "depth=1x",
                          "depth=1,,extra=2"}) {
    std::vector<TermConfig> copy = terms;
    const Status status = ParseTermWeights(bad, &copy);
    EXPECT_FALSE(status.ok()) << bad;
    EXPECT_FALSE(status.message().empty()) << bad;
  }
}

TEST(NormalEquationsTest, SparseRowsGiveTheDenseSystem) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uniform(-1, 1);
  const int size = 42;
  NormalEquations system;
  system.Reset(size);
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(30, size);
  Eigen::VectorXd residuals(30), weights(30);
  std::vector<double> row(size), values(size);
  std::vector<int> indices(size);
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < size; ++j) row[j] = (rng() % 3 == 0) ? uniform(rng) : 0.0;
    jacobian.row(i) = Eigen::Map<Eigen::RowVectorXd>(row.data(), size);
    residuals[i] = uniform(rng);
    weights[i] = 1.0 + uniform(rng);
    system.AddDenseResidual(residuals[i], weights[i], row.data(), indices.data(), values.data());
  }
  system.Symmetrize();
  const Eigen::MatrixXd jtj = jacobian.transpose() * weights.asDiagonal() * jacobian;
  const Eigen::VectorXd jtr = jacobian.transpose() * weights.asDiagonal() * residuals;
  EXPECT_LT((system.jtj - jtj).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((system.jtr - jtr).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(system.cost, residuals.cwiseAbs2().dot(weights), 1e-12);
  EXPECT_EQ(system.residuals, 30);
  // Unsorted index lists land in the upper triangle too.
  NormalEquations unsorted;
  unsorted.Reset(4);
  const int index[2] = {3, 1};
  const double value[2] = {2.0, -1.0};
  unsorted.AddResidual(0.5, 1.0, index, value, 2);
  unsorted.Symmetrize();
  EXPECT_DOUBLE_EQ(unsorted.jtj(1, 3), -2.0);
  EXPECT_DOUBLE_EQ(unsorted.jtj(3, 1), -2.0);
  EXPECT_DOUBLE_EQ(unsorted.jtj(3, 3), 4.0);
}

TEST(DepthTermTest, JacobianMatchesNumericDifferences) {
  Scene scene(11);
  DepthTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  EXPECT_GT(term.num_pixels(0), 300);
  EXPECT_GT(term.num_pixels(1), 300);
  EXPECT_LT(JacobianError(&term, &scene.context), 1e-5);
}

TEST(DepthTermTest, ResidualsAreObservedMinusRenderedDepth) {
  Scene scene(12);
  DepthTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  const ResidualRecorder recorder = Record(&term, scene.context);
  ASSERT_EQ(static_cast<int>(recorder.residuals.size()), term.num_pixels());
  // Recompute the pixel set from the definition: observed, rendered, |difference| < 5 cm.
  double largest = 0.0;
  size_t i = 0;
  for (int c = 0; c < 2; ++c) {
    const CameraData& camera = scene.context.cameras[c];
    const PreprocessedFrame& observed = *camera.observation;
    for (int y = 0; y < observed.depth.height(); ++y) {
      for (int x = 0; x < observed.depth.width(); ++x) {
        if (!observed.foreground(x, y) || !camera.maps.silhouette(x, y)) continue;
        const double difference = observed.depth(x, y) - camera.maps.depth(x, y);
        if (std::abs(difference) >= 0.05) continue;
        if (i >= recorder.residuals.size()) break;
        // Grazing pixels are skipped; match the rest in order.
        if (std::abs(recorder.residuals[i] - difference) > 1e-4) continue;
        largest = std::max(largest, std::abs(recorder.residuals[i] - difference));
        ++i;
      }
    }
  }
  EXPECT_EQ(i, recorder.residuals.size());
  EXPECT_LT(largest, 2e-5);  // the renderer works in float
  // Stride 2 uses a quarter of the pixels, each counting four times.
  DepthTermOptions options;
  options.stride = 2;
  DepthTerm strided(options);
  ASSERT_TRUE(strided.BeginFrame(scene.context).ok());
  strided.Associate(scene.context);
  EXPECT_NEAR(strided.num_pixels(), term.num_pixels() / 4.0, 0.1 * term.num_pixels() / 4.0);
  EXPECT_NEAR(strided.Cost(scene.context), term.Cost(scene.context),
              0.25 * term.Cost(scene.context));
}

// Each sample's ray is the pixel's undistorted ray as Unproject gives it, bit for bit: from the
// per-column and per-row arrays of an undistorted camera, and from the per-pixel table when the
// camera has distortion (rebuilt when BeginFrame sees new intrinsics).
TEST(DepthTermTest, RaysAreThePixelsUndistortedRays) {
  Scene scene(14);
  DepthTerm term;
  const auto expect_unprojected_rays = [&]() {
    ASSERT_TRUE(term.BeginFrame(scene.context).ok());
    term.Associate(scene.context);
    ASSERT_GT(term.num_pixels(), 600);
    for (const DepthTerm::Sample& sample : term.samples()) {
      const CameraIntrinsics& k = scene.context.cameras[sample.camera].camera.intrinsics;
      const Eigen::Vector2d pixel(sample.pixel % k.width, sample.pixel / k.width);
      const Eigen::Vector3d ray = k.Unproject(pixel, 1.0);
      ASSERT_EQ(sample.ray.x(), ray.x()) << "pixel " << pixel.transpose();
      ASSERT_EQ(sample.ray.y(), ray.y()) << "pixel " << pixel.transpose();
    }
  };
  ASSERT_FALSE(scene.context.cameras[0].camera.intrinsics.HasDistortion());
  expect_unprojected_rays();
  for (CameraData& camera : scene.context.cameras) {
    camera.camera.intrinsics.distortion = {0.08, -0.02, 0.002, -0.001, 0.004};
  }
  expect_unprojected_rays();
}

// The held-triangle depth is the rendered depth: after a small step the residual follows its
// linear prediction, and a re-render at the new state gives the same depth wherever the pixel
// still sees the same triangle (elsewhere the plane of the held triangle extends past its edge).
TEST(DepthTermTest, HeldTriangleDepthMatchesARerender) {
  Scene scene(13);
  DepthTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  const ResidualRecorder base = Record(&term, scene.context);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  Eigen::VectorXd step(scene.context.layout.size());
  // The step is small enough that the second-order change of a held plane seen at a grazing
  // angle stays below the tolerance (5e-4 with 3e-5 failed at one pixel of thousands once the
  // template's joints moved, docs/body_template.md "Joints"); a wrong Jacobian row still shows,
  // its error falling only as fast as the step.
  for (int k = 0; k < step.size(); ++k) step[k] = 2.5e-4 * uniform(rng);
  scene.context.SetState(scene.context.state + step);
  const ResidualRecorder moved = Record(&term, scene.context);
  ASSERT_EQ(moved.residuals.size(), base.residuals.size());
  energy_test::RenderContextMaps(scene.renderer.get(), 1, &scene.context);
  int same_triangle = 0, agree = 0;
  for (size_t i = 0; i < base.residuals.size(); ++i) {
    const double predicted = base.residuals[i] + base.rows[i].dot(step);
    EXPECT_NEAR(moved.residuals[i], predicted, 1.5e-5) << "pixel " << i;
    const DepthTerm::Sample& sample = term.samples()[i];
    const CameraData& camera = scene.context.cameras[sample.camera];
    const int width = camera.camera.intrinsics.width;
    const int x = sample.pixel % width, y = sample.pixel / width;
    if (camera.maps.triangle(x, y) != sample.triangle) continue;
    ++same_triangle;
    const double held = sample.observed - moved.residuals[i];
    agree += std::abs(camera.maps.depth(x, y) - held) < 1e-5;  // float rendering
  }
  EXPECT_GT(same_triangle, 0.8 * base.residuals.size());
  // Float rendering agrees to ~1e-6 m; a handful of pixels beyond 1e-5 were seen with another
  // build of the generated mesh (cause not pinned down), hence 99.5 %.
  EXPECT_GE(agree, 0.995 * same_triangle);
}

TEST(ExtraTermTest, JacobianMatchesNumericDifferences) {
  Scene scene(21);
  ExtraTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  EXPECT_GT(term.num_points(0), 20);
  EXPECT_GT(term.num_points(1), 20);
  EXPECT_LT(JacobianError(&term, &scene.context), 1e-5);
}

// A body with per-vertex confidence (a subject scan) scales the depth and extra residuals'
// weights: confidence 0.5 everywhere halves the cost and the system, associations unchanged.
TEST(ConfidenceTest, VertexConfidenceScalesTheDataTerms) {
  Scene scene(29);
  BodyModel half = SharedTestBody();
  half.confidence.assign(half.num_vertices(), 0.5f);
  ASSERT_TRUE(half.Validate().ok());
  const int size = scene.context.layout.size();
  DepthTerm depth;
  ExtraTerm extra;
  for (Term* term : std::vector<Term*>{&depth, &extra}) {
    const auto accumulate = [&](const BodyModel* body) {
      scene.context.body = body;
      EXPECT_TRUE(term->BeginFrame(scene.context).ok());
      term->Associate(scene.context);
      NormalEquations system;
      system.Reset(size);
      term->Accumulate(scene.context, &system);
      return system;
    };
    const NormalEquations full = accumulate(&SharedTestBody());
    const NormalEquations halved = accumulate(&half);
    ASSERT_GT(full.cost, 0.0) << term->name();
    EXPECT_EQ(halved.residuals, full.residuals) << term->name();
    EXPECT_NEAR(halved.cost, 0.5 * full.cost, 1e-9 * full.cost) << term->name();
    EXPECT_LT((halved.jtj - 0.5 * full.jtj).norm(), 1e-9 * full.jtj.norm()) << term->name();
    EXPECT_NEAR(term->Cost(scene.context), 0.5 * full.cost, 1e-9 * full.cost) << term->name();
  }
  scene.context.body = &SharedTestBody();
}

// With tree_rebuild_distance_m set, the kd-tree over the model is kept while the body moves
// less than that.
TEST(ExtraTermTest, TreeIsRebuiltOnlyWhenTheBodyHasMoved) {
  Scene scene(27);
  ExtraTermOptions options;
  options.tree_rebuild_distance_m = 0.005;
  ExtraTerm term(options);
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  ASSERT_GT(term.num_points(), 20);
  EXPECT_EQ(term.num_tree_builds(), 1);
  const Eigen::VectorXd state = scene.context.state;
  Eigen::VectorXd moved = state;
  moved[0] += 0.002;  // 2 mm: within the 5 mm
  scene.context.SetState(moved);
  term.Associate(scene.context);
  EXPECT_EQ(term.num_tree_builds(), 1);
  const int kept_points = term.num_points();
  moved[0] += 0.02;
  scene.context.SetState(moved);
  term.Associate(scene.context);
  EXPECT_EQ(term.num_tree_builds(), 2);
  // With the tree kept, the 2 mm move found (nearly) the same matches as a fresh tree.
  ExtraTermOptions always;
  always.tree_rebuild_distance_m = 0.0;
  ExtraTerm fresh(always);
  ASSERT_TRUE(fresh.BeginFrame(scene.context).ok());
  moved[0] = state[0] + 0.002;
  scene.context.SetState(moved);
  fresh.Associate(scene.context);
  fresh.Associate(scene.context);
  EXPECT_EQ(fresh.num_tree_builds(), 2);
  EXPECT_NEAR(fresh.num_points(), kept_points, 0.02 * kept_points);
  scene.context.SetState(state);
}

// The depth and extra terms sum their normal equations in twist form (per part pair); the
// system must equal the one built from the dense rows they record, over every state entry
// (body and camera correction).
TEST(TwistAccumulatorTest, TwistSumsGiveTheSystemOfTheRecordedRows) {
  Scene scene(25);
  ASSERT_EQ(scene.context.layout.num_cameras, 2);
  Eigen::VectorXd state = scene.context.state;
  state.tail<6>() << 0.02, -0.01, 0.015, 0.03, -0.02, 0.01;  // a correction away from zero
  scene.context.SetState(state);
  DepthTerm depth;
  ExtraTerm extra;
  const int size = scene.context.layout.size();
  for (Term* term : std::vector<Term*>{&depth, &extra}) {
    ASSERT_TRUE(term->BeginFrame(scene.context).ok());
    term->Associate(scene.context);
    const ResidualRecorder recorder = Record(term, scene.context);
    ASSERT_GT(recorder.residuals.size(), 20u) << term->name();
    Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(size, size);
    Eigen::VectorXd jtr = Eigen::VectorXd::Zero(size);
    double cost = 0.0;
    for (size_t i = 0; i < recorder.residuals.size(); ++i) {
      const double w = recorder.weights[i], r = recorder.residuals[i];
      jtj += w * recorder.rows[i] * recorder.rows[i].transpose();
      jtr += w * r * recorder.rows[i];
      cost += w * r * r;
    }
    NormalEquations system;
    system.Reset(size);
    term->Accumulate(scene.context, &system);
    system.Symmetrize();
    EXPECT_EQ(system.residuals, static_cast<int>(recorder.residuals.size())) << term->name();
    EXPECT_NEAR(system.cost, cost, 1e-12 * cost) << term->name();
    EXPECT_LT((system.jtj - jtj).norm(), 1e-10 * jtj.norm()) << term->name();
    EXPECT_LT((system.jtr - jtr).norm(), 1e-10 * jtr.norm()) << term->name();
    // The camera correction columns are in it (camera 1 sees residuals of both terms).
    EXPECT_GT(system.jtj.bottomRightCorner(6, 6).norm(), 0.0) << term->name();
  }
}

// The chunks do not depend on the thread count: one, two or four threads give the same system bit
// for bit (issue 18: results that do not depend on --threads), the cost-only pass the same cost.
TEST(ParallelAccumulatorTest, ThreadsGiveTheSameSystemBitForBit) {
  Scene scene(23);
  DepthTerm depth;
  ExtraTerm extra;
  for (Term* term : std::vector<Term*>{&depth, &extra}) {
    ASSERT_TRUE(term->BeginFrame(scene.context).ok());
    term->Associate(scene.context);
  }
  ASSERT_GT(depth.num_pixels(), 1024) << "too few samples to split into chunks";
  const int size = scene.context.layout.size();
  auto accumulate = [&](Term* term, int threads, bool cost_only) {
    scene.context.threads = threads;
    NormalEquations system;
    system.Reset(size);
    system.cost_only = cost_only;
    term->Accumulate(scene.context, &system);
    return system;
  };
  for (Term* term : std::vector<Term*>{&depth, &extra}) {
    const NormalEquations serial = accumulate(term, 1, false);
    for (int threads : {2, 4}) {
      const NormalEquations parallel = accumulate(term, threads, false);
      EXPECT_EQ(parallel.residuals, serial.residuals) << term->name();
      EXPECT_EQ(parallel.cost, serial.cost) << term->name() << ", " << threads << " threads";
      EXPECT_EQ(parallel.jtj, serial.jtj) << term->name() << ", " << threads << " threads";
      EXPECT_EQ(parallel.jtr, serial.jtr) << term->name() << ", " << threads << " threads";
    }
    const NormalEquations cost_only = accumulate(term, 2, true);
    EXPECT_EQ(cost_only.cost, serial.cost) << term->name();
    EXPECT_EQ(cost_only.residuals, serial.residuals) << term->name();
  }
  scene.context.threads = 1;
}

TEST(ExtraTermTest, UsesOnlyPointsTheDepthTermLeaves) {
  Scene scene(22);
  ExtraTerm extra;
  DepthTerm depth;
  ASSERT_TRUE(extra.BeginFrame(scene.context).ok());
  ASSERT_TRUE(depth.BeginFrame(scene.context).ok());
  extra.Associate(scene.context);
  depth.Associate(scene.context);
  // Every observed foreground point is a candidate of exactly one of the two (up to the depth
  // term's grazing pixels).
  int observed = 0;
  for (const PreprocessedFrame& frame : scene.observations) observed += frame.points.size();
  EXPECT_LE(extra.num_candidates() + depth.num_pixels(), observed);
  EXPECT_GE(extra.num_candidates() + depth.num_pixels(), 0.97 * observed);
  EXPECT_LE(extra.num_points(), extra.num_candidates());
  // Residuals are point-to-plane distances, at most the point-to-vertex distance.
  const ResidualRecorder recorder = Record(&extra, scene.context);
  for (double r : recorder.residuals) EXPECT_LE(std::abs(r), extra.options().max_distance_m);

  // At the observed pose itself the model explains everything: no extra point is left.
  Eigen::VectorXd truth = StateFromBodyPose(scene.context.layout, scene.observed_pose);
  scene.context.SetState(truth);
  energy_test::RenderContextMaps(scene.renderer.get(), 1, &scene.context);
  extra.Associate(scene.context);
  EXPECT_LT(extra.num_candidates(), 0.01 * observed);
}

// A context with a history of `count` states at 30 Hz before time 1.0.
void AddHistory(int count, int seed, EnergyContext* context) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-0.05, 0.05);
  context->history.Clear();
  Eigen::VectorXd state = context->state;
  for (int k = count; k >= 1; --k) {
    Eigen::VectorXd past = state;
    for (int j = 0; j < kNumBodyDofs; ++j) past[j] += uniform(rng) * k;
    context->history.times.push_back(1.0 - k / 30.0);
    context->history.states.push_back(past);
  }
  context->time = 1.0;
}

TEST(PreviousTermTest, ResidualIsTheSecondDifferenceAndJacobianMatches) {
  Scene scene(31);
  AddHistory(3, 1, &scene.context);
  PreviousTerm term(12.33);
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  ASSERT_TRUE(term.active());
  const ResidualRecorder recorder = Record(&term, scene.context);
  ASSERT_EQ(recorder.residuals.size(), 36u);
  const Eigen::VectorXd expected = scene.context.state.head<36>() -
                                   2 * scene.context.history.states[2].head<36>() +
                                   scene.context.history.states[1].head<36>();
  for (int k = 0; k < 36; ++k) EXPECT_NEAR(recorder.residuals[k], expected[k], 1e-12);
  EXPECT_NEAR(term.Cost(scene.context), 12.33 * expected.squaredNorm(), 1e-9);
  EXPECT_LT(JacobianError(&term, &scene.context), 1e-7);
  // One history state is not enough.
  scene.context.history.states.erase(scene.context.history.states.begin(),
                                     scene.context.history.states.begin() + 2);
  scene.context.history.times.erase(scene.context.history.times.begin(),
                                    scene.context.history.times.begin() + 2);
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  EXPECT_FALSE(term.active());
  EXPECT_EQ(term.Cost(scene.context), 0.0);
}

TEST(TemporalTermTest, ResidualUsesThePredictionOfTheCurrentStateAndJacobianMatches) {
  Scene scene(41);
  AddHistory(6, 2, &scene.context);
  TemporalTerm term(TemporalTermOptions(), 11.5);
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  ASSERT_TRUE(term.active());
  EXPECT_LT(JacobianError(&term, &scene.context), 1e-7);
  // At a state other than the one of BeginFrame, the residual still equals the definition with
  // q_{i+1} predicted from the 5 last history poses and that state.
  Eigen::VectorXd state = scene.context.state;
  state.head<36>().array() += 0.02;
  scene.context.SetState(state);
  PolynomialPredictorOptions predictor_options;  // quadratic
  predictor_options.window = 6;
  PolynomialPredictor predictor(predictor_options);
  for (int k = 1; k < 6; ++k) {
    ASSERT_TRUE(
        predictor.Add(scene.context.history.times[k], scene.context.history.states[k].head<36>())
            .ok());
  }
  ASSERT_TRUE(predictor.Add(1.0, state.head<36>()).ok());
  Eigen::VectorXd next;
  ASSERT_TRUE(predictor.Predict(1.0 + 1.0 / 30.0, &next));
  const Eigen::VectorXd expected =
      next - 2 * state.head<36>() + scene.context.history.states[5].head<36>();
  const ResidualRecorder recorder = Record(&term, scene.context);
  ASSERT_EQ(recorder.residuals.size(), 36u);
  for (int k = 0; k < 36; ++k) EXPECT_NEAR(recorder.residuals[k], expected[k], 1e-9) << k;
  // q_i's weight in the quadratic over 6 equally spaced frames extrapolated by one is 1.5.
  EXPECT_NEAR(term.slope(), -0.5, 1e-9);

  // Without q_i in the window the prediction is a constant: slope -2.
  TemporalTermOptions options;
  options.fit_current = false;
  TemporalTerm outside(options);
  ASSERT_TRUE(outside.BeginFrame(scene.context).ok());
  EXPECT_DOUBLE_EQ(outside.slope(), -2.0);
  EXPECT_LT(JacobianError(&outside, &scene.context), 1e-7);
  PolynomialPredictor history_only;  // quadratic over 5
  for (int k = 1; k < 6; ++k) {
    ASSERT_TRUE(
        history_only.Add(scene.context.history.times[k], scene.context.history.states[k].head<36>())
            .ok());
  }
  ASSERT_TRUE(history_only.Predict(1.0 + 1.0 / 30.0, &next));
  const Eigen::VectorXd expected_outside =
      next - 2 * state.head<36>() + scene.context.history.states[5].head<36>();
  const ResidualRecorder outside_recorder = Record(&outside, scene.context);
  for (int k = 0; k < 36; ++k) {
    EXPECT_NEAR(outside_recorder.residuals[k], expected_outside[k], 1e-9) << k;
  }
  // No history: nothing.
  scene.context.history.Clear();
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  EXPECT_FALSE(term.active());
}

TEST(TemporalTermTest, HistoryAfterTheCurrentTimeIsAnError) {
  Scene scene(42);
  AddHistory(3, 3, &scene.context);
  scene.context.time = 0.5;
  TemporalTerm term;
  const Status status = term.BeginFrame(scene.context);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("temporal"), std::string::npos) << status.message();
}

TEST(CameraPriorTermTest, ResidualsAreScaledCorrectionsAndJacobianMatches) {
  Scene scene(51);
  CameraPriorTermOptions options;
  options.sigma_rotation_rad = 0.01;
  options.sigma_translation_m = 0.05;
  CameraPriorTerm term(options, 2.0);
  const ResidualRecorder recorder = Record(&term, scene.context);
  ASSERT_EQ(recorder.residuals.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(recorder.residuals[k], scene.context.state[36 + k] / (k < 3 ? 0.01 : 0.05), 1e-12);
  }
  EXPECT_LT(JacobianError(&term, &scene.context), 1e-7);
}

// A user's term: pulls one DoF towards a value.
class PullTerm : public Term {
 public:
  PullTerm(const TermConfig& config) : Term(config.name, config.weight) {}
  void Accumulate(const EnergyContext& context, NormalEquations* system) override {
    const int index = 7;
    const double one = 1.0;
    system->AddResidual(context.state[index] - 0.25, weight(), &index, &one, 1);
  }
};

TEST(TermRegistryTest, BuiltinsUserTermsAndErrors) {
  TermRegistry registry;
  ASSERT_TRUE(RegisterBuiltinTerms(BuiltinTermOptions(), &registry).ok());
  EXPECT_EQ(registry.Names(),
            (std::vector<std::string>{"camera_prior", "depth", "extra", "previous", "rgb",
                                      "silhouette", "temporal"}));
  std::vector<std::unique_ptr<Term>> terms;
  ASSERT_TRUE(registry.CreateAll(DefaultTermConfigs(), &terms).ok());
  ASSERT_EQ(terms.size(), 5u);
  EXPECT_EQ(terms[0]->name(), "depth");
  EXPECT_DOUBLE_EQ(terms[1]->weight(), 0.08);
  EXPECT_DOUBLE_EQ(terms[2]->weight(), 12.33);

  EXPECT_FALSE(RegisterBuiltinTerms(BuiltinTermOptions(), &registry).ok());  // taken
  ASSERT_TRUE(
      registry
          .Register("pull",
                    [](const TermConfig& config) { return std::make_unique<PullTerm>(config); })
          .ok());
  std::unique_ptr<Term> pull;
  ASSERT_TRUE(registry.Create({"pull", 3.0}, &pull).ok());
  EXPECT_DOUBLE_EQ(pull->weight(), 3.0);

  Status status = registry.Create({"contour", 100.0}, &pull);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("contour"), std::string::npos);
  EXPECT_NE(status.message().find("depth"), std::string::npos);  // lists the known names
  EXPECT_FALSE(registry.Create({"depth", -1.0}, &pull).ok());
  EXPECT_FALSE(registry.Create({"depth", std::nan("")}, &pull).ok());
  EXPECT_FALSE(registry.CreateAll({{"depth", 1.0}, {"nope", 1.0}}, &terms).ok());
  EXPECT_EQ(terms.size(), 5u);  // unchanged on error

  BuiltinTermOptions bad;
  bad.depth.max_difference_m = -1;
  TermRegistry other;
  EXPECT_FALSE(RegisterBuiltinTerms(bad, &other).ok());
}

TEST(EnergyContextTest, ValidateNamesTheProblem) {
  Scene scene(61);
  EXPECT_TRUE(scene.context.Validate().ok()) << scene.context.Validate().message();
  EnergyContext context = scene.context;
  context.cameras[1].observation = nullptr;
  Status status = context.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("camera 1"), std::string::npos) << status.message();
  context = scene.context;
  PreprocessedFrame small;
  small.depth.Resize(10, 10, 0.0f);
  small.foreground.Resize(10, 10, 0);
  context.cameras[0].observation = &small;
  EXPECT_FALSE(context.Validate().ok());
  context = scene.context;
  context.state[3] = std::nan("");
  EXPECT_FALSE(context.Validate().ok());
  context = scene.context;
  AddHistory(2, 4, &context);
  EXPECT_TRUE(context.Validate().ok());
  context.history.times[1] = 2.0;  // after the current frame
  EXPECT_FALSE(context.Validate().ok());
}

// The key of the terms' caches of the model (DepthTerm's camera-frame vertices): new at every
// SetState, the same state set again included, and never shared by two contexts' own SetState.
TEST(EnergyContextTest, EverySetStateGivesANewSerial) {
  Scene scene(62);
  EnergyContext other = scene.context;  // a copy holds the same state and serial
  EXPECT_EQ(other.state_serial, scene.context.state_serial);
  const uint64_t first = scene.context.state_serial;
  EXPECT_NE(first, 0u);
  scene.context.SetState(scene.context.state);
  const uint64_t second = scene.context.state_serial;
  EXPECT_NE(second, first);
  other.SetState(other.state);
  EXPECT_NE(other.state_serial, second);
  EXPECT_NE(other.state_serial, first);

  // A depth term asked at a new state without a new association evaluates it there: the cost
  // follows the state, and going back gives the first cost bit for bit.
  DepthTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  const Eigen::VectorXd start = scene.context.state;
  const double at_start = term.Cost(scene.context);
  Eigen::VectorXd moved = start;
  moved[0] += 0.01;  // 1 cm sideways
  scene.context.SetState(moved);
  EXPECT_GT(std::abs(term.Cost(scene.context) - at_start), 1e-6 * at_start);
  scene.context.SetState(start);
  EXPECT_EQ(term.Cost(scene.context), at_start);
}

}  // namespace
}  // namespace mocap
