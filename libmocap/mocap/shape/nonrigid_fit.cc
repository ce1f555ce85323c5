#include "mocap/shape/nonrigid_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "mocap/body/skinning.h"
#include "mocap/geometry/point_index.h"

namespace mocap {

Status NonrigidFitOptions::Validate() const {
  if (iterations < 1) return Status::Error("iterations must be at least 1");
  if (neighbours < 1) return Status::Error("neighbours must be at least 1");
  if (!(max_distance_m > 0 && max_normal_angle_deg > 0 && max_normal_angle_deg <= 180)) {
    return Status::Error("max_distance_m must be positive and the angle in (0, 180]");
  }
  if (!(point_weight >= 0)) return Status::Error("point_weight must be >= 0");
  if (!(smoothness >= 0 && anchor > 0)) {
    return Status::Error("smoothness must be >= 0 and anchor positive");
  }
  if (smoothing_iterations < 0 || !(smoothing_step >= 0 && smoothing_step <= 1)) {
    return Status::Error("smoothing_iterations must be >= 0 and smoothing_step in [0, 1]");
  }
  return Status::Ok();
}

std::vector<std::vector<int>> VertexNeighbours(int num_vertices,
                                               const Eigen::Matrix3Xi& triangles) {
  std::vector<std::vector<int>> neighbours(num_vertices);
  for (int f = 0; f < triangles.cols(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = triangles(k, f), b = triangles((k + 1) % 3, f);
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
  }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return neighbours;
}

void SmoothUniformLaplacian(const std::vector<std::vector<int>>& neighbours, int iterations,
                            double step, Eigen::Matrix3Xd* values) {
  Eigen::Matrix3Xd next(3, values->cols());
  for (int it = 0; it < iterations; ++it) {
    for (int v = 0; v < values->cols(); ++v) {
      if (neighbours[v].empty()) {
        next.col(v) = values->col(v);
        continue;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int u : neighbours[v]) mean += values->col(u);
      mean /= static_cast<double>(neighbours[v].size());
      next.col(v) = values->col(v) + step * (mean - values->col(v));
    }
    values->swap(next);
  }
}

Status FitNonrigid(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                   const ScanCloud& cloud, const NonrigidFitOptions& options,
                   NonrigidFitResult* result) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("non-rigid fit options"));
  if (cloud.size() == 0) return Status::Error("the scan cloud is empty");
  const int n = static_cast<int>(vertices.cols());
  if (triangles.size() > 0 && (triangles.minCoeff() < 0 || triangles.maxCoeff() >= n)) {
    return Status::Error("a triangle index is out of range");
  }
  const std::vector<std::vector<int>> neighbours = VertexNeighbours(n, triangles);
  PointIndex index;
  index.Build(cloud.points);

  // The constant part of the system: smoothness * L (graph Laplacian) + anchor * I.
  std::vector<Eigen::Triplet<double>> base;
  for (int v = 0; v < n; ++v) {
    base.emplace_back(v, v, options.anchor + options.smoothness * neighbours[v].size());
    for (int u : neighbours[v]) base.emplace_back(v, u, -options.smoothness);
  }

  const double min_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  Eigen::Matrix3Xd displacement = Eigen::Matrix3Xd::Zero(3, n);
  Eigen::Matrix3Xd current = vertices, normals;
  std::vector<int> nearest;
  std::vector<float> d2;
  result->match.assign(n, -1);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    ComputeVertexNormals(current, triangles, &normals);
    // Data term per matched vertex: (n . (x0 + d - t))^2 = d^T n n^T d - 2 d^T n n^T (t - x0).
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(3 * base.size() + 9 * n);
    for (const auto& t : base) {
      for (int k = 0; k < 3; ++k)
        triplets.emplace_back(3 * t.row() + k, 3 * t.col() + k, t.value());
    }
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(3 * n);
    double distance_sum = 0;
    int matched = 0;
    for (int v = 0; v < n; ++v) {
      result->match[v] = -1;
      const Eigen::Vector3d normal = normals.col(v);
      if (normal.squaredNorm() < 0.5) continue;
      index.Nearest(current.col(v), options.neighbours, &nearest, &d2);
      if (nearest.empty() || d2[0] > options.max_distance_m * options.max_distance_m) continue;
      if (cloud.normals.col(nearest[0]).dot(normal) < min_cos) continue;
      Eigen::Vector3d target = Eigen::Vector3d::Zero();
      int count = 0;
      for (size_t k = 0; k < nearest.size(); ++k) {
        if (d2[k] > options.max_distance_m * options.max_distance_m) break;
        if (cloud.normals.col(nearest[k]).dot(normal) < min_cos) continue;
        target += cloud.points.col(nearest[k]);
        ++count;
      }
      target /= count;
      result->match[v] = nearest[0];
      const double signed_distance = normal.dot(target - current.col(v));
      if (iteration == 0) distance_sum += std::abs(signed_distance);
      ++matched;
      const Eigen::Matrix3d nn =
          normal * normal.transpose() + options.point_weight * Eigen::Matrix3d::Identity();
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) triplets.emplace_back(3 * v + a, 3 * v + b, nn(a, b));
      }
      rhs.segment<3>(3 * v) += nn * (target - vertices.col(v));
    }
    if (iteration == 0) result->mean_distance_before_m = matched > 0 ? distance_sum / matched : 0;
    Eigen::SparseMatrix<double> system(3 * n, 3 * n);
    system.setFromTriplets(triplets.begin(), triplets.end());
    solver.compute(system);  // the pattern changes with the matched vertices
    if (solver.info() != Eigen::Success) return Status::Error("the deformation system is singular");
    const Eigen::VectorXd solution = solver.solve(rhs);
    displacement = Eigen::Map<const Eigen::Matrix3Xd>(solution.data(), 3, n);
    current = vertices + displacement;
  }
  SmoothUniformLaplacian(neighbours, options.smoothing_iterations, options.smoothing_step,
                         &displacement);
  result->vertices = vertices + displacement;

  // Distances after, for the summary.
  ComputeVertexNormals(result->vertices, triangles, &normals);
  double sum = 0;
  int count = 0;
  for (int v = 0; v < n; ++v) {
    if (result->match[v] < 0) continue;
    index.Nearest(result->vertices.col(v), options.neighbours, &nearest, &d2);
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    for (int k : nearest) target += cloud.points.col(k);
    target /= static_cast<double>(nearest.size());
    sum += std::abs(normals.col(v).dot(target - result->vertices.col(v)));
    ++count;
  }
  result->mean_distance_after_m = count > 0 ? sum / count : 0.0;
  return Status::Ok();
}

}  // namespace mocap
