#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"

namespace mocap {

// Up to four (part, weight) pairs per vertex; unused slots have weight 0. Weights sum to 1.
struct SkinWeights {
  std::array<uint8_t, 4> parts = {0, 0, 0, 0};
  std::array<float, 4> weights = {1, 0, 0, 0};
};

// A skinned body: skeleton, rest-pose triangle mesh (metres, skeleton frame), skinning weights and
// one part label per vertex. On disk it is a folder (body/body_io.h).
struct BodyModel {
  Skeleton skeleton;
  Eigen::Matrix3Xd rest_vertices;          // 3 x V
  Eigen::Matrix3Xi triangles;              // 3 x F, counter-clockwise seen from outside
  std::vector<SkinWeights> weights;        // V
  std::vector<uint8_t> labels;             // V, PartIndex of each vertex
  // Optional per-vertex confidence in [0, 1] (V values, or empty = every vertex 1): how much a
  // subject scan (mocap-scan, docs/shape.md) trusts the vertex's shape, from the sensor's depth
  // error where a camera faced it; template-only vertices get a low value.
  std::vector<float> confidence;

  int num_vertices() const { return static_cast<int>(rest_vertices.cols()); }
  int num_triangles() const { return static_cast<int>(triangles.cols()); }
  // The confidence of a vertex (1 when none is stored).
  float VertexConfidence(int vertex) const {
    return confidence.empty() ? 1.0f : confidence[vertex];
  }

  // Sizes agree, indices in range, weights normalised, values finite; the message says what is
  // wrong.
  Status Validate() const;
};

}  // namespace mocap
