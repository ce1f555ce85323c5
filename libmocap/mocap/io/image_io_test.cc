#include "mocap/io/image_io.h"

#include <sys/resource.h>

#include <set>
#include <tuple>

#include <gtest/gtest.h>
#include <zlib.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

DepthImage RampDepth(int width, int height) {
  DepthImage depth(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      depth(x, y) = static_cast<uint16_t>((x * 977 + y * 131) % 65536);
  return depth;
}

TEST(ImageIo, DepthRoundTripIsExact) {
  const std::string dir = testing::MakeTempDir("image_io");
  const DepthImage depth = RampDepth(64, 48);
  const std::string path = JoinPath(dir, "d.png");
  ASSERT_TRUE(WriteDepthPng(path, depth).ok());
  DepthImage back(7, 7);  // a buffer of another size is resized
  ASSERT_TRUE(ReadDepthPng(path, &back).ok());
  ASSERT_EQ(back.width(), 64);
  ASSERT_EQ(back.height(), 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(back(x, y), depth(x, y));
  PngInfo info;
  ASSERT_TRUE(ReadPngInfo(path, &info).ok());
  EXPECT_EQ(std::make_tuple(info.width, info.height, info.bit_depth, info.channels),
            std::make_tuple(64, 48, 16, 1));
}

TEST(ImageIo, ColorAndLabelRoundTrips) {
  const std::string dir = testing::MakeTempDir("image_io");
  ColorImage color(5, 3);
  LabelImage labels(5, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) {
      color(x, y) = Rgb8{static_cast<uint8_t>(10 * x), static_cast<uint8_t>(50 * y), 200};
      labels(x, y) = static_cast<uint8_t>(x == 4 ? 255 : x + 5 * y);
    }
  ASSERT_TRUE(WriteColorPng(JoinPath(dir, "c.png"), color).ok());
  ASSERT_TRUE(WriteLabelPng(JoinPath(dir, "l.png"), labels).ok());
  ColorImage color_back;
  LabelImage labels_back;
  ASSERT_TRUE(ReadColorImage(JoinPath(dir, "c.png"), &color_back).ok());
  ASSERT_TRUE(ReadLabelPng(JoinPath(dir, "l.png"), &labels_back).ok());
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) {
      EXPECT_EQ(color_back(x, y).r, color(x, y).r);  // RGB order survives OpenCV's BGR
      EXPECT_EQ(color_back(x, y).g, color(x, y).g);
      EXPECT_EQ(color_back(x, y).b, color(x, y).b);
      EXPECT_EQ(labels_back(x, y), labels(x, y));
    }
  // A grey (label) PNG reads as a colour image with r = g = b.
  ASSERT_TRUE(ReadColorImage(JoinPath(dir, "l.png"), &color_back).ok());
  EXPECT_EQ(color_back(1, 0).r, 1);
  EXPECT_EQ(color_back(1, 0).b, 1);
}

TEST(ImageIo, WrongTypeMissingAndCorruptFilesAreNamedErrors) {
  const std::string dir = testing::MakeTempDir("image_io");
  ColorImage color(4, 4);
  LabelImage labels(4, 4, 3);
  ASSERT_TRUE(WriteColorPng(JoinPath(dir, "c.png"), color).ok());
  ASSERT_TRUE(WriteLabelPng(JoinPath(dir, "l.png"), labels).ok());
  ASSERT_TRUE(WriteDepthPng(JoinPath(dir, "d.png"), RampDepth(4, 4)).ok());
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "bad.png"), "\x89PNG\r\n\x1a\ngarbage").ok());
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "text.png"), "hello").ok());

  DepthImage depth;
  Status s = ReadDepthPng(JoinPath(dir, "c.png"), &depth);
  EXPECT_EQ(s.message(), JoinPath(dir, "c.png") +
                             ": expected a 16-bit single-channel PNG (depth in mm), found 8-bit "
                             "3-channel");
  s = ReadDepthPng(JoinPath(dir, "l.png"), &depth);
  EXPECT_NE(s.message().find("found 8-bit 1-channel"), std::string::npos) << s.message();
  s = ReadDepthPng(JoinPath(dir, "missing.png"), &depth);
  EXPECT_EQ(s.message(), JoinPath(dir, "missing.png") + ": no such file");
  s = ReadDepthPng(JoinPath(dir, "bad.png"), &depth);
  EXPECT_NE(s.message().find("cannot decode"), std::string::npos) << s.message();
  s = ReadDepthPng(JoinPath(dir, "text.png"), &depth);
  EXPECT_NE(s.message().find("not a PNG"), std::string::npos) << s.message();

  ColorImage color_back;
  s = ReadColorImage(JoinPath(dir, "d.png"), &color_back);
  EXPECT_NE(s.message().find("found 16-bit 1-channel"), std::string::npos) << s.message();
  LabelImage labels_back;
  s = ReadLabelPng(JoinPath(dir, "c.png"), &labels_back);
  EXPECT_NE(s.message().find("found 8-bit 3-channel"), std::string::npos) << s.message();
  PngInfo info;
  EXPECT_FALSE(ReadPngInfo(JoinPath(dir, "text.png"), &info).ok());
  EXPECT_FALSE(ReadPngInfo(JoinPath(dir, "missing.png"), &info).ok());

  EXPECT_FALSE(WriteDepthPng(JoinPath(dir, "no/such/dir.png"), RampDepth(4, 4)).ok());
  EXPECT_FALSE(WriteDepthPng(JoinPath(dir, "empty.png"), DepthImage()).ok());
}

// A chunk of a PNG file: length, type, data, CRC over type and data.
std::string PngChunk(const std::string& type, const std::string& data, bool good_crc = true) {
  std::string chunk;
  const uint32_t length = static_cast<uint32_t>(data.size());
  for (int shift = 24; shift >= 0; shift -= 8) chunk.push_back(static_cast<char>(length >> shift));
  chunk += type + data;
  uint32_t crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(chunk.data() + 4),
                                             static_cast<uInt>(chunk.size() - 4)));
  if (!good_crc) crc ^= 1;
  for (int shift = 24; shift >= 0; shift -= 8) chunk.push_back(static_cast<char>(crc >> shift));
  return chunk;
}

// Issue 15: libpng printed "libpng warning: ..." lines of its own before our message.
TEST(ImageIo, LibpngPrintsNothingOfItsOwn) {
  const std::string dir = testing::MakeTempDir("image_io");
  const std::string good = JoinPath(dir, "d.png");
  ASSERT_TRUE(WriteDepthPng(good, RampDepth(8, 6)).ok());
  std::string bytes;
  ASSERT_TRUE(ReadFile(good, &bytes).ok());
  // An ancillary chunk with a bad CRC after IHDR (8 + 25 bytes): libpng warns and skips it.
  const std::string warned = JoinPath(dir, "warned.png");
  ASSERT_TRUE(WriteFileAtomically(
                  warned, bytes.substr(0, 33) + PngChunk("tEXt", "a\0b", false) + bytes.substr(33))
                  .ok());
  // A broken image stream: libpng's error.
  const std::string broken = JoinPath(dir, "broken.png");
  ASSERT_TRUE(WriteFileAtomically(broken, bytes.substr(0, 33) + PngChunk("IDAT", "xyz")).ok());
  ::testing::internal::CaptureStderr();
  DepthImage depth;
  const Status read_warned = ReadDepthPng(warned, &depth);
  const Status read_broken = ReadDepthPng(broken, &depth);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
  // Colour is PNG or JPEG; other formats never reach OpenCV, whose JPEG 2000 decoder printed
  // "OpenJPEG2000: Stream too short" lines for a truncated file.
  const std::string jp2 = JoinPath(dir, "c.jp2");
  ASSERT_TRUE(
      WriteFileAtomically(jp2, std::string("\x00\x00\x00\x0cjP  \r\n\x87\n\x00\x00", 14)).ok());
  ColorImage color;
  ::testing::internal::CaptureStderr();
  const Status read_jp2 = ReadColorImage(jp2, &color);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(read_jp2.message(), jp2 + ": not a PNG or JPEG file");
  EXPECT_TRUE(read_warned.ok()) << read_warned.message();
  EXPECT_EQ(depth.width(), 8);
  ASSERT_FALSE(read_broken.ok());
  EXPECT_EQ(read_broken.message().rfind(broken + ": cannot decode PNG (", 0), 0u)
      << read_broken.message();
}

// Issue 15: the pixels a PNG claims are bounded by what its file can hold before allocating.
TEST(ImageIo, ClaimedSizeIsBoundedByTheFile) {
  const std::string dir = testing::MakeTempDir("image_io");
  const std::string good = JoinPath(dir, "d.png");
  ASSERT_TRUE(WriteDepthPng(good, RampDepth(8, 6)).ok());
  std::string bytes;
  ASSERT_TRUE(ReadFile(good, &bytes).ok());
  // IHDR: width 60000, height 60000, 16-bit grey (7.2 GB of pixels from a file of ~150 bytes).
  const std::string ihdr("\x00\x00\xea\x60\x00\x00\xea\x60\x10\x00\x00\x00\x00", 13);
  const std::string huge = JoinPath(dir, "huge.png");
  ASSERT_TRUE(
      WriteFileAtomically(huge, bytes.substr(0, 8) + PngChunk("IHDR", ihdr) + bytes.substr(33))
          .ok());
  DepthImage depth;
  const Status status = ReadDepthPng(huge, &depth);
  EXPECT_EQ(status.message(),
            huge + ": PNG of 60000x60000 pixels is larger than the limit of 512 MiB");
  // 5000x5000 fits the limit but not a file of this size.
  const std::string ihdr2("\x00\x00\x13\x88\x00\x00\x13\x88\x10\x00\x00\x00\x00", 13);
  ASSERT_TRUE(
      WriteFileAtomically(huge, bytes.substr(0, 8) + PngChunk("IHDR", ihdr2) + bytes.substr(33))
          .ok());
  EXPECT_EQ(ReadDepthPng(huge, &depth).message(),
            huge + ": PNG of 5000x5000 pixels is larger than its " + std::to_string(bytes.size()) +
                "-byte file can hold");
}

// fuzz_png: a 103-byte PNG whose tEXt chunk claims 1.7 GB: libpng only warns about the length,
// then allocated and cleared 1.7 GB (25 s, 1.7 GB resident) before finding the file truncated.
TEST(ImageIo, ChunkLengthsBeyondTheFileAllocateNothing) {
  const std::string dir = testing::MakeTempDir("image_io");
  const std::string good = JoinPath(dir, "d.png");
  ASSERT_TRUE(WriteDepthPng(good, RampDepth(2, 2)).ok());
  std::string bytes;
  ASSERT_TRUE(ReadFile(good, &bytes).ok());
  std::string text = PngChunk("tEXt", "Comment\0fuzz");
  text.replace(0, 4, std::string("\x67\x00\x00\x11", 4));  // claims 0x67000011 bytes
  const std::string lying = JoinPath(dir, "lying.png");
  ASSERT_TRUE(WriteFileAtomically(lying, bytes.substr(0, 33) + text + bytes.substr(33)).ok());
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  DepthImage depth;
  const Status status = ReadDepthPng(lying, &depth);
  getrusage(RUSAGE_SELF, &after);
  EXPECT_EQ(status.message().rfind(lying + ": cannot decode PNG (", 0), 0u) << status.message();
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 256 * 1024) << "KiB more at peak";
}

TEST(ImageIo, ColorizeDepthMapsNearToFarAndHolesToBlack) {
  DepthImage depth(4, 1);
  depth(0, 0) = 0;
  depth(1, 0) = 500;
  depth(2, 0) = 4500;
  depth(3, 0) = 9000;  // clamped to far
  ColorImage color;
  ColorizeDepth(depth, 500, 4500, &color);
  EXPECT_EQ(color(0, 0).r + color(0, 0).g + color(0, 0).b, 0);
  EXPECT_GT(color(1, 0).b, color(1, 0).r);  // near is blue
  EXPECT_GT(color(2, 0).r, color(2, 0).b);  // far is red
  EXPECT_EQ(color(3, 0).r, color(2, 0).r);
  EXPECT_GT(color(1, 0).r + color(1, 0).g + color(1, 0).b, 0);  // a measurement is never black
}

TEST(ImageIo, PartColorsAreDistinct) {
  std::set<std::tuple<int, int, int>> colors;
  for (int label = 0; label < 16; ++label) {
    const Rgb8 c = PartColor(label);
    colors.insert({c.r, c.g, c.b});
  }
  EXPECT_EQ(colors.size(), 16u);
  EXPECT_EQ(colors.count({0, 0, 0}), 0u);
  const Rgb8 background = PartColor(255);
  EXPECT_EQ(background.r + background.g + background.b, 0);
  LabelImage labels(2, 1);
  labels(0, 0) = 3;
  labels(1, 0) = 255;
  ColorImage color;
  ColorizeLabels(labels, &color);
  EXPECT_EQ(color(0, 0).b, PartColor(3).b);
  EXPECT_EQ(color(1, 0).r, 0);
}

}  // namespace
}  // namespace mocap
