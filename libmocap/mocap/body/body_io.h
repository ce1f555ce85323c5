#pragma once

// Body folders (DESIGN.md §4, docs/body_model.md): a skinned body on disk is a folder
//   skeleton.yaml  format version, the 16 parts with their parents and rest joint centres, the 36
//                  DoFs (name, type, part, axis, lower, upper; .inf / -.inf when unbounded) and
//                  the sites (name, part, rest position)
//   mesh.ply       the rest-pose triangle mesh: metres, skeleton frame, binary little-endian PLY
//                  with double coordinates, vertices and triangles in BodyModel order
//   skinning.csv   vertex,label,part0,weight0,...,part3,weight3 with part names, one row per
//                  vertex in order
//   confidence.csv optional: vertex,confidence (in [0, 1]), one row per vertex in order
//                  (BodyModel::confidence; absent = empty, every vertex 1)
// Writing then reading a body gives it back exactly (doubles and floats bit for bit).

#include <string>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"
// mesh.ply is read and written by io/ply.h (ReadPlyMesh, WritePlyMesh, PlyFileKind).
#include "mocap/io/ply.h"

namespace mocap {

// The file names inside a body folder.
constexpr const char* kSkeletonFileName = "skeleton.yaml";
constexpr const char* kMeshFileName = "mesh.ply";
constexpr const char* kSkinningFileName = "skinning.csv";
constexpr const char* kConfidenceFileName = "confidence.csv";  // optional
// The skeleton.yaml format version this build writes and reads.
constexpr int kBodyFolderVersion = 1;

// The first characters of every skeleton.yaml we write: the marker of a body folder of ours.
constexpr const char* kSkeletonMarker = "# libmocap body skeleton";

// Body folders: an existing one is replaceable when it is empty, or holds nothing but the body
// files and a skeleton.yaml that starts with kSkeletonMarker (atomic_output.h).
OutputKind BodyFolderKind();

// Writes the body (which must pass BodyModel::Validate) as a folder. The files are written into a
// temporary folder beside `dir` that then replaces `dir` in one exchange, so `dir` is never left
// half-written (ReplaceFolderAtomically). Missing parent folders are created. An existing `dir`
// is replaced only when BodyFolderKind accepts it; anything else is refused.
Status WriteBodyFolder(const std::string& dir, const BodyModel& body);

// Reads and checks a body folder: every file present and well formed, known part names, finite
// numbers, the fixed DoF layout, the 15 evaluation sites, one skinning row per mesh vertex,
// indices in range; then Skeleton::Validate and BodyModel::Validate. The message names the file
// and the problem. *body is changed only on success.
Status ReadBodyFolder(const std::string& dir, BodyModel* body);

// Loads a body by its command-line name: "builtin:default" generates the template body with
// MakeTemplateBody for the shape `shape_text` ("height=1.8,..." as BodyShape::Parse reads it;
// empty for the defaults); anything else is a body folder, and then `shape_text` must be empty
// (a folder's shape is fixed).
Status LoadBody(const std::string& spec, const std::string& shape_text, BodyModel* body);

}  // namespace mocap
