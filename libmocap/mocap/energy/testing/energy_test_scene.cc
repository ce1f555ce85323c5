#include "mocap/energy/testing/energy_test_scene.h"

#include <cmath>

#include <glog/logging.h>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"

namespace mocap {
namespace energy_test {

BodyModel MakeTestBody(int target_vertices) {
  BodyModel body;
  TemplateBodyOptions options;
  options.target_vertices = target_vertices;
  Status status = MakeTemplateBody(BodyShape(), options, &body);
  if (!status.ok()) {
    // The generator is still being tuned for small meshes; the default size is the one it meets.
    LOG(WARNING) << "template body of " << target_vertices << " vertices failed ("
                 << status.message() << "); using the default size";
    status = MakeTemplateBody(BodyShape(), &body);
  }
  CHECK(status.ok()) << status.message();
  return body;
}

const BodyModel& SharedTestBody() {
  static const BodyModel* body = new BodyModel(MakeTestBody(6000));
  return *body;
}

std::vector<Camera> TwoCameras(double scale) {
  std::vector<Camera> cameras(2);
  const Eigen::Vector3d target(0.0, 0.9, 0.0);
  for (int c = 0; c < 2; ++c) {
    const double angle = (c == 0 ? -45.0 : 45.0) * M_PI / 180.0;
    const Eigen::Vector3d eye(2.5 * std::sin(angle), 1.0, 2.5 * std::cos(angle));
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    Camera& camera = cameras[c];
    camera.name = c == 0 ? "left" : "right";
    camera.intrinsics = CameraIntrinsics::KinectV1().Scaled(scale);
    camera.world_from_camera.setIdentity();
    camera.world_from_camera.linear() << x, z.cross(x), z;
    camera.world_from_camera.translation() = eye;
  }
  return cameras;
}

BodyPose RandomPose(const Skeleton& skeleton, double amplitude, std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-amplitude, amplitude);
  BodyPose pose = skeleton.RestPose();
  for (int k = kNumRootDofs; k < kNumBodyDofs; ++k) pose[k] = uniform(*rng);
  pose[4] = uniform(*rng);  // root_ry: a turn about the vertical
  skeleton.ClampToLimits(&pose);
  return pose;
}

std::unique_ptr<Renderer> MakeBodyRenderer(const BodyModel& body) {
  auto renderer = std::make_unique<Renderer>();
  renderer->AddMesh(body.rest_vertices, body.triangles, MeshKind::kDynamic, &body.labels);
  renderer->Commit();
  return renderer;
}

void RenderObservation(const BodyModel& body, const BodyPose& pose, const Camera& camera,
                       Renderer* renderer, PreprocessedFrame* frame) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(body, posed, &vertices);
  renderer->UpdateVertices(0, vertices);
  renderer->Commit();
  RenderOptions options;
  options.output_normals = true;
  RenderMaps maps;
  renderer->Render(camera, options, &maps);

  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  *frame = PreprocessedFrame();
  frame->depth.Resize(width, height, 0.0f);
  frame->foreground.Resize(width, height, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!maps.silhouette(x, y)) continue;
      const float z = maps.depth(x, y);
      const Eigen::Vector3f point =
          camera.intrinsics.Unproject(Eigen::Vector2d(x, y), z).cast<float>();
      Eigen::Vector3f normal = maps.normal(x, y);
      if (normal.dot(point) > 0) normal = -normal;  // towards the camera
      frame->depth(x, y) = z;
      frame->foreground(x, y) = 1;
      frame->points.push_back(point);
      frame->point_normals.push_back(normal);
      frame->point_pixels.push_back(y * width + x);
      ++frame->num_foreground;
    }
  }
  frame->num_valid = frame->num_candidates = frame->num_foreground;
}

void MakeContext(const BodyModel& body, const std::vector<Camera>& cameras,
                 const std::vector<PreprocessedFrame>& observations, const Eigen::VectorXd& state,
                 EnergyContext* context) {
  CHECK_EQ(cameras.size(), observations.size());
  context->body = &body;
  context->layout.num_cameras = static_cast<int>(cameras.size());
  context->cameras.resize(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    context->cameras[c].camera = cameras[c];
    context->cameras[c].observation = &observations[c];
  }
  context->correction_pivot = state.head<3>();
  context->SetState(state);
}

void RenderContextMaps(Renderer* renderer, int stride, EnergyContext* context) {
  renderer->UpdateVertices(0, context->vertices);
  renderer->Commit();
  RenderOptions options;
  options.stride = stride;
  for (CameraData& camera : context->cameras) {
    camera.render_stride = stride;
    renderer->Render(camera.render_camera, options, &camera.maps);
  }
}

}  // namespace energy_test
}  // namespace mocap
