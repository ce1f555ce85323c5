#pragma once

// Import of the MakeHuman hm08 base mesh with its cmu_mb rig and skinning weights (CC0, in
// ../shared/data/makehuman) into a BodyModel (docs/body_model.md, "MakeHuman import").

#include <string>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"

namespace mocap {

// What the import found and did.
struct MakeHumanImportSummary {
  int obj_vertices = 0;   // vertices in base.obj (body, helper geometry and joint cubes)
  int body_vertices = 0;  // vertices of the imported body: the obj's "body" group
  int body_quads = 0;     // faces of base.obj on body vertices only, by size
  int body_triangles_in = 0;
  int dropped_faces = 0;   // faces mixing body and helper vertices (none in hm08)
  int holes_filled = 0;    // boundary loops closed by a triangle fan
  int fill_triangles = 0;  // triangles those fans added
  int triangles = 0;       // triangles of the imported body
  double height = 0.0;     // metres, floor to the top of the head

  // One line: "base.obj: 19158 vertices; body 13380 vertices, 13378 quads -> 26756 triangles, ...".
  std::string ToString() const;
};

// Reads base.obj, basemesh_vertex_groups.json, rigs/rig.cmu_mb.json and rigs/weights.cmu_mb.json
// from `makehuman_dir` and builds the body: the "body" vertices in their obj order, metres, in the
// skeleton frame with the feet on y = 0 and the root joint at x = z = 0; quads split along their
// shorter diagonal; boundary loops, if any, fan-filled so the mesh is watertight; the 31 cmu_mb
// bones merged into the 16 parts (weights summed per part, the four largest kept and
// renormalised, label = the largest); joint centres from the rig's joint cubes; then
// Skeleton::FromJointCentres. Errors name the file and the problem.
Status ImportMakeHuman(const std::string& makehuman_dir, BodyModel* body,
                       MakeHumanImportSummary* summary = nullptr);

// The part a cmu_mb bone is merged into; false for a name that is not a cmu_mb bone.
bool CmuMbBonePart(const std::string& bone, Part* part);

// Closes every boundary loop of a triangle mesh with a fan from the loop's first vertex, oriented
// like the triangles around it (each boundary edge is used once more, in the other direction).
// Returns the number of loops closed; *added (optional) gets the triangles added.
int FillBoundaryLoops(Eigen::Matrix3Xi* triangles, int* added = nullptr);

}  // namespace mocap
