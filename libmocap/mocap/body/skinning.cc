#include "mocap/body/skinning.h"

#include <glog/logging.h>

#include "mocap/core/parallel.h"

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

void SkinVertices(const BodyModel& body, const PosedSkeleton& posed, Eigen::Matrix3Xd* vertices,
                  int threads) {
  const int n = body.num_vertices();
  CHECK_EQ(static_cast<int>(body.weights.size()), n);
  if (vertices->cols() != n) vertices->resize(3, n);
  // The 16 part transforms as contiguous 3x4 blocks: blending them first costs one 3x4 product
  // per vertex whatever the number of weights.
  Eigen::Matrix<double, 3, 4> transforms[kNumParts];
  for (int p = 0; p < kNumParts; ++p)
    transforms[p] = posed.world_from_rest(PartFromIndex(p)).matrix().topRows<3>();
  const auto skin = [&](int begin, int end) {
    for (int v = begin; v < end; ++v) {
      const SkinWeights& w = body.weights[v];
      Eigen::Matrix<double, 3, 4> blended = transforms[w.parts[0]] * double(w.weights[0]);
      for (int k = 1; k < 4; ++k) {
        if (w.weights[k] != 0) blended.noalias() += transforms[w.parts[k]] * double(w.weights[k]);
      }
      vertices->col(v).noalias() =
          (blended.leftCols<3>() * body.rest_vertices.col(v) + blended.col(3)) *
          InverseWeightSum(w);
    }
  };
  ParallelForRanges(n, threads, skin);  // one thread: skin(0, n)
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

void VertexTriangles::Build(const Eigen::Matrix3Xi& mesh_triangles, int num_vertices) {
  CHECK(mesh_triangles.size() == 0 ||
        (mesh_triangles.minCoeff() >= 0 && mesh_triangles.maxCoeff() < num_vertices))
      << "triangle vertex index out of range";
  mesh = mesh_triangles;
  begin.assign(num_vertices + 1, 0);
  const int num_triangles = static_cast<int>(mesh_triangles.cols());
  for (int f = 0; f < num_triangles; ++f)
    for (int k = 0; k < 3; ++k) ++begin[mesh_triangles(k, f) + 1];
  for (int v = 0; v < num_vertices; ++v) begin[v + 1] += begin[v];
  triangles.resize(3 * static_cast<size_t>(num_triangles));
  std::vector<int> next(begin.begin(), begin.end() - 1);
  for (int f = 0; f < num_triangles; ++f)
    for (int k = 0; k < 3; ++k) triangles[next[mesh_triangles(k, f)]++] = f;
}

void ComputeVertexNormals(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                          const VertexTriangles& vertex_triangles, int threads,
                          Eigen::Matrix3Xd* triangle_normals, Eigen::Matrix3Xd* normals) {
  const int n = static_cast<int>(vertices.cols());
  const int num_triangles = static_cast<int>(triangles.cols());
  // The sizes always (cheap); the whole mesh in debug builds (the callers check it when the
  // mesh may have changed; comparing ~36 k indices at every call costs ~10 us).
  CHECK(static_cast<int>(vertex_triangles.begin.size()) == n + 1 &&
        vertex_triangles.triangles.size() == 3 * static_cast<size_t>(num_triangles))
      << "VertexTriangles built for another mesh";
  DCHECK(vertex_triangles.Matches(triangles, n)) << "VertexTriangles built for another mesh";
  if (normals->cols() != n) normals->resize(3, n);
  if (triangle_normals->cols() != num_triangles) triangle_normals->resize(3, num_triangles);
  ParallelForRanges(num_triangles, threads, [&](int begin, int end) {
    for (int f = begin; f < end; ++f) {
      const int a = triangles(0, f), b = triangles(1, f), c = triangles(2, f);
      triangle_normals->col(f) =
          (vertices.col(b) - vertices.col(a)).cross(vertices.col(c) - vertices.col(a));
    }
  });
  ParallelForRanges(n, threads, [&](int begin, int end) {
    for (int v = begin; v < end; ++v) {
      // From zero, in triangle order: the serial version's additions exactly.
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int i = vertex_triangles.begin[v]; i < vertex_triangles.begin[v + 1]; ++i)
        sum += triangle_normals->col(vertex_triangles.triangles[i]);
      const double length = sum.norm();
      normals->col(v) = length > 0 ? Eigen::Vector3d(sum / length) : sum;
    }
  });
}

}  // namespace mocap
