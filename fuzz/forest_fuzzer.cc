// Part forest files (detection/part_forest.h). The file ends in an FNV-1a checksum that random
// bytes almost never match, so when the first byte is odd the harness writes the right checksum
// over the last 8 bytes: then the structural checks behind it are what is fuzzed. A forest that
// reads classifies a small depth image.
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_util.h"
#include "mocap/detection/part_forest.h"

namespace {

uint64_t Fnv1a64(const char* data, size_t size) {
  uint64_t hash = 14695981039346656037ull;
  for (size_t i = 0; i < size; ++i) {
    hash ^= static_cast<unsigned char>(data[i]);
    hash *= 1099511628211ull;
  }
  return hash;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  if (size == 0) return 0;
  std::string bytes(fuzz::Bytes(data + 1, size - 1));
  if ((data[0] & 1) != 0 && bytes.size() >= 8) {
    const uint64_t sum = Fnv1a64(bytes.data(), bytes.size() - 8);
    std::memcpy(&bytes[bytes.size() - 8], &sum, 8);
  }
  PartForest forest;
  const Status status = forest.Parse(bytes, "in.forest");
  fuzz::CheckMessage(status, "in.forest");
  if (!status.ok()) return 0;
  FloatImage depth(16, 12, 2.0f);
  LabelImage foreground(16, 12, 1);
  for (int x = 0; x < 16; ++x) depth(x, 5) = 0.5f + 0.1f * x;
  LabelImage labels;
  forest.ClassifyPixels(depth, foreground, 1, &labels);
  return 0;
}
