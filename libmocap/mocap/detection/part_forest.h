#pragma once

// Per-pixel body-part classification of depth images with a randomised decision forest over
// depth-invariant offset features (Shotton et al., "Real-time human pose recognition in parts from
// single depth images", CVPR 2011), for automatic (re-)initialisation (DESIGN.md §1.5;
// docs/detection.md).
//
// Feature at pixel x with depth d(x) (metres):  f(x) = d(x + u / d(x)) - d(x + v / d(x)),
// offsets u, v in pixel-metres (a pixel offset at 1 m depth), so a feature reaches the same
// point on the body wherever the body stands. Probes outside the image, outside the foreground
// or on pixels without depth read a large constant depth (`background_depth`). A split node sends
// a pixel left when f < threshold; a leaf holds the distribution over the 16 parts.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mocap/body/skeleton.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

struct PartForestOptions {
  // Trees of the forest (Shotton et al.: 3).
  int num_trees = 3;
  // Maximum depth of a tree: the root is depth 0, so a tree has at most 2^max_depth leaves
  // (Shotton et al.: 20).
  int max_depth = 20;
  // Random (u, v) candidates tried at every node (Shotton et al.: 2000; fewer train faster and
  // lose little on our 16 parts).
  int candidate_features = 200;
  // Thresholds tried per candidate feature, drawn from the responses of random samples of the node
  // (Shotton et al.: 50). At most 255.
  int candidate_thresholds = 20;
  // A node becomes a leaf below 2 x this many samples; no split may leave a child with fewer.
  int min_samples_leaf = 10;
  // Offsets are drawn uniformly from [-max_offset, max_offset]^2 pixel-metres (for f = 580 px,
  // 150 px*m reaches 0.26 m around the pixel on the body).
  double max_offset = 150.0;
  // Share of the candidates with v = 0 (unary features d(x + u/d) - d(x), which compare with the
  // pixel itself).
  double unary_fraction = 0.5;
  // Depth (metres) read by probes that hit background, holes or the outside of the image.
  double background_depth = 10.0;
  // Training pixels drawn per image, uniformly from its foreground (Shotton et al.: 2000).
  int pixels_per_image = 2000;
  // Seed of every random choice of training (pixel sampling, candidates); the same seed and data
  // give the same forest whatever the number of threads.
  uint64_t seed = 1;
  // Worker threads for training (TBB, over the candidate features of a node); 0 = TBB's default.
  int threads = 0;

  // Every field in its range; the message names the first that is not.
  Status Validate() const;
};

// One split: offsets in pixel-metres and the threshold in metres. A pixel goes to `left` when
// f < threshold and to left + 1 otherwise; left = -1 marks a leaf, whose distribution is
// leaf_probabilities[leaf * kNumParts ...].
struct PartForestNode {
  float ux = 0, uy = 0, vx = 0, vy = 0;
  float threshold = 0;
  int32_t left = -1;
  int32_t leaf = -1;
};

struct PartForestTree {
  std::vector<PartForestNode> nodes;      // nodes[0] is the root; children follow their parent
  std::vector<float> leaf_probabilities;  // num_leaves x kNumParts, each row sums to 1
  int num_leaves() const { return static_cast<int>(leaf_probabilities.size() / kNumParts); }
  int Depth() const;  // depth of the deepest leaf (a lone root leaf is depth 0)
};

// Per-pixel distribution over the parts (the mean of the trees' leaves).
using PartProbabilityImage = Image<std::array<float, kNumParts>>;

// The feature f(x) at pixel (x, y) of a depth image (metres; pixels with foreground 0 or depth
// <= 0 read background_depth). The pixel itself must be foreground with depth > 0.
float PartFeature(const FloatImage& depth, const LabelImage& foreground, int x, int y,
                  const PartForestNode& feature, float background_depth);

// Forest files of ours (they start with the MOCAPRDF magic): what mocap-train-detector may
// replace (atomic_output.h).
OutputKind PartForestFileKind();

class PartForest {
 public:
  PartForest() = default;

  // Labels every foreground pixel (foreground != 0 and depth > 0) whose x and y are multiples of
  // `stride` with its most probable part (PartIndex); every other pixel gets kNoPart (255, from
  // render/renderer.h). `probabilities`, if given, receives the distribution of the labelled
  // pixels (others are left as they are). depth and foreground must have the same size (CHECKed);
  // the forest must not be empty. Thread-safe; allocates a scratch image per call (PartClassifier
  // keeps it instead, for per-frame use).
  void ClassifyPixels(const FloatImage& depth, const LabelImage& foreground, int stride,
                      LabelImage* labels, PartProbabilityImage* probabilities = nullptr) const;

  // The mean distribution of the trees at one foreground pixel.
  void Classify(const FloatImage& depth, const LabelImage& foreground, int x, int y,
                std::array<float, kNumParts>* probabilities) const;

  // The versioned binary file (docs/detection.md): magic "MOCAPRDF", version, the training
  // options, per tree its node and leaf arrays, and a checksum. Written atomically.
  Status Write(const std::string& path) const;
  // Validates everything (magic, version, sizes, indices, finite values, checksum); a truncated
  // or corrupt file gives an error naming the file, and *this is then left unchanged.
  Status Read(const std::string& path);
  // The same on the file's bytes; `name` stands for the file in messages.
  Status Parse(const std::string& bytes, const std::string& name);
  std::string Serialize() const;

  bool empty() const { return trees_.empty(); }
  int num_trees() const { return static_cast<int>(trees_.size()); }
  const PartForestTree& tree(int i) const { return trees_[i]; }
  const PartForestOptions& options() const { return options_; }
  int64_t num_nodes() const;

 private:
  friend class PartForestTrainer;
  friend class PartClassifier;
  PartForestOptions options_;
  std::vector<PartForestTree> trees_;
};

// PartForest::ClassifyPixels with its buffer kept between calls (one object per thread): the
// depth is first copied into an image where background, holes and (one extra entry) the outside
// of the image all read background_depth, so every probe is one branch-free load. Allocates only
// when the image size changes. The forest must outlive the classifier.
class PartClassifier {
 public:
  explicit PartClassifier(const PartForest* forest);
  void ClassifyPixels(const FloatImage& depth, const LabelImage& foreground, int stride,
                      LabelImage* labels, PartProbabilityImage* probabilities = nullptr);
  // Allocates (and touches) the buffer for images of this size ahead of the first call.
  void Reserve(int width, int height) {
    masked_.assign(static_cast<size_t>(width) * height + 1, 0);
  }

 private:
  const PartForest* forest_;
  std::vector<float> masked_;  // width * height + 1 (the last entry stands for "outside")
};

// Accumulates training images and grows a forest. Images are reduced on the way in to their
// sampled pixels and the foreground's bounding box (millimetres), so many images fit in memory.
class PartForestTrainer {
 public:
  // The options must be valid (CHECKed; call Validate() first).
  explicit PartForestTrainer(const PartForestOptions& options);
  ~PartForestTrainer();

  // depth: metres (0 = none); labels: PartIndex per pixel, kNoPart for background (other values
  // are an error). Foreground = labelled pixels with depth > 0. Pixels are sampled with a seed
  // derived from the options' seed and the image's index, so the same images in the same order
  // give the same samples. An image without foreground adds nothing.
  Status AddImage(const FloatImage& depth, const LabelImage& labels);

  int num_images() const;
  int64_t num_samples() const;
  // Training samples per part.
  std::array<int64_t, kNumParts> class_counts() const;

  // Grows the trees; progress (optional) is called after each tree with (trees done, total).
  // Fails when there are no samples.
  Status Train(PartForest* forest, const std::function<void(int, int)>& progress = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Share of the foreground pixels (labels != kNoPart in `truth`, classified in `predicted`) whose
// predicted part is right; *confusion (optional; resized to kNumParts^2 when its size differs)
// accumulates counts at [truth * kNumParts + predicted]. -1 when no pixel is comparable.
double PartAccuracy(const LabelImage& truth, const LabelImage& predicted,
                    std::vector<int64_t>* confusion = nullptr);

}  // namespace mocap
