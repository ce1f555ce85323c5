#pragma once

// Non-rigid deformation of a posed template toward a scan cloud (docs/shape.md): a displacement
// per vertex minimising the distance to the cloud along the vertex normal plus a membrane
// (uniform graph Laplacian) smoothness of the displacements and a weak pull to zero, so vertices
// no camera saw follow their neighbours smoothly and keep the template's shape; then a few
// rounds of uniform-Laplacian smoothing of the displacement field.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/shape/scan_cloud.h"

namespace mocap {

struct NonrigidFitOptions {
  // Rounds of (find correspondences, solve the sparse linear system).
  int iterations = 3;
  // A vertex's target is the mean of its `neighbours` nearest cloud points when the nearest is
  // within max_distance_m and the cloud normal agrees with the vertex normal within
  // max_normal_angle_deg; the displacement is pulled along the vertex normal to that target.
  int neighbours = 6;
  double max_distance_m = 0.04;
  double max_normal_angle_deg = 60.0;
  // Weight of the point-to-point pull to the target against the point-to-plane one (1): keeps the
  // vertices from sliding along the surface, which the normal term alone leaves free.
  double point_weight = 0.1;
  // Weight of the membrane term per edge, and of the pull of each displacement toward zero,
  // against a data weight of 1 per matched vertex.
  double smoothness = 0.5;
  double anchor = 0.002;
  // Uniform-Laplacian smoothing of the final displacements (d <- d + step (mean of neighbours -
  // d)).
  int smoothing_iterations = 2;
  double smoothing_step = 0.5;

  Status Validate() const;
};

struct NonrigidFitResult {
  Eigen::Matrix3Xd vertices;  // deformed
  // Per vertex the nearest cloud point of the last round's match, -1 for a vertex no camera saw.
  std::vector<int> match;
  double mean_distance_before_m = 0.0;  // over the matched vertices, along the normals
  double mean_distance_after_m = 0.0;
};

// Deforms `vertices` (a posed closed mesh) toward the cloud. Errors: invalid options, an empty
// cloud, triangle indices out of range.
Status FitNonrigid(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                   const ScanCloud& cloud, const NonrigidFitOptions& options,
                   NonrigidFitResult* result);

// The vertex neighbours of a triangle mesh (sorted, unique).
std::vector<std::vector<int>> VertexNeighbours(int num_vertices, const Eigen::Matrix3Xi& triangles);

// Uniform-Laplacian smoothing of per-vertex values: x <- x + step (mean of the neighbours - x).
void SmoothUniformLaplacian(const std::vector<std::vector<int>>& neighbours, int iterations,
                            double step, Eigen::Matrix3Xd* values);

}  // namespace mocap
