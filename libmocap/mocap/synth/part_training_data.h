#pragma once

// Training images for the body-part forest (detection/part_forest.h; docs/detection.md): the
// generated body in random shapes and poses, seen from random places around it by a simulated
// Kinect v1, with the true part of every pixel.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/body_shape.h"
#include "mocap/body/motion.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/synth/kinect_noise.h"

namespace mocap {

struct PartTrainingDataOptions {
  // Distinct bodies (building one takes about a second). Body 0 is the default shape; the others
  // draw every BodyShape field uniformly from its range shrunk towards the default by
  // shape_spread (1 = the whole range BodyShape::Validate accepts, 0 = the default body).
  int num_shapes = 6;
  double shape_spread = 0.6;
  // Vertices of each generated body (TemplateBodyOptions::target_vertices); fewer build faster.
  int body_vertices = 6000;
  // Motion specs (LoadMotion: "builtin:NAME", .bvh, poses .csv); empty = every built-in motion.
  std::vector<std::string> motions;
  // A folder whose .bvh clips (the CMU clips of ../shared/data/motion/cmu) are added to the
  // motions, retargeted; "" = none. A clip that fails to load is an error.
  std::string motion_dir;
  // Camera placement around the subject's pelvis: horizontal distance, height above the floor, and
  // a random aim point within this many metres of the pelvis (so the body is not always centred).
  double min_distance = 1.5;
  double max_distance = 4.0;
  double min_camera_height = 0.6;
  double max_camera_height = 1.8;
  double aim_jitter = 0.2;
  CameraIntrinsics intrinsics = CameraIntrinsics::KinectV1();
  // Apply the Kinect v1 model (synth/kinect_noise.h); false = the ideal depth.
  bool kinect_noise = true;
  KinectNoiseOptions kinect;
  // Seed of every random choice; image i depends only on the seed and i.
  uint64_t seed = 1;

  Status Validate() const;
};

// What one training image shows.
struct PartTrainingSampleInfo {
  int shape = 0;   // index of the body
  int motion = 0;  // index into motion_names()
  int frame = 0;
  Camera camera;
};

// Builds the bodies and loads the motions once; Generate() then renders any image by its index.
// Not thread-safe (it reuses one renderer per body and its buffers): use one object per thread.
class PartTrainingData {
 public:
  static Status Create(const PartTrainingDataOptions& options,
                       std::unique_ptr<PartTrainingData>* data);
  ~PartTrainingData();

  // Image `index`: depth in metres (0 = no measurement) and labels (PartIndex, kNoPart where the
  // pixel shows no body or has no depth). Deterministic in (seed, index). Allocates only when the
  // image size changes.
  void Generate(uint64_t index, FloatImage* depth, LabelImage* labels,
                PartTrainingSampleInfo* info = nullptr);

  int num_shapes() const;
  const BodyShape& shape(int i) const;
  const std::vector<std::string>& motion_names() const;
  const PartTrainingDataOptions& options() const;

 private:
  PartTrainingData();
  Status LoadMotions();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocap
