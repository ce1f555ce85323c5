#include "mocap/energy/extra_term.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "mocap/body/skinning.h"

namespace mocap {

Status ExtraTermOptions::Validate() const {
  if (!(min_difference_m > 0) || !std::isfinite(min_difference_m)) {
    return Status::Error("extra term: min_difference_m must be positive");
  }
  if (stride < 0) return Status::Error("extra term: stride must be >= 0");
  if (neighbours < 1 || neighbours > 64) {
    return Status::Error("extra term: neighbours must be in [1, 64]");
  }
  if (!(max_normal_angle_deg >= 0 && max_normal_angle_deg <= 180)) {
    return Status::Error("extra term: max_normal_angle_deg must be in [0, 180]");
  }
  if (!(max_distance_m > 0) || !std::isfinite(max_distance_m)) {
    return Status::Error("extra term: max_distance_m must be positive");
  }
  if (!(grid_cell_m > 0) || !std::isfinite(grid_cell_m)) {
    return Status::Error("extra term: grid_cell_m must be positive");
  }
  if (!(tree_rebuild_distance_m >= 0) || !std::isfinite(tree_rebuild_distance_m)) {
    return Status::Error("extra term: tree_rebuild_distance_m must be finite and >= 0");
  }
  return Status::Ok();
}

ExtraTerm::ExtraTerm(ExtraTermOptions options, double weight, std::string name)
    : Term(std::move(name), weight), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
}

ExtraTerm::~ExtraTerm() = default;

int ExtraTerm::Stride(const CameraData& camera) const {
  return options_.stride > 0 ? options_.stride : std::max(1, camera.render_stride);
}

int ExtraTerm::num_points(int camera) const {
  int count = 0;
  for (const Match& match : matches_) count += match.camera == camera;
  return count;
}

Status ExtraTerm::BeginFrame(const EnergyContext& context) {
  for (const CameraData& camera : context.cameras) {
    const int render_stride = std::max(1, camera.render_stride);
    if (Stride(camera) % render_stride != 0) {
      return Status::Error(name() + " term: stride " + std::to_string(Stride(camera)) +
                           " is not a multiple of the render stride " +
                           std::to_string(render_stride));
    }
  }
  return Status::Ok();
}

void ExtraTerm::Associate(const EnergyContext& context) {
  matches_.clear();
  num_candidates_ = 0;

  // The candidates: observed points in regions 2 and 4, mapped into the body's world frame as
  // their camera sees it (through C_c^-1), so that one tree serves every camera.
  queries_.clear();
  query_camera_.clear();
  query_point_.clear();
  for (int c = 0; c < static_cast<int>(context.cameras.size()); ++c) {
    const CameraData& camera = context.cameras[c];
    CHECK(camera.observation != nullptr);
    const PreprocessedFrame& observation = *camera.observation;
    const RenderMaps& maps = camera.maps;
    const int width = camera.camera.intrinsics.width;
    const bool rendered = maps.triangle.width() == width && maps.depth.width() == width;
    const bool have_silhouette = !maps.silhouette.empty();
    const int stride = Stride(camera);
    for (size_t k = 0; k < observation.points.size(); ++k) {
      const int pixel = observation.point_pixels[k];
      const int x = pixel % width, y = pixel / width;
      if (x % stride != 0 || y % stride != 0) continue;
      if (rendered && maps.triangle(x, y) >= 0 && (!have_silhouette || maps.silhouette(x, y))) {
        const float observed = observation.depth(x, y);
        if (std::abs(observed - maps.depth(x, y)) < options_.min_difference_m) continue;
      }
      const Eigen::Vector3d world = camera.transform.Unapply(observation.points[k].cast<double>());
      queries_.push_back(static_cast<float>(world.x()));
      queries_.push_back(static_cast<float>(world.y()));
      queries_.push_back(static_cast<float>(world.z()));
      query_camera_.push_back(c);
      query_point_.push_back(static_cast<int>(k));
    }
  }
  num_candidates_ = static_cast<int>(query_point_.size());
  if (num_candidates_ == 0) return;

  // The tree over the skinned vertices that have a normal, kept while no vertex has moved more
  // than tree_rebuild_distance_m since its build (tree_points_ holds the positions it has).
  bool rebuild = grid_.empty() || tree_body_vertices_ != context.vertices.cols() ||
                 options_.tree_rebuild_distance_m == 0.0;
  if (!rebuild) {
    const float limit2 =
        static_cast<float>(options_.tree_rebuild_distance_m * options_.tree_rebuild_distance_m);
    for (size_t i = 0; i < tree_vertices_.size() && !rebuild; ++i) {
      const int v = tree_vertices_[i];
      const float dx = static_cast<float>(context.vertices(0, v)) - tree_points_[3 * i];
      const float dy = static_cast<float>(context.vertices(1, v)) - tree_points_[3 * i + 1];
      const float dz = static_cast<float>(context.vertices(2, v)) - tree_points_[3 * i + 2];
      rebuild = !(dx * dx + dy * dy + dz * dz <= limit2);
    }
  }
  if (rebuild) {
    grid_.Clear();
    tree_points_.clear();
    tree_vertices_.clear();
    tree_body_vertices_ = static_cast<int>(context.vertices.cols());
    for (int v = 0; v < context.vertices.cols(); ++v) {
      if (context.normals.col(v).squaredNorm() == 0) continue;
      for (int k = 0; k < 3; ++k)
        tree_points_.push_back(static_cast<float>(context.vertices(k, v)));
      tree_vertices_.push_back(v);
    }
    if (tree_vertices_.empty()) return;
    // A grid, not a kd-tree: the index is rebuilt at every linearisation over ~12 k vertices and
    // asked for a few hundred to a few thousand points, so building is what costs, and a
    // counting sort into cells is linear (the search is exact either way; docs/tracking.md
    // "Speed").
    grid_.Build(tree_points_.data(), static_cast<int>(tree_vertices_.size()),
                static_cast<float>(options_.grid_cell_m));
    ++num_tree_builds_;
  }
  const int num_tree = static_cast<int>(tree_vertices_.size());
  if (num_tree == 0) return;

  const int k = std::min(options_.neighbours, num_tree);
  grid_.NearestOfEach(queries_.data(), num_candidates_, k, options_.max_distance_m, &knn_indices_,
                      &knn_distances_);

  const double max_distance2 = options_.max_distance_m * options_.max_distance_m;
  const double min_cos = std::cos(options_.max_normal_angle_deg * M_PI / 180.0);
  for (int q = 0; q < num_candidates_; ++q) {
    const CameraData& camera = context.cameras[query_camera_[q]];
    const PreprocessedFrame& observation = *camera.observation;
    const Eigen::Vector3d observed_normal =
        observation.point_normals[query_point_[q]].cast<double>();
    for (int j = 0; j < k; ++j) {
      const int slot = knn_indices_[static_cast<size_t>(q) * k + j];
      if (slot < 0 || knn_distances_[static_cast<size_t>(q) * k + j] > max_distance2)
        break;  // sorted
      const int vertex = tree_vertices_[slot];
      const Eigen::Vector3d normal = camera.transform.rotation * context.normals.col(vertex);
      if (normal.dot(observed_normal) < min_cos) continue;
      Match match;
      match.point = observation.points[query_point_[q]].cast<double>();
      match.normal = normal;
      match.camera = query_camera_[q];
      match.vertex = vertex;
      match.confidence = context.body->VertexConfidence(vertex);
      matches_.push_back(match);
      break;
    }
  }
}

void ExtraTerm::Accumulate(const EnergyContext& context, NormalEquations* system) {
  CHECK_EQ(system->size(), context.layout.size());
  accumulator_.Run(static_cast<int>(matches_.size()), context.threads, system,
                   [&](int begin, int end, NormalEquations* partial, AccumulateScratch* scratch) {
                     AccumulateMatches(context, begin, end, partial, scratch);
                   });
}

void ExtraTerm::AccumulateMatches(const EnergyContext& context, int begin, int end,
                                  NormalEquations* system, AccumulateScratch* scratch) const {
  TwistAccumulator& twists = scratch->twists;
  if (!system->cost_only) twists.Begin(context);
  const double one = 1.0;
  for (int i = begin; i < end; ++i) {
    const Match& match = matches_[i];
    const CameraData& camera = context.cameras[match.camera];
    const int stride = Stride(camera);
    const double weight = this->weight() * stride * stride * match.confidence;
    const Eigen::Vector3d world = context.vertices.col(match.vertex);
    const double residual = match.normal.dot(camera.transform.Apply(world) - match.point);
    if (system->cost_only) {
      system->AddResidual(residual, weight, nullptr, nullptr, 0);
      continue;
    }
    const int vertex = match.vertex;
    SurfacePointShares(*context.body, context.posed, &vertex, &one, 1, &scratch->shares);
    if (system->recorder != nullptr) {
      twists.Row(match.camera, match.normal, scratch->shares, scratch->row.data());
      system->AddDenseResidual(residual, weight, scratch->row.data(), scratch->indices.data(),
                               scratch->values.data());
    } else {
      twists.Add(match.camera, residual, weight, match.normal, scratch->shares);
    }
  }
  if (!system->cost_only) twists.AddTo(system);
}

}  // namespace mocap
