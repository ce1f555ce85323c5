// The point index against brute force: the same nearest neighbours and squared distances.
#include "mocap/geometry/point_index.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(PointIndexTest, MatchesBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::Matrix3Xd points(3, 500);
  for (int i = 0; i < points.cols(); ++i) {
    points.col(i) = Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
  }
  PointIndex index;
  EXPECT_TRUE(index.empty());
  index.Build(points);
  EXPECT_EQ(index.size(), 500);
  std::vector<float> queries;
  std::vector<std::vector<int>> truth;
  for (int q = 0; q < 40; ++q) {
    const Eigen::Vector3d query(uniform(rng), uniform(rng), uniform(rng));
    for (int k = 0; k < 3; ++k) queries.push_back(static_cast<float>(query(k)));
    std::vector<int> order(points.cols());
    for (int i = 0; i < points.cols(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return (points.col(a) - query).squaredNorm() < (points.col(b) - query).squaredNorm();
    });
    order.resize(4);
    truth.push_back(order);
    std::vector<int> indices;
    std::vector<float> distances;
    index.Nearest(query, 4, &indices, &distances);
    ASSERT_EQ(indices.size(), 4u);
    EXPECT_EQ(indices, order);
    EXPECT_NEAR(distances[0], (points.col(order[0]) - query).squaredNorm(), 1e-5);
  }
  std::vector<int> indices;
  std::vector<float> distances;
  index.NearestOfEach(queries.data(), 40, 4, &indices, &distances);
  ASSERT_EQ(indices.size(), 160u);
  for (int q = 0; q < 40; ++q) {
    for (int j = 0; j < 4; ++j) EXPECT_EQ(indices[4 * q + j], truth[q][j]);
    EXPECT_LE(distances[4 * q], distances[4 * q + 3]);  // sorted
  }
  // k beyond the points is clamped; a rebuild forgets the old points.
  index.Build(points.leftCols(2));
  index.NearestOfEach(queries.data(), 1, 5, &indices, &distances);
  EXPECT_EQ(indices.size(), 2u);
  index.Clear();
  EXPECT_TRUE(index.empty());
}

}  // namespace
}  // namespace mocap
