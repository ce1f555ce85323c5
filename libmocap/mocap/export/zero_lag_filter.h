#pragma once

// Zero-lag low-pass smoothing for exports (mocap-export --filter butterworth:HZ;
// docs/outputs.md, "Smoothing"). Never applied to a result folder itself.
//
// A 2nd-order Butterworth low-pass (bilinear transform, pre-warped so the -3 dB point of one pass
// is at the cut-off) run forward and then backward: zero phase, 4th-order roll-off, -6 dB at the
// cut-off. Each end is padded by point reflection about the end sample (x[-k] = 2 x[0] - x[k]) for
// max(6, round(3 rate / cutoff)) samples (repeated while the signal is shorter than that), and
// each pass starts in the steady state of its first (padded) sample, so a constant or a straight
// line passes through (to 1e-5 of its step per sample), ends included. Signals are filtered per run
// of consecutive frame numbers: a gap (skipped frames) is never bridged.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"

namespace mocap {

struct ZeroLagFilterOptions {
  double cutoff_hz = 6.0;  // the usual choice for human movement (Winter)
  double rate_hz = 30.0;   // sample rate of the signal

  // 0 < cutoff < rate / 2 (below the Nyquist frequency), both finite.
  Status Validate() const;
};

// "butterworth:6" -> cutoff 6 Hz. Errors say what is expected.
Status ParseFilterSpec(const std::string& text, double* cutoff_hz);

// y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2].
struct BiquadCoefficients {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};
BiquadCoefficients ButterworthLowPass(double cutoff_hz, double rate_hz);

// One signal, forward and backward, with the padding above. Returns the filtered samples.
Eigen::VectorXd ZeroLagLowPass(const Eigen::VectorXd& signal, const ZeroLagFilterOptions& options);

// Filters every column of `rows` (one row per frame, all of the same width) over each run of
// consecutive `frames`.
void ZeroLagLowPassRows(const std::vector<int>& frames, const ZeroLagFilterOptions& options,
                        std::vector<Eigen::VectorXd>* rows);

}  // namespace mocap
