#pragma once

// PLY 1.0 triangle meshes and point clouds (docs/body_model.md, "mesh.ply"): the reader behind a
// body folder's mesh.ply and mocap-scan's --cloud output. Needs nothing of the body.

#include <string>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

// PLY files of ours (WritePlyMesh's header): what a tool may replace.
OutputKind PlyFileKind();

// Writes binary little-endian PLY with double coordinates and int triangles (none for a point
// cloud), atomically. Every triangle index must be in range (else an error naming `path`).
Status WritePlyMesh(const std::string& path, const Eigen::Matrix3Xd& vertices,
                    const Eigen::Matrix3Xi& triangles);

// Accepts any PLY 1.0 (ASCII, binary little- or big-endian) whose vertex element has x, y, z and
// whose face element holds triangles in a vertex_indices (or vertex_index) list; other elements
// and properties are skipped. Vertices and triangles come back in file order (nothing is merged
// or reordered). The message names `path` and the problem.
Status ReadPlyMesh(const std::string& path, Eigen::Matrix3Xd* vertices,
                   Eigen::Matrix3Xi* triangles);

}  // namespace mocap
