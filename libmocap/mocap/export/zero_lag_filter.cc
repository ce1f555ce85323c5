#include "mocap/export/zero_lag_filter.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "mocap/io/csv.h"

namespace mocap {
namespace {

// One forward pass of the biquad (transposed direct form II), started in the steady state of
// the first sample.
void Pass(const BiquadCoefficients& c, std::vector<double>* x) {
  if (x->empty()) return;
  const double x0 = (*x)[0];
  double z1 = (1.0 - c.b0) * x0;
  double z2 = (c.b2 - c.a2) * x0;
  for (double& v : *x) {
    const double in = v;
    const double out = c.b0 * in + z1;
    z1 = c.b1 * in - c.a1 * out + z2;
    z2 = c.b2 * in - c.a2 * out;
    v = out;
  }
}

}  // namespace

Status ZeroLagFilterOptions::Validate() const {
  if (!std::isfinite(rate_hz) || rate_hz <= 0) {
    return Status::Error("the frame rate must be positive to filter");
  }
  if (!std::isfinite(cutoff_hz) || cutoff_hz <= 0 || cutoff_hz >= rate_hz / 2) {
    return Status::Error("the cut-off " + FormatDouble(cutoff_hz) +
                         " Hz must lie between 0 and half the frame rate (" +
                         FormatDouble(rate_hz / 2) + " Hz)");
  }
  return Status::Ok();
}

Status ParseFilterSpec(const std::string& text, double* cutoff_hz) {
  const std::string prefix = "butterworth:";
  double value = 0;
  if (text.compare(0, prefix.size(), prefix) != 0 ||
      !ParseDouble(text.substr(prefix.size()), &value) || !(value > 0)) {
    return Status::Error(
        "expected butterworth:HZ with a positive cut-off in Hz, e.g. "
        "butterworth:6");
  }
  *cutoff_hz = value;
  return Status::Ok();
}

BiquadCoefficients ButterworthLowPass(double cutoff_hz, double rate_hz) {
  const double k = std::tan(M_PI * cutoff_hz / rate_hz);  // pre-warped analogue cut-off
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  BiquadCoefficients c;
  c.b0 = k * k * norm;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (k * k - 1.0) * norm;
  c.a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  return c;
}

Eigen::VectorXd ZeroLagLowPass(const Eigen::VectorXd& signal, const ZeroLagFilterOptions& options) {
  CHECK(options.Validate().ok()) << options.Validate().message();
  const int n = static_cast<int>(signal.size());
  if (n < 2) return signal;
  const int pad =
      std::max(6, static_cast<int>(std::lround(3.0 * options.rate_hz / options.cutoff_hz)));
  // Point reflection about each end, repeated while the run is shorter than the padding (a
  // straight line continues as itself).
  std::vector<double> x(signal.data(), signal.data() + n);
  int added = 0;
  while (added < pad) {
    const int m = static_cast<int>(x.size());
    const int k_max = std::min(m - 1, pad - added);
    std::vector<double> front, back;
    for (int k = k_max; k >= 1; --k) front.push_back(2.0 * x[0] - x[k]);
    for (int k = 1; k <= k_max; ++k) back.push_back(2.0 * x[m - 1] - x[m - 1 - k]);
    x.insert(x.begin(), front.begin(), front.end());
    x.insert(x.end(), back.begin(), back.end());
    added += k_max;
  }
  const BiquadCoefficients c = ButterworthLowPass(options.cutoff_hz, options.rate_hz);
  Pass(c, &x);
  std::reverse(x.begin(), x.end());
  Pass(c, &x);
  std::reverse(x.begin(), x.end());
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) out[i] = x[pad + i];
  return out;
}

void ZeroLagLowPassRows(const std::vector<int>& frames, const ZeroLagFilterOptions& options,
                        std::vector<Eigen::VectorXd>* rows) {
  CHECK_EQ(frames.size(), rows->size());
  if (rows->empty()) return;
  const Eigen::Index width = rows->front().size();
  size_t begin = 0;
  while (begin < rows->size()) {
    size_t end = begin + 1;
    while (end < rows->size() && frames[end] == frames[end - 1] + 1) ++end;
    const int n = static_cast<int>(end - begin);
    for (Eigen::Index c = 0; c < width; ++c) {
      Eigen::VectorXd column(n);
      for (int i = 0; i < n; ++i) column[i] = (*rows)[begin + i][c];
      const Eigen::VectorXd filtered = ZeroLagLowPass(column, options);
      for (int i = 0; i < n; ++i) (*rows)[begin + i][c] = filtered[i];
    }
    begin = end;
  }
}

}  // namespace mocap
