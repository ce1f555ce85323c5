#pragma once

// Test fixture of the detection tests (not part of the library, not installed): the generated
// body, two Kinect v1 cameras, random poses and renders whose true part labels stand in for the
// classifier's output.

#include <memory>
#include <random>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/detection/joint_proposals.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace detection_test {

// The generated template body (6000 vertices), built once per process.
const BodyModel& SharedBody();

// Two Kinect v1 cameras (640x480) 2.5 m from (0, 0.9, 0), 1 m high, 90 degrees apart.
std::vector<Camera> TwoCameras();

// The rest pose with the joint DoFs uniform in [-amplitude, amplitude] (clamped to the limits)
// and the root turned by a uniform heading in [-max_heading, max_heading].
BodyPose RandomPose(const Skeleton& skeleton, double amplitude, double max_heading,
                    std::mt19937* rng);

// Renders the body at a pose into every camera; views[i] points into cameras[i] and maps[i].
class Scene {
 public:
  explicit Scene(const BodyModel& body);
  void Render(const BodyPose& pose, const std::vector<Camera>& cameras);
  std::vector<LabelledView> Views(const std::vector<Camera>& cameras) const;
  // Replaces a share of the labelled pixels by a uniformly random other part.
  void CorruptLabels(double share, std::mt19937* rng);
  // Swaps the left and right arm labels (upper arm, forearm, hand) in one camera's render: the
  // classifier's typical error (docs/detection.md).
  void MirrorArmLabels(int camera);
  std::vector<RenderMaps>& maps() { return maps_; }

 private:
  const BodyModel& body_;
  std::unique_ptr<Renderer> renderer_;
  std::vector<RenderMaps> maps_;
  Eigen::Matrix3Xd vertices_;
};

}  // namespace detection_test
}  // namespace mocap
