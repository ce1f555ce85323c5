#pragma once

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"

namespace mocap {

// Linear-blend skinning: x = sum_i w_i T_i x_rest over a vertex's (part, weight) pairs, with
// T_i = posed.world_from_rest(part i). The weights are divided by their sum (float weights are
// never exactly normalised), so the rest pose reproduces the rest mesh. Resizes *vertices only
// when its size differs. The body's sizes must agree (BodyModel::Validate).
void SkinVertices(const BodyModel& body, const PosedSkeleton& posed, Eigen::Matrix3Xd* vertices);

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

}  // namespace mocap
