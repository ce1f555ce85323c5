// The whole chain on a synthetic capture: joints of the default body walking through a built-in
// motion, seen by the default rig's two cameras with noise, per-camera bias and left/right
// confusions -> RANSAC absolute orientation -> ICP on rendered depth clouds -> world frame from the
// floor and the hips.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/geometry/absolute_orientation.h"
#include "mocap/calibration/icp.h"
#include "mocap/calibration/world_frame.h"
#include "mocap/core/rotation.h"
#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return VectorFromRotation(a.transpose() * b).norm() * 180.0 / M_PI;
}

void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
             const Eigen::Vector3d& d, Renderer* renderer) {
  Eigen::Matrix3Xd vertices(3, 4);
  vertices << a, b, c, d;
  Eigen::Matrix3Xi triangles(3, 2);
  triangles << 0, 0, 1, 2, 2, 3;
  renderer->AddMesh(vertices, triangles, MeshKind::kStatic);
}

void CloudFromDepth(const RenderMaps& maps, const CameraIntrinsics& k, int stride,
                    std::mt19937* rng, Eigen::Matrix3Xd* points, Eigen::Matrix3Xd* normals) {
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Eigen::Vector3d> p, n;
  for (int y = 0; y < maps.depth.height(); y += stride) {
    for (int x = 0; x < maps.depth.width(); x += stride) {
      const float z = maps.depth(x, y);
      if (z <= 0.0f || z > 4.5f) continue;
      p.push_back(k.Unproject(Eigen::Vector2d(x, y), z + noise(*rng)));
      Eigen::Vector3d normal = maps.normal(x, y).cast<double>();
      if (normal.dot(p.back()) > 0.0) normal = -normal;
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

TEST(CalibrationPipeline, SkeletonThenIcpThenWorldFrame) {
  TemplateBodyOptions body_options;
  body_options.target_vertices = 6000;
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("turn-360", body.skeleton, &motion).ok());
  const CameraRig rig = TwoKinectRig();
  const Camera& a = rig.cameras[0].camera;
  const Camera& b = rig.cameras[1].camera;
  const Eigen::Isometry3d b_from_a = b.camera_from_world() * a.world_from_camera;

  // Joints as a detector would give them: 1.5 cm noise, pulled 3 cm towards each camera (it sees
  // the body's surface), and in 10 % of the frames left and right swapped.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.015);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::vector<Site>& sites = body.skeleton.sites();
  std::vector<std::vector<Eigen::Vector3d>> in_a, in_b;
  std::vector<std::vector<double>> confidence;
  PosedSkeleton posed;
  auto detect = [&](const Camera& camera, const std::vector<Eigen::Vector3d>& world) {
    std::vector<Eigen::Vector3d> seen;
    for (const Eigen::Vector3d& p : world) {
      Eigen::Vector3d q = camera.camera_from_world() * p;
      q -= 0.03 * q.normalized();
      seen.push_back(q + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    if (unit(rng) < 0.1) {
      for (size_t j = 0; j < sites.size(); ++j) {
        const std::string& name = sites[j].name;
        if (name.rfind("left_", 0) != 0) continue;
        const int other = body.skeleton.SiteIndex("right_" + name.substr(5));
        if (other >= 0) std::swap(seen[j], seen[other]);
      }
    }
    return seen;
  };
  for (int f = 0; f < motion.num_frames(); f += 5) {
    posed.Compute(body.skeleton, motion.poses[f]);
    std::vector<Eigen::Vector3d> world;
    for (const Site& site : sites) world.push_back(posed.SitePosition(site));
    in_a.push_back(detect(a, world));
    in_b.push_back(detect(b, world));
    confidence.push_back(std::vector<double>(sites.size(), 0.5 + 0.5 * unit(rng)));
  }
  Eigen::Isometry3d estimate;
  RansacOrientationSummary ransac;
  Status status = AbsoluteOrientationFromJoints(in_a, in_b, confidence, {}, &estimate, &ransac);
  ASSERT_TRUE(status.ok()) << status.message();
  const double joint_angle = AngleDeg(estimate.linear(), b_from_a.linear());
  const double joint_offset = (estimate.translation() - b_from_a.translation()).norm();
  std::printf("joints: %.3f deg, %.1f mm; %s\n", joint_angle, 1000 * joint_offset,
              ransac.BriefReport().c_str());
  EXPECT_LT(joint_angle, 5.0);
  EXPECT_LT(joint_offset, 0.15);

  // ICP over three frames of the body in a room.
  Renderer renderer;
  const int body_mesh = renderer.AddMesh(body.rest_vertices, body.triangles, MeshKind::kDynamic);
  const double w = 3.0, h = 2.6;
  AddQuad({-w, 0, -w}, {-w, 0, w}, {w, 0, w}, {w, 0, -w}, &renderer);
  AddQuad({-w, 0, -w}, {w, 0, -w}, {w, h, -w}, {-w, h, -w}, &renderer);
  AddQuad({-w, 0, w}, {-w, 0, -w}, {-w, h, -w}, {-w, h, w}, &renderer);
  AddQuad({w, 0, -w}, {w, 0, w}, {w, h, w}, {w, h, -w}, &renderer);
  renderer.Commit();
  RenderOptions render_options;
  render_options.crop_to_bounds = false;
  render_options.output_normals = true;
  render_options.output_labels = false;
  RenderMaps maps;
  std::vector<IcpFrame> frames;
  Eigen::Matrix3Xd vertices;
  FloatImage first_depth_a;
  for (int f : {0, 100, 200}) {
    posed.Compute(body.skeleton, motion.poses[f]);
    SkinVertices(body, posed, &vertices);
    renderer.UpdateVertices(body_mesh, vertices);
    renderer.Commit();
    IcpFrame frame;
    renderer.Render(a, render_options, &maps);
    if (f == 0) first_depth_a = maps.depth;
    CloudFromDepth(maps, a.intrinsics, 3, &rng, &frame.source_points, &frame.source_normals);
    renderer.Render(b, render_options, &maps);
    CloudFromDepth(maps, b.intrinsics, 2, &rng, &frame.target_points, &frame.target_normals);
    frames.push_back(std::move(frame));
  }
  IcpSummary icp;
  status = AlignPointToPlane(frames, {}, &estimate, &icp);
  ASSERT_TRUE(status.ok()) << status.message();
  const double icp_angle = AngleDeg(estimate.linear(), b_from_a.linear());
  const double icp_offset = (estimate.translation() - b_from_a.translation()).norm();
  std::printf("after ICP: %.4f deg, %.2f mm; %s\n", icp_angle, 1000 * icp_offset,
              icp.BriefReport().c_str());
  EXPECT_LT(icp_angle, 0.2);
  EXPECT_LT(icp_offset, 0.003);

  // World frame from camera a's floor and the hips at frame 0 (5 mm noise).
  posed.Compute(body.skeleton, motion.poses[0]);
  const int left_hip = body.skeleton.SiteIndex("left_hip");
  const int right_hip = body.skeleton.SiteIndex("right_hip");
  ASSERT_GE(left_hip, 0);
  ASSERT_GE(right_hip, 0);
  std::normal_distribution<double> small(0.0, 0.005);
  const Eigen::Vector3d left_world = posed.SitePosition(sites[left_hip]);
  const Eigen::Vector3d right_world = posed.SitePosition(sites[right_hip]);
  const Eigen::Vector3d left =
      a.camera_from_world() * left_world + Eigen::Vector3d(small(rng), small(rng), small(rng));
  const Eigen::Vector3d right =
      a.camera_from_world() * right_world + Eigen::Vector3d(small(rng), small(rng), small(rng));
  std::vector<Eigen::Isometry3d> world_from_camera;
  status =
      WorldFromCameras(first_depth_a, a.intrinsics, {}, left, right,
                       {Eigen::Isometry3d::Identity(), estimate.inverse()}, {}, &world_from_camera);
  ASSERT_TRUE(status.ok()) << status.message();
  // The true world of this recovered frame: origin below the true hips' midpoint, +X along them.
  Eigen::Vector3d side = left_world - right_world;
  side.y() = 0.0;
  const double heading = std::atan2(side.z(), side.x());
  Eigen::Isometry3d world_from_person = Eigen::Isometry3d::Identity();
  world_from_person.linear() = Eigen::AngleAxisd(-heading, Eigen::Vector3d::UnitY()).matrix();
  world_from_person.translation() = 0.5 * (left_world + right_world);
  world_from_person.translation().y() = 0.0;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Isometry3d expected =
        world_from_person.inverse() * rig.cameras[i].camera.world_from_camera;
    const double up_error =
        std::acos(
            std::min(1.0, world_from_camera[i].linear().row(1).dot(expected.linear().row(1)))) *
        180 / M_PI;
    const double angle = AngleDeg(world_from_camera[i].linear(), expected.linear());
    const double offset = (world_from_camera[i].translation() - expected.translation()).norm();
    std::printf(
        "world frame, camera %d: up %.3f deg, rotation %.3f deg, position %.1f mm, "
        "height %.1f mm off\n",
        i, up_error, angle, 1000 * offset,
        1000 * (world_from_camera[i].translation().y() - expected.translation().y()));
    EXPECT_LT(up_error, 0.2);
    EXPECT_NEAR(world_from_camera[i].translation().y(), expected.translation().y(), 0.005);
    EXPECT_LT(angle, 3.0);    // the heading from two hips 5 mm noisy
    // The position error is the heading error swung over the camera's distance, plus little.
    EXPECT_LT(offset, angle * M_PI / 180 * expected.translation().norm() + 0.01);
  }
}

}  // namespace
}  // namespace mocap
