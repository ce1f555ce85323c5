// ICP on clouds rendered (with occlusion) from the default body in a room, seen by the two
// Kinects of the default rig: the situation calibration meets in practice.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/template_body.h"
#include "mocap/calibration/icp.h"
#include "mocap/core/rotation.h"
#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

// A quad as two triangles, counter-clockwise seen from the side `normal` points to.
void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
             const Eigen::Vector3d& d, Renderer* renderer) {
  Eigen::Matrix3Xd vertices(3, 4);
  vertices << a, b, c, d;
  Eigen::Matrix3Xi triangles(3, 2);
  triangles << 0, 0, 1, 2, 2, 3;
  renderer->AddMesh(vertices, triangles, MeshKind::kStatic);
}

// Every `stride`-th pixel of a render as points with normals (turned towards the camera) in the
// camera frame, with 2 mm noise along the ray.
void CloudFromRender(const RenderMaps& maps, const CameraIntrinsics& k, int stride, uint32_t seed,
                     Eigen::Matrix3Xd* points, Eigen::Matrix3Xd* normals) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Eigen::Vector3d> p, n;
  for (int y = 0; y < maps.depth.height(); y += stride) {
    for (int x = 0; x < maps.depth.width(); x += stride) {
      const float z = maps.depth(x, y);
      if (z <= 0.0f || z > 4.5f) continue;
      const Eigen::Vector3d point = k.Unproject(Eigen::Vector2d(x, y), z + noise(rng));
      Eigen::Vector3d normal = maps.normal(x, y).cast<double>();
      if (normal.dot(point) > 0.0) normal = -normal;
      p.push_back(point);
      n.push_back(normal);
    }
  }
  points->resize(3, p.size());
  normals->resize(3, n.size());
  for (size_t i = 0; i < p.size(); ++i) {
    points->col(i) = p[i];
    normals->col(i) = n[i];
  }
}

TEST(AlignPointToPlaneRendered, BodyInARoomSeenByTwoKinects) {
  TemplateBodyOptions body_options;
  body_options.target_vertices = 6000;  // quick to build; the shape detail does not matter here
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
  Renderer renderer;
  renderer.AddMesh(body.rest_vertices, body.triangles, MeshKind::kDynamic);
  // Floor and the three walls of a 6 x 6 m room around the subject, all facing inwards.
  const double w = 3.0, h = 2.6;
  AddQuad({-w, 0, -w}, {-w, 0, w}, {w, 0, w}, {w, 0, -w}, &renderer);    // floor, normal +y
  AddQuad({-w, 0, -w}, {w, 0, -w}, {w, h, -w}, {-w, h, -w}, &renderer);  // back, +z
  AddQuad({-w, 0, w}, {-w, 0, -w}, {-w, h, -w}, {-w, h, w}, &renderer);  // left, +x
  AddQuad({w, 0, -w}, {w, 0, w}, {w, h, w}, {w, h, -w}, &renderer);      // right, -x
  renderer.Commit();

  const CameraRig rig = TwoKinectRig();
  const Camera& a = rig.cameras[0].camera;
  const Camera& b = rig.cameras[1].camera;
  RenderOptions render_options;
  render_options.crop_to_bounds = false;
  render_options.output_normals = true;
  render_options.output_labels = false;
  RenderMaps maps;
  IcpFrame frame;
  renderer.Render(a, render_options, &maps);
  CloudFromRender(maps, a.intrinsics, 2, 1, &frame.source_points, &frame.source_normals);
  renderer.Render(b, render_options, &maps);
  CloudFromRender(maps, b.intrinsics, 2, 2, &frame.target_points, &frame.target_normals);
  const Eigen::Isometry3d truth = b.camera_from_world() * a.world_from_camera;

  Eigen::Isometry3d off = Eigen::Isometry3d::Identity();
  off.linear() = RotationFromVector(Eigen::Vector3d(1, -2, 1.5).normalized() * 3.0 * M_PI / 180);
  off.translation() = Eigen::Vector3d(-1, 1, 2).normalized() * 0.05;
  Eigen::Isometry3d estimate = off * truth;
  const IcpOptions options;  // the defaults are tuned for this case
  IcpSummary summary;
  const Status status = AlignPointToPlane({frame}, options, &estimate, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  const double angle = VectorFromRotation(estimate.linear().transpose() * truth.linear()).norm();
  const double offset = (estimate.translation() - truth.translation()).norm();
  std::printf("rendered room: %.4f deg, %.2f mm; %s\n", angle * 180 / M_PI, 1000 * offset,
              summary.BriefReport().c_str());
  EXPECT_LT(angle * 180 / M_PI, 0.2);
  EXPECT_LT(offset, 0.003);
  EXPECT_LT(summary.rmse_after_m, 0.003);  // the 2 mm noise, about
  EXPECT_TRUE(summary.converged);

  // With a looser trim, correspondences slipping over the edge of the overlap bias the result.
  IcpOptions loose;
  loose.trim_fraction = 0.5;
  Eigen::Isometry3d loose_estimate = off * truth;
  ASSERT_TRUE(AlignPointToPlane({frame}, loose, &loose_estimate, &summary).ok());
  std::printf(
      "rendered room, trim 0.5: %.4f deg, %.2f mm; %s\n",
      VectorFromRotation(loose_estimate.linear().transpose() * truth.linear()).norm() * 180 / M_PI,
      1000 * (loose_estimate.translation() - truth.translation()).norm(),
      summary.BriefReport().c_str());
}

}  // namespace
}  // namespace mocap
