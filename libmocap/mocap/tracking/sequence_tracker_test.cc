#include "mocap/tracking/sequence_tracker.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/energy/testing/energy_test_scene.h"
#include "mocap/sensor/live_source.h"

namespace mocap {
namespace {

// Frames held in memory: the body rendered (noise-free) at a pose per frame in every camera of
// the rig; camera `dark_camera` delivers no image in frame `dark_frame`, and in the frames listed
// in `absent` every camera sees an empty room (depth 0 everywhere).
class RenderedFrameSource : public FrameSource {
 public:
  RenderedFrameSource(const BodyModel& body, const std::vector<Camera>& cameras,
                      const std::vector<BodyPose>& poses, int dark_frame, int dark_camera,
                      const std::vector<int>& absent = {})
      : dark_frame_(dark_frame), dark_camera_(dark_camera) {
    for (const Camera& camera : cameras) {
      RigCamera rig_camera;
      rig_camera.camera = camera;
      rig_camera.color = camera.intrinsics;
      rig_.cameras.push_back(rig_camera);
    }
    auto renderer = energy_test::MakeBodyRenderer(body);
    PosedSkeleton posed;
    Eigen::Matrix3Xd vertices;
    for (const BodyPose& pose : poses) {
      posed.Compute(body.skeleton, pose);
      SkinVertices(body, posed, &vertices);
      renderer->UpdateVertices(0, vertices);
      renderer->Commit();
      std::vector<DepthImage> depths;
      for (const Camera& camera : cameras) {
        RenderMaps maps;
        renderer->Render(camera, RenderOptions(), &maps);
        depths.push_back(maps.depth_mm);
      }
      frames_.push_back(std::move(depths));
    }
    for (int frame : absent) {
      for (DepthImage& depth : frames_[frame]) depth = DepthImage(depth.width(), depth.height(), 0);
    }
  }

  Status Next(MultiFrame* frame, bool* end) override {
    *end = next_ >= frames_.size();
    if (*end) return Status::Ok();
    const int index = static_cast<int>(next_);
    frame->index = index;
    frame->timestamp_us = static_cast<int64_t>(index) * 33333;
    frame->cameras.resize(rig_.cameras.size());
    for (size_t c = 0; c < rig_.cameras.size(); ++c) {
      CameraFrame& camera = frame->cameras[c];
      camera.present = !(index == dark_frame_ && static_cast<int>(c) == dark_camera_);
      camera.depth = frames_[next_][c];
      camera.timestamp_us = frame->timestamp_us;
      camera.source_index = index;
    }
    ++next_;
    return Status::Ok();
  }
  const CameraRig& rig() const override { return rig_; }
  int num_frames() const override { return static_cast<int>(frames_.size()); }

 private:
  CameraRig rig_;
  std::vector<std::vector<DepthImage>> frames_;
  size_t next_ = 0;
  int dark_frame_, dark_camera_;
};

std::vector<Eigen::Vector3d> Sites(const BodyModel& body, const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  std::vector<Eigen::Vector3d> sites;
  for (const std::string& name : EvaluationJointNames()) {
    sites.push_back(posed.SitePosition(body.skeleton.sites()[body.skeleton.SiteIndex(name)]));
  }
  return sites;
}

// Mean distance (metres) of the tracked joints of a frame from the sites of the true pose.
double MeanJointError(const BodyModel& body, const BodyPose& truth,
                      const std::vector<Eigen::Vector3d>& joints) {
  const std::vector<Eigen::Vector3d> sites = Sites(body, truth);
  double error = 0.0;
  for (size_t j = 0; j < sites.size(); ++j) error += (joints[j] - sites[j]).norm() / sites.size();
  return error;
}

// A slow arm wave and knee bend from the rest pose.
std::vector<BodyPose> Poses(const Skeleton& skeleton, int frames) {
  std::vector<BodyPose> poses;
  for (int i = 0; i < frames; ++i) {
    BodyPose pose = skeleton.RestPose();
    pose[skeleton.DofIndex("left_shoulder_abduction")] += 0.04 * i;
    pose[skeleton.DofIndex("right_elbow_flexion")] += 0.05 * i;
    pose[skeleton.DofIndex("left_knee_flexion")] += 0.03 * i;
    pose[0] += 0.005 * i;  // the root drifts sideways
    skeleton.ClampToLimits(&pose);
    poses.push_back(pose);
  }
  return poses;
}

// The driver tracks every frame from a given start, skips the frame in which a camera has no
// image (with the reason in the summary), reports each frame to the callback in order, and fills
// the joints, poses, motion and summary.
TEST(TrackSequenceTest, TracksEveryFrameAndSkipsOneWithoutAnImage) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const int num_frames = 8, dark_frame = 4;
  const std::vector<BodyPose> truth = Poses(body.skeleton, num_frames);
  RenderedFrameSource source(body, cameras, truth, dark_frame, /*dark_camera=*/1);

  SequenceTrackerOptions options;
  options.init = InitMode::kPose;
  options.initial_pose = body.skeleton.RestPose();  // not the truth: frame 0 is the rest pose
  options.learn_backgrounds = false;                // nothing to learn from in memory
  std::vector<int> reported;
  int tracked_reports = 0;
  auto callback = [&](const SequenceFrameReport& report) {
    reported.push_back(report.frame->index);
    EXPECT_EQ(report.frames_done, static_cast<int>(reported.size()));
    EXPECT_EQ(report.frames_total, num_frames);
    if (report.result != nullptr) {
      ++tracked_reports;
    } else {
      EXPECT_FALSE(report.skip_reason.empty());
    }
    return Status::Ok();
  };
  SequenceTrackingResult result;
  const Status status = TrackSequence(&source, body, options, callback, &result);
  ASSERT_TRUE(status.ok()) << status.message();

  ASSERT_EQ(reported.size(), static_cast<size_t>(num_frames));
  for (int i = 0; i < num_frames; ++i) EXPECT_EQ(reported[i], i);
  EXPECT_EQ(tracked_reports, num_frames - 1);
  ASSERT_EQ(result.joints.frames.size(), static_cast<size_t>(num_frames - 1));
  EXPECT_EQ(result.poses.frames.size(), result.joints.frames.size());
  ASSERT_EQ(result.summary.skipped_frames.size(), 1u);
  EXPECT_EQ(result.summary.skipped_frames[0].frame, dark_frame);
  ASSERT_TRUE(result.summary.frames.has_value());
  EXPECT_EQ(*result.summary.frames, num_frames - 1);
  ASSERT_EQ(result.joints.confidence.size(), result.joints.frames.size());
  for (size_t k = 0; k < result.joints.frames.size(); ++k) {
    const int frame = result.joints.frames[k];
    ASSERT_EQ(result.joints.confidence[k].size(), EvaluationJointNames().size());
    for (double confidence : result.joints.confidence[k]) {
      EXPECT_GE(confidence, 0.0);
      EXPECT_LE(confidence, 1.0);
    }
    EXPECT_NE(frame, dark_frame);
    EXPECT_NEAR(result.joints.times[k], frame / 30.0, 1e-4);
    EXPECT_LT(MeanJointError(body, truth[frame], result.joints.positions[k]), 0.015)
        << "frame " << frame;
  }
}

// Nobody in view is an answer: the frames of an empty room are skipped with the reason, no
// joints are reported for them, and tracking goes on when the person is back.
TEST(TrackSequenceTest, FramesWithNobodyInViewAreSkippedWithoutJoints) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const int num_frames = 9;
  const std::vector<int> absent = {3, 4, 5};
  const std::vector<BodyPose> truth = Poses(body.skeleton, num_frames);
  RenderedFrameSource source(body, cameras, truth, /*dark_frame=*/-1, /*dark_camera=*/0, absent);
  SequenceTrackerOptions options;
  options.init = InitMode::kPose;
  options.initial_pose = body.skeleton.RestPose();
  options.learn_backgrounds = false;
  SequenceTrackingResult result;
  const Status status = TrackSequence(&source, body, options, nullptr, &result);
  ASSERT_TRUE(status.ok()) << status.message();
  ASSERT_EQ(result.summary.skipped_frames.size(), absent.size());
  for (size_t k = 0; k < absent.size(); ++k) {
    EXPECT_EQ(result.summary.skipped_frames[k].frame, absent[k]);
    EXPECT_NE(result.summary.skipped_frames[k].reason.find("nobody in view"), std::string::npos)
        << result.summary.skipped_frames[k].reason;
  }
  ASSERT_EQ(result.joints.frames.size(), static_cast<size_t>(num_frames) - absent.size());
  EXPECT_TRUE(result.summary.failed_frames.empty());
  for (size_t k = 0; k < result.joints.frames.size(); ++k) {
    const int frame = result.joints.frames[k];
    EXPECT_EQ(std::count(absent.begin(), absent.end(), frame), 0) << "frame " << frame;
    EXPECT_LT(MeanJointError(body, truth[frame], result.joints.positions[k]), 0.02)
        << "frame " << frame;
  }
}

// Issue 18: the results do not depend on --threads, bit for bit (the cameras are preprocessed at
// once and the normal equations summed in chunks that do not depend on the thread count).
TEST(TrackSequenceTest, ResultsDoNotDependOnTheThreadCount) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const std::vector<BodyPose> truth = Poses(body.skeleton, 6);
  std::vector<PoseTrack> poses;
  for (int threads : {1, 2, 3}) {
    RenderedFrameSource source(body, cameras, truth, /*dark_frame=*/-1, /*dark_camera=*/0);
    SequenceTrackerOptions options;
    options.init = InitMode::kPose;
    options.initial_pose = body.skeleton.RestPose();
    options.learn_backgrounds = false;
    options.tracker.threads = threads;
    SequenceTrackingResult result;
    const Status status = TrackSequence(&source, body, options, nullptr, &result);
    ASSERT_TRUE(status.ok()) << status.message();
    poses.push_back(result.poses);
  }
  for (size_t k = 1; k < poses.size(); ++k) {
    ASSERT_EQ(poses[k].num_frames(), poses[0].num_frames());
    for (int i = 0; i < poses[0].num_frames(); ++i) {
      EXPECT_EQ(poses[k].values[i], poses[0].values[i]) << "frame " << i << ", run " << k;
    }
  }
}

// A live source through the driver: every frame is tracked or listed as dropped, the summary has
// the live figures, and each tracked frame's latency was reported to the callback.
TEST(TrackSequenceTest, LiveSourceFramesAreTrackedOrListedAsDropped) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const int num_frames = 8;
  const std::vector<BodyPose> truth = Poses(body.skeleton, num_frames);
  LiveFrameSourceOptions live;
  live.replay_speed = 4.0;  // 120 fps: faster than the tracker, so some frames are dropped
  std::unique_ptr<FrameSource> capture = std::make_unique<RenderedFrameSource>(
      body, cameras, truth, /*dark_frame=*/-1, /*dark_camera=*/0);
  ASSERT_TRUE(StartLiveCapture(/*paced=*/true, live, &capture).ok());
  SequenceTrackerOptions options;
  options.init = InitMode::kPose;
  options.initial_pose = body.skeleton.RestPose();
  int with_latency = 0;
  auto callback = [&](const SequenceFrameReport& report) {
    if (report.result != nullptr && report.latency_ms >= 0.0) ++with_latency;
    return Status::Ok();
  };
  SequenceTrackingResult result;
  const Status status = TrackSequence(capture.get(), body, options, callback, &result);
  ASSERT_TRUE(status.ok()) << status.message();
  const TrackingSummary& summary = result.summary;
  ASSERT_TRUE(summary.live.has_value());
  EXPECT_EQ(summary.live->frames_captured, num_frames);
  EXPECT_EQ(*summary.frames + static_cast<int>(summary.skipped_frames.size()), num_frames);
  int dropped = 0;
  for (const SkippedFrame& skipped : summary.skipped_frames) {
    dropped += skipped.reason == kDroppedFrameReason ? 1 : 0;
  }
  EXPECT_EQ(dropped, summary.live->frames_dropped);
  EXPECT_EQ(with_latency, *summary.frames);
  EXPECT_GT(summary.live->latency_ms.median, 0.0);
}

// Live frames whose deadline (SequenceTrackerOptions::live_deadline_intervals after their
// capture) has passed by the time they are tracked: each solve stops after its first system.
// Without a deadline the same frames take more. The frames claim a capture a second ago.
TEST(TrackSequenceTest, LiveFramesPastTheirDeadlineSolveOneSystem) {
  class StaleCaptures : public FrameSource {
   public:
    explicit StaleCaptures(std::unique_ptr<FrameSource> frames) : frames_(std::move(frames)) {}
    Status Next(MultiFrame* frame, bool* end) override {
      MOCAP_RETURN_IF_ERROR(frames_->Next(frame, end));
      frame->capture_time_us = SteadyMicroseconds() - 1000000;
      return Status::Ok();
    }
    const CameraRig& rig() const override { return frames_->rig(); }
    int num_frames() const override { return frames_->num_frames(); }

   private:
    std::unique_ptr<FrameSource> frames_;
  };
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  const std::vector<BodyPose> truth = Poses(body.skeleton, 5);
  std::vector<double> iterations;
  for (double intervals : {1.8, 0.0}) {
    StaleCaptures source(
        std::make_unique<RenderedFrameSource>(body, cameras, truth, /*dark_frame=*/-1, -1));
    SequenceTrackerOptions options;
    options.init = InitMode::kPose;
    options.initial_pose = body.skeleton.RestPose();
    options.learn_backgrounds = false;
    options.live_deadline_intervals = intervals;
    SequenceTrackingResult result;
    const Status status = TrackSequence(&source, body, options, nullptr, &result);
    ASSERT_TRUE(status.ok()) << status.message();
    ASSERT_EQ(*result.summary.frames, 5);
    iterations.push_back(result.summary.solver_iterations);
    // The frames whose solve the deadline stopped (one that converges in its first system is
    // not among them).
    ASSERT_TRUE(result.summary.live.has_value());
    if (intervals > 0.0) {
      EXPECT_GE(result.summary.live->frames_cut, 3);
    } else {
      EXPECT_EQ(result.summary.live->frames_cut, 0);
    }
  }
  EXPECT_EQ(iterations[0], 1.0);
  EXPECT_GT(iterations[1], 1.5);
}

// A callback's error stops the run with that error after the frame it saw.
TEST(TrackSequenceTest, ACallbackErrorStopsTheRun) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  RenderedFrameSource source(body, cameras, Poses(body.skeleton, 5), -1, -1);
  SequenceTrackerOptions options;
  options.init = InitMode::kPose;
  options.initial_pose = body.skeleton.RestPose();
  options.learn_backgrounds = false;
  int calls = 0;
  auto callback = [&](const SequenceFrameReport&) {
    return ++calls == 2 ? Status::Cancelled("stopped by the user") : Status::Ok();
  };
  SequenceTrackingResult result;
  const Status status = TrackSequence(&source, body, options, callback, &result);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("stopped by the user"), std::string::npos) << status.message();
  EXPECT_EQ(calls, 2);
}

// Bad options are found before any frame is read.
TEST(TrackSequenceTest, RejectsBadOptions) {
  const BodyModel& body = energy_test::SharedTestBody();
  const std::vector<Camera> cameras = energy_test::TwoCameras(0.5);
  RenderedFrameSource source(body, cameras, Poses(body.skeleton, 2), -1, -1);
  SequenceTrackerOptions options;
  options.init = InitMode::kPose;
  options.learn_backgrounds = false;
  options.cameras = {0, 5};  // the rig has two
  SequenceTrackingResult result;
  EXPECT_FALSE(TrackSequence(&source, body, options, nullptr, &result).ok());
  options.cameras = {};
  options.init = InitMode::kTruth;  // without a poses file
  EXPECT_FALSE(TrackSequence(&source, body, options, nullptr, &result).ok());
  options.init = InitMode::kPose;
  for (double intervals : {-1.0, std::nan("")}) {
    options.live_deadline_intervals = intervals;
    const Status status = TrackSequence(&source, body, options, nullptr, &result);
    EXPECT_NE(status.message().find("live deadline"), std::string::npos) << status.message();
  }
}

}  // namespace
}  // namespace mocap
