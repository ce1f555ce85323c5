#include "mocap/body/mesh_tools.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

#include <tbb/parallel_for.h>
#include <Eigen/Cholesky>
#include <Eigen/StdVector>

namespace mocap {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// ---------------------------------------------------------------------------------------------
// Marching tetrahedra over a sparse grid: only blocks near the surface are sampled finely.

constexpr int kBlock = 4;  // cells per block edge

// The six tetrahedra of the Kuhn (Freudenthal) split of a cube share its main diagonal; the split
// is the same in every cube, so the faces of neighbouring cubes match and the surface is closed.
// Corner c has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

Eigen::Vector3i CornerOffset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

int Det(const Eigen::Vector3i& a, const Eigen::Vector3i& b, const Eigen::Vector3i& c) {
  return a.dot(b.cross(c));
}

class TetMesher {
 public:
  TetMesher(const std::function<double(const Vector3d&)>& sdf, const Eigen::AlignedBox3d& box,
            double spacing)
      : sdf_(sdf), h_(spacing) {
    // Pad by two cells and shift by an irrational fraction so no node lies on y = 0 exactly.
    const Vector3d pad = Vector3d::Constant(2.0 * h_);
    origin_ = box.min() - pad - Vector3d(0.3183, 0.2718, 0.1414) * h_;
    const Vector3d extent = box.max() + pad - origin_;
    for (int a = 0; a < 3; ++a) {
      blocks_[a] = static_cast<int>(std::ceil(extent[a] / (h_ * kBlock)));
      nodes_[a] = blocks_[a] * kBlock + 1;
    }
  }

  void Run(RawMesh* mesh) {
    SampleCoarse();
    SampleFine();
    Extract(mesh);
  }

  int64_t num_samples() const { return num_samples_; }

 private:
  int64_t NodeIndex(int i, int j, int k) const {
    return (static_cast<int64_t>(k) * nodes_[1] + j) * nodes_[0] + i;
  }
  int BlockIndex(int i, int j, int k) const { return (k * blocks_[1] + j) * blocks_[0] + i; }
  Vector3d NodePosition(int i, int j, int k) const { return origin_ + h_ * Vector3d(i, j, k); }
  bool OnGridBoundary(int i, int j, int k) const {
    return i == 0 || j == 0 || k == 0 || i == nodes_[0] - 1 || j == nodes_[1] - 1 ||
           k == nodes_[2] - 1;
  }
  // Never exactly zero (a vertex would fall on a node); never inside on the grid boundary, which
  // keeps the surface closed whatever the primitives do.
  float Sample(int i, int j, int k) const {
    double d = sdf_(NodePosition(i, j, k));
    if (OnGridBoundary(i, j, k)) d = std::max(d, h_);
    if (std::abs(d) < 1e-9) d = 1e-9;
    return static_cast<float>(d);
  }

  void SampleCoarse() {
    const int cx = blocks_[0] + 1, cy = blocks_[1] + 1, cz = blocks_[2] + 1;
    coarse_.assign(static_cast<size_t>(cx) * cy * cz, 0.0f);
    tbb::parallel_for(0, cz, [&](int k) {
      for (int j = 0; j < cy; ++j) {
        for (int i = 0; i < cx; ++i) {
          coarse_[(static_cast<size_t>(k) * cy + j) * cx + i] =
              Sample(i * kBlock, j * kBlock, k * kBlock);
        }
      }
    });
    num_samples_ += static_cast<int64_t>(coarse_.size());
  }

  void SampleFine() {
    const int cx = blocks_[0] + 1, cy = blocks_[1] + 1;
    // A block may hold surface when a corner is within reach of it: the full block diagonal
    // with a generous Lipschitz allowance for the approximate primitives.
    const double reach = 1.5 * std::sqrt(3.0) * kBlock * h_;
    const int num_blocks = blocks_[0] * blocks_[1] * blocks_[2];
    block_state_.assign(num_blocks, 0);  // 0 idle, 1 queued / active
    std::vector<int> pending;
    for (int k = 0; k < blocks_[2]; ++k) {
      for (int j = 0; j < blocks_[1]; ++j) {
        for (int i = 0; i < blocks_[0]; ++i) {
          bool positive = false, negative = false, near = false;
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3i o = CornerOffset(c);
            const float v =
                coarse_[(static_cast<size_t>(k + o.z()) * cy + j + o.y()) * cx + i + o.x()];
            positive |= v > 0;
            negative |= v < 0;
            near |= std::abs(v) < reach;
          }
          if (near || (positive && negative)) {
            block_state_[BlockIndex(i, j, k)] = 1;
            pending.push_back(BlockIndex(i, j, k));
          }
        }
      }
    }
    values_.assign(static_cast<size_t>(nodes_[0]) * nodes_[1] * nodes_[2],
                   std::numeric_limits<float>::quiet_NaN());
    std::vector<int64_t> to_sample;
    while (!pending.empty()) {
      to_sample.clear();
      for (const int b : pending) {
        active_blocks_.push_back(b);
        const Eigen::Vector3i base = BlockCoords(b) * kBlock;
        for (int k = 0; k <= kBlock; ++k) {
          for (int j = 0; j <= kBlock; ++j) {
            for (int i = 0; i <= kBlock; ++i) {
              const int64_t n = NodeIndex(base.x() + i, base.y() + j, base.z() + k);
              if (std::isnan(values_[n])) {
                values_[n] = 0.0f;  // claimed; sampled below
                to_sample.push_back(n);
              }
            }
          }
        }
      }
      tbb::parallel_for(size_t{0}, to_sample.size(), [&](size_t s) {
        const int64_t n = to_sample[s];
        const int i = static_cast<int>(n % nodes_[0]);
        const int j = static_cast<int>((n / nodes_[0]) % nodes_[1]);
        const int k = static_cast<int>(n / (static_cast<int64_t>(nodes_[0]) * nodes_[1]));
        values_[n] = Sample(i, j, k);
      });
      num_samples_ += static_cast<int64_t>(to_sample.size());
      // Should the surface leave a block through a face, sample the neighbour too: then no
      // crossing cell is ever skipped, whatever the distance bound.
      std::vector<int> next;
      for (const int b : pending) {
        const Eigen::Vector3i bc = BlockCoords(b);
        for (int axis = 0; axis < 3; ++axis) {
          for (int side = 0; side < 2; ++side) {
            Eigen::Vector3i nb = bc;
            nb[axis] += side == 0 ? -1 : 1;
            if (nb[axis] < 0 || nb[axis] >= blocks_[axis]) continue;
            const int nbi = BlockIndex(nb.x(), nb.y(), nb.z());
            if (block_state_[nbi] != 0) continue;
            if (FaceHasSignChange(bc, axis, side)) {
              block_state_[nbi] = 1;
              next.push_back(nbi);
            }
          }
        }
      }
      pending.swap(next);
    }
  }

  Eigen::Vector3i BlockCoords(int b) const {
    return {b % blocks_[0], (b / blocks_[0]) % blocks_[1], b / (blocks_[0] * blocks_[1])};
  }

  bool FaceHasSignChange(const Eigen::Vector3i& block, int axis, int side) const {
    const Eigen::Vector3i base = block * kBlock;
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    bool positive = false, negative = false;
    for (int a = 0; a <= kBlock; ++a) {
      for (int b = 0; b <= kBlock; ++b) {
        Eigen::Vector3i n = base;
        n[axis] += side == 0 ? 0 : kBlock;
        n[u] += a;
        n[v] += b;
        const float value = values_[NodeIndex(n.x(), n.y(), n.z())];
        positive |= value > 0;
        negative |= value < 0;
      }
    }
    return positive && negative;
  }

  void Extract(RawMesh* mesh) {
    mesh->vertices.clear();
    mesh->triangles.clear();
    std::unordered_map<int64_t, int> edge_vertex;
    edge_vertex.reserve(active_blocks_.size() * 64);
    std::sort(active_blocks_.begin(), active_blocks_.end());
    const int64_t stride[3] = {1, nodes_[0], static_cast<int64_t>(nodes_[0]) * nodes_[1]};

    // The vertex on the edge between two corners of a cell, shared by every tetrahedron using it.
    auto vertex_on = [&](const Eigen::Vector3i& cell, int ca, int cb, const float* value) -> int {
      Eigen::Vector3i oa = CornerOffset(ca), ob = CornerOffset(cb);
      if ((ob - oa).minCoeff() < 0) {
        std::swap(oa, ob);
        std::swap(ca, cb);
      }
      const Eigen::Vector3i na = cell + oa;
      const Eigen::Vector3i diff = ob - oa;  // a non-negative 0/1 step in Kuhn tetrahedra
      const int64_t low = NodeIndex(na.x(), na.y(), na.z());
      const int64_t key = low * 8 + (diff.x() | (diff.y() << 1) | (diff.z() << 2));
      const auto found = edge_vertex.find(key);
      if (found != edge_vertex.end()) return found->second;
      const double va = value[ca], vb = value[cb];
      const double t = va / (va - vb);
      const Vector3d pa = NodePosition(na.x(), na.y(), na.z());
      const Vector3d pb = pa + h_ * diff.cast<double>();
      const int index = static_cast<int>(mesh->vertices.size());
      mesh->vertices.push_back(pa + t * (pb - pa));
      edge_vertex.emplace(key, index);
      return index;
    };

    float value[8];
    for (const int b : active_blocks_) {
      const Eigen::Vector3i base = BlockCoords(b) * kBlock;
      for (int k = 0; k < kBlock; ++k) {
        for (int j = 0; j < kBlock; ++j) {
          for (int i = 0; i < kBlock; ++i) {
            const Eigen::Vector3i cell = base + Eigen::Vector3i(i, j, k);
            const int64_t n0 = NodeIndex(cell.x(), cell.y(), cell.z());
            bool positive = false, negative = false;
            for (int c = 0; c < 8; ++c) {
              const Eigen::Vector3i o = CornerOffset(c);
              value[c] = values_[n0 + o.x() * stride[0] + o.y() * stride[1] + o.z() * stride[2]];
              positive |= value[c] > 0;
              negative |= value[c] < 0;
            }
            if (!(positive && negative)) continue;
            for (const auto& tet : kTets) {
              int inside[4], outside[4], ni = 0, no = 0;
              for (int c = 0; c < 4; ++c) {
                if (value[tet[c]] < 0) {
                  inside[ni++] = tet[c];
                } else {
                  outside[no++] = tet[c];
                }
              }
              if (ni == 0 || no == 0) continue;
              if (ni == 1 || no == 1) {
                // The lone corner a and the three others; the triangle cuts the edges from a.
                const int a = ni == 1 ? inside[0] : outside[0];
                const int* others = ni == 1 ? outside : inside;
                int b1 = others[0], b2 = others[1], b3 = others[2];
                const Eigen::Vector3i oa = CornerOffset(a);
                const int det =
                    Det(CornerOffset(b1) - oa, CornerOffset(b2) - oa, CornerOffset(b3) - oa);
                // For a positive tetrahedron (a, b1, b2, b3) the triangle (b1, b2, b3) faces
                // away from a: right when a is inside, reversed when a is outside.
                if ((det > 0) != (ni == 1)) std::swap(b2, b3);
                mesh->triangles.emplace_back(vertex_on(cell, a, b1, value),
                                             vertex_on(cell, a, b2, value),
                                             vertex_on(cell, a, b3, value));
              } else {
                // Two inside (a, b), two outside (c, d): the quad ac, ad, bd, bc.
                const int a = inside[0], b = inside[1];
                int c = outside[0], d = outside[1];
                const Eigen::Vector3i oa = CornerOffset(a);
                const int det =
                    Det(CornerOffset(b) - oa, CornerOffset(c) - oa, CornerOffset(d) - oa);
                if (det < 0) std::swap(c, d);
                const int ac = vertex_on(cell, a, c, value);
                const int ad = vertex_on(cell, a, d, value);
                const int bd = vertex_on(cell, b, d, value);
                const int bc = vertex_on(cell, b, c, value);
                mesh->triangles.emplace_back(ac, ad, bd);
                mesh->triangles.emplace_back(ac, bd, bc);
              }
            }
          }
        }
      }
    }
  }

  const std::function<double(const Vector3d&)>& sdf_;
  double h_;
  Vector3d origin_;
  int blocks_[3];
  int nodes_[3];
  std::vector<float> coarse_;
  std::vector<float> values_;
  std::vector<uint8_t> block_state_;
  std::vector<int> active_blocks_;
  int64_t num_samples_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Quadric-error edge collapse (Garland and Heckbert) that keeps a closed manifold closed and
// manifold: every collapse must pass the link condition and may neither flip nor squash a
// triangle. (OpenMesh's Decimater does the same, but spends ~50 us per collapse in its topology
// checks, which would be most of the generation time here.)

class Decimator {
 public:
  Decimator(const RawMesh& mesh, double length_weight)
      : position_(mesh.vertices), faces_(mesh.triangles), length_weight_(length_weight) {
    const int num_vertices = static_cast<int>(position_.size());
    face_alive_.assign(faces_.size(), 1);
    vertex_alive_.assign(num_vertices, 1);
    stamp_.assign(num_vertices, 0);
    vertex_faces_.resize(num_vertices);
    quadric_.assign(num_vertices, Eigen::Matrix4d::Zero());
    double total_area = 0.0;
    for (int f = 0; f < static_cast<int>(faces_.size()); ++f) {
      for (int k = 0; k < 3; ++k) vertex_faces_[faces_[f][k]].push_back(f);
      const Vector3d& p0 = position_[faces_[f][0]];
      const Vector3d normal = (position_[faces_[f][1]] - p0).cross(position_[faces_[f][2]] - p0);
      const double area = 0.5 * normal.norm();
      total_area += area;
      if (area <= 0.0) continue;
      // Area-weighted plane quadric: the squared distance to the face's plane.
      Eigen::Vector4d plane;
      plane.head<3>() = normal.normalized();
      plane[3] = -plane.head<3>().dot(p0);
      const Eigen::Matrix4d k = area * plane * plane.transpose();
      for (int j = 0; j < 3; ++j) quadric_[faces_[f][j]] += k;
    }
    mean_area_ = std::max(total_area / std::max<size_t>(faces_.size(), 1), 1e-12);
    num_alive_ = num_vertices;
  }

  void Run(int target_vertices) {
    // Collapses refused now may become legal after their neighbourhood changed: retry a few
    // times from a fresh queue.
    for (int pass = 0; pass < 4 && num_alive_ > target_vertices; ++pass) {
      queue_ = {};
      for (int v = 0; v < static_cast<int>(position_.size()); ++v) {
        if (vertex_alive_[v]) PushEdgesOf(v, /*only_higher=*/true);
      }
      const int before = num_alive_;
      while (num_alive_ > target_vertices && !queue_.empty()) {
        const Candidate c = queue_.top();
        queue_.pop();
        if (!vertex_alive_[c.keep] || !vertex_alive_[c.remove] || stamp_[c.keep] != c.stamp_keep ||
            stamp_[c.remove] != c.stamp_remove) {
          continue;  // stale: an end point has moved since
        }
        Vector3d target;
        double cost;
        Evaluate(c.keep, c.remove, &target, &cost);
        if (!CollapseIsLegal(c.keep, c.remove, target)) continue;
        Collapse(c.keep, c.remove, target);
        PushEdgesOf(c.keep, /*only_higher=*/false);
      }
      if (num_alive_ == before) break;
    }
  }

  int num_vertices() const { return num_alive_; }

  void Extract(Eigen::Matrix3Xd* vertices, Eigen::Matrix3Xi* triangles) const {
    std::vector<int> index(position_.size(), -1);
    int n = 0;
    for (size_t v = 0; v < position_.size(); ++v) {
      if (vertex_alive_[v]) index[v] = n++;
    }
    vertices->resize(3, n);
    for (size_t v = 0; v < position_.size(); ++v) {
      if (index[v] >= 0) vertices->col(index[v]) = position_[v];
    }
    int m = 0;
    for (size_t f = 0; f < faces_.size(); ++f) m += face_alive_[f];
    triangles->resize(3, m);
    m = 0;
    for (size_t f = 0; f < faces_.size(); ++f) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k) (*triangles)(k, m) = index[faces_[f][k]];
      ++m;
    }
  }

 private:
  // Small, so that the heap stays in cache; the target is recomputed when a candidate is taken.
  struct Candidate {
    float cost;
    int keep, remove;
    uint32_t stamp_keep, stamp_remove;
    bool operator<(const Candidate& other) const { return cost > other.cost; }  // min-heap
  };

  double Error(const Eigen::Matrix4d& q, const Vector3d& x) const {
    const Eigen::Vector4d h(x.x(), x.y(), x.z(), 1.0);
    return std::max(h.dot(q * h), 0.0);
  }

  // The best position for the merged vertex and its cost: the quadric's minimum when it is well
  // defined and near the edge, else the better of the end points and the midpoint.
  void Evaluate(int a, int b, Vector3d* target, double* cost) const {
    const Eigen::Matrix4d q = quadric_[a] + quadric_[b];
    const Vector3d& pa = position_[a];
    const Vector3d& pb = position_[b];
    const double length = (pb - pa).norm();
    // The quadric's minimum, pulled a little towards the midpoint: along directions in which
    // the surface is flat the quadric has no minimum and the midpoint keeps triangles even.
    const Vector3d mid = 0.5 * (pa + pb);
    const double lambda = 1e-2 * q.topLeftCorner<3, 3>().trace() + 1e-300;
    const Matrix3d m = q.topLeftCorner<3, 3>() + lambda * Matrix3d::Identity();
    const Vector3d x = m.ldlt().solve(lambda * mid - q.topRightCorner<3, 1>());
    if (x.allFinite() && (x - mid).norm() <= length) {
      *target = x;
    } else {
      *target = mid;
      for (const Vector3d& e : {pa, pb}) {
        if (Error(q, e) < Error(q, *target)) *target = e;
      }
    }
    // Squared distance (per unit of area) plus a little of the squared length: the length term
    // evens out the triangles where the surface is nearly flat.
    *cost = Error(q, *target) / mean_area_ + length_weight_ * length * length;
  }

  void Neighbours(int v, std::vector<int>* out) const {
    out->clear();
    for (const int f : vertex_faces_[v]) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k) {
        if (faces_[f][k] != v) out->push_back(faces_[f][k]);
      }
    }
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }

  // Queues the edges of v (with only_higher, those to higher-numbered vertices: each edge once).
  void PushEdgesOf(int v, bool only_higher) {
    Neighbours(v, &scratch_a_);
    for (const int w : scratch_a_) {
      if (only_higher && w < v) continue;
      Candidate c;
      // Keep either end; the target position decides the geometry anyway.
      c.keep = std::min(v, w);
      c.remove = std::max(v, w);
      Vector3d target;
      double cost;
      Evaluate(c.keep, c.remove, &target, &cost);
      c.cost = static_cast<float>(cost);
      c.stamp_keep = stamp_[c.keep];
      c.stamp_remove = stamp_[c.remove];
      queue_.push(c);
    }
  }

  static double Quality(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
    // 1 for an equilateral triangle, 0 for a degenerate one.
    const double sum = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
    if (sum <= 0.0) return 0.0;
    return 2.0 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / sum;
  }

  bool CollapseIsLegal(int keep, int remove, const Vector3d& target) {
    // Link condition: the ends may share only the two vertices opposite the edge.
    Neighbours(keep, &scratch_a_);
    Neighbours(remove, &scratch_b_);
    int shared = 0;
    for (const int w : scratch_a_) {
      if (std::binary_search(scratch_b_.begin(), scratch_b_.end(), w)) ++shared;
    }
    int edge_faces = 0;
    for (const int f : vertex_faces_[remove]) {
      if (!face_alive_[f]) continue;
      const Eigen::Vector3i& t = faces_[f];
      if (t[0] == keep || t[1] == keep || t[2] == keep) ++edge_faces;
    }
    if (edge_faces != 2 || shared != 2) return false;
    if (scratch_a_.size() + scratch_b_.size() <= 6) return false;  // would leave a tetrahedron
    // The triangles that stay must keep their orientation, and the worst of them may not end up
    // worse than the worst triangle around the edge was (unless it is still fair).
    double worst_before = 1.0, worst_after = 1.0;
    for (const int v : {keep, remove}) {
      for (const int f : vertex_faces_[v]) {
        if (!face_alive_[f]) continue;
        const Eigen::Vector3i& t = faces_[f];
        Vector3d p[3], q[3];
        for (int k = 0; k < 3; ++k) {
          p[k] = position_[t[k]];
          q[k] = t[k] == v ? target : p[k];
        }
        worst_before = std::min(worst_before, Quality(p[0], p[1], p[2]));
        const bool has_keep = t[0] == keep || t[1] == keep || t[2] == keep;
        const bool has_remove = t[0] == remove || t[1] == remove || t[2] == remove;
        if (has_keep && has_remove) continue;  // removed by the collapse
        const Vector3d before = (p[1] - p[0]).cross(p[2] - p[0]);
        const Vector3d after = (q[1] - q[0]).cross(q[2] - q[0]);
        const double an = after.norm(), bn = before.norm();
        if (an <= 1e-18) return false;
        if (bn > 1e-18 && before.dot(after) < kMinNormalCos * an * bn) return false;
        worst_after = std::min(worst_after, Quality(q[0], q[1], q[2]));
      }
    }
    if (worst_after < kMinQuality && worst_after < worst_before) return false;
    return true;
  }

  void Collapse(int keep, int remove, const Vector3d& target) {
    position_[keep] = target;
    quadric_[keep] += quadric_[remove];
    for (const int f : vertex_faces_[remove]) {
      if (!face_alive_[f]) continue;
      Eigen::Vector3i& t = faces_[f];
      if (t[0] == keep || t[1] == keep || t[2] == keep) {
        face_alive_[f] = 0;
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        if (t[k] == remove) t[k] = keep;
      }
      vertex_faces_[keep].push_back(f);
    }
    auto& list = vertex_faces_[keep];
    list.erase(std::remove_if(list.begin(), list.end(), [this](int f) { return !face_alive_[f]; }),
               list.end());
    vertex_faces_[remove].clear();
    vertex_alive_[remove] = 0;
    ++stamp_[remove];
    ++stamp_[keep];
    --num_alive_;
  }

  static constexpr double kMinNormalCos = 0.5;  // a collapse may turn a triangle by <= 60 deg
  static constexpr double kMinQuality = 0.2;    // about a 12 degree smallest angle

  std::vector<Vector3d> position_;
  std::vector<Eigen::Vector3i> faces_;
  double length_weight_;
  std::vector<uint8_t> face_alive_;
  std::vector<uint8_t> vertex_alive_;
  std::vector<uint32_t> stamp_;
  std::vector<std::vector<int>> vertex_faces_;
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> quadric_;
  double mean_area_ = 1.0;
  int num_alive_ = 0;
  std::priority_queue<Candidate> queue_;
  std::vector<int> scratch_a_, scratch_b_;
};

}  // namespace

int64_t MarchingTetrahedra(const std::function<double(const Eigen::Vector3d&)>& signed_distance,
                           const Eigen::AlignedBox3d& bounds, double spacing, RawMesh* mesh) {
  TetMesher mesher(signed_distance, bounds, spacing);
  mesher.Run(mesh);
  return mesher.num_samples();
}

void DecimateMesh(const RawMesh& mesh, int target_vertices, double length_weight,
                  Eigen::Matrix3Xd* vertices, Eigen::Matrix3Xi* triangles) {
  Decimator decimator(mesh, length_weight);
  decimator.Run(target_vertices);
  decimator.Extract(vertices, triangles);
}

}  // namespace mocap
