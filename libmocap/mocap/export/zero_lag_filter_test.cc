#include "mocap/export/zero_lag_filter.h"

#include <cmath>
#include <complex>
#include <random>

#include <gtest/gtest.h>

namespace mocap {
namespace {

Eigen::VectorXd Sine(int n, double rate, double hz, double amplitude, double phase = 0.3) {
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = amplitude * std::sin(2 * M_PI * hz * i / rate + phase);
  return x;
}

double Rms(const Eigen::VectorXd& x) { return std::sqrt(x.squaredNorm() / x.size()); }

TEST(ZeroLagFilter, BiquadIsTheButterworthResponse) {
  // |H|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^4) for the bilinear Butterworth.
  const double rate = 30, cutoff = 6;
  const BiquadCoefficients c = ButterworthLowPass(cutoff, rate);
  for (double f : {0.0, 1.0, 3.0, 6.0, 9.0, 12.0, 14.0}) {
    const std::complex<double> z = std::polar(1.0, -2 * M_PI * f / rate);  // z^-1
    const std::complex<double> h =
        (c.b0 + c.b1 * z + c.b2 * z * z) / (1.0 + c.a1 * z + c.a2 * z * z);
    const double ratio = std::tan(M_PI * f / rate) / std::tan(M_PI * cutoff / rate);
    EXPECT_NEAR(std::norm(h), 1.0 / (1.0 + std::pow(ratio, 4)), 1e-12) << f << " Hz";
  }
}

TEST(ZeroLagFilter, SlowSinePassesWithoutLagOrLoss) {
  ZeroLagFilterOptions options;  // 6 Hz at 30 fps
  const Eigen::VectorXd x = Sine(300, 30, 1.0, 0.2);
  const Eigen::VectorXd y = ZeroLagLowPass(x, options);
  // Amplitude: the two passes give |H(1 Hz)|^2 = 0.9992 (< 1 % change).
  const Eigen::VectorXd middle_x = x.segment(30, 240), middle_y = y.segment(30, 240);
  const double gain = Rms(middle_y) / Rms(middle_x);
  EXPECT_NEAR(gain, 1.0, 0.01);
  EXPECT_LT(gain, 1.0);
  // No phase lag: a lag of one sample alone would leave 2 pi 1 Hz / 30 Hz * 0.2 = 0.042 here.
  EXPECT_LT((middle_y - middle_x).cwiseAbs().maxCoeff(), 0.01 * 0.2);
  // The padded ends stay close too.
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 0.02 * 0.2);
  // The same signal through one forward pass alone lags (the reason for forward-backward).
  const BiquadCoefficients c = ButterworthLowPass(6, 30);
  Eigen::VectorXd forward = x;
  double x1 = x[0], x2 = x[0], y1 = x[0], y2 = x[0];
  for (int i = 0; i < x.size(); ++i) {
    const double v = c.b0 * x[i] + c.b1 * x1 + c.b2 * x2 - c.a1 * y1 - c.a2 * y2;
    x2 = x1, x1 = x[i], y2 = y1, y1 = v;
    forward[i] = v;
  }
  EXPECT_GT((forward.segment(30, 240) - middle_x).cwiseAbs().maxCoeff(), 0.03);
}

TEST(ZeroLagFilter, FastSineAndNoiseAreAttenuated) {
  ZeroLagFilterOptions options;
  const Eigen::VectorXd fast = Sine(300, 30, 12.0, 0.05);
  const Eigen::VectorXd y = ZeroLagLowPass(fast, options);
  EXPECT_LT(Rms(y.segment(30, 240)), Rms(fast) / 100);  // |H(12 Hz)|^2 = 0.0031

  std::mt19937 random(4);
  std::normal_distribution<double> noise(0.0, 0.01);
  const Eigen::VectorXd clean = Sine(600, 30, 0.5, 0.3);
  Eigen::VectorXd noisy = clean;
  for (int i = 0; i < noisy.size(); ++i) noisy[i] += noise(random);
  options.cutoff_hz = 3;
  const Eigen::VectorXd smoothed = ZeroLagLowPass(noisy, options);
  // White noise keeps the share of its power inside the noise bandwidth of |H|^4 (0.83 x 3 Hz of
  // the 15 Hz band): its RMS falls to about 0.41.
  EXPECT_LT(Rms(smoothed - clean), 0.5 * Rms(noisy - clean));
}

TEST(ZeroLagFilter, ConstantsAndRampsPassExactlyEvenAtTheEnds) {
  ZeroLagFilterOptions options;
  options.cutoff_hz = 2;
  Eigen::VectorXd ramp(50), constant = Eigen::VectorXd::Constant(50, 1.25);
  for (int i = 0; i < 50; ++i) ramp[i] = 0.3 - 0.02 * i;
  EXPECT_LT((ZeroLagLowPass(constant, options) - constant).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((ZeroLagLowPass(ramp, options) - ramp).cwiseAbs().maxCoeff(), 1e-5 * 0.02);
  // Very short signals (shorter than the padding) are still handled.
  Eigen::VectorXd two(2);
  two << 1.0, 2.0;
  EXPECT_LT((ZeroLagLowPass(two, options) - two).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(ZeroLagFilter, RunsOfFramesAreFilteredApart) {
  ZeroLagFilterOptions options;
  std::vector<int> frames;
  std::vector<Eigen::VectorXd> rows;
  for (int f = 0; f < 10; ++f) frames.push_back(f), rows.push_back(Eigen::Vector2d(0, 5));
  for (int f = 20; f < 30; ++f) frames.push_back(f), rows.push_back(Eigen::Vector2d(1, -5));
  ZeroLagLowPassRows(frames, options, &rows);
  for (size_t i = 0; i < rows.size(); ++i) {
    const Eigen::Vector2d expected = i < 10 ? Eigen::Vector2d(0, 5) : Eigen::Vector2d(1, -5);
    EXPECT_LT((rows[i] - expected).cwiseAbs().maxCoeff(), 1e-12) << i;  // the step is not smeared
  }
}

TEST(ZeroLagFilter, OptionsAndSpecs) {
  ZeroLagFilterOptions options;
  options.cutoff_hz = 15;  // the Nyquist frequency at 30 fps
  EXPECT_EQ(options.Validate().message(),
            "the cut-off 15 Hz must lie between 0 and half the frame rate (15 Hz)");
  options.cutoff_hz = 14.9;
  EXPECT_TRUE(options.Validate().ok());
  double hz = 0;
  EXPECT_TRUE(ParseFilterSpec("butterworth:6", &hz).ok());
  EXPECT_EQ(hz, 6);
  EXPECT_TRUE(ParseFilterSpec("butterworth:2.5", &hz).ok());
  EXPECT_EQ(hz, 2.5);
  for (const char* bad : {"butterworth", "butterworth:", "butterworth:-1", "butterworth:x",
                          "gauss:3", "butterworth:0"}) {
    EXPECT_FALSE(ParseFilterSpec(bad, &hz).ok()) << bad;
  }
}

}  // namespace
}  // namespace mocap
