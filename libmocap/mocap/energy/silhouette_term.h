#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/energy/term.h"

namespace mocap {

// Rigid coherent point drift (Myronenko & Song 2010, PAMI 32(12)) in 2-D: registers the moving
// points Y (M of them) onto the fixed points X (N) by s R y + t (s = 1 unless estimated), with a uniform
// outlier component of weight w.
struct CpdOptions {
  double outlier_weight = 0.1;  // w in [0, 1): the share of points explained as outliers
  int iterations = 20;          // EM iterations
  // Estimate the scale s too (CPD's similarity); off = rigid (s = 1): the body's image size
  // barely changes between renders, and with a wide initial sigma the scale tends to shrink.
  bool estimate_scale = false;
  // sigma^2 is kept above this (squared units of the points) so that exact matches do not
  // underflow every posterior.
  double min_sigma2 = 0.05;

  Status Validate() const;
};

struct CpdResult {
  Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();
  double scale = 1.0;
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  double sigma2 = 0.0;
  // Per moving point: the posterior-weighted mean of the fixed points (its soft correspondence,
  // sum_n P(m, n) x_n / sum_n P(m, n)) and its total posterior sum_n P(m, n) in [0, 1] (low =
  // explained as an outlier).
  Eigen::Matrix2Xd targets;
  Eigen::VectorXd posterior;
};

// Runs rigid CPD; *result is filled (targets / posterior zero when either set is empty).
// `posteriors` is scratch (M x N), reused between calls.
void RigidCpd(const Eigen::Matrix2Xd& fixed, const Eigen::Matrix2Xd& moving,
              const CpdOptions& options, CpdResult* result, Eigen::MatrixXd* posteriors);

struct SilhouetteTermOptions {
  CpdOptions cpd;
  // At most this many contour pixels per camera and set (rendered, observed), taken evenly along
  // the scan order: CPD costs M x N per iteration.
  int max_points = 300;
  // A rendered contour pixel gets a residual only when its CPD posterior is at least this (the
  // rest are explained as outliers) and its target is within max_distance_px.
  double min_posterior = 0.2;
  double max_distance_px = 30.0;

  Status Validate() const;
};

// Rendered versus observed foreground contour, per camera (docs/energy.md). At each render the
// contour pixels of the rendered silhouette (moving set) and of the observed foreground (fixed
// set), in undistorted pixel coordinates, are registered by rigid CPD; each rendered contour
// pixel is given its soft CPD correspondence t_p as target and keeps the surface point it shows
// (triangle + barycentric of the render). Two residuals per pixel, in pixels:
//   r_p(q) = pi(x_p(q)) - t_p,   pi(x) = (fx x/z + cx, fy y/z + cy),
// with x_p(q) the surface point skinned at q seen through camera c's transform; dr/dq =
// d(pi)/dx d(x_p)/dq. Residuals are weighted by the full-resolution contour pixels each stands for
// (render stride times the max_points subsampling), so the weight is per contour pixel.
class SilhouetteTerm : public Term {
 public:
  explicit SilhouetteTerm(SilhouetteTermOptions options = {}, double weight = 1.0,
                          std::string name = "silhouette");

  const SilhouetteTermOptions& options() const { return options_; }

  void Associate(const EnergyContext& context) override;
  void Accumulate(const EnergyContext& context, NormalEquations* system) override;

  struct Sample {
    Eigen::Vector2d target;  // undistorted pixel coordinates
    Eigen::Vector3d barycentric;
    // Full-resolution contour pixels this one stands for (render stride times the subsampling).
    double scale = 1.0;
    int32_t camera = 0;
    int32_t triangle = 0;
  };
  const std::vector<Sample>& samples() const { return samples_; }
  int num_points() const { return static_cast<int>(samples_.size()); }
  int num_points(int camera) const;

 private:
  SilhouetteTermOptions options_;
  std::vector<Sample> samples_;
  // Scratch reused between renders.
  Eigen::Matrix2Xd fixed_, moving_;
  std::vector<int> moving_pixels_;
  std::vector<Eigen::Vector2i> contour_;
  Eigen::MatrixXd posteriors_;
  CpdResult cpd_;
  std::vector<double> row_, values_;
  std::vector<int> indices_;
};

}  // namespace mocap
