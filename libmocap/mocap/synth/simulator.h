#pragma once

// The sequence simulator behind mocap-synth (DESIGN.md §5, §7, §8; docs/simulator.md): a body
// moving through a motion, seen by a rig of simulated Kinect v1 sensors in a room, written as a
// sequence folder with its ground truth.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/body/motion.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"
#include "mocap/synth/kinect_noise.h"
#include "mocap/synth/scene.h"

namespace mocap {

// What the depth sensor adds to the ideal depth.
enum class SensorNoise {
  kNone,      // the rendered depth rounded to millimetres: no noise, no dropouts, no range limit
  kKinectV1,  // the Kinect v1 model of kinect_noise.h
};
// "none" or "kinect-v1"; false otherwise.
bool ParseSensorNoise(const std::string& text, SensorNoise* noise);
const char* SensorNoiseName(SensorNoise noise);

struct SimulatorOptions {
  SensorNoise noise = SensorNoise::kKinectV1;
  KinectNoiseOptions kinect;
  // Seed of every random draw; each camera and frame derives its own (NoiseSeed), so a sequence
  // is reproducible and does not depend on the number of threads.
  uint64_t seed = 1;
  // First motion frame (at the motion's own rate) and number of output frames at the rig's rate;
  // 0 frames = up to the end of the motion. The motion is resampled to the rig's fps when the
  // two differ (linear in the DoFs, slerp for the root rotation).
  int start = 0;
  int frames = 0;
  // Write the colour images (for the rig's cameras that have colour).
  bool write_color = true;
  SceneOptions scene;
  ShadingOptions shading;
  // Robustness scenarios (frame ranges [begin, end) of the output): frames in which the person is
  // out of every camera's view (the body is moved 1 km away before rendering; truth/ keeps the
  // real pose), and cameras that deliver empty frames (depth 0, colour black) for a while.
  struct FrameRange {
    int begin = 0;
    int end = 0;
  };
  struct DarkCamera {
    int camera = 0;  // rig index
    FrameRange frames;
  };
  std::vector<FrameRange> absent;
  std::vector<DarkCamera> dark;
  // Also write truth/joints_<camera>.csv: the truth joints in each camera's frame (what a
  // per-camera skeleton tracker reports; input of mocap-calibrate --joints).
  bool camera_joints = false;
  // Worker threads (frames are simulated in parallel and written in order); 0 = TBB's default.
  int threads = 0;
  // Called after each written frame with (frames written, total), from one thread.
  std::function<void(int, int)> progress;

  Status Validate() const;
};

// Bookkeeping of FrameSimulator::Simulate: which static render a view's maps were built from and
// the rectangle (rows begin..end, columns x_begin..x_end, ends exclusive) the body covered, so
// the next frame restores only that.
struct CompositeRows {
  const void* source = nullptr;
  int begin = 0;
  int end = 0;
  int x_begin = 0;
  int x_end = 0;
};

// One camera's output of one frame.
struct SimulatedView {
  RenderMaps maps;           // the ideal render of body + scene (depth, normal, labels, ids)
  LabelImage projector_lit;  // 1 where the camera's own projector lights the surface
  LabelImage other_lit;      // 1 where another camera's projector does (interference only)
  DepthImage depth;          // the measurement (millimetres)
  ColorImage color;          // registered or the colour camera's own image; empty without colour
  CompositeRows composite_rows;  // bookkeeping of Simulate()
};

// Mesh ids in SimulatedView::maps.mesh.
constexpr int kSimBodyMesh = 0;
constexpr int kSimSceneMesh = 1;

// Renders, corrupts and shades single frames. Build the Shared part with MakeShared(), then one
// FrameSimulator per thread (its buffers are reused, so Simulate() does not allocate after the
// first frame). Objects made with the same Shared data can run concurrently.
class FrameSimulator {
 public:
  // What every FrameSimulator of a sequence shares: the scene and its renders into every camera
  // and colour camera, which never change.
  struct Shared;

  // Builds the scene for the motion's root positions and renders its static part once.
  static Status MakeShared(const BodyModel& body, const CameraRig& rig,
                           const std::vector<Eigen::Vector3d>& subject_positions,
                           const SimulatorOptions& options, std::shared_ptr<const Shared>* shared);

  explicit FrameSimulator(std::shared_ptr<const Shared> shared);
  ~FrameSimulator();

  // Simulates every camera at `pose`; `frame` only seeds the noise.
  void Simulate(const BodyPose& pose, int frame, std::vector<SimulatedView>* views);

  const StaticScene& scene() const;
  // The posed body of the last Simulate() (world metres).
  const Eigen::Matrix3Xd& body_vertices() const { return vertices_; }

 private:
  std::shared_ptr<const Shared> shared_;
  Renderer renderer_;  // the body alone; the scene comes from the shared static renders
  int body_mesh_ = -1;
  PosedSkeleton posed_;
  Eigen::Matrix3Xd vertices_, normals_;
  RenderMaps body_maps_;
  RenderMaps color_maps_;  // for colour cameras not registered to depth
  CompositeRows color_rows_;
  LabelImage scratch_lit_;  // one other projector's light, for interference
  KinectNoise noise_;
};

// The pose of a motion at a time (seconds from its first frame), interpolated between frames.
BodyPose InterpolateMotion(const Motion& motion, double time);

// Number of output frames at `fps` from motion frame `start` to the end of the motion.
int AvailableFrames(const Motion& motion, double fps, int start);

// Simulates the sequence and writes out_dir (DESIGN.md §5): rig.yaml, <cam>/depth, <cam>/color,
// <cam>/frames.csv, truth/joints.csv (the 15 evaluation joints, the subject's sites),
// truth/poses.csv (frame, time, the 36 named DoFs), truth/body/ (the subject) and sequence.yaml.
// Everything is written into a temporary folder next to out_dir that is swapped in only when
// complete (StagedFolder): an error or an interrupt leaves the old folder as it was. An existing
// out_dir must be empty or a sequence written by mocap-synth with nothing added to it
// (SimulatedSequenceKind).
OutputKind SimulatedSequenceKind();
Status SimulateSequence(const BodyModel& subject, const Motion& motion, const CameraRig& rig,
                        const SimulatorOptions& options, const std::string& out_dir);

}  // namespace mocap
