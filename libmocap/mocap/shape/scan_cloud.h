#pragma once

// The fused point cloud of a still subject (docs/shape.md): per camera, the still frames are
// averaged pixel by pixel (temporal denoising: the median's neighbourhood is averaged, so the
// noise falls with the number of frames), then the person is cut out (capture cylinder, floor,
// largest component), points and normals computed and the normal filter applied
// (preprocess/preprocessor.h); the cameras' points are joined in the world frame.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/preprocess/capture_cylinder.h"
#include "mocap/preprocess/preprocessor.h"

namespace mocap {

class SequenceReader;

struct ScanCloud {
  Eigen::Matrix3Xd points;   // world, metres
  Eigen::Matrix3Xd normals;  // world, unit, towards the camera that saw the point
  std::vector<int> camera;   // rig camera index of each point
  // The sensor's single-frame axial depth error at the point (KinectAxialNoiseSigma(z)), and
  // the cosine between the normal and the direction to the camera.
  std::vector<float> depth_sigma;
  std::vector<float> cos_incidence;
  // World position of each camera (index as in `camera`): which surface could have been seen.
  std::vector<Eigen::Vector3d> camera_centres;

  int size() const { return static_cast<int>(points.cols()); }
  void Clear();
  // Appends point i of another cloud.
  void Append(const ScanCloud& other, int i);
};

struct ScanCloudOptions {
  // Preprocessing of each camera's averaged depth (the temporal filter is off: the averaging is
  // the denoising). The floor comes from the calibrated extrinsics (y = 0).
  PreprocessOptions preprocess;
  // Horizontal radius around the point the cameras look at outside which everything is dropped
  // (walls, furniture), as the tracker's detection does.
  double capture_radius_m = 1.2;
  // Per pixel, the frames' depths farther than max(outlier_m, 3 sigma) from their median are
  // dropped before averaging; a pixel needs valid depth in min_valid_fraction of the frames.
  double outlier_m = 0.03;
  double min_valid_fraction = 0.5;
  // Every stride-th foreground point is kept.
  int stride = 2;

  ScanCloudOptions();
  Status Validate() const;
};

// The per-pixel robust mean (millimetres) of several depth images of one still camera.
void AverageDepths(const std::vector<DepthImage>& frames, const ScanCloudOptions& options,
                   DepthImage* average);

// The fused cloud of `frame_indices` (the `index` column; every camera must have each frame).
// Errors: unreadable or missing frames, a camera that sees nobody.
Status FuseStillFrames(const SequenceReader& reader, const std::vector<int>& frame_indices,
                       const ScanCloudOptions& options, ScanCloud* cloud);

// The same from images already averaged (one per camera, the cameras' sizes).
Status FuseAveragedDepths(const std::vector<Camera>& cameras,
                          const std::vector<DepthImage>& averaged, const ScanCloudOptions& options,
                          ScanCloud* cloud);

// Every rest vertex of a body with its normal, as a scan cloud seen all round (a camera 2.5 m in
// front and one behind, 2 mm depth sigma, head-on incidence): for fitting the template to the
// surface of a body of another topology (bench/joint_samples, tests).
ScanCloud RestSurfaceCloud(const BodyModel& body);

}  // namespace mocap
