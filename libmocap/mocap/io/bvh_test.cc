#include "mocap/io/bvh.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "mocap/testing/testing.h"

namespace mocap {
namespace {

constexpr double kDegree = M_PI / 180.0;

// Two roots are unusual but legal; channel orders and counts vary per joint.
const char* kSample = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    JOINT Head
    {
      OFFSET 0 5 1
      CHANNELS 6 Xrotation Yrotation Zrotation Xposition Yposition Zposition
      End Site
      {
        OFFSET 0 3 0
      }
    }
  }
  JOINT LeftLeg
  {
    OFFSET 2 -1 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -9 0
    }
  }
}
ROOT Prop
{
  OFFSET 1 2 3
  CHANNELS 3 Xposition Yposition Zposition
}
MOTION
Frames: 2
Frame Time: 0.0083333
1 2 3 10 20 30 40 50 60 5 6 7 0.1 0.2 0.3 1 2 3 4 5 6
-1 -2 -3 -10 -20 -30 -40 -50 -60 -5 -6 -7 -0.1 -0.2 -0.3 -1 -2 -3 -4 -5 -6
)";

Eigen::Matrix3d Rot(int axis, double degrees) {
  return Eigen::AngleAxisd(degrees * kDegree, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

TEST(BvhTest, ParsesHierarchyAndMotion) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  ASSERT_TRUE(ParseBvh(kSample, "sample.bvh", &skeleton, &motion).ok());
  ASSERT_EQ(skeleton.num_joints(), 7);
  EXPECT_EQ(skeleton.joints[0].name, "Hips");
  EXPECT_EQ(skeleton.joints[3].name, "Head_end");
  EXPECT_TRUE(skeleton.joints[3].end_site);
  EXPECT_EQ(skeleton.joints[3].parent, 2);
  EXPECT_EQ(skeleton.joints[4].name, "LeftLeg");
  EXPECT_EQ(skeleton.joints[4].parent, 0);
  EXPECT_EQ(skeleton.joints[6].name, "Prop");
  EXPECT_EQ(skeleton.joints[6].parent, -1);
  EXPECT_EQ(skeleton.num_channels(), 21);
  EXPECT_EQ(skeleton.joints[1].channels[0], BvhChannel::kYrotation);
  EXPECT_EQ(skeleton.FindJoint("LeftLeg_end"), 5);
  EXPECT_EQ(skeleton.FindJoint("Nope"), -1);
  EXPECT_TRUE((skeleton.joints[2].offset - Eigen::Vector3d(0, 5, 1)).norm() == 0);
  EXPECT_EQ(motion.num_frames(), 2);
  EXPECT_NEAR(motion.frame_time, 0.0083333, 1e-12);
  EXPECT_DOUBLE_EQ(motion.frames(1, 20), -6);
  EXPECT_TRUE(skeleton.Validate().ok()) << skeleton.Validate().message();
  const std::vector<int> offsets = skeleton.ChannelOffsets();
  EXPECT_EQ(offsets, (std::vector<int>{0, 6, 9, 15, 15, 18, 18}));
}

// Channels compose in the listed order as intrinsic rotations: R = R_c1 R_c2 R_c3.
TEST(BvhTest, ForwardKinematicsKnownAnswer) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  ASSERT_TRUE(ParseBvh(kSample, "sample.bvh", &skeleton, &motion).ok());
  std::vector<Eigen::Isometry3d> world;
  BvhForwardKinematics(skeleton, motion.frames.row(0).transpose(), &world);
  const Eigen::Matrix3d hips = Rot(2, 10) * Rot(0, 20) * Rot(1, 30);
  const Eigen::Vector3d hips_position(1, 2, 3);
  EXPECT_LT((world[0].linear() - hips).norm(), 1e-12);
  EXPECT_LT((world[0].translation() - hips_position).norm(), 1e-12);
  const Eigen::Matrix3d chest = hips * Rot(1, 40) * Rot(0, 50) * Rot(2, 60);
  const Eigen::Vector3d chest_position = hips_position + hips * Eigen::Vector3d(0, 10, 0);
  EXPECT_LT((world[1].linear() - chest).norm(), 1e-12);
  EXPECT_LT((world[1].translation() - chest_position).norm(), 1e-12);
  // Head: position channels add to its offset.
  const Eigen::Matrix3d head = chest * Rot(0, 5) * Rot(1, 6) * Rot(2, 7);
  const Eigen::Vector3d head_position = chest_position + chest * Eigen::Vector3d(0.1, 5.2, 1.3);
  EXPECT_LT((world[2].linear() - head).norm(), 1e-12);
  EXPECT_LT((world[2].translation() - head_position).norm(), 1e-12);
  const Eigen::Vector3d tip = head_position + head * Eigen::Vector3d(0, 3, 0);
  EXPECT_LT((world[3].translation() - tip).norm(), 1e-12);
  const Eigen::Matrix3d leg = hips * Rot(0, 1) * Rot(2, 2) * Rot(1, 3);
  EXPECT_LT((world[4].linear() - leg).norm(), 1e-12);
  EXPECT_LT((world[6].translation() - Eigen::Vector3d(5, 7, 9)).norm(), 1e-12);
  const Eigen::Matrix3Xd positions = BvhGlobalPositions(skeleton, motion.frames.row(0).transpose());
  EXPECT_LT((positions.col(3) - tip).norm(), 1e-12);
  const Eigen::Matrix3Xd rest = BvhRestPositions(skeleton);
  EXPECT_LT((rest.col(3) - Eigen::Vector3d(0, 18, 1)).norm(), 1e-12);
  EXPECT_LT((rest.col(5) - Eigen::Vector3d(2, -10, 0)).norm(), 1e-12);
}

std::vector<std::array<BvhChannel, 3>> AllOrders() {
  using C = BvhChannel;
  return {
      {C::kXrotation, C::kYrotation, C::kZrotation}, {C::kXrotation, C::kZrotation, C::kYrotation},
      {C::kYrotation, C::kXrotation, C::kZrotation}, {C::kYrotation, C::kZrotation, C::kXrotation},
      {C::kZrotation, C::kXrotation, C::kYrotation}, {C::kZrotation, C::kYrotation, C::kXrotation}};
}

Eigen::Matrix3d Compose(const std::array<BvhChannel, 3>& order, const Eigen::Vector3d& degrees) {
  const std::vector<BvhChannel> channels(order.begin(), order.end());
  return BvhJointRotation(channels, degrees.data());
}

TEST(BvhTest, EulerAnglesInvertJointRotation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-180, 180);
  for (const auto& order : AllOrders()) {
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector3d truth(angle(rng), angle(rng) / 2, angle(rng));
      const Eigen::Matrix3d r = Compose(order, truth);
      const Eigen::Vector3d principal = BvhEulerAngles(r, order);
      EXPECT_LT((Compose(order, principal) - r).norm(), 1e-12);
      EXPECT_LE(std::abs(principal[1]), 90 + 1e-9);
      // Near the truth as the previous frame: the truth itself comes back.
      const Eigen::Vector3d previous = truth + Eigen::Vector3d(2, -1, 3);
      const Eigen::Vector3d near = BvhEulerAngles(r, order, &previous);
      EXPECT_LT((near - truth).norm(), 1e-7);
    }
    // Gimbal lock: the middle angle at +-90 degrees; the first angle follows the hint.
    for (double middle : {90.0, -90.0}) {
      const Eigen::Vector3d truth(30, middle, -50);
      const Eigen::Matrix3d r = Compose(order, truth);
      const Eigen::Vector3d previous(25, middle, -40);
      const Eigen::Vector3d locked = BvhEulerAngles(r, order, &previous);
      EXPECT_LT((Compose(order, locked) - r).norm(), 1e-9);
      EXPECT_LT((Compose(order, BvhEulerAngles(r, order)) - r).norm(), 1e-9);
    }
    // A smooth path of several turns stays continuous (no 360-degree jumps) and exact.
    Eigen::Vector3d previous = BvhEulerAngles(Eigen::Matrix3d::Identity(), order);
    for (int step = 1; step <= 720; ++step) {
      const double t = step / 720.0;
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(4 * M_PI * t, Eigen::Vector3d(0.3, 1, 0.2).normalized())
              .toRotationMatrix() *
          Eigen::AngleAxisd(0.5 * std::sin(6 * t), Eigen::Vector3d::UnitX()).toRotationMatrix();
      const Eigen::Vector3d angles = BvhEulerAngles(r, order, &previous);
      EXPECT_LT((Compose(order, angles) - r).norm(), 1e-9);
      EXPECT_LT((angles - previous).cwiseAbs().maxCoeff(), 30) << "step " << step;
      previous = angles;
    }
  }
}

BvhSkeleton RandomSkeleton(std::mt19937* rng, int num_joints) {
  std::uniform_real_distribution<double> offset(-50, 50);
  std::uniform_int_distribution<int> coin(0, 3);
  BvhSkeleton skeleton;
  std::vector<BvhChannel> rotations = {BvhChannel::kXrotation, BvhChannel::kYrotation,
                                       BvhChannel::kZrotation};
  std::vector<BvhChannel> positions = {BvhChannel::kXposition, BvhChannel::kYposition,
                                       BvhChannel::kZposition};
  for (int j = 0; j < num_joints; ++j) {
    BvhJoint joint;
    joint.name = "joint" + std::to_string(j);
    // Parent: the previous joint or one of its ancestors keeps depth-first order.
    if (j > 0) {
      int parent = j - 1;
      while (skeleton.joints[parent].end_site ||
             (coin(*rng) == 0 && skeleton.joints[parent].parent >= 0)) {
        parent = skeleton.joints[parent].parent;
      }
      joint.parent = parent;
    }
    joint.offset = Eigen::Vector3d(offset(*rng), offset(*rng), offset(*rng));
    joint.end_site = j > 0 && coin(*rng) == 0;
    if (joint.end_site) {
      // The reader's names: "<parent>_end", then "<parent>_end2", ...
      int siblings = 0;
      for (const BvhJoint& other : skeleton.joints)
        siblings += other.end_site && other.parent == joint.parent;
      joint.name = skeleton.joints[joint.parent].name + "_end" +
                   (siblings > 0 ? std::to_string(siblings + 1) : "");
    } else {
      std::shuffle(rotations.begin(), rotations.end(), *rng);
      std::shuffle(positions.begin(), positions.end(), *rng);
      if (j == 0 || coin(*rng) == 0) {
        joint.channels = positions;
        joint.channels.insert(joint.channels.end(), rotations.begin(), rotations.end());
        if (coin(*rng) == 1)
          std::rotate(joint.channels.begin(), joint.channels.begin() + 2, joint.channels.end());
      } else {
        joint.channels = rotations;
      }
    }
    skeleton.joints.push_back(joint);
  }
  return skeleton;
}

TEST(BvhTest, WriteReadRoundTrip) {
  std::mt19937 rng(7);
  const std::string dir = testing::MakeTempDir("bvh_round_trip");
  for (int trial = 0; trial < 5; ++trial) {
    const BvhSkeleton skeleton = RandomSkeleton(&rng, 12 + 5 * trial);
    ASSERT_TRUE(skeleton.Validate().ok()) << skeleton.Validate().message();
    BvhMotion motion;
    motion.frame_time = 1.0 / (24 + 12 * trial);
    motion.frames = Eigen::MatrixXd::Random(17, skeleton.num_channels()) * 180.0;
    const std::string path = dir + "/m" + std::to_string(trial) + ".bvh";
    ASSERT_TRUE(WriteBvh(path, skeleton, motion).ok());
    BvhSkeleton read_skeleton;
    BvhMotion read_motion;
    const Status status = ReadBvh(path, &read_skeleton, &read_motion);
    ASSERT_TRUE(status.ok()) << status.message();
    ASSERT_EQ(read_skeleton.num_joints(), skeleton.num_joints());
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      EXPECT_EQ(read_skeleton.joints[j].name, skeleton.joints[j].name);
      EXPECT_EQ(read_skeleton.joints[j].parent, skeleton.joints[j].parent);
      EXPECT_EQ(read_skeleton.joints[j].end_site, skeleton.joints[j].end_site);
      EXPECT_EQ(read_skeleton.joints[j].channels, skeleton.joints[j].channels);
      EXPECT_LT((read_skeleton.joints[j].offset - skeleton.joints[j].offset).cwiseAbs().maxCoeff(),
                1e-6);
    }
    EXPECT_NEAR(read_motion.frame_time, motion.frame_time, 1e-9);
    ASSERT_EQ(read_motion.frames.rows(), motion.frames.rows());
    ASSERT_EQ(read_motion.frames.cols(), motion.frames.cols());
    EXPECT_LT((read_motion.frames - motion.frames).cwiseAbs().maxCoeff(), 1e-6);
    // The same world positions after the round trip.
    for (int f = 0; f < motion.num_frames(); ++f) {
      const Eigen::Matrix3Xd a = BvhGlobalPositions(skeleton, motion.frames.row(f).transpose());
      const Eigen::Matrix3Xd b =
          BvhGlobalPositions(read_skeleton, read_motion.frames.row(f).transpose());
      EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-6);
    }
  }
}

TEST(BvhTest, WriterRejectsBadInput) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  ASSERT_TRUE(ParseBvh(kSample, "sample.bvh", &skeleton, &motion).ok());
  const std::string dir = testing::MakeTempDir("bvh_bad_write");
  const std::string path = dir + "/x.bvh";
  BvhMotion narrow = motion;
  narrow.frames.conservativeResize(2, 20);
  EXPECT_FALSE(WriteBvh(path, skeleton, narrow).ok());
  BvhMotion nan = motion;
  nan.frames(1, 3) = std::nan("");
  EXPECT_FALSE(WriteBvh(path, skeleton, nan).ok());
  BvhSkeleton unordered = skeleton;
  std::swap(unordered.joints[4], unordered.joints[6]);  // Prop (a root) before LeftLeg's end site
  unordered.joints[5].parent = 6;
  EXPECT_FALSE(unordered.Validate().ok());
  EXPECT_FALSE(WriteBvh(path, unordered, motion).ok());
  EXPECT_FALSE(std::filesystem::exists(path));
}

// Every error names the file and the line.
void ExpectError(const std::string& text, const std::string& line_tag, const std::string& words) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  const Status status = ParseBvh(text, "bad.bvh", &skeleton, &motion);
  ASSERT_FALSE(status.ok()) << "accepted: " << words;
  EXPECT_NE(status.message().find("bad.bvh:" + line_tag + ":"), std::string::npos)
      << status.message();
  EXPECT_NE(status.message().find(words), std::string::npos) << status.message();
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(BvhTest, ErrorsNameFileAndLine) {
  const std::string sample = kSample;
  // Line 38 is the first frame, 39 the second.
  ExpectError(sample.substr(0, sample.find("-1 -2 -3")), "38", "truncated");
  ExpectError(Replace(sample, " 4 5 6\n", " 4 5\n"), "38", "has 20 values, expected 21");
  ExpectError(Replace(sample, " 4 5 6\n", " 4 5 6 7\n"), "38", "has 22 values, expected 21");
  ExpectError(Replace(sample, "1 2 3 10", "1 nan 3 10"), "38", "not finite");
  ExpectError(Replace(sample, "1 2 3 10", "1 x2 3 10"), "38", "bad number 'x2'");
  ExpectError(Replace(sample, "Yrotation Xrotation Zrotation", "Yrotation Xrot Zrotation"), "9",
              "unknown channel 'Xrot'");
  ExpectError(Replace(sample, "CHANNELS 3 Yrotation", "CHANNELS 7 Yrotation"), "9",
              "bad channel count");
  ExpectError(Replace(sample, "OFFSET 0 5 1", "OFFSET 0 five 1"), "12", "OFFSET value");
  ExpectError(Replace(sample, "OFFSET 0 5 1", "OFFSET 0 inf 1"), "12", "not finite");
  // A missing '}' before MOTION, an extra '}', a block without '{'.
  ExpectError(Replace(sample, "  CHANNELS 3 Xposition Yposition Zposition\n}\n",
                      "  CHANNELS 3 Xposition Yposition Zposition\n"),
              "34", "found 'MOTION'");
  ExpectError(Replace(sample, "}\nROOT Prop", "}\n}\nROOT Prop"), "30", "expected ROOT or MOTION");
  ExpectError(Replace(sample, "JOINT LeftLeg\n  {", "JOINT LeftLeg\n"), "22", "expected '{'");
  ExpectError(Replace(sample, "Frames: 2", "Frames: two"), "36", "bad frame count");
  ExpectError(Replace(sample, "Frame Time: 0.0083333", "Frame Time: 0"), "37", "bad frame time");
  ExpectError(Replace(sample, "Frames: 2", "Frames: 1"), "39", "more frame lines");
  ExpectError("", "1", "expected 'HIERARCHY'");
  ExpectError("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n", "2", "MOTION before any ROOT");
  ExpectError(sample.substr(0, sample.find("JOINT LeftLeg")), "20", "unexpected end of file");

  BvhSkeleton skeleton;
  BvhMotion motion;
  const Status missing = ReadBvh("/nonexistent/dir/x.bvh", &skeleton, &motion);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent/dir/x.bvh"), std::string::npos);
}

// Issue 15 item 5: a 1.8 KB file claiming 10^8 frames of nothing must not size anything.
TEST(BvhTest, FrameCountsWithoutChannelsAreBoundedByTheFile) {
  const std::string hierarchy =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n JOINT Knee\n {\n  OFFSET 0 -1 0\n"
      "  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 -1 0\n  }\n }\n}\nMOTION\n";
  ExpectError(hierarchy + "Frames: 100000000\nFrame Time: 0.01\n", "17",
              "100000000 frames declared, but the hierarchy has no channels");
  BvhSkeleton skeleton;
  BvhMotion motion;
  ASSERT_TRUE(
      ParseBvh(hierarchy + "Frames: 1\nFrame Time: 0.01\n", "t.bvh", &skeleton, &motion).ok());
  EXPECT_EQ(motion.num_frames(), 1);
  EXPECT_EQ(motion.frames.cols(), 0);
}

// Issue 15 item 10: what the file holds is quoted as a short printable excerpt.
TEST(BvhTest, MessagesQuoteAShortPrintableExcerpt) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  const std::string garbage = std::string(3000, 'G') + "\x01\x02";
  Status status = ParseBvh(garbage, "g.bvh", &skeleton, &motion);
  EXPECT_EQ(status.message(),
            "g.bvh:1: expected 'HIERARCHY' but found '" + std::string(40, 'G') + "...'");
  status = ParseBvh(std::string("HIERARCHY\nROOT \x89\x01\x02{"), "b.bvh", &skeleton, &motion);
  EXPECT_EQ(status.message(), "b.bvh:2: unexpected end of file, expected '{'");
  status = ParseBvh(std::string("HIERARCHY\nROOT a\n{\nOFFSET 0 0 \x89\x01\n"), "c.bvh", &skeleton,
                    &motion);
  EXPECT_EQ(status.message(), "c.bvh:4: expected an OFFSET value but found '\\x89\\x01'");
}

TEST(BvhTest, AcceptsCrlfBlankLinesAndEmptyMotion) {
  std::string crlf;
  for (char c : std::string(kSample)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  crlf += "\r\n\r\n";
  BvhSkeleton skeleton;
  BvhMotion motion;
  const Status status = ParseBvh(crlf, "crlf.bvh", &skeleton, &motion);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(motion.num_frames(), 2);
  EXPECT_DOUBLE_EQ(motion.frames(0, 0), 1);

  const std::string empty =
      Replace(Replace(kSample, "Frames: 2", "Frames: 0"),
              std::string(kSample).substr(std::string(kSample).find("1 2 3 10")), "");
  ASSERT_TRUE(ParseBvh(empty, "empty.bvh", &skeleton, &motion).ok());
  EXPECT_EQ(motion.num_frames(), 0);
  EXPECT_EQ(motion.frames.cols(), 21);
}

// The shared CMU and MakeHuman files: every one reads, with the frame rates and sizes we expect.
TEST(BvhTest, ReadsSharedFiles) {
  const std::string data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  struct Expected {
    std::string file;
    double fps;
    std::string root;
  };
  const std::vector<Expected> files = {
      {"motion/cmu/cc_002_01.bvh", 60, "RL_BoneRoot"}, {"motion/cmu/max_131_01.bvh", 120, "Hips"},
      {"motion/cmu/mb_01_01.bvh", 120, "Hips"},        {"makehuman/poses/fight01.bvh", 24, "root"},
      {"makehuman/poses/tpose.bvh", 24, "root"},
  };
  for (const Expected& expected : files) {
    BvhSkeleton skeleton;
    BvhMotion motion;
    const Status status = ReadBvh(data + "/" + expected.file, &skeleton, &motion);
    ASSERT_TRUE(status.ok()) << status.message();
    EXPECT_EQ(skeleton.joints[0].name, expected.root) << expected.file;
    EXPECT_NEAR(motion.fps(), expected.fps, 0.01) << expected.file;
    EXPECT_GE(motion.num_frames(), 1);
    EXPECT_TRUE(skeleton.Validate().ok()) << expected.file << ": " << skeleton.Validate().message();
    EXPECT_TRUE(motion.frames.allFinite());
  }
}

}  // namespace
}  // namespace mocap
