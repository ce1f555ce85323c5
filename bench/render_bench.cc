// Speed of the renderer on the generated template body (builtin:default, ~12k vertices) seen by a
// Kinect v1 (640x480, f = 580 px) 2.5 m away, 1 m high, as in the builtin:two-kinect rig:
//   build/bin/render_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Figures and their meaning: docs/rendering.md.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <glog/logging.h>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/render/renderer.h"

namespace {

using mocap::MeshKind;
using mocap::RenderMaps;
using mocap::RenderOptions;

// The body in its rest pose and in a second pose (for refits), a room, and the camera.
struct Fixture {
  mocap::BodyModel body;
  Eigen::Matrix3Xd rest_vertices;
  Eigen::Matrix3Xd posed_vertices;
  mocap::Camera camera;
  Eigen::AlignedBox2i body_roi;  // the body's projected bounds plus a margin

  Fixture() {
    const mocap::Status status = mocap::MakeTemplateBody(mocap::BodyShape(), &body);
    CHECK(status.ok()) << status.message();
    mocap::PosedSkeleton posed;
    mocap::BodyPose pose = body.skeleton.RestPose();
    posed.Compute(body.skeleton, pose);
    mocap::SkinVertices(body, posed, &rest_vertices);
    const auto set = [&](const char* name, double radians) {
      const int index = body.skeleton.DofIndex(name);
      CHECK_GE(index, 0) << name;
      pose[index] = radians;
    };
    set("left_shoulder_flexion", 0.5);
    set("right_elbow_flexion", 0.8);
    set("left_hip_flexion", 0.3);
    set("right_knee_flexion", 0.4);
    set("upper_back_twist", 0.2);
    posed.Compute(body.skeleton, pose);
    mocap::SkinVertices(body, posed, &posed_vertices);

    camera.intrinsics = mocap::CameraIntrinsics::KinectV1();
    const Eigen::Vector3d eye(0.0, 1.0, 2.5), target(0.0, 0.9, 0.0);
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    camera.world_from_camera.linear() << x, z.cross(x), z;
    camera.world_from_camera.translation() = eye;

    const Eigen::AlignedBox3d bounds(rest_vertices.rowwise().minCoeff(),
                                     rest_vertices.rowwise().maxCoeff());
    for (int i = 0; i < 8; ++i) {
      Eigen::Vector2d pixel;
      CHECK(camera.intrinsics.Project(
          camera.camera_from_world() *
              bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)),
          &pixel));
      body_roi.extend(pixel.cast<int>());
    }
    body_roi.min() -= Eigen::Vector2i(4, 4);
    body_roi.max() += Eigen::Vector2i(4, 4);
  }

  std::unique_ptr<mocap::Renderer> MakeRenderer(bool with_room) const {
    auto renderer = std::make_unique<mocap::Renderer>();
    renderer->AddMesh(rest_vertices, body.triangles, MeshKind::kDynamic, &body.labels);
    if (with_room) {
      // Floor and two walls, 3 m around the subject.
      const auto quad = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b) {
        Eigen::Matrix3Xd v(3, 4);
        v << c - a - b, c + a - b, c + a + b, c - a + b;
        Eigen::Matrix3Xi t(3, 2);
        t << 0, 0, 1, 2, 2, 3;
        renderer->AddMesh(v, t, MeshKind::kStatic);
      };
      quad({0, 0, 0}, {4, 0, 0}, {0, 0, -4});
      quad({0, 2, -3}, {4, 0, 0}, {0, 2, 0});
      quad({-3, 2, 0}, {0, 0, 4}, {0, 2, 0});
    }
    renderer->Commit();
    return renderer;
  }
};

const Fixture& GetFixture() {
  static const Fixture* fixture = new Fixture();
  return *fixture;
}

// The fastest repetition: on a shared machine the least disturbed one (medians are reported too).
double Min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// Pixels that see the body, and rays cast.
void Report(benchmark::State& state, const RenderMaps& maps) {
  int hits = 0;
  for (size_t i = 0; i < maps.depth.size(); ++i) hits += maps.depth.data()[i] > 0 ? 1 : 0;
  state.counters["hits"] = hits;
  state.counters["rays"] = static_cast<double>(maps.rays_cast());
}

// args: packet size (1, 8, 16)
void BM_RenderFullFrame(benchmark::State& state) {
  const Fixture& fixture = GetFixture();
  const auto renderer = fixture.MakeRenderer(false);
  RenderOptions options;
  options.packet_size = static_cast<int>(state.range(0));
  RenderMaps maps;
  for (auto _ : state) {
    renderer->Render(fixture.camera, options, &maps);
    benchmark::DoNotOptimize(maps.depth.data());
  }
  Report(state, maps);
}
BENCHMARK(BM_RenderFullFrame)
    ->Arg(16)
    ->Arg(8)
    ->Arg(1)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond);

// Every pixel's ray cast (no cropping to the body's bounds), for comparison.
void BM_RenderFullFrameUncropped(benchmark::State& state) {
  const Fixture& fixture = GetFixture();
  const auto renderer = fixture.MakeRenderer(false);
  RenderOptions options;
  options.crop_to_bounds = false;
  RenderMaps maps;
  for (auto _ : state) {
    renderer->Render(fixture.camera, options, &maps);
    benchmark::DoNotOptimize(maps.depth.data());
  }
  Report(state, maps);
}
BENCHMARK(BM_RenderFullFrameUncropped)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond);

// The tracker's render: every second pixel of a region of interest around the body, with
// Embree packets of `packet_size` rays, on `threads` threads (its rows in bands over the pool).
void RenderRoiStride2(benchmark::State& state, int packet_size, int threads) {
  const Fixture& fixture = GetFixture();
  const auto renderer = fixture.MakeRenderer(false);
  RenderOptions options;
  options.stride = 2;
  options.roi = fixture.body_roi;
  options.packet_size = packet_size;
  options.threads = threads;
  RenderMaps maps;
  for (auto _ : state) {
    renderer->Render(fixture.camera, options, &maps);
    benchmark::DoNotOptimize(maps.depth.data());
  }
  Report(state, maps);
}

// Arg: packet size, one thread.
void BM_RenderRoiStride2(benchmark::State& state) {
  RenderRoiStride2(state, static_cast<int>(state.range(0)), 1);
}
BENCHMARK(BM_RenderRoiStride2)
    ->Arg(16)
    ->Arg(8)
    ->Arg(1)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond);

// Arg: threads, packets of 16: how far a render of one camera scales.
void BM_RenderRoiStride2Threads(benchmark::State& state) {
  RenderRoiStride2(state, 16, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_RenderRoiStride2Threads)
    ->Arg(1)
    ->Arg(2)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The simulator's render: body, floor and walls, all maps including normals; args: threads.
void BM_RenderRoomAllMaps(benchmark::State& state) {
  const Fixture& fixture = GetFixture();
  const auto renderer = fixture.MakeRenderer(true);
  RenderOptions options;
  options.output_normals = true;
  options.threads = static_cast<int>(state.range(0));
  RenderMaps maps;
  for (auto _ : state) {
    renderer->Render(fixture.camera, options, &maps);
    benchmark::DoNotOptimize(maps.depth.data());
  }
}
BENCHMARK(BM_RenderRoomAllMaps)
    ->Arg(1)
    ->Arg(2)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A new pose per frame: write the skinned vertices into Embree and refit the BVH.
void BM_UpdateVerticesAndCommit(benchmark::State& state) {
  const Fixture& fixture = GetFixture();
  const auto renderer = fixture.MakeRenderer(false);
  bool posed = false;
  for (auto _ : state) {
    posed = !posed;
    renderer->UpdateVertices(0, posed ? fixture.posed_vertices : fixture.rest_vertices);
    renderer->Commit();
  }
}
BENCHMARK(BM_UpdateVerticesAndCommit)
    ->ComputeStatistics("min", Min)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  GetFixture();  // build the body before any timing
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
