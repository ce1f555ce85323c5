#include "mocap/geometry/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glog/logging.h>

namespace mocap {
namespace {

constexpr int64_t kMaxCells = int64_t{1} << 22;

// Squared distance as FLANN's L2_Simple<float> sums it: ((0 + dx^2) + dy^2) + dz^2 in float.
inline float DistanceSq(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

void PointGrid::Clear() {
  num_points_ = 0;
  dims_[0] = dims_[1] = dims_[2] = 0;
  cell_begin_.clear();
  sorted_index_.clear();
  sorted_xyz_.clear();
}

void PointGrid::Build(const float* xyz, int count, float cell_size) {
  CHECK(cell_size > 0 && std::isfinite(cell_size)) << "cell size " << cell_size;
  CHECK_GE(count, 0);
  Clear();
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<float>::infinity();
    hi[a] = -lo[a];
  }
  int finite = 0;
  for (int i = 0; i < count; ++i) {
    const float* p = xyz + 3 * static_cast<size_t>(i);
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
    ++finite;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  if (finite == 0) return;
  double h = cell_size;
  for (;;) {
    double cells = 1.0;  // in double: three axes of up to 1e7 cells overflow an int64
    for (int a = 0; a < 3; ++a) {
      dims_[a] = static_cast<int>(std::min(1e7, std::floor((hi[a] - lo[a]) / h))) + 1;
      cells *= dims_[a];
    }
    if (cells <= static_cast<double>(kMaxCells)) break;
    h *= 2.0;
  }
  cell_size_ = static_cast<float>(h);
  for (int a = 0; a < 3; ++a) origin_[a] = lo[a];
  const int num_cells = dims_[0] * dims_[1] * dims_[2];

  // A counting sort into the cells; filled from the last point back, so that each cell's
  // points keep increasing indices and cell_begin_ ends as the cells' starts.
  point_cell_.resize(count);
  cell_begin_.assign(num_cells + 1, 0);
  for (int i = 0; i < count; ++i) {
    const float* p = xyz + 3 * static_cast<size_t>(i);
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      point_cell_[i] = -1;
      continue;
    }
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = std::min(dims_[a] - 1, static_cast<int>((p[a] - origin_[a]) / h));
    }
    const int cell = (c[2] * dims_[1] + c[1]) * dims_[0] + c[0];
    point_cell_[i] = cell;
    ++cell_begin_[cell];
  }
  for (int c = 1; c < num_cells; ++c) cell_begin_[c] += cell_begin_[c - 1];
  cell_begin_[num_cells] = finite;
  sorted_index_.resize(finite);
  sorted_xyz_.resize(3 * static_cast<size_t>(finite));
  for (int i = count - 1; i >= 0; --i) {
    if (point_cell_[i] < 0) continue;
    const int slot = --cell_begin_[point_cell_[i]];
    sorted_index_[slot] = i;
    for (int a = 0; a < 3; ++a) sorted_xyz_[3 * static_cast<size_t>(slot) + a] = xyz[3 * i + a];
  }
  num_points_ = finite;
}

void PointGrid::NearestOfEach(const float* queries, int count, int k, double max_distance,
                              std::vector<int>* indices, std::vector<float>* distances_sq) const {
  CHECK_GE(k, 1);
  CHECK_GE(count, 0);
  indices->assign(static_cast<size_t>(count) * k, -1);
  distances_sq->assign(static_cast<size_t>(count) * k, std::numeric_limits<float>::infinity());
  if (num_points_ == 0 || !(max_distance >= 0)) return;
  const double max_distance2 = max_distance * max_distance;
  const double h = cell_size_;
  for (int q = 0; q < count; ++q) {
    const float* query = queries + 3 * static_cast<size_t>(q);
    if (!(std::isfinite(query[0]) && std::isfinite(query[1]) && std::isfinite(query[2]))) continue;
    // Beyond reach of the whole grid: nothing.
    double outside2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double low = origin_[a], high = origin_[a] + dims_[a] * h;
      const double gap = query[a] < low ? low - query[a] : query[a] > high ? query[a] - high : 0.0;
      outside2 += gap * gap;
    }
    if (outside2 > max_distance2) continue;
    int centre[3];
    int first_ring = 0;
    for (int a = 0; a < 3; ++a) {
      centre[a] = static_cast<int>(std::floor((query[a] - origin_[a]) / h));
      if (centre[a] < 0) first_ring = std::max(first_ring, -centre[a]);
      if (centre[a] >= dims_[a]) first_ring = std::max(first_ring, centre[a] - dims_[a] + 1);
    }
    int* best_index = indices->data() + static_cast<size_t>(q) * k;
    float* best_d2 = distances_sq->data() + static_cast<size_t>(q) * k;
    int found = 0;
    const auto visit_cell = [&](int x, int y, int z) {
      const int cell = (z * dims_[1] + y) * dims_[0] + x;
      for (int s = cell_begin_[cell]; s < cell_begin_[cell + 1]; ++s) {
        const float d2 = DistanceSq(query, &sorted_xyz_[3 * static_cast<size_t>(s)]);
        if (!(static_cast<double>(d2) <= max_distance2)) continue;
        const int index = sorted_index_[s];
        if (found == k &&
            !(d2 < best_d2[k - 1] || (d2 == best_d2[k - 1] && index < best_index[k - 1]))) {
          continue;
        }
        // Insert, keeping (distance, index) increasing.
        int slot = found < k ? found++ : k - 1;
        while (slot > 0 && (d2 < best_d2[slot - 1] ||
                            (d2 == best_d2[slot - 1] && index < best_index[slot - 1]))) {
          best_d2[slot] = best_d2[slot - 1];
          best_index[slot] = best_index[slot - 1];
          --slot;
        }
        best_d2[slot] = d2;
        best_index[slot] = index;
      }
    };
    for (int r = first_ring;; ++r) {
      // The cells at Chebyshev distance r from the query's cell, inside the grid.
      for (int dz = -r; dz <= r; ++dz) {
        const int z = centre[2] + dz;
        if (z < 0 || z >= dims_[2]) continue;
        for (int dy = -r; dy <= r; ++dy) {
          const int y = centre[1] + dy;
          if (y < 0 || y >= dims_[1]) continue;
          if (std::abs(dz) == r || std::abs(dy) == r) {
            const int x0 = std::max(0, centre[0] - r), x1 = std::min(dims_[0] - 1, centre[0] + r);
            for (int x = x0; x <= x1; ++x) visit_cell(x, y, z);
          } else {
            if (centre[0] - r >= 0 && centre[0] - r < dims_[0]) visit_cell(centre[0] - r, y, z);
            if (r > 0 && centre[0] + r >= 0 && centre[0] + r < dims_[0])
              visit_cell(centre[0] + r, y, z);
          }
        }
      }
      // Every point outside the cells visited so far is at least `bound` away.
      double bound = std::numeric_limits<double>::infinity();
      bool covers_grid = true;
      for (int a = 0; a < 3; ++a) {
        const double low = origin_[a] + (centre[a] - r) * h;
        const double high = origin_[a] + (centre[a] + r + 1) * h;
        bound = std::min(bound, std::min(query[a] - low, high - query[a]));
        covers_grid = covers_grid && centre[a] - r <= 0 && centre[a] + r >= dims_[a] - 1;
      }
      if (covers_grid || bound > max_distance) break;
      if (found == k && static_cast<double>(best_d2[k - 1]) < bound * bound) break;
    }
  }
}

}  // namespace mocap
