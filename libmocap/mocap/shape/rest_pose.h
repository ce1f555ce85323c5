#pragma once

// Back from the scanned pose to the rest pose (docs/shape.md): inverse linear-blend skinning of
// the deformed vertices, and the joint centres moved with the surface around them.

#include <array>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"

namespace mocap {

// The blended skinning map of one vertex, x_posed = linear * x_rest + translation: the weighted
// mean of its parts' transforms.
struct VertexSkinMap {
  Eigen::Matrix3d linear;
  Eigen::Vector3d translation;
};
VertexSkinMap BlendedSkinMap(const BodyModel& body, const PosedSkeleton& posed, int vertex);

// Inverts SkinVertices: for each vertex the rest position r with sum_i w_i T_i r = x, where the
// blend of the vertex's part transforms is an affine map (invertible for rigid T_i with
// non-negative weights unless the rotations nearly cancel). `posed` is the body's skeleton at
// the pose the vertices were skinned with. Resizes *rest.
void InverseSkinVertices(const BodyModel& body, const PosedSkeleton& posed,
                         const Eigen::Matrix3Xd& vertices, Eigen::Matrix3Xd* rest);

// The body's skeleton with its joint centres (and the head centre) moved with the surface from
// `old_rest` (the body's rest vertices) to `new_rest` (same topology): each joint by the mean
// displacement of its band (the vertices whose skinning weights hold at least band_weight on
// both the part and its parent: a ring around the joint, so both sides of a limb or the torso
// count), the root joint and the head centre by that of their `neighbours` nearest vertices, and
// a joint with fewer than 8 band vertices likewise. Axes, limits and sites follow
// (Skeleton::FromJointCentres); the head centre is the "head" site.
Skeleton MoveJointsWithSurface(const BodyModel& body, const Eigen::Matrix3Xd& new_rest,
                               double band_weight = 0.2, int neighbours = 48);

}  // namespace mocap
