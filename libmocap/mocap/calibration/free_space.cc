#include "mocap/calibration/free_space.h"

#include <algorithm>
#include <cmath>

#include "mocap/calibration/camera_joints.h"

namespace mocap {

double FreeSpaceCost(const FreeSpaceScore& score, int64_t min_tested) {
  if (score.tested < std::max<int64_t>(1, min_tested)) return 3.0;
  return score.violation_fraction() + score.person_violation_fraction() -
         0.5 * score.agreement / static_cast<double>(std::max<int64_t>(1, score.agreeing));
}

Status FreeSpaceOptions::Validate() const {
  if (stride < 1) return Status::Error("free-space stride must be >= 1");
  if (!(min_depth_m > 0) || !(max_depth_m > min_depth_m)) {
    return Status::Error("free-space depth range must have 0 < min < max");
  }
  if (!(tolerance_m >= 0) || !(tolerance_per_m2 >= 0) || edge_margin_px < 0) {
    return Status::Error("free-space tolerances must be >= 0");
  }
  return Status::Ok();
}

Status FloorSearchOptions::Validate() const {
  if (!(yaw_step_deg > 0) || !(yaw_step_deg <= 90)) {
    return Status::Error("floor search yaw step must be in (0, 90] degrees");
  }
  if (keep_yaws < 1) return Status::Error("floor search keep_yaws must be >= 1");
  if (!(shift_range_m >= 0) || !(shift_step_m > 0) || !(coarse_shift_step_m > 0) ||
      coarse_sample_step < 1 || !(refine_step_deg > 0) || !(refine_step_m > 0)) {
    return Status::Error("floor search ranges must be >= 0 and steps > 0");
  }
  if (min_tested < 1) return Status::Error("floor search min_tested must be >= 1");
  return Status::Ok();
}

FreeSpaceCheck::FreeSpaceCheck(const CameraIntrinsics& reference, const CameraIntrinsics& camera,
                               const Plane& reference_floor, const Plane& camera_floor,
                               const FreeSpaceOptions& options)
    : reference_(reference),
      camera_(camera),
      reference_floor_(reference_floor / reference_floor.head<3>().norm()),
      camera_floor_(camera_floor / camera_floor.head<3>().norm()),
      options_(options) {}

void FreeSpaceCheck::Sample(const FloatImage& depth, const CameraIntrinsics& intrinsics,
                            const Plane& floor, const Eigen::Vector3d& person, View* view) const {
  const Eigen::Vector3d up = floor.head<3>();
  // The min filter, separable: rows, then columns.
  const int margin = options_.edge_margin_px;
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float max_depth = static_cast<float>(options_.max_depth_m);
  auto valid = [&](float z) { return z >= min_depth && z <= max_depth; };
  FloatImage rows(depth.width(), depth.height(), 0.0f);
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      float nearest = 0.0f;
      for (int k = std::max(0, x - margin); k <= std::min(depth.width() - 1, x + margin); ++k) {
        const float z = depth(k, y);
        if (valid(z) && (nearest == 0.0f || z < nearest)) nearest = z;
      }
      rows(x, y) = nearest;
    }
  }
  view->depth = depth;
  view->nearest.Resize(depth.width(), depth.height());
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      float nearest = 0.0f;
      for (int k = std::max(0, y - margin); k <= std::min(depth.height() - 1, y + margin); ++k) {
        const float z = rows(x, k);
        if (z > 0.0f && (nearest == 0.0f || z < nearest)) nearest = z;
      }
      view->nearest(x, y) = nearest;
    }
  }
  std::vector<Eigen::Vector3f> person_points, other_points;
  for (int y = 0; y < depth.height(); y += options_.stride) {
    for (int x = 0; x < depth.width(); x += options_.stride) {
      const float z = depth(x, y);
      if (!valid(z)) continue;
      const Eigen::Vector3d point = intrinsics.Unproject(Eigen::Vector2d(x, y), z);
      const double height = SignedDistance(floor, point);
      const Eigen::Vector3d offset = point - person;
      const bool in_person = height >= options_.person_min_height_m &&
                             height <= options_.person_max_height_m &&
                             (offset - up * up.dot(offset)).norm() <= options_.person_radius_m;
      (in_person ? person_points : other_points).push_back(point.cast<float>());
    }
  }
  view->person_samples = static_cast<Eigen::Index>(person_points.size());
  view->samples.resize(3, static_cast<Eigen::Index>(person_points.size() + other_points.size()));
  Eigen::Index i = 0;
  for (const Eigen::Vector3f& point : person_points) view->samples.col(i++) = point;
  for (const Eigen::Vector3f& point : other_points) view->samples.col(i++) = point;
}

Status FreeSpaceCheck::AddFrame(const FloatImage& reference_depth_m,
                                const FloatImage& camera_depth_m,
                                const Eigen::Vector3d& reference_person,
                                const Eigen::Vector3d& camera_person) {
  MOCAP_RETURN_IF_ERROR(options_.Validate());
  if (!reference_floor_.allFinite() || !camera_floor_.allFinite()) {
    return Status::Error("free-space check: a floor plane is not finite");
  }
  if (reference_depth_m.width() != reference_.width ||
      reference_depth_m.height() != reference_.height || camera_depth_m.width() != camera_.width ||
      camera_depth_m.height() != camera_.height) {
    return Status::Error("free-space check: depth image sizes do not match the intrinsics");
  }
  if (!reference_person.allFinite() || !camera_person.allFinite()) {
    return Status::Error("free-space check: the person's centre is not finite");
  }
  frames_.emplace_back();
  Sample(reference_depth_m, reference_, reference_floor_, reference_person, &frames_.back().first);
  Sample(camera_depth_m, camera_, camera_floor_, camera_person, &frames_.back().second);
  return Status::Ok();
}

void FreeSpaceCheck::ScoreInto(const View& from, const Eigen::Isometry3d& to_from_from,
                               const CameraIntrinsics& intrinsics, const View& to, int sample_step,
                               FreeSpaceScore* score) const {
  // Distortion is ignored here: the score is a count over thousands of samples, and a Kinect's
  // depth distortion moves a pixel by less than the sampling stride.
  const Eigen::Matrix3f rotation = to_from_from.linear().cast<float>();
  const Eigen::Vector3f translation = to_from_from.translation().cast<float>();
  const float fx = static_cast<float>(intrinsics.fx), fy = static_cast<float>(intrinsics.fy);
  const float cx = static_cast<float>(intrinsics.cx), cy = static_cast<float>(intrinsics.cy);
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float max_depth = static_cast<float>(options_.max_depth_m);
  const float tolerance = static_cast<float>(options_.tolerance_m);
  const float tolerance_per_m2 = static_cast<float>(options_.tolerance_per_m2);
  for (Eigen::Index i = 0; i < from.samples.cols(); i += sample_step) {
    const bool person = i < from.person_samples;
    const Eigen::Vector3f p = rotation * from.samples.col(i) + translation;
    // The person was seen by both cameras: one of its samples that the other camera cannot have
    // seen (behind it, outside its image) is as wrong as a violation.
    auto unseen = [&] {
      if (!person) return;
      ++score->tested;
      ++score->violations;
      ++score->person_tested;
      ++score->person_violations;
    };
    if (p.z() < min_depth) {
      unseen();
      continue;
    }
    const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= to.depth.width() || v >= to.depth.height()) {
      unseen();
      continue;
    }
    // Free space ends at the nearest depth measured around the pixel; agreement is judged by the
    // pixel's own depth (the nearest of 25 noisy, quantised depths lies 2-3 cm in front of the
    // surface at 2.5 m, and judging agreement by it pulled the pose a degree off).
    const float nearest = to.nearest(u, v);
    // Nothing measured there (a Kinect's shadow beside the person, a surface out of range): no
    // evidence either way.
    if (!(nearest >= min_depth && nearest <= max_depth)) continue;
    ++score->tested;
    score->person_tested += person;
    const float band = tolerance + tolerance_per_m2 * nearest * nearest;
    if (p.z() < nearest - band) {
      ++score->violations;
      score->person_violations += person;
      continue;
    }
    const float own = to.depth(u, v);
    const float measured = own >= min_depth && own <= max_depth ? own : nearest;
    if (std::abs(p.z() - measured) <= band) {
      ++score->agreeing;
      const float closeness = (p.z() - measured) / band;
      score->agreement += 1.0f - closeness * closeness;
    }
  }
}

FreeSpaceScore FreeSpaceCheck::Score(const Eigen::Isometry3d& reference_from_camera,
                                     int sample_step) const {
  sample_step = std::max(1, sample_step);
  FreeSpaceScore score;
  const Eigen::Isometry3d camera_from_reference = reference_from_camera.inverse();
  for (const auto& [reference, camera] : frames_) {
    ScoreInto(camera, reference_from_camera, reference_, reference, sample_step, &score);
    ScoreInto(reference, camera_from_reference, camera_, camera, sample_step, &score);
  }
  return score;
}

Status SearchRigOnFloor(const FreeSpaceCheck& check,
                        const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& anchors,
                        const FloorSearchOptions& options, Eigen::Isometry3d* reference_from_camera,
                        FreeSpaceScore* score) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  if (anchors.empty()) return Status::Error("floor search: no anchor points");
  if (check.num_frames() == 0) return Status::Error("floor search: no frames");
  const Eigen::Isometry3d reference_world = WorldFromFloor(check.reference_floor());
  const Eigen::Isometry3d camera_world = WorldFromFloor(check.camera_floor());
  const Eigen::Isometry3d reference_from_world = reference_world.inverse();
  std::vector<Eigen::Vector3d> reference_anchors, camera_anchors;
  for (const auto& [in_reference, in_camera] : anchors) {
    reference_anchors.push_back(reference_world * in_reference);
    camera_anchors.push_back(camera_world * in_camera);
  }
  // (yaw, x, z) -> the camera's pose in the reference and its cost.
  auto pose_of = [&](double yaw, double x, double z) {
    Eigen::Isometry3d on_floor = Eigen::Isometry3d::Identity();
    on_floor.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    on_floor.translation() = Eigen::Vector3d(x, 0.0, z);
    return reference_from_world * on_floor * camera_world;
  };
  auto cost_of = [&](double yaw, double x, double z, FreeSpaceScore* out, int sample_step = 1) {
    *out = check.Score(pose_of(yaw, x, z), sample_step);
    return FreeSpaceCost(*out, options.min_tested / sample_step);
  };
  // The shift that brings the anchors together (on average) after a turn by yaw.
  auto anchor_shift = [&](double yaw) -> Eigen::Vector2d {
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < reference_anchors.size(); ++k) {
      shift += reference_anchors[k] - turn * camera_anchors[k];
    }
    return Eigen::Vector2d(shift.x(), shift.z()) / static_cast<double>(reference_anchors.size());
  };

  // 1. Every turn, with a coarse grid of shifts about the anchors' alignment, on a subset.
  const double yaw_step = options.yaw_step_deg * M_PI / 180.0;
  const int num_yaws = std::max(1, static_cast<int>(std::lround(2.0 * M_PI / yaw_step)));
  std::vector<std::pair<double, double>> by_cost;  // (cost, yaw)
  FreeSpaceScore scratch;
  const int coarse_steps =
      static_cast<int>(std::floor(options.shift_range_m / options.coarse_shift_step_m));
  for (int k = 0; k < num_yaws; ++k) {
    const double yaw = -M_PI + k * 2.0 * M_PI / num_yaws;
    const Eigen::Vector2d centre = anchor_shift(yaw);
    double best = 4.0;
    for (int i = -coarse_steps; i <= coarse_steps; ++i) {
      for (int j = -coarse_steps; j <= coarse_steps; ++j) {
        best = std::min(best, cost_of(yaw, centre.x() + i * options.coarse_shift_step_m,
                                      centre.y() + j * options.coarse_shift_step_m, &scratch,
                                      options.coarse_sample_step));
      }
    }
    by_cost.emplace_back(best, yaw);
  }
  std::sort(by_cost.begin(), by_cost.end());
  // 2. The best turns (at least 10 degrees apart: neighbours of one minimum would crowd out a
  // second one), each with a grid of shifts around its anchor shift.
  std::vector<double> kept;
  for (const auto& [cost, yaw] : by_cost) {
    if (static_cast<int>(kept.size()) >= options.keep_yaws) break;
    bool near = false;
    for (double other : kept) {
      near |= std::abs(std::remainder(yaw - other, 2.0 * M_PI)) < 10.0 * M_PI / 180.0;
    }
    if (!near) kept.push_back(yaw);
  }
  double best_cost = 4.0, best_yaw = 0.0, best_x = 0.0, best_z = 0.0;
  const int steps = static_cast<int>(std::floor(options.shift_range_m / options.shift_step_m));
  for (double yaw : kept) {
    const Eigen::Vector2d centre = anchor_shift(yaw);
    for (int i = -steps; i <= steps; ++i) {
      for (int j = -steps; j <= steps; ++j) {
        const double x = centre.x() + i * options.shift_step_m;
        const double z = centre.y() + j * options.shift_step_m;
        const double cost = cost_of(yaw, x, z, &scratch);
        if (cost < best_cost) best_cost = cost, best_yaw = yaw, best_x = x, best_z = z;
      }
    }
  }
  if (best_cost > 2.5) {
    return Status::Error(
        "floor search: no pose puts enough of one camera's points in the other's "
        "view");
  }
  // 3. Local descent of the three, halving the steps.
  double yaw_step_now = yaw_step / 2.0, shift_step_now = options.shift_step_m / 2.0;
  const double min_yaw_step = options.refine_step_deg * M_PI / 180.0;
  while (yaw_step_now >= min_yaw_step || shift_step_now >= options.refine_step_m) {
    bool moved = true;
    for (int round = 0; moved && round < 20; ++round) {
      moved = false;
      const double candidates[6][3] = {{yaw_step_now, 0, 0},   {-yaw_step_now, 0, 0},
                                       {0, shift_step_now, 0}, {0, -shift_step_now, 0},
                                       {0, 0, shift_step_now}, {0, 0, -shift_step_now}};
      for (const auto& delta : candidates) {
        const double cost =
            cost_of(best_yaw + delta[0], best_x + delta[1], best_z + delta[2], &scratch);
        if (cost < best_cost) {
          best_cost = cost;
          best_yaw += delta[0], best_x += delta[1], best_z += delta[2];
          moved = true;
        }
      }
    }
    yaw_step_now /= 2.0;
    shift_step_now /= 2.0;
  }
  *reference_from_camera = pose_of(best_yaw, best_x, best_z);
  *score = check.Score(*reference_from_camera);
  return Status::Ok();
}

Status FreeSpaceRefineOptions::Validate() const {
  if (!(start_step_deg > 0) || !(start_step_m > 0) || !(final_step_deg > 0) ||
      !(final_step_m > 0) || final_step_deg > start_step_deg || final_step_m > start_step_m) {
    return Status::Error("free-space refinement steps must be > 0, final <= start");
  }
  if (max_rounds < 1 || min_tested < 1) {
    return Status::Error("free-space refinement max_rounds and min_tested must be >= 1");
  }
  return Status::Ok();
}

Status RefineByFreeSpace(const FreeSpaceCheck& check, const Eigen::Vector3d& pivot,
                         const FreeSpaceRefineOptions& options,
                         Eigen::Isometry3d* reference_from_camera, FreeSpaceScore* score) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  if (check.num_frames() == 0) return Status::Error("free-space refinement: no frames");
  if (!pivot.allFinite()) return Status::Error("free-space refinement: the pivot is not finite");
  // delta = (turn about x, y, z through the pivot; shift along x, y, z), applied on the left.
  auto moved = [&](const Eigen::Matrix<double, 6, 1>& delta) {
    Eigen::Isometry3d change = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d turn = delta.head<3>();
    if (turn.norm() > 0) {
      change.linear() = Eigen::AngleAxisd(turn.norm(), turn.normalized()).toRotationMatrix();
    }
    change.translation() = pivot - change.linear() * pivot + delta.tail<3>();
    return change * *reference_from_camera;
  };
  FreeSpaceScore best_score = check.Score(*reference_from_camera);
  double best_cost = FreeSpaceCost(best_score, options.min_tested);
  double step_rad = options.start_step_deg * M_PI / 180.0, step_m = options.start_step_m;
  const double final_rad = options.final_step_deg * M_PI / 180.0;
  while (step_rad >= final_rad * (1.0 - 1e-9) || step_m >= options.final_step_m * (1.0 - 1e-9)) {
    for (int round = 0; round < options.max_rounds; ++round) {
      bool improved = false;
      for (int axis = 0; axis < 6; ++axis) {
        for (double sign : {1.0, -1.0}) {
          Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
          delta(axis) = sign * (axis < 3 ? step_rad : step_m);
          const Eigen::Isometry3d candidate = moved(delta);
          const FreeSpaceScore candidate_score = check.Score(candidate);
          const double cost = FreeSpaceCost(candidate_score, options.min_tested);
          if (cost < best_cost) {
            best_cost = cost;
            best_score = candidate_score;
            *reference_from_camera = candidate;
            improved = true;
            break;  // the same axis and sign again from the new pose, in the next pass
          }
        }
      }
      if (!improved) break;
    }
    step_rad /= 2.0;
    step_m /= 2.0;
  }
  *score = best_score;
  return Status::Ok();
}

}  // namespace mocap
