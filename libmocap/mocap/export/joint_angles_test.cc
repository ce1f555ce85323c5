#include "mocap/export/joint_angles.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"

namespace mocap {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A skeleton with straight vertical legs, a vertical spine and arms 45 degrees from the body in
// the frontal plane: every anatomical frame is then exactly known.
Skeleton StraightSkeleton() {
  std::array<Eigen::Vector3d, kNumParts> j;
  const double s = std::sqrt(0.5);
  j[PartIndex(Part::kPelvis)] = {0, 0.95, 0};
  j[PartIndex(Part::kAbdomen)] = {0, 1.05, 0};
  j[PartIndex(Part::kChest)] = {0, 1.25, 0};
  j[PartIndex(Part::kHead)] = {0, 1.50, 0};
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const int o = side == 0 ? 0 : 3;
    const Eigen::Vector3d shoulder(0.18 * x, 1.42, 0), arm(s * x, -s, 0);
    j[PartIndex(Part::kLeftUpperArm) + o] = shoulder;
    j[PartIndex(Part::kLeftForearm) + o] = shoulder + 0.29 * arm;
    j[PartIndex(Part::kLeftHand) + o] = shoulder + 0.54 * arm;
    j[PartIndex(Part::kLeftThigh) + o] = {0.09 * x, 0.93, 0};
    j[PartIndex(Part::kLeftShank) + o] = {0.09 * x, 0.51, 0};
    j[PartIndex(Part::kLeftFoot) + o] = {0.09 * x, 0.08, 0};
  }
  return Skeleton::FromJointCentres(j, Eigen::Vector3d(0, 1.62, 0.02));
}

std::map<std::string, double> Angles(const Skeleton& skeleton, const BodyPose& pose) {
  AnatomicalFrames frames;
  EXPECT_TRUE(MakeAnatomicalFrames(skeleton, &frames).ok());
  const Eigen::VectorXd values = JointAnglesOfPose(skeleton, frames, pose);
  std::map<std::string, double> out;
  for (size_t i = 0; i < JointAngleNames().size(); ++i) out[JointAngleNames()[i]] = values[i];
  return out;
}

BodyPose With(const Skeleton& skeleton, std::map<std::string, double> dofs_in_degrees) {
  BodyPose pose = skeleton.RestPose();
  for (const auto& [name, degrees] : dofs_in_degrees) {
    const int index = skeleton.DofIndex(name);
    EXPECT_GE(index, 0) << name;
    pose[index] = degrees * kDeg;
  }
  return pose;
}

// Every angle equals `expected` where given and `rest` elsewhere (within `tolerance` degrees).
void ExpectAngles(const std::map<std::string, double>& angles,
                  const std::map<std::string, double>& rest,
                  const std::map<std::string, double>& expected, double tolerance = 1e-6) {
  for (const auto& [name, value] : angles) {
    const auto it = expected.find(name);
    const double want = it != expected.end() ? it->second : rest.at(name);
    EXPECT_NEAR(value, want, tolerance) << name;
  }
}

TEST(JointAngles, NamesAreTheDocumentedColumns) {
  const std::vector<std::string>& names = JointAngleNames();
  ASSERT_EQ(names.size(), 48u);
  EXPECT_EQ(names[0], "pelvis_tilt");
  EXPECT_EQ(names[3], "lumbar_flexion");
  EXPECT_EQ(names[12], "left_hip_flexion");
  EXPECT_EQ(names[18], "left_ankle_dorsiflexion");
  EXPECT_EQ(names[26], "left_elbow_pronation");
  EXPECT_EQ(names[47], "right_wrist_rotation");
}

TEST(JointAngles, RestPoseIsNeutralButForTheArmsOwnAbduction) {
  const Skeleton skeleton = StraightSkeleton();
  std::map<std::string, double> zero;
  for (const std::string& name : JointAngleNames()) zero[name] = 0.0;
  // The A-pose holds both arms 45 degrees out: adduction -45 on both sides (mirrored signs).
  ExpectAngles(Angles(skeleton, skeleton.RestPose()), zero,
               {{"left_shoulder_adduction", -45}, {"right_shoulder_adduction", -45}});
}

TEST(JointAngles, KneeFlexionIsThatAndNothingElse) {
  const Skeleton skeleton = StraightSkeleton();
  const auto rest = Angles(skeleton, skeleton.RestPose());
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_knee_flexion", 30}})), rest,
               {{"left_knee_flexion", 30}}, 0.1);
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_knee_flexion", 30}})), rest,
               {{"left_knee_flexion", 30}});
  // The default skeleton's legs are not straight (knees in and forward of the hips), yet the
  // knee's own hinge still reads as pure flexion: the thigh's frame takes its axis from the knee.
  const Skeleton standard;
  const auto standard_rest = Angles(standard, standard.RestPose());
  EXPECT_LT(std::abs(standard_rest.at("left_knee_flexion")), 3.0);
  ExpectAngles(Angles(standard, With(standard, {{"right_knee_flexion", 30}})), standard_rest,
               {{"right_knee_flexion", standard_rest.at("right_knee_flexion") + 30}});
}

TEST(JointAngles, HipAbductionReadsAsNegativeAdductionOnBothSides) {
  const Skeleton skeleton = StraightSkeleton();
  const auto rest = Angles(skeleton, skeleton.RestPose());
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_hip_abduction", 20}})), rest,
               {{"left_hip_adduction", -20}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"right_hip_abduction", 20}})), rest,
               {{"right_hip_adduction", -20}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_hip_flexion", 40}})), rest,
               {{"left_hip_flexion", 40}});
}

TEST(JointAngles, PelvisTiltObliquityRotationAreRelativeToTheWorld) {
  const Skeleton skeleton = StraightSkeleton();
  const auto rest = Angles(skeleton, skeleton.RestPose());
  BodyPose pose = skeleton.RestPose();
  pose.segment<3>(3) = Eigen::Vector3d(0, 30 * kDeg, 0);  // turned toward its left
  ExpectAngles(Angles(skeleton, pose), rest, {{"pelvis_rotation", 30}});
  pose.segment<3>(3) = Eigen::Vector3d(10 * kDeg, 0, 0);  // top of the pelvis forward
  ExpectAngles(Angles(skeleton, pose), rest, {{"pelvis_tilt", 10}});
  pose.segment<3>(3) = Eigen::Vector3d(0, 0, 8 * kDeg);  // left side up
  ExpectAngles(Angles(skeleton, pose), rest, {{"pelvis_obliquity", 8}});
  // Turned far round and tilted: the rotation-first order keeps the tilt a tilt.
  pose.segment<3>(3) =
      VectorFromRotation(Eigen::Matrix3d(Eigen::AngleAxisd(150 * kDeg, Eigen::Vector3d::UnitY()) *
                                         Eigen::AngleAxisd(12 * kDeg, Eigen::Vector3d::UnitX())));
  ExpectAngles(Angles(skeleton, pose), rest, {{"pelvis_rotation", 150}, {"pelvis_tilt", 12}});
}

TEST(JointAngles, TrunkAnkleAndArmSigns) {
  const Skeleton skeleton = StraightSkeleton();
  const auto rest = Angles(skeleton, skeleton.RestPose());
  ExpectAngles(Angles(skeleton, With(skeleton, {{"waist_flexion", 20}, {"waist_side_bend", 10}})),
               rest, {{"lumbar_flexion", 20}, {"lumbar_bending", 10}}, 1e-6);
  ExpectAngles(Angles(skeleton, With(skeleton, {{"upper_back_twist", 15}})), rest,
               {{"thoracic_rotation", 15}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"neck_flexion", 10}})), rest,
               {{"neck_flexion", 10}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_ankle_flexion", 15}})), rest,
               {{"left_ankle_dorsiflexion", 15}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"right_elbow_flexion", 90}})), rest,
               {{"right_elbow_flexion", 90}});
  // Twists turn about the bone in the same sense on both sides: internal on the left, external
  // on the right.
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_shoulder_twist", 20}})), rest,
               {{"left_shoulder_rotation", 20}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"right_shoulder_twist", 20}})), rest,
               {{"right_shoulder_rotation", -20}});
  ExpectAngles(Angles(skeleton, With(skeleton, {{"left_elbow_twist", 25}})), rest,
               {{"left_elbow_pronation", 25}});
}

TEST(JointAngles, MirroredPosesGiveTheSameAnglesLeftAndRight) {
  for (const Skeleton& skeleton : {StraightSkeleton(), Skeleton()}) {
    std::map<std::string, double> dofs;
    const std::map<std::string, double> left = {
        {"hip_flexion", 35},      {"hip_abduction", 12},      {"hip_twist", 10},
        {"knee_flexion", 50},     {"knee_twist", 5},          {"ankle_flexion", -20},
        {"shoulder_flexion", 60}, {"shoulder_abduction", 30}, {"shoulder_twist", 15},
        {"elbow_flexion", 70},    {"elbow_twist", 20},        {"wrist_flexion", 25}};
    for (const auto& [name, value] : left) {
      dofs["left_" + name] = value;
      // Twist axes are the bones themselves on both sides, so the mirror image turns back.
      dofs["right_" + name] = name.find("twist") != std::string::npos ? -value : value;
    }
    const auto angles = Angles(skeleton, With(skeleton, dofs));
    for (const std::string& name : JointAngleNames()) {
      if (name.rfind("left_", 0) != 0) continue;
      EXPECT_NEAR(angles.at(name), angles.at("right_" + name.substr(5)), 1e-6) << name;
    }
  }
}

TEST(JointAngles, TrackUnwrapsTheHeading) {
  const Skeleton skeleton = StraightSkeleton();
  std::vector<int> frames;
  std::vector<double> times;
  std::vector<BodyPose> poses;
  for (int f = 0; f <= 40; ++f) {
    BodyPose pose = skeleton.RestPose();
    pose.segment<3>(3) = Eigen::Vector3d(0, f * 10 * kDeg, 0);  // 0 .. 400 degrees
    frames.push_back(f);
    times.push_back(f / 30.0);
    poses.push_back(pose);
  }
  JointAngleTrack track;
  ASSERT_TRUE(ComputeJointAngleTrack(skeleton, frames, times, poses, &track).ok());
  ASSERT_EQ(track.degrees.size(), 41u);
  for (int f = 0; f <= 40; ++f) EXPECT_NEAR(track.degrees[f][2], 10.0 * f, 1e-6) << f;
  EXPECT_EQ(track.pelvis_positions[3], skeleton.RestPose().head<3>());
}

TEST(JointAngles, DegenerateSegmentIsAnError) {
  Skeleton skeleton = StraightSkeleton();
  // A knee axis along the thigh leaves the thigh without a frame.
  skeleton.mutable_dof(skeleton.DofIndex("left_knee_flexion")).axis = Eigen::Vector3d::UnitY();
  AnatomicalFrames frames;
  EXPECT_EQ(MakeAnatomicalFrames(skeleton, &frames).message(),
            "joint angles: the thigh's joint-to-joint line is parallel to its flexion axis (no "
            "frame)");
}

}  // namespace
}  // namespace mocap
