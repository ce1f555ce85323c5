#include "mocap/energy/rgb_term.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace mocap {
namespace {

static_assert(sizeof(Rgb8) == 3, "Rgb8 must be packed to wrap it as CV_8UC3");

void ToGray(const ColorImage& image, cv::Mat* gray) {
  // cv::Mat does not write through a const wrapper; cvtColor only reads it.
  const cv::Mat rgb(image.height(), image.width(), CV_8UC3,
                    const_cast<Rgb8*>(image.data()));
  cv::cvtColor(rgb, *gray, cv::COLOR_RGB2GRAY);
}

// d pixel / d point_in_camera (2 x 3) of CameraIntrinsics::Project, distortion included.
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const CameraIntrinsics& intrinsics,
                                               const Eigen::Vector3d& p) {
  const double inverse_z = 1.0 / p.z();
  const double x = p.x() * inverse_z, y = p.y() * inverse_z;
  Eigen::Matrix<double, 2, 3> normalized;  // d (x, y) / d p
  normalized << inverse_z, 0, -x * inverse_z, 0, inverse_z, -y * inverse_z;
  Eigen::Matrix2d distortion = Eigen::Matrix2d::Identity();
  if (intrinsics.HasDistortion()) {
    const double k1 = intrinsics.distortion[0], k2 = intrinsics.distortion[1],
                 p1 = intrinsics.distortion[2], p2 = intrinsics.distortion[3],
                 k3 = intrinsics.distortion[4];
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double radial_d = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d r2
    distortion(0, 0) = radial + 2.0 * x * x * radial_d + 2.0 * p1 * y + 6.0 * p2 * x;
    distortion(0, 1) = 2.0 * x * y * radial_d + 2.0 * p1 * x + 2.0 * p2 * y;
    distortion(1, 0) = 2.0 * x * y * radial_d + 2.0 * p1 * x + 2.0 * p2 * y;
    distortion(1, 1) = radial + 2.0 * y * y * radial_d + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  Eigen::Matrix2d focal = Eigen::Matrix2d::Zero();
  focal(0, 0) = intrinsics.fx;
  focal(1, 1) = intrinsics.fy;
  return focal * distortion * normalized;
}

}  // namespace

Status RgbTermOptions::Validate() const {
  if (max_features <= 0) return Status::Error("rgb term: max_features must be positive");
  if (!(quality_level > 0 && quality_level < 1)) {
    return Status::Error("rgb term: quality_level must be in (0, 1)");
  }
  if (!(min_distance_px >= 0) || !std::isfinite(min_distance_px)) {
    return Status::Error("rgb term: min_distance_px must be >= 0");
  }
  if (mask_erosion_px < 0) return Status::Error("rgb term: mask_erosion_px must be >= 0");
  if (lk_window_px < 3 || lk_window_px % 2 == 0) {
    return Status::Error("rgb term: lk_window_px must be odd and >= 3");
  }
  if (lk_levels < 0) return Status::Error("rgb term: lk_levels must be >= 0");
  if (!(max_forward_backward_px > 0) || !std::isfinite(max_forward_backward_px)) {
    return Status::Error("rgb term: max_forward_backward_px must be positive");
  }
  return Status::Ok();
}

void TrackFeatures(const ColorImage& previous, const ColorImage& current, const LabelImage& mask,
                   const RgbTermOptions& options, std::vector<TrackedFeature>* features) {
  features->clear();
  CHECK_EQ(previous.width(), current.width());
  CHECK_EQ(previous.height(), current.height());
  if (previous.empty()) return;
  cv::Mat previous_gray, current_gray;
  ToGray(previous, &previous_gray);
  ToGray(current, &current_gray);
  cv::Mat cv_mask;
  if (!mask.empty()) {
    CHECK_EQ(mask.width(), previous.width());
    CHECK_EQ(mask.height(), previous.height());
    cv_mask = cv::Mat(mask.height(), mask.width(), CV_8UC1, const_cast<uint8_t*>(mask.data()));
  }
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(previous_gray, corners, options.max_features, options.quality_level,
                          options.min_distance_px, cv_mask);
  if (corners.empty()) return;
  const cv::Size window(options.lk_window_px, options.lk_window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> forward, backward;
  std::vector<uint8_t> forward_ok, backward_ok;
  std::vector<float> errors;
  cv::calcOpticalFlowPyrLK(previous_gray, current_gray, corners, forward, forward_ok, errors,
                           window, options.lk_levels, criteria);
  cv::calcOpticalFlowPyrLK(current_gray, previous_gray, forward, backward, backward_ok, errors,
                           window, options.lk_levels, criteria);
  const float max_error2 =
      static_cast<float>(options.max_forward_backward_px * options.max_forward_backward_px);
  const float width = static_cast<float>(previous.width()),
              height = static_cast<float>(previous.height());
  for (size_t i = 0; i < corners.size(); ++i) {
    if (!forward_ok[i] || !backward_ok[i]) continue;
    const cv::Point2f difference = backward[i] - corners[i];
    if (!(difference.dot(difference) <= max_error2)) continue;
    const cv::Point2f& end = forward[i];
    if (!(end.x >= -0.5f && end.y >= -0.5f && end.x < width - 0.5f && end.y < height - 0.5f)) {
      continue;
    }
    TrackedFeature feature;
    feature.previous = Eigen::Vector2f(corners[i].x, corners[i].y);
    feature.current = Eigen::Vector2f(end.x, end.y);
    features->push_back(feature);
  }
}

RgbTerm::RgbTerm(RgbTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

Status RgbTerm::BeginFrame(const EnergyContext& context) {
  features_.clear();
  const int size = context.layout.size();
  row_.assign(size, 0.0);
  values_.assign(size, 0.0);
  indices_.assign(size, 0);
  CHECK(context.body != nullptr);
  const int num_triangles = context.body->num_triangles();
  for (int c = 0; c < static_cast<int>(context.cameras.size()); ++c) {
    const CameraData& camera = context.cameras[c];
    if (camera.color == nullptr || camera.previous_color == nullptr ||
        camera.previous_maps == nullptr) {
      continue;
    }
    const int width = camera.camera.intrinsics.width, height = camera.camera.intrinsics.height;
    const std::string where = name() + " term: camera " + std::to_string(c) + ": ";
    if (camera.color->width() != width || camera.color->height() != height ||
        camera.previous_color->width() != width || camera.previous_color->height() != height) {
      return Status::Error(where + "colour image size differs from the camera's " +
                           std::to_string(width) + "x" + std::to_string(height));
    }
    const RenderMaps& maps = *camera.previous_maps;
    if (maps.triangle.width() != width || maps.triangle.height() != height ||
        maps.barycentric.width() != width || maps.barycentric.height() != height) {
      return Status::Error(where + "previous maps' size differs from the camera's " +
                           std::to_string(width) + "x" + std::to_string(height));
    }
    // Features only where the previous render saw the body, eroded away from its outline.
    mask_.Resize(width, height, 0);
    for (int y = 0; y < height; ++y) {
      const int32_t* triangle_row = maps.triangle.row(y);
      uint8_t* mask_row = mask_.row(y);
      for (int x = 0; x < width; ++x) {
        mask_row[x] = triangle_row[x] >= 0 && triangle_row[x] < num_triangles ? 255 : 0;
      }
    }
    if (options_.mask_erosion_px > 0) {
      cv::Mat cv_mask(height, width, CV_8UC1, mask_.data());
      const int side = 2 * options_.mask_erosion_px + 1;
      cv::erode(cv_mask, cv_mask,
                cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)));
    }
    TrackFeatures(*camera.previous_color, *camera.color, mask_, options_, &tracked_);
    for (const TrackedFeature& tracked : tracked_) {
      // goodFeaturesToTrack returns whole pixels, where the maps hold the surface point exactly.
      const int x = static_cast<int>(std::lround(tracked.previous.x()));
      const int y = static_cast<int>(std::lround(tracked.previous.y()));
      if (!maps.triangle.Contains(x, y)) continue;
      const int triangle = maps.triangle(x, y);
      if (triangle < 0 || triangle >= num_triangles) continue;
      const Eigen::Vector2f& uv = maps.barycentric(x, y);
      Feature feature;
      feature.target = tracked.current.cast<double>();
      feature.previous = tracked.previous.cast<double>();
      feature.camera = c;
      for (int k = 0; k < 3; ++k) feature.vertices[k] = context.body->triangles(k, triangle);
      feature.barycentric[0] = 1.0 - uv.x() - uv.y();
      feature.barycentric[1] = uv.x();
      feature.barycentric[2] = uv.y();
      features_.push_back(feature);
    }
  }
  return Status::Ok();
}

void RgbTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  const int size = context.layout.size();
  CHECK_EQ(system->size(), size);
  if (static_cast<int>(row_.size()) != size) {
    row_.assign(size, 0.0);
    values_.assign(size, 0.0);
    indices_.assign(size, 0);
  }
  PointJacobian world_jacobian;
  const double weight = this->weight();
  for (const Feature& feature : features_) {
    const CameraData& camera = context.cameras[feature.camera];
    const CameraIntrinsics& intrinsics = camera.camera.intrinsics;
    Eigen::Vector3d world = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      world += feature.barycentric[k] * context.vertices.col(feature.vertices[k]);
    }
    const Eigen::Vector3d in_camera = camera.transform.Apply(world);
    Eigen::Vector2d pixel;
    // Behind the camera at this state: no defined residual (the step will be rejected anyway).
    if (!intrinsics.Project(in_camera, &pixel)) continue;
    const Eigen::Vector2d residual = pixel - feature.target;
    if (system->cost_only) {
      system->AddResidual(residual.x(), weight, nullptr, nullptr, 0);
      system->AddResidual(residual.y(), weight, nullptr, nullptr, 0);
      continue;
    }
    SurfacePointJacobian(*context.body, context.posed, feature.vertices, feature.barycentric, 3,
                         &world_jacobian);
    const Eigen::Matrix<double, 2, 3> projection = ProjectionJacobian(intrinsics, in_camera);
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector3d a = projection.row(axis).transpose();
      CameraPointRow(camera.transform, a, world, world_jacobian, row_.data());
      system->AddDenseResidual(residual[axis], weight, row_.data(), indices_.data(),
                               values_.data());
    }
  }
}

}  // namespace mocap
