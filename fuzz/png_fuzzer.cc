// PNG images (io/image_io.h): the bytes as a file read as depth, colour and labels, and its
// header alone (ReadPngInfo, used to check a sequence up front). Random bytes almost never carry
// the right chunk CRCs, so the harness writes the right CRC into every whole chunk first: what is
// fuzzed is then the decoding behind the CRC check.
#include <cstdint>
#include <string>

#include <zlib.h>

#include "fuzz_util.h"
#include "mocap/io/image_io.h"

namespace {

uint32_t BigEndian32(const std::string& bytes, size_t at) {
  return (uint32_t(uint8_t(bytes[at])) << 24) | (uint32_t(uint8_t(bytes[at + 1])) << 16) |
         (uint32_t(uint8_t(bytes[at + 2])) << 8) | uint32_t(uint8_t(bytes[at + 3]));
}

void FixChunkCrcs(std::string* bytes) {
  for (size_t at = 8; at + 12 <= bytes->size();) {
    const uint64_t length = BigEndian32(*bytes, at);
    if (at + 12 + length > bytes->size()) break;
    const uint32_t crc = static_cast<uint32_t>(crc32(
        0, reinterpret_cast<const Bytef*>(bytes->data() + at + 4), static_cast<uInt>(length + 4)));
    for (int k = 0; k < 4; ++k)
      (*bytes)[at + 8 + length + k] = static_cast<char>(crc >> (24 - 8 * k));
    at += 12 + length;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  std::string bytes(fuzz::Bytes(data, size));
  FixChunkCrcs(&bytes);
  const std::string path = fuzz::WriteScratchFile("in.png", bytes);
  PngInfo info;
  fuzz::CheckMessage(ReadPngInfo(path, &info), path);
  DepthImage depth;
  fuzz::CheckMessage(ReadDepthPng(path, &depth), path);
  ColorImage color;
  fuzz::CheckMessage(ReadColorImage(path, &color), path);
  LabelImage labels;
  fuzz::CheckMessage(ReadLabelPng(path, &labels), path);
  return 0;
}
