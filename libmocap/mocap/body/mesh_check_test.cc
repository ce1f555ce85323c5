#include "mocap/body/mesh_check.h"

#include <gtest/gtest.h>

namespace mocap {
namespace {

struct Mesh {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

// The unit cube [0, 1]^3 offset by `origin`, counter-clockwise seen from outside.
Mesh MakeCube(const Eigen::Vector3d& origin = Eigen::Vector3d::Zero()) {
  Mesh mesh;
  mesh.vertices.resize(3, 8);
  for (int c = 0; c < 8; ++c) {
    mesh.vertices.col(c) = origin + Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
  }
  mesh.triangles.resize(3, 12);
  mesh.triangles << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 6, 7, 4, 6, 3, 7,                //
      3, 1, 7, 6, 5, 4, 7, 3, 6, 2, 7, 5;
  return mesh;
}

Mesh Concatenate(const Mesh& a, const Mesh& b) {
  Mesh mesh;
  mesh.vertices.resize(3, a.vertices.cols() + b.vertices.cols());
  mesh.vertices << a.vertices, b.vertices;
  mesh.triangles.resize(3, a.triangles.cols() + b.triangles.cols());
  mesh.triangles << a.triangles,
      (b.triangles.array() + static_cast<int>(a.vertices.cols())).matrix();
  return mesh;
}

TEST(MeshCheck, CubeIsWatertight) {
  const Mesh cube = MakeCube();
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_TRUE(report.watertight()) << report.ToString();
  EXPECT_EQ(report.num_vertices, 8);
  EXPECT_EQ(report.num_triangles, 12);
  EXPECT_EQ(report.components, 1);
  EXPECT_EQ(report.euler_characteristic, 2);
  EXPECT_NEAR(report.volume, 1.0, 1e-12);
  EXPECT_NEAR(report.area, 6.0, 1e-12);
}

TEST(MeshCheck, InsideOutCubeHasNegativeVolume) {
  Mesh cube = MakeCube();
  cube.triangles.row(1).swap(cube.triangles.row(2));
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_EQ(report.inconsistent_edges, 0);
  EXPECT_NEAR(report.volume, -1.0, 1e-12);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, FindsAHole) {
  Mesh cube = MakeCube();
  cube.triangles.conservativeResize(3, 11);  // drop the last triangle
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_EQ(report.boundary_edges, 3);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, FindsAFlippedTriangle) {
  Mesh cube = MakeCube();
  std::swap(cube.triangles(1, 5), cube.triangles(2, 5));
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_EQ(report.inconsistent_edges, 3);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, FindsANonManifoldEdge) {
  Mesh cube = MakeCube();
  // A fin on the edge 0-2 (used by two cube triangles already).
  cube.vertices.conservativeResize(3, 9);
  cube.vertices.col(8) = Eigen::Vector3d(-1, 0.5, 0);
  cube.triangles.conservativeResize(3, 13);
  cube.triangles.col(12) << 0, 2, 8;
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_EQ(report.non_manifold_edges, 1);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, FindsANonManifoldVertex) {
  // Two cubes touching at one corner: (1,1,1) of the first is (0,0,0) of the second.
  Mesh pair = Concatenate(MakeCube(), MakeCube(Eigen::Vector3d(1, 1, 1)));
  for (int t = 0; t < pair.triangles.cols(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (pair.triangles(k, t) == 8) pair.triangles(k, t) = 7;
    }
  }
  const MeshTopologyReport report = AnalyseMeshTopology(pair.vertices, pair.triangles);
  EXPECT_EQ(report.non_manifold_vertices, 1);
  EXPECT_EQ(report.non_manifold_edges, 0);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_EQ(report.unused_vertices, 1);
  EXPECT_EQ(report.components, 1);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, CountsComponents) {
  const Mesh pair = Concatenate(MakeCube(), MakeCube(Eigen::Vector3d(3, 0, 0)));
  const MeshTopologyReport report = AnalyseMeshTopology(pair.vertices, pair.triangles);
  EXPECT_EQ(report.components, 2);
  EXPECT_EQ(report.euler_characteristic, 4);
  EXPECT_NEAR(report.volume, 2.0, 1e-12);
  EXPECT_FALSE(report.watertight());
}

TEST(MeshCheck, BadIndicesAreDegenerateNotFatal) {
  Mesh cube = MakeCube();
  cube.triangles(0, 3) = 8;                     // out of range
  cube.triangles(1, 4) = -1;                    // negative
  cube.triangles(2, 6) = cube.triangles(0, 6);  // repeated vertex
  const MeshTopologyReport report = AnalyseMeshTopology(cube.vertices, cube.triangles);
  EXPECT_EQ(report.degenerate_triangles, 3);
  EXPECT_GT(report.boundary_edges, 0);
  EXPECT_FALSE(report.watertight());
  const MeshTopologyReport empty =
      AnalyseMeshTopology(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xi(3, 0));
  EXPECT_FALSE(empty.watertight());
  EXPECT_EQ(empty.components, 0);
}

}  // namespace
}  // namespace mocap
