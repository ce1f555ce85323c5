#include "mocap/detection/part_forest.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "mocap/core/limits.h"
#include "mocap/detection/part_forest_internal.h"
#include "mocap/render/renderer.h"  // kNoPart

// Training: PartForestTrainer (part_forest.h).

namespace mocap {
namespace {

using part_forest_internal::FastRound;
using part_forest_internal::kMaxThresholds;
using part_forest_internal::kMinDepth;

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from 53 random bits; our own, since std::uniform_real_distribution's output
// is not fixed by the standard and the forest must be reproducible everywhere.
double Uniform01(std::mt19937_64& rng) { return (rng() >> 11) * (1.0 / 9007199254740992.0); }
// Uniform in [0, n).
uint64_t UniformIndex(std::mt19937_64& rng, uint64_t n) {
  return static_cast<uint64_t>(Uniform01(rng) * static_cast<double>(n)) % n;
}

// A training image reduced to its foreground's bounding box, in millimetres (0 = background).
struct StoredImage {
  int x0 = 0, y0 = 0, width = 0, height = 0;
  std::vector<uint16_t> mm;
};

struct Sample {
  uint32_t image;
  uint16_t x, y;
  float inv_depth;  // 1 / max(d(x), kMinDepth)
  uint8_t label;
};

inline float ProbeStored(const StoredImage& im, int px, int py, float background) {
  px -= im.x0;
  py -= im.y0;
  if (static_cast<unsigned>(px) >= static_cast<unsigned>(im.width) ||
      static_cast<unsigned>(py) >= static_cast<unsigned>(im.height))
    return background;
  const uint16_t v = im.mm[static_cast<size_t>(py) * im.width + px];
  return v != 0 ? static_cast<float>(v) * 0.001f : background;
}

inline float StoredFeature(const std::vector<StoredImage>& images, const Sample& s,
                           const PartForestNode& n, float background) {
  const StoredImage& im = images[s.image];
  const float a = ProbeStored(im, s.x + FastRound(n.ux * s.inv_depth),
                              s.y + FastRound(n.uy * s.inv_depth), background);
  const float b = ProbeStored(im, s.x + FastRound(n.vx * s.inv_depth),
                              s.y + FastRound(n.vy * s.inv_depth), background);
  return a - b;
}

}  // namespace

struct PartForestTrainer::Impl {
  PartForestOptions options;
  std::vector<StoredImage> images;
  std::vector<Sample> samples;
  std::vector<int> scratch_pixels;  // foreground pixel indices of the image being added
};

PartForestTrainer::PartForestTrainer(const PartForestOptions& options) : impl_(new Impl) {
  const Status valid = options.Validate();
  CHECK(valid.ok()) << valid.message();
  impl_->options = options;
}

PartForestTrainer::~PartForestTrainer() = default;

int PartForestTrainer::num_images() const { return static_cast<int>(impl_->images.size()); }
int64_t PartForestTrainer::num_samples() const {
  return static_cast<int64_t>(impl_->samples.size());
}

std::array<int64_t, kNumParts> PartForestTrainer::class_counts() const {
  std::array<int64_t, kNumParts> counts{};
  for (const Sample& s : impl_->samples) ++counts[s.label];
  return counts;
}

Status PartForestTrainer::AddImage(const FloatImage& depth, const LabelImage& labels) {
  if (depth.width() != labels.width() || depth.height() != labels.height())
    return Status::Error("training image: depth is " + std::to_string(depth.width()) + "x" +
                         std::to_string(depth.height()) + " but labels are " +
                         std::to_string(labels.width()) + "x" + std::to_string(labels.height()));
  if (depth.width() > 65535 || depth.height() > 65535)
    return Status::Error("training image: larger than 65535 pixels");
  const int width = depth.width(), height = depth.height();
  std::vector<int>& fg = impl_->scratch_pixels;
  fg.clear();
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const uint8_t l = labels(x, y);
      if (l == kNoPart) continue;
      if (l >= kNumParts)
        return Status::Error("training image: label " + std::to_string(l) + " at (" +
                             std::to_string(x) + ", " + std::to_string(y) + ") is not a part");
      const float d = depth(x, y);
      if (!std::isfinite(d))
        return Status::Error("training image: non-finite depth at (" + std::to_string(x) + ", " +
                             std::to_string(y) + ")");
      if (!(d > 0.0f)) continue;
      fg.push_back(y * width + x);
      x0 = std::min(x0, x);
      y0 = std::min(y0, y);
      x1 = std::max(x1, x);
      y1 = std::max(y1, y);
    }
  }
  const uint32_t index = static_cast<uint32_t>(impl_->images.size());
  if (fg.empty()) return Status::Ok();
  StoredImage im;
  im.x0 = x0;
  im.y0 = y0;
  im.width = x1 - x0 + 1;
  im.height = y1 - y0 + 1;
  im.mm.assign(static_cast<size_t>(im.width) * im.height, 0);
  for (int p : fg) {
    const int x = p % width, y = p / width;
    const double mm = std::round(depth(x, y) * 1000.0);
    im.mm[static_cast<size_t>(y - y0) * im.width + (x - x0)] =
        static_cast<uint16_t>(std::clamp(mm, 1.0, 65535.0));
  }
  // Partial Fisher-Yates: the first k entries become a uniform sample without replacement.
  std::mt19937_64 rng(SplitMix64(impl_->options.seed ^ SplitMix64(0x5a3c0000ULL + index)));
  const size_t k = std::min(fg.size(), static_cast<size_t>(impl_->options.pixels_per_image));
  for (size_t i = 0; i < k; ++i) {
    const size_t j = i + UniformIndex(rng, fg.size() - i);
    std::swap(fg[i], fg[j]);
    const int x = fg[i] % width, y = fg[i] / width;
    Sample s;
    s.image = index;
    s.x = static_cast<uint16_t>(x);
    s.y = static_cast<uint16_t>(y);
    const float d =
        static_cast<float>(im.mm[static_cast<size_t>(y - y0) * im.width + (x - x0)]) * 0.001f;
    s.inv_depth = 1.0f / std::max(d, kMinDepth);
    s.label = labels(x, y);
    impl_->samples.push_back(s);
  }
  impl_->images.push_back(std::move(im));
  return Status::Ok();
}

namespace {

// The best split of one candidate feature.
struct SplitResult {
  double cost = std::numeric_limits<double>::infinity();  // sum over children of n * H
  float threshold = 0;
};

// Grows one tree depth-first. Nodes are visited in a fixed order and every random draw comes from
// the tree's own generator on the calling thread; threads only evaluate candidates, each into its
// own slot, so the tree does not depend on the number of threads.
class TreeGrower {
 public:
  TreeGrower(const PartForestOptions& options, const std::vector<StoredImage>& images,
             const std::vector<Sample>& samples, const std::vector<double>& xlogx, int tree_index)
      : options_(options),
        images_(images),
        samples_(samples),
        xlogx_(xlogx),
        rng_(SplitMix64(options.seed ^ SplitMix64(0x7ee0000ULL + tree_index))),
        background_(static_cast<float>(options.background_depth)) {}

  void Grow(PartForestTree* tree) {
    tree_ = tree;
    tree_->nodes.assign(1, PartForestNode());
    tree_->leaf_probabilities.clear();
    order_.resize(samples_.size());
    for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
    candidates_.resize(options_.candidate_features);
    results_.resize(options_.candidate_features);
    probe_samples_.resize(options_.candidate_thresholds);
    GrowNode(0, 0, order_.size(), 0);
  }

 private:
  double Cost(const int64_t* counts, int64_t n) const {
    double c = xlogx_[n];
    for (int k = 0; k < kNumParts; ++k) c -= xlogx_[counts[k]];
    return c;  // n * entropy (nats)
  }

  void MakeLeaf(int node, const int64_t* counts, int64_t n) {
    PartForestNode& leaf = tree_->nodes[node];
    leaf.left = -1;
    leaf.leaf = tree_->num_leaves();
    for (int k = 0; k < kNumParts; ++k)
      tree_->leaf_probabilities.push_back(static_cast<float>(static_cast<double>(counts[k]) / n));
  }

  SplitResult Evaluate(const PartForestNode& f, size_t begin, size_t end) const {
    const int num_thresholds = options_.candidate_thresholds;
    float thresholds[kMaxThresholds];
    for (int t = 0; t < num_thresholds; ++t)
      thresholds[t] = StoredFeature(images_, samples_[order_[probe_samples_[t]]], f, background_);
    std::sort(thresholds, thresholds + num_thresholds);
    // bins[b][k]: samples of part k with exactly b thresholds <= their response; they go left
    // for thresholds t >= b.
    int64_t bins[kMaxThresholds + 1][kNumParts];
    std::memset(bins, 0, sizeof(int64_t) * (num_thresholds + 1) * kNumParts);
    for (size_t i = begin; i < end; ++i) {
      const Sample& s = samples_[order_[i]];
      const float r = StoredFeature(images_, s, f, background_);
      const int b = static_cast<int>(std::upper_bound(thresholds, thresholds + num_thresholds, r) -
                                     thresholds);
      ++bins[b][s.label];
    }
    int64_t total[kNumParts] = {0};
    for (int b = 0; b <= num_thresholds; ++b)
      for (int k = 0; k < kNumParts; ++k) total[k] += bins[b][k];
    const int64_t n = static_cast<int64_t>(end - begin);
    int64_t left[kNumParts] = {0}, right[kNumParts];
    int64_t n_left = 0;
    SplitResult best;
    for (int t = 0; t < num_thresholds; ++t) {
      for (int k = 0; k < kNumParts; ++k) {
        left[k] += bins[t][k];
        n_left += bins[t][k];
      }
      if (t + 1 < num_thresholds && thresholds[t + 1] == thresholds[t]) continue;
      const int64_t n_right = n - n_left;
      if (n_left < options_.min_samples_leaf || n_right < options_.min_samples_leaf) continue;
      for (int k = 0; k < kNumParts; ++k) right[k] = total[k] - left[k];
      const double cost = Cost(left, n_left) + Cost(right, n_right);
      if (cost < best.cost) {
        best.cost = cost;
        best.threshold = thresholds[t];
      }
    }
    return best;
  }

  void GrowNode(int node, size_t begin, size_t end, int depth) {
    const int64_t n = static_cast<int64_t>(end - begin);
    int64_t counts[kNumParts] = {0};
    for (size_t i = begin; i < end; ++i) ++counts[samples_[order_[i]].label];
    const double parent_cost = Cost(counts, n);
    if (depth >= options_.max_depth || n < 2 * static_cast<int64_t>(options_.min_samples_leaf) ||
        parent_cost <= 1e-9) {
      MakeLeaf(node, counts, n);
      return;
    }
    const float range = static_cast<float>(options_.max_offset);
    for (PartForestNode& c : candidates_) {
      c.ux = static_cast<float>((2 * Uniform01(rng_) - 1) * range);
      c.uy = static_cast<float>((2 * Uniform01(rng_) - 1) * range);
      if (Uniform01(rng_) < options_.unary_fraction) {
        c.vx = c.vy = 0;
      } else {
        c.vx = static_cast<float>((2 * Uniform01(rng_) - 1) * range);
        c.vy = static_cast<float>((2 * Uniform01(rng_) - 1) * range);
      }
    }
    for (size_t& p : probe_samples_) p = begin + UniformIndex(rng_, static_cast<uint64_t>(n));
    const int num_candidates = options_.candidate_features;
    // Small nodes are many and cheap: threads would cost more than they bring there.
    if (n * num_candidates >= 200000) {
      tbb::parallel_for(tbb::blocked_range<int>(0, num_candidates, 4),
                        [&](const tbb::blocked_range<int>& r) {
                          for (int c = r.begin(); c < r.end(); ++c)
                            results_[c] = Evaluate(candidates_[c], begin, end);
                        });
    } else {
      for (int c = 0; c < num_candidates; ++c) results_[c] = Evaluate(candidates_[c], begin, end);
    }
    int best = -1;
    for (int c = 0; c < num_candidates; ++c)
      if (results_[c].cost < (best < 0 ? parent_cost - 1e-9 : results_[best].cost)) best = c;
    if (best < 0) {  // no split separates anything
      MakeLeaf(node, counts, n);
      return;
    }
    PartForestNode split = candidates_[best];
    split.threshold = results_[best].threshold;
    split.leaf = -1;
    const auto mid_it =
        std::stable_partition(order_.begin() + begin, order_.begin() + end, [&](int s) {
          return StoredFeature(images_, samples_[s], split, background_) < split.threshold;
        });
    const size_t mid = static_cast<size_t>(mid_it - order_.begin());
    split.left = static_cast<int32_t>(tree_->nodes.size());
    tree_->nodes[node] = split;
    tree_->nodes.emplace_back();
    tree_->nodes.emplace_back();
    GrowNode(split.left, begin, mid, depth + 1);
    GrowNode(split.left + 1, mid, end, depth + 1);
  }

  const PartForestOptions& options_;
  const std::vector<StoredImage>& images_;
  const std::vector<Sample>& samples_;
  const std::vector<double>& xlogx_;
  std::mt19937_64 rng_;
  const float background_;
  PartForestTree* tree_ = nullptr;
  std::vector<int> order_;  // sample indices, partitioned node by node
  std::vector<PartForestNode> candidates_;
  std::vector<SplitResult> results_;
  std::vector<size_t> probe_samples_;
};

}  // namespace

Status PartForestTrainer::Train(PartForest* forest,
                                const std::function<void(int, int)>& progress) const {
  const Impl& m = *impl_;
  if (m.samples.empty()) return Status::Error("part forest training: no foreground samples");
  if (m.samples.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    return Status::Error("part forest training: too many samples");
  std::vector<double> xlogx(m.samples.size() + 1, 0.0);
  for (size_t i = 1; i < xlogx.size(); ++i) xlogx[i] = static_cast<double>(i) * std::log(double(i));
  std::vector<PartForestTree> trees(m.options.num_trees);
  const int threads = m.options.threads > 0 ? m.options.threads : tbb::task_arena::automatic;
  tbb::task_arena arena(threads);
  int done = 0;
  for (int t = 0; t < m.options.num_trees; ++t) {
    TreeGrower grower(m.options, m.images, m.samples, xlogx, t);
    arena.execute([&] { grower.Grow(&trees[t]); });
    ++done;
    if (progress) progress(done, m.options.num_trees);
  }
  forest->options_ = m.options;
  forest->trees_ = std::move(trees);
  return Status::Ok();
}

}  // namespace mocap
