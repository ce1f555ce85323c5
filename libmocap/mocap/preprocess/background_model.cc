#include "mocap/preprocess/background_model.h"

#include <algorithm>
#include <functional>

#include <glog/logging.h>

namespace mocap {

Status BackgroundModelOptions::Validate() const {
  if (max_frames < 1) return Status::Error("background max_frames must be >= 1");
  if (min_support < 1) return Status::Error("background min_support must be >= 1");
  if (!(tolerance_m >= 0.0) || !(relative_tolerance >= 0.0)) {
    return Status::Error("background tolerances must be >= 0");
  }
  return Status::Ok();
}

BackgroundModel::BackgroundModel(BackgroundModelOptions options) : options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

Status BackgroundModel::AddFrame(const DepthImage& depth_mm) {
  if (depth_mm.empty()) return Status::Error("background: empty depth image");
  if (num_frames_ == 0) {
    width_ = depth_mm.width();
    height_ = depth_mm.height();
    frames_.reserve(static_cast<size_t>(options_.max_frames) * depth_mm.size());
  } else if (depth_mm.width() != width_ || depth_mm.height() != height_) {
    return Status::Error("background: depth image is " + std::to_string(depth_mm.width()) + "x" +
                         std::to_string(depth_mm.height()) + ", earlier frames were " +
                         std::to_string(width_) + "x" + std::to_string(height_));
  }
  if (num_frames_ >= options_.max_frames) return Status::Ok();
  frames_.insert(frames_.end(), depth_mm.data(), depth_mm.data() + depth_mm.size());
  ++num_frames_;
  return Status::Ok();
}

void BackgroundModel::Build(FloatImage* background_m) const {
  if (num_frames_ == 0) {
    *background_m = FloatImage();
    return;
  }
  background_m->Resize(width_, height_, 0.0f);
  const size_t pixels = static_cast<size_t>(width_) * height_;
  const int support = std::min(options_.min_support, num_frames_);
  std::vector<uint16_t> samples(num_frames_);  // one buffer for every pixel
  float* out = background_m->data();
  for (size_t p = 0; p < pixels; ++p) {
    int n = 0;
    for (int f = 0; f < num_frames_; ++f) {
      const uint16_t z = frames_[f * pixels + p];
      if (z != 0) samples[n++] = z;
    }
    if (n < support) continue;
    std::sort(samples.begin(), samples.begin() + n, std::greater<uint16_t>());
    // The farthest sample with `support` samples at most a tolerance nearer than it.
    for (int i = 0; i + support <= n; ++i) {
      const double far_mm = samples[i];
      const double tolerance_mm =
          1000.0 * options_.tolerance_m + options_.relative_tolerance * far_mm;
      int j = i + 1;
      double sum = far_mm;
      while (j < n && far_mm - samples[j] <= tolerance_mm) sum += samples[j++];
      if (j - i >= support) {
        out[p] = static_cast<float>(0.001 * sum / (j - i));
        break;
      }
    }
  }
}

}  // namespace mocap
