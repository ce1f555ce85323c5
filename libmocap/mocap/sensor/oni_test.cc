// The .oni round trip: recordings written by OniWriter play back through Debian's OpenNI2 (its
// OniFile driver) frame for frame with identical depth values; broken files are errors.
#include <filesystem>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/io/sequence.h"
#include "mocap/sensor/oni_convert.h"
#include "mocap/sensor/oni_writer.h"
#include "mocap/sensor/openni_source.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr uint64_t kPeriod = 33333;

CameraIntrinsics SmallIntrinsics() { return CameraIntrinsics::KinectV1().Scaled(0.25); }

DepthImage Depth(int frame) {
  DepthImage depth(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      depth(x, y) = (x + 3 * y + frame) % 11 == 0
                        ? 0
                        : static_cast<uint16_t>(500 + 17 * x + 29 * y + 1000 * frame);
  return depth;
}

ColorImage Color(int frame) {
  ColorImage color(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      color(x, y) =
          Rgb8{static_cast<uint8_t>(x), static_cast<uint8_t>(y), static_cast<uint8_t>(40 * frame)};
  return color;
}

std::string WriteRecording(const std::string& dir, int frames, bool with_color) {
  const std::string path = JoinPath(dir, with_color ? "rgbd.oni" : "depth.oni");
  OniWriter writer;
  OniWriterOptions options;
  options.with_color = with_color;
  const CameraIntrinsics k = SmallIntrinsics();
  CHECK(writer.Open(path, k, options, &k).ok());
  for (int f = 0; f < frames; ++f) {
    CHECK(writer.AddDepth(Depth(f), 1000000 + f * kPeriod).ok());
    if (with_color) CHECK(writer.AddColor(Color(f), 1000000 + f * kPeriod + 300).ok());
  }
  const Status status = writer.Close();
  CHECK(status.ok()) << status.message();
  return path;
}

class OniTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    if (!OpenNiAvailable(&error)) GTEST_SKIP() << error;
    dir_ = testing::MakeTempDir("oni");
  }
  void TearDown() override {
    std::error_code error;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, error);  // recordings are large
  }
  std::string dir_;
};

std::string Le32(uint32_t v) {
  std::string out;
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>(v >> (8 * b)));
  return out;
}

// A record of the 1.0.1 layout: magic, type, node, fields size (with this header), payload size,
// undo position; then the fields.
std::string Record(uint32_t type, uint32_t node, const std::string& fields) {
  return Le32(0x0052494E) + Le32(type) + Le32(node) + Le32(28 + fields.size()) + Le32(0) +
         std::string(8, '\0') + fields;
}

// Issue 15: a corrupt file with thousands of streams made the walk quadratic; more than 64 is an
// error (a recording holds depth, colour and IR at most).
TEST(OniInspectTest, TooManyStreamsIsAnError) {
  const std::string dir = testing::MakeTempDir("oni_streams");
  const std::string header = std::string("NI10") +
                             std::string("\x01\x00\x01\x00\x00\x00\x00\x00", 8) +
                             std::string(12, '\0');
  const std::string node = Le32(6) + std::string("Depth\0", 6) + Le32(2) + "NONE";
  std::string three = header, many = header;
  for (uint32_t n = 1; n <= 65; ++n) {
    if (n <= 3) three += Record(0x0D, n, node);
    many += Record(0x0D, n, node);
  }
  three += Record(0x0B, 0, "");
  many += Record(0x0B, 0, "");
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "three.oni"), three).ok());
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "many.oni"), many).ok());
  OniFileInfo info;
  const Status status = InspectOniFile(JoinPath(dir, "three.oni"), &info);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(info.streams.size(), 3u);
  const size_t record = 28 + node.size();
  EXPECT_EQ(InspectOniFile(JoinPath(dir, "many.oni"), &info).message(),
            JoinPath(dir, "many.oni") + ": more than 64 streams at byte " +
                std::to_string(24 + 64 * record));
}

TEST_F(OniTest, InspectReadsWhatTheWriterWrote) {
  const std::string path = WriteRecording(dir_, 4, true);
  OniFileInfo info;
  ASSERT_TRUE(InspectOniFile(path, &info).ok());
  ASSERT_EQ(info.streams.size(), 2u);
  EXPECT_EQ(info.streams[0].node_type, 2);
  EXPECT_EQ(info.streams[0].codec, "NONE");
  EXPECT_EQ(info.streams[0].num_frames, 4);
  EXPECT_EQ(info.streams[0].width, kWidth);
  EXPECT_EQ(info.streams[0].oni_pixel_format, 100);
  EXPECT_NEAR(info.streams[0].horizontal_fov, 2 * std::atan(kWidth / (2 * SmallIntrinsics().fx)),
              1e-12);
  EXPECT_EQ(info.streams[1].node_type, 3);
  EXPECT_EQ(info.streams[1].oni_pixel_format, 200);
}

TEST_F(OniTest, OpenNiPlaysOurDepthRecordingFrameForFrame) {
  const int frames = 6;
  const std::string path = WriteRecording(dir_, frames, false);
  OpenNiFrameSource source;
  OpenNiSourceOptions options;
  options.timeout_ms = 3000;
  const Status status = source.Open(path, options);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(source.num_frames(), frames);
  const CameraRig& rig = source.rig();
  ASSERT_EQ(rig.cameras.size(), 1u);
  const CameraIntrinsics& k = rig.cameras[0].camera.intrinsics;
  EXPECT_EQ(k.width, kWidth);
  EXPECT_EQ(k.height, kHeight);
  EXPECT_NEAR(k.fx, SmallIntrinsics().fx, 1e-3);  // fields of view are stored as float by OpenNI
  EXPECT_FALSE(rig.cameras[0].has_color);
  MultiFrame frame;
  for (int f = 0; f < frames; ++f) {
    bool end = true;
    const Status next = source.Next(&frame, &end);
    ASSERT_TRUE(next.ok()) << next.message();
    ASSERT_FALSE(end) << "ended after " << f << " frames";
    ASSERT_EQ(frame.cameras.size(), 1u);
    EXPECT_EQ(frame.index, f);
    EXPECT_EQ(frame.timestamp_us, static_cast<int64_t>(f * kPeriod));
    const DepthImage expected = Depth(f);
    const DepthImage& got = frame.cameras[0].depth;
    ASSERT_EQ(got.width(), kWidth);
    ASSERT_EQ(got.height(), kHeight);
    int differences = 0;
    for (size_t i = 0; i < expected.size(); ++i) differences += got.data()[i] != expected.data()[i];
    EXPECT_EQ(differences, 0) << "frame " << f;
  }
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
  EXPECT_EQ(source.dropped_frames(), 0);
}

TEST_F(OniTest, OpenNiPlaysDepthWithColour) {
  const int frames = 5;
  const std::string path = WriteRecording(dir_, frames, true);
  OpenNiFrameSource source;
  OpenNiSourceOptions options;
  options.timeout_ms = 3000;
  const Status status = source.Open(path, options);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_TRUE(source.rig().cameras[0].has_color);
  EXPECT_TRUE(source.rig().cameras[0].color_registered);
  MultiFrame frame;
  for (int f = 0; f < frames; ++f) {
    bool end = true;
    const Status next = source.Next(&frame, &end);
    ASSERT_TRUE(next.ok()) << next.message();
    ASSERT_FALSE(end) << "ended after " << f << " frames";
    EXPECT_EQ(frame.cameras[0].depth(7, 9), Depth(f)(7, 9));
    ASSERT_TRUE(frame.cameras[0].has_color) << "frame " << f;
    EXPECT_EQ(frame.cameras[0].color(7, 9).r, 7);
    EXPECT_EQ(frame.cameras[0].color(7, 9).g, 9);
    EXPECT_EQ(frame.cameras[0].color(7, 9).b, 40 * f);
  }
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
}

TEST_F(OniTest, BrokenRecordingsAreErrorsNamingTheFile) {
  const std::string path = WriteRecording(dir_, 3, false);
  std::string bytes;
  ASSERT_TRUE(ReadFile(path, &bytes).ok());
  const auto open_error = [&](const std::string& contents) {
    const std::string broken = JoinPath(dir_, "broken.oni");
    CHECK(WriteFileAtomically(broken, contents).ok());
    OpenNiFrameSource source;
    const Status status = source.Open(broken);
    return status.ok() ? std::string("ok") : status.message().substr(broken.size());
  };
  EXPECT_EQ(open_error(bytes), "ok");
  EXPECT_EQ(open_error(bytes.substr(0, bytes.size() / 2)).rfind(": truncated at byte", 0), 0u);
  EXPECT_EQ(open_error("hello"), ": not an OpenNI recording (no NI10 header)");
  std::string corrupt = bytes;
  corrupt[24] ^= 0x5a;  // the first record's magic
  EXPECT_EQ(open_error(corrupt), ": corrupt record at byte 24");
  OpenNiFrameSource source;
  EXPECT_EQ(source.Open(JoinPath(dir_, "missing.oni")).message(),
            JoinPath(dir_, "missing.oni") + ": no such file");
}

TEST_F(OniTest, ConvertWritesASequenceWithTheRecordedFrames) {
  const std::string colour_dir = JoinPath(dir_, "a");
  const std::string depth_dir = JoinPath(dir_, "b");
  std::filesystem::create_directories(colour_dir);
  std::filesystem::create_directories(depth_dir);
  const std::string first = WriteRecording(colour_dir, 4, true);
  const std::string second = WriteRecording(depth_dir, 3, false);
  const std::string seq = JoinPath(dir_, "seq");
  OniConvertSummary summary;
  int progress_calls = 0;
  OniConvertOptions options;
  options.progress = [&](int done, int total) {
    ++progress_calls;
    EXPECT_EQ(total, 7);
    EXPECT_LE(done, total);
  };
  const Status status = ConvertOniToSequence({first, second}, seq, options, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(progress_calls, 7);
  EXPECT_EQ(summary.frames, (std::vector<int>{4, 3}));
  EXPECT_TRUE(summary.needs_calibration);

  // The sequence needs calibration: the strict reader refuses it, the lenient one reads it.
  SequenceReader reader;
  EXPECT_NE(reader.Open(seq).message().find("cameras[1].world_from_camera: missing key"),
            std::string::npos);
  SequenceReaderOptions lenient;
  lenient.require_extrinsics = false;
  ASSERT_TRUE(reader.Open(seq, lenient).ok());
  ASSERT_EQ(reader.num_cameras(), 2);
  EXPECT_TRUE(reader.rig().cameras[0].has_extrinsics);
  EXPECT_TRUE(
      reader.rig().cameras[0].camera.world_from_camera.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(reader.rig().cameras[0].has_color);
  EXPECT_FALSE(reader.rig().cameras[1].has_color);
  EXPECT_NEAR(reader.rig().cameras[1].camera.intrinsics.fx, SmallIntrinsics().fx, 1e-3);
  DepthImage depth;
  ColorImage color;
  for (int f = 0; f < 4; ++f) {
    EXPECT_EQ(reader.frames(0)[f].timestamp_us, static_cast<int64_t>(f * kPeriod));
    ASSERT_TRUE(reader.ReadDepth(0, f, &depth).ok());
    const DepthImage expected = Depth(f);
    for (size_t i = 0; i < expected.size(); ++i) ASSERT_EQ(depth.data()[i], expected.data()[i]);
    ASSERT_TRUE(reader.ReadColor(0, f, &color).ok());
    EXPECT_EQ(color(3, 4).b, 40 * f);
  }
  EXPECT_EQ(reader.num_frames(1), 3);

  // A rig given for the wrong number of cameras, or a broken input, is an error.
  options.rig_path = JoinPath(seq, "rig.yaml");
  EXPECT_NE(ConvertOniToSequence({first}, JoinPath(dir_, "seq2"), options, nullptr)
                .message()
                .find("has 2 cameras for 1 recordings"),
            std::string::npos);
  options.rig_path.clear();
  EXPECT_EQ(ConvertOniToSequence({first, JoinPath(dir_, "nope.oni")}, JoinPath(dir_, "seq3"),
                                 options, nullptr)
                .message(),
            JoinPath(dir_, "nope.oni") + ": no such file");
}

}  // namespace
}  // namespace mocap
