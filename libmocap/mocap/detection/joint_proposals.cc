#include "mocap/detection/joint_proposals.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "mocap/render/renderer.h"

namespace mocap {

namespace {
// Rounds of LearnDepthOffsets' refinement through the mean shift.
constexpr int kRefinementRounds = 3;
}  // namespace

PartCentres RestPartCentres(const BodyModel& body) {
  std::array<Eigen::Vector3d, kNumParts> sum;
  std::array<double, kNumParts> area;
  sum.fill(Eigen::Vector3d::Zero());
  area.fill(0.0);
  for (int f = 0; f < body.num_triangles(); ++f) {
    const Eigen::Vector3d a = body.rest_vertices.col(body.triangles(0, f));
    const Eigen::Vector3d b = body.rest_vertices.col(body.triangles(1, f));
    const Eigen::Vector3d c = body.rest_vertices.col(body.triangles(2, f));
    const double third = (b - a).cross(c - a).norm() / 6.0;
    for (int k = 0; k < 3; ++k) {
      const int v = body.triangles(k, f);
      const int label = v < static_cast<int>(body.labels.size()) ? body.labels[v] : kNumParts;
      if (label >= kNumParts) continue;
      sum[label] += third * body.rest_vertices.col(v);
      area[label] += third;
    }
  }
  PartCentres centres;
  for (int p = 0; p < kNumParts; ++p) {
    centres[p] = area[p] > 0 ? Eigen::Vector3d(sum[p] / area[p])
                             : body.skeleton.rest_joint_centre(PartFromIndex(p));
  }
  return centres;
}

PartCentres PosedPartCentres(const Skeleton& skeleton, const PartCentres& rest_centres,
                             const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(skeleton, pose);
  PartCentres world;
  for (int p = 0; p < kNumParts; ++p) {
    world[p] = posed.world_from_rest(PartFromIndex(p)) * rest_centres[p];
  }
  return world;
}

std::array<double, kNumParts> JointProposalOptions::UniformTable(double value) {
  std::array<double, kNumParts> table;
  table.fill(value);
  return table;
}

std::array<double, kNumParts> JointProposalOptions::DefaultBandwidths() {
  // pelvis, abdomen, chest, head, upper arm, forearm, hand (left, right), thigh, shank, foot (...)
  return {0.15, 0.08, 0.12, 0.06, 0.10, 0.08, 0.05, 0.10,
          0.08, 0.05, 0.15, 0.15, 0.08, 0.15, 0.15, 0.08};
}

std::array<double, kNumParts> JointProposalOptions::DefaultDepthOffsets() {
  // LearnDepthOffsets on 30 noise-free random poses of the default body seen by two Kinect v1
  // cameras, with the default bandwidths, left and right averaged (the test
  // JointProposalsTest.LearnedOffsetsReduceTheError prints the learned table).
  return {0.090, 0.095, 0.100, 0.065, 0.037, 0.033, 0.022, 0.037,
          0.033, 0.022, 0.060, 0.038, 0.050, 0.060, 0.038, 0.050};
}

Status JointProposalOptions::Validate() const {
  auto error = [](const std::string& what) {
    return Status::Error("JointProposalOptions: " + what);
  };
  if (stride < 1) return error("stride must be >= 1");
  for (int p = 0; p < kNumParts; ++p) {
    if (!(bandwidth[p] > 0) || !std::isfinite(bandwidth[p])) {
      return error(std::string("bandwidth of ") + PartName(PartFromIndex(p)) +
                   " must be positive and finite");
    }
    if (!std::isfinite(depth_offset[p])) {
      return error(std::string("depth_offset of ") + PartName(PartFromIndex(p)) +
                   " must be finite");
    }
  }
  if (num_seeds < 1) return error("num_seeds must be >= 1");
  if (max_iterations < 1) return error("max_iterations must be >= 1");
  if (!(convergence > 0)) return error("convergence must be positive");
  if (min_points < 1) return error("min_points must be >= 1");
  if (!(min_normal_cos >= -1 && min_normal_cos <= 1)) {
    return error("min_normal_cos must be in [-1, 1]");
  }
  if (normal_step < 1) return error("normal_step must be >= 1");
  if (!(max_depth_jump > 0)) return error("max_depth_jump must be positive");
  if (!(min_probability >= 0 && min_probability <= 1)) {
    return error("min_probability must be in [0, 1]");
  }
  if (!(alternative_min_ratio >= 0 && alternative_min_ratio <= 1)) {
    return error("alternative_min_ratio must be in [0, 1]");
  }
  if (max_points_per_part < 1) return error("max_points_per_part must be >= 1");
  return Status::Ok();
}

namespace {

Status CheckView(const LabelledView& view, size_t index) {
  const std::string name = "view " + std::to_string(index);
  if (view.camera == nullptr || view.depth == nullptr || view.labels == nullptr) {
    return Status::Error(name + ": camera, depth and labels must be given");
  }
  MOCAP_RETURN_IF_ERROR(view.camera->intrinsics.Validate().WithContext(name + " (camera '" +
                                                                       view.camera->name + "')"));
  const int width = view.camera->intrinsics.width, height = view.camera->intrinsics.height;
  auto sized = [&](int w, int h) { return w == width && h == height; };
  if (!sized(view.depth->width(), view.depth->height()) ||
      !sized(view.labels->width(), view.labels->height()) ||
      (view.probabilities != nullptr &&
       !sized(view.probabilities->width(), view.probabilities->height()))) {
    return Status::Error(name + ": depth, labels and probabilities must be " +
                         std::to_string(width) + "x" + std::to_string(height) + " like the camera");
  }
  return Status::Ok();
}

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.distortion == b.distortion;
}

// Mean shift of one part's points from a seed; returns the mode and its density (sum w K).
Eigen::Vector3f MeanShift(const std::vector<JointProposer::Point>& points, Eigen::Vector3f mode,
                          float bandwidth, int max_iterations, float convergence, float* density) {
  const float inv_two_sigma2 = 1.0f / (2.0f * bandwidth * bandwidth);
  const float cutoff2 = 9.0f * bandwidth * bandwidth;  // beyond 3 sigma K < 0.011
  for (int iteration = 0; iteration <= max_iterations; ++iteration) {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    float total = 0.0f;
    for (const JointProposer::Point& point : points) {
      const float d2 = (point.position - mode).squaredNorm();
      if (d2 > cutoff2) continue;
      const float k = point.weight * std::exp(-d2 * inv_two_sigma2);
      sum += k * point.position;
      total += k;
    }
    *density = total;
    if (total <= 0.0f || iteration == max_iterations) break;
    const Eigen::Vector3f next = sum / total;
    const float step = (next - mode).norm();
    mode = next;
    if (step < convergence) {
      // Density at the final mode (one more pass: the loop's value is the previous point's).
      float final_total = 0.0f;
      for (const JointProposer::Point& point : points) {
        const float d2 = (point.position - mode).squaredNorm();
        if (d2 <= cutoff2) final_total += point.weight * std::exp(-d2 * inv_two_sigma2);
      }
      *density = final_total;
      break;
    }
  }
  return mode;
}

}  // namespace

Status JointProposer::Gather(const std::vector<LabelledView>& views,
                             const JointProposalOptions& options) {
  for (auto& points : points_) points.clear();
  for (size_t v = 0; v < views.size(); ++v) MOCAP_RETURN_IF_ERROR(CheckView(views[v], v));
  ray_intrinsics_.resize(views.size());
  rays_.resize(views.size());

  for (size_t v = 0; v < views.size(); ++v) {
    const LabelledView& view = views[v];
    const CameraIntrinsics& k = view.camera->intrinsics;
    Image<Eigen::Vector3f>& rays = rays_[v];
    if (rays.empty() || !SameIntrinsics(ray_intrinsics_[v], k)) {
      ray_intrinsics_[v] = k;
      rays.Resize(k.width, k.height, Eigen::Vector3f::Zero());
      const bool distorted = k.HasDistortion();
      for (int y = 0; y < k.height; ++y) {
        for (int x = 0; x < k.width; ++x) {
          rays(x, y) = (distorted ? k.Unproject(Eigen::Vector2d(x, y), 1.0)
                                  : Eigen::Vector3d((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0))
                           .cast<float>();
        }
      }
    }
    const Eigen::Matrix3f world_rotation = view.camera->world_from_camera.linear().cast<float>();
    const Eigen::Vector3f world_origin = view.camera->world_from_camera.translation().cast<float>();
    const FloatImage& depth = *view.depth;
    const int width = depth.width(), height = depth.height();
    const int step = options.normal_step;
    const float max_jump = static_cast<float>(options.max_depth_jump);
    // Pixel area on a fronto-parallel surface at depth z: z^2 / (fx fy) per pixel, times the
    // stride^2 pixels each sample stands for.
    const float area_scale = static_cast<float>(options.stride * options.stride / (k.fx * k.fy));

    // The camera-frame point of a neighbour, or false when it has no depth or is another surface.
    auto neighbour = [&](int x, int y, float z, Eigen::Vector3d* point) {
      if (!depth.Contains(x, y)) return false;
      const float zn = depth(x, y);
      if (!(zn > 0.0f) || std::abs(zn - z) > max_jump) return false;
      *point = rays(x, y).cast<double>() * zn;
      return true;
    };
    // The derivative of the surface along one image axis: central, else one-sided.
    auto tangent = [&](int x, int y, int dx, int dy, float z, const Eigen::Vector3d& centre,
                       Eigen::Vector3d* t) {
      Eigen::Vector3d plus, minus;
      const bool has_plus = neighbour(x + dx, y + dy, z, &plus);
      const bool has_minus = neighbour(x - dx, y - dy, z, &minus);
      if (has_plus && has_minus) {
        *t = plus - minus;
      } else if (has_plus) {
        *t = plus - centre;
      } else if (has_minus) {
        *t = centre - minus;
      } else {
        return false;
      }
      return true;
    };

    for (int y = 0; y < height; y += options.stride) {
      const uint8_t* labels = view.labels->row(y);
      const float* depths = depth.row(y);
      for (int x = 0; x < width; x += options.stride) {
        const int label = labels[x];
        if (label >= kNumParts) continue;
        const float z = depths[x];
        if (!(z > 0.0f) || !std::isfinite(z)) continue;
        const std::array<float, kNumParts>* distribution =
            view.probabilities != nullptr ? &(*view.probabilities)(x, y) : nullptr;
        if (distribution != nullptr && !options.soft_assignment &&
            !((*distribution)[label] > 0.0f && (*distribution)[label] >= options.min_probability)) {
          continue;
        }
        const Eigen::Vector3d centre = rays(x, y).cast<double>() * z;
        Eigen::Vector3d tx, ty;
        if (!tangent(x, y, step, 0, z, centre, &tx) || !tangent(x, y, 0, step, z, centre, &ty)) {
          continue;
        }
        // ty x tx faces the camera (-z) on a fronto-parallel plane (x right, y down).
        const Eigen::Vector3d normal = ty.cross(tx);
        const double norm = normal.norm() * centre.norm();
        if (!(norm > 0) || -normal.dot(centre) < options.min_normal_cos * norm) continue;

        const Eigen::Vector3f ray_camera = centre.cast<float>().normalized();
        Point point;
        point.ray = world_rotation * ray_camera;
        point.position = world_rotation * centre.cast<float>() + world_origin;
        const float area = z * z * area_scale;
        if (distribution == nullptr) {
          point.weight = area;
          points_[label].push_back(point);
        } else if (!options.soft_assignment) {
          point.weight = (*distribution)[label] * area;
          points_[label].push_back(point);
        } else {
          // Shotton et al.: the pixel counts for every part it probably shows.
          for (int part = 0; part < kNumParts; ++part) {
            const float probability = (*distribution)[part];
            if (!(probability > 0.0f) || probability < options.min_probability) continue;
            point.weight = probability * area;
            points_[part].push_back(point);
          }
        }
      }
    }
  }
  return Status::Ok();
}

Status JointProposer::Propose(const std::vector<LabelledView>& views,
                              const JointProposalOptions& options, JointProposals* proposals) {
  CHECK(proposals != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(Gather(views, options));
  *proposals = JointProposals();
  for (int p = 0; p < kNumParts; ++p) {
    std::vector<Point>& points = points_[p];
    const float offset = static_cast<float>(options.depth_offset[p]);
    for (Point& point : points) point.position += offset * point.ray;

    JointProposal& proposal = proposals->parts[p];
    proposal.num_points = static_cast<int>(points.size());
    proposals->num_points += proposal.num_points;
    if (proposal.num_points < options.min_points) continue;

    // Thin evenly (the list is in image order, so this keeps every region).
    const std::vector<Point>* used = &points;
    if (proposal.num_points > options.max_points_per_part) {
      thinned_.clear();
      const double every = static_cast<double>(proposal.num_points) / options.max_points_per_part;
      for (int i = 0; i < options.max_points_per_part; ++i) {
        thinned_.push_back(points[static_cast<size_t>(i * every)]);
      }
      used = &thinned_;
    }
    double total_weight = 0.0;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Point& point : *used) {
      total_weight += point.weight;
      centroid += point.weight * point.position.cast<double>();
    }
    if (!(total_weight > 0)) continue;
    centroid /= total_weight;

    modes_.clear();
    const int n = static_cast<int>(used->size());
    for (int s = 0; s < options.num_seeds; ++s) {
      const Eigen::Vector3f seed =
          s == 0 ? Eigen::Vector3f(centroid.cast<float>())
                 : (*used)[static_cast<size_t>((2 * s - 1) * static_cast<int64_t>(n) /
                                               (2 * (options.num_seeds - 1)))]
                       .position;
      float density = 0.0f;
      const Eigen::Vector3f mode =
          MeanShift(*used, seed, static_cast<float>(options.bandwidth[p]), options.max_iterations,
                    static_cast<float>(options.convergence), &density);
      modes_.emplace_back(density, mode);
    }
    std::stable_sort(modes_.begin(), modes_.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    proposal.position = modes_[0].second.cast<double>();
    proposal.confidence = std::clamp(modes_[0].first / total_weight, 0.0, 1.0);
    // Distinct weaker modes: farther than 2 bandwidths from every mode kept so far.
    const double separation = 2 * options.bandwidth[p];
    for (size_t m = 1; m < modes_.size() && proposal.num_alternatives < kMaxAlternativeModes; ++m) {
      if (modes_[m].first < options.alternative_min_ratio * modes_[0].first) break;
      const Eigen::Vector3d mode = modes_[m].second.cast<double>();
      bool distinct = (mode - proposal.position).norm() > separation;
      for (int a = 0; a < proposal.num_alternatives; ++a) {
        distinct &= (mode - proposal.alternatives[a]).norm() > separation;
      }
      if (!distinct) continue;
      proposal.alternatives[proposal.num_alternatives] = mode;
      proposal.alternative_confidence[proposal.num_alternatives] =
          std::clamp(modes_[m].first / total_weight, 0.0, 1.0);
      ++proposal.num_alternatives;
    }
  }
  return Status::Ok();
}

Status ProposeJoints(const std::vector<LabelledView>& views, const JointProposalOptions& options,
                     JointProposals* proposals) {
  JointProposer proposer;
  return proposer.Propose(views, options, proposals);
}

Status LearnDepthOffsets(const std::vector<DepthOffsetSample>& samples,
                         const JointProposalOptions& options,
                         std::array<double, kNumParts>* offsets) {
  CHECK(offsets != nullptr);
  JointProposalOptions unpushed = options;
  unpushed.depth_offset.fill(0.0);
  MOCAP_RETURN_IF_ERROR(unpushed.Validate());
  std::array<double, kNumParts> sum{}, weight{};
  JointProposer proposer;
  JointProposals proposals;
  for (size_t i = 0; i < samples.size(); ++i) {
    MOCAP_RETURN_IF_ERROR(proposer.Propose(samples[i].views, unpushed, &proposals)
                              .WithContext("sample " + std::to_string(i)));
    for (int p = 0; p < kNumParts; ++p) {
      const Eigen::Vector3f centre = samples[i].true_centres[p].cast<float>();
      for (const JointProposer::Point& point : proposer.points(PartFromIndex(p))) {
        sum[p] += point.weight * (centre - point.position).dot(point.ray);
        weight[p] += point.weight;
      }
    }
  }
  *offsets = options.depth_offset;
  for (int p = 0; p < kNumParts; ++p) {
    if (weight[p] > 0) (*offsets)[p] = sum[p] / weight[p];
  }

  // The mean shift's mode is not the mean of the points (and two cameras' rays differ), so refine:
  // move each offset by the mean remaining error of the modes along the part's mean ray.
  JointProposalOptions pushed = options;
  for (int round = 0; round < kRefinementRounds; ++round) {
    pushed.depth_offset = *offsets;
    std::array<double, kNumParts> correction{}, count{};
    for (const DepthOffsetSample& sample : samples) {
      MOCAP_RETURN_IF_ERROR(proposer.Propose(sample.views, pushed, &proposals));
      for (int p = 0; p < kNumParts; ++p) {
        if (proposals.parts[p].confidence <= 0) continue;
        Eigen::Vector3d ray = Eigen::Vector3d::Zero();
        for (const JointProposer::Point& point : proposer.points(PartFromIndex(p))) {
          ray += point.weight * point.ray.cast<double>();
        }
        if (!(ray.norm() > 0)) continue;
        correction[p] +=
            (sample.true_centres[p] - proposals.parts[p].position).dot(ray.normalized());
        count[p] += 1;
      }
    }
    for (int p = 0; p < kNumParts; ++p) {
      if (count[p] > 0) (*offsets)[p] += correction[p] / count[p];
    }
  }
  return Status::Ok();
}

}  // namespace mocap
