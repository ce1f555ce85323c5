#include "mocap/preprocess/temporal_filter.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mocap {

Status TemporalFilterOptions::Validate() const {
  if (!(min_threshold_m >= 0.0) || !(sigma_factor >= 0.0)) {
    return Status::Error("temporal filter thresholds must be >= 0");
  }
  if (max_frames < 1 || max_frames > 65535) {
    return Status::Error("temporal filter max_frames must be in 1..65535, got " +
                         std::to_string(max_frames));
  }
  return Status::Ok();
}

TemporalFilter::TemporalFilter(TemporalFilterOptions options) : options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
  inverse_count_.resize(options_.max_frames + 1, 0.0f);
  for (int c = 1; c <= options_.max_frames; ++c) inverse_count_[c] = 1.0f / static_cast<float>(c);
}

void TemporalFilter::Reset() {
  mean_ = FloatImage();
  count_ = Image<uint16_t>();
}

void TemporalFilter::Apply(const FloatImage& depth, FloatImage* filtered) {
  CHECK(filtered != &depth);
  const int width = depth.width();
  const int height = depth.height();
  if (filtered->width() != width || filtered->height() != height) filtered->Resize(width, height);
  const bool fresh = mean_.width() != width || mean_.height() != height;
  if (fresh) {
    mean_.Resize(width, height, 0.0f);
    count_.Resize(width, height, 0);
  }
  const uint16_t max_frames = static_cast<uint16_t>(options_.max_frames);
  const size_t n = depth.size();
  const float* in = depth.data();
  float* mean = mean_.data();
  uint16_t* count = count_.data();
  float* out = filtered->data();
  for (size_t i = 0; i < n; ++i) {
    const float z = in[i];
    if (!(z > 0.0f)) {
      mean[i] = 0.0f;
      count[i] = 0;
      out[i] = 0.0f;
      continue;
    }
    if (count[i] > 0) {
      const double threshold =
          std::max(options_.min_threshold_m, options_.sigma_factor * KinectAxialNoiseSigma(z));
      if (std::abs(z - mean[i]) < threshold) {
        const uint16_t c = std::min<uint16_t>(count[i] + 1, max_frames);
        mean[i] += (z - mean[i]) * inverse_count_[c];
        count[i] = c;
        out[i] = mean[i];
        continue;
      }
    }
    // First sight, or the surface moved: start again from this measurement.
    mean[i] = z;
    count[i] = 1;
    out[i] = z;
  }
}

}  // namespace mocap
