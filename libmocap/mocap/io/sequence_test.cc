#include "mocap/io/sequence.h"

#include <algorithm>
#include <filesystem>
#include <utility>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/io/atomic_output.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

// A small two-camera rig (cam0 with registered colour, cam1 depth only) to keep tests fast.
CameraRig SmallRig() {
  CameraRig rig = TwoKinectRig();
  for (RigCamera& camera : rig.cameras) {
    camera.camera.intrinsics = CameraIntrinsics::KinectV1().Scaled(0.125);  // 80x60
    camera.color = camera.camera.intrinsics;
  }
  rig.cameras[1].has_color = false;
  return rig;
}

DepthImage MakeDepth(int frame, int camera) {
  DepthImage depth(80, 60);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x)
      depth(x, y) =
          static_cast<uint16_t>((x + y) % 7 == 0 ? 0 : 500 + 13 * x + 7 * y + 100 * frame + camera);
  return depth;
}

ColorImage MakeColor(int frame) {
  ColorImage color(80, 60);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x)
      color(x, y) =
          Rgb8{static_cast<uint8_t>(x), static_cast<uint8_t>(y), static_cast<uint8_t>(frame)};
  return color;
}

// Writes a 3-frame sequence with truth; returns its folder.
std::string WriteSmallSequence() {
  const std::string dir = JoinPath(testing::MakeTempDir("sequence"), "seq");
  SequenceWriter writer;
  CHECK(writer.Open(dir, SmallRig()).ok());
  JointTrack truth;
  truth.joint_names = EvaluationJointNames();
  for (int f = 0; f < 3; ++f) {
    const int64_t t = f * 33333;
    for (int c = 0; c < 2; ++c) {
      const ColorImage color = MakeColor(f);
      const Status status = writer.AddFrame(c, f, t + c * 1000, MakeDepth(f, c), &color);
      CHECK(status.ok()) << status.message();
    }
    truth.AddFrame(f, t * 1e-6, std::vector<Eigen::Vector3d>(15, Eigen::Vector3d(f, 1, 2)));
  }
  writer.SetTruth(truth);
  CHECK(writer.Close().ok());
  return dir;
}

std::string OpenError(const std::string& dir, SequenceReaderOptions options = {}) {
  SequenceReader reader;
  const Status status = reader.Open(dir, options);
  return status.ok() ? "ok" : status.message();
}

void ReplaceText(const std::string& path, const std::string& from, const std::string& to) {
  std::string text;
  CHECK(ReadFile(path, &text).ok());
  const size_t at = text.find(from);
  CHECK_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  CHECK(WriteFileAtomically(path, text).ok());
}

TEST(Sequence, WriteReadRoundTrip) {
  const std::string dir = WriteSmallSequence();
  SequenceReader reader;
  const Status status = reader.Open(dir);
  ASSERT_TRUE(status.ok()) << status.message();
  ASSERT_EQ(reader.num_cameras(), 2);
  EXPECT_EQ(reader.rig().cameras[0].camera.name, "cam0");
  EXPECT_TRUE(reader.rig().cameras[0].camera.world_from_camera.isApprox(
      SmallRig().cameras[0].camera.world_from_camera, 1e-15));
  DepthImage depth;
  ColorImage color;
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(reader.num_frames(c), 3);
    for (int f = 0; f < 3; ++f) {
      EXPECT_EQ(reader.frames(c)[f].index, f);
      EXPECT_EQ(reader.frames(c)[f].timestamp_us, f * 33333 + c * 1000);
      ASSERT_TRUE(reader.ReadDepth(c, f, &depth).ok());
      const DepthImage expected = MakeDepth(f, c);
      for (size_t i = 0; i < expected.size(); ++i) ASSERT_EQ(depth.data()[i], expected.data()[i]);
    }
  }
  ASSERT_TRUE(reader.ReadColor(0, 2, &color).ok());
  EXPECT_EQ(color(10, 20).r, 10);
  EXPECT_EQ(color(10, 20).g, 20);
  EXPECT_EQ(color(10, 20).b, 2);
  // cam1 has no colour: the writer ignored the image and the frame says so.
  EXPECT_TRUE(reader.frames(1)[0].color.empty());
  EXPECT_FALSE(fs::exists(JoinPath(dir, "cam1/color")));
  EXPECT_NE(reader.ReadColor(1, 0, &color).message().find("has no colour image"),
            std::string::npos);
  EXPECT_NE(reader.ReadDepth(0, 7, &depth).message().find("no frame 7"), std::string::npos);

  ASSERT_TRUE(reader.has_truth());
  JointTrack truth;
  ASSERT_TRUE(reader.ReadTruth(&truth).ok());
  ASSERT_EQ(truth.num_frames(), 3);
  EXPECT_EQ(truth.positions[2][14], Eigen::Vector3d(2, 1, 2));
  EXPECT_EQ(truth.times[1], 33333e-6);
}

TEST(Sequence, DepthInOtherUnitsIsReadAsMillimetres) {
  const std::string dir = WriteSmallSequence();
  ReplaceText(JoinPath(dir, "rig.yaml"), "scale: 0.001", "scale: 0.002");
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  DepthImage depth;
  ASSERT_TRUE(reader.ReadDepth(0, 1, &depth).ok());
  EXPECT_EQ(depth(5, 3), 2 * MakeDepth(1, 0)(5, 3));
}

TEST(Sequence, MissingImagesAreFoundUpFrontOrOnRead) {
  const std::string dir = WriteSmallSequence();
  fs::remove(JoinPath(dir, "cam1/depth/000002.png"));
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam1/frames.csv") + ":4: missing image '" +
                                JoinPath(dir, "cam1/depth/000002.png") + "'");
  SequenceReaderOptions lazy;
  lazy.check_files = false;
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir, lazy).ok());
  DepthImage depth;
  EXPECT_EQ(reader.ReadDepth(1, 2, &depth).message(),
            JoinPath(dir, "cam1/depth/000002.png") + ": no such file");
}

TEST(Sequence, WrongImageSizeOrTypeIsAnError) {
  const std::string dir = WriteSmallSequence();
  // First frame wrong: found at Open.
  ASSERT_TRUE(WriteDepthPng(JoinPath(dir, "cam0/depth/000000.png"), DepthImage(40, 30)).ok());
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam0/depth/000000.png") +
                                ": image is 40x30, rig.yaml says 80x60 for camera 'cam0'");
  ASSERT_TRUE(WriteColorPng(JoinPath(dir, "cam0/depth/000000.png"), MakeColor(0)).ok());
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam0/depth/000000.png") +
                                ": expected a 16-bit single-channel PNG (depth in mm), found "
                                "8-bit 3-channel");
  // A later frame wrong: found when read.
  ASSERT_TRUE(WriteDepthPng(JoinPath(dir, "cam0/depth/000000.png"), MakeDepth(0, 0)).ok());
  ASSERT_TRUE(WriteDepthPng(JoinPath(dir, "cam0/depth/000002.png"), DepthImage(80, 61)).ok());
  ASSERT_TRUE(WriteColorPng(JoinPath(dir, "cam0/color/000001.png"), ColorImage(8, 6)).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  DepthImage depth;
  ColorImage color;
  EXPECT_EQ(reader.ReadDepth(0, 2, &depth).message(),
            JoinPath(dir, "cam0/depth/000002.png") +
                ": image is 80x61, rig.yaml says 80x60 for camera 'cam0'");
  EXPECT_NE(reader.ReadColor(0, 1, &color).message().find("image is 8x6"), std::string::npos);
}

TEST(Sequence, MalformedFramesCsvIsAnErrorNamingTheLine) {
  const std::string dir = WriteSmallSequence();
  const std::string csv = JoinPath(dir, "cam1/frames.csv");
  std::string original;
  ASSERT_TRUE(ReadFile(csv, &original).ok());
  const auto error_with = [&](const std::string& from, const std::string& to) {
    CHECK(WriteFileAtomically(csv, original).ok());
    ReplaceText(csv, from, to);
    return OpenError(dir);
  };
  EXPECT_EQ(error_with("1,34333", "x,34333"), csv + ":3: column 'index': not an integer 'x'");
  EXPECT_EQ(error_with("1,34333", "0,34333"),
            csv + ":3: column 'index': frame indices must increase (0 after 0)");
  EXPECT_EQ(error_with("1,34333", "1,100"),
            csv + ":3: column 'timestamp_us': timestamps must increase (100 after 1000)");
  EXPECT_EQ(error_with("depth/000001.png", "../cam0/depth/000001.png"),
            csv +
                ":3: column 'depth': '../cam0/depth/000001.png' is not a path relative to the "
                "camera folder (printable, at most 255 characters, no '..')");
  // fuzz_frames_csv: a path of binary bytes was printed as it was in every message about it.
  EXPECT_EQ(error_with("depth/000001.png", "depth/\xff\xff.png"),
            csv + ":3: column 'depth': 'depth/\\xff\\xff.png' is not a path relative to the "
                  "camera folder (printable, at most 255 characters, no '..')");
  EXPECT_NE(error_with("depth/000001.png", std::string(300, 'd')).find("is not a path relative"),
            std::string::npos);
  EXPECT_EQ(error_with("depth/000001.png,", "depth/000001.png,color/000001.png"),
            csv + ":3: column 'color': a colour image, but rig.yaml gives camera 'cam1' no colour");
  EXPECT_EQ(error_with("1,34333,depth/000001.png,", "1,34333"),
            csv + ":3: expected 4 fields, found 2");
  EXPECT_EQ(error_with("index,", "frame,"),
            csv + ": missing column 'index' (the header is 'frame,timestamp_us,depth,color')");
}

// Issue 15: a frames.csv saved by a spreadsheet program (with a byte order mark) reads.
TEST(Sequence, FramesCsvWithAByteOrderMarkReads) {
  const std::string dir = WriteSmallSequence();
  const std::string csv = JoinPath(dir, "cam1/frames.csv");
  std::string original;
  ASSERT_TRUE(ReadFile(csv, &original).ok());
  ASSERT_TRUE(WriteFileAtomically(csv, "\xEF\xBB\xBF" + original).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok()) << OpenError(dir);
  EXPECT_EQ(reader.num_frames(1), 3);
}

TEST(Sequence, FolderLevelErrors) {
  EXPECT_EQ(OpenError("/nonexistent/seq"), "/nonexistent/seq: no such folder");
  const std::string dir = WriteSmallSequence();
  // A camera folder the rig does not know.
  fs::create_directories(JoinPath(dir, "cam9"));
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "cam9/frames.csv"), "index\n").ok());
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam9") + ": camera folder 'cam9' is not in rig.yaml");
  fs::remove_all(JoinPath(dir, "cam9"));
  // Other folders and files are fine.
  fs::create_directories(JoinPath(dir, "notes"));
  EXPECT_EQ(OpenError(dir), "ok");
  // A rig camera without its folder or frames.csv.
  fs::rename(JoinPath(dir, "cam1/frames.csv"), JoinPath(dir, "cam1/frames.old"));
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam1/frames.csv") + ": no such file");
  fs::rename(JoinPath(dir, "cam1"), JoinPath(dir, "gone"));
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "cam1") + ": no folder for camera 'cam1' of rig.yaml");
  // rig.yaml problems carry the rig's own message.
  fs::remove(JoinPath(dir, "rig.yaml"));
  EXPECT_EQ(OpenError(dir), JoinPath(dir, "rig.yaml") + ": no such file");
}

TEST(Sequence, UncalibratedRigNeedsTheLenientOption) {
  const std::string dir = JoinPath(testing::MakeTempDir("sequence"), "seq");
  CameraRig rig = SmallRig();
  rig.cameras[1].has_extrinsics = false;
  rig.cameras[1].camera.world_from_camera.setIdentity();
  SequenceWriter writer;
  ASSERT_TRUE(writer.Open(dir, rig).ok());
  ASSERT_TRUE(writer.AddFrame(1, 0, 0, MakeDepth(0, 1)).ok());
  ASSERT_TRUE(writer.Close().ok());
  EXPECT_NE(OpenError(dir).find("cameras[1].world_from_camera: missing key"), std::string::npos);
  SequenceReaderOptions options;
  options.require_extrinsics = false;
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir, options).ok());
  EXPECT_FALSE(reader.rig().cameras[1].has_extrinsics);
  EXPECT_EQ(reader.num_frames(0), 0);
  EXPECT_EQ(reader.num_frames(1), 1);
  EXPECT_FALSE(reader.has_truth());
}

TEST(Sequence, WriterChecksItsInputAndWritesOnlyNewFolders) {
  const std::string root = testing::MakeTempDir("sequence");
  SequenceWriter writer;
  // A non-empty folder is never written into.
  ASSERT_TRUE(WriteFileAtomically(JoinPath(root, "precious.txt"), "x").ok());
  EXPECT_NE(writer.Open(root, SmallRig()).message().find("is not empty"), std::string::npos);
  EXPECT_TRUE(fs::exists(JoinPath(root, "precious.txt")));

  const std::string dir = JoinPath(root, "seq");
  CameraRig rig = SmallRig();
  rig.cameras.push_back(rig.cameras[1]);
  rig.cameras[2].camera.name = "cam2";
  ASSERT_TRUE(writer.Open(dir, rig).ok());
  ColorImage wrong_color(10, 10);
  EXPECT_EQ(writer.AddFrame(0, 0, 0, DepthImage(8, 8)).message(),
            JoinPath(dir, "cam0") + ": frame 0: depth image is 8x8, the rig says 80x60");
  EXPECT_NE(writer.AddFrame(0, 0, 0, MakeDepth(0, 0), &wrong_color)
                .message()
                .find("colour image is 10x10"),
            std::string::npos);
  ASSERT_TRUE(writer.AddFrame(0, 0, 0, MakeDepth(0, 0)).ok());
  EXPECT_NE(writer.AddFrame(0, 0, 10, MakeDepth(0, 0)).message().find("must increase"),
            std::string::npos);
  EXPECT_NE(writer.AddFrame(0, 1, 0, MakeDepth(0, 0)).message().find("must increase"),
            std::string::npos);
  ASSERT_TRUE(writer.AddFrame(2, 0, 0, MakeDepth(0, 2)).ok());
  ASSERT_TRUE(writer.Close().ok());
  EXPECT_NE(writer.Open(dir, SmallRig()).message().find("is not empty"), std::string::npos);

  // Replacing it goes through a staged folder of the writer's kind: ours is replaced whole
  // (cam2 goes), a file a user added stops the replacement.
  SequenceWriterOptions named;
  named.writer = "test-writer";
  StagedFolder staged;
  ASSERT_FALSE(staged.Begin(dir, SequenceFolderKind("test-writer")).ok());  // written by libmocap
  const std::string ours = JoinPath(root, "ours");
  for (int round = 0; round < 2; ++round) {
    ASSERT_TRUE(staged.Begin(ours, SequenceFolderKind("test-writer")).ok());
    ASSERT_TRUE(writer.Open(staged.folder(), round == 0 ? rig : SmallRig(), named).ok());
    ASSERT_TRUE(writer.Close().ok());
    ASSERT_TRUE(staged.Commit().ok());
  }
  EXPECT_FALSE(fs::exists(JoinPath(ours, "cam2")));
  EXPECT_EQ(OpenError(ours), "ok");
  ASSERT_TRUE(WriteFileAtomically(JoinPath(ours, "README"), "mine").ok());
  const Status refused = staged.Begin(ours, SequenceFolderKind("test-writer"));
  EXPECT_NE(refused.message().find("README"), std::string::npos) << refused.message();
  EXPECT_FALSE(staged.Begin(ours, SequenceFolderKind("another-writer")).ok());

  CameraRig bad = SmallRig();
  bad.cameras[1].camera.name = "cam0";
  EXPECT_NE(writer.Open(JoinPath(root, "seq2"), bad).message().find("duplicate camera name"),
            std::string::npos);
}

// Writes `frames` frames of SmallRig() (colour on cam0) with the given writer options.
void WriteFrames(SequenceWriter* writer, int frames) {
  for (int f = 0; f < frames; ++f) {
    const ColorImage color = MakeColor(f);
    for (int c = 0; c < 2; ++c) {
      const Status status = writer->AddFrame(c, f, f * 33333 + c * 1000, MakeDepth(f, c), &color);
      CHECK(status.ok()) << status.message();
    }
  }
}

TEST(Sequence, BackgroundWritingGivesTheSameSequence) {
  const std::string root = testing::MakeTempDir("sequence");
  const int kFrames = 12;
  // Few places in flight and two threads: AddFrame has to wait, and files finish out of order.
  SequenceWriterOptions background;
  background.write_threads = 2;
  background.max_pending_frames = 2;
  SequenceWriterOptions inline_writes;
  inline_writes.write_threads = 0;
  const std::string dir = JoinPath(root, "background");
  const std::string reference = JoinPath(root, "inline");
  for (const auto& [path, options] :
       {std::make_pair(dir, background), std::make_pair(reference, inline_writes)}) {
    SequenceWriter writer;
    ASSERT_TRUE(writer.Open(path, SmallRig(), options).ok());
    WriteFrames(&writer, kFrames);
    ASSERT_TRUE(writer.Close().ok());
  }
  for (const char* camera : {"cam0", "cam1"}) {
    std::string text, reference_text;
    ASSERT_TRUE(ReadFile(JoinPath(JoinPath(dir, camera), "frames.csv"), &text).ok());
    ASSERT_TRUE(
        ReadFile(JoinPath(JoinPath(reference, camera), "frames.csv"), &reference_text).ok());
    EXPECT_EQ(text, reference_text) << camera;
  }
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  ASSERT_EQ(reader.num_frames(0), kFrames);
  ASSERT_EQ(reader.num_frames(1), kFrames);
  for (int f = 0; f < kFrames; ++f) {
    for (int c = 0; c < 2; ++c) {
      DepthImage depth;
      ASSERT_TRUE(reader.ReadDepth(c, f, &depth).ok());
      const DepthImage expected = MakeDepth(f, c);
      ASSERT_TRUE(std::equal(depth.data(), depth.data() + depth.size(), expected.data()))
          << "camera " << c << " frame " << f;
    }
    ColorImage color;
    ASSERT_TRUE(reader.ReadColor(0, f, &color).ok());
    const ColorImage expected = MakeColor(f);
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x) {
        ASSERT_EQ(color(x, y).r, expected(x, y).r);
        ASSERT_EQ(color(x, y).g, expected(x, y).g);
        ASSERT_EQ(color(x, y).b, expected(x, y).b);
      }
  }
  // No temporary is left beside the images.
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }

  // Without Close(), the destructor waits for every image and writes frames.csv.
  const std::string unclosed = JoinPath(root, "unclosed");
  {
    SequenceWriter writer;
    ASSERT_TRUE(writer.Open(unclosed, SmallRig(), background).ok());
    WriteFrames(&writer, kFrames);
  }
  EXPECT_EQ(OpenError(unclosed), "ok");
  SequenceReader unclosed_reader;
  ASSERT_TRUE(unclosed_reader.Open(unclosed).ok());
  EXPECT_EQ(unclosed_reader.num_frames(1), kFrames);
  DepthImage last;
  ASSERT_TRUE(unclosed_reader.ReadDepth(1, kFrames - 1, &last).ok());
  EXPECT_EQ(last(5, 5), MakeDepth(kFrames - 1, 1)(5, 5));
}

TEST(Sequence, FailedBackgroundWriteIsReportedNamingTheFile) {
  const std::string dir = JoinPath(testing::MakeTempDir("sequence"), "seq");
  SequenceWriter writer;
  ASSERT_TRUE(writer.Open(dir, SmallRig()).ok());  // background writing by default
  // cam1/depth becomes a regular file (root ignores permissions, not this): its PNGs cannot be
  // written.
  const std::string depth_dir = JoinPath(JoinPath(dir, "cam1"), "depth");
  fs::remove_all(depth_dir);
  ASSERT_TRUE(WriteFileAtomically(depth_dir, "not a folder").ok());
  Status add_status;
  int frame = 0;
  for (; frame < 40 && add_status.ok(); ++frame) {
    const ColorImage color = MakeColor(frame);
    for (int c = 0; c < 2 && add_status.ok(); ++c) {
      add_status = writer.AddFrame(c, frame, frame * 33333, MakeDepth(frame, c), &color);
    }
  }
  const std::string prefix = depth_dir + "/0000";
  if (!add_status.ok()) {
    // Reported by a later AddFrame, naming the image that failed.
    EXPECT_EQ(add_status.message().rfind(prefix, 0), 0u) << add_status.message();
    EXPECT_NE(add_status.message().find(".png: "), std::string::npos) << add_status.message();
  }
  const Status close_status = writer.Close();
  ASSERT_FALSE(close_status.ok());
  EXPECT_EQ(close_status.message().rfind(prefix, 0), 0u) << close_status.message();
  EXPECT_NE(close_status.message().find(".png: "), std::string::npos) << close_status.message();
  // No frames.csv names images that are not there.
  EXPECT_FALSE(fs::exists(JoinPath(JoinPath(dir, "cam1"), "frames.csv")));
  EXPECT_NE(OpenError(dir), "ok");
}

}  // namespace
}  // namespace mocap
