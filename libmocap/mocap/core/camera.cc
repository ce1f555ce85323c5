#include "mocap/core/camera.h"

#include <cmath>
#include <sstream>

namespace mocap {

CameraIntrinsics CameraIntrinsics::KinectV1() { return CameraIntrinsics(); }

namespace {
// Every image of a camera is allocated from its size, which comes from files (rig.yaml, .oni).
constexpr int kMaxImageSide = 16384;
}  // namespace

Status CameraIntrinsics::Validate() const {
  std::ostringstream message;
  if (width <= 0 || height <= 0) {
    message << "image size " << width << "x" << height << " is not positive";
  } else if (width > kMaxImageSide || height > kMaxImageSide) {
    message << "image size " << width << "x" << height << " is larger than " << kMaxImageSide
            << " pixels a side";
  } else if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) {
    message << "focal lengths fx=" << fx << ", fy=" << fy << " must be finite and positive";
  } else if (!(std::isfinite(cx) && std::isfinite(cy))) {
    message << "principal point cx=" << cx << ", cy=" << cy << " is not finite";
  } else {
    for (double d : distortion) {
      if (!std::isfinite(d)) {
        message << "distortion coefficients are not finite";
        break;
      }
    }
  }
  if (message.str().empty()) return Status::Ok();
  return Status::Error(message.str());
}

bool CameraIntrinsics::HasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& n) const {
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& distorted) const {
  if (!HasDistortion()) return distorted;
  // Fixed-point iteration as in OpenCV's undistortPoints; converges for Kinect-like lenses.
  Eigen::Vector2d n = distorted;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d error = Distort(n) - distorted;
    n -= error;
    if (error.squaredNorm() < 1e-24) break;
  }
  return n;
}

bool CameraIntrinsics::Project(const Eigen::Vector3d& p, Eigen::Vector2d* pixel) const {
  if (!(p.z() > 1e-9)) return false;
  Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (HasDistortion()) n = Distort(n);
  *pixel = {fx * n.x() + cx, fy * n.y() + cy};
  return true;
}

Eigen::Vector3d CameraIntrinsics::Unproject(const Eigen::Vector2d& pixel, double z) const {
  Eigen::Vector2d n((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  if (HasDistortion()) n = Undistort(n);
  return {n.x() * z, n.y() * z, z};
}

CameraIntrinsics CameraIntrinsics::Scaled(double factor) const {
  CameraIntrinsics s = *this;
  s.width = static_cast<int>(std::lround(width * factor));
  s.height = static_cast<int>(std::lround(height * factor));
  s.fx = fx * factor;
  s.fy = fy * factor;
  // Pixel centres at integers: the continuous image edge -0.5 maps to -0.5.
  s.cx = (cx + 0.5) * factor - 0.5;
  s.cy = (cy + 0.5) * factor - 0.5;
  return s;
}

}  // namespace mocap
