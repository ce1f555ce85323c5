#include "mocap/body/skeleton.h"

#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "mocap/core/rotation.h"

namespace mocap {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A synthetic rest: arms `arm_angle` from hanging down (45 degrees: A-pose, 90: T-pose).
std::array<Eigen::Vector3d, kNumParts> RestJoints(double arm_angle, Eigen::Vector3d* head) {
  std::array<Eigen::Vector3d, kNumParts> j;
  j[PartIndex(Part::kPelvis)] = {0, 1.0, 0};
  j[PartIndex(Part::kAbdomen)] = {0, 1.1, 0};
  j[PartIndex(Part::kChest)] = {0, 1.3, 0};
  j[PartIndex(Part::kHead)] = {0, 1.55, 0};
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1 : -1;
    const int arm = PartIndex(side == 0 ? Part::kLeftUpperArm : Part::kRightUpperArm);
    const int leg = PartIndex(side == 0 ? Part::kLeftThigh : Part::kRightThigh);
    const Eigen::Vector3d d(x * std::sin(arm_angle), -std::cos(arm_angle), 0);
    j[arm] = {0.2 * x, 1.45, 0};
    j[arm + 1] = j[arm] + 0.3 * d;
    j[arm + 2] = j[arm + 1] + 0.25 * d;
    j[leg] = {0.1 * x, 0.97, 0};
    j[leg + 1] = {0.11 * x, 0.53, 0};
    j[leg + 2] = {0.11 * x, 0.09, 0};
  }
  *head = {0, 1.68, 0.01};
  return j;
}

Skeleton MakeSkeleton(double arm_angle) {
  Eigen::Vector3d head;
  const auto joints = RestJoints(arm_angle, &head);
  return Skeleton::FromJointCentres(joints, head);
}

BodyPose RandomPose(const Skeleton& skeleton, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  BodyPose pose = skeleton.RestPose();
  for (int i = 0; i < 3; ++i) pose[i] += unit(*rng) - 0.5;
  for (int i = 3; i < 6; ++i) pose[i] = 2.0 * (unit(*rng) - 0.5);
  for (int i = kNumRootDofs; i < kNumBodyDofs; ++i) {
    const Dof& dof = skeleton.dof(i);
    pose[i] = dof.lower + unit(*rng) * (dof.upper - dof.lower);
  }
  return pose;
}

const char* const kExpectedDofNames[kNumBodyDofs] = {"root_tx",
                                                     "root_ty",
                                                     "root_tz",
                                                     "root_rx",
                                                     "root_ry",
                                                     "root_rz",
                                                     "waist_flexion",
                                                     "waist_side_bend",
                                                     "upper_back_twist",
                                                     "neck_flexion",
                                                     "neck_side_bend",
                                                     "neck_twist",
                                                     "left_shoulder_flexion",
                                                     "left_shoulder_abduction",
                                                     "left_shoulder_twist",
                                                     "left_elbow_flexion",
                                                     "left_elbow_twist",
                                                     "left_wrist_flexion",
                                                     "right_shoulder_flexion",
                                                     "right_shoulder_abduction",
                                                     "right_shoulder_twist",
                                                     "right_elbow_flexion",
                                                     "right_elbow_twist",
                                                     "right_wrist_flexion",
                                                     "left_hip_flexion",
                                                     "left_hip_abduction",
                                                     "left_hip_twist",
                                                     "left_knee_flexion",
                                                     "left_knee_twist",
                                                     "left_ankle_flexion",
                                                     "right_hip_flexion",
                                                     "right_hip_abduction",
                                                     "right_hip_twist",
                                                     "right_knee_flexion",
                                                     "right_knee_twist",
                                                     "right_ankle_flexion"};

// Central differences of a point rigidly attached to `part` (given in rest coordinates).
PointJacobian NumericJacobian(const Skeleton& skeleton, const BodyPose& pose, Part part,
                              const Eigen::Vector3d& rest_point) {
  PointJacobian numeric;
  PosedSkeleton posed;
  const double h = 1e-6;
  for (int i = 0; i < kNumBodyDofs; ++i) {
    BodyPose plus = pose, minus = pose;
    plus[i] += h;
    minus[i] -= h;
    posed.Compute(skeleton, plus);
    const Eigen::Vector3d a = posed.world_from_rest(part) * rest_point;
    posed.Compute(skeleton, minus);
    const Eigen::Vector3d b = posed.world_from_rest(part) * rest_point;
    numeric.col(i) = (a - b) / (2 * h);
  }
  return numeric;
}

void ExpectJacobianNear(const PointJacobian& analytic, const PointJacobian& numeric,
                        const std::string& what) {
  const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
  const double error = (analytic - numeric).cwiseAbs().maxCoeff();
  EXPECT_LT(error, 1e-6 * scale) << what << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric;
}

Eigen::Vector3d Moved(const Skeleton& skeleton, const std::string& dof, double value, Part part) {
  BodyPose pose = skeleton.RestPose();
  const int index = skeleton.DofIndex(dof);
  EXPECT_GE(index, 0) << dof;
  pose[index] = value;
  PosedSkeleton posed;
  posed.Compute(skeleton, pose);
  return posed.joint_position(part);
}

TEST(Skeleton, PartNamesRoundTrip) {
  std::set<std::string> names;
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    Part back = Part::kPelvis;
    ASSERT_TRUE(PartFromName(PartName(part), &back)) << PartName(part);
    EXPECT_EQ(back, part);
    names.insert(PartName(part));
    names.insert(JointName(part));
    Part parent;
    if (p == 0) {
      EXPECT_FALSE(ParentPart(part, &parent));
    } else {
      ASSERT_TRUE(ParentPart(part, &parent));
      EXPECT_LT(PartIndex(parent), p);  // tree order
    }
  }
  EXPECT_EQ(names.size(), 2u * kNumParts);
  Part part;
  EXPECT_FALSE(PartFromName("left_arm", &part));
  EXPECT_FALSE(PartFromName("", &part));
  EXPECT_STREQ(PartName(Part::kRightUpperArm), "right_upper_arm");
  EXPECT_STREQ(JointName(Part::kPelvis), "root");
  EXPECT_STREQ(JointName(Part::kChest), "upper_back");
  EXPECT_STREQ(JointName(Part::kRightFoot), "right_ankle");
  Part parent;
  ASSERT_TRUE(ParentPart(Part::kRightHand, &parent));
  EXPECT_EQ(parent, Part::kRightForearm);
  ASSERT_TRUE(ParentPart(Part::kLeftUpperArm, &parent));
  EXPECT_EQ(parent, Part::kChest);
  ASSERT_TRUE(ParentPart(Part::kRightThigh, &parent));
  EXPECT_EQ(parent, Part::kPelvis);
}

TEST(Skeleton, FixedDofLayout) {
  const Skeleton skeleton = MakeSkeleton(45 * kDeg);
  ASSERT_EQ(static_cast<int>(skeleton.dofs().size()), kNumBodyDofs);
  for (int i = 0; i < kNumBodyDofs; ++i) {
    EXPECT_EQ(skeleton.DofIndex(kExpectedDofNames[i]), i) << kExpectedDofNames[i];
    EXPECT_EQ(skeleton.dof(i).name, kExpectedDofNames[i]);
    const DofType expected = i < 3   ? DofType::kTranslation
                             : i < 6 ? DofType::kRootRotation
                                     : DofType::kHinge;
    EXPECT_EQ(skeleton.dof(i).type, expected) << i;
    // The DoF name starts with the joint name of its part.
    const std::string joint = JointName(skeleton.dof(i).part);
    EXPECT_EQ(skeleton.dof(i).name.rfind(joint + "_", 0), 0u) << i;
  }
  EXPECT_EQ(skeleton.DofIndex("left_elbow_abduction"), -1);
  // Joint DoFs are contiguous and in rotation order; they cover the layout exactly once.
  int next = 0;
  for (int p = 0; p < kNumParts; ++p) {
    for (int index : skeleton.JointDofs(PartFromIndex(p))) EXPECT_EQ(index, next++);
  }
  EXPECT_EQ(next, kNumBodyDofs);
  EXPECT_EQ(skeleton.JointDofs(Part::kLeftUpperArm).size(), 3u);
  EXPECT_EQ(skeleton.JointDofs(Part::kRightShank).size(), 2u);
  EXPECT_EQ(skeleton.JointDofs(Part::kChest).size(), 1u);
}

TEST(Skeleton, ValidateCatchesCorruption) {
  const Skeleton good = MakeSkeleton(45 * kDeg);
  EXPECT_TRUE(good.Validate().ok()) << good.Validate().message();
  EXPECT_TRUE(Skeleton().Validate().ok()) << Skeleton().Validate().message();
  EXPECT_TRUE(MakeSkeleton(90 * kDeg).Validate().ok());
  EXPECT_TRUE(MakeSkeleton(0).Validate().ok());
  const int elbow = good.DofIndex("left_elbow_flexion");
  {
    Skeleton s = good;
    s.mutable_dof(elbow).axis.x() = std::nan("");
    const Status status = s.Validate();
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find("left_elbow_flexion"), std::string::npos) << status.message();
  }
  {
    Skeleton s = good;
    s.mutable_dof(elbow).axis *= 1.5;
    const Status status = s.Validate();
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find("unit"), std::string::npos) << status.message();
  }
  {
    Skeleton s = good;
    s.mutable_dof(elbow).lower = 1.0;
    s.mutable_dof(elbow).upper = 0.5;
    const Status status = s.Validate();
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find("lower"), std::string::npos) << status.message();
  }
  {
    Skeleton s = good;
    s.mutable_dof(elbow).upper = std::nan("");
    EXPECT_FALSE(s.Validate().ok());
  }
  {
    Skeleton s = good;
    s.mutable_dof(elbow).name = "left_elbow_bend";
    EXPECT_FALSE(s.Validate().ok());
  }
  {
    Skeleton s = good;
    s.mutable_dof(4).axis = Eigen::Vector3d::UnitX();  // root_ry must be the world Y axis
    EXPECT_FALSE(s.Validate().ok());
  }
  {
    Skeleton s = good;
    s.set_rest_joint_centre(Part::kLeftShank, Eigen::Vector3d(0, std::nan(""), 0));
    EXPECT_FALSE(s.Validate().ok());
  }
  {
    Skeleton s = good;
    std::vector<Site> sites = s.sites();
    sites.push_back(sites[3]);
    s.set_sites(sites);
    EXPECT_FALSE(s.Validate().ok());
    sites.pop_back();
    sites[2].rest_position.y() = std::numeric_limits<double>::infinity();
    s.set_sites(sites);
    EXPECT_FALSE(s.Validate().ok());
  }
}

TEST(Skeleton, LimitsClampAndWithin) {
  const Skeleton skeleton = MakeSkeleton(45 * kDeg);
  BodyPose pose = skeleton.RestPose();
  EXPECT_TRUE(skeleton.WithinLimits(pose));
  BodyPose copy = pose;
  EXPECT_TRUE(skeleton.ClampToLimits(&copy));
  EXPECT_EQ(copy, pose);

  const int knee = skeleton.DofIndex("left_knee_flexion");
  const int shoulder = skeleton.DofIndex("right_shoulder_twist");
  pose[knee] = -0.5;
  pose[shoulder] = 10.0;
  pose[0] = 1e6;  // root translation is unbounded
  EXPECT_FALSE(skeleton.WithinLimits(pose));
  EXPECT_FALSE(skeleton.ClampToLimits(&pose));
  EXPECT_TRUE(skeleton.WithinLimits(pose));
  EXPECT_DOUBLE_EQ(pose[knee], skeleton.dof(knee).lower);
  EXPECT_DOUBLE_EQ(pose[shoulder], skeleton.dof(shoulder).upper);
  EXPECT_DOUBLE_EQ(pose[0], 1e6);
  EXPECT_TRUE(skeleton.ClampToLimits(&pose));

  // Tolerance: just outside passes with a loose tolerance only.
  pose[knee] = skeleton.dof(knee).lower - 1e-6;
  EXPECT_FALSE(skeleton.WithinLimits(pose));
  EXPECT_TRUE(skeleton.WithinLimits(pose, 1e-5));

  pose = skeleton.RestPose();
  pose[7] = std::nan("");
  EXPECT_FALSE(skeleton.WithinLimits(pose));
  EXPECT_FALSE(skeleton.ClampToLimits(&pose));

  // Every hinge is bounded, root DoFs are not; limits are mirrored left / right.
  for (int i = 0; i < kNumBodyDofs; ++i) {
    const Dof& dof = skeleton.dof(i);
    if (i < kNumRootDofs) {
      EXPECT_TRUE(std::isinf(dof.lower) && std::isinf(dof.upper)) << dof.name;
      continue;
    }
    EXPECT_TRUE(std::isfinite(dof.lower) && std::isfinite(dof.upper)) << dof.name;
    EXPECT_LE(dof.lower, 0.0) << dof.name;  // the rest pose is within limits
    EXPECT_GE(dof.upper, 0.0) << dof.name;
    EXPECT_LT(dof.lower, dof.upper) << dof.name;
    if (dof.name.rfind("left_", 0) == 0) {
      const Dof& right = skeleton.dof(skeleton.DofIndex("right_" + dof.name.substr(5)));
      EXPECT_NEAR(dof.lower, right.lower, 1e-12) << dof.name;
      EXPECT_NEAR(dof.upper, right.upper, 1e-12) << dof.name;
      // Mirrored axes: conjugating a rotation by the reflection x -> -x turns its axis a into
      // (a.x, -a.y, -a.z). Flexion and abduction mirror; a twist axis is the bone direction on
      // both sides, so positive twist on the right is the mirror of negative twist on the left.
      const Eigen::Vector3d mirrored(dof.axis.x(), -dof.axis.y(), -dof.axis.z());
      const double sign = dof.name.find("_twist") != std::string::npos ? -1 : 1;
      EXPECT_LT((right.axis - sign * mirrored).norm(), 1e-12) << dof.name;
    }
  }
  EXPECT_DOUBLE_EQ(skeleton.dof(skeleton.DofIndex("left_elbow_flexion")).lower, 0.0);
  EXPECT_DOUBLE_EQ(skeleton.dof(skeleton.DofIndex("left_knee_flexion")).lower, 0.0);
}

TEST(Skeleton, RestPoseIsIdentity) {
  for (double angle : {0.0, 45 * kDeg, 90 * kDeg}) {
    const Skeleton skeleton = MakeSkeleton(angle);
    PosedSkeleton posed;
    posed.Compute(skeleton, skeleton.RestPose());
    for (int p = 0; p < kNumParts; ++p) {
      const Part part = PartFromIndex(p);
      EXPECT_TRUE(posed.world_from_rest(part).matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-12))
          << PartName(part);
      EXPECT_LT((posed.joint_position(part) - skeleton.rest_joint_centre(part)).norm(), 1e-12);
    }
    for (const Site& site : skeleton.sites()) {
      EXPECT_LT((posed.SitePosition(site) - site.rest_position).norm(), 1e-12) << site.name;
    }
  }
}

TEST(Skeleton, Sites) {
  Eigen::Vector3d head;
  const auto joints = RestJoints(45 * kDeg, &head);
  const Skeleton skeleton = Skeleton::FromJointCentres(joints, head);
  ASSERT_EQ(skeleton.sites().size(), 15u);
  struct Expected {
    const char* name;
    Part part;
  };
  const Expected expected[] = {{"neck", Part::kHead},
                               {"torso", Part::kChest},
                               {"left_shoulder", Part::kLeftUpperArm},
                               {"right_shoulder", Part::kRightUpperArm},
                               {"left_elbow", Part::kLeftForearm},
                               {"right_elbow", Part::kRightForearm},
                               {"left_wrist", Part::kLeftHand},
                               {"right_wrist", Part::kRightHand},
                               {"left_hip", Part::kLeftThigh},
                               {"right_hip", Part::kRightThigh},
                               {"left_knee", Part::kLeftShank},
                               {"right_knee", Part::kRightShank},
                               {"left_ankle", Part::kLeftFoot},
                               {"right_ankle", Part::kRightFoot}};
  for (const Expected& e : expected) {
    const int index = skeleton.SiteIndex(e.name);
    ASSERT_GE(index, 0) << e.name;
    const Site& site = skeleton.sites()[index];
    EXPECT_EQ(site.part, e.part) << e.name;
    EXPECT_EQ(site.rest_position, joints[PartIndex(e.part)]) << e.name;
  }
  const int h = skeleton.SiteIndex("head");
  ASSERT_GE(h, 0);
  EXPECT_EQ(skeleton.sites()[h].part, Part::kHead);
  EXPECT_EQ(skeleton.sites()[h].rest_position, head);
  EXPECT_EQ(skeleton.SiteIndex("left_hand"), -1);
}

TEST(Skeleton, ForwardKinematicsIsConsistent) {
  std::mt19937 rng(1);
  const Skeleton skeleton = MakeSkeleton(45 * kDeg);
  PosedSkeleton posed;
  for (int trial = 0; trial < 20; ++trial) {
    const BodyPose pose = RandomPose(skeleton, &rng);
    posed.Compute(skeleton, pose);
    EXPECT_LT((posed.joint_position(Part::kPelvis) - pose.head<3>()).norm(), 1e-12);
    EXPECT_TRUE(posed.world_from_rest(Part::kPelvis)
                    .linear()
                    .isApprox(RotationFromVector(pose.segment<3>(3)), 1e-12));
    for (int p = 0; p < kNumParts; ++p) {
      const Part part = PartFromIndex(p);
      const Eigen::Vector3d& centre = skeleton.rest_joint_centre(part);
      EXPECT_TRUE(IsRigidTransform(posed.world_from_rest(part).matrix(), 1e-9));
      // A part's joint stays where the parent carries it: the joint connects the two parts.
      EXPECT_LT((posed.world_from_rest(part) * centre - posed.joint_position(part)).norm(), 1e-12);
      Part parent;
      if (ParentPart(part, &parent)) {
        EXPECT_LT((posed.world_from_rest(parent) * centre - posed.joint_position(part)).norm(),
                  1e-12);
        // The rotation relative to the parent is the product of the joint's hinges.
        Eigen::Matrix3d expected = Eigen::Matrix3d::Identity();
        for (int index : skeleton.JointDofs(part)) {
          expected = expected *
                     Eigen::AngleAxisd(pose[index], skeleton.dof(index).axis).toRotationMatrix();
        }
        const Eigen::Matrix3d relative = posed.world_from_rest(parent).linear().transpose() *
                                         posed.world_from_rest(part).linear();
        EXPECT_TRUE(relative.isApprox(expected, 1e-12)) << PartName(part);
      }
    }
    // Bone lengths are preserved.
    const double rest_length = (skeleton.rest_joint_centre(Part::kLeftHand) -
                                skeleton.rest_joint_centre(Part::kLeftForearm))
                                   .norm();
    EXPECT_NEAR(
        (posed.joint_position(Part::kLeftHand) - posed.joint_position(Part::kLeftForearm)).norm(),
        rest_length, 1e-12);
  }
}

TEST(Skeleton, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> offset(-0.1, 0.1);
  for (double angle : {45 * kDeg, 90 * kDeg}) {
    const Skeleton skeleton = MakeSkeleton(angle);
    PosedSkeleton posed;
    for (int trial = 0; trial < 6; ++trial) {
      const BodyPose pose = RandomPose(skeleton, &rng);
      posed.Compute(skeleton, pose);
      PointJacobian analytic;
      for (int p = 0; p < kNumParts; ++p) {
        const Part part = PartFromIndex(p);
        // The part's joint, its child joints' rest centres and a random point on it.
        std::vector<Eigen::Vector3d> rest_points = {skeleton.rest_joint_centre(part)};
        rest_points.push_back(skeleton.rest_joint_centre(part) +
                              Eigen::Vector3d(offset(rng), offset(rng), offset(rng)));
        for (int c = 0; c < kNumParts; ++c) {
          Part parent;
          if (ParentPart(PartFromIndex(c), &parent) && parent == part)
            rest_points.push_back(skeleton.rest_joint_centre(PartFromIndex(c)));
        }
        for (const Eigen::Vector3d& rest : rest_points) {
          const Eigen::Vector3d world = posed.world_from_rest(part) * rest;
          posed.Jacobian(part, world, &analytic);
          const PointJacobian numeric = NumericJacobian(skeleton, pose, part, rest);
          ExpectJacobianNear(analytic, numeric, PartName(part));
          // The twists of the DoFs moving the part give the same columns: w x x + v.
          for (int i : posed.DofsMoving(part)) {
            const Twist twist = posed.DofTwist(i);
            const Eigen::Vector3d column =
                twist.head<3>().cross(world) + twist.tail<3>();
            EXPECT_LT((column - numeric.col(i)).norm(), 1e-6) << PartName(part) << " DoF " << i;
          }
          // Columns outside the part's chain are exactly zero.
          const std::vector<int>& moving = posed.DofsMoving(part);
          for (int i = 0; i < kNumBodyDofs; ++i) {
            if (std::find(moving.begin(), moving.end(), i) == moving.end()) {
              EXPECT_EQ(analytic.col(i).norm(), 0.0) << PartName(part) << " DoF " << i;
              EXPECT_LT(numeric.col(i).norm(), 1e-9) << PartName(part) << " DoF " << i;
            }
          }
        }
      }
      for (const Site& site : skeleton.sites()) {
        posed.Jacobian(site.part, posed.SitePosition(site), &analytic);
        ExpectJacobianNear(analytic, NumericJacobian(skeleton, pose, site.part, site.rest_position),
                           site.name);
      }
      // AddJacobian accumulates weight * Jacobian.
      PointJacobian sum = PointJacobian::Ones();
      const Eigen::Vector3d x = posed.joint_position(Part::kRightHand);
      posed.AddJacobian(Part::kRightForearm, x, 0.25, &sum);
      posed.Jacobian(Part::kRightForearm, x, &analytic);
      EXPECT_LT((sum - PointJacobian::Ones() - 0.25 * analytic).cwiseAbs().maxCoeff(), 1e-14);
    }
  }
}

TEST(Skeleton, DofsMovingFollowChain) {
  const Skeleton skeleton = MakeSkeleton(45 * kDeg);
  PosedSkeleton posed;
  posed.Compute(skeleton, skeleton.RestPose());
  for (int p = 0; p < kNumParts; ++p) {
    const std::vector<int>& moving = posed.DofsMoving(PartFromIndex(p));
    EXPECT_TRUE(std::is_sorted(moving.begin(), moving.end()));
    std::set<int> expected;
    for (int i = 0; i < kNumRootDofs; ++i) expected.insert(i);
    for (Part q = PartFromIndex(p), parent;; q = parent) {
      if (q != Part::kPelvis)
        for (int index : skeleton.JointDofs(q)) expected.insert(index);
      if (!ParentPart(q, &parent)) break;
    }
    EXPECT_EQ(std::set<int>(moving.begin(), moving.end()), expected) << PartName(PartFromIndex(p));
  }
  const std::vector<int> hand = posed.DofsMoving(Part::kLeftHand);
  const std::vector<int> expected = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14, 15, 16, 17};
  EXPECT_EQ(hand, expected);
  EXPECT_EQ(posed.DofsMoving(Part::kPelvis).size(), 6u);
  EXPECT_EQ(posed.DofsMoving(Part::kRightFoot),
            (std::vector<int>{0, 1, 2, 3, 4, 5, 30, 31, 32, 33, 34, 35}));
}

// Signs of the anatomical DoFs, checked on A-pose, T-pose and hanging-arm rests.
TEST(Skeleton, DofSignsAreAnatomical) {
  const double q = 0.4;
  for (double angle : {0.0, 45 * kDeg, 90 * kDeg}) {
    const Skeleton s = MakeSkeleton(angle);
    SCOPED_TRACE("arm angle " + std::to_string(angle / kDeg));
    for (int side = 0; side < 2; ++side) {
      const double x = side == 0 ? 1 : -1;
      const std::string pre = side == 0 ? "left_" : "right_";
      const Part forearm = side == 0 ? Part::kLeftForearm : Part::kRightForearm;
      const Part hand = side == 0 ? Part::kLeftHand : Part::kRightHand;
      const Part shank = side == 0 ? Part::kLeftShank : Part::kRightShank;
      const Part foot = side == 0 ? Part::kLeftFoot : Part::kRightFoot;
      const Eigen::Vector3d elbow0 = s.rest_joint_centre(forearm);
      const Eigen::Vector3d wrist0 = s.rest_joint_centre(hand);
      const Eigen::Vector3d knee0 = s.rest_joint_centre(shank);
      const Eigen::Vector3d ankle0 = s.rest_joint_centre(foot);

      // Abduction raises the arm: the elbow goes up, and outward unless already horizontal.
      const Eigen::Vector3d abducted = Moved(s, pre + "shoulder_abduction", q, forearm) - elbow0;
      EXPECT_GT(abducted.y(), 0.01) << pre;
      if (angle < 60 * kDeg) {
        EXPECT_GT(x * abducted.x(), 0.01) << pre;
      }
      EXPECT_NEAR(abducted.z(), 0.0, 1e-12);
      // Shoulder flexion swings the arm forward.
      EXPECT_GT((Moved(s, pre + "shoulder_flexion", q, forearm) - elbow0).z(), 0.01) << pre;
      // Elbow flexion brings the wrist forward.
      EXPECT_GT((Moved(s, pre + "elbow_flexion", q, hand) - wrist0).z(), 0.01) << pre;
      // Hip flexion moves the knee forward; abduction moves it outward and up.
      EXPECT_GT((Moved(s, pre + "hip_flexion", q, shank) - knee0).z(), 0.01) << pre;
      const Eigen::Vector3d hip_abducted = Moved(s, pre + "hip_abduction", q, shank) - knee0;
      EXPECT_GT(x * hip_abducted.x(), 0.01) << pre;
      EXPECT_GT(hip_abducted.y(), 0.0) << pre;
      // Knee flexion bends the shank backward.
      EXPECT_LT((Moved(s, pre + "knee_flexion", q, foot) - ankle0).z(), -0.01) << pre;
      // Twists keep the child joint on the bone.
      EXPECT_LT((Moved(s, pre + "shoulder_twist", q, forearm) - elbow0).norm(), 1e-12);
      EXPECT_LT((Moved(s, pre + "knee_twist", q, foot) - ankle0).norm(), 1e-12);
    }
    // Mirror symmetry of the shoulder abduction between the two sides.
    const Eigen::Vector3d l = Moved(s, "left_shoulder_abduction", q, Part::kLeftForearm);
    const Eigen::Vector3d r = Moved(s, "right_shoulder_abduction", q, Part::kRightForearm);
    EXPECT_NEAR(l.x(), -r.x(), 1e-12);
    EXPECT_NEAR(l.y(), r.y(), 1e-12);
    EXPECT_NEAR(l.z(), r.z(), 1e-12);

    // Ankle flexion is dorsiflexion: a toe point in front of the ankle goes up.
    {
      BodyPose pose = s.RestPose();
      pose[s.DofIndex("left_ankle_flexion")] = q;
      PosedSkeleton posed;
      posed.Compute(s, pose);
      const Eigen::Vector3d toe =
          s.rest_joint_centre(Part::kLeftFoot) + Eigen::Vector3d(0, -0.05, 0.15);
      EXPECT_GT((posed.world_from_rest(Part::kLeftFoot) * toe - toe).y(), 0.01);
    }
    // Waist and neck flexion bend forward; twists turn the face toward the subject's left (+X).
    EXPECT_GT((Moved(s, "waist_flexion", q, Part::kHead) - s.rest_joint_centre(Part::kHead)).z(),
              0.01);
    {
      BodyPose pose = s.RestPose();
      pose[s.DofIndex("neck_flexion")] = q;
      pose[s.DofIndex("upper_back_twist")] = q;
      PosedSkeleton posed;
      posed.Compute(s, pose);
      const Eigen::Matrix3d head = posed.world_from_rest(Part::kHead).linear();
      const Eigen::Vector3d face = head * Eigen::Vector3d::UnitZ();
      EXPECT_GT(face.x(), 0.1);
      EXPECT_LT(face.y(), -0.1);  // nodding forward tips the face down
      EXPECT_GT(posed.world_from_rest(Part::kChest).linear().col(2).x(), 0.1);
    }
  }
}

TEST(Skeleton, RootRotationTurnsFacing) {
  const Skeleton s = MakeSkeleton(45 * kDeg);
  BodyPose pose = s.RestPose();
  pose.segment<3>(3) = Eigen::Vector3d(0, 90 * kDeg, 0);
  pose.head<3>() += Eigen::Vector3d(1, 0, 2);
  PosedSkeleton posed;
  posed.Compute(s, pose);
  // Facing = left x up, from the posed hips and spine.
  const Eigen::Vector3d left =
      posed.joint_position(Part::kLeftThigh) - posed.joint_position(Part::kRightThigh);
  const Eigen::Vector3d up =
      posed.joint_position(Part::kHead) - posed.joint_position(Part::kPelvis);
  const Eigen::Vector3d facing = left.cross(up).normalized();
  EXPECT_LT((facing - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((posed.joint_position(Part::kPelvis) - pose.head<3>()).norm(), 1e-12);
  // Before the turn it faced +Z.
  posed.Compute(s, s.RestPose());
  const Eigen::Vector3d left0 =
      posed.joint_position(Part::kLeftThigh) - posed.joint_position(Part::kRightThigh);
  const Eigen::Vector3d up0 =
      posed.joint_position(Part::kHead) - posed.joint_position(Part::kPelvis);
  EXPECT_LT((left0.cross(up0).normalized() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(Skeleton, AxesAreOrthonormalPerJoint) {
  for (double angle : {0.0, 45 * kDeg, 90 * kDeg}) {
    const Skeleton s = MakeSkeleton(angle);
    for (int p = 1; p < kNumParts; ++p) {
      const std::vector<int>& dofs = s.JointDofs(PartFromIndex(p));
      for (size_t a = 0; a < dofs.size(); ++a) {
        EXPECT_NEAR(s.dof(dofs[a]).axis.norm(), 1.0, 1e-12);
        for (size_t b = a + 1; b < dofs.size(); ++b)
          EXPECT_NEAR(s.dof(dofs[a]).axis.dot(s.dof(dofs[b]).axis), 0.0, 1e-12)
              << s.dof(dofs[a]).name << " " << s.dof(dofs[b]).name;
      }
    }
    // Twist axes follow the bones.
    const Eigen::Vector3d bone =
        (s.rest_joint_centre(Part::kLeftForearm) - s.rest_joint_centre(Part::kLeftUpperArm))
            .normalized();
    EXPECT_LT((s.dof(s.DofIndex("left_shoulder_twist")).axis - bone).norm(), 1e-12);
  }
}

TEST(Skeleton, DegenerateRestDoesNotBreak) {
  // Coinciding joints (a zero-length bone) must still give a valid skeleton.
  Eigen::Vector3d head;
  auto joints = RestJoints(45 * kDeg, &head);
  joints[PartIndex(Part::kLeftHand)] = joints[PartIndex(Part::kLeftForearm)];
  // A forearm pointing straight forward exercises the fallback flexion axis.
  joints[PartIndex(Part::kRightHand)] =
      joints[PartIndex(Part::kRightForearm)] + Eigen::Vector3d(0, 0, 0.25);
  const Skeleton s = Skeleton::FromJointCentres(joints, head);
  EXPECT_TRUE(s.Validate().ok()) << s.Validate().message();
  EXPECT_GT((Moved(s, "right_elbow_flexion", 0.3, Part::kRightHand) -
             s.rest_joint_centre(Part::kRightHand))
                .y(),
            0.01);  // forward arm lifts
}

}  // namespace
}  // namespace mocap
