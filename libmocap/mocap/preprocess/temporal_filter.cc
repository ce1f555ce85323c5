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
  Apply(depth, Eigen::AlignedBox2i(), filtered);
}

void TemporalFilter::Apply(const FloatImage& depth, const Eigen::AlignedBox2i& region,
                           FloatImage* filtered) {
  CHECK(filtered != &depth);
  const int width = depth.width();
  const int height = depth.height();
  if (filtered->width() != width || filtered->height() != height) filtered->Resize(width, height);
  const bool fresh = mean_.width() != width || mean_.height() != height;
  if (fresh) {
    mean_.Resize(width, height, 0.0f);
    count_.Resize(width, height, 0);
  }
  int x0 = 0, y0 = 0, x1 = width - 1, y1 = height - 1;
  if (!region.isEmpty()) {
    x0 = std::max(x0, region.min().x());
    y0 = std::max(y0, region.min().y());
    x1 = std::min(x1, region.max().x());
    y1 = std::min(y1, region.max().y());
  }
  const float* in = depth.data();
  float* out = filtered->data();
  const size_t w = static_cast<size_t>(width);
  if (x0 > x1 || y0 > y1) {
    PassSpan(in, 0, depth.size(), out);
    return;
  }
  PassSpan(in, 0, y0 * w, out);
  for (int y = y0; y <= y1; ++y) {
    const size_t row = y * w;
    PassSpan(in, row, row + x0, out);
    FilterSpan(in, row + x0, row + x1 + 1, out);
    PassSpan(in, row + x1 + 1, row + w, out);
  }
  PassSpan(in, (y1 + 1) * w, depth.size(), out);
}

void TemporalFilter::PassSpan(const float* in, size_t begin, size_t end, float* out) {
  if (begin >= end) return;
  std::copy(in + begin, in + end, out + begin);
  std::fill(count_.data() + begin, count_.data() + end, uint16_t{0});
}

void TemporalFilter::FilterSpan(const float* in, size_t begin, size_t end, float* out) {
  const uint16_t max_frames = static_cast<uint16_t>(options_.max_frames);
  float* mean = mean_.data();
  uint16_t* count = count_.data();
  for (size_t i = begin; i < end; ++i) {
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
