#pragma once

// Per-camera preprocessing of depth frames for the tracker (docs/preprocessing.md): temporal
// denoising, foreground of the person without ground-truth masks (learned background, floor
// removal, connected components), 3-D points with normals, and the normal filter.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/preprocess/floor_plane.h"
#include "mocap/preprocess/temporal_filter.h"

namespace mocap {

enum class FloorSource {
  kNone,        // no floor removal
  kExtrinsics,  // the world floor y = 0 seen through the camera's world_from_camera
  kFit,         // RANSAC fit to the background (or, without one, to the first frame)
};

struct PreprocessOptions {
  // Depths outside [min_depth_m, max_depth_m] are treated as missing (Kinect v1 range).
  double min_depth_m = 0.4;
  double max_depth_m = 4.5;

  // Temporal denoising before anything else (TemporalFilter).
  bool temporal_denoise = true;
  TemporalFilterOptions temporal;

  // With a background, a pixel is a foreground candidate only when it is nearer than the
  // background by more than max(background_margin_m, background_margin_sigmas *
  // KinectAxialNoiseSigma(z)). Pixels without a background depth are candidates.
  double background_margin_m = 0.05;
  double background_margin_sigmas = 3.0;

  // Points within floor_margin_m of the floor (or below it) are never foreground.
  FloorSource floor = FloorSource::kFit;
  double floor_margin_m = 0.03;
  FloorFitOptions floor_fit;

  // Connected components of the candidates (4-neighbours whose depths differ by less than
  // max_depth_jump_m + max_depth_jump_relative * z). The largest component is the person (the
  // largest within the expected region when one is set); further components are kept when they
  // have at least max(min_component_pixels, min_component_fraction * largest) pixels and their
  // 3-D centroid is within max_component_distance_m of the person's (a hand cut off by a depth
  // jump). min_component_pixels is for 640x480 and scales with the image area.
  double max_depth_jump_m = 0.05;
  double max_depth_jump_relative = 0.01;
  int min_component_pixels = 100;
  double min_component_fraction = 0.02;
  double max_component_distance_m = 1.2;

  // Normals from box-averaged 3-D points (a (2 s + 1)^2 window over foreground pixels, exact on
  // planes) by central differences over +-normal_radius pixels; a neighbour farther than
  // normal_max_depth_jump_m in depth (or not foreground) is not used (one-sided differences
  // then). Smoothing radius 0 uses the raw points.
  int normal_smoothing_radius = 2;
  int normal_radius = 2;
  double normal_max_depth_jump_m = 0.05;

  // Points whose normal makes more than this angle with the direction to the camera are
  // dropped: 90 drops back-facing normals only; lower values also drop grazing surfaces, whose
  // depth is unreliable (Kinect noise grows past 60 degrees of incidence).
  double max_normal_angle_deg = 90.0;

  // 3-D points and normals only at pixels whose x and y are multiples of this (the smoothing
  // still averages over every foreground pixel of its window): a tracker whose terms look at
  // every second pixel needs no others, and normals are the costliest step.
  int point_stride = 1;

  Status Validate() const;
};

// The output of one frame. Reuse one object across frames: Process() only clears its vectors,
// so their capacity is kept.
struct PreprocessedFrame {
  FloatImage depth;       // metres after range check and denoising, 0 = none
  LabelImage foreground;  // 1 = the person, 0 = not
  // Foreground pixels (of the point stride) with a normal that passed the normal filter, in the
  // camera frame, with their unit normals. (No per-pixel normal image: nothing needed one, and
  // writing it cost more than computing the normals.)
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> point_normals;
  std::vector<int32_t> point_pixels;  // y * width + x of each point
  // Counts for reports and tests.
  int num_valid = 0;       // pixels with depth in range
  int num_candidates = 0;  // nearer than the background and off the floor
  int num_foreground = 0;  // pixels in the kept components
  int num_components = 0;  // candidate components found
  int num_kept_components = 0;
  int num_without_normal = 0;  // foreground pixels with no usable neighbours
  int num_facing_away = 0;     // dropped by the normal filter
};

// Preprocessing of one camera's depth stream. Holds the buffers, the background, the floor
// plane and the temporal filter's history; not thread-safe (one object per camera).
class Preprocessor {
 public:
  // `camera.world_from_camera` is used only with FloorSource::kExtrinsics. CHECKs the options.
  Preprocessor(const Camera& camera, PreprocessOptions options = {});

  const Camera& camera() const { return camera_; }
  const PreprocessOptions& options() const { return options_; }

  // The learned background (BackgroundModel::Build, metres, 0 = unknown); an error when its size
  // is not the camera's. With FloorSource::kFit the floor is fitted to it here (a failed fit is
  // logged, and frames are then processed without floor removal).
  Status SetBackground(const FloatImage& background_m);
  void ClearBackground();
  bool has_background() const { return !background_.empty(); }

  // Sets (or replaces) the floor plane in the camera frame, normal up.
  void SetFloorPlane(const Plane& plane_in_camera);
  bool has_floor_plane() const { return floor_state_ == FloorState::kKnown; }
  const Plane& floor_plane() const { return floor_plane_; }

  // Restricts the choice of the person's component to those with a centroid within radius_m of
  // centre_in_camera (e.g. the tracked pelvis of the previous frame).
  void SetExpectedRegion(const Eigen::Vector3d& centre_in_camera, double radius_m);
  void ClearExpectedRegion() { has_expected_region_ = false; }

  // Prefers, as the person's component, the one holding the most pixels of `mask` (the camera's
  // size, nonzero = preferred; e.g. the foreground found with the learned background: what
  // moved). With a mask the choice is the component (of at least min_component_pixels, within
  // the expected region if one is set) with the most mask pixels, when it has at least
  // min_component_pixels of them; otherwise, as without a mask, the largest. The mask is not
  // copied: it must outlive the Process calls until ClearPreferredPixels.
  void SetPreferredPixels(const LabelImage* mask) { preferred_pixels_ = mask; }
  void ClearPreferredPixels() { preferred_pixels_ = nullptr; }

  // Restricts the per-pixel passes (temporal filter, candidates, components, normals) to a
  // rectangle of pixels (both corners inclusive, clipped to the image; e.g. PixelBoundsOfPoints
  // of the predicted body with a margin): outside it nothing is the person, the depth is the
  // range-checked measurement without denoising, and the temporal filter forgets its history
  // there. For a person whose components lie inside, the result is that of the full pass. An
  // empty rectangle is the whole image.
  void SetRegionOfInterest(const Eigen::AlignedBox2i& pixels) { region_ = pixels; }
  void ClearRegionOfInterest() { region_.setEmpty(); }
  const Eigen::AlignedBox2i& region_of_interest() const { return region_; }

  // Forgets the temporal filter's history (after a jump in the sequence).
  void ResetTemporalFilter() { temporal_filter_.Reset(); }

  // Processes one depth frame (uint16 millimetres, the camera's size). Errors: wrong size.
  Status Process(const DepthImage& depth_mm, PreprocessedFrame* frame);

 private:
  enum class FloorState { kUnknown, kKnown, kUnavailable };

  void TryFitFloor(const FloatImage& depth_m);
  void FindCandidates(const FloatImage& depth, PreprocessedFrame* frame);
  void SelectComponents(const FloatImage& depth, PreprocessedFrame* frame);
  void ComputeNormals(const FloatImage& depth, PreprocessedFrame* frame);
  Eigen::Vector3f PointAt(int x, int y, float z) const {
    const Eigen::Vector2f& r = rays_(x, y);
    return Eigen::Vector3f(r.x() * z, r.y() * z, z);
  }

  // The pixel rectangle of this frame's passes: [x0_, x1_) x [y0_, y1_).
  struct Span {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };

  Camera camera_;
  PreprocessOptions options_;
  Eigen::AlignedBox2i region_;  // empty = the whole image
  Span span_;
  TemporalFilter temporal_filter_;
  Image<Eigen::Vector2f> rays_;  // undistorted (x/z, y/z) of every pixel
  FloatImage background_;
  // Per pixel, the depth from which an observation is background: background - max(margin,
  // sigmas * noise(background)); +inf where the background is unknown (precomputed once).
  FloatImage background_limit_;
  Image<Eigen::Vector3f> pixel_points_;  // ComputeNormals: the foreground's 3-D points
  FloorState floor_state_ = FloorState::kUnknown;
  Plane floor_plane_ = Plane::Zero();
  bool has_expected_region_ = false;
  Eigen::Vector3d expected_centre_ = Eigen::Vector3d::Zero();
  double expected_radius_ = 0.0;
  const LabelImage* preferred_pixels_ = nullptr;  // SetPreferredPixels

  // Per-frame buffers, reused.
  FloatImage metres_;
  IndexImage labels_;  // -1 = not a candidate, else component id
  std::vector<int32_t> stack_;
  struct Component {
    int pixels = 0;
    int preferred = 0;  // of them, in preferred_pixels_
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    bool keep = false;
  };
  std::vector<Component> components_;
  Image<Eigen::Vector3f> smoothed_;  // window means of the foreground points
};

// The pixels (both corners inclusive, clipped to the image) that can see a point within margin_m
// of any of `points_in_camera` (3 x N, camera frame): the bounds of their projections grown by
// what margin_m can add at the nearest depth (conservative; through the distortion model along
// the rectangle's edges, plus a pixel). The whole image when a point comes within margin_m +
// 0.1 m of the camera plane; empty when there are no points or the bounds miss the image.
// Tracking: the predicted body's vertices, so that preprocessing looks where the person is.
Eigen::AlignedBox2i PixelBoundsOfPoints(const CameraIntrinsics& intrinsics,
                                        const Eigen::Ref<const Eigen::Matrix3Xd>& points_in_camera,
                                        double margin_m);

// Keeps the points whose normal makes at most max_angle_deg with the direction from the point
// to the camera centre (the origin of their frame), compacting the three arrays in place
// (`pixels` may be null). Returns how many were dropped.
int DropFacingAway(double max_angle_deg, std::vector<Eigen::Vector3f>* points,
                   std::vector<Eigen::Vector3f>* normals, std::vector<int32_t>* pixels);

}  // namespace mocap
