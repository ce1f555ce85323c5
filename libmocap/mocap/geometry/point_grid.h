#pragma once

// Exact k nearest neighbours within a radius among 3-D points, on a uniform grid of cells.
// Building is a counting sort (linear in the points), so it suits point sets rebuilt at every
// use and asked a few thousand queries: the extra term's skinned vertices, re-indexed at every
// linearisation, where a kd-tree's O(n log n) build is most of the cost. PointIndex (the FLANN
// kd-tree) stays the index for large clouds queried many times.

#include <cstdint>
#include <vector>

namespace mocap {

class PointGrid {
 public:
  // Indexes `count` points of xyz-interleaved floats (copied) in cubic cells of `cell_size`
  // metres (> 0; grown when the points' bounds would need more than ~4 M cells). Non-finite
  // points are left out. Reuses its buffers.
  void Build(const float* xyz, int count, float cell_size);
  void Clear();
  int size() const { return num_points_; }
  bool empty() const { return num_points_ == 0; }

  // For each of `count` queries (xyz-interleaved floats): its k nearest indexed points no
  // farther than `max_distance`, nearest first (ties to the lower index), and their squared
  // distances, computed as FLANN's L2 does ((dx^2 + dy^2) + dz^2 in float); -1 and +infinity pad
  // where fewer are within reach. The same lists as a kd-tree's k nearest, cut at max_distance,
  // but for the order of points at exactly the same float distance (FLANN's order depends on its
  // traversal; ~1 entry in 80 k on body-like clouds of 12 k points, docs/tracking.md).
  // count * k entries; reuses the output vectors' storage.
  void NearestOfEach(const float* queries, int count, int k, double max_distance,
                     std::vector<int>* indices, std::vector<float>* distances_sq) const;

 private:
  float cell_size_ = 0.0f;
  float origin_[3] = {0, 0, 0};
  int dims_[3] = {0, 0, 0};
  int num_points_ = 0;
  std::vector<int> cell_begin_;    // points of cell c: sorted_[cell_begin_[c] .. cell_begin_[c+1])
  std::vector<int> sorted_index_;  // the points' indices, cell by cell
  std::vector<float> sorted_xyz_;  // their coordinates, in the same order
  std::vector<int> point_cell_;    // Build's scratch
};

}  // namespace mocap
