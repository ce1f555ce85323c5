#pragma once

// Nearest neighbours among 3-D points: the one FLANN kd-tree of the library (the extra term's
// model vertices, ICP's target clouds, the shape fit's scan points). FLANN is used only in
// point_index.cc.

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace mocap {

class PointIndex {
 public:
  PointIndex();
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  // Indexes the columns of `points`, or `count` points of xyz-interleaved floats (copied, as
  // floats). `leaf_size` is FLANN's single-index leaf size (10-12 suits clouds of 10^3-10^5).
  void Build(const Eigen::Matrix3Xd& points, int leaf_size = 10);
  void Build(const float* xyz, int count, int leaf_size = 10);
  // Forgets the points (size() 0).
  void Clear();
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }

  // The k nearest indexed points of `query` (sorted, nearest first; fewer when size() < k) and
  // their squared distances.
  void Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
               std::vector<float>* distances_sq) const;
  // The k nearest of each of `count` queries (xyz-interleaved floats): count * k entries, each
  // query's sorted nearest first (-1 past the indexed points). k is clamped to size(). Reuses the
  // output vectors' storage.
  void NearestOfEach(const float* queries, int count, int k, std::vector<int>* indices,
                     std::vector<float>* distances_sq) const;
  // The nearest of each column of `queries` (k = 1).
  void NearestOfAll(const Eigen::Matrix3Xd& queries, std::vector<int>* indices,
                    std::vector<float>* distances_sq) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int size_ = 0;
};

}  // namespace mocap
