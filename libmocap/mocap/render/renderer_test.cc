#include "mocap/render/renderer.h"

#include <cmath>
#include <map>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

namespace mocap {
namespace {

struct Mesh {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

// A square of half-size `half` centred at `centre` with (p1-p0) x (p2-p0) along `normal`.
Mesh MakeQuad(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double half) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d a = n.unitOrthogonal();
  const Eigen::Vector3d b = n.cross(a);  // (a, b, n) right-handed
  Mesh mesh;
  mesh.vertices.resize(3, 4);
  mesh.vertices.col(0) = centre - half * a - half * b;
  mesh.vertices.col(1) = centre + half * a - half * b;
  mesh.vertices.col(2) = centre + half * a + half * b;
  mesh.vertices.col(3) = centre - half * a + half * b;
  mesh.triangles.resize(3, 2);
  mesh.triangles.col(0) << 0, 1, 2;
  mesh.triangles.col(1) << 0, 2, 3;
  return mesh;
}

// Icosahedron subdivided `levels` times, vertices on the sphere, counter-clockwise from outside.
Mesh MakeIcosphere(int levels, double radius, const Eigen::Vector3d& centre) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoints;
    const auto midpoint = [&](int i, int j) {
      const auto key = std::make_pair(std::min(i, j), std::max(i, j));
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      v.push_back((v[i] + v[j]).normalized());
      midpoints[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  Mesh mesh;
  mesh.vertices.resize(3, static_cast<int>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) mesh.vertices.col(i) = centre + radius * v[i];
  mesh.triangles.resize(3, static_cast<int>(f.size()));
  for (size_t i = 0; i < f.size(); ++i) mesh.triangles.col(i) = f[i];
  return mesh;
}

CameraIntrinsics SmallIntrinsics() {
  CameraIntrinsics intrinsics;
  intrinsics.width = 160;
  intrinsics.height = 120;
  intrinsics.fx = 150.0;
  intrinsics.fy = 152.0;
  intrinsics.cx = 79.3;
  intrinsics.cy = 60.1;
  return intrinsics;
}

CameraIntrinsics DistortedIntrinsics() {
  CameraIntrinsics intrinsics = SmallIntrinsics();
  intrinsics.distortion = {0.08, -0.12, 0.001, -0.0015, 0.02};
  return intrinsics;
}

// A camera at `position` looking at `target` (OpenCV axes, world +Y up).
Camera LookAt(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& position,
              const Eigen::Vector3d& target) {
  Camera camera;
  camera.intrinsics = intrinsics;
  const Eigen::Vector3d z = (target - position).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();  // right
  const Eigen::Vector3d y = z.cross(x);                                      // down
  camera.world_from_camera.linear() << x, y, z;
  camera.world_from_camera.translation() = position;
  return camera;
}

// Ray of a pixel through the camera, scaled so that its camera-frame z is 1, in the world.
Eigen::Vector3d WorldRay(const Camera& camera, int x, int y) {
  return camera.world_from_camera.linear() *
         camera.intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0);
}

RenderOptions AllMaps() {
  RenderOptions options;
  options.output_normals = true;
  return options;
}

bool IsBackground(const RenderMaps& maps, int x, int y) {
  return maps.depth(x, y) == 0.0f && maps.depth_mm(x, y) == 0 && maps.silhouette(x, y) == 0 &&
         maps.part(x, y) == kNoPart && maps.triangle(x, y) == -1 && maps.mesh(x, y) == -1 &&
         maps.barycentric(x, y).isZero() && maps.normal(x, y).isZero();
}

bool SamePixel(const RenderMaps& a, const RenderMaps& b, int x, int y) {
  return a.depth(x, y) == b.depth(x, y) && a.depth_mm(x, y) == b.depth_mm(x, y) &&
         a.silhouette(x, y) == b.silhouette(x, y) && a.part(x, y) == b.part(x, y) &&
         a.triangle(x, y) == b.triangle(x, y) && a.mesh(x, y) == b.mesh(x, y) &&
         a.barycentric(x, y) == b.barycentric(x, y) && a.normal(x, y) == b.normal(x, y);
}

// Number of pixels where two full renders differ.
int CountDifferences(const RenderMaps& a, const RenderMaps& b) {
  int differences = 0;
  for (int y = 0; y < a.depth.height(); ++y)
    for (int x = 0; x < a.depth.width(); ++x) differences += SamePixel(a, b, x, y) ? 0 : 1;
  return differences;
}

int CountHits(const RenderMaps& maps) {
  int hits = 0;
  for (size_t i = 0; i < maps.depth.size(); ++i) hits += maps.depth.data()[i] > 0 ? 1 : 0;
  return hits;
}

struct PlaneCase {
  std::string name;
  CameraIntrinsics intrinsics;
  Camera camera;
  Eigen::Vector3d centre;  // a point of the plane, world
  Eigen::Vector3d normal;  // world
};

std::vector<PlaneCase> PlaneCases() {
  std::vector<PlaneCase> cases;
  Camera identity;
  identity.intrinsics = CameraIntrinsics::KinectV1();
  cases.push_back({"fronto_parallel", identity.intrinsics, identity, {0, 0, 2}, {0, 0, -1}});
  cases.push_back({"tilted",
                   identity.intrinsics,
                   identity,
                   {0.2, -0.1, 2.5},
                   Eigen::Vector3d(0.5, -0.3, -1.0)});
  Camera posed = LookAt(CameraIntrinsics::KinectV1(), {1.8, 1.2, 1.5}, {0, 0.9, 0});
  cases.push_back({"tilted_posed_camera",
                   posed.intrinsics,
                   posed,
                   {0.1, 0.9, -0.2},
                   Eigen::Vector3d(0.8, 0.2, 0.6)});
  Camera distorted = LookAt(DistortedIntrinsics(), {-1.0, 1.5, 2.0}, {0, 1.0, 0});
  cases.push_back({"tilted_distorted_camera",
                   distorted.intrinsics,
                   distorted,
                   {0, 1.0, 0},
                   Eigen::Vector3d(-0.4, 0.3, 1.0)});
  return cases;
}

TEST(Renderer, PlaneDepthMatchesAnalyticAtEveryPixel) {
  for (const PlaneCase& c : PlaneCases()) {
    SCOPED_TRACE(c.name);
    Renderer renderer;
    const Mesh quad = MakeQuad(c.centre, c.normal, 50.0);
    const int id = renderer.AddMesh(quad.vertices, quad.triangles, MeshKind::kStatic);
    renderer.Commit();
    RenderMaps maps;
    renderer.Render(c.camera, AllMaps(), &maps);
    ASSERT_EQ(maps.depth.width(), c.intrinsics.width);
    ASSERT_EQ(maps.depth.height(), c.intrinsics.height);

    const Eigen::Vector3d n = c.normal.normalized();
    const Eigen::Vector3d centre = c.camera.world_from_camera.translation();
    const Eigen::Vector3f normal_in_camera =
        (c.camera.world_from_camera.linear().transpose() * n).cast<float>();
    double max_error = 0;
    for (int y = 0; y < c.intrinsics.height; ++y) {
      for (int x = 0; x < c.intrinsics.width; ++x) {
        // n . (centre + z ray) = n . plane_point
        const double z = n.dot(c.centre - centre) / n.dot(WorldRay(c.camera, x, y));
        ASSERT_GT(z, 0.3);
        ASSERT_GT(maps.depth(x, y), 0.0f) << x << "," << y;
        max_error = std::max(max_error, std::abs(maps.depth(x, y) - z));
        EXPECT_NEAR(maps.depth_mm(x, y), z * 1000.0, 0.6) << x << "," << y;
        EXPECT_EQ(maps.mesh(x, y), id);
        EXPECT_TRUE(maps.triangle(x, y) == 0 || maps.triangle(x, y) == 1);
        EXPECT_EQ(maps.silhouette(x, y), 0);  // static
        EXPECT_EQ(maps.part(x, y), kNoPart);
        EXPECT_LT((maps.normal(x, y) - normal_in_camera).norm(), 1e-5) << x << "," << y;
      }
    }
    EXPECT_LT(max_error, 5e-4);
  }
}

// Depth of the ray through a pixel onto a sphere; 0 when the ray misses it by more than `margin`
// (in units of the discriminant), -1 when it grazes it.
double SphereDepth(const Camera& camera, int x, int y, const Eigen::Vector3d& sphere_centre,
                   double radius, double* cos_incidence) {
  const Eigen::Vector3d d = WorldRay(camera, x, y);
  const Eigen::Vector3d c = sphere_centre - camera.world_from_camera.translation();
  const double a = d.squaredNorm(), b = d.dot(c),
               disc = b * b - a * (c.squaredNorm() - radius * radius);
  if (disc < 0) {
    *cos_incidence = 0;
    return 0;
  }
  const double z = (b - std::sqrt(disc)) / a;
  const Eigen::Vector3d p = z * d;
  *cos_incidence = (c - p).normalized().dot(d.normalized());
  return z;
}

TEST(Renderer, IcosphereDepthMatchesAnalyticSphere) {
  const Eigen::Vector3d sphere_centre(0.1, 1.0, -0.05);
  const double radius = 0.3;
  const Mesh sphere = MakeIcosphere(5, radius, sphere_centre);
  Renderer renderer;
  renderer.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic);
  renderer.Commit();
  for (const Camera& camera : {LookAt(CameraIntrinsics::KinectV1(), {0.3, 1.2, 2.0}, {0, 1, 0}),
                               LookAt(DistortedIntrinsics(), {-1.2, 1.5, 0.8}, {0, 1, 0})}) {
    RenderMaps maps;
    renderer.Render(camera, AllMaps(), &maps);
    int compared = 0;
    double max_error = 0;
    for (int y = 0; y < camera.intrinsics.height; ++y) {
      for (int x = 0; x < camera.intrinsics.width; ++x) {
        double cos_incidence;
        const double z = SphereDepth(camera, x, y, sphere_centre, radius, &cos_incidence);
        if (z == 0) {
          // The icosphere lies inside the sphere: a ray that misses the sphere misses the mesh.
          EXPECT_EQ(maps.depth(x, y), 0.0f) << x << "," << y;
          EXPECT_EQ(maps.silhouette(x, y), 0);
        } else if (cos_incidence > 0.5) {
          // The mesh is at most ~0.07 mm inside the sphere; along a ray within 60 degrees of the
          // normal that is at most twice as much.
          ASSERT_GT(maps.depth(x, y), 0.0f) << x << "," << y;
          max_error = std::max(max_error, std::abs(maps.depth(x, y) - z));
          EXPECT_EQ(maps.silhouette(x, y), 1);
          ++compared;
        }
      }
    }
    EXPECT_GT(compared, 1000);
    EXPECT_LT(max_error, 5e-4);
  }
}

// Cleared maps read as never rendered (every image empty), keep their memory (a render of the
// same size into them allocates nothing), and render again exactly like fresh maps, though the
// scene moved in between.
TEST(Renderer, ClearedMapsRenderLikeFreshOnes) {
  Mesh sphere = MakeIcosphere(4, 0.3, {0.1, 1.0, -0.05});
  Renderer renderer;
  const int id = renderer.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic);
  renderer.Commit();
  const Camera camera = LookAt(CameraIntrinsics::KinectV1(), {0.3, 1.2, 2.0}, {0, 1, 0});
  RenderMaps maps;
  renderer.Render(camera, AllMaps(), &maps);
  const float* depth_memory = maps.depth.data();
  maps.ClearKeepingMemory();
  EXPECT_TRUE(maps.depth.empty() && maps.depth_mm.empty() && maps.silhouette.empty() &&
              maps.part.empty() && maps.triangle.empty() && maps.mesh.empty() &&
              maps.barycentric.empty() && maps.normal.empty());
  sphere.vertices.colwise() += Eigen::Vector3d(0.2, 0.0, 0.0);
  renderer.UpdateVertices(id, sphere.vertices);
  renderer.Commit();
  RenderMaps fresh;
  renderer.Render(camera, AllMaps(), &fresh);
  renderer.Render(camera, AllMaps(), &maps);
  EXPECT_EQ(maps.depth.data(), depth_memory);
  int differ = 0;
  for (int y = 0; y < camera.intrinsics.height; ++y) {
    for (int x = 0; x < camera.intrinsics.width; ++x) {
      differ += maps.depth(x, y) != fresh.depth(x, y) ||
                maps.triangle(x, y) != fresh.triangle(x, y) ||
                maps.silhouette(x, y) != fresh.silhouette(x, y) ||
                maps.normal(x, y) != fresh.normal(x, y);
    }
  }
  EXPECT_EQ(differ, 0);
}

TEST(Renderer, BackProjectedPixelsLieOnTheHitTriangle) {
  const Mesh sphere = MakeIcosphere(3, 0.4, {0, 1, 0});
  const Mesh floor = MakeQuad({0, 0, 0}, {0, 1, 0}, 20.0);
  Renderer renderer;
  const int sphere_id = renderer.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic);
  const int floor_id = renderer.AddMesh(floor.vertices, floor.triangles, MeshKind::kStatic);
  renderer.Commit();
  const Mesh* meshes[2];
  meshes[sphere_id] = &sphere;
  meshes[floor_id] = &floor;
  for (const Camera& camera : {LookAt(CameraIntrinsics::KinectV1(), {0.5, 1.3, 2.4}, {0, 0.8, 0}),
                               LookAt(DistortedIntrinsics(), {-2.0, 1.8, 0.5}, {0, 0.9, 0})}) {
    RenderMaps maps;
    renderer.Render(camera, AllMaps(), &maps);
    int hits[2] = {0, 0};
    for (int y = 0; y < camera.intrinsics.height; ++y) {
      for (int x = 0; x < camera.intrinsics.width; ++x) {
        if (maps.depth(x, y) == 0) {
          EXPECT_TRUE(IsBackground(maps, x, y));
          continue;
        }
        const int id = maps.mesh(x, y);
        ASSERT_TRUE(id == sphere_id || id == floor_id);
        const Mesh& mesh = *meshes[id];
        const int t = maps.triangle(x, y);
        ASSERT_GE(t, 0);
        ASSERT_LT(t, mesh.triangles.cols());
        ++hits[id];
        const Eigen::Vector3d point =
            camera.world_from_camera *
            camera.intrinsics.Unproject(Eigen::Vector2d(x, y), maps.depth(x, y));
        const Eigen::Vector3d p0 = mesh.vertices.col(mesh.triangles(0, t));
        const Eigen::Vector3d p1 = mesh.vertices.col(mesh.triangles(1, t));
        const Eigen::Vector3d p2 = mesh.vertices.col(mesh.triangles(2, t));
        const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0).normalized();
        EXPECT_LT(std::abs(n.dot(point - p0)), 1e-4) << x << "," << y;
        const double u = maps.barycentric(x, y).x(), v = maps.barycentric(x, y).y();
        EXPECT_GE(u, -1e-6);
        EXPECT_GE(v, -1e-6);
        EXPECT_LE(u + v, 1 + 1e-6);
        const Eigen::Vector3d interpolated = (1 - u - v) * p0 + u * p1 + v * p2;
        EXPECT_LT((interpolated - point).norm(), 1e-4) << x << "," << y;
        // The normal is the face normal by winding, in the camera frame.
        const Eigen::Vector3d normal_in_camera = camera.world_from_camera.linear().transpose() * n;
        EXPECT_LT((maps.normal(x, y).cast<double>() - normal_in_camera).norm(), 1e-4);
      }
    }
    EXPECT_GT(hits[sphere_id], 500);
    EXPECT_GT(hits[floor_id], 500);
  }
}

TEST(Renderer, PartLabelsComeFromTheNearestVertexOfTheHitTriangle) {
  const Eigen::Vector3d centre(0, 1, 0);
  const Mesh sphere = MakeIcosphere(4, 0.4, centre);
  // Labels by octant, plus 8 * (vertex index % 3) so neighbouring vertices differ too.
  std::vector<uint8_t> labels(sphere.vertices.cols());
  std::vector<uint8_t> octant(sphere.vertices.cols());
  for (int i = 0; i < sphere.vertices.cols(); ++i) {
    const Eigen::Vector3d p = sphere.vertices.col(i) - centre;
    octant[i] = (p.x() > 0 ? 1 : 0) + (p.y() > 0 ? 2 : 0) + (p.z() > 0 ? 4 : 0);
    labels[i] = octant[i] + 8 * (i % 3);
  }
  const Mesh wall = MakeQuad({0, 1, -1}, {0, 0, 1}, 10.0);
  std::vector<uint8_t> wall_labels(wall.vertices.cols(), 7);
  Renderer renderer;
  const int sphere_id =
      renderer.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic, &labels);
  const int wall_id =
      renderer.AddMesh(wall.vertices, wall.triangles, MeshKind::kStatic, &wall_labels);
  renderer.Commit();
  const Camera camera = LookAt(CameraIntrinsics::KinectV1(), {0.7, 1.6, 1.6}, centre);
  RenderMaps maps;
  renderer.Render(camera, RenderOptions(), &maps);
  int sphere_pixels = 0, wall_pixels = 0;
  for (int y = 0; y < camera.intrinsics.height; ++y) {
    for (int x = 0; x < camera.intrinsics.width; ++x) {
      if (maps.mesh(x, y) == wall_id) {
        ++wall_pixels;
        EXPECT_EQ(maps.part(x, y), kNoPart);  // static meshes carry no part
        continue;
      }
      if (maps.mesh(x, y) != sphere_id) {
        EXPECT_EQ(maps.part(x, y), kNoPart);
        continue;
      }
      ++sphere_pixels;
      const int t = maps.triangle(x, y);
      const double u = maps.barycentric(x, y).x(), v = maps.barycentric(x, y).y();
      const double w[3] = {1 - u - v, u, v};
      const int corner = static_cast<int>(std::max_element(w, w + 3) - w);
      const uint8_t part = maps.part(x, y);
      EXPECT_EQ(part, labels[sphere.triangles(corner, t)]) << x << "," << y;
      // And the label belongs to the octant of the point seen, away from octant borders.
      const Eigen::Vector3d p =
          camera.world_from_camera *
              camera.intrinsics.Unproject(Eigen::Vector2d(x, y), maps.depth(x, y)) -
          centre;
      if (p.cwiseAbs().minCoeff() > 0.05) {
        EXPECT_EQ(part % 8, (p.x() > 0 ? 1 : 0) + (p.y() > 0 ? 2 : 0) + (p.z() > 0 ? 4 : 0));
      }
    }
  }
  EXPECT_GT(sphere_pixels, 1000);
  EXPECT_GT(wall_pixels, 1000);
}

TEST(Renderer, SilhouetteOnlyForDynamicMeshes) {
  const Mesh sphere = MakeIcosphere(3, 0.3, {0, 1, 0});
  const Mesh wall = MakeQuad({0, 1, -1}, {0, 0, 1}, 10.0);
  Renderer renderer;
  const int wall_id = renderer.AddMesh(wall.vertices, wall.triangles, MeshKind::kStatic);
  const int sphere_id = renderer.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic);
  renderer.Commit();
  EXPECT_EQ(renderer.mesh_kind(wall_id), MeshKind::kStatic);
  EXPECT_EQ(renderer.mesh_kind(sphere_id), MeshKind::kDynamic);
  EXPECT_NEAR(renderer.Bounds(true).max().y(), 1.3, 1e-6);
  EXPECT_NEAR(renderer.Bounds(false).max().y(), 11.0, 1e-6);

  const Camera camera = LookAt(SmallIntrinsics(), {0.2, 1.2, 2.0}, {0, 1, 0});
  RenderMaps all, body_only;
  RenderOptions options = AllMaps();
  renderer.Render(camera, options, &all);
  options.dynamic_only = true;
  renderer.Render(camera, options, &body_only);
  int silhouette = 0, wall_pixels = 0;
  for (int y = 0; y < camera.intrinsics.height; ++y) {
    for (int x = 0; x < camera.intrinsics.width; ++x) {
      ASSERT_GT(all.depth(x, y), 0.0f);  // the wall fills the view
      EXPECT_EQ(all.silhouette(x, y), all.mesh(x, y) == sphere_id ? 1 : 0);
      silhouette += all.silhouette(x, y);
      if (all.mesh(x, y) == sphere_id) {
        EXPECT_TRUE(SamePixel(all, body_only, x, y));
      } else {
        ++wall_pixels;
        EXPECT_TRUE(IsBackground(body_only, x, y)) << x << "," << y;
      }
    }
  }
  EXPECT_GT(silhouette, 500);
  EXPECT_GT(wall_pixels, 500);
}

TEST(Renderer, UpdateVerticesMovesTheSurface) {
  // A dynamic fronto-parallel square at z = 2 covering the middle of the view, in front of a wall.
  const Mesh quad = MakeQuad({0, 0, 2}, {0, 0, -1}, 0.4);
  const Mesh wall = MakeQuad({0, 0, 4}, {0, 0, -1}, 10.0);
  Renderer renderer;
  const int quad_id = renderer.AddMesh(quad.vertices, quad.triangles, MeshKind::kDynamic);
  renderer.AddMesh(wall.vertices, wall.triangles, MeshKind::kStatic);
  renderer.Commit();
  Camera camera;
  camera.intrinsics = SmallIntrinsics();
  RenderMaps before, after;
  renderer.Render(camera, RenderOptions(), &before);

  Eigen::Matrix3Xd moved = quad.vertices;
  moved.row(2).array() += 0.1;
  renderer.UpdateVertices(quad_id, moved);
  renderer.Commit();
  renderer.Render(camera, RenderOptions(), &after);
  EXPECT_NEAR(renderer.Bounds(true).min().z(), 2.1, 1e-6);
  int moved_pixels = 0;
  for (int y = 0; y < camera.intrinsics.height; ++y) {
    for (int x = 0; x < camera.intrinsics.width; ++x) {
      if (before.mesh(x, y) == quad_id && after.mesh(x, y) == quad_id) {
        EXPECT_NEAR(after.depth(x, y) - before.depth(x, y), 0.1, 1e-5) << x << "," << y;
        EXPECT_EQ(after.depth_mm(x, y) - before.depth_mm(x, y), 100);
        ++moved_pixels;
      }
    }
  }
  EXPECT_GT(moved_pixels, 1000);

  // A sideways move shifts the silhouette: the centre pixel now sees the wall.
  moved = quad.vertices;
  moved.row(0).array() += 1.0;
  renderer.UpdateVertices(quad_id, moved);
  renderer.Commit();
  renderer.Render(camera, RenderOptions(), &after);
  EXPECT_EQ(before.silhouette(80, 60), 1);
  EXPECT_EQ(after.silhouette(80, 60), 0);
  EXPECT_NEAR(after.depth(80, 60), 4.0, 1e-5);
}

// An axis-aligned box: it fills its own bounds, so its image touches the cropping rectangle.
Mesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh mesh;
  mesh.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.col(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()),
        (i & 4 ? hi.z() : lo.z());
  }
  mesh.triangles.resize(3, 12);
  mesh.triangles << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 3, 7, 4, 6, 3, 7,                //
      3, 1, 7, 6, 5, 4, 7, 6, 6, 2, 7, 5;
  return mesh;
}

// A body-like scene: two spheres and a box in front of a floor and a wall.
struct Scene {
  Renderer renderer;
  Mesh head, torso, hand, floor, wall;
  Scene()
      : head(MakeIcosphere(3, 0.12, {0.05, 1.6, 0})),
        torso(MakeIcosphere(3, 0.35, {0, 1.0, 0.05})),
        hand(MakeBox({0.35, 0.7, 0.1}, {0.5, 0.8, 0.25})),
        floor(MakeQuad({0, 0, 0}, {0, 1, 0}, 6.0)),
        wall(MakeQuad({0, 1, -2}, {0, 0, 1}, 6.0)) {
    std::vector<uint8_t> head_labels(head.vertices.cols(), 3);
    std::vector<uint8_t> torso_labels(torso.vertices.cols());
    for (size_t i = 0; i < torso_labels.size(); ++i) torso_labels[i] = i % 5;
    renderer.AddMesh(head.vertices, head.triangles, MeshKind::kDynamic, &head_labels);
    renderer.AddMesh(torso.vertices, torso.triangles, MeshKind::kDynamic, &torso_labels);
    renderer.AddMesh(hand.vertices, hand.triangles, MeshKind::kDynamic);
    renderer.AddMesh(floor.vertices, floor.triangles, MeshKind::kStatic);
    renderer.AddMesh(wall.vertices, wall.triangles, MeshKind::kStatic);
    renderer.Commit();
  }
};

std::vector<Camera> SceneCameras() {
  return {LookAt(SmallIntrinsics(), {0.4, 1.1, 2.5}, {0, 1.0, 0}),
          LookAt(CameraIntrinsics::KinectV1(), {-2.5, 1.0, 0.3}, {0, 1.0, 0}),
          LookAt(DistortedIntrinsics(), {1.5, 1.4, 1.8}, {0, 1.1, 0}),
          // Inside the bounds of the room (no cropping possible) and 10 cm from the torso.
          LookAt(SmallIntrinsics(), {0.0, 1.0, 0.5}, {0, 1.0, 0})};
}

TEST(Renderer, StrideAndRoiRenderOnlyTheirPixelsAndAgreeWithTheFullRender) {
  Scene scene;
  for (const Camera& camera : SceneCameras()) {
    for (bool dynamic_only : {false, true}) {
      RenderOptions options = AllMaps();
      options.dynamic_only = dynamic_only;
      RenderMaps full, part;
      scene.renderer.Render(camera, options, &full);
      ASSERT_GT(CountHits(full), 100);
      const int w = camera.intrinsics.width, h = camera.intrinsics.height;
      struct Case {
        int stride;
        Eigen::AlignedBox2i roi;
      };
      const Case cases[] = {
          {2, Eigen::AlignedBox2i()},
          {3,
           Eigen::AlignedBox2i(Eigen::Vector2i(w / 5, h / 4), Eigen::Vector2i(w * 3 / 4, h - 8))},
          {1, Eigen::AlignedBox2i(Eigen::Vector2i(7, 5), Eigen::Vector2i(w / 2, h / 2))},
          // Partly outside the image.
          {4, Eigen::AlignedBox2i(Eigen::Vector2i(-20, 13), Eigen::Vector2i(w + 5, h / 2))}};
      for (const Case& c : cases) {
        options.stride = c.stride;
        options.roi = c.roi;
        scene.renderer.Render(camera, options, &part);
        int rendered_hits = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            const bool in_roi = c.roi.isEmpty() || c.roi.contains(Eigen::Vector2i(x, y));
            if (in_roi && x % c.stride == 0 && y % c.stride == 0) {
              ASSERT_TRUE(SamePixel(full, part, x, y)) << x << "," << y;
              rendered_hits += full.depth(x, y) > 0 ? 1 : 0;
            } else {
              ASSERT_TRUE(IsBackground(part, x, y)) << x << "," << y;
            }
          }
        }
        EXPECT_GT(rendered_hits, 10);
      }
    }
  }
}

TEST(Renderer, CroppingToBoundsChangesNothing) {
  Scene scene;
  for (const Camera& camera : SceneCameras()) {
    for (bool dynamic_only : {false, true}) {
      for (int stride : {1, 3}) {
        RenderOptions options = AllMaps();
        options.dynamic_only = dynamic_only;
        options.stride = stride;
        RenderMaps cropped, uncropped;
        scene.renderer.Render(camera, options, &cropped);
        options.crop_to_bounds = false;
        scene.renderer.Render(camera, options, &uncropped);
        EXPECT_GT(CountHits(cropped), 10);
        EXPECT_EQ(CountDifferences(cropped, uncropped), 0);
      }
    }
  }
  // A lone box fills its bounds: its image reaches the edges of the cropping rectangle, so a crop
  // that is too tight shows here.
  Renderer box_renderer;
  box_renderer.AddMesh(scene.hand.vertices, scene.hand.triangles, MeshKind::kDynamic);
  box_renderer.Commit();
  int cameras_seeing_the_box = 0;
  for (const Camera& camera : SceneCameras()) {
    RenderOptions options = AllMaps();
    RenderMaps cropped, uncropped;
    box_renderer.Render(camera, options, &cropped);
    options.crop_to_bounds = false;
    box_renderer.Render(camera, options, &uncropped);
    cameras_seeing_the_box += CountHits(cropped) > 10 ? 1 : 0;
    EXPECT_EQ(CountDifferences(cropped, uncropped), 0);
  }
  EXPECT_GE(cameras_seeing_the_box, 3);
  // A camera looking away sees nothing, cropped or not.
  const Camera away = LookAt(SmallIntrinsics(), {0, 1, 3}, {0, 1, 6});
  RenderOptions options;
  options.dynamic_only = true;
  RenderMaps maps;
  scene.renderer.Render(away, options, &maps);
  EXPECT_EQ(CountHits(maps), 0);
}

TEST(Renderer, PacketSizesAndThreadsGiveTheSameMaps) {
  Scene scene;
  for (const Camera& camera : SceneCameras()) {
    RenderOptions options = AllMaps();
    RenderMaps reference, maps;
    scene.renderer.Render(camera, options, &reference);
    for (int packet : {1, 8, 16}) {
      for (int threads : {1, 2}) {
        options.packet_size = packet;
        options.threads = threads;
        scene.renderer.Render(camera, options, &maps);
        EXPECT_EQ(CountDifferences(reference, maps), 0)
            << packet << " rays, " << threads << " threads";
      }
    }
  }
}

TEST(Renderer, ConcurrentRendersMatchSerialOnes) {
  Scene scene;
  const std::vector<Camera> cameras = SceneCameras();
  std::vector<RenderMaps> serial(cameras.size()), parallel(cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i)
    scene.renderer.Render(cameras[i], AllMaps(), &serial[i]);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < cameras.size(); ++i) {
    threads.emplace_back([&, i] {
      for (int repeat = 0; repeat < 3; ++repeat)
        scene.renderer.Render(cameras[i], AllMaps(), &parallel[i]);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (size_t i = 0; i < cameras.size(); ++i)
    EXPECT_EQ(CountDifferences(serial[i], parallel[i]), 0);
}

TEST(Renderer, MapsNotAskedForAreEmptyAndBuffersAreReused) {
  Scene scene;
  const Camera camera = SceneCameras()[0];
  RenderOptions options;
  options.output_labels = false;
  options.output_triangles = false;
  RenderMaps maps;
  scene.renderer.Render(camera, options, &maps);
  EXPECT_EQ(maps.depth.width(), camera.intrinsics.width);
  EXPECT_TRUE(maps.silhouette.empty());
  EXPECT_TRUE(maps.part.empty());
  EXPECT_TRUE(maps.triangle.empty());
  EXPECT_TRUE(maps.barycentric.empty());
  EXPECT_TRUE(maps.normal.empty());
  const float* buffer = maps.depth.data();
  scene.renderer.Render(camera, options, &maps);
  EXPECT_EQ(maps.depth.data(), buffer);
}

TEST(Renderer, ReusedMapsEqualFreshOnes) {
  Scene scene;
  const std::vector<Camera> cameras = SceneCameras();
  RenderMaps reused;
  for (int round = 0; round < 2; ++round) {
    for (size_t i = 0; i < cameras.size(); ++i) {
      for (bool dynamic_only : {true, false}) {
        RenderOptions options = AllMaps();
        options.dynamic_only = dynamic_only;
        options.stride = 1 + static_cast<int>(i % 2);
        RenderMaps fresh;
        scene.renderer.Render(cameras[i], options, &fresh);
        scene.renderer.Render(cameras[i], options, &reused);
        EXPECT_EQ(CountDifferences(fresh, reused), 0) << i;
        EXPECT_EQ(fresh.rays_cast(), reused.rays_cast()) << i;
      }
    }
  }
  // Pixels written by hand are reset after Invalidate().
  const Camera& camera = cameras[0];
  RenderOptions options = AllMaps();
  options.dynamic_only = true;
  RenderMaps fresh;
  scene.renderer.Render(camera, options, &fresh);
  scene.renderer.Render(camera, options, &reused);
  reused.depth(0, 0) = 5.0f;
  reused.mesh(1, 0) = 3;
  reused.Invalidate();
  scene.renderer.Render(camera, options, &reused);
  EXPECT_EQ(CountDifferences(fresh, reused), 0);
}

TEST(Renderer, MillimetreDepthSaturatesToZeroOutsideItsRange) {
  Camera camera;
  camera.intrinsics = SmallIntrinsics();
  for (const auto& [z, expected_mm] : std::vector<std::pair<double, int>>{
           {0.0004, 0}, {0.0007, 1}, {1.2345, 1235}, {65.535, 65535}, {66.0, 0}}) {
    const Mesh quad = MakeQuad({0, 0, z}, {0, 0, -1}, 200.0);
    Renderer renderer;
    renderer.AddMesh(quad.vertices, quad.triangles, MeshKind::kDynamic);
    renderer.Commit();
    RenderMaps maps;
    renderer.Render(camera, RenderOptions(), &maps);
    EXPECT_NEAR(maps.depth(79, 60), z, 1e-5 * z);
    EXPECT_EQ(maps.depth_mm(79, 60), expected_mm) << z;
  }
}

TEST(Renderer, MovedRendererKeepsItsMeshes) {
  const Mesh sphere = MakeIcosphere(2, 0.3, {0, 0, 2});
  Renderer first;
  first.AddMesh(sphere.vertices, sphere.triangles, MeshKind::kDynamic);
  first.Commit();
  Camera camera;
  camera.intrinsics = SmallIntrinsics();
  RenderMaps before, after;
  first.Render(camera, AllMaps(), &before);
  Renderer second(std::move(first));
  Renderer third;
  third = std::move(second);
  third.Render(camera, AllMaps(), &after);
  EXPECT_GT(CountHits(after), 100);
  EXPECT_EQ(CountDifferences(before, after), 0);
}

TEST(Renderer, EmptySceneRendersBackground) {
  Renderer renderer;
  renderer.Commit();
  Camera camera;
  camera.intrinsics = SmallIntrinsics();
  RenderMaps maps;
  renderer.Render(camera, AllMaps(), &maps);
  EXPECT_EQ(CountHits(maps), 0);
  EXPECT_TRUE(IsBackground(maps, 3, 4));
  EXPECT_TRUE(renderer.Bounds(false).isEmpty());
}

TEST(RenderOptions, ValidationNamesTheProblem) {
  RenderOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.stride = 0;
  Status status = options.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("stride"), std::string::npos) << status.message();
  options.stride = 1;
  options.packet_size = 4;
  status = options.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("packet_size"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace mocap
