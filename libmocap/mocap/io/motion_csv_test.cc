#include "mocap/io/motion_csv.h"

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

JointTrack MakeTrack(int frames) {
  JointTrack track;
  track.joint_names = EvaluationJointNames();
  for (int f = 0; f < frames; ++f) {
    std::vector<Eigen::Vector3d> positions;
    for (size_t j = 0; j < track.joint_names.size(); ++j) {
      positions.push_back(Eigen::Vector3d(0.1 * j, 1.0 + f / 3.0, -0.7 * f + 1e-9 * j));
    }
    track.AddFrame(2 * f + 5, (2 * f + 5) / 30.0, positions);
  }
  return track;
}

std::string ReadError(const std::string& text) {
  const std::string dir = testing::MakeTempDir("motion_csv");
  const std::string path = JoinPath(dir, "joints.csv");
  CHECK(WriteFileAtomically(path, text).ok());
  JointTrack track;
  const Status status = ReadJointsCsv(path, &track);
  if (status.ok()) return "ok";
  // Strip the temporary folder so the expectations read well.
  return status.message().substr(dir.size() + 1);
}

TEST(MotionCsv, EvaluationJointsAreTheFifteenOfTheDesign) {
  ASSERT_EQ(EvaluationJointNames().size(), 15u);
  EXPECT_EQ(EvaluationJointIndex("head"), 0);
  EXPECT_EQ(EvaluationJointIndex("right_ankle"), 14);
  EXPECT_EQ(EvaluationJointIndex("left_hand"), -1);
}

TEST(MotionCsv, JointsRoundTripIsExact) {
  const std::string dir = testing::MakeTempDir("motion_csv");
  const JointTrack track = MakeTrack(4);
  ASSERT_TRUE(WriteJointsCsv(JoinPath(dir, "joints.csv"), track).ok());
  JointTrack back;
  ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "joints.csv"), &back).ok());
  EXPECT_EQ(back.joint_names, track.joint_names);
  EXPECT_EQ(back.frames, track.frames);
  EXPECT_EQ(back.times, track.times);
  ASSERT_EQ(back.positions.size(), track.positions.size());
  for (size_t f = 0; f < track.positions.size(); ++f)
    for (size_t j = 0; j < 15; ++j) EXPECT_EQ(back.positions[f][j], track.positions[f][j]);
  EXPECT_EQ(back.FindFrame(7), 1);
  EXPECT_EQ(back.FindFrame(6), -1);
}

// The appended file reads back after every frame, and matches WriteJointsCsv's byte for byte.
TEST(MotionCsv, AppendedJointsAreReadableAsTheyGoAndMatchTheWrittenFile) {
  const std::string dir = testing::MakeTempDir("motion_csv");
  const JointTrack track = MakeTrack(3);
  JointsCsvAppender appender;
  ASSERT_TRUE(appender.Open(JoinPath(dir, "running.csv"), track.joint_names).ok());
  for (int f = 0; f < track.num_frames(); ++f) {
    ASSERT_TRUE(appender.Append(track.frames[f], track.times[f], track.positions[f]).ok());
    JointTrack so_far;
    ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "running.csv"), &so_far).ok());
    EXPECT_EQ(so_far.num_frames(), f + 1);
  }
  appender.Close();
  ASSERT_TRUE(WriteJointsCsv(JoinPath(dir, "written.csv"), track).ok());
  std::string running, written;
  ASSERT_TRUE(ReadFile(JoinPath(dir, "running.csv"), &running).ok());
  ASSERT_TRUE(ReadFile(JoinPath(dir, "written.csv"), &written).ok());
  EXPECT_EQ(running, written);
  EXPECT_FALSE(appender.Open(JoinPath(JoinPath(dir, "no_folder"), "x.csv"), {}).ok());
}

TEST(MotionCsv, JointsInAnyOrderWithinAFrameAreMatchedByName) {
  const std::string text =
      "frame,time,joint,x,y,z\n"
      "0,0,neck,1,2,3\n0,0,head,4,5,6\n"
      "1,0.5,head,7,8,9\n1,0.5,neck,10,11,12\n";
  const std::string dir = testing::MakeTempDir("motion_csv");
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "j.csv"), text).ok());
  JointTrack track;
  ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "j.csv"), &track).ok());
  EXPECT_EQ(track.joint_names, (std::vector<std::string>{"neck", "head"}));
  EXPECT_EQ(track.positions[1][0], Eigen::Vector3d(10, 11, 12));
  EXPECT_EQ(track.positions[1][1], Eigen::Vector3d(7, 8, 9));
}

TEST(MotionCsv, MalformedJointsAreErrorsNamingFileAndLine) {
  const std::string header = "frame,time,joint,x,y,z\n";
  EXPECT_EQ(ReadError(header + "0,0,head,1,2,3\n0,0,nose,1,2,3\n"),
            "joints.csv:3: column 'joint': unknown joint 'nose'");
  EXPECT_EQ(ReadError(header + "0,0,head,1,nan,3\n"),
            "joints.csv:2: column 'y': not a number 'nan'");
  EXPECT_EQ(ReadError(header + "0,0,head,1,2\n"), "joints.csv:2: expected 6 fields, found 5");
  EXPECT_EQ(ReadError(header + "0,0,head,1,2,3\n0,0,head,1,2,3\n"),
            "joints.csv:3: joint 'head' twice in frame 0");
  EXPECT_EQ(ReadError(header + "0,0,head,1,2,3\n0,0,neck,1,2,3\n1,1,head,1,2,3\n2,2,head,1,2,3\n"
                               "2,2,neck,1,2,3\n"),
            "joints.csv:4: frame 1 has no row for joint 'neck'");
  EXPECT_EQ(ReadError(header + "3,0,head,1,2,3\n1,0,head,1,2,3\n"),
            "joints.csv:3: frame 1 after frame 3 (frames must increase and a frame's rows must be "
            "together)");
  EXPECT_EQ(ReadError(header + "0,0,head,1,2,3\n1,1,neck,1,2,3\n"),
            "joints.csv:3: joint 'neck' is not in the first frame");
  EXPECT_EQ(ReadError("frame,time,joint,x,y\n"),
            "joints.csv: missing column 'z' (the header is 'frame,time,joint,x,y')");
  EXPECT_EQ(ReadError(header), "ok");  // no frames is a valid (empty) track
  JointTrack track;
  EXPECT_EQ(ReadJointsCsv("/nonexistent/joints.csv", &track).message(),
            "/nonexistent/joints.csv: no such file");
}

TEST(MotionCsv, ConfidenceColumnIsOptionalAndRoundTrips) {
  // Files without the column (older trackers) read with an empty confidence.
  const std::string dir = testing::MakeTempDir("motion_csv");
  JointTrack track = MakeTrack(3);
  ASSERT_TRUE(WriteJointsCsv(JoinPath(dir, "plain.csv"), track).ok());
  JointTrack back;
  ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "plain.csv"), &back).ok());
  EXPECT_TRUE(back.confidence.empty());

  track.confidence.assign(3, std::vector<double>(15, 0.25));
  track.confidence[2][14] = 1.0 / 3.0;
  ASSERT_TRUE(WriteJointsCsv(JoinPath(dir, "c.csv"), track).ok());
  std::string text;
  ASSERT_TRUE(ReadFile(JoinPath(dir, "c.csv"), &text).ok());
  EXPECT_EQ(text.substr(0, text.find('\n')), "frame,time,joint,x,y,z,confidence");
  ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "c.csv"), &back).ok());
  ASSERT_EQ(back.confidence.size(), 3u);
  EXPECT_EQ(back.confidence[0][0], 0.25);
  EXPECT_EQ(back.confidence[2][14], 1.0 / 3.0);

  // Rows of a frame in another order keep each joint's own confidence.
  EXPECT_EQ(ReadError("frame,time,joint,x,y,z,confidence\n0,0,head,1,2,3,1.5\n"),
            "joints.csv:2: column 'confidence': must be in [0, 1]");
  const std::string reordered =
      "frame,time,joint,x,y,z,confidence\n0,0,neck,1,2,3,0.5\n0,0,head,4,5,6,0.9\n"
      "1,1,head,1,2,3,0.1\n1,1,neck,1,2,3,0.2\n";
  ASSERT_TRUE(WriteFileAtomically(JoinPath(dir, "r.csv"), reordered).ok());
  ASSERT_TRUE(ReadJointsCsv(JoinPath(dir, "r.csv"), &back).ok());
  EXPECT_EQ(back.confidence[1], (std::vector<double>{0.2, 0.1}));  // neck, head
  track.confidence[1][3] = -0.1;
  EXPECT_FALSE(WriteJointsCsv(JoinPath(dir, "bad.csv"), track).ok());
}

TEST(MotionCsv, WritingRejectsNonFiniteAndUnknownJoints) {
  const std::string dir = testing::MakeTempDir("motion_csv");
  JointTrack track = MakeTrack(2);
  track.positions[1][3].y() = std::nan("");
  EXPECT_NE(WriteJointsCsv(JoinPath(dir, "j.csv"), track).message().find("not finite"),
            std::string::npos);
  track = MakeTrack(1);
  track.joint_names[0] = "nose";
  EXPECT_FALSE(WriteJointsCsv(JoinPath(dir, "j.csv"), track).ok());
}

TEST(MotionCsv, PosesRoundTripAndErrors) {
  const std::string dir = testing::MakeTempDir("motion_csv");
  PoseTrack track;
  track.column_names = {"root_tx", "root_ty", "left_knee_flexion"};
  for (int f = 0; f < 3; ++f) {
    track.AddFrame(f, f / 30.0, Eigen::Vector3d(0.1 * f, -1.0 / 7.0, 1e-17 * f));
  }
  const std::string path = JoinPath(dir, "poses.csv");
  ASSERT_TRUE(WritePosesCsv(path, track).ok());
  PoseTrack back;
  ASSERT_TRUE(ReadPosesCsv(path, &back).ok());
  EXPECT_EQ(back.column_names, track.column_names);
  EXPECT_EQ(back.frames, track.frames);
  EXPECT_EQ(back.times, track.times);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(back.values[f], track.values[f]);

  const auto error = [&](const std::string& text) {
    CHECK(WriteFileAtomically(path, text).ok());
    const Status status = ReadPosesCsv(path, &back);
    return status.ok() ? std::string("ok") : status.message().substr(dir.size() + 1);
  };
  EXPECT_EQ(error("time,frame,a\n"), "poses.csv: the header must start with frame,time");
  EXPECT_EQ(error("frame,time,a\n0,0,inf\n"), "poses.csv:2: column 'a': not a number 'inf'");
  EXPECT_EQ(error("frame,time,a\n1,0,1\n1,0,1\n"),
            "poses.csv:3: frame 1 after frame 1 (frames must increase)");
  EXPECT_EQ(error("frame,time,a,a\n"), "poses.csv:1: duplicate column 'a' in the header");

  track.column_names[1] = "root_tx";
  EXPECT_FALSE(WritePosesCsv(path, track).ok());
}

}  // namespace
}  // namespace mocap
