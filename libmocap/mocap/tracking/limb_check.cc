#include "mocap/tracking/limb_check.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "mocap/energy/tracking_state.h"

namespace mocap {

void CountPartEvidence(const PreprocessedFrame& observation, const RenderMaps& maps,
                       double depth_tolerance_m, int stride, PartCounts* counts,
                       const LabelImage* rest) {
  CHECK_GE(stride, 1);
  counts->fill(PartEvidence());
  const int width = maps.depth.width(), height = maps.depth.height();
  CHECK(observation.depth.width() == width && observation.depth.height() == height);
  CHECK(rest == nullptr || (rest->width() == width && rest->height() == height));
  const float tolerance = static_cast<float>(depth_tolerance_m);
  const int64_t weight = static_cast<int64_t>(stride) * stride;
  for (int y = 0; y < height; y += stride) {
    const float* rendered = maps.depth.row(y);
    const uint8_t* part = maps.part.row(y);
    const float* observed = observation.depth.row(y);
    const uint8_t* person = observation.foreground.row(y);
    const uint8_t* explained = rest != nullptr ? rest->row(y) : nullptr;
    for (int x = 0; x < width; x += stride) {
      if (!(rendered[x] > 0.0f) || part[x] >= kNumParts) continue;
      PartEvidence& evidence = (*counts)[part[x]];
      evidence.rendered += weight;
      const float z = observed[x];
      if (!(z > 0.0f)) continue;
      if (std::abs(z - rendered[x]) < tolerance) {
        if (person[x]) {
          evidence.supported += weight;
          if (explained == nullptr || !explained[x]) evidence.exclusive += weight;
        }
      } else if (z > rendered[x]) {
        evidence.free += weight;
      }
    }
  }
}

void RestExplained(const PreprocessedFrame& observation, const RenderMaps& rest_maps,
                   double depth_tolerance_m, int stride, LabelImage* rest) {
  const int width = rest_maps.depth.width(), height = rest_maps.depth.height();
  rest->Resize(width, height, 0);
  const float tolerance = static_cast<float>(depth_tolerance_m);
  for (int y = 0; y < height; y += stride) {
    const float* rendered = rest_maps.depth.row(y);
    const float* observed = observation.depth.row(y);
    const uint8_t* person = observation.foreground.row(y);
    uint8_t* out = rest->row(y);
    for (int x = 0; x < width; x += stride) {
      out[x] = rendered[x] > 0.0f && person[x] && observed[x] > 0.0f &&
               std::abs(observed[x] - rendered[x]) < tolerance;
    }
  }
}

void JointConfidence(const std::vector<PartCounts>& cameras, const std::vector<Part>& site_parts,
                     int image_width, double frame_ratio, std::vector<double>* confidence,
                     double prior_pixels, double good_ratio) {
  const double scale = image_width / 640.0;
  const double prior = prior_pixels * scale * scale;
  std::array<double, kNumParts> part_confidence{};
  for (int p = 0; p < kNumParts; ++p) {
    double rendered = 0.0, support = 0.0;
    for (const PartCounts& counts : cameras) {
      rendered += static_cast<double>(counts[p].rendered);
      support += static_cast<double>(counts[p].supported) - static_cast<double>(counts[p].free);
    }
    part_confidence[p] = std::clamp((support + 0.5 * prior) / (rendered + prior), 0.0, 1.0);
  }
  const double frame_factor = std::clamp(frame_ratio / good_ratio, 0.0, 1.0);
  confidence->resize(site_parts.size());
  for (size_t j = 0; j < site_parts.size(); ++j) {
    double value = part_confidence[PartIndex(site_parts[j])];
    Part parent;
    if (ParentPart(site_parts[j], &parent)) {
      value = std::min(value, part_confidence[PartIndex(parent)]);
    }
    (*confidence)[j] = value * frame_factor;
  }
}

void NearUnexplainedDepth(const PreprocessedFrame& observation, const LabelImage& rest, int stride,
                          int radius, FloatImage* near_depth, FloatImage* scratch) {
  const int width = observation.depth.width(), height = observation.depth.height();
  near_depth->Resize(width, height, 0.0f);
  scratch->Resize(width, height, 0.0f);
  const int steps = std::max(0, radius / stride);
  // Separable square max filter over the sampled pixels: rows into scratch, columns out.
  for (int y = 0; y < height; y += stride) {
    const float* observed = observation.depth.row(y);
    const uint8_t* person = observation.foreground.row(y);
    const uint8_t* explained = rest.empty() ? nullptr : rest.row(y);
    float* out = scratch->row(y);
    for (int x = 0; x < width; x += stride) out[x] = 0.0f;
    for (int x = 0; x < width; x += stride) {
      if (!person[x] || !(observed[x] > 0.0f) || (explained != nullptr && explained[x])) continue;
      const int from = std::max(0, x - steps * stride),
                to = std::min(width - 1, x + steps * stride);
      for (int u = from - from % stride + (from % stride ? stride : 0); u <= to; u += stride) {
        out[u] = std::max(out[u], observed[x]);
      }
    }
  }
  for (int y = 0; y < height; y += stride) {
    float* out = near_depth->row(y);
    for (int x = 0; x < width; x += stride) out[x] = 0.0f;
  }
  for (int y = 0; y < height; y += stride) {
    const float* in = scratch->row(y);
    const int from = std::max(0, y - steps * stride), to = std::min(height - 1, y + steps * stride);
    for (int v = from - from % stride + (from % stride ? stride : 0); v <= to; v += stride) {
      float* out = near_depth->row(v);
      for (int x = 0; x < width; x += stride) out[x] = std::max(out[x], in[x]);
    }
  }
}

void CountUnexplainedNearLimbs(const CameraData& camera, const RenderMaps& maps,
                               double depth_tolerance_m, int stride,
                               const std::array<Eigen::Vector3d, kNumLimbs>& roots,
                               const std::array<double, kNumLimbs>& reach_m,
                               UnexplainedNearLimbs* out) {
  const PreprocessedFrame& observation = *camera.observation;
  const CameraIntrinsics& k = camera.camera.intrinsics;
  const int width = maps.depth.width(), height = maps.depth.height();
  const int margin = std::max(1, 2 * width / 640);
  const float tolerance = static_cast<float>(depth_tolerance_m);
  auto rendered_near = [&](int x, int y) {
    for (int v = std::max(0, y - margin); v <= std::min(height - 1, y + margin); ++v) {
      for (int u = std::max(0, x - margin); u <= std::min(width - 1, x + margin); ++u) {
        if ((u % stride) == 0 && (v % stride) == 0 && maps.depth(u, v) > 0.0f) return true;
      }
    }
    return false;
  };
  for (int y = 0; y < height; y += stride) {
    const float* rendered = maps.depth.row(y);
    const float* observed = observation.depth.row(y);
    const uint8_t* person = observation.foreground.row(y);
    for (int x = 0; x < width; x += stride) {
      const float z = observed[x];
      if (!person[x] || !(z > 0.0f)) continue;
      const bool in_front = rendered[x] > 0.0f && rendered[x] - z > tolerance;
      if (!in_front && (rendered[x] > 0.0f || rendered_near(x, y))) continue;
      const Eigen::Vector3d world = camera.transform.Unapply(k.Unproject(Eigen::Vector2d(x, y), z));
      const double area = (z / k.fx) * (z / k.fy) * stride * stride;
      for (int l = 0; l < kNumLimbs; ++l) {
        if ((world - roots[l]).squaredNorm() <= reach_m[l] * reach_m[l]) out->area_m2[l] += area;
      }
    }
  }
}

const char* LimbName(Limb limb) {
  switch (limb) {
    case Limb::kLeftArm:
      return "left_arm";
    case Limb::kRightArm:
      return "right_arm";
    case Limb::kLeftLeg:
      return "left_leg";
    case Limb::kRightLeg:
      return "right_leg";
  }
  return "limb";
}

std::array<Part, 3> LimbParts(Limb limb) {
  switch (limb) {
    case Limb::kLeftArm:
      return {Part::kLeftUpperArm, Part::kLeftForearm, Part::kLeftHand};
    case Limb::kRightArm:
      return {Part::kRightUpperArm, Part::kRightForearm, Part::kRightHand};
    case Limb::kLeftLeg:
      return {Part::kLeftThigh, Part::kLeftShank, Part::kLeftFoot};
    case Limb::kRightLeg:
      return {Part::kRightThigh, Part::kRightShank, Part::kRightFoot};
  }
  return {Part::kLeftUpperArm, Part::kLeftForearm, Part::kLeftHand};
}

void LimbDofs(Limb limb, int* first, int* count) {
  // skeleton.h's layout: shoulder 3, elbow 2, wrist 1 from 12 (left) and 18 (right); hip 3,
  // knee 2, ankle 1 from 24 and 30.
  static const int kFirst[kNumLimbs] = {12, 18, 24, 30};
  *first = kFirst[static_cast<int>(limb)];
  *count = 6;
}

Limb PartnerLimb(Limb limb) {
  switch (limb) {
    case Limb::kLeftArm:
      return Limb::kRightArm;
    case Limb::kRightArm:
      return Limb::kLeftArm;
    case Limb::kLeftLeg:
      return Limb::kRightLeg;
    case Limb::kRightLeg:
      return Limb::kLeftLeg;
  }
  return limb;
}

void MirrorPartnerLimb(const Skeleton& skeleton, Limb limb, BodyPose* pose) {
  int first = 0, count = 0, partner_first = 0;
  LimbDofs(limb, &first, &count);
  LimbDofs(PartnerLimb(limb), &partner_first, &count);
  for (int k = 0; k < count; ++k) {
    const std::string& name = skeleton.dof(first + k).name;
    const bool twist = name.size() >= 5 && name.compare(name.size() - 5, 5, "twist") == 0;
    (*pose)[first + k] = (twist ? -1.0 : 1.0) * (*pose)[partner_first + k];
  }
  skeleton.ClampToLimits(pose);
}

void FlipLimbEnd(const Skeleton& skeleton, Limb limb, BodyPose* pose) {
  int first = 0, count = 0;
  LimbDofs(limb, &first, &count);
  // LimbDofs' layout: root 3 (flexion, abduction, twist), middle 2 (flexion, twist), end 1.
  (*pose)[first + 4] = -(*pose)[first + 4];
  (*pose)[first + 5] = -(*pose)[first + 5];
  skeleton.ClampToLimits(pose);
}

Status LimbCheckOptions::Validate() const {
  if (!(max_free_fraction > 0.0 && max_free_fraction <= 1.0) || min_rendered_pixels < 0) {
    return Status::Error(
        "limb check: max_free_fraction must be in (0, 1] and min_rendered_pixels >= 0");
  }
  return Status::Ok();
}

Status LimbSearchOptions::Validate() const {
  for (const LimbGrid* grid : {&local, &global}) {
    for (int k = 0; k < 4; ++k) {
      if (grid->samples[k] < 1 || grid->samples[k] > 32 || !(grid->half_width[k] >= 0.0)) {
        return Status::Error(
            "limb search: grid samples per DoF must be in 1..32, half widths >= 0");
      }
    }
    if (grid->refine_passes < 0 || grid->refine_passes > 8 || grid->refine_seeds < 1) {
      return Status::Error("limb search: refine passes must be in 0..8, refine seeds >= 1");
    }
  }
  if (points_per_part < 1 || local_candidates < 0 || global_candidates < 0 ||
      local_candidates + global_candidates < 1 || iterations < 1 || mirror_iterations < 1 ||
      mirror_local_candidates < 0 || retry_frames < 0 || !(trigger_unexplained_m2 >= 0.0) ||
      !(min_gain >= 0.0) || !(max_ratio_loss >= 0.0) || !(min_gain_with_ratio >= 0.0) ||
      !(min_ratio_gain >= 0.0) || !(large_ratio_gain >= 0.0) || !(coarse_radius_m >= 0.0) ||
      !(coarse_tolerance_m > 0.0)) {
    return Status::Error(
        "limb search: need points_per_part, candidates, iterations, mirror_iterations >= 1, "
        "mirror_local_candidates, retry_frames >= 0");
  }
  return Status::Ok();
}

bool LimbCandidateIsBetter(const LimbSearchOptions& options, double max_free_fraction,
                           const LimbFit& tracked, const LimbFit& candidate) {
  if (!(candidate.distal_free < max_free_fraction)) return false;
  const double gain = (candidate.exclusive - tracked.exclusive) - (candidate.free - tracked.free);
  const double ratio = candidate.ratio;
  return (gain >= options.min_gain && ratio >= tracked.ratio - options.max_ratio_loss) ||
         (gain >= options.min_gain_with_ratio && ratio >= tracked.ratio + options.min_ratio_gain) ||
         (gain >= 0.0 && ratio >= tracked.ratio + options.large_ratio_gain);
}

std::vector<Limb> LostLimbs(const std::vector<PartCounts>& cameras, const LimbCheckOptions& options,
                            int image_width) {
  std::vector<Limb> lost;
  if (!options.enabled) return lost;
  const double scale = image_width > 0 ? (image_width / 640.0) * (image_width / 640.0) : 1.0;
  for (int l = 0; l < kNumLimbs; ++l) {
    const Limb limb = static_cast<Limb>(l);
    const std::array<Part, 3> parts = LimbParts(limb);
    int64_t rendered = 0, free = 0;
    for (const PartCounts& counts : cameras) {
      for (int k = 1; k < 3; ++k) {
        rendered += counts[PartIndex(parts[k])].rendered;
        free += counts[PartIndex(parts[k])].free;
      }
    }
    if (rendered >= options.min_rendered_pixels * scale &&
        free > options.max_free_fraction * rendered) {
      lost.push_back(limb);
    }
  }
  return lost;
}

LimbSearch::LimbSearch(const BodyModel& body, LimbSearchOptions options)
    : body_(body), options_(options) {
  const Status status = options_.Validate();
  CHECK(status.ok()) << status.message();
  std::array<int, kNumParts> count{};
  for (uint8_t label : body.labels) {
    if (label < kNumParts) ++count[label];
  }
  std::array<int, kNumParts> seen{};
  for (int v = 0; v < static_cast<int>(body.labels.size()); ++v) {
    const int part = body.labels[v];
    if (part >= kNumParts) continue;
    // Every step-th vertex of the part, for an even spread over it.
    const int step = std::max(1, count[part] / options_.points_per_part);
    if (seen[part]++ % step == 0) points_[part].push_back(body.rest_vertices.col(v));
  }
}

double LimbSearch::MaxScore(Limb limb, int num_cameras) const {
  double points = 0.0;
  for (Part part : LimbParts(limb)) points += static_cast<double>(points_[PartIndex(part)].size());
  return points * num_cameras;
}

double LimbSearch::Score(const EnergyContext& context, const SupportMaps& support, Limb limb,
                         const Eigen::VectorXd& state, bool coarse) {
  BodyPose pose = state.head<kNumBodyDofs>();
  posed_.Compute(body_.skeleton, pose);
  const std::array<Part, 3> parts = LimbParts(limb);
  const float tolerance = 0.05f;
  const float coarse_tolerance = static_cast<float>(options_.coarse_tolerance_m);
  const int stride = support.stride;
  double score = 0.0;
  for (Part part : parts) {
    const Eigen::Isometry3d& world_from_rest = posed_.world_from_rest(part);
    for (const Eigen::Vector3d& rest : points_[PartIndex(part)]) {
      const Eigen::Vector3d world = world_from_rest * rest;
      for (size_t c = 0; c < context.cameras.size(); ++c) {
        const CameraData& camera = context.cameras[c];
        const Eigen::Vector3d in_camera = camera.transform.Apply(world);
        Eigen::Vector2d pixel;
        if (!camera.camera.intrinsics.Project(in_camera, &pixel)) continue;
        const int x = static_cast<int>(std::lround(pixel.x() / stride)) * stride;
        const int y = static_cast<int>(std::lround(pixel.y() / stride)) * stride;
        const PreprocessedFrame& observation = *camera.observation;
        if (!observation.depth.Contains(x, y)) continue;  // outside the view: unobserved
        const float observed = observation.depth(x, y);
        if (!(observed > 0.0f)) continue;
        const float z = static_cast<float>(in_camera.z());
        if (coarse && c < support.near_depth.size()) {
          const float near = support.near_depth[c](x, y);
          if (near > 0.0f) {
            if (std::abs(near - z) < coarse_tolerance) score += 1.0;
          } else if (observed > z + tolerance) {
            score -= 1.0;
          }
          continue;
        }
        if (std::abs(observed - z) < tolerance) {
          // Credit for the person only where the rest of the body does not explain it.
          const bool explained = c < support.rest.size() && support.rest[c](x, y) != 0;
          if (observation.foreground(x, y) && !explained) score += 1.0;
        } else if (observed > z) {
          score -= 1.0;  // seen through: the limb is not there
        }
      }
    }
  }
  return score;
}

void LimbSearch::Candidates(const EnergyContext& context, const SupportMaps& support, Limb limb,
                            const Eigen::VectorXd& state, const LimbGrid& grid, int count,
                            std::vector<Eigen::VectorXd>* candidates, double* best_score) {
  int first = 0, num_dofs = 0;
  LimbDofs(limb, &first, &num_dofs);
  // The grid DoFs: the root joint's three and the middle joint's flexion.
  const int grid_dofs[4] = {first, first + 1, first + 2, first + 3};
  std::array<std::vector<double>, 4> values;
  std::array<double, 4> lower{}, upper{}, spacing{};
  for (int k = 0; k < 4; ++k) {
    const Dof& dof = body_.skeleton.dof(grid_dofs[k]);
    lower[k] = std::isfinite(dof.lower) ? dof.lower : -M_PI;
    upper[k] = std::isfinite(dof.upper) ? dof.upper : M_PI;
    const int n = grid.samples[k];
    const double half_width = grid.half_width[k];
    spacing[k] =
        half_width > 0.0 ? (n > 1 ? 2.0 * half_width / (n - 1) : 0.0) : (upper[k] - lower[k]) / n;
    for (int i = 0; i < n; ++i) {
      if (half_width > 0.0) {
        const double offset = n > 1 ? -half_width + 2.0 * half_width * i / (n - 1) : 0.0;
        values[k].push_back(std::clamp(state[grid_dofs[k]] + offset, lower[k], upper[k]));
      } else {
        values[k].push_back(lower[k] + (i + 0.5) / n * (upper[k] - lower[k]));
      }
    }
  }
  grid_.clear();
  ranked_.clear();
  Eigen::VectorXd candidate = state;
  bool coarse = grid.refine_passes > 0;
  auto score_grid = [&](const std::array<std::vector<double>, 4>& grid_values) {
    for (double a : grid_values[0]) {
      for (double b : grid_values[1]) {
        for (double c : grid_values[2]) {
          for (double d : grid_values[3]) {
            candidate[grid_dofs[0]] = a;
            candidate[grid_dofs[1]] = b;
            candidate[grid_dofs[2]] = c;
            candidate[grid_dofs[3]] = d;
            ranked_.emplace_back(-Score(context, support, limb, candidate, coarse),
                                 static_cast<int>(grid_.size()));
            grid_.push_back(candidate);
          }
        }
      }
    }
  };
  score_grid(values);
  // Coarse to fine: the score is sharp (a point earns only within the depth tolerance of the
  // observed limb), so a coarse grid's cells all miss a limb that lies between them. Around the
  // best distinct poses so far, grids of three samples per DoF at half the spacing, each pass.
  for (int pass = 0; pass < grid.refine_passes; ++pass) {
    std::sort(ranked_.begin(), ranked_.end());
    std::vector<int> seeds;
    for (const auto& [negative_score, index] : ranked_) {
      if (static_cast<int>(seeds.size()) >= grid.refine_seeds) break;
      bool distinct = true;
      for (int seed : seeds) {
        bool same = true;
        for (int k = 0; k < 4; ++k) {
          same = same && std::abs(grid_[seed][grid_dofs[k]] - grid_[index][grid_dofs[k]]) <=
                             spacing[k] + 1e-9;
        }
        distinct = distinct && !same;
      }
      if (distinct) seeds.push_back(index);
    }
    for (int k = 0; k < 4; ++k) spacing[k] *= 0.5;
    std::vector<Eigen::VectorXd> centres;
    for (int seed : seeds) centres.push_back(grid_[seed]);
    if (pass + 1 == grid.refine_passes) {  // the fine score from here: only these are ranked
      coarse = false;
      grid_.clear();
      ranked_.clear();
    }
    for (const Eigen::VectorXd& centre : centres) {
      std::array<std::vector<double>, 4> fine;
      for (int k = 0; k < 4; ++k) {
        const double value = centre[grid_dofs[k]];
        if (spacing[k] <= 0.0) {
          fine[k] = {value};
          continue;
        }
        for (double offset : {-spacing[k], 0.0, spacing[k]}) {
          fine[k].push_back(std::clamp(value + offset, lower[k], upper[k]));
        }
      }
      score_grid(fine);
    }
  }
  std::sort(ranked_.begin(), ranked_.end());
  if (best_score != nullptr) *best_score = ranked_.empty() ? -HUGE_VAL : -ranked_[0].first;
  int added = 0;
  for (const auto& [negative_score, index] : ranked_) {
    if (added >= count) break;
    const Eigen::VectorXd& pose = grid_[index];
    bool distinct = true;
    for (const Eigen::VectorXd& taken : *candidates) {
      double largest = 0.0;
      for (int dof : grid_dofs) largest = std::max(largest, std::abs(taken[dof] - pose[dof]));
      distinct = distinct && largest >= 0.3;
    }
    if (distinct) {
      candidates->push_back(pose);
      ++added;
    }
  }
}

}  // namespace mocap
