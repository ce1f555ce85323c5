#include "mocap/body/mesh_tools.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mocap/body/mesh_check.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 0.3;
constexpr double kSpacing = 0.02;
const Eigen::Vector3d kCentre(0.1, 0.2, 0.3);

double SphereDistance(const Eigen::Vector3d& p) { return (p - kCentre).norm() - kRadius; }

RawMesh Sphere() {
  const Eigen::AlignedBox3d bounds(kCentre - Eigen::Vector3d::Constant(kRadius),
                                   kCentre + Eigen::Vector3d::Constant(kRadius));
  RawMesh mesh;
  EXPECT_GT(MarchingTetrahedra(SphereDistance, bounds, kSpacing, &mesh), 0);
  return mesh;
}

void ToMatrices(const RawMesh& mesh, Eigen::Matrix3Xd* vertices, Eigen::Matrix3Xi* triangles) {
  vertices->resize(3, mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) vertices->col(v) = mesh.vertices[v];
  triangles->resize(3, mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) triangles->col(f) = mesh.triangles[f];
}

// The surface is closed, outward, a topological sphere, and encloses the sphere's volume.
TEST(MarchingTetrahedraTest, SphereIsClosedOnTheSurfaceAndHasItsVolume) {
  const RawMesh mesh = Sphere();
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
  ToMatrices(mesh, &vertices, &triangles);
  const MeshTopologyReport report = AnalyseMeshTopology(vertices, triangles);
  EXPECT_TRUE(report.watertight()) << report.ToString();
  EXPECT_EQ(report.euler_characteristic, 2) << report.ToString();
  const double volume = 4.0 / 3.0 * kPi * std::pow(kRadius, 3);
  EXPECT_NEAR(report.volume, volume, 0.01 * volume) << report.ToString();
  // Vertices interpolate the distance linearly along grid edges: close to the surface.
  for (int v = 0; v < vertices.cols(); ++v) {
    EXPECT_LT(std::abs(SphereDistance(vertices.col(v))), 0.1 * kSpacing) << "vertex " << v;
  }
}

// Decimation reaches the target count exactly and keeps the sphere closed and its shape.
TEST(DecimateMeshTest, ReachesTheTargetAndKeepsASphereClosed) {
  const RawMesh mesh = Sphere();
  // About a fifth of marching tetrahedra's count, as the template body decimates.
  const int target = static_cast<int>(mesh.vertices.size()) / 5;
  ASSERT_GT(target, 500);
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
  DecimateMesh(mesh, target, 0.01, &vertices, &triangles);
  EXPECT_EQ(vertices.cols(), target);
  const MeshTopologyReport report = AnalyseMeshTopology(vertices, triangles);
  EXPECT_TRUE(report.watertight()) << report.ToString();
  EXPECT_EQ(report.euler_characteristic, 2) << report.ToString();
  EXPECT_EQ(report.unused_vertices, 0);
  const double volume = 4.0 / 3.0 * kPi * std::pow(kRadius, 3);
  EXPECT_NEAR(report.volume, volume, 0.05 * volume) << report.ToString();
  double worst = 0.0;
  for (int v = 0; v < vertices.cols(); ++v) {
    worst = std::max(worst, std::abs(SphereDistance(vertices.col(v))));
  }
  EXPECT_LT(worst, 0.05 * kRadius) << vertices.cols() << " of " << mesh.vertices.size();
}

}  // namespace
}  // namespace mocap
