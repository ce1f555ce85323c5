#include "mocap/body/mesh_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>

namespace mocap {
namespace {

class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void Union(int a, int b) { parent_[Find(a)] = Find(b); }

 private:
  std::vector<int> parent_;
};

struct HalfEdge {
  int low;
  int high;
  bool forward;  // the triangle traverses low -> high
};

}  // namespace

std::string MeshTopologyReport::ToString() const {
  std::ostringstream out;
  out << "V=" << num_vertices << " F=" << num_triangles << " boundary=" << boundary_edges
      << " non_manifold_edges=" << non_manifold_edges
      << " non_manifold_vertices=" << non_manifold_vertices
      << " inconsistent=" << inconsistent_edges << " degenerate=" << degenerate_triangles
      << " unused=" << unused_vertices << " components=" << components
      << " euler=" << euler_characteristic << " volume=" << volume << " area=" << area;
  return out.str();
}

MeshTopologyReport AnalyseMeshTopology(const Eigen::Matrix3Xd& vertices,
                                       const Eigen::Matrix3Xi& triangles) {
  MeshTopologyReport report;
  const int num_vertices = static_cast<int>(vertices.cols());
  report.num_vertices = num_vertices;
  report.num_triangles = static_cast<int>(triangles.cols());

  std::vector<int> valid;  // triangles with three distinct in-range indices
  valid.reserve(triangles.cols());
  for (int t = 0; t < triangles.cols(); ++t) {
    const Eigen::Vector3i tri = triangles.col(t);
    const bool in_range = (tri.array() >= 0).all() && (tri.array() < num_vertices).all();
    if (!in_range || tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
      ++report.degenerate_triangles;
    } else {
      valid.push_back(t);
    }
  }

  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * valid.size());
  std::vector<char> used(num_vertices, 0);
  UnionFind components(num_vertices);
  for (const int t : valid) {
    const Eigen::Vector3i tri = triangles.col(t);
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k];
      const int b = tri[(k + 1) % 3];
      half_edges.push_back({std::min(a, b), std::max(a, b), a < b});
      used[a] = 1;
    }
    components.Union(tri[0], tri[1]);
    components.Union(tri[1], tri[2]);
    const Eigen::Vector3d p0 = vertices.col(tri[0]);
    const Eigen::Vector3d p1 = vertices.col(tri[1]);
    const Eigen::Vector3d p2 = vertices.col(tri[2]);
    report.volume += p0.dot(p1.cross(p2)) / 6.0;
    report.area += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }

  std::sort(half_edges.begin(), half_edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.low != y.low ? x.low < y.low : x.high < y.high;
  });
  int num_edges = 0;
  for (size_t i = 0; i < half_edges.size();) {
    size_t j = i;
    int forward = 0;
    while (j < half_edges.size() && half_edges[j].low == half_edges[i].low &&
           half_edges[j].high == half_edges[i].high) {
      forward += half_edges[j].forward ? 1 : 0;
      ++j;
    }
    const int count = static_cast<int>(j - i);
    ++num_edges;
    if (count == 1) {
      ++report.boundary_edges;
    } else if (count >= 3) {
      ++report.non_manifold_edges;
    } else if (forward != 1) {
      ++report.inconsistent_edges;
    }
    i = j;
  }

  // A vertex is manifold when the opposite edges of its triangles (its link) form one connected
  // fan; two cones touching at their tips give two.
  std::vector<int> link_start(num_vertices + 1, 0);
  for (const int t : valid) {
    for (int k = 0; k < 3; ++k) ++link_start[triangles(k, t) + 1];
  }
  std::partial_sum(link_start.begin(), link_start.end(), link_start.begin());
  std::vector<std::pair<int, int>> link(link_start.back());
  std::vector<int> fill(link_start.begin(), link_start.end() - 1);
  for (const int t : valid) {
    const Eigen::Vector3i tri = triangles.col(t);
    for (int k = 0; k < 3; ++k) {
      link[fill[tri[k]]++] = {tri[(k + 1) % 3], tri[(k + 2) % 3]};
    }
  }
  std::vector<int> local;
  for (int v = 0; v < num_vertices; ++v) {
    const int begin = link_start[v];
    const int end = link_start[v + 1];
    if (begin == end) {
      ++report.unused_vertices;
      continue;
    }
    local.clear();
    for (int i = begin; i < end; ++i) {
      local.push_back(link[i].first);
      local.push_back(link[i].second);
    }
    std::sort(local.begin(), local.end());
    local.erase(std::unique(local.begin(), local.end()), local.end());
    UnionFind fans(static_cast<int>(local.size()));
    const auto index = [&local](int vertex) {
      return static_cast<int>(std::lower_bound(local.begin(), local.end(), vertex) - local.begin());
    };
    for (int i = begin; i < end; ++i) fans.Union(index(link[i].first), index(link[i].second));
    int num_fans = 0;
    for (int i = 0; i < static_cast<int>(local.size()); ++i) num_fans += fans.Find(i) == i;
    if (num_fans > 1) ++report.non_manifold_vertices;
  }

  int num_used = 0;
  for (int v = 0; v < num_vertices; ++v) {
    if (!used[v]) continue;
    ++num_used;
    report.components += components.Find(v) == v;
  }
  report.euler_characteristic = num_used - num_edges + static_cast<int>(valid.size());
  return report;
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double WindingNumber(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                     const Eigen::Vector3d& p) {
  double total = 0.0;
  for (int t = 0; t < triangles.cols(); ++t) {
    const Eigen::Vector3d a = vertices.col(triangles(0, t)) - p;
    const Eigen::Vector3d b = vertices.col(triangles(1, t)) - p;
    const Eigen::Vector3d c = vertices.col(triangles(2, t)) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    total += 2.0 * std::atan2(a.dot(b.cross(c)),
                              la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la);
  }
  return total / (4.0 * M_PI);
}

}  // namespace mocap
