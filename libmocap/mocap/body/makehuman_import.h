#pragma once

// Import of the MakeHuman hm08 base mesh with its cmu_mb rig and skinning weights (CC0, in
// ../shared/data/makehuman) into a BodyModel (docs/body_model.md, "MakeHuman import").

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"

namespace mocap {

// A MakeHuman morph target (`.target`: one line per moved obj vertex, `index dx dy dz` in the base
// mesh's decimetres, '#' comments) and how much of it to apply: base + weight * offset.
struct MakeHumanTarget {
  std::string path;
  double weight = 1.0;  // in [kMinWeight, kMaxWeight]; 1 is the target as MakeHuman made it
  // MakeHuman's own range. Beyond it is extrapolation: at -1 the heavy woman's target leaves the
  // mid-spine joint outside the thinned body (docs/body_model.md).
  static constexpr double kMinWeight = 0.0;
  static constexpr double kMaxWeight = 1.0;
};

struct MakeHumanImportOptions {
  // Applied in order to all obj vertices (body, helper geometry and joint cubes) before the body
  // is rigged; their offsets add. docs/body_model.md says how the joints follow.
  std::vector<MakeHumanTarget> targets;
  // Floor to the top of the head in metres after the morph, by a uniform scale about the point on
  // the floor under the root joint; 0 keeps the morphed size. Otherwise in [kMinHeight,
  // kMaxHeight].
  double height = 0.0;
  static constexpr double kMinHeight = 1.0;
  static constexpr double kMaxHeight = 2.5;

  // False with a one-line reason for a weight or height out of range or not finite.
  Status Validate() const;
};

// One applied target.
struct MakeHumanTargetReport {
  std::string path;
  double weight = 0.0;
  int vertices = 0;        // obj vertices the file lists
  int body_vertices = 0;   // ... of them on the body
  bool moves_rig = false;  // lists joint-cube vertices: the rig follows them as in MakeHuman
};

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
  std::vector<MakeHumanTargetReport> targets;  // in the order applied
  int vertices_moved = 0;                      // body vertices the targets together moved
  int joints_carried = 0;       // rig joints moved by the body's mean value coordinates (below)
  double morphed_height = 0.0;  // metres, floor to the top of the head before --height scaling
  double scale = 1.0;           // the uniform scale applied for MakeHumanImportOptions::height
  double height = 0.0;          // metres, floor to the top of the head of the imported body

  // One line: "base.obj: 19158 vertices; body 13380 vertices, 13378 quads -> 26756 triangles, ...".
  std::string ToString() const;
  // One line per applied target ("target FILE x 0.5: 7299 vertices (3707 body), rig ..."),
  // empty without targets.
  std::string TargetsReport() const;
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
// The same with morph targets applied first and an optional height. Invalid options, a
// missing or malformed target file (named with its line) or an index beyond base.obj's vertices
// are errors; *body changes only on success.
Status ImportMakeHuman(const std::string& makehuman_dir, const MakeHumanImportOptions& options,
                       BodyModel* body, MakeHumanImportSummary* summary = nullptr);

// Reads a `.target` file: *offsets gets (obj vertex index, offset in decimetres) per line.
// Errors name the file and line: a line that is not `index dx dy dz`, a non-finite number, a
// negative index or one >= num_obj_vertices, an index listed twice.
Status ReadMakeHumanTarget(const std::string& path, int num_obj_vertices,
                           std::vector<std::pair<int, Eigen::Vector3d>>* offsets);

// Mean value coordinates (Ju, Schaefer, Warren 2005) of `point` with respect to a closed triangle
// mesh, normalised to sum to 1: sum_v w_v * vertices.col(v) == point for a point inside. Used to
// carry a joint along with a morph that does not move the rig: joint offset = sum_v w_v * offset_v.
Eigen::VectorXd MeanValueCoordinates(const Eigen::Matrix3Xd& vertices,
                                     const Eigen::Matrix3Xi& triangles,
                                     const Eigen::Vector3d& point);

// The part a cmu_mb bone is merged into; false for a name that is not a cmu_mb bone.
bool CmuMbBonePart(const std::string& bone, Part* part);

// Closes every boundary loop of a triangle mesh with a fan from the loop's first vertex, oriented
// like the triangles around it (each boundary edge is used once more, in the other direction).
// Returns the number of loops closed; *added (optional) gets the triangles added.
int FillBoundaryLoops(Eigen::Matrix3Xi* triangles, int* added = nullptr);

}  // namespace mocap
