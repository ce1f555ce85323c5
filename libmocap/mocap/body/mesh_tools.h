#pragma once

// Mesh tools behind the template body (docs/body_template.md) that need no body: marching
// tetrahedra over a signed distance field and a quadric-error decimator for closed manifolds.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mocap {

// A triangle mesh as the tools build it (vertex positions and vertex-index triples).
struct RawMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

// The surface {signed_distance = 0} (negative inside) inside `bounds`, extracted by marching
// tetrahedra (Kuhn split of cubic cells of edge `spacing`) over a sparse grid: coarse blocks are
// refined only near the surface. The result is closed (the grid's boundary counts as outside) and
// its triangles face outwards. signed_distance is called concurrently (TBB, in the caller's
// arena) and must be thread-safe. Returns the number of distance samples taken.
int64_t MarchingTetrahedra(const std::function<double(const Eigen::Vector3d&)>& signed_distance,
                           const Eigen::AlignedBox3d& bounds, double spacing, RawMesh* mesh);

// Quadric-error edge collapse (Garland and Heckbert) of a closed manifold mesh down to
// `target_vertices` (or as far as legal collapses go): it stays closed and manifold, and no
// triangle flips or gets much worse. `length_weight` (per m^2) adds the squared edge length to
// the cost, which evens out triangles where the surface is flat. Unused vertices are dropped.
void DecimateMesh(const RawMesh& mesh, int target_vertices, double length_weight,
                  Eigen::Matrix3Xd* vertices, Eigen::Matrix3Xi* triangles);

}  // namespace mocap
