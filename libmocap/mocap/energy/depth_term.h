#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/energy/term.h"

namespace mocap {

struct DepthTermOptions {
  // A pixel is used when it is observed (foreground with a depth) and rendered, with
  // |observed - rendered| below this (metres): region 1 of DESIGN.md §1.4. The paper's 5 cm.
  double max_difference_m = 0.05;
  // Use the pixels whose x and y are multiples of this; it must be a multiple of the maps' render
  // stride, and 0 means the render stride. Residuals are weighted by stride^2, so the energy
  // (and the meaning of the weight) does not depend on it: it counts full-resolution pixels.
  int stride = 0;
  // Skip pixels where the rendered triangle is seen at a grazing angle (|cos| between the pixel
  // ray and the triangle normal below this): the depth derivative grows as 1 / cos there.
  double min_cos_incidence = 0.1;

  Status Validate() const;
};

// Rendered versus observed depth, per camera (docs/energy.md): for every used pixel p,
//   r_p(q) = observed_z(p) - z_p(q),
// where z_p(q) is the depth at which p's ray meets the plane of the triangle the render hit
// there, with that triangle's vertices skinned at q and seen through camera c's transform. At the
// render's state this is the rendered depth; its derivative is the exact ray-plane one,
//   d z_p = n . dx / (n . ray),   ray = (x/z, y/z, 1),
// with x the hit point moving with the skinned vertices (barycentric blend). The pixel set and
// the triangles are associated at each render (Associate) and held.
class DepthTerm : public Term {
 public:
  explicit DepthTerm(DepthTermOptions options = {}, double weight = 1.0,
                     std::string name = "depth");

  const DepthTermOptions& options() const { return options_; }

  Status BeginFrame(const EnergyContext& context) override;
  void Associate(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  // One associated pixel.
  struct Sample {
    Eigen::Vector2d ray;  // (x/z, y/z) of the pixel
    double observed = 0;  // metres
    int32_t camera = 0;
    int32_t triangle = 0;
    int32_t pixel = 0;  // y * width + x
    // Mean BodyModel confidence of the triangle's vertices (1 without one): scales the weight.
    float confidence = 1.0f;
  };
  // The pixels associated at the last Associate(), in the order of the residuals.
  const std::vector<Sample>& samples() const { return samples_; }
  int num_pixels() const { return static_cast<int>(samples_.size()); }
  int num_pixels(int camera) const;

 private:
  int Stride(const CameraData& camera) const;

  DepthTermOptions options_;
  std::vector<Sample> samples_;
  std::vector<std::vector<Sample>> camera_samples_;  // Associate's per-camera scratch
  // Per camera: the undistorted ray (x/z, y/z) of every pixel, rebuilt when the intrinsics
  // change. Without distortion x/z depends on the column only and y/z on the row only, so two
  // small arrays stand for the 4.9 MB table, whose first touch cost the first solve ~15 ms per
  // camera on a virtual machine (docs/live.md, "The first frame").
  struct PixelRays {
    CameraIntrinsics intrinsics;
    bool built = false;
    bool separable = false;
    std::vector<double> column_x, row_y;  // separable
    Image<Eigen::Vector2d> xy;            // otherwise
    Eigen::Vector2d operator()(int x, int y) const {
      return separable ? Eigen::Vector2d(column_x[x], row_y[y]) : xy(x, y);
    }
  };
  std::vector<PixelRays> rays_;
  // Per camera: the skinned vertices as the camera sees them at the state of the last
  // Associate / Accumulate (each triangle lookup then costs three loads, not three transforms).
  std::vector<Eigen::Matrix3Xd> camera_vertices_;
  uint64_t camera_vertices_serial_ = 0;  // EnergyContext::state_serial they were made at
  // Per triangle of the body: the part that alone moves all three of its vertices, or -1 when
  // skinning blends parts there (then the surface point's part shares are computed per sample).
  std::vector<int8_t> rigid_part_;
  const BodyModel* rigid_part_body_ = nullptr;
  // Every camera's (on the context's threads), unless they are at the context's state already.
  void TransformVertices(const EnergyContext& context);
  void TransformVertices(const EnergyContext& context, int camera);
  void AssociateCamera(const EnergyContext& context, int camera, std::vector<Sample>* samples);
  ParallelAccumulator accumulator_;
  void AccumulateSamples(const EnergyContext& context, int begin, int end, NormalEquations* system,
                         AccumulateScratch* scratch) const;
};

}  // namespace mocap
