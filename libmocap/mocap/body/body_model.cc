#include "mocap/body/body_model.h"

#include <cmath>
#include <sstream>

namespace mocap {

Status BodyModel::Validate() const {
  MOCAP_RETURN_IF_ERROR(skeleton.Validate().WithContext("skeleton"));
  const int num_v = num_vertices();
  if (num_v == 0) return Status::Error("the mesh has no vertices");
  if (num_triangles() == 0) return Status::Error("the mesh has no triangles");
  if (static_cast<int>(weights.size()) != num_v) {
    return Status::Error("there are " + std::to_string(weights.size()) + " skinning weights for " +
                         std::to_string(num_v) + " vertices");
  }
  if (static_cast<int>(labels.size()) != num_v) {
    return Status::Error("there are " + std::to_string(labels.size()) + " part labels for " +
                         std::to_string(num_v) + " vertices");
  }
  for (int v = 0; v < num_v; ++v) {
    if (!rest_vertices.col(v).allFinite()) {
      return Status::Error("vertex " + std::to_string(v) + " has a non-finite position");
    }
    if (labels[v] >= kNumParts) {
      return Status::Error("vertex " + std::to_string(v) + " has part label " +
                           std::to_string(labels[v]) + " (parts are 0.." +
                           std::to_string(kNumParts - 1) + ")");
    }
    const SkinWeights& w = weights[v];
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      if (w.parts[k] >= kNumParts) {
        return Status::Error("vertex " + std::to_string(v) + " has a skinning weight on part " +
                             std::to_string(w.parts[k]) + " (parts are 0.." +
                             std::to_string(kNumParts - 1) + ")");
      }
      if (!std::isfinite(w.weights[k]) || w.weights[k] < 0) {
        std::ostringstream out;
        out << "vertex " << v << " has skinning weight " << w.weights[k]
            << " (weights must be finite and >= 0)";
        return Status::Error(out.str());
      }
      sum += w.weights[k];
    }
    if (std::abs(sum - 1.0) > 1e-3) {
      std::ostringstream out;
      out << "vertex " << v << " has skinning weights summing to " << sum;
      return Status::Error(out.str());
    }
  }
  if (!confidence.empty() && static_cast<int>(confidence.size()) != num_v) {
    return Status::Error("there are " + std::to_string(confidence.size()) +
                         " confidence values for " + std::to_string(num_v) +
                         " vertices (one per vertex, or none)");
  }
  for (size_t v = 0; v < confidence.size(); ++v) {
    if (!(confidence[v] >= 0.0f && confidence[v] <= 1.0f)) {  // also catches NaN
      std::ostringstream out;
      out << "vertex " << v << " has confidence " << confidence[v] << " (must be in [0, 1])";
      return Status::Error(out.str());
    }
  }
  for (int f = 0; f < num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int index = triangles(k, f);
      if (index < 0 || index >= num_v) {
        return Status::Error("triangle " + std::to_string(f) + " has vertex index " +
                             std::to_string(index) + " (the mesh has " + std::to_string(num_v) +
                             " vertices)");
      }
    }
  }
  return Status::Ok();
}

}  // namespace mocap
