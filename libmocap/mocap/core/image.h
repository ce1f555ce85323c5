#pragma once

#include <cstdint>
#include <vector>

#include <glog/logging.h>

namespace mocap {

// A dense row-major image. Resize() keeps the allocation when the size does not grow, so per-frame
// buffers can live in an object and be reused without allocating.
template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, T fill = T()) { Resize(width, height, fill); }

  void Resize(int width, int height, T fill = T()) {
    CHECK_GE(width, 0);
    CHECK_GE(height, 0);
    width_ = width;
    height_ = height;
    data_.assign(static_cast<size_t>(width) * height, fill);
  }
  void Fill(T value) { std::fill(data_.begin(), data_.end(), value); }
  // Resizes leaving the pixels as they are (new ones value-initialised): for per-frame buffers
  // whose every pixel that is read is written first. No work when the size is unchanged.
  void ResizeKeep(int width, int height) {
    CHECK_GE(width, 0);
    CHECK_GE(height, 0);
    width_ = width;
    height_ = height;
    data_.resize(static_cast<size_t>(width) * height);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }
  bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  T& operator()(int x, int y) { return data_[static_cast<size_t>(y) * width_ + x]; }
  const T& operator()(int x, int y) const { return data_[static_cast<size_t>(y) * width_ + x]; }
  T* row(int y) { return data_.data() + static_cast<size_t>(y) * width_; }
  const T* row(int y) const { return data_.data() + static_cast<size_t>(y) * width_; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<T> data_;
};

struct Rgb8 {
  uint8_t r = 0;
  uint8_t g = 0;
  uint8_t b = 0;
};

using DepthImage = Image<uint16_t>;  // millimetres, 0 = no measurement (DESIGN.md §3)
using FloatImage = Image<float>;
using LabelImage = Image<uint8_t>;
using IndexImage = Image<int32_t>;
using ColorImage = Image<Rgb8>;

}  // namespace mocap
