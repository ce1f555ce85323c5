#pragma once

// Test fixture of the energy tests and of bench/energy_bench (not part of the library, not
// installed): the generated body, a two-camera rig like builtin:two-kinect, and noise-free
// "observations" made by rendering the body.

#include <memory>
#include <random>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/energy/term.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace energy_test {

// The generated template body with about `target_vertices` vertices.
BodyModel MakeTestBody(int target_vertices);
// MakeTestBody(6000), built once per process (not TestBody: gtest owns that name).
const BodyModel& SharedTestBody();

// Two cameras 2.5 m from the subject, 1 m high, 90 degrees apart, looking at (0, 0.9, 0), with
// the Kinect v1 intrinsics scaled by `scale` (1 = 640x480).
std::vector<Camera> TwoCameras(double scale);

// The rest pose with the joint DoFs drawn uniformly in [-amplitude, amplitude] (radians, clamped
// to the limits), the root turned by up to +-amplitude about the vertical.
BodyPose RandomPose(const Skeleton& skeleton, double amplitude, std::mt19937* rng);

// A renderer holding `body` (at its rest pose) as mesh 0, committed.
std::unique_ptr<Renderer> MakeBodyRenderer(const BodyModel& body);

// Renders the body skinned at `pose` into `camera` (full resolution) and turns the render into
// what the preprocessor would give for a perfect sensor: depth, foreground = silhouette, normals
// (towards the camera) and the points of every foreground pixel.
void RenderObservation(const BodyModel& body, const BodyPose& pose, const Camera& camera,
                       Renderer* renderer, PreprocessedFrame* frame);

// A context over `cameras` and `observations` (one each) for `body`, its state set to `state`.
void MakeContext(const BodyModel& body, const std::vector<Camera>& cameras,
                 const std::vector<PreprocessedFrame>& observations, const Eigen::VectorXd& state,
                 EnergyContext* context);

// Renders the context's maps at its current state (the solver's relinearisation, for tests).
void RenderContextMaps(Renderer* renderer, int stride, EnergyContext* context);

}  // namespace energy_test
}  // namespace mocap
