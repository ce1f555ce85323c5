#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/energy/term.h"

namespace mocap {

struct RgbTermOptions {
  // At most this many features per camera and frame (the strongest corners first).
  int max_features = 200;
  // Shi-Tomasi quality level: corners weaker than this fraction of the strongest are dropped.
  double quality_level = 0.01;
  // Minimum distance between two features (pixels).
  double min_distance_px = 5.0;
  // Features keep this far (pixels) inside the model's previous silhouette, so that they lie on
  // the body's texture rather than on its outline against the background.
  int mask_erosion_px = 2;
  // Lucas-Kanade window side (pixels, odd) and number of pyramid levels above the image.
  int lk_window_px = 21;
  int lk_levels = 3;
  // A track is kept when tracking its end back to the previous image lands within this many
  // pixels of where it started (forward-backward check).
  double max_forward_backward_px = 0.5;

  Status Validate() const;
};

// One feature tracked from the previous to the current colour image.
struct TrackedFeature {
  Eigen::Vector2f previous = Eigen::Vector2f::Zero();  // pixel in the previous image
  Eigen::Vector2f current = Eigen::Vector2f::Zero();   // pixel in the current image
};

// Shi-Tomasi corners of `previous` where mask != 0 (mask empty = everywhere), tracked into
// `current` by pyramidal Lucas-Kanade and kept when they pass the forward-backward check.
// The images must have the same size (and the mask too when given). *features is cleared first.
void TrackFeatures(const ColorImage& previous, const ColorImage& current, const LabelImage& mask,
                   const RgbTermOptions& options, std::vector<TrackedFeature>* features);

// Image features (DESIGN.md §1.3, docs/energy.md): KLT features are tracked once per frame from
// the previous colour image to the current one (BeginFrame) on pixels the model covered in the
// previous frame; each is attached to the surface point the previous render saw there (triangle
// and barycentrics of CameraData::previous_maps). For every feature f,
//   r_f(q) = project_c(transform_c(x_f(q))) - current_f   (2 residuals, pixels),
// with x_f(q) the surface point skinned at q. Cameras without both colour images and previous
// maps contribute nothing (the first frame).
class RgbTerm : public Term {
 public:
  explicit RgbTerm(RgbTermOptions options = {}, double weight = 1.0, std::string name = "rgb");

  bool needs_color() const override { return true; }

  const RgbTermOptions& options() const { return options_; }

  // Errors: colour images or previous maps whose size differs from the camera's.
  Status BeginFrame(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  // A tracked feature attached to the body.
  struct Feature {
    Eigen::Vector2d target;  // pixel in the current image
    Eigen::Vector2d previous;  // pixel in the previous image
    int32_t camera = 0;
    int32_t vertices[3] = {0, 0, 0};
    double barycentric[3] = {0, 0, 0};
  };
  // The features of this frame, in the order of the residuals (two each: x then y).
  const std::vector<Feature>& features() const { return features_; }
  int num_features() const { return static_cast<int>(features_.size()); }

 private:
  RgbTermOptions options_;
  std::vector<Feature> features_;
  std::vector<TrackedFeature> tracked_;
  LabelImage mask_;
  std::vector<double> row_, values_;
  std::vector<int> indices_;
};

}  // namespace mocap
