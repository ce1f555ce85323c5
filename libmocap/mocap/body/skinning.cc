#include "mocap/body/skinning.h"

#include <glog/logging.h>

namespace mocap {
namespace {

// Float weights (and the 1e-3 slack BodyModel::Validate allows) do not sum to exactly 1, which
// would scale the vertex about the world origin; dividing by the sum keeps skinning exact.
inline double InverseWeightSum(const SkinWeights& w) {
  const double sum = static_cast<double>(w.weights[0]) + w.weights[1] + w.weights[2] + w.weights[3];
  return sum > 0 ? 1.0 / sum : 0.0;
}

// sum_i w_i T_i x_rest over the vertex's parts, with the weights normalised.
inline Eigen::Vector3d Blend(const SkinWeights& w, const PosedSkeleton& posed,
                             const Eigen::Vector3d& rest) {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    const double weight = w.weights[k];
    if (weight == 0) continue;
    const Eigen::Isometry3d& t = posed.world_from_rest(PartFromIndex(w.parts[k]));
    x.noalias() += weight * (t.linear() * rest + t.translation());
  }
  return x * InverseWeightSum(w);
}

}  // namespace

void SkinVertices(const BodyModel& body, const PosedSkeleton& posed, Eigen::Matrix3Xd* vertices) {
  const int n = body.num_vertices();
  CHECK_EQ(static_cast<int>(body.weights.size()), n);
  if (vertices->cols() != n) vertices->resize(3, n);
  // The 16 part transforms as contiguous 3x4 blocks: blending them first costs one 3x4 product
  // per vertex whatever the number of weights.
  Eigen::Matrix<double, 3, 4> transforms[kNumParts];
  for (int p = 0; p < kNumParts; ++p)
    transforms[p] = posed.world_from_rest(PartFromIndex(p)).matrix().topRows<3>();
  for (int v = 0; v < n; ++v) {
    const SkinWeights& w = body.weights[v];
    Eigen::Matrix<double, 3, 4> blended = transforms[w.parts[0]] * double(w.weights[0]);
    for (int k = 1; k < 4; ++k) {
      if (w.weights[k] != 0) blended.noalias() += transforms[w.parts[k]] * double(w.weights[k]);
    }
    vertices->col(v).noalias() =
        (blended.leftCols<3>() * body.rest_vertices.col(v) + blended.col(3)) * InverseWeightSum(w);
  }
}

Eigen::Vector3d SkinVertex(const BodyModel& body, const PosedSkeleton& posed, int vertex) {
  CHECK_GE(vertex, 0);
  CHECK_LT(vertex, body.num_vertices());
  return Blend(body.weights[vertex], posed, body.rest_vertices.col(vertex));
}

void SkinnedVertexJacobian(const BodyModel& body, const PosedSkeleton& posed, int vertex,
                           PointJacobian* jacobian) {
  CHECK_GE(vertex, 0);
  CHECK_LT(vertex, body.num_vertices());
  jacobian->setZero();
  const SkinWeights& w = body.weights[vertex];
  const Eigen::Vector3d rest = body.rest_vertices.col(vertex);
  const double normaliser = InverseWeightSum(w);
  for (int k = 0; k < 4; ++k) {
    const double weight = w.weights[k] * normaliser;
    if (weight == 0) continue;
    const Part part = PartFromIndex(w.parts[k]);
    posed.AddJacobian(part, posed.world_from_rest(part) * rest, weight, jacobian);
  }
}

void SkinnedVertexJacobian(const BodyModel& body, const PosedSkeleton& posed, int vertex,
                           const Eigen::Vector3d& /*world_position*/, PointJacobian* jacobian) {
  SkinnedVertexJacobian(body, posed, vertex, jacobian);
}

void ComputeVertexNormals(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                          Eigen::Matrix3Xd* normals) {
  const Eigen::Index n = vertices.cols();
  if (normals->cols() != n) normals->resize(3, n);
  normals->setZero();
  for (Eigen::Index f = 0; f < triangles.cols(); ++f) {
    const int a = triangles(0, f), b = triangles(1, f), c = triangles(2, f);
    DCHECK(a >= 0 && a < n && b >= 0 && b < n && c >= 0 && c < n);
    // The unnormalised cross product is twice the area times the unit normal: area weighting.
    const Eigen::Vector3d normal =
        (vertices.col(b) - vertices.col(a)).cross(vertices.col(c) - vertices.col(a));
    normals->col(a) += normal;
    normals->col(b) += normal;
    normals->col(c) += normal;
  }
  for (Eigen::Index v = 0; v < n; ++v) {
    const double length = normals->col(v).norm();
    if (length > 0) normals->col(v) /= length;
  }
}

}  // namespace mocap
