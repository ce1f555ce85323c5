#include "mocap/geometry/point_index.h"

#include <algorithm>

#include <glog/logging.h>
#include <flann/flann.hpp>

namespace mocap {

using KdTree = flann::Index<flann::L2_Simple<float>>;

struct PointIndex::Impl {
  std::vector<float> data;
  std::unique_ptr<KdTree> tree;
  mutable std::vector<float> queries;
};

PointIndex::PointIndex() : impl_(std::make_unique<Impl>()) {}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

void PointIndex::Clear() {
  impl_->tree.reset();
  size_ = 0;
}

void PointIndex::Build(const float* xyz, int count, int leaf_size) {
  CHECK_GT(count, 0);
  impl_->tree.reset();
  impl_->data.assign(xyz, xyz + 3 * static_cast<size_t>(count));
  size_ = count;
  impl_->tree = std::make_unique<KdTree>(flann::Matrix<float>(impl_->data.data(), size_, 3),
                                         flann::KDTreeSingleIndexParams(leaf_size));
  impl_->tree->buildIndex();
}

void PointIndex::Build(const Eigen::Matrix3Xd& points, int leaf_size) {
  const int count = static_cast<int>(points.cols());
  CHECK_GT(count, 0);
  std::vector<float>& data = impl_->queries;  // scratch: Build(float*) copies
  data.resize(3 * static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) data[3 * i + k] = static_cast<float>(points(k, i));
  }
  Build(data.data(), count, leaf_size);
}

void PointIndex::NearestOfEach(const float* queries, int count, int k, std::vector<int>* indices,
                               std::vector<float>* distances_sq) const {
  CHECK(impl_->tree != nullptr) << "PointIndex: Build first";
  k = std::min(k, size_);
  indices->resize(static_cast<size_t>(count) * k);
  distances_sq->resize(static_cast<size_t>(count) * k);
  if (count == 0 || k == 0) return;
  const flann::Matrix<float> query_matrix(const_cast<float*>(queries), count, 3);
  flann::Matrix<int> nearest(indices->data(), count, k);
  flann::Matrix<float> distances(distances_sq->data(), count, k);
  flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED);
  params.cores = 1;
  params.sorted = true;
  impl_->tree->knnSearch(query_matrix, nearest, distances, k, params);
}

void PointIndex::Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
                         std::vector<float>* distances_sq) const {
  const float q[3] = {static_cast<float>(query.x()), static_cast<float>(query.y()),
                      static_cast<float>(query.z())};
  NearestOfEach(q, 1, k, indices, distances_sq);
}

void PointIndex::NearestOfAll(const Eigen::Matrix3Xd& queries, std::vector<int>* indices,
                              std::vector<float>* distances_sq) const {
  const int n = static_cast<int>(queries.cols());
  impl_->queries.resize(3 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) impl_->queries[3 * i + k] = static_cast<float>(queries(k, i));
  }
  NearestOfEach(impl_->queries.data(), n, 1, indices, distances_sq);
}

}  // namespace mocap
