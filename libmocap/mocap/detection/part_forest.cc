#include "mocap/detection/part_forest.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "mocap/core/limits.h"
#include "mocap/detection/part_forest_internal.h"
#include "mocap/render/renderer.h"

// Inference and the options; the file format is in part_forest_io.cc, training in
// part_forest_training.cc (which a tracker that only reads forests does not link).

namespace mocap {
namespace {

using part_forest_internal::FastRound;
using part_forest_internal::kMaxThresholds;
using part_forest_internal::kMinDepth;

inline float ProbeImage(const float* depth, const uint8_t* foreground, int width, int height,
                        int px, int py, float background) {
  if (static_cast<unsigned>(px) >= static_cast<unsigned>(width) ||
      static_cast<unsigned>(py) >= static_cast<unsigned>(height))
    return background;
  const size_t i = static_cast<size_t>(py) * width + px;
  const float d = depth[i];
  return (foreground[i] != 0 && d > 0.0f) ? d : background;
}

inline float ImageFeature(const float* depth, const uint8_t* foreground, int width, int height,
                          int x, int y, float inv_d, const PartForestNode& n, float background) {
  const float a = ProbeImage(depth, foreground, width, height, x + FastRound(n.ux * inv_d),
                             y + FastRound(n.uy * inv_d), background);
  const float b = ProbeImage(depth, foreground, width, height, x + FastRound(n.vx * inv_d),
                             y + FastRound(n.vy * inv_d), background);
  return a - b;
}

// Walks every tree from a pixel and adds the leaves' distributions into sum.
inline void AccumulateTrees(const std::vector<PartForestTree>& trees, const float* depth,
                            const uint8_t* foreground, int width, int height, int x, int y,
                            float background, float* sum) {
  const float d = depth[static_cast<size_t>(y) * width + x];
  const float inv_d = 1.0f / std::max(d, kMinDepth);
  for (const PartForestTree& tree : trees) {
    const PartForestNode* nodes = tree.nodes.data();
    const PartForestNode* n = nodes;
    while (n->left >= 0) {
      const float f = ImageFeature(depth, foreground, width, height, x, y, inv_d, *n, background);
      n = nodes + n->left + (f < n->threshold ? 0 : 1);
    }
    const float* p = tree.leaf_probabilities.data() + static_cast<size_t>(n->leaf) * kNumParts;
    for (int k = 0; k < kNumParts; ++k) sum[k] += p[k];
  }
}

}  // namespace

// ----- options
// -------------------------------------------------------------------------------------

Status PartForestOptions::Validate() const {
  auto bad = [](const std::string& what) { return Status::Error("PartForestOptions: " + what); };
  if (num_trees < 1 || num_trees > 256) return bad("num_trees must be in 1..256");
  if (max_depth < 1 || max_depth > 30) return bad("max_depth must be in 1..30");
  if (candidate_features < 1 || candidate_features > 100000)
    return bad("candidate_features must be in 1..100000");
  if (candidate_thresholds < 1 || candidate_thresholds > kMaxThresholds)
    return bad("candidate_thresholds must be in 1..255");
  if (min_samples_leaf < 1) return bad("min_samples_leaf must be >= 1");
  if (!(max_offset > 0 && max_offset <= 1000)) return bad("max_offset must be in (0, 1000]");
  if (!(unary_fraction >= 0 && unary_fraction <= 1)) return bad("unary_fraction must be in [0, 1]");
  if (!(background_depth > 0 && background_depth <= 1000))
    return bad("background_depth must be in (0, 1000]");
  if (pixels_per_image < 1) return bad("pixels_per_image must be >= 1");
  if (threads < 0 || threads > kMaxThreads)
    return bad("threads must be in [0, " + std::to_string(kMaxThreads) + "]");
  return Status::Ok();
}

// ----- features and inference ------------------------------------------------------------------

int PartForestTree::Depth() const {
  if (nodes.empty()) return 0;
  // Children always come after their parent, so one forward pass finds every node's depth.
  std::vector<int> depth(nodes.size(), 0);
  int deepest = 0;
  for (size_t i = 0; i < nodes.size(); ++i) {
    deepest = std::max(deepest, depth[i]);
    if (nodes[i].left >= 0) depth[nodes[i].left] = depth[nodes[i].left + 1] = depth[i] + 1;
  }
  return deepest;
}

float PartFeature(const FloatImage& depth, const LabelImage& foreground, int x, int y,
                  const PartForestNode& feature, float background_depth) {
  CHECK_EQ(depth.width(), foreground.width());
  CHECK_EQ(depth.height(), foreground.height());
  CHECK(depth.Contains(x, y));
  const float inv_d = 1.0f / std::max(depth(x, y), kMinDepth);
  return ImageFeature(depth.data(), foreground.data(), depth.width(), depth.height(), x, y, inv_d,
                      feature, background_depth);
}

int64_t PartForest::num_nodes() const {
  int64_t n = 0;
  for (const PartForestTree& t : trees_) n += static_cast<int64_t>(t.nodes.size());
  return n;
}

void PartForest::Classify(const FloatImage& depth, const LabelImage& foreground, int x, int y,
                          std::array<float, kNumParts>* probabilities) const {
  CHECK(!trees_.empty());
  CHECK_EQ(depth.width(), foreground.width());
  CHECK_EQ(depth.height(), foreground.height());
  CHECK(depth.Contains(x, y));
  probabilities->fill(0.0f);
  AccumulateTrees(trees_, depth.data(), foreground.data(), depth.width(), depth.height(), x, y,
                  static_cast<float>(options_.background_depth), probabilities->data());
  const float scale = 1.0f / static_cast<float>(trees_.size());
  for (float& p : *probabilities) p *= scale;
}

void PartForest::ClassifyPixels(const FloatImage& depth, const LabelImage& foreground, int stride,
                                LabelImage* labels, PartProbabilityImage* probabilities) const {
  PartClassifier(this).ClassifyPixels(depth, foreground, stride, labels, probabilities);
}

PartClassifier::PartClassifier(const PartForest* forest) : forest_(forest) {
  CHECK(forest != nullptr);
}

void PartClassifier::ClassifyPixels(const FloatImage& depth, const LabelImage& foreground,
                                    int stride, LabelImage* labels,
                                    PartProbabilityImage* probabilities) {
  const std::vector<PartForestTree>& trees = forest_->trees_;
  CHECK(!trees.empty());
  CHECK_GE(stride, 1);
  CHECK_EQ(depth.width(), foreground.width());
  CHECK_EQ(depth.height(), foreground.height());
  const int width = depth.width(), height = depth.height();
  labels->Resize(width, height, kNoPart);
  if (probabilities != nullptr &&
      (probabilities->width() != width || probabilities->height() != height))
    probabilities->Resize(width, height);
  const float background = static_cast<float>(forest_->options_.background_depth);
  const size_t n = depth.size();
  masked_.resize(n + 1);
  for (size_t i = 0; i < n; ++i) {
    const float d = depth.data()[i];
    masked_[i] = (foreground.data()[i] != 0 && d > 0.0f) ? d : background;
  }
  masked_[n] = background;
  const float* masked = masked_.data();
  const size_t outside = n;
  // Out-of-image probes read the extra entry: a select instead of a branch that mispredicts
  // wherever the offsets leave the image.
  auto probe = [&](int px, int py) {
    const bool inside = (static_cast<unsigned>(px) < static_cast<unsigned>(width)) &
                        (static_cast<unsigned>(py) < static_cast<unsigned>(height));
    return masked[inside ? static_cast<size_t>(py) * width + px : outside];
  };
  const float scale = 1.0f / static_cast<float>(trees.size());
  // Pixels go through the trees in batches of kBatch in lockstep: one pixel's walk is a chain of
  // dependent loads, and interleaving independent chains lets the processor overlap their
  // latencies (about 3x faster than one pixel at a time).
  constexpr int kBatch = 8;
  int bx[kBatch], by[kBatch];
  float inv[kBatch];
  float sums[kBatch][kNumParts];
  const PartForestNode* at[kBatch];
  auto flush = [&](int count) {
    for (int j = 0; j < count; ++j) std::fill(sums[j], sums[j] + kNumParts, 0.0f);
    for (const PartForestTree& tree : trees) {
      const PartForestNode* nodes = tree.nodes.data();
      for (int j = 0; j < count; ++j) at[j] = nodes;
      bool active = true;
      while (active) {
        active = false;
        for (int j = 0; j < count; ++j) {
          const PartForestNode* node = at[j];
          if (node->left < 0) continue;
          const int x = bx[j], y = by[j];
          const float inv_d = inv[j];
          const float f = probe(x + FastRound(node->ux * inv_d), y + FastRound(node->uy * inv_d)) -
                          probe(x + FastRound(node->vx * inv_d), y + FastRound(node->vy * inv_d));
          at[j] = nodes + node->left + (f < node->threshold ? 0 : 1);
          active = true;
        }
      }
      for (int j = 0; j < count; ++j) {
        const float* p =
            tree.leaf_probabilities.data() + static_cast<size_t>(at[j]->leaf) * kNumParts;
        for (int k = 0; k < kNumParts; ++k) sums[j][k] += p[k];
      }
    }
    for (int j = 0; j < count; ++j) {
      const float* sum = sums[j];
      int best = 0;
      for (int k = 1; k < kNumParts; ++k)
        if (sum[k] > sum[best]) best = k;
      (*labels)(bx[j], by[j]) = static_cast<uint8_t>(best);
      if (probabilities != nullptr) {
        std::array<float, kNumParts>& p = (*probabilities)(bx[j], by[j]);
        for (int k = 0; k < kNumParts; ++k) p[k] = sum[k] * scale;
      }
    }
  };
  int count = 0;
  for (int y = 0; y < height; y += stride) {
    const float* depth_row = depth.row(y);
    const uint8_t* fg_row = foreground.row(y);
    for (int x = 0; x < width; x += stride) {
      const float d = depth_row[x];
      if (fg_row[x] == 0 || !(d > 0.0f)) continue;
      bx[count] = x;
      by[count] = y;
      inv[count] = 1.0f / std::max(d, kMinDepth);
      if (++count == kBatch) {
        flush(count);
        count = 0;
      }
    }
  }
  if (count > 0) flush(count);
}

double PartAccuracy(const LabelImage& truth, const LabelImage& predicted,
                    std::vector<int64_t>* confusion) {
  CHECK_EQ(truth.width(), predicted.width());
  CHECK_EQ(truth.height(), predicted.height());
  if (confusion != nullptr && confusion->size() != static_cast<size_t>(kNumParts * kNumParts))
    confusion->assign(kNumParts * kNumParts, 0);
  int64_t total = 0, right = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const uint8_t t = truth.data()[i], p = predicted.data()[i];
    if (t >= kNumParts || p >= kNumParts) continue;
    ++total;
    right += (t == p);
    if (confusion != nullptr) ++(*confusion)[t * kNumParts + p];
  }
  return total > 0 ? static_cast<double>(right) / static_cast<double>(total) : -1.0;
}

}  // namespace mocap
