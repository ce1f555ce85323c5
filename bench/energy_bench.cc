// Cost of one linearisation of the tracker's energy (docs/energy.md): the generated body
// (builtin:default, ~12k vertices) seen by two Kinect v1 cameras (640x480) as in builtin:two-kinect,
// the observation rendered at a pose a few degrees away (so both the depth and the extra term have
// work), one thread:
//   build/bin/energy_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Stages: BM_Render (update + both cameras), BM_SetState (skinning, normals), BM_DepthAssociate,
// BM_DepthAccumulate, BM_ExtraAssociate (kd-tree build + queries), BM_ExtraAccumulate, BM_Solve
// (damped LDLT of the 42 x 42 system) and BM_Linearise (render + associate + accumulate, all terms).
// The argument is the pixel stride.
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Cholesky>
#include <glog/logging.h>

#include "mocap/energy/builtin_terms.h"
#include "mocap/energy/testing/energy_test_scene.h"
#include "mocap/energy/solver.h"

namespace {

using namespace mocap;  // NOLINT: a benchmark file

struct Fixture {
  BodyModel body = energy_test::MakeTestBody(12000);
  std::vector<Camera> cameras = energy_test::TwoCameras(1.0);
  std::unique_ptr<Renderer> renderer = energy_test::MakeBodyRenderer(body);
  std::vector<PreprocessedFrame> observations{2};
  EnergyContext context;
  DepthTerm depth;
  ExtraTerm extra{ExtraTermOptions(), 0.08};
  PreviousTerm previous{12.33};
  TemporalTerm temporal{TemporalTermOptions(), 11.5};
  CameraPriorTerm camera_prior;
  std::vector<Term*> terms{&depth, &extra, &previous, &temporal, &camera_prior};
  int stride = -1;

  Fixture() {
    BodyPose pose = body.skeleton.RestPose();
    const auto set = [&](BodyPose* p, const char* name, double value) {
      (*p)[body.skeleton.DofIndex(name)] += value;
    };
    set(&pose, "left_shoulder_flexion", 0.5);
    set(&pose, "right_elbow_flexion", 0.6);
    set(&pose, "left_hip_flexion", 0.3);
    BodyPose observed = pose;
    observed.head<3>() += Eigen::Vector3d(0.02, 0.0, 0.02);
    set(&observed, "left_shoulder_flexion", 0.1);
    set(&observed, "right_elbow_flexion", -0.1);
    set(&observed, "right_knee_flexion", 0.15);
    for (int c = 0; c < 2; ++c) {
      energy_test::RenderObservation(body, observed, cameras[c], renderer.get(),
                                     &observations[c]);
    }
    StateLayout layout{2};
    energy_test::MakeContext(body, cameras, observations, StateFromBodyPose(layout, pose),
                             &context);
    for (int k = 0; k < 5; ++k) {
      context.history.Push(1.0 - (5 - k) / 30.0, context.state, 5);
    }
    context.time = 1.0;
  }

  void Setup(int new_stride) {
    if (stride == new_stride) return;
    stride = new_stride;
    energy_test::RenderContextMaps(renderer.get(), stride, &context);
    for (Term* term : terms) CHECK(term->BeginFrame(context).ok());
    for (Term* term : terms) term->Associate(context);
  }
};

Fixture& GetFixture() {
  static Fixture* fixture = new Fixture;
  return *fixture;
}

void BM_Render(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  MeshBodyRenderer renderer(f.renderer.get(), 0);
  for (auto _ : state) {
    renderer.UpdateBody(f.context.vertices);
    for (CameraData& camera : f.context.cameras) {
      renderer.Render(camera.render_camera, f.stride, &camera.maps);
    }
  }
}

void BM_SetState(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  const Eigen::VectorXd q = f.context.state;
  for (auto _ : state) f.context.SetState(q);
}

void BM_DepthAssociate(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  for (auto _ : state) f.depth.Associate(f.context);
  state.counters["pixels"] = f.depth.num_pixels();
}

void BM_DepthAccumulate(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  f.depth.Associate(f.context);
  NormalEquations system;
  for (auto _ : state) {
    system.Reset(f.context.layout.size());
    f.depth.Accumulate(f.context, &system);
  }
  state.counters["pixels"] = f.depth.num_pixels();
}

void BM_ExtraAssociate(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  for (auto _ : state) f.extra.Associate(f.context);
  state.counters["points"] = f.extra.num_points();
}

void BM_ExtraAccumulate(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  f.extra.Associate(f.context);
  NormalEquations system;
  for (auto _ : state) {
    system.Reset(f.context.layout.size());
    f.extra.Accumulate(f.context, &system);
  }
  state.counters["points"] = f.extra.num_points();
}

void BM_Solve(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  NormalEquations system;
  system.Reset(f.context.layout.size());
  for (Term* term : f.terms) term->Accumulate(f.context, &system);
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Upper> ldlt(system.size());
  Eigen::MatrixXd damped(system.size(), system.size());
  Eigen::VectorXd delta(system.size());
  for (auto _ : state) {
    damped = system.jtj;
    damped.diagonal() += 1e-3 * system.jtj.diagonal().cwiseMax(1e-6);
    ldlt.compute(damped);
    delta = ldlt.solve(-system.jtr);
    benchmark::DoNotOptimize(delta.data());
  }
}

void BM_Linearise(benchmark::State& state) {
  Fixture& f = GetFixture();
  f.Setup(static_cast<int>(state.range(0)));
  MeshBodyRenderer renderer(f.renderer.get(), 0);
  NormalEquations system;
  for (auto _ : state) {
    renderer.UpdateBody(f.context.vertices);
    for (CameraData& camera : f.context.cameras) {
      renderer.Render(camera.render_camera, f.stride, &camera.maps);
    }
    for (Term* term : f.terms) term->Associate(f.context);
    system.Reset(f.context.layout.size());
    for (Term* term : f.terms) term->Accumulate(f.context, &system);
  }
  state.counters["residuals"] = system.residuals;
}

BENCHMARK(BM_Render)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SetState)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthAssociate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthAccumulate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExtraAssociate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExtraAccumulate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Solve)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Linearise)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
