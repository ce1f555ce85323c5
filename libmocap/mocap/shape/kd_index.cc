#include "mocap/shape/kd_index.h"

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

void PointIndex::Build(const Eigen::Matrix3Xd& points) {
  size_ = static_cast<int>(points.cols());
  CHECK_GT(size_, 0);
  impl_->data.resize(3 * static_cast<size_t>(size_));
  for (int i = 0; i < size_; ++i) {
    for (int k = 0; k < 3; ++k) impl_->data[3 * i + k] = static_cast<float>(points(k, i));
  }
  impl_->tree = std::make_unique<KdTree>(flann::Matrix<float>(impl_->data.data(), size_, 3),
                                         flann::KDTreeSingleIndexParams(10));
  impl_->tree->buildIndex();
}

void PointIndex::Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
                         std::vector<float>* distances_sq) const {
  CHECK(impl_->tree != nullptr);
  k = std::min(k, size_);
  float q[3] = {static_cast<float>(query.x()), static_cast<float>(query.y()),
                static_cast<float>(query.z())};
  indices->resize(k);
  distances_sq->resize(k);
  flann::Matrix<float> queries(q, 1, 3);
  flann::Matrix<int> nearest(indices->data(), 1, k);
  flann::Matrix<float> distances(distances_sq->data(), 1, k);
  flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED);
  params.cores = 1;
  params.sorted = true;
  impl_->tree->knnSearch(queries, nearest, distances, k, params);
}

void PointIndex::NearestOfAll(const Eigen::Matrix3Xd& queries_in, std::vector<int>* indices,
                              std::vector<float>* distances_sq) const {
  CHECK(impl_->tree != nullptr);
  const int n = static_cast<int>(queries_in.cols());
  indices->resize(n);
  distances_sq->resize(n);
  if (n == 0) return;
  impl_->queries.resize(3 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) impl_->queries[3 * i + k] = static_cast<float>(queries_in(k, i));
  }
  flann::Matrix<float> queries(impl_->queries.data(), n, 3);
  flann::Matrix<int> nearest(indices->data(), n, 1);
  flann::Matrix<float> distances(distances_sq->data(), n, 1);
  flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED);
  params.cores = 1;
  impl_->tree->knnSearch(queries, nearest, distances, 1, params);
}

}  // namespace mocap
