// The result folder (result_io.h): a round trip of every file, summaries of older writers, and
// the marker that decides what may be replaced.
#include "mocap/io/result_io.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

ResultFolder SmallResult() {
  ResultFolder result;
  result.joints.joint_names = EvaluationJointNames();
  result.poses.column_names = {"root_tx", "left_knee_flexion"};
  for (int frame = 3; frame < 6; ++frame) {
    std::vector<Eigen::Vector3d> joints;
    for (size_t j = 0; j < result.joints.joint_names.size(); ++j) {
      joints.emplace_back(0.1 * j, 1.0 + 0.01 * frame, -0.2);
    }
    result.joints.AddFrame(frame, frame / 30.0, joints);
    result.poses.AddFrame(frame, frame / 30.0, Eigen::Vector2d(0.5, 0.1 * frame));
  }
  TrackingSummary& summary = result.summary;
  summary.writer = "test";
  summary.frames = 3;
  summary.reinit_frames = std::vector<int>{4};
  summary.skipped_frames = {{2, "nobody found: too few labelled points"}};
  summary.failed_frames = {4};
  summary.kept_track_frames = {1, 2};
  summary.cameras = {"cam0", "cam1"};
  summary.effective_ratio = std::vector<double>{0.91, 0.875};
  summary.temporal = "quadratic";
  summary.init = "auto";
  summary.body = "builtin:default";
  summary.ms_per_frame = TrackingSummary::Timing{40.5, 39.0, 55.25};
  summary.stage_ms = {{"preprocess", 10.0}, {"render", 15.5}};
  summary.term_ms = {{"depth", 8.0}};
  summary.solver_iterations = 4.5;
  summary.threads = 2;
  summary.peak_memory_mb = 150.0;
  summary.sequence = {"/data/seq", "0123456789abcdef", "fedcba9876543210"};
  summary.live = TrackingSummary::Live{6, 2, TrackingSummary::Timing{48.0, 45.5, 70.25}, 1};
  result.motion_bvh = "HIERARCHY\n";
  return result;
}

TEST(ResultIoTest, RoundTrip) {
  const std::string dir = JoinPath(testing::MakeTempDir("result_io"), "r");
  const ResultFolder written = SmallResult();
  ASSERT_TRUE(WriteResultFolder(dir, written).ok());
  EXPECT_TRUE(fs::exists(JoinPath(dir, "motion.bvh")));
  ResultFolder read;
  const Status status = ReadResultFolder(dir, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(read.joints.frames, written.joints.frames);
  EXPECT_EQ(read.poses.column_names, written.poses.column_names);
  ASSERT_EQ(read.poses.num_frames(), 3);
  EXPECT_DOUBLE_EQ(read.poses.values[2][1], 0.5);
  const TrackingSummary& s = read.summary;
  EXPECT_EQ(s.format, kResultFormat);
  EXPECT_EQ(s.format_version, kResultFormatVersion);
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(*s.reinit_frames, std::vector<int>{4});
  ASSERT_EQ(s.skipped_frames.size(), 1u);
  EXPECT_EQ(s.skipped_frames[0].frame, 2);
  EXPECT_EQ(s.skipped_frames[0].reason, "nobody found: too few labelled points");
  EXPECT_EQ(s.failed_frames, std::vector<int>{4});
  EXPECT_EQ(s.kept_track_frames, (std::vector<int>{1, 2}));
  EXPECT_NE(s.BriefReport().find("2 detections the track beat"), std::string::npos)
      << s.BriefReport();
  EXPECT_EQ(s.cameras, written.summary.cameras);
  EXPECT_EQ(*s.effective_ratio, *written.summary.effective_ratio);
  EXPECT_DOUBLE_EQ(s.ms_per_frame->p95, 55.25);
  EXPECT_EQ(s.stage_ms, written.summary.stage_ms);
  EXPECT_EQ(s.term_ms, written.summary.term_ms);
  EXPECT_DOUBLE_EQ(s.solver_iterations, 4.5);
  EXPECT_EQ(s.threads, 2);
  EXPECT_EQ(s.sequence.frames_hash, "0123456789abcdef");
  EXPECT_EQ(s.sequence.rig_hash, "fedcba9876543210");
  ASSERT_TRUE(s.live.has_value());
  EXPECT_EQ(s.live->frames_captured, 6);
  EXPECT_EQ(s.live->frames_dropped, 2);
  EXPECT_DOUBLE_EQ(s.live->latency_ms.median, 45.5);
  EXPECT_DOUBLE_EQ(s.live->latency_ms.p95, 70.25);
  EXPECT_EQ(s.live->frames_cut, 1);
  EXPECT_NE(s.BriefReport().find("live: 2 of 6 captured frames dropped, latency 45.5 ms"),
            std::string::npos)
      << s.BriefReport();
  EXPECT_NE(s.BriefReport().find("1 solves cut at their deadline"), std::string::npos)
      << s.BriefReport();
  EXPECT_NE(
      s.BriefReport().find("3 frames tracked, 1 re-initialised, 1 skipped, 1 flagged as failed"),
      std::string::npos)
      << s.BriefReport();
  // Our own result is replaced.
  ResultFolder second = SmallResult();
  second.summary.writer = "second";
  ASSERT_TRUE(WriteResultFolder(dir, second).ok());
  ASSERT_TRUE(ReadResultFolder(dir, &read).ok());
  EXPECT_EQ(read.summary.writer, "second");
}

TEST(ResultIoTest, ReadsSummariesOfOlderWriters) {
  TrackingSummary summary;
  const Status status = ParseTrackingSummary(
      R"({"frames": 20, "reinit_frames": [], "skipped_frames": [0, 1], "effective_ratio": [0.9],
          "ms_per_frame": {"mean": 1, "median": 2, "p95": 3}})",
      "old.json", &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_TRUE(summary.format.empty());
  ASSERT_EQ(summary.skipped_frames.size(), 2u);
  EXPECT_EQ(summary.skipped_frames[1].frame, 1);
  EXPECT_TRUE(summary.sequence.empty());
  EXPECT_FALSE(summary.live.has_value());
  // A live summary from before frames_cut.
  ASSERT_TRUE(ParseTrackingSummary(R"({"live": {"frames_captured": 3, "frames_dropped": 1,
                                   "latency_ms": {"mean": 1, "median": 1, "p95": 1}}})",
                                   "old.json", &summary)
                  .ok());
  ASSERT_TRUE(summary.live.has_value());
  EXPECT_EQ(summary.live->frames_cut, 0);
  for (const char* bad :
       {"[1, 2]", "not json", R"({"frames": -1})", R"({"frames": 1.5})",
        R"({"skipped_frames": [{"frame": 1}]})", R"({"ms_per_frame": {"mean": 1}})",
        R"({"effective_ratio": ["a"]})", R"({"frames": 99999999999999})",
        R"({"live": {"frames_captured": 3, "frames_dropped": 1}})",
        R"({"live": {"frames_dropped": -1, "latency_ms": {"mean": 1, "median": 1, "p95": 1}}})",
        R"({"live": {"frames_captured": 3, "frames_dropped": 1, "frames_cut": -2,
                     "latency_ms": {"mean": 1, "median": 1, "p95": 1}}})"}) {
    const Status error = ParseTrackingSummary(bad, "bad.json", &summary);
    EXPECT_FALSE(error.ok()) << bad;
    EXPECT_EQ(error.message().rfind("bad.json: ", 0), 0u) << error.message();
  }
}

TEST(ResultIoTest, ReplacesOnlyResultFoldersOfOurs) {
  const std::string top = testing::MakeTempDir("result_io_refuse");
  // A user's folder that happens to hold a summary.json (issue 15, item 1).
  const std::string user = JoinPath(top, "p");
  fs::create_directory(user);
  ASSERT_TRUE(WriteFileAtomically(JoinPath(user, "summary.json"), "{}").ok());
  ASSERT_TRUE(WriteFileAtomically(JoinPath(user, "thesis.tex"), "x").ok());
  EXPECT_FALSE(WriteResultFolder(user, SmallResult()).ok());
  EXPECT_TRUE(fs::exists(JoinPath(user, "thesis.tex")));
  // Our file names only, but written by nobody we know (no marker).
  const std::string unmarked = JoinPath(top, "q");
  fs::create_directory(unmarked);
  ASSERT_TRUE(WriteFileAtomically(JoinPath(unmarked, "summary.json"), "{\"frames\": 1}").ok());
  const Status status = WriteResultFolder(unmarked, SmallResult());
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("marker"), std::string::npos) << status.message();
  // A file a user added to a real result.
  const std::string ours = JoinPath(top, "r");
  ASSERT_TRUE(WriteResultFolder(ours, SmallResult()).ok());
  ASSERT_TRUE(WriteFileAtomically(JoinPath(ours, "notes.txt"), "keep").ok());
  EXPECT_FALSE(WriteResultFolder(ours, SmallResult()).ok());
  EXPECT_TRUE(fs::exists(JoinPath(ours, "notes.txt")));
}

}  // namespace
}  // namespace mocap
