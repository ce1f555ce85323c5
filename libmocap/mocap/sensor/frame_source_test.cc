#include "mocap/sensor/frame_source.h"

#include <filesystem>
#include <memory>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

constexpr int64_t kPeriod = 33333;  // 30 fps

CameraRig SmallRig() {
  CameraRig rig = TwoKinectRig();
  for (RigCamera& camera : rig.cameras) {
    camera.camera.intrinsics = CameraIntrinsics::KinectV1().Scaled(0.0625);  // 40x30
    camera.color = camera.camera.intrinsics;
  }
  return rig;
}

// Each depth image holds 1000 * camera + its own frame index everywhere, so a test can see
// which frame it got.
DepthImage Marked(int camera, int frame) {
  return DepthImage(40, 30, static_cast<uint16_t>(1000 * camera + frame + 1));
}

// cameras[c] lists (frame index, timestamp) pairs.
std::string WriteSequence(const std::vector<std::vector<std::pair<int, int64_t>>>& cameras) {
  const std::string dir = JoinPath(testing::MakeTempDir("frame_source"), "seq");
  CameraRig rig = SmallRig();
  while (rig.cameras.size() < cameras.size()) {
    rig.cameras.push_back(rig.cameras.back());
    rig.cameras.back().camera.name = "cam" + std::to_string(rig.cameras.size() - 1);
  }
  rig.cameras.resize(cameras.size());
  SequenceWriter writer;
  CHECK(writer.Open(dir, rig).ok());
  const ColorImage color(40, 30, Rgb8{1, 2, 3});
  for (size_t c = 0; c < cameras.size(); ++c) {
    for (const auto& [index, time] : cameras[c]) {
      const Status status = writer.AddFrame(static_cast<int>(c), index, time,
                                            Marked(static_cast<int>(c), index), &color);
      CHECK(status.ok()) << status.message();
    }
  }
  CHECK(writer.Close().ok());
  return dir;
}

std::vector<std::pair<int, int64_t>> Regular(int frames, int64_t offset = 0) {
  std::vector<std::pair<int, int64_t>> list;
  for (int i = 0; i < frames; ++i) list.push_back({i, i * kPeriod + offset});
  return list;
}

TEST(MatchTimestamps, NearestWithinHalfAPeriodEachUsedOnce) {
  const std::vector<int64_t> driver = {0, 100, 200, 300, 400};
  // 95 is nearest to 100; nothing near 200; 290 and 310 are equally near 300 (the earlier
  // wins); 310 is 90 from 400, beyond 50, so 400 takes 449.
  const std::vector<int64_t> other = {-20, 95, 290, 310, 449, 451};
  const std::vector<int> match = MatchTimestamps(driver, other, 50);
  EXPECT_EQ(match, (std::vector<int>{0, 1, -1, 2, 4}));
  // Exactly half a period away is not "within".
  EXPECT_EQ(MatchTimestamps({0}, {50}, 50), std::vector<int>{-1});
  EXPECT_EQ(MatchTimestamps({0, 10}, {}, 50), (std::vector<int>{-1, -1}));
  // A frame is never used twice, even when two driving frames are close to it.
  EXPECT_EQ(MatchTimestamps({0, 10}, {5}, 50), (std::vector<int>{0, -1}));
}

TEST(SequenceFrameSource, CompleteSequenceYieldsEveryFrameOfEveryCamera) {
  const std::string dir = WriteSequence({Regular(5), Regular(5, 2000)});
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  EXPECT_EQ(source.driver_camera(), 0);
  EXPECT_EQ(source.num_frames(), 5);
  MultiFrame frame;
  bool end = false;
  const uint16_t* buffer = nullptr;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    ASSERT_FALSE(end);
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.timestamp_us, i * kPeriod);
    ASSERT_EQ(frame.cameras.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      ASSERT_TRUE(frame.cameras[c].present);
      EXPECT_EQ(frame.cameras[c].source_index, i);
      EXPECT_EQ(frame.cameras[c].depth(3, 4), 1000 * c + i + 1);
      EXPECT_TRUE(frame.cameras[c].has_color);
      EXPECT_EQ(frame.cameras[c].color(0, 0).b, 3);
    }
    EXPECT_EQ(frame.cameras[1].timestamp_us, i * kPeriod + 2000);
    // The depth buffer is reused, not reallocated.
    if (i == 0) buffer = frame.cameras[0].depth.data();
    EXPECT_EQ(frame.cameras[0].depth.data(), buffer);
  }
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
  ASSERT_TRUE(source.Rewind().ok());
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_FALSE(end);
  EXPECT_EQ(frame.index, 0);
}

TEST(SequenceFrameSource, ADroppedFrameLeavesAGapWithoutShifting) {
  std::vector<std::pair<int, int64_t>> dropped = Regular(6);
  dropped.erase(dropped.begin() + 2);  // camera 1 lost frame 2
  const std::string dir = WriteSequence({Regular(6), dropped});
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  MultiFrame frame;
  bool end = false;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    ASSERT_FALSE(end);
    EXPECT_EQ(frame.index, i);
    EXPECT_TRUE(frame.cameras[0].present);
    EXPECT_EQ(frame.cameras[1].present, i != 2) << i;
    if (i != 2) {
      EXPECT_EQ(frame.cameras[1].depth(0, 0), 1000 + i + 1) << "shifted at " << i;
    }
  }
}

TEST(SequenceFrameSource, TheCameraWithMostFramesDrives) {
  std::vector<std::pair<int, int64_t>> dropped = Regular(6);
  dropped.erase(dropped.begin() + 4);
  const std::string dir = WriteSequence({dropped, Regular(6)});
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  EXPECT_EQ(source.driver_camera(), 1);
  EXPECT_EQ(source.num_frames(), 6);
  MultiFrame frame;
  bool end = false;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    EXPECT_EQ(frame.cameras[0].present, i != 4);
  }
  // The driver can be chosen instead.
  SequenceFrameSourceOptions options;
  options.driver_camera = 0;
  ASSERT_TRUE(source.Open(dir, options).ok());
  EXPECT_EQ(source.num_frames(), 5);
  options.driver_camera = 2;
  EXPECT_NE(source.Open(dir, options).message().find("driver camera 2 does not exist"),
            std::string::npos);
}

TEST(SequenceFrameSource, JitteredTimestampsPairTheRightFrames) {
  // Camera 1 runs on its own clock: 12 ms late with up to +-4 ms jitter (always within half a
  // period, 16.7 ms), and it started one frame late (its frame 0 belongs with camera 0's frame
  // 1). Camera 2 is 17 ms late: its frame k is nearer camera 0's frame k+1 (16.3 ms) than frame
  // k (17 ms), so it joins one frame later and camera 0's frame 0 has no partner from it.
  const int64_t jitter[] = {3000, -4000, 1000, 4000, -2500, 0, -3900, 2200};
  std::vector<std::pair<int, int64_t>> late;
  std::vector<std::pair<int, int64_t>> later;
  for (int i = 1; i < 8; ++i) late.push_back({i - 1, i * kPeriod + 12000 + jitter[i]});
  for (int i = 0; i < 8; ++i) later.push_back({i, i * kPeriod + 17000});
  const std::string dir = WriteSequence({Regular(8), late, later});
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  MultiFrame frame;
  bool end = false;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    ASSERT_EQ(frame.cameras.size(), 3u);
    EXPECT_EQ(frame.cameras[1].present, i >= 1) << i;
    EXPECT_EQ(frame.cameras[2].present, i >= 1) << i;
    if (i >= 1) {
      EXPECT_EQ(frame.cameras[1].source_index, i - 1);
      EXPECT_EQ(frame.cameras[1].depth(1, 1), 1000 + i);
      EXPECT_EQ(frame.cameras[2].source_index, i - 1);
      EXPECT_EQ(frame.cameras[2].depth(1, 1), 2000 + i);
    }
  }
}

TEST(SequenceFrameSource, FrameRangeAndColourOption) {
  const std::string dir = WriteSequence({Regular(6), Regular(6)});
  SequenceFrameSourceOptions options;
  options.begin_frame = 2;
  options.end_frame = 4;
  options.read_color = false;
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir, options).ok());
  EXPECT_EQ(source.num_frames(), 2);
  MultiFrame frame;
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_EQ(frame.index, 2);
  EXPECT_FALSE(frame.cameras[0].has_color);
  EXPECT_EQ(frame.cameras[1].depth(0, 0), 1003);
}

TEST(SequenceFrameSource, AnUnreadableFrameIsAnErrorNotACrash) {
  const std::string dir = WriteSequence({Regular(3), Regular(3)});
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "cam1/depth/000001.png"), "not a png").ok());
  SequenceFrameSource source;
  ASSERT_TRUE(source.Open(dir).ok());
  MultiFrame frame;
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  const Status status = source.Next(&frame, &end);
  EXPECT_EQ(status.message(), JoinPath(dir, "cam1/depth/000001.png") + ": not a PNG file");

  std::unique_ptr<FrameSource> any;
  ASSERT_TRUE(OpenFrameSource(dir, &any).ok());
  EXPECT_EQ(any->num_frames(), 3);
  EXPECT_FALSE(OpenFrameSource(JoinPath(dir, "nothing"), &any).ok());
}

// Single-camera sources (as .oni recordings are) combined into one rig: source 0 drives, the
// other joins with its frame nearest in time within half a period, or is absent; the rig's
// calibration replaces the sources' own; a source count that differs from the rig is an error.
TEST(CombinedFrameSource, PairsSingleCameraSourcesByTime) {
  std::vector<std::pair<int, int64_t>> late = Regular(6, /*offset=*/9000);  // 9 ms late
  late.erase(late.begin() + 3);                                             // dropped frame 3
  std::vector<std::unique_ptr<FrameSource>> sources;
  for (const auto& frames : {Regular(6), late}) {
    auto source = std::make_unique<SequenceFrameSource>();
    ASSERT_TRUE(source->Open(WriteSequence({frames})).ok());
    ASSERT_EQ(source->rig().cameras.size(), 1u);
    sources.push_back(std::move(source));
  }
  CameraRig rig = SmallRig();
  rig.cameras[1].camera.world_from_camera.translation() << 1.0, 2.0, 3.0;
  CombinedFrameSource combined;
  ASSERT_TRUE(combined.Open(std::move(sources), rig).ok());
  EXPECT_EQ(combined.rig().cameras.size(), 2u);
  EXPECT_EQ(combined.rig().cameras[1].camera.world_from_camera.translation(),
            Eigen::Vector3d(1.0, 2.0, 3.0));
  MultiFrame frame;
  bool end = false;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(combined.Next(&frame, &end).ok());
    ASSERT_FALSE(end) << i;
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.timestamp_us, i * kPeriod);
    ASSERT_EQ(frame.cameras.size(), 2u);
    EXPECT_TRUE(frame.cameras[0].present);
    EXPECT_EQ(frame.cameras[0].depth(0, 0), i + 1);
    EXPECT_EQ(frame.cameras[1].present, i != 3) << i;
    if (i != 3) {
      EXPECT_EQ(frame.cameras[1].depth(0, 0), i + 1) << "shifted at " << i;
      EXPECT_EQ(frame.cameras[1].timestamp_us, i * kPeriod + 9000);
    }
  }
  ASSERT_TRUE(combined.Next(&frame, &end).ok());
  EXPECT_TRUE(end);

  std::vector<std::unique_ptr<FrameSource>> one;
  one.push_back(std::make_unique<SequenceFrameSource>());
  ASSERT_TRUE(
      static_cast<SequenceFrameSource*>(one[0].get())->Open(WriteSequence({Regular(2)})).ok());
  CombinedFrameSource mismatched;
  EXPECT_FALSE(mismatched.Open(std::move(one), rig).ok());  // one source, two rig cameras
}

}  // namespace
}  // namespace mocap
