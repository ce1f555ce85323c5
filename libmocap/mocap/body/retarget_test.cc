#include "mocap/body/retarget.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/core/rotation.h"
#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

constexpr double kDegree = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegree;
}

TEST(RetargetMapTest, BuiltinsLoadAndValidate) {
  EXPECT_EQ(BuiltinRetargetMapNames(),
            (std::vector<std::string>{"mocap", "cc", "max", "mb", "makehuman"}));
  for (const std::string& name : BuiltinRetargetMapNames()) {
    RetargetMap map;
    ASSERT_TRUE(LoadRetargetMap(name, &map).ok()) << name;
    EXPECT_EQ(map.name, name);
    EXPECT_TRUE(map.Validate().ok());
    RetargetMap prefixed;
    ASSERT_TRUE(LoadRetargetMap("builtin:" + name, &prefixed).ok());
    EXPECT_EQ(prefixed.root, map.root);
  }
  RetargetMap map;
  const Status unknown = LoadRetargetMap("builtin:nope", &map);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("known: mocap, cc"), std::string::npos) << unknown.message();
  EXPECT_FALSE(LoadRetargetMap("/nonexistent/map.yaml", &map).ok());
}

// YAML errors name the file, the line and the key.
TEST(RetargetMapTest, YamlErrors) {
  const std::string good = R"(name: mine
up_axis: z
root: [LHip, RHip]
vectors:
  pelvis_left: {from: RHip, to: LHip}
  trunk: {from: [LHip, RHip], to: Neck}
  left_upper_arm: {from: LArm, to: LElbow}
  left_forearm: {from: LElbow, to: LWrist}
  right_upper_arm: {from: RArm, to: RElbow}
  right_forearm: {from: RElbow, to: RWrist}
  left_thigh: {from: LHip, to: LKnee}
  left_shank: {from: LKnee, to: LAnkle}
  right_thigh: {from: RHip, to: RKnee}
  right_shank: {from: RKnee, to: RAnkle}
  head_forward: {joint: Head, axis: [0, 2, 0], weight: 0.5}
)";
  RetargetMap map;
  const Status ok = ParseRetargetMapYaml(good, "mine.yaml", &map);
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(map.up_axis, "z");
  EXPECT_EQ(map.vector(RetargetVector::kTrunk).from, (std::vector<std::string>{"LHip", "RHip"}));
  EXPECT_EQ(map.vector(RetargetVector::kHeadForward).axis, Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(map.vector(RetargetVector::kHeadForward).weight, 0.5);
  EXPECT_FALSE(map.vector(RetargetVector::kLeftHand).defined());

  auto expect_error = [&](const std::string& text, const std::string& words) {
    RetargetMap bad;
    const Status status = ParseRetargetMapYaml(text, "bad.yaml", &bad);
    ASSERT_FALSE(status.ok()) << words;
    EXPECT_NE(status.message().find("bad.yaml"), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(words), std::string::npos) << status.message();
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  expect_error(replace("up_axis: z", "up_axis: w"), "up_axis must be one of");
  expect_error(replace("up_axis: z", "colour: red"), "bad.yaml:2: colour: unknown key");
  expect_error(replace("  left_thigh:", "  left_leg:"),
               "bad.yaml:11: vectors.left_leg: unknown vector");
  expect_error(replace("  left_thigh: {from: LHip, to: LKnee}\n", ""), "'left_thigh' is required");
  expect_error(replace("axis: [0, 2, 0]", "axis: [0, 2]"),
               "vectors.head_forward.axis: expected [x, y, z]");
  expect_error(replace("axis: [0, 2, 0]", "axis: [0, 0, 0]"), "the axis is zero");
  expect_error(replace("weight: 0.5", "weight: -1"), "must not be negative");
  expect_error(replace("weight: 0.5", "weight: .nan"), "expected a finite number");
  expect_error(replace("{from: RHip, to: LHip}", "{from: RHip}"), "needs both from and to");
  expect_error(
      replace("{from: RHip, to: LHip}", "{from: RHip, to: LHip, joint: Hips, axis: [1, 0, 0]}"),
      "not both");
  expect_error(replace("root: [LHip, RHip]\n", ""), "root (the pelvis joints) is missing");
  expect_error("name: [unclosed", "bad YAML");
  expect_error("- just\n- a list\n", "expected a YAML map");
  // fuzz_retarget_map: a key of control bytes was printed as it was.
  expect_error(replace("{from: LKnee, to: LAnkle}", "{from: LKnee, to: LAnkle, \"\\x01\": 1}"),
               "vectors.left_shank.'\\x01': unknown key");
}

Motion TestMotion(const std::string& name) {
  Motion motion;
  EXPECT_TRUE(MakeBuiltinMotion(name, Skeleton(), &motion).ok());
  return motion;
}

// Our own BVH files come back as the motion that was written: the "mocap" map is detected and
// the joints land within millimetres.
TEST(RetargetTest, OwnBvhRoundTrip) {
  const Skeleton skeleton;
  const std::string dir = testing::MakeTempDir("retarget_own");
  for (const std::string& name : {std::string("swing"), std::string("turn-360")}) {
    SCOPED_TRACE(name);
    const Motion motion = TestMotion(name);
    const std::string path = dir + "/" + name + ".bvh";
    MotionBvhOptions bvh_options;
    bvh_options.units_per_metre = 100;  // centimetres: the scale comes from the legs
    ASSERT_TRUE(WriteMotionBvh(path, skeleton, motion, bvh_options).ok());
    Motion loaded;
    RetargetSummary summary;
    LoadMotionOptions options;
    options.retarget.floor_feet = false;  // the fit alone (placement is tested below)
    const Status status = LoadMotion(path, skeleton, options, &loaded, &summary);
    ASSERT_TRUE(status.ok()) << status.message();
    EXPECT_EQ(summary.map_name, "mocap");
    EXPECT_NEAR(summary.scale, 0.01, 1e-9);
    ASSERT_EQ(loaded.num_frames(), motion.num_frames());
    EXPECT_TRUE(MotionWithinLimits(skeleton, loaded));
    PosedSkeleton a, b;
    double sum = 0, worst = 0;
    int count = 0;
    for (int f = 0; f < motion.num_frames(); ++f) {
      a.Compute(skeleton, motion.poses[f]);
      b.Compute(skeleton, loaded.poses[f]);
      for (const Site& site : skeleton.sites()) {
        const double error = (a.SitePosition(site) - b.SitePosition(site)).norm();
        sum += error;
        worst = std::max(worst, error);
        ++count;
      }
    }
    EXPECT_LT(sum / count, 0.002);
    EXPECT_LT(worst, 0.01);
  }
}

// A Z-up source (our motion under a root turned +90 degrees about X) with a user map saying so
// comes back upright; "auto" finds the axis too.
TEST(RetargetTest, ConvertsZUp) {
  const Skeleton skeleton;
  const Motion motion = TestMotion("squat-stand");
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, motion, MotionBvhOptions(), &bvh, &bvh_motion);
  // Prepend a "world" root whose only channel is a constant Xrotation of 90 degrees.
  BvhSkeleton zup;
  BvhJoint world;
  world.name = "world";
  world.channels = {BvhChannel::kXrotation};
  zup.joints.push_back(world);
  for (BvhJoint joint : bvh.joints) {
    joint.parent += 1;
    zup.joints.push_back(joint);
  }
  BvhMotion zup_motion;
  zup_motion.frame_time = bvh_motion.frame_time;
  zup_motion.frames.resize(bvh_motion.num_frames(), bvh_motion.frames.cols() + 1);
  zup_motion.frames.col(0).setConstant(90);
  zup_motion.frames.rightCols(bvh_motion.frames.cols()) = bvh_motion.frames;
  ASSERT_TRUE(zup.Validate().ok());
  // Z is up now: the head is above the feet along +Z.
  const Eigen::Matrix3Xd positions = BvhGlobalPositions(zup, zup_motion.frames.row(0).transpose());
  EXPECT_GT(positions(2, zup.FindJoint("head")) - positions(2, zup.FindJoint("left_foot")), 1.0);

  RetargetMap map;
  ASSERT_TRUE(LoadRetargetMap("mocap", &map).ok());
  for (const std::string& up : {std::string("z"), std::string("auto")}) {
    map.up_axis = up;
    Motion loaded;
    RetargetSummary summary;
    ASSERT_TRUE(
        RetargetBvh(zup, zup_motion, map, skeleton, RetargetOptions(), &loaded, &summary).ok());
    PosedSkeleton a, b;
    double worst = 0;
    for (int f = 0; f < motion.num_frames(); ++f) {
      a.Compute(skeleton, motion.poses[f]);
      b.Compute(skeleton, loaded.poses[f]);
      for (int p = 0; p < kNumParts; ++p) {
        worst = std::max(
            worst,
            (a.joint_position(PartFromIndex(p)) - b.joint_position(PartFromIndex(p))).norm());
      }
    }
    EXPECT_LT(worst, 0.02) << up;
  }
}

// Heading alignment, centring and the floor, on a motion that starts turned and away from the
// origin.
TEST(RetargetTest, PlacesTheStart) {
  const Skeleton skeleton;
  Motion motion = TestMotion("wave");
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (BodyPose& pose : motion.poses) {
    pose.head<3>() = turn * pose.head<3>() + Eigen::Vector3d(3, 0.5, -2);
    pose.segment<3>(3) = VectorFromRotation(turn * RotationFromVector(pose.segment<3>(3)));
  }
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, motion, MotionBvhOptions(), &bvh, &bvh_motion);
  RetargetMap map;
  ASSERT_TRUE(DetectRetargetMap(bvh, &map).ok());
  Motion loaded;
  RetargetSummary summary;
  ASSERT_TRUE(
      RetargetBvh(bvh, bvh_motion, map, skeleton, RetargetOptions(), &loaded, &summary).ok());
  // Facing +Z, above the origin, feet on the floor.
  const Eigen::Vector3d forward =
      RotationFromVector(loaded.poses[0].segment<3>(3)) * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::abs(std::atan2(forward.x(), forward.z())), 2 * kDegree);
  EXPECT_LT(std::hypot(loaded.poses[0][0], loaded.poses[0][2]), 0.03);
  EXPECT_NEAR(LowestFootHeight(skeleton, loaded.poses[0]), 0, 0.01);
  EXPECT_NEAR(AngleDeg(summary.world_from_source * Eigen::Vector3d::UnitX(),
                       turn.transpose() * Eigen::Vector3d::UnitX()),
              0, 2);
  // Without placement the motion stays where it was.
  RetargetOptions keep;
  keep.align_heading = keep.center_start = keep.floor_feet = false;
  ASSERT_TRUE(RetargetBvh(bvh, bvh_motion, map, skeleton, keep, &loaded, &summary).ok());
  PosedSkeleton a, b;
  a.Compute(skeleton, motion.poses[40]);
  b.Compute(skeleton, loaded.poses[40]);
  EXPECT_LT((a.joint_position(Part::kRightHand) - b.joint_position(Part::kRightHand)).norm(), 0.02);
}

TEST(RetargetTest, Errors) {
  const Skeleton skeleton;
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, TestMotion("wave"), MotionBvhOptions(), &bvh, &bvh_motion);
  RetargetMap map;
  ASSERT_TRUE(LoadRetargetMap("max", &map).ok());
  Motion motion;
  Status status = RetargetBvh(bvh, bvh_motion, map, skeleton, RetargetOptions(), &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("no joint 'LeftHip'"), std::string::npos) << status.message();
  BvhSkeleton unknown = bvh;
  for (BvhJoint& joint : unknown.joints) joint.name = "x" + joint.name;
  EXPECT_FALSE(DetectRetargetMap(unknown, &map).ok());
  RetargetOptions options;
  options.max_iterations = 0;
  ASSERT_TRUE(LoadRetargetMap("mocap", &map).ok());
  EXPECT_FALSE(RetargetBvh(bvh, bvh_motion, map, skeleton, options, &motion).ok());
  BvhMotion empty = bvh_motion;
  empty.frames.resize(0, bvh_motion.frames.cols());
  EXPECT_FALSE(RetargetBvh(bvh, empty, map, skeleton, RetargetOptions(), &motion).ok());

  status = LoadMotion("walk.fbx", skeleton, &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("walk.fbx"), std::string::npos);
  EXPECT_FALSE(LoadMotion("builtin:nope", skeleton, &motion).ok());
  status = LoadMotion("/nonexistent/walk.bvh", skeleton, &motion);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("/nonexistent/walk.bvh"), std::string::npos);
  EXPECT_TRUE(LoadMotion("builtin:wave", skeleton, &motion).ok());
  // A poses CSV loads as it is.
  const std::string csv = testing::MakeTempDir("retarget_csv") + "/poses.csv";
  ASSERT_TRUE(WriteMotionCsv(csv, skeleton, motion).ok());
  Motion read;
  ASSERT_TRUE(LoadMotion(csv, skeleton, &read).ok());
  EXPECT_EQ(read.num_frames(), motion.num_frames());
}

// Issue 15 item 5: only the frames asked for are retargeted, and the number of output frames is
// bounded whatever the source's frame time claims.
TEST(RetargetTest, MaxFramesAndTheFrameLimit) {
  const Skeleton skeleton;
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  const Motion wave = TestMotion("wave");
  ASSERT_GT(wave.num_frames(), 20);
  MakeMotionBvh(skeleton, wave, MotionBvhOptions(), &bvh, &bvh_motion);
  RetargetMap map;
  ASSERT_TRUE(LoadRetargetMap("mocap", &map).ok());
  RetargetOptions options;
  Motion all, first;
  ASSERT_TRUE(RetargetBvh(bvh, bvh_motion, map, skeleton, options, &all).ok());
  options.max_frames = 5;
  RetargetSummary summary;
  ASSERT_TRUE(RetargetBvh(bvh, bvh_motion, map, skeleton, options, &first, &summary).ok());
  ASSERT_EQ(first.num_frames(), 5);
  EXPECT_EQ(summary.frames, 5);
  // The same solve, frame for frame (the floor comes from these frames alone, so compare the
  // joint angles).
  for (int f = 0; f < 5; ++f) {
    EXPECT_LT((first.poses[f].tail<kNumBodyDofs - 6>() - all.poses[f].tail<kNumBodyDofs - 6>())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9)
        << f;
  }
  options.max_frames = -1;
  EXPECT_FALSE(RetargetBvh(bvh, bvh_motion, map, skeleton, options, &first).ok());

  // Two frames 10^5 s apart at 30 fps would be 3 million frames.
  BvhMotion slow = bvh_motion;
  slow.frames.conservativeResize(2, Eigen::NoChange);
  slow.frame_time = 1e5;
  options.max_frames = 0;
  const Status status = RetargetBvh(bvh, slow, map, skeleton, options, &first);
  EXPECT_EQ(status.message(),
            "BVH motion: 100000 s at 30 fps would be more than 1000000 frames");
  options.max_frames = 3;
  ASSERT_TRUE(RetargetBvh(bvh, slow, map, skeleton, options, &first).ok());
  EXPECT_EQ(first.num_frames(), 3);
}

// Issue 15 item 10: the advice names what to give and where it is described.
TEST(RetargetTest, NoFittingMapSaysWhichExistAndWhatToGive) {
  BvhSkeleton bvh;
  BvhJoint root;
  root.name = "Bip01";
  bvh.joints.push_back(root);
  RetargetMap map;
  EXPECT_EQ(DetectRetargetMap(bvh, &map).message(),
            "no built-in retarget map (mocap, cc, max, mb, makehuman) fits this BVH skeleton "
            "(root 'Bip01'): give a retarget map, a YAML file as docs/motion.md describes");
}

// The source bones of each convention, named independently of the maps: (from, to) per bone.
struct Bone {
  const char* name;
  Part from, to;  // our joints
  const char* source_from;
  const char* source_to;
};

std::vector<Bone> Bones(const std::string& convention) {
  using P = Part;
  struct Names {
    const char* shoulder[2];
    const char* elbow[2];
    const char* wrist[2];
    const char* hip[2];
    const char* knee[2];
    const char* ankle[2];
  };
  Names n;
  if (convention == "cc") {
    n = {{"CC_Base_L_Upperarm", "CC_Base_R_Upperarm"}, {"CC_Base_L_Forearm", "CC_Base_R_Forearm"},
         {"CC_Base_L_Hand", "CC_Base_R_Hand"},         {"CC_Base_L_Thigh", "CC_Base_R_Thigh"},
         {"CC_Base_L_Calf", "CC_Base_R_Calf"},         {"CC_Base_L_Foot", "CC_Base_R_Foot"}};
  } else if (convention == "max") {
    n = {{"LeftShoulder", "RightShoulder"}, {"LeftElbow", "RightElbow"},
         {"LeftWrist", "RightWrist"},       {"LeftHip", "RightHip"},
         {"LeftKnee", "RightKnee"},         {"LeftAnkle", "RightAnkle"}};
  } else if (convention == "mb") {
    n = {{"LeftArm", "RightArm"},     {"LeftForeArm", "RightForeArm"}, {"LeftHand", "RightHand"},
         {"LeftUpLeg", "RightUpLeg"}, {"LeftLeg", "RightLeg"},         {"LeftFoot", "RightFoot"}};
  } else {
    n = {{"upperarm01.L", "upperarm01.R"}, {"lowerarm01.L", "lowerarm01.R"}, {"wrist.L", "wrist.R"},
         {"upperleg01.L", "upperleg01.R"}, {"lowerleg01.L", "lowerleg01.R"}, {"foot.L", "foot.R"}};
  }
  std::vector<Bone> bones;
  for (int s = 0; s < 2; ++s) {
    const bool l = s == 0;
    bones.push_back({l ? "left_upper_arm" : "right_upper_arm",
                     l ? P::kLeftUpperArm : P::kRightUpperArm,
                     l ? P::kLeftForearm : P::kRightForearm, n.shoulder[s], n.elbow[s]});
    bones.push_back({l ? "left_forearm" : "right_forearm", l ? P::kLeftForearm : P::kRightForearm,
                     l ? P::kLeftHand : P::kRightHand, n.elbow[s], n.wrist[s]});
    bones.push_back({l ? "left_thigh" : "right_thigh", l ? P::kLeftThigh : P::kRightThigh,
                     l ? P::kLeftShank : P::kRightShank, n.hip[s], n.knee[s]});
    bones.push_back({l ? "left_shank" : "right_shank", l ? P::kLeftShank : P::kRightShank,
                     l ? P::kLeftFoot : P::kRightFoot, n.knee[s], n.ankle[s]});
  }
  return bones;
}

struct Accuracy {
  double mean = 0;   // degrees, over frames and bones
  double worst = 0;  // degrees
  std::string worst_bone;
  int frames = 0;
};

// Retargets every frame (at the source rate) and measures our bone directions against the
// source's, and the limits.
Accuracy Measure(const std::string& path, const std::string& convention, const Skeleton& skeleton) {
  BvhSkeleton source;
  BvhMotion motion;
  Accuracy accuracy;
  const Status read = ReadBvh(path, &source, &motion);
  EXPECT_TRUE(read.ok()) << read.message();
  if (!read.ok()) return accuracy;
  RetargetMap map;
  EXPECT_TRUE(DetectRetargetMap(source, &map).ok());
  EXPECT_EQ(map.name, convention) << path;
  RetargetOptions options;
  options.fps = 0;  // frame for frame
  Motion result;
  RetargetSummary summary;
  const Status status = RetargetBvh(source, motion, map, skeleton, options, &result, &summary);
  EXPECT_TRUE(status.ok()) << status.message();
  if (!status.ok()) return accuracy;
  EXPECT_EQ(result.num_frames(), motion.num_frames());
  if (std::getenv("MOCAP_RETARGET_ALL") != nullptr) {
    std::printf("%s\n%s", path.c_str(), summary.FullReport().c_str());
  }
  int bad = -2;
  EXPECT_TRUE(MotionWithinLimits(skeleton, result, 1e-9, &bad)) << path << " frame " << bad;
  const std::vector<Bone> bones = Bones(convention);
  PosedSkeleton posed;
  double sum = 0;
  int count = 0;
  for (int f = 0; f < result.num_frames(); ++f) {
    posed.Compute(skeleton, result.poses[f]);
    const Eigen::Matrix3Xd positions = BvhGlobalPositions(source, motion.frames.row(f).transpose());
    for (const Bone& bone : bones) {
      const Eigen::Vector3d ours = posed.joint_position(bone.to) - posed.joint_position(bone.from);
      const Eigen::Vector3d theirs =
          summary.world_from_source * (positions.col(source.FindJoint(bone.source_to)) -
                                       positions.col(source.FindJoint(bone.source_from)));
      const double angle = AngleDeg(ours, theirs);
      sum += angle;
      ++count;
      if (angle > accuracy.worst) {
        accuracy.worst = angle;
        accuracy.worst_bone = bone.name;
      }
    }
  }
  accuracy.mean = sum / count;
  accuracy.frames = result.num_frames();
  return accuracy;
}

// For each convention: the limb bones (upper arm, forearm, thigh, shank) match the source's
// directions within 3 degrees on average and 10 degrees on every frame, within our limits.
// The figures are printed for docs/motion.md.
TEST(RetargetTest, AccuracyPerConvention) {
  const std::string data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  const Skeleton skeleton;
  struct Case {
    std::string convention;
    std::vector<std::string> files;
  };
  std::vector<std::string> poses;
  for (const auto& entry : std::filesystem::directory_iterator(data + "/makehuman/poses")) {
    if (entry.path().extension() == ".bvh") poses.push_back(entry.path().string());
  }
  std::sort(poses.begin(), poses.end());
  std::vector<Case> cases = {
      {"cc", {data + "/motion/cmu/cc_002_01.bvh", data + "/motion/cmu/cc_006_10.bvh"}},
      {"max", {data + "/motion/cmu/max_131_01.bvh"}},
      {"mb", {data + "/motion/cmu/mb_01_01.bvh"}},
      {"makehuman", poses},
  };
  // MOCAP_RETARGET_ALL=1 measures every shared clip (slower; the figures of docs/motion.md).
  if (std::getenv("MOCAP_RETARGET_ALL") != nullptr) {
    for (Case& c : cases) {
      if (c.convention == "makehuman") continue;
      c.files.clear();
      for (const auto& entry : std::filesystem::directory_iterator(data + "/motion/cmu")) {
        const std::string name = entry.path().filename().string();
        if (name.rfind(c.convention + "_", 0) == 0 && entry.path().extension() == ".bvh") {
          c.files.push_back(entry.path().string());
        }
      }
      std::sort(c.files.begin(), c.files.end());
    }
  }
  for (const Case& c : cases) {
    double sum = 0, worst = 0;
    int frames = 0;
    std::string worst_where;
    for (const std::string& file : c.files) {
      SCOPED_TRACE(file);
      const Accuracy accuracy = Measure(file, c.convention, skeleton);
      sum += accuracy.mean * accuracy.frames;
      frames += accuracy.frames;
      if (accuracy.worst > worst) {
        worst = accuracy.worst;
        worst_where = std::filesystem::path(file).filename().string() + " " + accuracy.worst_bone;
      }
    }
    ASSERT_GT(frames, 0);
    const double mean = sum / frames;
    std::printf(
        "retarget accuracy %-9s %5d frames: limb bone direction error mean %.2f deg, max %.2f deg "
        "(%s)\n",
        c.convention.c_str(), frames, mean, worst, worst_where.c_str());
    EXPECT_LT(mean, 3.0) << c.convention;
    EXPECT_LT(worst, 10.0) << c.convention << " " << worst_where;
  }
}

// Resampling 120 fps to 30 fps picks every fourth source frame.
TEST(RetargetTest, ResamplesToTheTargetRate) {
  const std::string data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  BvhSkeleton source;
  BvhMotion motion;
  ASSERT_TRUE(ReadBvh(data + "/motion/cmu/max_131_01.bvh", &source, &motion).ok());
  motion.frames.conservativeResize(401, Eigen::NoChange);
  RetargetMap map;
  ASSERT_TRUE(DetectRetargetMap(source, &map).ok());
  const Skeleton skeleton;
  Motion full, resampled;
  RetargetOptions options;
  options.fps = 0;
  ASSERT_TRUE(RetargetBvh(source, motion, map, skeleton, options, &full).ok());
  options.fps = 30;
  ASSERT_TRUE(RetargetBvh(source, motion, map, skeleton, options, &resampled).ok());
  EXPECT_NEAR(full.fps, 120, 0.01);
  EXPECT_EQ(resampled.fps, 30);
  const double duration = 400 * motion.frame_time;
  EXPECT_EQ(resampled.num_frames(), static_cast<int>(std::floor(duration * 30 + 1e-6)) + 1);
  PosedSkeleton a, b;
  double worst = 0;
  for (int k = 0; k < resampled.num_frames(); ++k) {
    const int f =
        std::min(static_cast<int>(std::lround(k * 4 * (1 / 120.0) / motion.frame_time)), 400);
    a.Compute(skeleton, full.poses[f]);
    b.Compute(skeleton, resampled.poses[k]);
    for (const Site& site : skeleton.sites()) {
      worst = std::max(worst, (a.SitePosition(site) - b.SitePosition(site)).norm());
    }
  }
  EXPECT_LT(worst, 0.02);
}

}  // namespace
}  // namespace mocap
