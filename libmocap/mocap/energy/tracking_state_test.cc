#include "mocap/energy/tracking_state.h"

#include <random>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/core/rotation.h"
#include "mocap/energy/term.h"
#include "mocap/energy/testing/energy_test_scene.h"

namespace mocap {
namespace {

using energy_test::SharedTestBody;
using energy_test::TwoCameras;

Eigen::VectorXd RandomState(const StateLayout& layout, const Skeleton& skeleton,
                            std::mt19937* rng) {
  Eigen::VectorXd state = StateFromBodyPose(layout, energy_test::RandomPose(skeleton, 0.5, rng));
  std::uniform_real_distribution<double> uniform(-0.1, 0.1);
  for (int k = kNumBodyDofs; k < layout.size(); ++k) state[k] = uniform(*rng);
  return state;
}

TEST(StateLayoutTest, SizesAndOffsets) {
  StateLayout layout;
  EXPECT_EQ(layout.size(), 36);
  EXPECT_EQ(layout.CameraOffset(0), -1);
  layout.num_cameras = 2;
  EXPECT_EQ(layout.size(), 42);  // the paper's 42 DoF
  EXPECT_EQ(layout.CameraOffset(1), 36);
  layout.num_cameras = 3;
  EXPECT_EQ(layout.size(), 48);
  EXPECT_EQ(layout.CameraOffset(2), 42);
}

TEST(TrackingStateTest, CorrectionMovesThePointAboutThePivot) {
  StateLayout layout{2};
  Eigen::VectorXd state = Eigen::VectorXd::Zero(layout.size());
  const Eigen::Vector3d pivot(0.3, 1.0, -0.2);
  state.segment<3>(36) = Eigen::Vector3d(0.0, 0.4, 0.0);
  state.segment<3>(39) = Eigen::Vector3d(0.01, 0.02, 0.03);
  const Eigen::Isometry3d c = CameraCorrection(layout, state, 1, pivot);
  // The pivot moves by t only; other points rotate about it.
  EXPECT_LT((c * pivot - (pivot + Eigen::Vector3d(0.01, 0.02, 0.03))).norm(), 1e-12);
  const Eigen::Vector3d x(1.0, 0.5, 0.0);
  const Eigen::Vector3d expected = RotationFromVector(Eigen::Vector3d(0, 0.4, 0)) * (x - pivot) +
                                   pivot + Eigen::Vector3d(0.01, 0.02, 0.03);
  EXPECT_LT((c * x - expected).norm(), 1e-12);
  EXPECT_TRUE(CameraCorrection(layout, state, 0, pivot).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(TrackingStateTest, ChangingThePivotKeepsTheTransforms) {
  std::mt19937 rng(3);
  StateLayout layout{3};
  Eigen::VectorXd state = RandomState(layout, Skeleton(), &rng);
  const Eigen::Vector3d old_pivot(0.1, 0.9, 0.2), new_pivot(-0.4, 1.2, 0.5);
  Eigen::VectorXd moved = state;
  ChangeCorrectionPivot(layout, old_pivot, new_pivot, &moved);
  for (int c = 1; c < 3; ++c) {
    const Eigen::Matrix4d before = CameraCorrection(layout, state, c, old_pivot).matrix();
    const Eigen::Matrix4d after = CameraCorrection(layout, moved, c, new_pivot).matrix();
    EXPECT_LT((before - after).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_GT((moved - state).norm(), 1e-3);  // the translations did change
}

TEST(TrackingStateTest, TransformAndRenderCameraAgree) {
  std::mt19937 rng(4);
  StateLayout layout{2};
  const Eigen::VectorXd state = RandomState(layout, Skeleton(), &rng);
  const std::vector<Camera> cameras = TwoCameras(0.5);
  const Eigen::Vector3d pivot(0, 1, 0);
  for (int c = 0; c < 2; ++c) {
    const CameraTransform t = MakeCameraTransform(layout, state, c, cameras[c], pivot);
    const Camera render = RenderCamera(cameras[c], t);
    const Eigen::Vector3d x(0.2, 1.3, -0.1);
    const Eigen::Vector3d expected =
        cameras[c].camera_from_world() * (CameraCorrection(layout, state, c, pivot) * x);
    EXPECT_LT((t.Apply(x) - expected).norm(), 1e-12);
    EXPECT_LT((render.camera_from_world() * x - expected).norm(), 1e-12);
    EXPECT_LT((t.Unapply(t.Apply(x)) - x).norm(), 1e-12);
  }
}

// d(x_in_camera)/d(state) of a skinned vertex against central differences of the whole chain
// (skinning, correction, camera), for every state entry.
TEST(TrackingStateTest, CameraPointJacobianMatchesNumeric) {
  const BodyModel& body = SharedTestBody();
  std::mt19937 rng(5);
  StateLayout layout{2};
  const std::vector<Camera> cameras = TwoCameras(0.5);
  const Eigen::Vector3d pivot(0.05, 0.95, 0.1);
  const Eigen::VectorXd state = RandomState(layout, body.skeleton, &rng);
  std::uniform_int_distribution<int> pick(0, body.num_vertices() - 1);
  const auto point_in_camera = [&](const Eigen::VectorXd& q, int camera, int vertex) {
    PosedSkeleton posed;
    posed.Compute(body.skeleton, BodyPoseOfState(q));
    const CameraTransform t = MakeCameraTransform(layout, q, camera, cameras[camera], pivot);
    return t.Apply(SkinVertex(body, posed, vertex));
  };
  PosedSkeleton posed;
  posed.Compute(body.skeleton, BodyPoseOfState(state));
  for (int trial = 0; trial < 20; ++trial) {
    const int vertex = pick(rng);
    const int camera = trial % 2;
    const CameraTransform t = MakeCameraTransform(layout, state, camera, cameras[camera], pivot);
    PointJacobian world_jacobian;
    SkinnedVertexJacobian(body, posed, vertex, &world_jacobian);
    Eigen::Matrix<double, 3, Eigen::Dynamic> analytic;
    const Eigen::Vector3d world = SkinVertex(body, posed, vertex);
    CameraPointJacobian(t, world, world_jacobian, &analytic);
    ASSERT_EQ(analytic.cols(), layout.size());
    const double h = 1e-6;
    for (int j = 0; j < layout.size(); ++j) {
      Eigen::VectorXd plus = state, minus = state;
      plus[j] += h;
      minus[j] -= h;
      const Eigen::Vector3d numeric =
          (point_in_camera(plus, camera, vertex) - point_in_camera(minus, camera, vertex)) /
          (2 * h);
      EXPECT_LT((analytic.col(j) - numeric).norm(), 1e-6 * (1 + numeric.norm()))
          << "vertex " << vertex << " camera " << camera << " state entry " << j;
    }
    // The row form is a^T J.
    const Eigen::Vector3d a(0.3, -1.2, 0.7);
    std::vector<double> row(layout.size(), 99.0);
    CameraPointRow(t, a, world, world_jacobian, row.data());
    const Eigen::VectorXd expected = analytic.transpose() * a;
    for (int j = 0; j < layout.size(); ++j) EXPECT_NEAR(row[j], expected[j], 1e-12);
  }
}

TEST(TrackingStateTest, SurfacePointJacobianIsTheBlendOfVertexJacobians) {
  const BodyModel& body = SharedTestBody();
  std::mt19937 rng(6);
  PosedSkeleton posed;
  posed.Compute(body.skeleton, energy_test::RandomPose(body.skeleton, 0.6, &rng));
  std::uniform_int_distribution<int> pick(0, body.num_triangles() - 1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int triangle = pick(rng);
    double u = uniform(rng), v = uniform(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const double barycentric[3] = {1 - u - v, u, v};
    const int vertices[3] = {body.triangles(0, triangle), body.triangles(1, triangle),
                             body.triangles(2, triangle)};
    PointJacobian expected = PointJacobian::Zero(), vertex_jacobian, blended;
    for (int k = 0; k < 3; ++k) {
      SkinnedVertexJacobian(body, posed, vertices[k], &vertex_jacobian);
      expected += barycentric[k] * vertex_jacobian;
    }
    SurfacePointJacobian(body, posed, vertices, barycentric, 3, &blended);
    EXPECT_LT((blended - expected).cwiseAbs().maxCoeff(), 1e-12) << "triangle " << triangle;
  }
}

}  // namespace
}  // namespace mocap
