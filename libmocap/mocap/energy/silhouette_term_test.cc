// The silhouette term: rigid CPD recovers a known 2-D motion of a contour, the term's analytic
// Jacobian matches central differences of its own residuals (associations held), and its
// residuals shrink when the state moves towards the observed pose.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/energy/silhouette_term.h"
#include "mocap/energy/term_check.h"
#include "mocap/energy/testing/energy_test_scene.h"

namespace mocap {
namespace {

using energy_test::SharedTestBody;

// A non-symmetric closed curve of `count` points around `centre` (pixels).
Eigen::Matrix2Xd Contour(int count, const Eigen::Vector2d& centre) {
  Eigen::Matrix2Xd points(2, count);
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * 3.14159265358979323846 * i / count;
    const double r = 40.0 + 10.0 * std::cos(3 * a) + 6.0 * std::sin(2 * a + 0.3);
    points.col(i) = centre + r * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return points;
}

TEST(RigidCpdTest, RecoversAKnownShiftAndRotation) {
  const Eigen::Matrix2Xd moving = Contour(200, Eigen::Vector2d(80, 60));
  const double angle = 12.0 * 3.14159265358979323846 / 180.0;
  Eigen::Matrix2d rotation;
  rotation << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Eigen::Vector2d shift(6.0, -4.0);
  const Eigen::Vector2d centre(80, 60);
  // The fixed set: the moving contour rotated about its centre and shifted, plus a few outliers.
  const Eigen::Matrix2Xd moved =
      ((rotation * (moving.colwise() - centre)).colwise() + (centre + shift));
  Eigen::Matrix2Xd fixed(2, moved.cols() + 10);
  fixed.leftCols(moved.cols()) = moved;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(0, 160);
  for (int i = 0; i < 10; ++i)
    fixed.col(moved.cols() + i) = Eigen::Vector2d(uniform(rng), 0.5 * uniform(rng));
  CpdOptions options;
  options.iterations = 50;
  CpdResult result;
  Eigen::MatrixXd scratch;
  RigidCpd(fixed, moving, options, &result, &scratch);
  EXPECT_NEAR(std::atan2(result.rotation(1, 0), result.rotation(0, 0)), angle, 2e-3);
  EXPECT_NEAR(result.scale, 1.0, 2e-3);
  const Eigen::Vector2d expected_translation = centre + shift - rotation * centre;
  EXPECT_LT((result.translation - expected_translation).norm(), 0.2);
  // The soft correspondences are the moved points (the outliers take almost no posterior).
  ASSERT_EQ(result.targets.cols(), moving.cols());
  double worst = 0.0;
  for (int m = 0; m < moving.cols(); ++m) {
    worst = std::max(worst, (result.targets.col(m) - moved.col(m)).norm());
    EXPECT_GT(result.posterior[m], 0.5);
  }
  EXPECT_LT(worst, 0.3);
  // Nearest points would not do this: far from the contour, the nearest fixed point of a moving
  // point is generally not its moved self.
  int nearest_wrong = 0;
  for (int m = 0; m < moving.cols(); ++m) {
    Eigen::Index nearest;
    (fixed.colwise() - moving.col(m)).colwise().squaredNorm().minCoeff(&nearest);
    nearest_wrong += nearest != m;
  }
  EXPECT_GT(nearest_wrong, moving.cols() / 2);
}

TEST(RigidCpdTest, EmptySetsGiveNoTargets) {
  CpdResult result;
  Eigen::MatrixXd scratch;
  RigidCpd(Eigen::Matrix2Xd(2, 0), Contour(10, Eigen::Vector2d(0, 0)), CpdOptions(), &result,
           &scratch);
  EXPECT_EQ(result.targets.cols(), 10);
  EXPECT_EQ(result.posterior.sum(), 0.0);
}

ResidualRecorder Record(Term* term, const EnergyContext& context) {
  ResidualRecorder recorder;
  NormalEquations system;
  system.Reset(context.layout.size());
  system.recorder = &recorder;
  term->Accumulate(context, &system);
  return recorder;
}

// The two-camera scene of terms_test (160 x 120): observed at `observed_pose`, the context at
// another state with a camera-1 correction, rendered at stride 1.
struct Scene {
  std::vector<Camera> cameras;
  std::unique_ptr<Renderer> renderer;
  std::vector<PreprocessedFrame> observations;
  EnergyContext context;
  BodyPose observed_pose;

  explicit Scene(int seed) {
    const BodyModel& body = SharedTestBody();
    std::mt19937 rng(seed);
    cameras = energy_test::TwoCameras(0.25);
    renderer = energy_test::MakeBodyRenderer(body);
    const BodyPose pose = energy_test::RandomPose(body.skeleton, 0.3, &rng);
    observed_pose = pose;
    std::uniform_real_distribution<double> angle(-0.1, 0.1), shift(-0.03, 0.03);
    for (int k = 0; k < 3; ++k) observed_pose[k] += shift(rng);
    for (int k = kNumRootDofs; k < kNumBodyDofs; ++k) observed_pose[k] += angle(rng);
    body.skeleton.ClampToLimits(&observed_pose);
    observations.resize(2);
    for (int c = 0; c < 2; ++c) {
      energy_test::RenderObservation(body, observed_pose, cameras[c], renderer.get(),
                                     &observations[c]);
    }
    StateLayout layout{2};
    Eigen::VectorXd state = StateFromBodyPose(layout, pose);
    state.segment<3>(36) = Eigen::Vector3d(0.01, -0.02, 0.015);
    state.segment<3>(39) = Eigen::Vector3d(-0.01, 0.02, 0.01);
    energy_test::MakeContext(body, cameras, observations, state, &context);
    context.correction_pivot = pose.head<3>() + Eigen::Vector3d(0.02, 0.1, -0.03);
    context.SetState(state);
    energy_test::RenderContextMaps(renderer.get(), 1, &context);
  }
};

TEST(SilhouetteTermTest, JacobianMatchesNumericDifferences) {
  Scene scene(21);
  SilhouetteTerm term;
  ASSERT_TRUE(term.BeginFrame(scene.context).ok());
  term.Associate(scene.context);
  EXPECT_GT(term.num_points(0), 50);
  EXPECT_GT(term.num_points(1), 50);
  const ResidualRecorder base = Record(&term, scene.context);
  ASSERT_EQ(static_cast<int>(base.residuals.size()), 2 * term.num_points());
  // At the render's state each residual is the rendered contour pixel minus its target, so it
  // is bounded by max_distance_px plus the pixel's sub-pixel offset.
  for (double r : base.residuals) EXPECT_LT(std::abs(r), 31.5);
  EXPECT_NEAR(
      term.Cost(scene.context),
      [&] {
        double cost = 0;
        for (size_t i = 0; i < base.residuals.size(); ++i) {
          cost += base.weights[i] * base.residuals[i] * base.residuals[i];
        }
        return cost;
      }(),
      1e-9 * (1.0 + term.Cost(scene.context)));
  TermCheckOptions check;
  check.tolerance = 1e-4;
  const Status status = CheckTermJacobian(&term, &scene.context, check);
  EXPECT_TRUE(status.ok()) << status.message();
}

// With the model rendered at the observed pose, the contours coincide and the residuals are
// (nearly) zero; away from it they are not.
TEST(SilhouetteTermTest, ResidualsVanishAtTheObservedPose) {
  Scene scene(22);
  SilhouetteTerm term;
  term.Associate(scene.context);
  const double cost_away = term.Cost(scene.context) / std::max(1, term.num_points());
  Eigen::VectorXd state = StateFromBodyPose(scene.context.layout, scene.observed_pose);
  scene.context.SetState(state);
  energy_test::RenderContextMaps(scene.renderer.get(), 1, &scene.context);
  term.Associate(scene.context);
  ASSERT_GT(term.num_points(), 100);
  const double cost_at = term.Cost(scene.context) / term.num_points();
  EXPECT_LT(cost_at, 0.5);  // sub-pixel: the surface point is not the pixel centre
  EXPECT_GT(cost_away, 4.0 * cost_at);
}

TEST(SilhouetteTermTest, OptionsAreChecked) {
  SilhouetteTermOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.cpd.outlier_weight = 1.0;
  const Status status = options.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("outlier_weight"), std::string::npos) << status.message();
  options = SilhouetteTermOptions();
  options.max_points = 0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace mocap
