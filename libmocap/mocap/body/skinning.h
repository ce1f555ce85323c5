#pragma once

#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"

namespace mocap {

// Linear-blend skinning: x = sum_i w_i T_i x_rest over a vertex's (part, weight) pairs, with
// T_i = posed.world_from_rest(part i). The weights are divided by their sum (float weights are
// never exactly normalised), so the rest pose reproduces the rest mesh. Resizes *vertices only
// when its size differs. The body's sizes must agree (BodyModel::Validate).
// With `threads` > 1, ranges of vertices on up to that many threads (the same result).
void SkinVertices(const BodyModel& body, const PosedSkeleton& posed, Eigen::Matrix3Xd* vertices,
                  int threads = 1);

// One skinned vertex.
Eigen::Vector3d SkinVertex(const BodyModel& body, const PosedSkeleton& posed, int vertex);

// d(skinned vertex)/d(pose) = sum_i w_i d(T_i x_rest)/dq. Each part's rigid Jacobian is taken at
// that part's own transformed point T_i x_rest, not at the blended position: the two differ for
// hinges that move only some of the vertex's parts.
void SkinnedVertexJacobian(const BodyModel& body, const PosedSkeleton& posed, int vertex,
                           PointJacobian* jacobian);
// The same; world_position is ignored (the correct Jacobian needs each part's own point, which is
// recomputed from the rest vertex). Kept for callers that already have the skinned position.
void SkinnedVertexJacobian(const BodyModel& body, const PosedSkeleton& posed, int vertex,
                           const Eigen::Vector3d& world_position, PointJacobian* jacobian);

// Area-weighted vertex normals of a triangle mesh (counter-clockwise seen from outside), unit
// length; a vertex in no (non-degenerate) triangle gets (0, 0, 0). Resizes only when needed.
void ComputeVertexNormals(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                          Eigen::Matrix3Xd* normals);

// Per vertex, the triangles it is a corner of, in increasing order (a triangle twice where it
// uses the vertex twice): what the parallel ComputeVertexNormals gathers from.
struct VertexTriangles {
  std::vector<int> begin;  // vertex v's triangles are triangles[begin[v] .. begin[v + 1])
  std::vector<int> triangles;
  Eigen::Matrix3Xi mesh;  // the triangles it was built for
  void Build(const Eigen::Matrix3Xi& mesh_triangles, int num_vertices);
  // Whether it was built for these triangles (compared whole: ~10 us for a body).
  bool Matches(const Eigen::Matrix3Xi& mesh_triangles, int num_vertices) const {
    return static_cast<int>(begin.size()) == num_vertices + 1 &&
           mesh.cols() == mesh_triangles.cols() && mesh == mesh_triangles;
  }
};

// The same normals bit for bit, on up to `threads` threads: the triangles' normals in parallel
// into *triangle_normals (scratch, resized when needed), then each vertex sums its triangles' in
// the order the serial version adds them.
void ComputeVertexNormals(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                          const VertexTriangles& vertex_triangles, int threads,
                          Eigen::Matrix3Xd* triangle_normals, Eigen::Matrix3Xd* normals);

}  // namespace mocap
