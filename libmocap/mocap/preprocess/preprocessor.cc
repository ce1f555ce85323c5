#include "mocap/preprocess/preprocessor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <glog/logging.h>

#include "mocap/geometry/depth_normals.h"

namespace mocap {

Status PreprocessOptions::Validate() const {
  if (!(min_depth_m >= 0.0 && max_depth_m > min_depth_m)) {
    return Status::Error("preprocess: need 0 <= min_depth_m < max_depth_m");
  }
  MOCAP_RETURN_IF_ERROR(temporal.Validate());
  if (!(background_margin_m >= 0.0) || !(background_margin_sigmas >= 0.0)) {
    return Status::Error("preprocess: background margins must be >= 0");
  }
  if (!(floor_margin_m >= 0.0)) return Status::Error("preprocess: floor_margin_m must be >= 0");
  if (floor == FloorSource::kFit) {
    MOCAP_RETURN_IF_ERROR(floor_fit.Validate());
  }
  if (!(max_depth_jump_m > 0.0) || !(max_depth_jump_relative >= 0.0)) {
    return Status::Error("preprocess: max_depth_jump_m must be > 0");
  }
  if (min_component_pixels < 1 ||
      !(min_component_fraction >= 0.0 && min_component_fraction <= 1.0) ||
      !(max_component_distance_m >= 0.0)) {
    return Status::Error("preprocess: bad component options");
  }
  if (normal_smoothing_radius < 0 || normal_radius < 1 || !(normal_max_depth_jump_m > 0.0)) {
    return Status::Error(
        "preprocess: need normal_smoothing_radius >= 0, normal_radius >= 1, jump > 0");
  }
  if (!(max_normal_angle_deg >= 0.0 && max_normal_angle_deg <= 180.0)) {
    return Status::Error("preprocess: max_normal_angle_deg must be in [0, 180]");
  }
  if (point_stride < 1) return Status::Error("preprocess: point_stride must be >= 1");
  return Status::Ok();
}

namespace {

// The first multiple of step at or after value (value >= 0).
int AlignUp(int value, int step) { return (value + step - 1) / step * step; }

}  // namespace

Eigen::AlignedBox2i PixelBoundsOfPoints(const CameraIntrinsics& intrinsics,
                                        const Eigen::Ref<const Eigen::Matrix3Xd>& points_in_camera,
                                        double margin_m) {
  CHECK_GE(margin_m, 0.0);
  const Eigen::AlignedBox2i image(Eigen::Vector2i(0, 0),
                                  Eigen::Vector2i(intrinsics.width - 1, intrinsics.height - 1));
  if (points_in_camera.cols() == 0) return Eigen::AlignedBox2i();
  const double near = points_in_camera.row(2).minCoeff() - margin_m;
  if (!(near > 0.1)) return image;
  // Normalised image coordinates (x / z, y / z).
  Eigen::AlignedBox2d normalised;
  for (int i = 0; i < points_in_camera.cols(); ++i) {
    const Eigen::Vector3d& p = points_in_camera.col(i);
    normalised.extend(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  }
  // A point p + d with |d| <= margin: its x / z differs from p's by at most
  // margin (1 + |x / z|) / (z - margin).
  const Eigen::Vector2d reach =
      (margin_m / near) *
      (Eigen::Vector2d::Ones().array() +
       normalised.min().cwiseAbs().cwiseMax(normalised.max().cwiseAbs()).array())
          .matrix();
  normalised.min() -= reach;
  normalised.max() += reach;
  Eigen::AlignedBox2d pixels;
  auto extend = [&](const Eigen::Vector2d& n) {
    const Eigen::Vector2d d = intrinsics.HasDistortion() ? intrinsics.Distort(n) : n;
    pixels.extend(Eigen::Vector2d(intrinsics.fx * d.x() + intrinsics.cx,
                                  intrinsics.fy * d.y() + intrinsics.cy));
  };
  if (intrinsics.HasDistortion()) {
    // The distorted rectangle's bounds, sampled along its edges, and a pixel more.
    const int kSamples = 16;
    for (int i = 0; i <= kSamples; ++i) {
      const double t = static_cast<double>(i) / kSamples;
      const Eigen::Vector2d a = normalised.min(), b = normalised.max();
      extend({a.x() + t * (b.x() - a.x()), a.y()});
      extend({a.x() + t * (b.x() - a.x()), b.y()});
      extend({a.x(), a.y() + t * (b.y() - a.y())});
      extend({b.x(), a.y() + t * (b.y() - a.y())});
    }
    pixels.min().array() -= 1.0;
    pixels.max().array() += 1.0;
  } else {
    extend(normalised.min());
    extend(normalised.max());
  }
  // Pixel centres are at integers: pixel p sees [p - 0.5, p + 0.5).
  const double limit = 1e6;  // far outside any image, inside int
  const Eigen::Vector2d low = (pixels.min().array() + 0.5).floor().max(-limit).min(limit);
  const Eigen::Vector2d high = (pixels.max().array() + 0.5).floor().max(-limit).min(limit);
  return Eigen::AlignedBox2i(low.cast<int>(), high.cast<int>()).intersection(image);
}

int DropFacingAway(double max_angle_deg, std::vector<Eigen::Vector3f>* points,
                   std::vector<Eigen::Vector3f>* normals, std::vector<int32_t>* pixels) {
  CHECK_EQ(points->size(), normals->size());
  if (pixels) CHECK_EQ(points->size(), pixels->size());
  const double min_cos = std::cos(max_angle_deg * M_PI / 180.0);
  size_t kept = 0;
  for (size_t i = 0; i < points->size(); ++i) {
    const Eigen::Vector3f& p = (*points)[i];
    const Eigen::Vector3f& n = (*normals)[i];
    const double distance = p.norm();
    // cos of the angle between n and the direction to the camera, -p / |p|.
    const double cos_angle = distance > 0 ? -n.dot(p) / (distance * n.norm()) : 1.0;
    if (!(cos_angle >= min_cos - 1e-12)) continue;
    (*points)[kept] = p;
    (*normals)[kept] = n;
    if (pixels) (*pixels)[kept] = (*pixels)[i];
    ++kept;
  }
  const int dropped = static_cast<int>(points->size() - kept);
  points->resize(kept);
  normals->resize(kept);
  if (pixels) pixels->resize(kept);
  return dropped;
}

Preprocessor::Preprocessor(const Camera& camera, PreprocessOptions options)
    : camera_(camera), options_(std::move(options)), temporal_filter_(options_.temporal) {
  const Status options_status = options_.Validate();
  CHECK(options_status.ok()) << options_status.message();
  const Status camera_status = camera_.intrinsics.Validate();
  CHECK(camera_status.ok()) << camera_status.message();
  const int width = camera_.intrinsics.width;
  const int height = camera_.intrinsics.height;
  rays_.Resize(width, height, Eigen::Vector2f::Zero());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d p = camera_.intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0);
      rays_(x, y) = Eigen::Vector2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
  }
  if (options_.floor == FloorSource::kExtrinsics) {
    SetFloorPlane(FloorPlaneFromExtrinsics(camera_.world_from_camera));
  }
  stack_.reserve(static_cast<size_t>(width) * height);
  components_.reserve(1024);
}

Status Preprocessor::SetBackground(const FloatImage& background_m) {
  if (background_m.width() != camera_.intrinsics.width ||
      background_m.height() != camera_.intrinsics.height) {
    return Status::Error("preprocess: background is " + std::to_string(background_m.width()) + "x" +
                         std::to_string(background_m.height()) + ", camera " + camera_.name +
                         " is " + std::to_string(camera_.intrinsics.width) + "x" +
                         std::to_string(camera_.intrinsics.height));
  }
  background_ = background_m;
  background_limit_.ResizeKeep(background_.width(), background_.height());
  for (size_t i = 0; i < background_.size(); ++i) {
    const float background = background_.data()[i];
    const double margin =
        std::max(options_.background_margin_m,
                 options_.background_margin_sigmas * KinectAxialNoiseSigma(background));
    background_limit_.data()[i] = background > 0.0f ? static_cast<float>(background - margin)
                                                    : std::numeric_limits<float>::infinity();
  }
  if (options_.floor == FloorSource::kFit) {
    floor_state_ = FloorState::kUnknown;
    TryFitFloor(background_);
  }
  return Status::Ok();
}

void Preprocessor::ClearBackground() {
  background_ = FloatImage();
  background_limit_ = FloatImage();
}

void Preprocessor::SetFloorPlane(const Plane& plane_in_camera) {
  const double norm = plane_in_camera.head<3>().norm();
  CHECK_GT(norm, 0.0);
  floor_plane_ = plane_in_camera / norm;
  floor_state_ = FloorState::kKnown;
}

void Preprocessor::SetExpectedRegion(const Eigen::Vector3d& centre_in_camera, double radius_m) {
  CHECK_GT(radius_m, 0.0);
  has_expected_region_ = true;
  expected_centre_ = centre_in_camera;
  expected_radius_ = radius_m;
}

void Preprocessor::TryFitFloor(const FloatImage& depth_m) {
  Plane plane;
  const Status status = FitFloorPlane(depth_m, camera_.intrinsics, options_.floor_fit, &plane);
  if (status.ok()) {
    SetFloorPlane(plane);
  } else {
    LOG(WARNING) << "camera " << camera_.name << ": " << status.message() << "; no floor removal";
    floor_state_ = FloorState::kUnavailable;
  }
}

Status Preprocessor::Process(const DepthImage& depth_mm, PreprocessedFrame* frame) {
  const int width = camera_.intrinsics.width;
  const int height = camera_.intrinsics.height;
  if (depth_mm.width() != width || depth_mm.height() != height) {
    return Status::Error("preprocess: depth image is " + std::to_string(depth_mm.width()) + "x" +
                         std::to_string(depth_mm.height()) + ", camera " + camera_.name + " is " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  span_ = Span{0, 0, width, height};
  if (!region_.isEmpty()) {
    span_.x0 = std::clamp(region_.min().x(), 0, width);
    span_.y0 = std::clamp(region_.min().y(), 0, height);
    span_.x1 = std::clamp(region_.max().x() + 1, span_.x0, width);
    span_.y1 = std::clamp(region_.max().y() + 1, span_.y0, height);
  }
  // The range check stays a full pass: the terms and checks read the observed depth outside the
  // person too (free space), and a camera without any depth is told from one without a person.
  metres_.ResizeKeep(width, height);
  const float min_z = static_cast<float>(options_.min_depth_m);
  const float max_z = static_cast<float>(options_.max_depth_m);
  int valid = 0;
  for (size_t i = 0; i < depth_mm.size(); ++i) {
    const float z = 0.001f * depth_mm.data()[i];
    const bool in_range = z >= min_z && z <= max_z;
    metres_.data()[i] = in_range ? z : 0.0f;
    valid += in_range;
  }
  if (options_.temporal_denoise) {
    temporal_filter_.Apply(metres_, region_, &frame->depth);
  } else {
    frame->depth = metres_;
  }
  if (options_.floor == FloorSource::kFit && floor_state_ == FloorState::kUnknown) {
    TryFitFloor(frame->depth);
  }

  frame->points.clear();
  frame->point_normals.clear();
  frame->point_pixels.clear();
  frame->num_valid = valid;
  frame->num_candidates = frame->num_foreground = 0;
  frame->num_components = frame->num_kept_components = 0;
  frame->num_without_normal = frame->num_facing_away = 0;

  FindCandidates(frame->depth, frame);
  SelectComponents(frame->depth, frame);
  ComputeNormals(frame->depth, frame);
  return Status::Ok();
}

void Preprocessor::FindCandidates(const FloatImage& depth, PreprocessedFrame* frame) {
  const int width = depth.width();
  const int height = depth.height();
  labels_.ResizeKeep(width, height);  // only the span is read: reset there
  for (int y = span_.y0; y < span_.y1; ++y) {
    std::fill(labels_.row(y) + span_.x0, labels_.row(y) + span_.x1, -1);
  }
  const bool use_background = !background_.empty();
  const bool use_floor = options_.floor != FloorSource::kNone && floor_state_ == FloorState::kKnown;
  const Eigen::Vector3f floor_normal = floor_plane_.head<3>().cast<float>();
  const float floor_offset = static_cast<float>(floor_plane_(3));
  const float floor_margin = static_cast<float>(options_.floor_margin_m);
  int candidates = 0;
  for (int y = span_.y0; y < span_.y1; ++y) {
    for (int x = span_.x0; x < span_.x1; ++x) {
      const float z = depth(x, y);
      if (!(z > 0.0f)) continue;
      if (use_background && z >= background_limit_(x, y)) continue;
      if (use_floor && floor_normal.dot(PointAt(x, y, z)) + floor_offset < floor_margin) continue;
      labels_(x, y) = -2;  // a candidate not yet in a component
      ++candidates;
    }
  }
  frame->num_candidates = candidates;
}

void Preprocessor::SelectComponents(const FloatImage& depth, PreprocessedFrame* frame) {
  const int width = depth.width();
  const int height = depth.height();
  components_.clear();
  const float jump = static_cast<float>(options_.max_depth_jump_m);
  const float jump_relative = static_cast<float>(options_.max_depth_jump_relative);
  const Span span = span_;
  const uint8_t* preferred = nullptr;
  if (preferred_pixels_ != nullptr) {
    CHECK(preferred_pixels_->width() == width && preferred_pixels_->height() == height)
        << "SetPreferredPixels: a mask of another size";
    preferred = preferred_pixels_->data();
  }
  for (int start_y = span.y0; start_y < span.y1; ++start_y) {
    for (int start_x = span.x0; start_x < span.x1; ++start_x) {
      const int start = start_y * width + start_x;
      if (labels_.data()[start] != -2) continue;
      const int id = static_cast<int>(components_.size());
      components_.emplace_back();
      Component& component = components_.back();
      stack_.clear();
      stack_.push_back(start);
      labels_.data()[start] = id;
      while (!stack_.empty()) {
        const int index = stack_.back();
        stack_.pop_back();
        const int x = index % width;
        const int y = index / width;
        const float z = depth.data()[index];
        ++component.pixels;
        if (preferred != nullptr && preferred[index]) ++component.preferred;
        component.sum += PointAt(x, y, z).cast<double>();
        const float max_step = jump + jump_relative * z;
        const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
        for (const auto& n : neighbours) {
          if (n[0] < span.x0 || n[1] < span.y0 || n[0] >= span.x1 || n[1] >= span.y1) continue;
          const int j = n[1] * width + n[0];
          if (labels_.data()[j] != -2 || std::abs(depth.data()[j] - z) >= max_step) continue;
          labels_.data()[j] = id;
          stack_.push_back(j);
        }
      }
    }
  }
  frame->num_components = static_cast<int>(components_.size());

  const double area_scale = static_cast<double>(width) * height / (640.0 * 480.0);
  const int min_pixels =
      std::max(1, static_cast<int>(std::lround(options_.min_component_pixels * area_scale)));
  int main = -1, most_preferred = -1;
  for (int i = 0; i < static_cast<int>(components_.size()); ++i) {
    const Component& c = components_[i];
    if (c.pixels < min_pixels) continue;
    if (has_expected_region_ && (c.sum / c.pixels - expected_centre_).norm() > expected_radius_) {
      continue;
    }
    if (main < 0 || c.pixels > components_[main].pixels) main = i;
    if (c.preferred >= min_pixels &&
        (most_preferred < 0 || c.preferred > components_[most_preferred].preferred)) {
      most_preferred = i;
    }
  }
  if (most_preferred >= 0) main = most_preferred;
  frame->foreground.Resize(width, height, 0);
  if (main < 0) return;
  const Eigen::Vector3d main_centre = components_[main].sum / components_[main].pixels;
  const double min_secondary =
      std::max<double>(min_pixels, options_.min_component_fraction * components_[main].pixels);
  int kept = 0;
  for (int i = 0; i < static_cast<int>(components_.size()); ++i) {
    Component& c = components_[i];
    c.keep = i == main || (c.pixels >= min_secondary && (c.sum / c.pixels - main_centre).norm() <=
                                                            options_.max_component_distance_m);
    kept += c.keep;
  }
  frame->num_kept_components = kept;
  int foreground = 0;
  for (int y = span.y0; y < span.y1; ++y) {
    const int32_t* labels = labels_.row(y);
    uint8_t* out = frame->foreground.row(y);
    for (int x = span.x0; x < span.x1; ++x) {
      const int label = labels[x];
      if (label >= 0 && components_[label].keep) {
        out[x] = 1;
        ++foreground;
      }
    }
  }
  frame->num_foreground = foreground;
}

void Preprocessor::ComputeNormals(const FloatImage& depth, PreprocessedFrame* frame) {
  const int width = depth.width();
  const int height = depth.height();
  const LabelImage& mask = frame->foreground;
  if (frame->num_foreground == 0) return;

  // Smoothed points: the mean of the foreground points of the window that lie at a similar
  // depth. A mean of coplanar points stays on their plane, so planes keep exact normals. Only
  // foreground pixels of pixel_points_ and smoothed_ are written, and only those are read.
  smoothed_.ResizeKeep(width, height);
  pixel_points_.ResizeKeep(width, height);
  // Only the span holds foreground.
  const Span span = span_;
  for (int y = span.y0; y < span.y1; ++y) {
    const uint8_t* mask_row = mask.row(y);
    const float* depth_row = depth.row(y);
    Eigen::Vector3f* points_row = pixel_points_.row(y);
    for (int x = span.x0; x < span.x1; ++x) {
      if (mask_row[x]) points_row[x] = PointAt(x, y, depth_row[x]);
    }
  }
  const int s = options_.normal_smoothing_radius;
  const int r = options_.normal_radius;
  const int point_stride = options_.point_stride;
  // The normals at the point grid read smoothed points at +-r in x or y: all on the grid of
  // pitch gcd(r, stride) (the point grid itself when r is a multiple of the stride; 2 for the
  // tracker's stride 4 and r = 2, a quarter of the pixels).
  const int smooth_stride = std::gcd(r, point_stride);
  const float jump = static_cast<float>(options_.normal_max_depth_jump_m);
  for (int y = AlignUp(span.y0, smooth_stride); y < span.y1; y += smooth_stride) {
    const uint8_t* mask_row = mask.row(y);
    for (int x = AlignUp(span.x0, smooth_stride); x < span.x1; x += smooth_stride) {
      if (!mask_row[x]) continue;
      const float z = depth(x, y);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      int count = 0;
      const int u_begin = std::max(0, x - s), u_end = std::min(width - 1, x + s);
      for (int v = std::max(0, y - s); v <= std::min(height - 1, y + s); ++v) {
        const uint8_t* window_mask = mask.row(v);
        const float* window_depth = depth.row(v);
        const Eigen::Vector3f* window_points = pixel_points_.row(v);
        const int dy = std::abs(v - y);
        for (int u = u_begin; u <= u_end; ++u) {
          if (!window_mask[u]) continue;
          const int steps = std::max(std::abs(u - x), dy);
          if (std::abs(window_depth[u] - z) >= jump * std::max(1, steps)) continue;
          sum += window_points[u];
          ++count;
        }
      }
      smoothed_(x, y) = sum / static_cast<float>(count);  // count >= 1: the pixel itself
    }
  }

  for (int y = AlignUp(span.y0, point_stride); y < span.y1; y += point_stride) {
    for (int x = AlignUp(span.x0, point_stride); x < span.x1; x += point_stride) {
      if (!mask(x, y)) continue;
      // A neighbour is usable when it is foreground at a similar depth.
      auto usable = [&](int u, int v) {
        if (u < 0 || v < 0 || u >= width || v >= height || !mask(u, v)) return false;
        return std::abs(depth(u, v) - depth(x, y)) < jump * r;
      };
      auto smoothed = [&](int u, int v) { return smoothed_(u, v); };
      Eigen::Vector3f normal;
      if (!NormalFromNeighbours(x, y, r, usable, smoothed, &normal)) {
        ++frame->num_without_normal;
        continue;
      }
      frame->points.push_back(PointAt(x, y, depth(x, y)));
      frame->point_normals.push_back(normal);
      frame->point_pixels.push_back(y * width + x);
    }
  }
  frame->num_facing_away = DropFacingAway(options_.max_normal_angle_deg, &frame->points,
                                          &frame->point_normals, &frame->point_pixels);
}

}  // namespace mocap
