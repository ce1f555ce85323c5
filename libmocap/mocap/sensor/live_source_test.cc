#include "mocap/sensor/live_source.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

CameraRig SmallRig() {
  CameraRig rig = TwoKinectRig();
  for (RigCamera& camera : rig.cameras) {
    camera.camera.intrinsics = CameraIntrinsics::KinectV1().Scaled(0.0625);  // 40x30
    camera.color = camera.camera.intrinsics;
  }
  return rig;
}

// Each depth pixel holds 1000 * camera + frame + 1, so a test can see which frame it got.
uint16_t Mark(int camera, int frame) { return static_cast<uint16_t>(1000 * camera + frame + 1); }

// `frames` two-camera frames, `period_us` apart, as fast as asked (a recording, not paced);
// frame `fail_at` is an error.
class FakeRecording : public FrameSource {
 public:
  FakeRecording(int frames, int64_t period_us, int fail_at = -1)
      : frames_(frames), period_us_(period_us), fail_at_(fail_at), rig_(SmallRig()) {}

  Status Next(MultiFrame* frame, bool* end) override {
    *end = next_ >= frames_;
    if (*end) return Status::Ok();
    if (next_ == fail_at_) return Status::IoError("fake.oni: the device stopped");
    frame->index = next_;
    frame->timestamp_us = next_ * period_us_;
    frame->cameras.resize(2);
    for (int c = 0; c < 2; ++c) {
      CameraFrame& camera = frame->cameras[c];
      camera.present = true;
      camera.depth = DepthImage(40, 30, Mark(c, next_));
      camera.has_color = false;
      camera.timestamp_us = frame->timestamp_us + 1000 * c;
      camera.source_index = next_;
    }
    ++next_;
    return Status::Ok();
  }
  const CameraRig& rig() const override { return rig_; }
  int num_frames() const override { return frames_; }

 private:
  int frames_;
  int64_t period_us_;
  int fail_at_;
  CameraRig rig_;
  int next_ = 0;
};

std::unique_ptr<FrameSource> Replayed(int frames, int64_t period_us, double speed = 1.0,
                                      int fail_at = -1) {
  return std::make_unique<RealtimeReplaySource>(
      std::make_unique<FakeRecording>(frames, period_us, fail_at), speed);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(RealtimeReplaySource, DeliversEachFrameNoEarlierThanItsTimestamp) {
  for (double speed : {1.0, 2.0}) {
    RealtimeReplaySource source(std::make_unique<FakeRecording>(6, 50000), speed);
    MultiFrame frame;
    bool end = false;
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    const auto start = std::chrono::steady_clock::now();
    for (int i = 1; i < 6; ++i) {
      ASSERT_TRUE(source.Next(&frame, &end).ok());
      ASSERT_FALSE(end);
      EXPECT_EQ(frame.index, i);
      // Frame i is due i * 50 ms / speed after frame 0 (a lower bound: a loaded machine is late).
      EXPECT_GE(SecondsSince(start), i * 0.050 / speed - 0.002) << "speed " << speed;
    }
    ASSERT_TRUE(source.Next(&frame, &end).ok());
    EXPECT_TRUE(end);
  }
}

TEST(RealtimeReplaySource, InterruptEndsAWaitingNext) {
  RealtimeReplaySource source(std::make_unique<FakeRecording>(3, 3600LL * 1000000));  // 1 h apart
  MultiFrame frame;
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  std::thread interrupter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    source.Interrupt();
  });
  ASSERT_TRUE(source.Next(&frame, &end).ok());  // would wait an hour
  interrupter.join();
  EXPECT_TRUE(end);
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
}

// A consumer slower than the capture gets the newest frame each time; every frame is either
// delivered or listed once as dropped, in order; nothing queues.
TEST(LiveFrameSource, SlowConsumerGetsTheNewestFrameAndEveryOtherIsListedAsDropped) {
  constexpr int kFrames = 30;
  LiveFrameSource source;
  ASSERT_TRUE(source.Open(Replayed(kFrames, 20000)).ok());  // 50 fps
  std::vector<int> seen;  // delivered and dropped, in the order reported
  int delivered = 0, dropped = 0;
  int64_t last_capture = 0;
  MultiFrame frame;
  for (;;) {
    const int captured_before = source.frames_captured();
    bool end = false;
    const Status status = source.Next(&frame, &end);
    ASSERT_TRUE(status.ok()) << status.message();
    if (end) break;
    // The slot held the newest frame captured when we asked (or one just being published).
    EXPECT_GE(frame.index, captured_before - 2);
    for (int index : frame.dropped_before) seen.push_back(index);
    seen.push_back(frame.index);
    dropped += static_cast<int>(frame.dropped_before.size());
    ++delivered;
    EXPECT_GT(frame.capture_time_us, last_capture);
    EXPECT_LE(frame.capture_time_us, SteadyMicroseconds());
    last_capture = frame.capture_time_us;
    ASSERT_EQ(frame.cameras.size(), 2u);
    EXPECT_EQ(frame.cameras[1].depth(0, 0), Mark(1, frame.index));
    std::this_thread::sleep_for(std::chrono::milliseconds(70));  // a slow tracker
  }
  std::vector<int> all(kFrames);
  for (int i = 0; i < kFrames; ++i) all[i] = i;
  EXPECT_EQ(seen, all);
  EXPECT_GT(dropped, 0);
  EXPECT_LT(delivered, kFrames);
  EXPECT_EQ(source.frames_captured(), kFrames);
  EXPECT_EQ(source.frames_dropped(), dropped);
  EXPECT_TRUE(source.Stop().ok());
}

TEST(LiveFrameSource, RecordsEveryCapturedFrameTheDroppedOnesToo) {
  const std::string dir = JoinPath(testing::MakeTempDir("live_source"), "recorded");
  constexpr int kFrames = 12;
  {
    LiveFrameSourceOptions options;
    options.record_dir = dir;
    LiveFrameSource source;
    ASSERT_TRUE(source.Open(Replayed(kFrames, 33333, /*speed=*/4.0), options).ok());
    MultiFrame frame;
    int dropped = 0;
    for (bool end = false;;) {
      ASSERT_TRUE(source.Next(&frame, &end).ok());
      if (end) break;
      dropped += static_cast<int>(frame.dropped_before.size());
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
    EXPECT_GT(dropped, 0);
    EXPECT_TRUE(source.Stop().ok());
  }
  SequenceReader reader;
  const Status opened = reader.Open(dir);
  ASSERT_TRUE(opened.ok()) << opened.message();
  ASSERT_EQ(reader.num_cameras(), 2);
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(reader.num_frames(c), kFrames);
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_EQ(reader.frames(c)[i].index, i);
      EXPECT_EQ(reader.frames(c)[i].timestamp_us, i * 33333 + 1000 * c);
      DepthImage depth;
      ASSERT_TRUE(reader.ReadDepth(c, i, &depth).ok());
      EXPECT_EQ(depth(20, 15), Mark(c, i));
    }
  }
}

TEST(LiveFrameSource, CaptureErrorComesAfterTheFramesBeforeIt) {
  LiveFrameSource source;
  ASSERT_TRUE(source.Open(Replayed(10, 1000, 1.0, /*fail_at=*/4)).ok());
  MultiFrame frame;
  int last = -1;
  Status status;
  bool end = false;
  while (status.ok() && !end) {
    status = source.Next(&frame, &end);
    if (status.ok() && !end) last = frame.index;
  }
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_NE(status.message().find("fake.oni: the device stopped"), std::string::npos);
  EXPECT_EQ(last, 3);                           // frames 0-3 were captured; 3 is the newest
  ASSERT_TRUE(source.Next(&frame, &end).ok());  // reported once, then the end
  EXPECT_TRUE(end);
}

TEST(LiveFrameSource, IsCausalAndRefusesAForeignRecordingFolder) {
  LiveFrameSource source;
  ASSERT_TRUE(source.Open(Replayed(3, 1000)).ok());
  const Status sampled =
      source.SampleDepthFrames(0, 5, [](const DepthImage&) { return Status::Ok(); });
  EXPECT_EQ(sampled.code(), StatusCode::kNotFound);
  EXPECT_EQ(source.Rewind().code(), StatusCode::kNotFound);

  const std::string foreign = testing::MakeTempDir("live_source_foreign");
  ASSERT_TRUE(WriteFileAtomically(JoinPath(foreign, "notes.txt"), "a user's file\n").ok());
  LiveFrameSourceOptions options;
  options.record_dir = foreign;
  LiveFrameSource recording;
  const Status refused = recording.Open(Replayed(3, 1000), options);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find(foreign), std::string::npos) << refused.message();
  EXPECT_TRUE(std::filesystem::exists(JoinPath(foreign, "notes.txt")));
}

// Nothing is captured (and so nothing dropped) before the consumer asks for its first frame: the
// frames of the tracker's set-up (loading the detector) are not lost to the run.
TEST(LiveFrameSource, CaptureStartsAtTheFirstNext) {
  LiveFrameSource source;
  ASSERT_TRUE(source.Open(std::make_unique<FakeRecording>(5, 1000)).ok());  // not paced
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(source.frames_captured(), 0);
  MultiFrame frame;
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_FALSE(end);
  EXPECT_GE(source.frames_captured(), 1);
  LiveFrameSource never_started;
  ASSERT_TRUE(never_started.Open(std::make_unique<FakeRecording>(5, 1000)).ok());
  EXPECT_TRUE(never_started.Stop().ok());
  ASSERT_TRUE(never_started.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
  EXPECT_EQ(never_started.frames_captured(), 0);
}

TEST(LiveFrameSource, StopEndsAWaitingCapture) {
  LiveFrameSource source;
  ASSERT_TRUE(source.Open(Replayed(3, 3600LL * 1000000)).ok());  // frame 1 is due in an hour
  MultiFrame frame;
  bool end = false;
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_EQ(frame.index, 0);
  EXPECT_TRUE(source.Stop().ok());  // would wait an hour without the interrupt
  ASSERT_TRUE(source.Next(&frame, &end).ok());
  EXPECT_TRUE(end);
}

}  // namespace
}  // namespace mocap
