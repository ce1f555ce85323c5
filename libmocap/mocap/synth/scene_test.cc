#include "mocap/synth/scene.h"

#include <cmath>

#include <gtest/gtest.h>

#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

RenderMaps RenderScene(const StaticScene& scene, const Camera& camera) {
  Renderer renderer;
  renderer.AddMesh(scene.vertices, scene.triangles, MeshKind::kStatic);
  renderer.Commit();
  RenderOptions options;
  options.output_normals = true;
  RenderMaps maps;
  renderer.Render(camera, options, &maps);
  return maps;
}

TEST(SceneTest, TwoKinectRigSeesBackWallsInRange) {
  const CameraRig rig = TwoKinectRig();
  StaticScene scene;
  ASSERT_TRUE(MakeStaticScene(rig, {Eigen::Vector3d(0, 0.9, 0)}, SceneOptions(), &scene).ok());
  ASSERT_EQ(scene.wall_normals.size(), 2u);  // a corner: one wall per camera
  EXPECT_NEAR(scene.wall_normals[0].dot(scene.wall_normals[1]), 0.0, 1e-9);
  for (const RigCamera& camera : rig.cameras) {
    const RenderMaps maps = RenderScene(scene, camera.camera);
    // The optical axis (horizontal, 1 m high) meets the wall 2.5 + 1.5 m away, head on.
    EXPECT_NEAR(maps.depth(320, 240), 4.0, 0.003);
    const Eigen::Vector3f n = maps.normal(320, 240);
    EXPECT_NEAR(std::abs(n.z()), 1.0, 1e-3);
    // The bottom rows see the floor 1 m below: z = f / (v - cy).
    EXPECT_NEAR(maps.depth(320, 479), 580.0 / (479 - 239.5), 0.003);
    // Everything is covered: no pixel looks into the void.
    int none = 0;
    for (size_t i = 0; i < maps.depth.size(); ++i) none += !(maps.depth.data()[i] > 0);
    EXPECT_EQ(none, 0) << camera.camera.name;
  }
}

TEST(SceneTest, CamerasAroundMakeAClosedRoomBehindEveryCamera) {
  CameraRig rig;
  for (int i = 0; i < 4; ++i) {
    RigCamera c;
    c.camera.name = "cam" + std::to_string(i);
    const double a = i * kPi / 2;
    c.camera.world_from_camera = MakeLookAtCamera(
        Eigen::Vector3d(2.5 * std::sin(a), 1.0, 2.5 * std::cos(a)), Eigen::Vector3d(0, 1, 0));
    rig.cameras.push_back(c);
  }
  StaticScene scene;
  ASSERT_TRUE(MakeStaticScene(rig, {Eigen::Vector3d::Zero()}, SceneOptions(), &scene).ok());
  ASSERT_EQ(scene.wall_normals.size(), 4u);
  for (const RigCamera& camera : rig.cameras) {
    const Eigen::Vector3d p = camera.camera.world_from_camera.translation();
    for (size_t w = 0; w < 4; ++w)
      EXPECT_GE(scene.wall_normals[w].dot(p) - scene.wall_offsets[w], 0.5 - 1e-9)
          << "camera inside every wall";
    const RenderMaps maps = RenderScene(scene, camera.camera);
    // The opposite camera stands 5 m away, so the wall behind it is 5.5 m away.
    EXPECT_NEAR(maps.depth(320, 240), 5.5, 0.003);
  }
}

TEST(SceneTest, WallsMoveBackForAWanderingSubject) {
  const CameraRig rig = TwoKinectRig();
  StaticScene near_scene, far_scene;
  ASSERT_TRUE(MakeStaticScene(rig, {Eigen::Vector3d::Zero()}, SceneOptions(), &near_scene).ok());
  ASSERT_TRUE(MakeStaticScene(rig, {Eigen::Vector3d::Zero(), Eigen::Vector3d(-2, 0, -2)},
                              SceneOptions(), &far_scene)
                  .ok());
  // cam0's wall (normal (1, 0, 1) / sqrt 2) must clear the far point by the margin; cam1's wall
  // is not behind that point and stays where it was.
  const Eigen::Vector3d& n = far_scene.wall_normals[0];
  EXPECT_NEAR(n.dot(Eigen::Vector3d(-2, 0, -2)) - far_scene.wall_offsets[0], 0.8, 1e-9);
  EXPECT_LT(far_scene.wall_offsets[0], near_scene.wall_offsets[0] - 1.0);
  EXPECT_NEAR(far_scene.wall_offsets[1], near_scene.wall_offsets[1], 1e-9);
  EXPECT_FALSE(MakeStaticScene(rig, {}, SceneOptions(), &far_scene).ok());
  SceneOptions bad;
  bad.wall_height = -1;
  EXPECT_FALSE(MakeStaticScene(rig, {Eigen::Vector3d::Zero()}, bad, &far_scene).ok());
}

// A subject who walks out of the rig past a camera (their mean position near that camera) must
// not drag the walls into the middle of the rig: each stays wall_distance behind the point the
// cameras look at (the origin for builtin:two-kinect).
TEST(SceneTest, WallsStayBehindTheRigCentreWhenTheSubjectWalksOut) {
  const CameraRig rig = TwoKinectRig();
  std::vector<Eigen::Vector3d> walk;
  for (int i = 0; i <= 20; ++i) walk.emplace_back(0.0, 0.9, 2.1 * std::min(1.0, i / 5.0));
  StaticScene scene;
  ASSERT_TRUE(MakeStaticScene(rig, walk, SceneOptions(), &scene).ok());
  for (size_t w = 0; w < scene.wall_normals.size(); ++w) {
    EXPECT_LE(scene.wall_offsets[w], -SceneOptions().wall_distance + 1e-9) << "wall " << w;
  }
}

TEST(SceneTest, ShadingIsTexturedAndLit) {
  const CameraRig rig = TwoKinectRig();
  StaticScene scene;
  ASSERT_TRUE(MakeStaticScene(rig, {Eigen::Vector3d::Zero()}, SceneOptions(), &scene).ok());
  SceneShader shader(ShadingOptions(), nullptr, &scene);
  // Floor tiles alternate; the floor's albedo varies within a tile (grain).
  const Eigen::Vector3d a = shader.SceneAlbedo(0, {0.1, 0, 0.1});
  const Eigen::Vector3d b = shader.SceneAlbedo(0, {0.6, 0, 0.1});
  EXPECT_GT((a - b).norm(), 0.1);
  const Camera& camera = rig.cameras[0].camera;
  const RenderMaps maps = RenderScene(scene, camera);
  ColorImage color;
  shader.Shade(camera, maps, -1, 0, Eigen::Matrix3Xd(), &color);
  ASSERT_EQ(color.width(), 640);
  // Texture: neighbouring pixels differ on the wall and on the floor.
  auto contrast = [&](int y0, int y1) {
    double sum = 0;
    int n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = 100; x < 540; ++x) {
        sum += std::abs(color(x, y).g - color(x + 1, y).g);
        ++n;
      }
    return sum / n;
  };
  EXPECT_GT(contrast(100, 200), 0.5);
  EXPECT_GT(contrast(400, 479), 0.5);
  // Lit from above: the floor is brighter than the (vertical) wall of the same albedo would be,
  // and nothing is pure background.
  int background = 0;
  for (size_t i = 0; i < color.size(); ++i)
    background += color.data()[i].r == 20 && color.data()[i].g == 20 && color.data()[i].b == 24;
  EXPECT_EQ(background, 0);
}

}  // namespace
}  // namespace mocap
