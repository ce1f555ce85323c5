#include "mocap/synth/kinect_noise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <glog/logging.h>

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Round half away from zero without a libm call (the build does not assume SSE4.1).
inline int64_t RoundToInt(double v) { return static_cast<int64_t>(v + (v >= 0 ? 0.5 : -0.5)); }

// Mean pixel count of the discs StampDiscs draws (radius uniform in 0..max_radius).
double MeanDiscArea(int max_radius) {
  double total = 0;
  for (int r = 0; r <= max_radius; ++r)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (dx * dx + dy * dy <= r * r + r) total += 1;
  return total / (max_radius + 1);
}

}  // namespace

Status KinectNoiseOptions::Validate() const {
  std::ostringstream m;
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!(std::isfinite(baseline) && baseline > 0)) {
    m << "baseline " << baseline << " must be positive";
  } else if (!finite_nonneg(disparity_subpixels)) {
    m << "disparity_subpixels " << disparity_subpixels << " must be >= 0";
  } else if (!(std::isfinite(min_depth) && std::isfinite(max_depth) && min_depth >= 0 &&
               min_depth < max_depth)) {
    m << "depth range " << min_depth << ".." << max_depth << " is not a valid interval";
  } else if (!(finite_nonneg(axial_a) && finite_nonneg(axial_b) && std::isfinite(axial_z0) &&
               finite_nonneg(axial_angle_c) && finite_nonneg(axial_noise_scale))) {
    m << "axial noise coefficients must be finite and >= 0";
  } else if (!(max_noise_angle_deg > 0 && max_noise_angle_deg < 90)) {
    m << "max_noise_angle_deg " << max_noise_angle_deg << " must be in (0, 90)";
  } else if (!(grazing_start_deg >= 0 && grazing_start_deg <= grazing_end_deg &&
               grazing_end_deg <= 90)) {
    m << "grazing angles " << grazing_start_deg << ".." << grazing_end_deg
      << " must satisfy 0 <= start <= end <= 90";
  } else if (!finite_nonneg(edge_jitter_px) || edge_band_px < 0 ||
             !(std::isfinite(edge_depth_jump) && edge_depth_jump > 0)) {
    m << "edge jitter options must be >= 0 (and edge_depth_jump > 0)";
  } else if (!(hole_fraction >= 0 && hole_fraction <= 1) || hole_max_radius_px < 0) {
    m << "hole_fraction " << hole_fraction << " must be in [0, 1], hole_max_radius_px >= 0";
  } else if (!(interference_fraction >= 0 && interference_fraction <= 1) ||
             interference_max_radius_px < 0) {
    m << "interference_fraction " << interference_fraction
      << " must be in [0, 1], interference_max_radius_px >= 0";
  }
  if (m.str().empty()) return Status::Ok();
  return Status::Error(m.str());
}

double KinectAxialSigma(const KinectNoiseOptions& o, double z, double incidence) {
  const double dz = z - o.axial_z0;
  double sigma = o.axial_a + o.axial_b * dz * dz;
  const double theta = std::min(std::abs(incidence), o.max_noise_angle_deg * kDegToRad);
  const double rest = kPi / 2 - theta;
  sigma += o.axial_angle_c / std::sqrt(std::max(z, 1e-3)) * theta * theta / (rest * rest);
  return sigma * o.axial_noise_scale;
}

double QuantizeDepthByDisparity(const KinectNoiseOptions& o, double focal, double z) {
  if (o.disparity_subpixels <= 0 || !(z > 0)) return z;
  const double fb = focal * o.baseline;
  const double levels = static_cast<double>(RoundToInt(fb / z * o.disparity_subpixels));
  if (levels <= 0) return 0.0;  // beyond the last disparity level: no measurement
  return fb * o.disparity_subpixels / levels;
}

double DisparityDepthStep(const KinectNoiseOptions& o, double focal, double z) {
  if (o.disparity_subpixels <= 0) return 0.0;
  return z * z / (o.disparity_subpixels * focal * o.baseline);
}

uint32_t NoiseSeed(uint64_t seed, int camera, int frame) {
  uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ static_cast<uint64_t>(static_cast<uint32_t>(camera)));
  h = SplitMix64(h ^ (static_cast<uint64_t>(static_cast<uint32_t>(frame)) << 20));
  return static_cast<uint32_t>(h ^ (h >> 32));
}

Camera ProjectorCamera(const Camera& depth_camera, const KinectNoiseOptions& options) {
  Camera projector = depth_camera;
  projector.name = depth_camera.name + "_projector";
  projector.world_from_camera =
      depth_camera.world_from_camera * Eigen::Translation3d(options.baseline, 0, 0);
  return projector;
}

void ComputeProjectorShadows(const CameraIntrinsics& camera, const FloatImage& depth,
                             double baseline, LabelImage* lit) {
  CHECK_EQ(depth.width(), camera.width);
  CHECK_EQ(depth.height(), camera.height);
  if (lit->width() != camera.width || lit->height() != camera.height)
    lit->Resize(camera.width, camera.height);
  // In pixels: projector column = x - f b / z. A tolerance of 0.05 px keeps a surface that the
  // projector sees almost edge on from shadowing itself through rounding.
  const double fb = camera.fx * baseline;
  const double tolerance = 0.05;
  for (int y = 0; y < camera.height; ++y) {
    const float* z = depth.row(y);
    uint8_t* out = lit->row(y);
    double nearest_right = std::numeric_limits<double>::infinity();
    for (int x = camera.width - 1; x >= 0; --x) {
      if (!(z[x] > 0)) {
        out[x] = 0;
        continue;
      }
      const double column = x - fb / z[x];
      out[x] = nearest_right < column - tolerance ? 0 : 1;
      nearest_right = std::min(nearest_right, column);
    }
  }
}

void ComputeProjectorVisibility(const CameraIntrinsics& camera, const FloatImage& camera_depth,
                                const Eigen::Isometry3d& projector_from_camera,
                                const CameraIntrinsics& projector,
                                const FloatImage& projector_depth, bool lit_outside_image,
                                LabelImage* lit) {
  CHECK_EQ(camera_depth.width(), camera.width);
  CHECK_EQ(camera_depth.height(), camera.height);
  CHECK_EQ(projector_depth.width(), projector.width);
  CHECK_EQ(projector_depth.height(), projector.height);
  if (lit->width() != camera.width || lit->height() != camera.height)
    lit->Resize(camera.width, camera.height);
  const int pw = projector.width, ph = projector.height;
  // Without distortion (the Kinect) the unprojection and projection are a few multiplications;
  // the general path goes through CameraIntrinsics.
  const bool pinhole = !camera.HasDistortion() && !projector.HasDistortion();
  const Eigen::Matrix3d rotation = projector_from_camera.linear();
  const Eigen::Vector3d translation = projector_from_camera.translation();
  for (int y = 0; y < camera.height; ++y) {
    const float* depth_row = camera_depth.row(y);
    uint8_t* lit_row = lit->row(y);
    const double ny = (y - camera.cy) / camera.fy;
    for (int x = 0; x < camera.width; ++x) {
      const double z = depth_row[x];
      if (!(z > 0)) {
        lit_row[x] = 0;
        continue;
      }
      Eigen::Vector3d q;
      Eigen::Vector2d uv;
      bool in_front;
      if (pinhole) {
        q = rotation * Eigen::Vector3d((x - camera.cx) / camera.fx * z, ny * z, z) + translation;
        in_front = q.z() > 1e-9;
        if (in_front)
          uv = {projector.fx * q.x() / q.z() + projector.cx,
                projector.fy * q.y() / q.z() + projector.cy};
      } else {
        q = projector_from_camera * camera.Unproject(Eigen::Vector2d(x, y), z);
        in_front = projector.Project(q, &uv);
      }
      if (!in_front ||
          !(uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() <= pw - 0.5 && uv.y() <= ph - 0.5)) {
        lit_row[x] = lit_outside_image ? 1 : 0;
        continue;
      }
      // uv >= -0.5 here, so truncating uv + 1 is floor(uv) + 1.
      const int x0 = std::clamp(static_cast<int>(uv.x() + 1.0) - 1, 0, pw - 1);
      const int y0 = std::clamp(static_cast<int>(uv.y() + 1.0) - 1, 0, ph - 1);
      const int x1 = std::min(x0 + 1, pw - 1), y1 = std::min(y0 + 1, ph - 1);
      // The farthest of the four neighbours: at an occluder's border the background wins, so a
      // shadow is never wider than the geometry makes it. No hit (0) means nothing in the way.
      const float d00 = projector_depth(x0, y0), d10 = projector_depth(x1, y0),
                  d01 = projector_depth(x0, y1), d11 = projector_depth(x1, y1);
      if (!(d00 > 0 && d10 > 0 && d01 > 0 && d11 > 0)) {
        lit_row[x] = 1;
        continue;
      }
      const double far = std::max(std::max(d00, d10), std::max(d01, d11));
      lit_row[x] = q.z() <= far + 0.01 + 0.005 * q.z() ? 1 : 0;
    }
  }
}

void ExactDepthMm(const FloatImage& depth, DepthImage* depth_mm) {
  if (depth_mm->width() != depth.width() || depth_mm->height() != depth.height())
    depth_mm->Resize(depth.width(), depth.height());
  const size_t n = depth.size();
  const float* in = depth.data();
  uint16_t* out = depth_mm->data();
  for (size_t i = 0; i < n; ++i) {
    const double mm = static_cast<double>(in[i]) * 1000.0;
    out[i] = (mm >= 0.5 && mm < 65535.5) ? static_cast<uint16_t>(RoundToInt(mm)) : 0;
  }
}

KinectNoise::KinectNoise(const KinectNoiseOptions& options) : options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << "KinectNoiseOptions: " << status.message();
  const double max_theta = options_.max_noise_angle_deg * kDegToRad;
  const int n = static_cast<int>(angular_table_.size()) - 1;
  for (int i = 0; i <= n; ++i) {
    const double theta = std::min(std::acos(static_cast<double>(i) / n), max_theta);
    const double rest = kPi / 2 - theta;
    angular_table_[i] = static_cast<float>(theta * theta / (rest * rest));
  }
}

double KinectNoise::AngularFactor(double cos_incidence) const {
  const int n = static_cast<int>(angular_table_.size()) - 1;
  const double t = std::clamp(cos_incidence, 0.0, 1.0) * n;
  const int i = std::min(static_cast<int>(t), n - 1);
  const double a = t - i;
  return (1 - a) * angular_table_[i] + a * angular_table_[i + 1];
}

double KinectNoise::Uniform() {
  // 32 random bits to (0, 1); mt19937's output sequence is fixed by the standard, so this is
  // portable (std::uniform_real_distribution is not).
  return (static_cast<double>(rng_()) + 0.5) * (1.0 / 4294967296.0);
}

double KinectNoise::Gaussian() {
  // Marsaglia's polar method: exact, portable, two values per accepted pair.
  if (has_spare_gaussian_) {
    has_spare_gaussian_ = false;
    return spare_gaussian_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_gaussian_ = v * factor;
  has_spare_gaussian_ = true;
  return u * factor;
}

void KinectNoise::PrepareRays(const CameraIntrinsics& intrinsics) {
  const CameraIntrinsics& r = ray_intrinsics_;
  if (rays_ready_ && r.width == intrinsics.width && r.height == intrinsics.height &&
      r.fx == intrinsics.fx && r.fy == intrinsics.fy && r.cx == intrinsics.cx &&
      r.cy == intrinsics.cy && r.distortion == intrinsics.distortion)
    return;
  ray_intrinsics_ = intrinsics;
  rays_.Resize(intrinsics.width, intrinsics.height, Eigen::Vector3f::Zero());
  for (int y = 0; y < intrinsics.height; ++y)
    for (int x = 0; x < intrinsics.width; ++x)
      rays_(x, y) = intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0).normalized().cast<float>();
  rays_ready_ = true;
}

void KinectNoise::FindEdgeBand(const FloatImage& depth, const LabelImage* projector_lit) {
  const int w = depth.width(), h = depth.height();
  if (edge_.width() != w || edge_.height() != h) {
    edge_.Resize(w, h);
    band_.Resize(w, h);
  }
  edge_.Fill(0);
  const float jump = static_cast<float>(options_.edge_depth_jump);
  const bool use_lit = projector_lit != nullptr && options_.projector_shadows;
  auto differ = [&](int xa, int ya, int xb, int yb) {
    const float a = depth(xa, ya), b = depth(xb, yb);
    const bool va = a > 0, vb = b > 0;
    if (va != vb) return true;
    if (!va) return false;
    if (std::abs(a - b) > jump) return true;
    return use_lit && (*projector_lit)(xa, ya) != (*projector_lit)(xb, yb);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w && differ(x, y, x + 1, y)) edge_(x, y) = edge_(x + 1, y) = 1;
      if (y + 1 < h && differ(x, y, x, y + 1)) edge_(x, y) = edge_(x, y + 1) = 1;
    }
  }
  dilation_.Apply(edge_, options_.edge_band_px, &band_);
}

void KinectNoise::StampDiscs(double fraction, int max_radius, const LabelImage* mask,
                             DepthImage* depth_mm) {
  if (fraction <= 0) return;
  const int w = depth_mm->width(), h = depth_mm->height();
  const double expected = fraction * w * h / MeanDiscArea(max_radius);
  int count = static_cast<int>(expected);
  if (Uniform() < expected - count) ++count;
  for (int i = 0; i < count; ++i) {
    const int cx = std::min(static_cast<int>(Uniform() * w), w - 1);
    const int cy = std::min(static_cast<int>(Uniform() * h), h - 1);
    const int r = std::min(static_cast<int>(Uniform() * (max_radius + 1)), max_radius);
    for (int dy = -r; dy <= r; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= h) continue;
      for (int dx = -r; dx <= r; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= w || dx * dx + dy * dy > r * r + r) continue;
        if (mask == nullptr || (*mask)(x, y)) (*depth_mm)(x, y) = 0;
      }
    }
  }
}

void KinectNoise::Apply(const CameraIntrinsics& intrinsics, const FloatImage& depth,
                        const NormalImage& normals, const LabelImage* projector_lit,
                        const LabelImage* other_projector_lit, uint32_t seed,
                        DepthImage* depth_mm) {
  const int w = intrinsics.width, h = intrinsics.height;
  CHECK_EQ(depth.width(), w);
  CHECK_EQ(depth.height(), h);
  CHECK_EQ(normals.width(), w);
  CHECK_EQ(normals.height(), h);
  if (projector_lit) CHECK(projector_lit->width() == w && projector_lit->height() == h);
  if (other_projector_lit)
    CHECK(other_projector_lit->width() == w && other_projector_lit->height() == h);
  if (depth_mm->width() != w || depth_mm->height() != h) depth_mm->Resize(w, h);

  rng_.seed(seed);
  has_spare_gaussian_ = false;
  PrepareRays(intrinsics);
  const bool jitter = options_.edge_jitter_px > 0;
  if (jitter) FindEdgeBand(depth, projector_lit);
  const bool shadows = options_.projector_shadows && projector_lit != nullptr;

  const double grazing_start = options_.grazing_start_deg * kDegToRad;
  const double grazing_end = options_.grazing_end_deg * kDegToRad;
  const double cos_grazing_start = std::cos(grazing_start);
  const double min_mm = options_.min_depth * 1000.0, max_mm = options_.max_depth * 1000.0;
  const double jitter_sigma = options_.edge_jitter_px;
  const KinectNoiseOptions& o = options_;
  const double fb8 = intrinsics.fx * o.baseline * o.disparity_subpixels;
  const bool quantize = o.disparity_subpixels > 0;

  for (int y = 0; y < h; ++y) {
    uint16_t* out = depth_mm->row(y);
    for (int x = 0; x < w; ++x) {
      int sx = x, sy = y;
      if (jitter && band_(x, y)) {
        sx = std::clamp(x + static_cast<int>(RoundToInt(Gaussian() * jitter_sigma)), 0, w - 1);
        sy = std::clamp(y + static_cast<int>(RoundToInt(Gaussian() * jitter_sigma)), 0, h - 1);
      }
      const double z = depth(sx, sy);
      if (!(z > 0) || (shadows && !(*projector_lit)(sx, sy))) {
        out[x] = 0;
        continue;
      }
      const Eigen::Vector3f& n = normals(sx, sy);
      const float n_norm2 = n.squaredNorm();
      double cos_incidence = 1.0;
      if (n_norm2 > 0)
        cos_incidence = std::min(1.0f, std::abs(n.dot(rays_(x, y))) / std::sqrt(n_norm2));
      if (cos_incidence < cos_grazing_start) {
        const double theta = std::acos(cos_incidence);
        const double p = grazing_end > grazing_start
                             ? (theta - grazing_start) / (grazing_end - grazing_start)
                             : 1.0;
        if (p >= 1.0 || Uniform() < p) {
          out[x] = 0;
          continue;
        }
      }
      // KinectAxialSigma with the angular factor from the table.
      const double dz = z - o.axial_z0;
      const double sigma =
          (o.axial_a + o.axial_b * dz * dz +
           o.axial_angle_c / std::sqrt(std::max(z, 1e-3)) * AngularFactor(cos_incidence)) *
          o.axial_noise_scale;
      double measured = z + sigma * Gaussian();
      if (quantize) {
        // QuantizeDepthByDisparity, inline: disparity levels of 1/8 px.
        const int64_t levels = measured > 0 ? RoundToInt(fb8 / measured) : 0;
        measured = levels > 0 ? fb8 / static_cast<double>(levels) : 0.0;
      }
      const double mm = measured * 1000.0;
      out[x] = (mm >= min_mm && mm <= max_mm && mm >= 0.5 && mm < 65535.5)
                   ? static_cast<uint16_t>(RoundToInt(mm))
                   : 0;
    }
  }
  StampDiscs(options_.hole_fraction, options_.hole_max_radius_px, nullptr, depth_mm);
  if (other_projector_lit != nullptr)
    StampDiscs(options_.interference_fraction, options_.interference_max_radius_px,
               other_projector_lit, depth_mm);
}

}  // namespace mocap
