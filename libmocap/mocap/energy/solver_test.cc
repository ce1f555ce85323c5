#include "mocap/energy/solver.h"

#include <algorithm>
#include <chrono>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"
#include "mocap/energy/builtin_terms.h"
#include "mocap/energy/testing/energy_test_scene.h"

namespace mocap {
namespace {

using energy_test::SharedTestBody;

// The 15 evaluation joints (sites) of a pose, world metres.
std::vector<Eigen::Vector3d> Joints(const BodyModel& body, const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  std::vector<Eigen::Vector3d> joints;
  for (const Site& site : body.skeleton.sites()) joints.push_back(posed.SitePosition(site));
  return joints;
}

double WorstJointError(const BodyModel& body, const BodyPose& a, const BodyPose& b) {
  const std::vector<Eigen::Vector3d> ja = Joints(body, a), jb = Joints(body, b);
  double worst = 0.0;
  for (size_t k = 0; k < ja.size(); ++k) worst = std::max(worst, (ja[k] - jb[k]).norm());
  return worst;
}

// Noise-free two-camera observations (320 x 240) of the body at a known pose.
struct RecoveryScene {
  const BodyModel& body = SharedTestBody();
  std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  std::unique_ptr<Renderer> renderer = energy_test::MakeBodyRenderer(body);
  std::vector<PreprocessedFrame> observations{2};
  BodyPose truth;

  RecoveryScene() {
    truth = body.skeleton.RestPose();
    const auto set = [&](const char* name, double value) {
      const int index = body.skeleton.DofIndex(name);
      CHECK_GE(index, 0) << name;
      truth[index] = value;
    };
    truth[4] = 0.3;  // turned about the vertical
    set("left_shoulder_flexion", 0.5);
    set("right_shoulder_abduction", 0.3);
    set("left_elbow_flexion", 0.7);
    set("right_elbow_flexion", 0.4);
    set("left_hip_flexion", 0.3);
    set("right_knee_flexion", 0.5);
    set("waist_flexion", 0.1);
    body.skeleton.ClampToLimits(&truth);
  }

  // Renders the observations, camera c seen through `observed_cameras[c]`.
  void Observe(const std::vector<Camera>& observed_cameras) {
    for (int c = 0; c < 2; ++c) {
      energy_test::RenderObservation(body, truth, observed_cameras[c], renderer.get(),
                                     &observations[c]);
    }
  }

  // A two-camera context of the observations at `start`.
  void MakeContext(const BodyPose& start, EnergyContext* context) const {
    energy_test::MakeContext(body, cameras, observations, StateFromBodyPose(StateLayout{2}, start),
                             context);
  }

  // The start: the truth moved by a few cm and ~10 degrees on several joints.
  BodyPose Perturbed() const {
    BodyPose start = truth;
    start.head<3>() += Eigen::Vector3d(0.03, -0.02, 0.025);
    start[4] += 0.06;
    const auto add = [&](const char* name, double value) {
      start[body.skeleton.DofIndex(name)] += value;
    };
    add("left_shoulder_flexion", -0.17);
    add("right_shoulder_abduction", 0.17);
    add("left_elbow_flexion", 0.17);
    add("right_hip_flexion", -0.15);
    add("left_knee_flexion", 0.17);
    add("waist_side_bend", 0.1);
    add("neck_flexion", 0.15);
    body.skeleton.ClampToLimits(&start);
    return start;
  }
};

struct Terms {
  std::vector<std::unique_ptr<Term>> owned;
  std::vector<Term*> pointers;
  explicit Terms(const std::vector<TermConfig>& configs) {
    TermRegistry registry;
    CHECK(RegisterBuiltinTerms(BuiltinTermOptions(), &registry).ok());
    CHECK(registry.CreateAll(configs, &owned).ok());
    for (auto& term : owned) pointers.push_back(term.get());
  }
};

TEST(SolverTest, RecoversAKnownPoseFromTwoCameras) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  const BodyPose start = scene.Perturbed();
  ASSERT_GT(WorstJointError(scene.body, start, scene.truth), 0.05);

  EnergyContext context;
  scene.MakeContext(start, &context);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 1.0}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  SolverOptions options;
  options.max_iterations = 30;
  SolverSummary summary;
  ASSERT_TRUE(SolvePose(options, terms.pointers, &renderer, &context, &summary).ok());
  LOG(INFO) << summary.BriefReport();

  const BodyPose result = context.state.head<36>();
  EXPECT_LT(WorstJointError(scene.body, result, scene.truth), 0.01);
  EXPECT_LT(summary.final_cost, 0.01 * summary.initial_cost);
  EXPECT_LT(context.state.tail<6>().norm(), 0.01);  // the cameras agree: no correction needed
  EXPECT_TRUE(scene.body.skeleton.WithinLimits(result));
  EXPECT_EQ(summary.terms.size(), 3u);
  EXPECT_GT(summary.accepted_steps, 0);
  // The maps are those of the solution: rendered depth matches the observation.
  const CameraData& camera = context.cameras[0];
  int close = 0, both = 0;
  for (int y = 0; y < camera.maps.depth.height(); y += 2) {
    for (int x = 0; x < camera.maps.depth.width(); x += 2) {
      if (!camera.maps.silhouette(x, y) || !scene.observations[0].foreground(x, y)) continue;
      ++both;
      close += std::abs(camera.maps.depth(x, y) - scene.observations[0].depth(x, y)) < 0.01;
    }
  }
  EXPECT_GT(close, 0.95 * both);
}

// Counts what the solver asks of its renderer and of one term (passed through).
class CountingRenderer : public BodyRenderer {
 public:
  explicit CountingRenderer(BodyRenderer* inner) : inner_(inner) {}
  void UpdateBody(const Eigen::Matrix3Xd& world_vertices) override {
    ++updates;
    inner_->UpdateBody(world_vertices);
  }
  void Render(const Camera& camera, int stride, RenderMaps* maps) override {
    ++renders;
    inner_->Render(camera, stride, maps);
  }
  int updates = 0, renders = 0;

 private:
  BodyRenderer* inner_;
};

class CountingTerm : public Term {
 public:
  explicit CountingTerm(Term* inner) : Term(inner->name(), inner->weight()), inner_(inner) {}
  Status BeginFrame(const EnergyContext& context) override { return inner_->BeginFrame(context); }
  void Associate(const EnergyContext& context) override {
    ++associations;
    inner_->Associate(context);
  }
  void Accumulate(const EnergyContext& context, NormalEquations* system) override {
    inner_->Accumulate(context, system);
  }
  double Cost(const EnergyContext& context) override { return inner_->Cost(context); }
  int associations = 0;

 private:
  Term* inner_;
};

// The state a solve stops at is rendered (the tracker checks the fit on those maps) but not
// associated again: one association per linearisation point before it. Its energy is reported
// with the last linearisation's associations, the cost that accepted the last step.
TEST(SolverTest, TheFinalStateIsRenderedButNotAssociatedAgain) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  EnergyContext context;
  scene.MakeContext(scene.Perturbed(), &context);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 1.0}});
  std::vector<std::unique_ptr<CountingTerm>> counting;
  std::vector<Term*> pointers;
  for (Term* term : terms.pointers) {
    counting.push_back(std::make_unique<CountingTerm>(term));
    pointers.push_back(counting.back().get());
  }
  MeshBodyRenderer mesh_renderer(scene.renderer.get(), 0);
  CountingRenderer renderer(&mesh_renderer);
  SolverOptions options;
  options.max_iterations = 30;
  SolverSummary summary;
  ASSERT_TRUE(SolvePose(options, pointers, &renderer, &context, &summary).ok());
  ASSERT_EQ(summary.termination, SolverTermination::kConverged);
  ASSERT_GT(summary.accepted_steps, 1);

  // A linearisation point at the start and after every accepted step but the last.
  EXPECT_EQ(renderer.updates, summary.accepted_steps + 1);
  EXPECT_EQ(renderer.renders, 2 * (summary.accepted_steps + 1));
  for (const auto& term : counting) EXPECT_EQ(term->associations, summary.accepted_steps);
  // A cost at each linearisation point and the final one.
  ASSERT_EQ(static_cast<int>(summary.costs.size()), summary.accepted_steps + 1);
  EXPECT_EQ(summary.costs.back(), summary.final_cost);
  EXPECT_LT(summary.final_cost, summary.costs[summary.costs.size() - 2]);
  // The final cost is the terms' energy at the final state with the held associations.
  double held = 0.0, terms_sum = 0.0;
  for (size_t t = 0; t < pointers.size(); ++t) {
    held += pointers[t]->Cost(context);
    terms_sum += summary.terms[t].cost;
  }
  EXPECT_NEAR(held, summary.final_cost, 1e-12 * summary.final_cost);
  EXPECT_NEAR(terms_sum, summary.final_cost, 1e-9 * summary.final_cost);
  // The maps are those of the final state: rendering it again changes no depth.
  const RenderMaps solved = context.cameras[0].maps;
  renderer.UpdateBody(context.vertices);
  renderer.Render(context.cameras[0].render_camera, options.render_stride,
                  &context.cameras[0].maps);
  const FloatImage& again = context.cameras[0].maps.depth;
  ASSERT_EQ(solved.depth.width(), again.width());
  ASSERT_EQ(solved.depth.height(), again.height());
  EXPECT_TRUE(std::equal(solved.depth.data(),
                         solved.depth.data() + static_cast<size_t>(again.width()) * again.height(),
                         again.data()));
}

// A deadline that has passed stops the solve after its first system, at a linearisation point
// (the maps are those of the state returned); a deadline far ahead changes nothing, bit for bit.
TEST(SolverTest, ADeadlineStopsTheSolveAtItsLastLinearisation) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  const BodyPose start = scene.Perturbed();
  StateLayout layout{2};
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 1.0}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  const auto solve = [&](std::chrono::steady_clock::time_point deadline, EnergyContext* context,
                         SolverSummary* summary) {
    energy_test::MakeContext(scene.body, scene.cameras, scene.observations,
                             StateFromBodyPose(layout, start), context);
    SolverOptions options;
    options.max_iterations = 30;
    options.deadline = deadline;
    ASSERT_TRUE(SolvePose(options, terms.pointers, &renderer, context, summary).ok());
  };
  EnergyContext free_context, late_context, past_context;
  SolverSummary free_summary, late_summary, past_summary;
  solve(std::chrono::steady_clock::time_point::max(), &free_context, &free_summary);
  solve(std::chrono::steady_clock::now() + std::chrono::hours(1), &late_context, &late_summary);
  solve(std::chrono::steady_clock::now(), &past_context, &past_summary);
  ASSERT_GT(free_summary.iterations, 2);
  EXPECT_NE(free_summary.termination, SolverTermination::kDeadline);
  EXPECT_EQ(late_summary.iterations, free_summary.iterations);
  EXPECT_EQ(late_context.state, free_context.state);

  EXPECT_EQ(past_summary.iterations, 1);
  EXPECT_EQ(past_summary.termination, SolverTermination::kDeadline);
  EXPECT_STREQ(SolverTerminationName(past_summary.termination), "deadline");
  EXPECT_EQ(past_summary.accepted_steps + past_summary.rejected_steps, 1);
  EXPECT_LE(past_summary.final_cost, past_summary.initial_cost);
  // The maps are rendered at the returned state: a fresh render of it gives the same depth.
  RenderMaps fresh;
  renderer.UpdateBody(past_context.vertices);
  renderer.Render(past_context.cameras[0].render_camera, past_context.cameras[0].render_stride,
                  &fresh);
  const FloatImage& kept = past_context.cameras[0].maps.depth;
  ASSERT_EQ(kept.width(), fresh.depth.width());
  int differ = 0;
  for (int y = 0; y < kept.height(); ++y) {
    for (int x = 0; x < kept.width(); ++x) differ += kept(x, y) != fresh.depth(x, y);
  }
  EXPECT_EQ(differ, 0);
}

// Coarse to fine: the first steps at stride 4, the rest at 2. The solution is as good as the
// fine solve's, and the solve ends at the fine stride (its maps hold every second pixel).
TEST(SolverTest, CoarseToFineEndsAtTheFineStride) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 1.0}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  double fine_cost = 0.0;
  for (const int coarse_stride : {0, 4}) {
    SCOPED_TRACE("coarse stride " + std::to_string(coarse_stride));
    EnergyContext context;
    scene.MakeContext(scene.Perturbed(), &context);
    SolverOptions options;
    options.max_iterations = 30;
    options.coarse_render_stride = coarse_stride;
    SolverSummary summary;
    ASSERT_TRUE(SolvePose(options, terms.pointers, &renderer, &context, &summary).ok());
    LOG(INFO) << summary.BriefReport();
    EXPECT_LT(WorstJointError(scene.body, context.state.head<36>(), scene.truth), 0.01);
    if (coarse_stride == 0) {
      fine_cost = summary.final_cost;
    } else {
      EXPECT_LT(summary.final_cost, 1.2 * fine_cost);
    }
    const CameraData& camera = context.cameras[0];
    EXPECT_EQ(camera.render_stride, 2);
    int off_coarse_grid = 0;
    for (int y = 0; y < camera.maps.silhouette.height(); y += 2) {
      for (int x = 2; x < camera.maps.silhouette.width(); x += 4) {
        off_coarse_grid += camera.maps.silhouette(x, y) != 0;
      }
    }
    EXPECT_GT(off_coarse_grid, 100);
  }
}

// A coarse stride that is not a multiple of the render stride, or a coarse phase as long as
// the whole solve, is refused.
TEST(SolverTest, CoarseToFineOptionsAreChecked) {
  SolverOptions options;
  options.coarse_render_stride = 3;
  EXPECT_FALSE(options.Validate().ok());
  options.coarse_render_stride = 4;
  EXPECT_TRUE(options.Validate().ok());
  options.coarse_iterations = options.max_iterations;
  EXPECT_FALSE(options.Validate().ok());
}

TEST(SolverTest, GaussNewtonAlsoConverges) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  EnergyContext context;
  scene.MakeContext(scene.Perturbed(), &context);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 1.0}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  SolverOptions options;
  options.levenberg_marquardt = false;
  options.max_iterations = 30;
  SolverSummary summary;
  ASSERT_TRUE(SolvePose(options, terms.pointers, &renderer, &context, &summary).ok());
  LOG(INFO) << summary.BriefReport();
  EXPECT_LT(WorstJointError(scene.body, context.state.head<36>(), scene.truth), 0.01);
  EXPECT_EQ(summary.rejected_steps, 0);
  // Its steps are taken uncosted, so the final energy is costed at the final state itself.
  EXPECT_GT(summary.final_cost, 0.0);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  EXPECT_EQ(summary.costs.back(), summary.final_cost);
}

// Camera 1 is 1.5 degrees and 2 cm off its calibration: its correction takes the error up and
// the body stays where camera 0 sees it.
TEST(SolverTest, RecoversACameraCorrection) {
  RecoveryScene scene;
  std::vector<Camera> observed = scene.cameras;
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.linear() = RotationFromVector(Eigen::Vector3d(0.0, 0.026, 0.01));
  error.translation() = Eigen::Vector3d(0.02, -0.01, 0.01);
  observed[1].world_from_camera = error * scene.cameras[1].world_from_camera;
  scene.Observe(observed);

  EnergyContext context;
  scene.MakeContext(scene.truth, &context);
  context.SetCorrectionPivot(scene.truth.head<3>());
  context.SetState(context.state);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}, {"camera_prior", 0.01}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  SolverOptions options;
  options.max_iterations = 30;
  SolverSummary summary;
  ASSERT_TRUE(SolvePose(options, terms.pointers, &renderer, &context, &summary).ok());
  LOG(INFO) << summary.BriefReport();

  EXPECT_LT(WorstJointError(scene.body, context.state.head<36>(), scene.truth), 0.01);
  // Camera 1 sees x through camera_from_world_1 * C_1; the truth is camera_from_world'_1, so
  // C_1 should be world_from_camera_1 * camera_from_world'_1 = error^-1 on the body.
  const Eigen::Isometry3d correction =
      CameraCorrection(context.layout, context.state, 1, context.correction_pivot);
  const Eigen::Isometry3d expected = error.inverse();
  for (const Eigen::Vector3d& joint : Joints(scene.body, scene.truth)) {
    EXPECT_LT((correction * joint - expected * joint).norm(), 0.005);
  }
}

TEST(SolverTest, InvalidInputsAreErrorsAndEmptyFramesAreNot) {
  RecoveryScene scene;
  scene.Observe(scene.cameras);
  EnergyContext context;
  StateLayout layout{2};
  const Eigen::VectorXd start = StateFromBodyPose(layout, scene.truth);
  energy_test::MakeContext(scene.body, scene.cameras, scene.observations, start, &context);
  Terms terms({{"depth", 1.0}, {"extra", 0.08}});
  MeshBodyRenderer renderer(scene.renderer.get(), 0);
  SolverSummary summary;

  SolverOptions bad;
  bad.max_iterations = 0;
  EXPECT_FALSE(SolvePose(bad, terms.pointers, &renderer, &context, &summary).ok());
  EnergyContext broken = context;
  broken.cameras[0].observation = nullptr;
  Status status = SolvePose(SolverOptions(), terms.pointers, &renderer, &broken, &summary);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("observation"), std::string::npos) << status.message();
  DepthTermOptions odd;
  odd.stride = 3;  // not a multiple of the render stride 2
  DepthTerm odd_term(odd);
  status = SolvePose(SolverOptions(), {&odd_term}, &renderer, &context, &summary);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("stride"), std::string::npos) << status.message();

  // Nobody in view: no residuals, the state stays.
  std::vector<PreprocessedFrame> empty(2);
  for (int c = 0; c < 2; ++c) {
    empty[c].depth.Resize(320, 240, 0.0f);
    empty[c].foreground.Resize(320, 240, 0);
    context.cameras[c].observation = &empty[c];
  }
  ASSERT_TRUE(SolvePose(SolverOptions(), terms.pointers, &renderer, &context, &summary).ok());
  EXPECT_EQ(summary.termination, SolverTermination::kNoResiduals);
  EXPECT_EQ(context.state, start);
}

}  // namespace
}  // namespace mocap
