#include "mocap/energy/silhouette_term.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>
#include <glog/logging.h>

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Contour pixels (x and y multiples of `stride`) of the region where inside(x, y) holds: inside
// with a 4-neighbour at +-stride outside or beyond the image.
template <typename Inside>
void ExtractContour(int width, int height, int stride, const Inside& inside,
                    std::vector<Eigen::Vector2i>* contour) {
  contour->clear();
  for (int y = 0; y < height; y += stride) {
    for (int x = 0; x < width; x += stride) {
      if (!inside(x, y)) continue;
      const bool border = x - stride < 0 || y - stride < 0 || x + stride >= width ||
                          y + stride >= height;
      if (border || !inside(x - stride, y) || !inside(x + stride, y) || !inside(x, y - stride) ||
          !inside(x, y + stride)) {
        contour->emplace_back(x, y);
      }
    }
  }
}

// Pixel -> undistorted pixel coordinates (the pinhole image the residual projects into).
inline Eigen::Vector2d Undistorted(const CameraIntrinsics& intrinsics, int x, int y) {
  if (!intrinsics.HasDistortion()) return Eigen::Vector2d(x, y);
  const Eigen::Vector3d ray = intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0);
  return Eigen::Vector2d(intrinsics.fx * ray.x() + intrinsics.cx,
                         intrinsics.fy * ray.y() + intrinsics.cy);
}

// The E-step: posteriors(m, n) = P(y_m | x_n) of the moved points under the GMM.
void EStep(const Eigen::Matrix2Xd& fixed, const Eigen::Matrix2Xd& moved, double sigma2,
           double outlier_weight, Eigen::MatrixXd* posteriors) {
  const int m_count = static_cast<int>(moved.cols()), n_count = static_cast<int>(fixed.cols());
  const double outlier = outlier_weight > 0
                             ? 2.0 * kPi * sigma2 * outlier_weight / (1.0 - outlier_weight) *
                                   m_count / n_count
                             : 0.0;
  const double inverse = -0.5 / sigma2;
  for (int n = 0; n < n_count; ++n) {
    double sum = 0.0;
    for (int m = 0; m < m_count; ++m) {
      const double p = std::exp(inverse * (fixed.col(n) - moved.col(m)).squaredNorm());
      (*posteriors)(m, n) = p;
      sum += p;
    }
    const double denominator = sum + outlier;
    if (denominator > 0) posteriors->col(n) /= denominator;
  }
}

}  // namespace

Status CpdOptions::Validate() const {
  if (!(outlier_weight >= 0 && outlier_weight < 1)) {
    return Status::Error("cpd: outlier_weight must be in [0, 1)");
  }
  if (iterations < 1) return Status::Error("cpd: iterations must be >= 1");
  if (!(min_sigma2 > 0) || !std::isfinite(min_sigma2)) {
    return Status::Error("cpd: min_sigma2 must be positive");
  }
  return Status::Ok();
}

void RigidCpd(const Eigen::Matrix2Xd& fixed, const Eigen::Matrix2Xd& moving,
              const CpdOptions& options, CpdResult* result, Eigen::MatrixXd* posteriors) {
  const int m_count = static_cast<int>(moving.cols()), n_count = static_cast<int>(fixed.cols());
  *result = CpdResult();
  result->targets.setZero(2, m_count);
  result->posterior.setZero(m_count);
  if (m_count == 0 || n_count == 0) return;
  posteriors->resize(m_count, n_count);
  // sigma^2 = sum_mn |x_n - y_m|^2 / (D M N), from the sums of the two sets.
  const Eigen::Vector2d sum_x = fixed.rowwise().sum(), sum_y = moving.rowwise().sum();
  double sigma2 = (n_count * moving.squaredNorm() + m_count * fixed.squaredNorm() -
                   2.0 * sum_x.dot(sum_y)) /
                  (2.0 * m_count * n_count);
  sigma2 = std::max(sigma2, options.min_sigma2);
  Eigen::Matrix2Xd moved = moving;
  Eigen::Matrix2Xd weighted_fixed(2, m_count);  // X P^T
  Eigen::VectorXd p1(m_count), pt1(n_count);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    EStep(fixed, moved, sigma2, options.outlier_weight, posteriors);
    p1.noalias() = posteriors->rowwise().sum();
    pt1.noalias() = posteriors->colwise().sum().transpose();
    const double np = p1.sum();
    if (!(np > 1e-12)) break;
    const Eigen::Vector2d mu_x = fixed * pt1 / np, mu_y = moving * p1 / np;
    weighted_fixed.noalias() = fixed * posteriors->transpose();
    const Eigen::Matrix2d a =
        weighted_fixed * moving.transpose() - np * mu_x * mu_y.transpose();
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix2d c = Eigen::Matrix2d::Identity();
    c(1, 1) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix2d rotation = svd.matrixU() * c * svd.matrixV().transpose();
    double yy = 0.0, xx = 0.0;
    for (int m = 0; m < m_count; ++m) yy += p1[m] * (moving.col(m) - mu_y).squaredNorm();
    for (int n = 0; n < n_count; ++n) xx += pt1[n] * (fixed.col(n) - mu_x).squaredNorm();
    if (!(yy > 0)) break;
    const double trace = (a.transpose() * rotation).trace();
    const double scale = options.estimate_scale ? trace / yy : 1.0;
    result->rotation = rotation;
    result->scale = scale;
    result->translation = mu_x - scale * rotation * mu_y;
    // sum_mn P |x_n - (s R y_m + t)|^2 / (D Np), which is (xx - s trace) / (D Np) at the optimal
    // scale.
    sigma2 = std::max((xx - 2.0 * scale * trace + scale * scale * yy) / (2.0 * np),
                      options.min_sigma2);
    moved = (scale * rotation * moving).colwise() + result->translation;
  }
  // Soft correspondences at the final registration.
  EStep(fixed, moved, sigma2, options.outlier_weight, posteriors);
  result->sigma2 = sigma2;
  result->posterior = posteriors->rowwise().sum();
  result->targets.noalias() = fixed * posteriors->transpose();
  for (int m = 0; m < m_count; ++m) {
    if (result->posterior[m] > 0) result->targets.col(m) /= result->posterior[m];
  }
}

Status SilhouetteTermOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(cpd.Validate());
  if (max_points < 3) return Status::Error("silhouette term: max_points must be >= 3");
  if (!(min_posterior >= 0 && min_posterior <= 1)) {
    return Status::Error("silhouette term: min_posterior must be in [0, 1]");
  }
  if (!(max_distance_px > 0)) {
    return Status::Error("silhouette term: max_distance_px must be positive");
  }
  return Status::Ok();
}

SilhouetteTerm::SilhouetteTerm(SilhouetteTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

int SilhouetteTerm::num_points(int camera) const {
  int count = 0;
  for (const Sample& sample : samples_) count += sample.camera == camera;
  return count;
}

void SilhouetteTerm::Associate(const EnergyContext& context) {
  samples_.clear();
  const int max_points = options_.max_points;
  for (int c = 0; c < static_cast<int>(context.cameras.size()); ++c) {
    const CameraData& camera = context.cameras[c];
    CHECK(camera.observation != nullptr);
    const PreprocessedFrame& observation = *camera.observation;
    const RenderMaps& maps = camera.maps;
    const CameraIntrinsics& intrinsics = camera.camera.intrinsics;
    const int width = intrinsics.width, height = intrinsics.height;
    if (maps.triangle.width() != width || maps.barycentric.width() != width ||
        observation.foreground.width() != width) {
      continue;  // not rendered
    }
    const int stride = std::max(1, camera.render_stride);
    const bool have_silhouette = !maps.silhouette.empty();
    // Observed contour at the render's stride, so that both sets sample the image alike.
    ExtractContour(width, height, stride,
                   [&](int x, int y) { return observation.foreground(x, y) != 0; }, &contour_);
    const int observed_count = static_cast<int>(contour_.size());
    const int n_count = std::min(observed_count, max_points);
    fixed_.resize(2, n_count);
    for (int i = 0; i < n_count; ++i) {
      const Eigen::Vector2i& p =
          contour_[static_cast<int64_t>(i) * observed_count / n_count];
      fixed_.col(i) = Undistorted(intrinsics, p.x(), p.y());
    }
    ExtractContour(width, height, stride,
                   [&](int x, int y) {
                     return maps.triangle(x, y) >= 0 && (!have_silhouette || maps.silhouette(x, y));
                   },
                   &contour_);
    const int rendered_count = static_cast<int>(contour_.size());
    const int m_count = std::min(rendered_count, max_points);
    if (m_count == 0 || n_count == 0) continue;
    moving_.resize(2, m_count);
    moving_pixels_.resize(m_count);
    for (int i = 0; i < m_count; ++i) {
      const Eigen::Vector2i& p =
          contour_[static_cast<int64_t>(i) * rendered_count / m_count];
      moving_.col(i) = Undistorted(intrinsics, p.x(), p.y());
      moving_pixels_[i] = p.y() * width + p.x();
    }
    RigidCpd(fixed_, moving_, options_.cpd, &cpd_, &posteriors_);
    const double scale = stride * static_cast<double>(rendered_count) / m_count;
    for (int i = 0; i < m_count; ++i) {
      if (cpd_.posterior[i] < options_.min_posterior) continue;
      if (!((cpd_.targets.col(i) - moving_.col(i)).norm() <= options_.max_distance_px)) continue;
      const int x = moving_pixels_[i] % width, y = moving_pixels_[i] / width;
      const Eigen::Vector2f& uv = maps.barycentric(x, y);
      Sample sample;
      sample.target = cpd_.targets.col(i);
      sample.barycentric = Eigen::Vector3d(1.0 - uv.x() - uv.y(), uv.x(), uv.y());
      sample.scale = scale;
      sample.camera = c;
      sample.triangle = maps.triangle(x, y);
      samples_.push_back(sample);
    }
  }
}

void SilhouetteTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  const int size = context.layout.size();
  CHECK_EQ(system->size(), size);
  if (static_cast<int>(row_.size()) != size) {
    row_.assign(size, 0.0);
    values_.assign(size, 0.0);
    indices_.assign(size, 0);
  }
  PointJacobian world_jacobian;
  for (const Sample& sample : samples_) {
    const CameraData& camera = context.cameras[sample.camera];
    const CameraIntrinsics& intrinsics = camera.camera.intrinsics;
    const double weight = this->weight() * sample.scale;
    int vertices[3];
    Eigen::Vector3d world = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      vertices[k] = context.body->triangles(k, sample.triangle);
      world += sample.barycentric[k] * context.vertices.col(vertices[k]);
    }
    const Eigen::Vector3d point = camera.transform.Apply(world);
    // Behind the camera at this state: no projection; a zero residual keeps the count fixed.
    const double z = point.z() > 1e-6 ? point.z() : 0.0;
    const double residual[2] = {
        z > 0 ? intrinsics.fx * point.x() / z + intrinsics.cx - sample.target.x() : 0.0,
        z > 0 ? intrinsics.fy * point.y() / z + intrinsics.cy - sample.target.y() : 0.0};
    if (system->cost_only || z == 0) {
      for (int k = 0; k < 2; ++k) system->AddResidual(residual[k], weight, nullptr, nullptr, 0);
      continue;
    }
    SurfacePointJacobian(*context.body, context.posed, vertices, sample.barycentric.data(), 3,
                         &world_jacobian);
    // d(pi)/dx: rows (fx / z, 0, -fx x / z^2) and (0, fy / z, -fy y / z^2).
    const Eigen::Vector3d du(intrinsics.fx / z, 0.0, -intrinsics.fx * point.x() / (z * z));
    const Eigen::Vector3d dv(0.0, intrinsics.fy / z, -intrinsics.fy * point.y() / (z * z));
    CameraPointRow(camera.transform, du, world, world_jacobian, row_.data());
    system->AddDenseResidual(residual[0], weight, row_.data(), indices_.data(), values_.data());
    CameraPointRow(camera.transform, dv, world, world_jacobian, row_.data());
    system->AddDenseResidual(residual[1], weight, row_.data(), indices_.data(), values_.data());
  }
}

}  // namespace mocap
