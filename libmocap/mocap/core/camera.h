#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/status.h"

namespace mocap {

// Pinhole intrinsics with OpenCV's Brown–Conrady distortion (k1, k2, p1, p2, k3). Pixel centres
// are at integer coordinates, as in OpenCV: the image spans [-0.5, width - 0.5].
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 580.0;
  double fy = 580.0;
  double cx = 319.5;
  double cy = 239.5;
  std::array<double, 5> distortion = {0, 0, 0, 0, 0};

  // The Kinect v1 depth camera of DESIGN.md §8: 640x480, f = 580 px, no distortion.
  static CameraIntrinsics KinectV1();

  // Positive size of at most 16384 pixels a side, finite positive focal lengths, finite principal
  // point and distortion; the message names the first problem.
  Status Validate() const;
  bool HasDistortion() const;

  // Projects a point in the camera frame (OpenCV axes) to a pixel. False when the point is not in
  // front of the camera; the pixel may lie outside the image.
  bool Project(const Eigen::Vector3d& point_in_camera, Eigen::Vector2d* pixel) const;

  // The point at depth z (along the optical axis, not the ray) seen through a pixel.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel, double z) const;

  // Normalised image coordinates (x/z, y/z) to distorted ones and back (iteratively).
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;

  // Intrinsics for an image scaled by `factor` (e.g. 0.5 for half resolution).
  CameraIntrinsics Scaled(double factor) const;
};

// A calibrated camera of a rig: intrinsics and pose in the world (DESIGN.md §3 naming).
struct Camera {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();

  Eigen::Isometry3d camera_from_world() const { return world_from_camera.inverse(); }
};

}  // namespace mocap
