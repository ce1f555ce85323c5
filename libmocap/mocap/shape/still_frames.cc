#include "mocap/shape/still_frames.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include <glog/logging.h>

#include "mocap/io/sequence.h"
#include "mocap/preprocess/temporal_filter.h"
#include "mocap/shape/scan_cloud.h"

namespace mocap {

Status StillFrameOptions::Validate() const {
  if (lag < 1) return Status::Error("lag must be at least 1");
  if (!(min_change_m >= 0 && change_sigmas >= 0 && capture_radius_m > 0 && floor_margin_m >= 0)) {
    return Status::Error("change thresholds, capture radius and floor margin must be >= 0");
  }
  if (stride < 1) return Status::Error("stride must be at least 1");
  if (median_frames < 1 || median_frames % 2 == 0) {
    return Status::Error("median_frames must be odd and positive");
  }
  if (!(still_factor >= 1 && still_margin >= 0)) {
    return Status::Error("still_factor must be >= 1 and still_margin >= 0");
  }
  if (min_frames < 1) return Status::Error("min_frames must be at least 1");
  return Status::Ok();
}

double DepthChangeScore(const DepthImage& before, const DepthImage& after,
                        const LabelImage& is_person, const StillFrameOptions& options) {
  CHECK(before.width() == after.width() && before.height() == after.height());
  CHECK(is_person.width() == after.width() && is_person.height() == after.height());
  int person = 0, changed = 0;
  for (int y = 0; y < after.height(); y += options.stride) {
    for (int x = 0; x < after.width(); x += options.stride) {
      if (!is_person(x, y)) continue;
      ++person;
      const int a = before(x, y), b = after(x, y);
      if (a == 0 || b == 0) {
        ++changed;
        continue;
      }
      const double z = 0.0005 * (a + b);
      const double threshold = std::max(
          options.min_change_m, options.change_sigmas * std::sqrt(2.0) * KinectAxialNoiseSigma(z));
      if (std::abs(0.001 * (a - b)) > threshold) ++changed;
    }
  }
  return person == 0 ? 0.0 : static_cast<double>(changed) / person;
}

Status LongestStillRun(const std::vector<double>& raw_scores, const StillFrameOptions& options,
                       int* begin, int* end) {
  // Running median over the valid frames of each window; an invalid frame stays invalid.
  const int n = static_cast<int>(raw_scores.size());
  const int half = options.median_frames / 2;
  std::vector<double> scores(n, -1.0), window;
  for (int i = 0; i < n; ++i) {
    if (raw_scores[i] < 0) continue;
    window.clear();
    for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j) {
      if (raw_scores[j] >= 0) window.push_back(raw_scores[j]);
    }
    std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
    scores[i] = window[window.size() / 2];
  }
  std::vector<double> valid;
  for (double s : scores) {
    if (s >= 0) valid.push_back(s);
  }
  if (valid.empty()) return Status::Error("no frame seen by every camera");
  const size_t k = valid.size() / 10;
  std::nth_element(valid.begin(), valid.begin() + k, valid.end());
  const double quiet = valid[k];
  if (quiet > options.max_still_score) {
    return Status::Error("no still frames: even the quietest frames change by " +
                         std::to_string(static_cast<int>(std::lround(100 * quiet))) +
                         " % of the person's pixels");
  }
  const double limit = options.still_factor * quiet + options.still_margin;
  int best_begin = 0, best_length = 0;
  for (int i = 0; i < static_cast<int>(scores.size());) {
    if (!(scores[i] >= 0 && scores[i] <= limit)) {
      ++i;
      continue;
    }
    int j = i;
    while (j < static_cast<int>(scores.size()) && scores[j] >= 0 && scores[j] <= limit) ++j;
    if (j - i > best_length) {
      best_begin = i;
      best_length = j - i;
    }
    i = j;
  }
  if (best_length < options.min_frames) {
    return Status::Error("no run of " + std::to_string(options.min_frames) +
                         " still frames (the longest has " + std::to_string(best_length) + ")");
  }
  *begin = best_begin;
  *end = best_begin + best_length;
  return Status::Ok();
}

namespace {

// 1 where the depth's world point is inside the capture cylinder and above the floor.
void PersonMask(const Camera& camera, const Eigen::Vector3d& centre,
                const StillFrameOptions& options, const DepthImage& depth, LabelImage* mask) {
  const CameraIntrinsics& k = camera.intrinsics;
  mask->Resize(depth.width(), depth.height(), 0);
  const double radius2 = options.capture_radius_m * options.capture_radius_m;
  for (int y = 0; y < depth.height(); y += options.stride) {
    for (int x = 0; x < depth.width(); x += options.stride) {
      (*mask)(x, y) = 0;
      if (depth(x, y) == 0) continue;
      const Eigen::Vector3d p =
          camera.world_from_camera * k.Unproject(Eigen::Vector2d(x, y), 0.001 * depth(x, y));
      const double dx = p.x() - centre.x(), dz = p.z() - centre.z();
      if (dx * dx + dz * dz <= radius2 && p.y() >= options.floor_margin_m) (*mask)(x, y) = 1;
    }
  }
}

}  // namespace

Status FindStillFrames(const SequenceReader& reader, const StillFrameOptions& options,
                       std::vector<int>* frame_indices, std::vector<double>* scores_out) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("still-frame options"));
  const int num_cameras = reader.num_cameras();
  std::vector<Camera> cameras;
  for (const RigCamera& rc : reader.rig().cameras) cameras.push_back(rc.camera);
  const Eigen::Vector3d centre = CaptureCentre(cameras);
  const std::vector<SequenceFrame>& frames = reader.frames(0);
  const int n = static_cast<int>(frames.size());
  // Per frame and camera the depth (empty when the camera lacks the frame); only the last lag+1
  // frames are kept.
  struct Entry {
    std::vector<DepthImage> depth;
    std::vector<bool> present;
  };
  std::deque<Entry> window;
  std::vector<double> pair_scores(n, -1.0);  // frame t against t - lag
  LabelImage mask_a, mask_b, mask;
  for (int t = 0; t < n; ++t) {
    Entry entry;
    entry.depth.resize(num_cameras);
    entry.present.assign(num_cameras, false);
    for (int c = 0; c < num_cameras; ++c) {
      if (reader.FindFrame(c, frames[t].index) < 0) continue;
      MOCAP_RETURN_IF_ERROR(reader.ReadDepth(c, frames[t].index, &entry.depth[c]));
      entry.present[c] = true;
    }
    window.push_back(std::move(entry));
    if (static_cast<int>(window.size()) > options.lag + 1) window.pop_front();
    if (t < options.lag) continue;
    const Entry& a = window.front();
    const Entry& b = window.back();
    double score = 0.0;
    for (int c = 0; c < num_cameras && score >= 0; ++c) {
      if (!a.present[c] || !b.present[c]) {
        score = -1.0;
        break;
      }
      PersonMask(cameras[c], centre, options, a.depth[c], &mask_a);
      PersonMask(cameras[c], centre, options, b.depth[c], &mask_b);
      mask.Resize(mask_a.width(), mask_a.height(), 0);
      for (size_t i = 0; i < mask.size(); ++i) mask.data()[i] = mask_a.data()[i] | mask_b.data()[i];
      score = std::max(score, DepthChangeScore(a.depth[c], b.depth[c], mask, options));
    }
    pair_scores[t] = score;
  }
  std::vector<double> scores(n, -1.0);
  for (int t = 0; t < n; ++t) {
    scores[t] = t >= options.lag ? pair_scores[t]
                                 : (t + options.lag < n ? pair_scores[t + options.lag] : -1.0);
  }
  if (scores_out != nullptr) *scores_out = scores;
  int begin = 0, end = 0;
  MOCAP_RETURN_IF_ERROR(LongestStillRun(scores, options, &begin, &end).WithContext(reader.dir()));
  frame_indices->clear();
  for (int t = begin; t < end; ++t) frame_indices->push_back(frames[t].index);
  return Status::Ok();
}

}  // namespace mocap
