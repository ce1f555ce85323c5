// Builds the default body, poses it, renders its depth from a Kinect-like camera and writes a PNG.
//   link_mocap OUT.png
#include <iostream>

#include "mocap/body/body_model.h"
#include "mocap/body/body_shape.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/core/camera.h"
#include "mocap/io/image_io.h"
#include "mocap/render/renderer.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: link_mocap OUT.png" << std::endl;
    return 2;
  }
  mocap::BodyModel body;
  mocap::Status status = mocap::MakeTemplateBody(mocap::BodyShape(), &body);
  if (!status.ok()) {
    std::cerr << "link_mocap: " << status.message() << std::endl;
    return 1;
  }

  // Raise the left arm and bend the right knee a little.
  mocap::BodyPose pose = body.skeleton.RestPose();
  pose[body.skeleton.DofIndex("left_shoulder_abduction")] = 0.8;
  pose[body.skeleton.DofIndex("right_knee_flexion")] = 0.5;
  mocap::PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  mocap::SkinVertices(body, posed, &vertices);

  mocap::Renderer renderer;
  renderer.AddMesh(vertices, body.triangles, mocap::MeshKind::kDynamic, &body.labels);
  renderer.Commit();

  // A camera 2.5 m in front of the subject (who faces +Z), 1 m high, looking back at it.
  mocap::Camera camera;
  camera.intrinsics = mocap::CameraIntrinsics::KinectV1();
  Eigen::Matrix3d world_from_camera_rotation;
  world_from_camera_rotation << -1, 0, 0,  //
      0, -1, 0,                            //
      0, 0, -1;
  camera.world_from_camera.linear() = world_from_camera_rotation;
  camera.world_from_camera.translation() = Eigen::Vector3d(0, 1.0, 2.5);

  mocap::RenderMaps maps;
  renderer.Render(camera, mocap::RenderOptions(), &maps);
  mocap::ColorImage picture;
  mocap::ColorizeDepth(maps.depth_mm, 1500, 3500, &picture);
  status = mocap::WriteColorPng(argv[1], picture);
  if (!status.ok()) {
    std::cerr << "link_mocap: " << status.message() << std::endl;
    return 1;
  }
  int covered = 0;
  for (int y = 0; y < maps.silhouette.height(); ++y)
    for (int x = 0; x < maps.silhouette.width(); ++x) covered += maps.silhouette(x, y) != 0;
  std::cout << "link_mocap: " << body.num_vertices() << " vertices, " << covered
            << " pixels covered, wrote " << argv[1] << std::endl;
  return covered > 0 ? 0 : 1;
}
