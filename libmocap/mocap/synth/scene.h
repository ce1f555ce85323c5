#pragma once

// The static scene of the simulator (a floor and walls behind the subject) and the colour shading
// of rendered frames (docs/simulator.md).

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/body/body_model.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/render/renderer.h"

namespace mocap {

struct CameraRig;

struct SceneOptions {
  // Each camera gets a wall facing it behind the subject, at least this far behind the subject's
  // mean position and behind the point the cameras look at (metres). 1.5 m puts the back walls of
  // builtin:two-kinect 4.0 m from the cameras, inside the Kinect's 4.5 m range, so the depth maps
  // show them.
  double wall_distance = 1.5;
  // ... and at least this far behind every position of the subject's root during the motion.
  double wall_margin = 0.8;
  // ... and at least this far behind every camera, so no wall blocks another camera's view.
  double camera_clearance = 0.5;
  double wall_height = 3.0;
  // Half size of the floor square and of each wall's width before the walls clip one another.
  double extent = 8.0;
  // Cameras whose horizontal viewing directions are closer than this (degrees) share one wall.
  double merge_angle_deg = 20.0;

  Status Validate() const;
};

// One static mesh: the floor (y = 0) and the walls. surface[t] says what triangle t is (0 = floor,
// 1 + i = wall i), for the texture.
struct StaticScene {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
  std::vector<int> surface;
  // Per wall: unit normal into the room (horizontal) and its offset: the wall is normal . p =
  // offset.
  std::vector<Eigen::Vector3d> wall_normals;
  std::vector<double> wall_offsets;
};

// Builds the floor and the walls for a rig and the subject's root positions over the motion (world
// metres; at least one). Each camera that looks more or less horizontally gets a wall perpendicular
// to its horizontal viewing direction; the walls clip each other and the floor (a convex room,
// open where no camera looks: two cameras 90 degrees apart see the two walls of a corner).
Status MakeStaticScene(const CameraRig& rig, const std::vector<Eigen::Vector3d>& subject_positions,
                       const SceneOptions& options, StaticScene* scene);

struct ShadingOptions {
  // Unit direction towards a distant light (world), and the share of ambient light.
  Eigen::Vector3d light_direction = Eigen::Vector3d(0.0, 1.0, 0.7).normalized();
  double ambient = 0.35;
  double diffuse = 0.75;
  // Texture scales (metres): floor tiles, wall panels, the body's pattern cells.
  double floor_tile = 0.5;
  double wall_panel = 0.6;
  double body_cell = 0.04;
  // Colour where no surface is hit.
  Rgb8 background = {20, 20, 24};
};

// Colours rendered frames: Lambert shading of procedural textures. The floor has tiles and the
// walls panels (from world coordinates); the body wears clothes by part (shirt, trousers, skin,
// shoes) with a pattern from its rest-pose coordinates, so image features move with the body.
class SceneShader {
 public:
  SceneShader(const ShadingOptions& options, const BodyModel* body, const StaticScene* scene);

  // maps must hold depth, triangle, mesh and barycentric of a render with `camera`. body_mesh and
  // scene_mesh are the renderer's mesh ids (-1 when absent); body_normals are the posed body's
  // world vertex normals (for smooth shading). Writes an image of the camera's size; with
  // only_mesh >= 0 only the pixels of that mesh are written (the rest of *color is kept, e.g. a
  // cached image of the static scene).
  void Shade(const Camera& camera, const RenderMaps& maps, int body_mesh, int scene_mesh,
             const Eigen::Matrix3Xd& body_normals, ColorImage* color, int only_mesh = -1) const;

  // The albedo of the body at a rest-pose point of a part, and of the scene at a world point of a
  // surface (0 = floor, 1 + i = wall i); RGB in [0, 1].
  Eigen::Vector3d BodyAlbedo(Part part, const Eigen::Vector3d& rest_point) const;
  Eigen::Vector3d SceneAlbedo(int surface, const Eigen::Vector3d& world_point) const;

 private:
  ShadingOptions options_;
  const BodyModel* body_;
  const StaticScene* scene_;
};

}  // namespace mocap
