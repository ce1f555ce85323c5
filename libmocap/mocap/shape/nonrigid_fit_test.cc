#include "mocap/shape/nonrigid_fit.h"

#include <cmath>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"

namespace mocap {
namespace {

// A template posed at rest, and a target: the same body with its front (z > 0) bulged out by a
// smooth bump of 2 cm on the belly and the thighs made 8 mm thicker, densely sampled as a cloud
// of the front half only (what two cameras in front see).
struct Scene {
  BodyModel body;
  Eigen::Matrix3Xd target;  // the deformed template vertices
  ScanCloud cloud;
};

Scene MakeScene() {
  Scene scene;
  TemplateBodyOptions options;
  options.target_vertices = 6000;
  CHECK(MakeTemplateBody(BodyShape(), options, &scene.body).ok());
  const Eigen::Matrix3Xd& rest = scene.body.rest_vertices;
  Eigen::Matrix3Xd normals;
  ComputeVertexNormals(rest, scene.body.triangles, &normals);
  scene.target = rest;
  const Eigen::Vector3d belly(0, 1.0, 0.12);
  for (int v = 0; v < rest.cols(); ++v) {
    const double r2 = (rest.col(v) - belly).squaredNorm();
    double offset = 0.02 * std::exp(-r2 / (2 * 0.08 * 0.08));
    const Part part = PartFromIndex(scene.body.labels[v]);
    if (part == Part::kLeftThigh || part == Part::kRightThigh) offset += 0.008;
    scene.target.col(v) += offset * normals.col(v);
  }
  Eigen::Matrix3Xd target_normals;
  ComputeVertexNormals(scene.target, scene.body.triangles, &target_normals);
  // The cloud: target vertices and edge midpoints facing forward.
  std::vector<Eigen::Vector3d> points, point_normals;
  for (int f = 0; f < scene.body.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = scene.body.triangles(k, f), b = scene.body.triangles((k + 1) % 3, f);
      for (double t : {0.0, 0.5}) {
        const Eigen::Vector3d n = (target_normals.col(a) + target_normals.col(b)).normalized();
        if (n.z() < 0.3) continue;
        points.push_back((1 - t) * scene.target.col(a) + t * scene.target.col(b));
        point_normals.push_back(n);
      }
    }
  }
  scene.cloud.points.resize(3, points.size());
  scene.cloud.normals.resize(3, points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    scene.cloud.points.col(i) = points[i];
    scene.cloud.normals.col(i) = point_normals[i];
    scene.cloud.camera.push_back(0);
    scene.cloud.depth_sigma.push_back(0.005f);
    scene.cloud.cos_incidence.push_back(static_cast<float>(point_normals[i].z()));
  }
  return scene;
}

// Mean distance of the masked vertices of `a` to the surface of `target`: to the tangent plane
// of the nearest target vertex (exact enough at this resolution, and blind to sliding along the
// surface).
double MeanDistance(const Eigen::Matrix3Xd& a, const Scene& scene, const std::vector<bool>& mask) {
  Eigen::Matrix3Xd normals;
  ComputeVertexNormals(scene.target, scene.body.triangles, &normals);
  double sum = 0;
  int count = 0;
  for (int v = 0; v < a.cols(); ++v) {
    if (!mask[v]) continue;
    int nearest = 0;
    (scene.target.colwise() - a.col(v)).colwise().squaredNorm().minCoeff(&nearest);
    sum += std::abs(normals.col(nearest).dot(a.col(v) - scene.target.col(nearest)));
    ++count;
  }
  return sum / count;
}

TEST(NonrigidFitTest, DeformsTowardTheCloudAndKeepsTheUnseenBack) {
  const Scene scene = MakeScene();
  NonrigidFitResult result;
  const Status status = FitNonrigid(scene.body.rest_vertices, scene.body.triangles, scene.cloud,
                                    NonrigidFitOptions(), &result);
  ASSERT_TRUE(status.ok()) << status.message();
  Eigen::Matrix3Xd normals;
  ComputeVertexNormals(scene.body.rest_vertices, scene.body.triangles, &normals);
  std::vector<bool> front(scene.body.num_vertices()), back(scene.body.num_vertices());
  int matched_front = 0, matched_back = 0, front_count = 0;
  for (int v = 0; v < scene.body.num_vertices(); ++v) {
    front[v] = normals(2, v) > 0.6;
    back[v] = normals(2, v) < -0.8;
    front_count += front[v];
    matched_front += front[v] && result.match[v] >= 0;
    matched_back += back[v] && result.match[v] >= 0;
  }
  EXPECT_GT(matched_front, 0.9 * front_count);
  EXPECT_LT(matched_back, 0.01 * front_count);
  // The seen front moves onto the target surface.
  const double before = MeanDistance(scene.body.rest_vertices, scene, front);
  const double after = MeanDistance(result.vertices, scene, front);
  EXPECT_GT(before, 0.002);
  EXPECT_LT(after, 0.4 * before);
  EXPECT_LT(result.mean_distance_after_m, 0.6 * result.mean_distance_before_m);
  // The back keeps its shape: its displacements are smooth (the neighbours move alike), so the
  // Laplacian of the back is nearly the template's.
  const std::vector<std::vector<int>> neighbours =
      VertexNeighbours(scene.body.num_vertices(), scene.body.triangles);
  double laplacian_change = 0;
  int count = 0;
  for (int v = 0; v < scene.body.num_vertices(); ++v) {
    if (!back[v]) continue;
    Eigen::Vector3d before_l = -scene.body.rest_vertices.col(v), after_l = -result.vertices.col(v);
    for (int u : neighbours[v]) {
      before_l += scene.body.rest_vertices.col(u) / neighbours[v].size();
      after_l += result.vertices.col(u) / neighbours[v].size();
    }
    laplacian_change += (after_l - before_l).norm();
    ++count;
  }
  EXPECT_LT(laplacian_change / count, 3e-4);
}

TEST(NonrigidFitTest, LaplacianSmoothingAveragesNeighbours) {
  // A path 0-1-2 (one triangle): one step of 1.0 replaces every value by its neighbours' mean.
  Eigen::Matrix3Xi triangles(3, 1);
  triangles << 0, 1, 2;
  const auto neighbours = VertexNeighbours(3, triangles);
  ASSERT_EQ(neighbours[0], (std::vector<int>{1, 2}));
  Eigen::Matrix3Xd values = Eigen::Matrix3Xd::Zero(3, 3);
  values(0, 0) = 3.0;
  SmoothUniformLaplacian(neighbours, 1, 1.0, &values);
  EXPECT_DOUBLE_EQ(values(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(values(0, 1), 1.5);
  EXPECT_DOUBLE_EQ(values(0, 2), 1.5);
  SmoothUniformLaplacian(neighbours, 0, 1.0, &values);  // no iterations: unchanged
  EXPECT_DOUBLE_EQ(values(0, 1), 1.5);
}

TEST(NonrigidFitTest, RejectsBadInput) {
  ScanCloud empty;
  NonrigidFitResult result;
  Eigen::Matrix3Xd vertices = Eigen::Matrix3Xd::Zero(3, 3);
  Eigen::Matrix3Xi triangles(3, 1);
  triangles << 0, 1, 2;
  EXPECT_FALSE(FitNonrigid(vertices, triangles, empty, NonrigidFitOptions(), &result).ok());
  NonrigidFitOptions bad;
  bad.anchor = 0;
  EXPECT_FALSE(FitNonrigid(vertices, triangles, empty, bad, &result).ok());
}

}  // namespace
}  // namespace mocap
