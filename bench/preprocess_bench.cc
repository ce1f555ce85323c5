// Cost of preprocessing one camera frame as the tracker does it (docs/preprocessing.md): a
// simulated Kinect v1 frame (640x480, builtin:two-kinect rig, the template body in the room,
// kinect-v1 noise), learned background, floor from the extrinsics, temporal denoising, points
// and normals at point stride 1, 2 or 4 (the argument; the tracker uses 4); the Region variants
// restrict the passes to the pixels that see within 0.3 m of the body (PixelBoundsOfPoints, as the
// tracker does while tracking, TrackerOptions::preprocess_region_margin_m):
//   build/bin/preprocess_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <glog/logging.h>

#include "mocap/body/body_shape.h"
#include "mocap/body/template_body.h"
#include "mocap/io/rig_io.h"
#include "mocap/preprocess/background_model.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/synth/simulator.h"

namespace {

using namespace mocap;  // NOLINT: a benchmark file

struct Frames {
  CameraRig rig = TwoKinectRig();
  std::vector<DepthImage> person;  // camera 0, the person in view, noise differing per frame
  FloatImage background;
  Eigen::Matrix3Xd body_in_camera;  // the rest pose's vertices in camera 0's frame

  Frames() {
    BodyModel body;
    CHECK(MakeTemplateBody(BodyShape(), &body).ok());
    SimulatorOptions options;
    std::shared_ptr<const FrameSimulator::Shared> shared;
    CHECK(FrameSimulator::MakeShared(body, rig, {Eigen::Vector3d::Zero()}, options, &shared).ok());
    FrameSimulator simulator(shared);
    std::vector<SimulatedView> views;
    BodyPose pose = body.skeleton.RestPose();
    BackgroundModel model;
    BodyPose away = pose;
    away[0] += 1000.0;  // out of view: the empty room, as the background learner sees it
    for (int k = 0; k < 10; ++k) {
      simulator.Simulate(away, k, &views);
      CHECK(model.AddFrame(views[0].depth).ok());
    }
    model.Build(&background);
    const Eigen::Isometry3d camera_from_world = rig.cameras[0].camera.camera_from_world();
    body_in_camera = camera_from_world * body.rest_vertices;
    for (int k = 0; k < 8; ++k) {
      pose[0] = 0.01 * k;  // a slow step sideways
      simulator.Simulate(pose, 100 + k, &views);
      person.push_back(views[0].depth);
    }
  }
};

const Frames& GetFrames() {
  static const Frames* frames = new Frames();
  return *frames;
}

void Run(benchmark::State& state, double region_margin_m) {
  const Frames& frames = GetFrames();
  PreprocessOptions options;
  options.floor = FloorSource::kExtrinsics;
  options.point_stride = static_cast<int>(state.range(0));
  Preprocessor preprocessor(frames.rig.cameras[0].camera, options);
  CHECK(preprocessor.SetBackground(frames.background).ok());
  if (region_margin_m >= 0.0) {
    const Eigen::AlignedBox2i pixels = PixelBoundsOfPoints(frames.rig.cameras[0].camera.intrinsics,
                                                           frames.body_in_camera, region_margin_m);
    preprocessor.SetRegionOfInterest(pixels);
    state.counters["region_px"] = static_cast<double>(pixels.sizes().prod());
  }
  PreprocessedFrame frame;
  size_t k = 0;
  for (auto _ : state) {
    CHECK(preprocessor.Process(frames.person[k++ % frames.person.size()], &frame).ok());
  }
  state.counters["foreground"] = frame.num_foreground;
  state.counters["points"] = static_cast<double>(frame.points.size());
}

void BM_Preprocess(benchmark::State& state) { Run(state, -1.0); }
void BM_PreprocessRegion(benchmark::State& state) { Run(state, 0.3); }

}  // namespace

BENCHMARK(BM_Preprocess)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PreprocessRegion)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
