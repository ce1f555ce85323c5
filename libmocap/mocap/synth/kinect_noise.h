#pragma once

// The simulated Kinect v1 depth sensor of DESIGN.md §8: turns an ideal rendered depth map into
// what a structured-light sensor reports (docs/simulator.md has the formulas and the reasons).
//
// Pipeline, per pixel, in this order:
//   (c) lateral edge jitter: near a depth edge the pixel takes the depth of a neighbour at a
//       Gaussian offset (sigma 0.8 px, nearest neighbour, so edges stay sharp but ragged);
//   (a) projector shadow: no depth where the IR projector cannot see the surface;
//   (b) grazing angle: dropout probability rising linearly from 70 deg to 80 deg incidence;
//   (d) axial noise sigma_z(z, theta) (Nguyen et al. 2012) added to z;
//   (e) disparity quantisation to 1/8 px: z_q = f b / (round(8 f b / z) / 8);
//   (f) range 0.5 - 4.5 m, rounding to millimetres;
//   (g) small random holes; (h) optional speckle dropouts where another sensor's projector
//       shines (mutual interference).
// Every random draw comes from one std::mt19937 seeded per camera and frame (NoiseSeed), in a
// fixed order, so a seed reproduces a sequence bit for bit.

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/geometry/morphology.h"

namespace mocap {

// Per-pixel unit normals in the camera frame (the renderer's RenderMaps::normal); the sign does
// not matter here. A zero normal means "unknown" and counts as facing the camera.
using NormalImage = Image<Eigen::Vector3f>;

struct KinectNoiseOptions {
  // Distance from the depth camera to the IR projector along the camera's +x axis (metres). On
  // the Kinect v1 the projector is on the sensor's right seen from behind it (the left seen from
  // the front), so shadows fall to the left of objects in the image, as on the real device.
  double baseline = 0.075;
  // Disparity is reported in 1/disparity_subpixels of a pixel (1/8 on the Kinect v1);
  // 0 turns quantisation off.
  double disparity_subpixels = 8.0;
  // Measured depths outside [min_depth, max_depth] (metres) are reported as 0.
  double min_depth = 0.5;
  double max_depth = 4.5;

  // Axial noise, Nguyen, Izadi & Lovell (3DIMPVT 2012), metres:
  //   sigma_z(z, theta) = a + b (z - z0)^2 + c / sqrt(z) * theta^2 / (pi/2 - theta)^2
  // The angular term is below 0.4 mm for theta < 60 deg and grows fast past it (2.5 mm at 75 deg,
  // 1 m). theta is clamped to max_noise_angle_deg so the term stays finite.
  double axial_a = 0.0012;
  double axial_b = 0.0019;
  double axial_z0 = 0.4;
  double axial_angle_c = 0.0001;
  double max_noise_angle_deg = 85.0;
  // Scales the axial noise (1 = the model, 0 = none; quantisation still applies).
  double axial_noise_scale = 1.0;

  // Grazing angles: the dropout probability rises linearly from 0 at grazing_start_deg to 1 at
  // grazing_end_deg of incidence (angle between the viewing ray and the surface normal).
  double grazing_start_deg = 70.0;
  double grazing_end_deg = 80.0;

  // Lateral edge jitter: pixels within edge_band_px of a depth edge sample the ideal depth at a
  // per-pixel Gaussian offset of sigma edge_jitter_px (rounded to the nearest pixel). An edge is
  // a jump of more than edge_depth_jump metres between 4-neighbours, a border between depth and
  // none, or a projector shadow border. 0 turns jitter off.
  double edge_jitter_px = 0.8;
  int edge_band_px = 2;
  double edge_depth_jump = 0.05;

  // No depth where the projector cannot see the surface (needs the projector-visibility mask).
  bool projector_shadows = true;

  // Small random holes: this share of the pixels is dropped in discs of radius
  // 0..hole_max_radius_px.
  double hole_fraction = 0.01;
  int hole_max_radius_px = 2;

  // Mutual interference: this share of the pixels lit by another sensor's projector is dropped,
  // as speckles of radius 0..interference_max_radius_px. 0 (the default) = off; a few per cent
  // (e.g. 0.03) is what two Kinect v1 facing the same scene show.
  double interference_fraction = 0.0;
  int interference_max_radius_px = 1;

  Status Validate() const;
};

// The noise standard deviation sigma_z(z, theta) of the model (metres); theta in radians.
double KinectAxialSigma(const KinectNoiseOptions& options, double z, double incidence);
// Depth after disparity quantisation (metres) for focal length `focal` (px); z when quantisation
// is off or z <= 0.
double QuantizeDepthByDisparity(const KinectNoiseOptions& options, double focal, double z);
// The depth step between neighbouring disparity levels at depth z: about z^2 / (8 f b).
double DisparityDepthStep(const KinectNoiseOptions& options, double focal, double z);

// A well-mixed seed for one camera and frame of a sequence generated with `seed`.
uint32_t NoiseSeed(uint64_t seed, int camera, int frame);

// The IR projector of a depth camera: the same intrinsics, shifted by the baseline along the
// camera's +x axis.
Camera ProjectorCamera(const Camera& depth_camera, const KinectNoiseOptions& options);

// The sensor's own projector shadows, from the ideal depth alone. The projector sits at +baseline
// along the camera's x axis with the same intrinsics, so (rectified structured light) a point
// seen at normalised x with depth z lies on the projector's ray x - baseline / z of the same row.
// The point is shadowed when a nearer point to its right in the row reaches the same or a
// smaller projector coordinate (the left-right occlusion test of stereo). One right-to-left scan
// per row, exact for a pinhole camera (with distortion, rows approximate the epipolar lines).
// lit = 1 where the projector lights the surface, 0 in shadows and where there is no depth.
void ComputeProjectorShadows(const CameraIntrinsics& camera, const FloatImage& depth,
                             double baseline, LabelImage* lit);

// Which pixels of a depth camera see a surface point that a projector lights. The camera's ideal
// depth is unprojected, moved into the projector frame and compared with the projector's own
// ideal depth render (the largest of the 2 x 2 nearest projector pixels, plus a tolerance of
// 1 cm + 0.5 % of the depth, so a surface is never shadowed by itself). Points that project
// outside the projector image count as lit when `lit_outside_image` (the sensor's own projector,
// whose field of view is a little wider than the camera's) and as unlit otherwise (another
// sensor's projector, for interference). Pixels without depth get 0.
void ComputeProjectorVisibility(const CameraIntrinsics& camera, const FloatImage& camera_depth,
                                const Eigen::Isometry3d& projector_from_camera,
                                const CameraIntrinsics& projector,
                                const FloatImage& projector_depth, bool lit_outside_image,
                                LabelImage* lit);

// Ideal depth (metres along z) to millimetres, rounded; 0 where there is no depth or the value is
// outside 1..65535 mm. This is `--noise none`: no range limits, no dropouts.
void ExactDepthMm(const FloatImage& depth, DepthImage* depth_mm);

// The sensor model. One object per thread; its buffers are reused, so Apply() does not allocate
// after the first call at a given image size.
class KinectNoise {
 public:
  explicit KinectNoise(const KinectNoiseOptions& options);

  // depth: ideal depth (metres along z, 0 = none); normals: camera-frame normals (same size);
  // projector_lit: 1 where the own projector lights the pixel's surface (nullptr = everywhere);
  // other_projector_lit: 1 where another sensor's projector does (nullptr = nowhere; used only
  // with interference_fraction > 0). Writes the simulated measurement in millimetres.
  void Apply(const CameraIntrinsics& intrinsics, const FloatImage& depth,
             const NormalImage& normals, const LabelImage* projector_lit,
             const LabelImage* other_projector_lit, uint32_t seed, DepthImage* depth_mm);

  const KinectNoiseOptions& options() const { return options_; }

 private:
  double Uniform();
  double Gaussian();
  void FindEdgeBand(const FloatImage& depth, const LabelImage* projector_lit);
  void PrepareRays(const CameraIntrinsics& intrinsics);
  void StampDiscs(double fraction, int max_radius, const LabelImage* mask, DepthImage* depth_mm);

  KinectNoiseOptions options_;
  std::mt19937 rng_;
  bool has_spare_gaussian_ = false;
  double spare_gaussian_ = 0.0;
  double AngularFactor(double cos_incidence) const;

  // theta^2 / (pi/2 - theta)^2 of the axial noise model over cos(theta) in [0, 1] (acos per
  // pixel is the slowest part otherwise).
  std::array<float, 1025> angular_table_;
  LabelImage edge_;  // 1 on edge pixels
  LabelImage band_;  // pixels within edge_band_px of an edge
  SquareDilation dilation_;
  Image<Eigen::Vector3f> rays_;  // unit viewing ray per pixel, for the incidence angle
  CameraIntrinsics ray_intrinsics_;
  bool rays_ready_ = false;
};

}  // namespace mocap
