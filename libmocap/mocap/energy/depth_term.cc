#include "mocap/energy/depth_term.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "mocap/core/parallel.h"

namespace mocap {
namespace {

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.distortion == b.distortion;
}

// The triangle's vertices in the camera frame, from the camera's transformed vertices.
inline void TriangleInCamera(const Eigen::Matrix3Xi& triangles, const Eigen::Matrix3Xd& vertices,
                             int triangle, int indices[3], Eigen::Vector3d corners[3]) {
  for (int k = 0; k < 3; ++k) {
    indices[k] = triangles(k, triangle);
    corners[k] = vertices.col(indices[k]);
  }
}

}  // namespace

Status DepthTermOptions::Validate() const {
  if (!(max_difference_m > 0) || !std::isfinite(max_difference_m)) {
    return Status::Error("depth term: max_difference_m must be positive");
  }
  if (stride < 0) return Status::Error("depth term: stride must be >= 0");
  if (!(min_cos_incidence >= 0 && min_cos_incidence < 1)) {
    return Status::Error("depth term: min_cos_incidence must be in [0, 1)");
  }
  return Status::Ok();
}

DepthTerm::DepthTerm(DepthTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

int DepthTerm::Stride(const CameraData& camera) const {
  return options_.stride > 0 ? options_.stride : std::max(1, camera.render_stride);
}

int DepthTerm::num_pixels(int camera) const {
  int count = 0;
  for (const Sample& sample : samples_) count += sample.camera == camera;
  return count;
}

Status DepthTerm::BeginFrame(const EnergyContext& context) {
  const BodyModel& body = *context.body;
  if (rigid_part_body_ != &body || static_cast<int>(rigid_part_.size()) != body.num_triangles()) {
    rigid_part_body_ = &body;
    rigid_part_.assign(body.num_triangles(), -1);
    for (int t = 0; t < body.num_triangles(); ++t) {
      int part = -1;
      bool rigid = true;
      for (int k = 0; k < 3 && rigid; ++k) {
        const SkinWeights& w = body.weights[body.triangles(k, t)];
        int only = -1;
        for (int i = 0; i < 4; ++i) {
          if (w.weights[i] == 0) continue;
          rigid &= only < 0 || only == w.parts[i];
          only = w.parts[i];
        }
        rigid &= only >= 0 && (part < 0 || part == only);
        part = only;
      }
      if (rigid) rigid_part_[t] = static_cast<int8_t>(part);
    }
  }
  const int n = static_cast<int>(context.cameras.size());
  rays_.resize(n);
  for (int c = 0; c < n; ++c) {
    const CameraData& camera = context.cameras[c];
    const int render_stride = std::max(1, camera.render_stride);
    if (Stride(camera) % render_stride != 0) {
      return Status::Error(name() + " term: stride " + std::to_string(Stride(camera)) +
                           " is not a multiple of the render stride " +
                           std::to_string(render_stride));
    }
    const CameraIntrinsics& intrinsics = camera.camera.intrinsics;
    PixelRays& rays = rays_[c];
    if (rays.built && SameIntrinsics(rays.intrinsics, intrinsics)) continue;
    rays = PixelRays();
    rays.intrinsics = intrinsics;
    rays.built = true;
    rays.separable = !intrinsics.HasDistortion();
    if (rays.separable) {
      // The arithmetic of Unproject without distortion, so the rays are the same bit for bit.
      for (int x = 0; x < intrinsics.width; ++x)
        rays.column_x.push_back((x - intrinsics.cx) / intrinsics.fx);
      for (int y = 0; y < intrinsics.height; ++y)
        rays.row_y.push_back((y - intrinsics.cy) / intrinsics.fy);
      continue;
    }
    rays.xy.Resize(intrinsics.width, intrinsics.height, Eigen::Vector2d::Zero());
    for (int y = 0; y < intrinsics.height; ++y) {
      for (int x = 0; x < intrinsics.width; ++x) {
        rays.xy(x, y) = intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0).head<2>();
      }
    }
  }
  return Status::Ok();
}

void DepthTerm::TransformVertices(const EnergyContext& context) {
  // Accumulate right after Associate is at the same state: the vertices are transformed already.
  const int n = static_cast<int>(context.cameras.size());
  if (context.state_serial != 0 && context.state_serial == camera_vertices_serial_ &&
      static_cast<int>(camera_vertices_.size()) == n) {
    return;
  }
  camera_vertices_.resize(n);
  ParallelForEach(n, context.threads, [&](int c) { TransformVertices(context, c); });
  camera_vertices_serial_ = context.state_serial;
}

void DepthTerm::TransformVertices(const EnergyContext& context, int c) {
  const CameraTransform& transform = context.cameras[c].transform;
  camera_vertices_[c].noalias() = transform.rotation * context.vertices;
  camera_vertices_[c].colwise() += transform.translation;
}

void DepthTerm::Associate(const EnergyContext& context) {
  CHECK_EQ(rays_.size(), context.cameras.size()) << "BeginFrame() was not called";
  // The cameras at once (each its own vertices and samples), then their samples in camera order:
  // the same residuals in the same order as one camera after the other.
  const int n = static_cast<int>(context.cameras.size());
  camera_vertices_.resize(n);
  camera_samples_.resize(n);
  ParallelForEach(n, context.threads, [&](int c) {
    TransformVertices(context, c);
    camera_samples_[c].clear();
    AssociateCamera(context, c, &camera_samples_[c]);
  });
  camera_vertices_serial_ = context.state_serial;
  samples_.clear();
  for (const std::vector<Sample>& samples : camera_samples_)
    samples_.insert(samples_.end(), samples.begin(), samples.end());
}

void DepthTerm::AssociateCamera(const EnergyContext& context, int c, std::vector<Sample>* samples) {
  // |cos incidence| >= min_cos without square roots: (n . d)^2 >= min_cos^2 |n|^2 |d|^2.
  const double min_cos2 = options_.min_cos_incidence * options_.min_cos_incidence;
  const CameraData& camera = context.cameras[c];
  CHECK(camera.observation != nullptr);
  const PreprocessedFrame& observation = *camera.observation;
  const RenderMaps& maps = camera.maps;
  const int width = camera.camera.intrinsics.width, height = camera.camera.intrinsics.height;
  if (maps.triangle.width() != width || maps.depth.width() != width) return;  // not rendered
  const bool have_silhouette = !maps.silhouette.empty();
  const int stride = Stride(camera);
  for (int y = 0; y < height; y += stride) {
    const float* observed_row = observation.depth.row(y);
    const uint8_t* foreground_row = observation.foreground.row(y);
    const int32_t* triangle_row = maps.triangle.row(y);
    const float* rendered_row = maps.depth.row(y);
    for (int x = 0; x < width; x += stride) {
      const int triangle = triangle_row[x];
      if (triangle < 0 || !foreground_row[x] || !(observed_row[x] > 0)) continue;
      if (have_silhouette && !maps.silhouette(x, y)) continue;
      if (!(std::abs(observed_row[x] - rendered_row[x]) < options_.max_difference_m)) continue;
      const Eigen::Vector2d ray = rays_[c](x, y);
      int vertices[3];
      Eigen::Vector3d corners[3];
      TriangleInCamera(context.body->triangles, camera_vertices_[c], triangle, vertices, corners);
      const Eigen::Vector3d normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
      const Eigen::Vector3d direction(ray.x(), ray.y(), 1.0);
      const double norms2 = normal.squaredNorm() * direction.squaredNorm();
      const double dot = normal.dot(direction);
      if (!(dot * dot >= min_cos2 * norms2) || norms2 == 0) continue;
      Sample sample;
      sample.ray = ray;
      sample.observed = observed_row[x];
      sample.camera = c;
      sample.triangle = triangle;
      sample.pixel = y * width + x;
      if (!context.body->confidence.empty()) {
        sample.confidence =
            (context.body->confidence[vertices[0]] + context.body->confidence[vertices[1]] +
             context.body->confidence[vertices[2]]) /
            3.0f;
      }
      samples->push_back(sample);
    }
  }
}

void DepthTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  CHECK_EQ(system->size(), context.layout.size());
  TransformVertices(context);
  accumulator_.Run(static_cast<int>(samples_.size()), context.threads, system,
                   [&](int begin, int end, NormalEquations* partial, AccumulateScratch* scratch) {
                     AccumulateSamples(context, begin, end, partial, scratch);
                   });
}

void DepthTerm::AccumulateSamples(const EnergyContext& context, int begin, int end,
                                  NormalEquations* system, AccumulateScratch* scratch) const {
  TwistAccumulator& twists = scratch->twists;
  if (!system->cost_only) twists.Begin(context);
  for (int i = begin; i < end; ++i) {
    const Sample& sample = samples_[i];
    const CameraData& camera = context.cameras[sample.camera];
    const int stride = Stride(camera);
    const double weight = this->weight() * stride * stride * sample.confidence;
    int vertices[3];
    Eigen::Vector3d corners[3];
    TriangleInCamera(context.body->triangles, camera_vertices_[sample.camera], sample.triangle,
                     vertices, corners);
    const Eigen::Vector3d e1 = corners[1] - corners[0], e2 = corners[2] - corners[0];
    const Eigen::Vector3d normal = e1.cross(e2);
    const Eigen::Vector3d direction(sample.ray.x(), sample.ray.y(), 1.0);
    const double normal_dot_ray = normal.dot(direction);
    if (normal_dot_ray == 0.0) continue;  // degenerate at this state: no defined depth
    const double z = normal.dot(corners[0]) / normal_dot_ray;
    const double residual = sample.observed - z;
    if (system->cost_only) {
      system->AddResidual(residual, weight, nullptr, nullptr, 0);
      continue;
    }
    // The surface point's motion: its part shares at the hit's barycentrics.
    const Eigen::Vector3d hit = z * direction;
    PartShares& shares = scratch->shares;
    const int rigid_part = rigid_part_[sample.triangle];
    if (rigid_part >= 0) {
      // One part moves the whole triangle: the hit itself, one share.
      shares.count = 1;
      shares.part[0] = rigid_part;
      shares.weight[0] = 1.0;
      shares.point[0] = camera.transform.Unapply(hit);
    } else {
      // Barycentrics of the hit: hit - c0 = u e1 + v e2.
      const double inverse_area2 = 1.0 / normal.squaredNorm();
      const double u = (hit - corners[0]).cross(e2).dot(normal) * inverse_area2;
      const double v = e1.cross(hit - corners[0]).dot(normal) * inverse_area2;
      const double barycentric[3] = {1.0 - u - v, u, v};
      SurfacePointShares(*context.body, context.posed, vertices, barycentric, 3, &shares);
    }
    // dr/dx = -dz/dx = -n / (n . ray).
    const Eigen::Vector3d gradient = -normal / normal_dot_ray;
    if (system->recorder != nullptr) {
      twists.Row(sample.camera, gradient, scratch->shares, scratch->row.data());
      system->AddDenseResidual(residual, weight, scratch->row.data(), scratch->indices.data(),
                               scratch->values.data());
    } else {
      twists.Add(sample.camera, residual, weight, gradient, scratch->shares);
    }
  }
  if (!system->cost_only) twists.AddTo(system);
}

}  // namespace mocap
