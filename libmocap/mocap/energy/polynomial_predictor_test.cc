#include "mocap/energy/polynomial_predictor.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"

namespace mocap {
namespace {

// A random polynomial per component, evaluated in time relative to a far-away origin so that
// the predictor's centring and scaling are exercised.
struct RandomPolynomial {
  RandomPolynomial(int degree, int size, std::mt19937* rng) : coefficients(size, degree + 1) {
    std::uniform_real_distribution<double> uniform(-2.0, 2.0);
    for (int i = 0; i < size; ++i) {
      for (int j = 0; j <= degree; ++j) coefficients(i, j) = uniform(*rng);
    }
  }
  Eigen::VectorXd operator()(double t) const {
    const double s = t - origin;
    Eigen::VectorXd value = Eigen::VectorXd::Zero(coefficients.rows());
    double power = 1.0;
    for (int j = 0; j < coefficients.cols(); ++j, power *= s) value += coefficients.col(j) * power;
    return value;
  }
  Eigen::MatrixXd coefficients;
  double origin = 12345.678;  // seconds: a timestamp far from zero
};

PolynomialPredictorOptions PlainOptions(int order, int window) {
  PolynomialPredictorOptions options;
  options.order = order;
  options.window = window;
  options.rotation_vector_offsets.clear();
  return options;
}

// Irregular 30 Hz-ish timestamps starting at `origin`.
std::vector<double> Times(int count, double origin, std::mt19937* rng) {
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);
  std::vector<double> times;
  for (int k = 0; k < count; ++k) times.push_back(origin + k / 30.0 + jitter(*rng));
  return times;
}

TEST(PolynomialPredictorTest, ExactOnPolynomialsOfItsOrder) {
  std::mt19937 rng(1);
  for (int order = 0; order <= 3; ++order) {
    for (int degree = 0; degree <= order; ++degree) {
      for (int trial = 0; trial < 5; ++trial) {
        RandomPolynomial polynomial(degree, 42, &rng);
        PolynomialPredictor predictor(PlainOptions(order, 5));
        const std::vector<double> times = Times(9, polynomial.origin, &rng);
        for (int k = 0; k < 8; ++k) ASSERT_TRUE(predictor.Add(times[k], polynomial(times[k])).ok());
        EXPECT_EQ(predictor.history_size(), 5);
        EXPECT_EQ(predictor.effective_order(), order);
        Eigen::VectorXd prediction;
        ASSERT_TRUE(predictor.Predict(times[8], &prediction));
        const Eigen::VectorXd truth = polynomial(times[8]);
        EXPECT_LT((prediction - truth).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + truth.norm()))
            << "order " << order << " degree " << degree;
      }
    }
  }
}

TEST(PolynomialPredictorTest, DoesNotReproduceTheNextDegree) {
  std::mt19937 rng(2);
  for (int order = 0; order <= 2; ++order) {
    RandomPolynomial polynomial(order + 1, 10, &rng);
    // A clearly non-zero leading coefficient, large enough to matter over 1/6 s.
    polynomial.coefficients.col(order + 1).setConstant(50.0);
    PolynomialPredictor predictor(PlainOptions(order, 5));
    const std::vector<double> times = Times(6, polynomial.origin, &rng);
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(predictor.Add(times[k], polynomial(times[k])).ok());
    Eigen::VectorXd prediction;
    ASSERT_TRUE(predictor.Predict(times[5], &prediction));
    EXPECT_GT((prediction - polynomial(times[5])).cwiseAbs().minCoeff(), 1e-4) << "order " << order;
  }
}

TEST(PolynomialPredictorTest, PredictionWeightsSumToOneAndReproduceLines) {
  std::mt19937 rng(3);
  PolynomialPredictor predictor(PlainOptions(2, 5));
  const std::vector<double> times = Times(6, 100.0, &rng);
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(predictor.Add(times[k], Eigen::VectorXd::Constant(1, 3.0 * times[k])).ok());
  }
  Eigen::VectorXd weights;
  ASSERT_TRUE(predictor.PredictionWeights(times[5], &weights));
  ASSERT_EQ(weights.size(), 5);
  EXPECT_NEAR(weights.sum(), 1.0, 1e-12);
  double line = 0.0;
  for (int k = 0; k < 5; ++k) line += weights(k) * times[k];
  EXPECT_NEAR(line, times[5], 1e-9);
}

TEST(PolynomialPredictorTest, ShortHistoryReducesTheOrder) {
  PolynomialPredictor predictor(PlainOptions(2, 5));
  Eigen::VectorXd prediction;
  EXPECT_EQ(predictor.effective_order(), -1);
  EXPECT_FALSE(predictor.Predict(1.0, &prediction));

  // One state: a constant.
  ASSERT_TRUE(predictor.Add(0.0, Eigen::Vector2d(1.0, -2.0)).ok());
  EXPECT_EQ(predictor.effective_order(), 0);
  ASSERT_TRUE(predictor.Predict(0.1, &prediction));
  EXPECT_TRUE(prediction.isApprox(Eigen::Vector2d(1.0, -2.0)));

  // Two states: a straight line through both (a quadratic is not determined yet).
  ASSERT_TRUE(predictor.Add(0.1, Eigen::Vector2d(2.0, -4.0)).ok());
  EXPECT_EQ(predictor.effective_order(), 1);
  ASSERT_TRUE(predictor.Predict(0.2, &prediction));
  EXPECT_NEAR(prediction(0), 3.0, 1e-12);
  EXPECT_NEAR(prediction(1), -6.0, 1e-12);

  // Three states on a parabola: exact.
  ASSERT_TRUE(predictor.Add(0.2, Eigen::Vector2d(5.0, 0.0)).ok());
  EXPECT_EQ(predictor.effective_order(), 2);
  ASSERT_TRUE(predictor.Predict(0.3, &prediction));
  // Through (0,1) (0.1,2) (0.2,5): 1 + 100 t^2 - 0 t... solve: a + b t + c t^2.
  // c = (5 - 2*2 + 1) / (2 * 0.01) = 100, b = (2 - 1) / 0.1 - 100 * 0.1 = 0, so 1 + 100 * 0.09.
  EXPECT_NEAR(prediction(0), 10.0, 1e-9);

  // A window smaller than order + 1 caps the order for good.
  PolynomialPredictor small(PlainOptions(2, 2));
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(small.Add(k, Eigen::VectorXd::Constant(1, k * k)).ok());
  EXPECT_EQ(small.effective_order(), 1);
  ASSERT_TRUE(small.Predict(4.0, &prediction));
  EXPECT_NEAR(prediction(0), 9.0 + (9.0 - 4.0), 1e-9);

  predictor.Reset();
  EXPECT_EQ(predictor.history_size(), 0);
  EXPECT_FALSE(predictor.Predict(1.0, &prediction));
  // After a reset the state size may change.
  EXPECT_TRUE(predictor.Add(0.0, Eigen::VectorXd::Zero(7)).ok());
}

// states_per_order 2: the order grows only as the history has twice the states per order, so
// the first states are not extrapolated exactly (which amplifies their noise).
TEST(PolynomialPredictorTest, StatesPerOrderDelaysTheHigherOrders) {
  PolynomialPredictorOptions options = PlainOptions(2, 5);
  options.states_per_order = 2;
  PolynomialPredictor predictor(options);
  Eigen::VectorXd prediction;
  const int expected_order[] = {0, 0, 1, 1, 2, 2};
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(predictor.Add(0.1 * k, Eigen::VectorXd::Constant(1, k * k)).ok());
    EXPECT_EQ(predictor.effective_order(), expected_order[k]) << k + 1 << " states";
  }
  // Five and more states: the least-squares quadratic, exact on a parabola.
  ASSERT_TRUE(predictor.Predict(0.6, &prediction));
  EXPECT_NEAR(prediction(0), 36.0, 1e-9);
  // Three states 0, 1, 4: the least-squares line (slope 2 per step, through the mean 5/3 at
  // step 1) predicts 5/3 + 2 * 2 at step 3, not the parabola's 9.
  PolynomialPredictor three(options);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(three.Add(k, Eigen::VectorXd::Constant(1, k * k)).ok());
  ASSERT_TRUE(three.Predict(3.0, &prediction));
  EXPECT_NEAR(prediction(0), 5.0 / 3.0 + 4.0, 1e-9);
  options.states_per_order = 0;
  EXPECT_FALSE(options.Validate().ok());
}

TEST(PolynomialPredictorTest, RejectsBadSamples) {
  PolynomialPredictor predictor(PlainOptions(2, 5));
  ASSERT_TRUE(predictor.Add(1.0, Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(predictor.Add(1.0, Eigen::Vector3d::Zero()).ok());  // not after
  EXPECT_FALSE(predictor.Add(0.5, Eigen::Vector3d::Zero()).ok());  // before
  EXPECT_FALSE(predictor.Add(2.0, Eigen::Vector2d::Zero()).ok());  // size
  EXPECT_FALSE(predictor.Add(2.0, Eigen::Vector3d(0, NAN, 0)).ok());
  EXPECT_FALSE(predictor.Add(NAN, Eigen::Vector3d::Zero()).ok());
  EXPECT_EQ(predictor.history_size(), 1);

  PolynomialPredictor with_rotation;  // rotation vector at 3 needs at least 6 values
  const Status status = with_rotation.Add(0.0, Eigen::Vector3d::Zero());
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("rotation"), std::string::npos) << status.message();

  PolynomialPredictorOptions bad;
  bad.window = 0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PolynomialPredictorOptions();
  bad.order = -1;
  EXPECT_FALSE(bad.Validate().ok());
}

TEST(PolynomialPredictorTest, NearestEquivalentRotationVector) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -2).normalized();
  const Eigen::Vector3d w = 3.0 * axis;
  // The same rotation, represented past pi and with the flipped axis.
  const Eigen::Vector3d far = NearestEquivalentRotationVector(w, 3.4 * axis);
  EXPECT_TRUE(far.isApprox(w));
  const Eigen::Vector3d flipped = NearestEquivalentRotationVector(-w, 3.1 * axis);
  // -w = 3 about -axis is also (2 pi - 3) about +axis, which is the one near 3.1 * axis.
  EXPECT_TRUE(flipped.isApprox((2 * M_PI - 3.0) * axis)) << flipped.transpose();
  EXPECT_TRUE(RotationFromVector(flipped).isApprox(RotationFromVector(-w), 1e-12));
  EXPECT_NEAR((flipped - 3.1 * axis).norm(), std::abs(2 * M_PI - 3.0 - 3.1), 1e-12);
  // Zero stays zero near zero.
  EXPECT_TRUE(NearestEquivalentRotationVector(Eigen::Vector3d::Zero(), 0.1 * axis).isZero());
}

// A root turning steadily about a fixed axis through angle pi, given as wrapped rotation vectors
// (angle in [0, pi], as VectorFromRotation returns them): the axis flips between samples.
TEST(PolynomialPredictorTest, UnwrapsRotationVectorsThroughPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1.0, 0.1).normalized();
  PolynomialPredictorOptions options;  // rotation vector at 3
  options.order = 2;
  PolynomialPredictor predictor(options);
  const double rate = 3.0;  // rad/s: 0.1 rad per frame at 30 Hz
  auto state_at = [&](double t) {
    Eigen::VectorXd state = Eigen::VectorXd::Zero(36);
    state.head<3>() = Eigen::Vector3d(0.1 * t, 1.0, 2.0 - 0.2 * t);
    state.segment<3>(3) = VectorFromRotation(RotationFromVector((2.9 + rate * t) * axis));
    state(10) = 0.5 * t * t;
    return state;
  };
  const double dt = 1.0 / 30.0;
  int flips = 0;
  for (int k = 0; k < 5; ++k) {
    const Eigen::VectorXd state = state_at(k * dt);
    if (k > 0 && state.segment<3>(3).dot(state_at((k - 1) * dt).segment<3>(3)) < 0) ++flips;
    ASSERT_TRUE(predictor.Add(k * dt, state).ok());
  }
  ASSERT_GT(flips, 0) << "the test should cross the pi boundary";
  Eigen::VectorXd prediction;
  ASSERT_TRUE(predictor.Predict(5 * dt, &prediction));
  const Eigen::VectorXd truth = state_at(5 * dt);
  EXPECT_TRUE(RotationFromVector(prediction.segment<3>(3))
                  .isApprox(RotationFromVector(truth.segment<3>(3)), 1e-9));
  // Given in the representation nearest the latest input (angle may exceed pi).
  const Eigen::Vector3d latest = state_at(4 * dt).segment<3>(3);
  EXPECT_LT((prediction.segment<3>(3) - latest).norm(), 0.11);
  EXPECT_LT((prediction.head<3>() - truth.head<3>()).norm(), 1e-9);
  EXPECT_NEAR(prediction(10), truth(10), 1e-9);

  // Without the unwrapping the fit sees a jump and predicts a wrong rotation.
  PolynomialPredictorOptions naive_options = options;
  naive_options.rotation_vector_offsets.clear();
  PolynomialPredictor naive(naive_options);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(naive.Add(k * dt, state_at(k * dt)).ok());
  ASSERT_TRUE(naive.Predict(5 * dt, &prediction));
  EXPECT_FALSE(RotationFromVector(prediction.segment<3>(3))
                   .isApprox(RotationFromVector(truth.segment<3>(3)), 1e-3));
}

TEST(TemporalModelTest, Names) {
  for (TemporalModel model :
       {TemporalModel::kNone, TemporalModel::kLinear, TemporalModel::kQuadratic}) {
    TemporalModel parsed;
    ASSERT_TRUE(TemporalModelFromName(TemporalModelName(model), &parsed));
    EXPECT_EQ(parsed, model);
  }
  TemporalModel parsed;
  EXPECT_FALSE(TemporalModelFromName("cubic", &parsed));
  EXPECT_EQ(TemporalModelOrder(TemporalModel::kNone), -1);
  EXPECT_EQ(TemporalModelOrder(TemporalModel::kLinear), 1);
  EXPECT_EQ(TemporalModelOrder(TemporalModel::kQuadratic), 2);
}

}  // namespace
}  // namespace mocap
