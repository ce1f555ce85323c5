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
#include "mocap/io/file_util.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

constexpr char kMagic[8] = {'M', 'O', 'C', 'A', 'P', 'R', 'D', 'F'};
constexpr uint32_t kVersion = 1;
constexpr int kMaxThresholds = 255;
constexpr size_t kNodeBytes = 5 * 4 + 2 * 4;
// Offsets are divided by max(d, kMinDepth), which bounds them (and keeps FastRound exact).
constexpr float kMinDepth = 0.1f;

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

// Round to nearest for |v| < 16384 without a libm call (the offsets are bounded, see kMinDepth).
inline int FastRound(float v) { return static_cast<int>(v + 16384.5f) - 16384; }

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

// ----- little-endian byte buffers ----------------------------------------------------------------

class ByteWriter {
 public:
  template <typename T>
  void Put(T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    out_.append(bytes, sizeof(T));
  }
  void PutRaw(const char* data, size_t size) { out_.append(data, size); }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(const std::string& bytes, size_t end) : bytes_(bytes), end_(end) {}
  template <typename T>
  bool Get(T* value) {
    if (end_ - pos_ < sizeof(T)) return false;
    std::memcpy(value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  size_t remaining() const { return end_ - pos_; }
  size_t pos() const { return pos_; }

 private:
  const std::string& bytes_;
  size_t end_;
  size_t pos_ = 0;
};

uint64_t Fnv1a64(const char* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (size_t i = 0; i < size; ++i) {
    h ^= static_cast<uint8_t>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

bool Finite(float v) { return std::isfinite(v); }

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

// ----- file format
// ------------------------------------------------------------------------------------

std::string PartForest::Serialize() const {
  ByteWriter w;
  w.PutRaw(kMagic, sizeof(kMagic));
  w.Put<uint32_t>(kVersion);
  w.Put<uint32_t>(kNumParts);
  w.Put<uint32_t>(static_cast<uint32_t>(trees_.size()));
  w.Put<int32_t>(options_.max_depth);
  w.Put<int32_t>(options_.candidate_features);
  w.Put<int32_t>(options_.candidate_thresholds);
  w.Put<int32_t>(options_.min_samples_leaf);
  w.Put<int32_t>(options_.pixels_per_image);
  w.Put<uint64_t>(options_.seed);
  w.Put<double>(options_.max_offset);
  w.Put<double>(options_.unary_fraction);
  w.Put<double>(options_.background_depth);
  for (const PartForestTree& t : trees_) {
    w.Put<uint32_t>(static_cast<uint32_t>(t.nodes.size()));
    w.Put<uint32_t>(static_cast<uint32_t>(t.num_leaves()));
    for (const PartForestNode& n : t.nodes) {
      w.Put(n.ux);
      w.Put(n.uy);
      w.Put(n.vx);
      w.Put(n.vy);
      w.Put(n.threshold);
      w.Put(n.left);
      w.Put(n.leaf);
    }
    for (float p : t.leaf_probabilities) w.Put(p);
  }
  w.Put<uint64_t>(Fnv1a64(w.bytes().data(), w.bytes().size()));
  return std::move(w.bytes());
}

OutputKind PartForestFileKind() {
  return FileKindByPrefix("part forest file", std::string(kMagic, sizeof(kMagic)));
}

Status PartForest::Write(const std::string& path) const {
  CHECK(!trees_.empty());
  return WriteFileAtomically(path, Serialize());
}

Status PartForest::Read(const std::string& path) {
  std::string bytes;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &bytes));
  return Parse(bytes, path);
}

Status PartForest::Parse(const std::string& bytes, const std::string& name) {
  auto error = [&name](const std::string& what) { return Status::Error(name + ": " + what); };
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    return error("not a part forest file (no MOCAPRDF magic)");
  if (bytes.size() < sizeof(kMagic) + 8) return error("truncated (in the header)");
  // The checksum covers everything before it; checking it first catches truncation and any flipped
  // byte, and the structural checks below still guard against a consistent but bogus file.
  ByteReader r(bytes, bytes.size() - 8);
  char magic[8];
  for (char& c : magic) r.Get(&c);
  uint32_t version = 0, parts = 0, num_trees = 0;
  if (!r.Get(&version)) return error("truncated (in the header)");
  if (version != kVersion)
    return error("unsupported version " + std::to_string(version) + " (this library reads " +
                 std::to_string(kVersion) + ")");
  uint64_t stored_sum = 0;
  std::memcpy(&stored_sum, bytes.data() + bytes.size() - 8, 8);
  if (stored_sum != Fnv1a64(bytes.data(), bytes.size() - 8))
    return error("checksum mismatch (truncated or corrupt file)");
  PartForestOptions options;
  int32_t i32[5];
  if (!r.Get(&parts) || !r.Get(&num_trees) || !r.Get(&i32[0]) || !r.Get(&i32[1]) ||
      !r.Get(&i32[2]) || !r.Get(&i32[3]) || !r.Get(&i32[4]) || !r.Get(&options.seed) ||
      !r.Get(&options.max_offset) || !r.Get(&options.unary_fraction) ||
      !r.Get(&options.background_depth))
    return error("truncated (in the header)");
  if (parts != kNumParts)
    return error("has " + std::to_string(parts) + " classes, expected " +
                 std::to_string(kNumParts));
  if (num_trees < 1 || num_trees > 256)
    return error("bad number of trees " + std::to_string(num_trees));
  options.num_trees = static_cast<int>(num_trees);
  options.max_depth = i32[0];
  options.candidate_features = i32[1];
  options.candidate_thresholds = i32[2];
  options.min_samples_leaf = i32[3];
  options.pixels_per_image = i32[4];
  const Status valid = options.Validate();
  if (!valid.ok()) return error("bad options in the header: " + valid.message());

  std::vector<PartForestTree> trees(num_trees);
  for (uint32_t t = 0; t < num_trees; ++t) {
    const std::string where = "tree " + std::to_string(t) + ": ";
    uint32_t num_nodes = 0, num_leaves = 0;
    if (!r.Get(&num_nodes) || !r.Get(&num_leaves))
      return error("truncated in tree " + std::to_string(t));
    // Check the sizes against the bytes left before allocating anything.
    const uint64_t need = static_cast<uint64_t>(num_nodes) * kNodeBytes +
                          static_cast<uint64_t>(num_leaves) * kNumParts * 4;
    if (num_nodes < 1 || num_leaves < 1 || need > r.remaining())
      return error(where + "bad sizes (" + std::to_string(num_nodes) + " nodes, " +
                   std::to_string(num_leaves) + " leaves) or truncated");
    PartForestTree& tree = trees[t];
    tree.nodes.resize(num_nodes);
    for (uint32_t i = 0; i < num_nodes; ++i) {
      PartForestNode& n = tree.nodes[i];
      r.Get(&n.ux);
      r.Get(&n.uy);
      r.Get(&n.vx);
      r.Get(&n.vy);
      r.Get(&n.threshold);
      r.Get(&n.left);
      r.Get(&n.leaf);
      const std::string at = where + "node " + std::to_string(i) + ": ";
      if (n.left == -1) {
        if (n.leaf < 0 || static_cast<uint32_t>(n.leaf) >= num_leaves)
          return error(at + "leaf index out of range");
      } else {
        // Children after their parent: no cycles, so inference always ends at a leaf.
        if (n.left <= static_cast<int64_t>(i) || static_cast<uint32_t>(n.left) + 1 >= num_nodes)
          return error(at + "child index out of range");
        if (n.leaf != -1) return error(at + "split node with a leaf index");
        if (!Finite(n.ux) || !Finite(n.uy) || !Finite(n.vx) || !Finite(n.vy) ||
            !Finite(n.threshold))
          return error(at + "non-finite offset or threshold");
        // Training draws offsets from [-max_offset, max_offset]; inference relies on that bound
        // (FastRound is exact only for |offset / depth| < 16384: a 10^21 offset was UB).
        const double bound = options.max_offset * (1 + 1e-6);
        if (std::abs(n.ux) > bound || std::abs(n.uy) > bound || std::abs(n.vx) > bound ||
            std::abs(n.vy) > bound)
          return error(at + "offset beyond the header's max_offset " +
                       std::to_string(static_cast<int>(options.max_offset)));
      }
    }
    tree.leaf_probabilities.resize(static_cast<size_t>(num_leaves) * kNumParts);
    for (uint32_t l = 0; l < num_leaves; ++l) {
      double sum = 0;
      for (int k = 0; k < kNumParts; ++k) {
        float& p = tree.leaf_probabilities[static_cast<size_t>(l) * kNumParts + k];
        r.Get(&p);
        if (!Finite(p) || p < 0)
          return error(where + "leaf " + std::to_string(l) + ": bad probability");
        sum += p;
      }
      if (std::abs(sum - 1.0) > 1e-3)
        return error(where + "leaf " + std::to_string(l) + ": probabilities do not sum to 1");
    }
  }
  if (r.remaining() != 0)
    return error(std::to_string(r.remaining()) + " unexpected bytes after the last tree");
  options_ = options;
  trees_ = std::move(trees);
  return Status::Ok();
}

// ----- training
// ----------------------------------------------------------------------------------------

namespace {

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
