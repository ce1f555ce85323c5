#include "mocap/detection/part_forest.h"

#include <cmath>
#include <cstring>

#include "mocap/io/file_util.h"

// The forest's file format: PartForest::Serialize / Write / Read / Parse (part_forest.h).

namespace mocap {
namespace {

constexpr char kMagic[8] = {'M', 'O', 'C', 'A', 'P', 'R', 'D', 'F'};
constexpr uint32_t kVersion = 1;
constexpr size_t kNodeBytes = 5 * 4 + 2 * 4;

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

}  // namespace mocap
