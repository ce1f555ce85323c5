#pragma once

// A small wrapper of a FLANN kd-tree over 3-D points (private to the shape module's sources).

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace mocap {

class PointIndex {
 public:
  PointIndex();
  ~PointIndex();
  // Indexes the columns of `points` (copied).
  void Build(const Eigen::Matrix3Xd& points);
  // The k nearest indexed points of `query` (sorted, nearest first) and their squared distances.
  void Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
               std::vector<float>* distances_sq) const;
  // Nearest of many queries at once (k = 1).
  void NearestOfAll(const Eigen::Matrix3Xd& queries, std::vector<int>* indices,
                    std::vector<float>* distances_sq) const;
  int size() const { return size_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int size_ = 0;
};

}  // namespace mocap
