#pragma once

// Point clouds with normals from a depth image, for ICP (icp.h) over the whole view: the person
// and the static scene (floor, walls) both constrain the cameras' relative pose.

#include <Eigen/Core>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

struct DepthCloudOptions {
  // Sample every stride-th pixel in x and y.
  int stride = 2;
  // Depths outside [min_depth_m, max_depth_m] are dropped (the Kinect v1 is reliable to ~4.5 m).
  double min_depth_m = 0.4;
  double max_depth_m = 4.5;
  // Normals from the neighbours at +-normal_radius pixels; a neighbour farther in depth than
  // max_depth_jump_m per pixel of offset is across an edge and the point gets no normal (dropped).
  int normal_radius = 2;
  double max_depth_jump_m = 0.02;

  Status Validate() const;
};

// Camera-frame points and unit normals (oriented towards the camera) of the valid pixels on the
// stride grid. Errors: invalid options, a depth image whose size differs from the intrinsics'.
Status DepthCloud(const FloatImage& depth_m, const CameraIntrinsics& intrinsics,
                  const DepthCloudOptions& options, Eigen::Matrix3Xd* points,
                  Eigen::Matrix3Xd* normals);

}  // namespace mocap
