#include "mocap/detection/testing/detection_test_scene.h"

#include <cmath>

#include <glog/logging.h>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"

namespace mocap {
namespace detection_test {

const BodyModel& SharedBody() {
  static const BodyModel* body = [] {
    auto* model = new BodyModel;
    TemplateBodyOptions options;
    options.target_vertices = 6000;
    Status status = MakeTemplateBody(BodyShape(), options, model);
    if (!status.ok()) status = MakeTemplateBody(BodyShape(), model);
    CHECK(status.ok()) << status.message();
    return model;
  }();
  return *body;
}

std::vector<Camera> TwoCameras() {
  std::vector<Camera> cameras(2);
  const Eigen::Vector3d target(0.0, 0.9, 0.0);
  for (int c = 0; c < 2; ++c) {
    const double angle = (c == 0 ? -45.0 : 45.0) * M_PI / 180.0;
    const Eigen::Vector3d eye(2.5 * std::sin(angle), 1.0, 2.5 * std::cos(angle));
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    Camera& camera = cameras[c];
    camera.name = c == 0 ? "left" : "right";
    camera.intrinsics = CameraIntrinsics::KinectV1();
    camera.world_from_camera.setIdentity();
    camera.world_from_camera.linear() << x, z.cross(x), z;
    camera.world_from_camera.translation() = eye;
  }
  return cameras;
}

BodyPose RandomPose(const Skeleton& skeleton, double amplitude, double max_heading,
                    std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-amplitude, amplitude);
  std::uniform_real_distribution<double> heading(-max_heading, max_heading);
  BodyPose pose = skeleton.RestPose();
  for (int k = kNumRootDofs; k < kNumBodyDofs; ++k) pose[k] = uniform(*rng);
  pose[4] = heading(*rng);
  skeleton.ClampToLimits(&pose);
  return pose;
}

Scene::Scene(const BodyModel& body) : body_(body), renderer_(std::make_unique<Renderer>()) {
  renderer_->AddMesh(body.rest_vertices, body.triangles, MeshKind::kDynamic, &body.labels);
  renderer_->Commit();
}

void Scene::Render(const BodyPose& pose, const std::vector<Camera>& cameras) {
  PosedSkeleton posed;
  posed.Compute(body_.skeleton, pose);
  SkinVertices(body_, posed, &vertices_);
  renderer_->UpdateVertices(0, vertices_);
  renderer_->Commit();
  RenderOptions options;
  options.output_triangles = false;
  maps_.resize(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    maps_[c].Invalidate();  // CorruptLabels may have written into the labels
    renderer_->Render(cameras[c], options, &maps_[c]);
  }
}

std::vector<LabelledView> Scene::Views(const std::vector<Camera>& cameras) const {
  std::vector<LabelledView> views(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    views[c].camera = &cameras[c];
    views[c].depth = &maps_[c].depth;
    views[c].labels = &maps_[c].part;
  }
  return views;
}

void Scene::CorruptLabels(double share, std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::uniform_int_distribution<int> other(1, kNumParts - 1);
  for (RenderMaps& maps : maps_) {
    uint8_t* labels = maps.part.data();
    for (size_t i = 0; i < maps.part.size(); ++i) {
      if (labels[i] >= kNumParts || uniform(*rng) >= share) continue;
      labels[i] = static_cast<uint8_t>((labels[i] + other(*rng)) % kNumParts);
    }
  }
}

void Scene::MirrorArmLabels(int camera) {
  LabelImage& part = maps_[camera].part;
  for (size_t i = 0; i < part.size(); ++i) {
    uint8_t& label = part.data()[i];
    if (label >= PartIndex(Part::kLeftUpperArm) && label <= PartIndex(Part::kRightHand)) {
      label = label < PartIndex(Part::kRightUpperArm) ? label + 3 : label - 3;
    }
  }
}

}  // namespace detection_test
}  // namespace mocap
