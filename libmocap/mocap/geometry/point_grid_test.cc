// The grid's nearest neighbours against the kd-tree's (PointIndex) and brute force: the same
// lists, cut at the radius, with the same squared distances bit for bit.
#include "mocap/geometry/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/geometry/point_index.h"

namespace mocap {
namespace {

// Points on a body-sized surface (a squashed sphere of ~1.8 m) and queries near it and far off.
struct Cloud {
  std::vector<float> points, queries;
};

Cloud MakeCloud(int num_points, int num_queries, std::mt19937* rng) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  Cloud cloud;
  const auto surface_point = [&](float* out) {
    float v[3] = {normal(*rng), normal(*rng), normal(*rng)};
    const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    out[0] = 0.3f * v[0] / n;
    out[1] = 0.9f * v[1] / n + 1.0f;
    out[2] = 0.15f * v[2] / n - 0.2f;
  };
  cloud.points.resize(3 * num_points);
  for (int i = 0; i < num_points; ++i) surface_point(&cloud.points[3 * i]);
  cloud.queries.resize(3 * num_queries);
  for (int q = 0; q < num_queries; ++q) {
    float* query = &cloud.queries[3 * q];
    surface_point(query);
    // Most near the surface (a few cm), some up to a metre off.
    const float spread = q % 10 == 0 ? 1.0f : 0.03f;
    for (int a = 0; a < 3; ++a) query[a] += spread * (2.0f * uniform(*rng) - 1.0f);
  }
  return cloud;
}

TEST(PointGridTest, MatchesTheKdTreeCutAtTheRadius) {
  std::mt19937 rng(3);
  const Cloud cloud = MakeCloud(6000, 800, &rng);
  const int n = static_cast<int>(cloud.points.size() / 3);
  const int num_queries = static_cast<int>(cloud.queries.size() / 3);
  PointIndex tree;
  tree.Build(cloud.points.data(), n, 64);
  for (float cell : {0.01f, 0.03f, 0.2f}) {
    PointGrid grid;
    grid.Build(cloud.points.data(), n, cell);
    EXPECT_EQ(grid.size(), n);
    for (int k : {1, 8}) {
      for (float radius : {0.05f, 0.5f, 10.0f}) {
        SCOPED_TRACE(testing::Message() << "cell " << cell << ", k " << k << ", radius " << radius);
        std::vector<int> tree_indices, grid_indices;
        std::vector<float> tree_d2, grid_d2;
        tree.NearestOfEach(cloud.queries.data(), num_queries, k, &tree_indices, &tree_d2);
        grid.NearestOfEach(cloud.queries.data(), num_queries, k, radius, &grid_indices,
                           &grid_d2);
        ASSERT_EQ(grid_indices.size(), static_cast<size_t>(num_queries) * k);
        int cut = 0, kept = 0;
        for (int q = 0; q < num_queries; ++q) {
          for (int j = 0; j < k; ++j) {
            const size_t i = static_cast<size_t>(q) * k + j;
            if (static_cast<double>(tree_d2[i]) <= static_cast<double>(radius) * radius) {
              ASSERT_EQ(grid_indices[i], tree_indices[i]) << "query " << q << ", " << j;
              ASSERT_EQ(grid_d2[i], tree_d2[i]) << "query " << q << ", " << j;
              ++kept;
            } else {
              ASSERT_EQ(grid_indices[i], -1) << "query " << q << ", " << j;
              ASSERT_EQ(grid_d2[i], std::numeric_limits<float>::infinity());
              ++cut;
            }
          }
        }
        EXPECT_GT(kept, 0);
        if (radius < 1.0f) {
          EXPECT_GT(cut, 0);
        }
      }
    }
  }
}

TEST(PointGridTest, TiesGoToTheLowerIndexAndBadPointsAreLeftOut) {
  // Two points at the same place, a NaN, and one farther away.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> points = {1, 0, 0, nan, 0, 0, 1, 0, 0, 3, 0, 0};
  PointGrid grid;
  grid.Build(points.data(), 4, 0.5f);
  EXPECT_EQ(grid.size(), 3);
  const std::vector<float> queries = {0, 0, 0, nan, 1, 1, 100, 100, 100};
  std::vector<int> indices;
  std::vector<float> d2;
  grid.NearestOfEach(queries.data(), 3, 3, 5.0f, &indices, &d2);
  EXPECT_EQ(indices, (std::vector<int>{0, 2, 3, -1, -1, -1, -1, -1, -1}));
  EXPECT_EQ(d2[0], 1.0f);
  EXPECT_EQ(d2[1], 1.0f);
  EXPECT_EQ(d2[2], 9.0f);
  // An empty grid finds nothing; so does a cloud of only NaN.
  PointGrid empty;
  empty.Build(points.data() + 3, 1, 0.5f);
  EXPECT_TRUE(empty.empty());
  empty.NearestOfEach(queries.data(), 1, 2, 5.0f, &indices, &d2);
  EXPECT_EQ(indices, (std::vector<int>{-1, -1}));
}

TEST(PointGridTest, HugeBoundsGrowTheCells) {
  // Points 10 km apart with 1 mm cells would need 10^21 cells.
  const std::vector<float> points = {0, 0, 0, 10000, 10000, 10000, 1, 1, 1};
  PointGrid grid;
  grid.Build(points.data(), 3, 0.001f);
  std::vector<int> indices;
  std::vector<float> d2;
  const std::vector<float> query = {9999, 9999, 9999};
  grid.NearestOfEach(query.data(), 1, 1, 2.0f, &indices, &d2);
  EXPECT_EQ(indices, (std::vector<int>{1}));
}

}  // namespace
}  // namespace mocap
