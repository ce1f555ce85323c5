#include "mocap/export/joint_angles.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

namespace mocap {
namespace {

constexpr double kDegreesPerRadian = 180.0 / M_PI;

// A segment frame with X along `lateral` (exactly, up to sign) and Y the `up` line made
// perpendicular to it; X is signed so that Z = X x Y points forward (+Z), or, when that is
// undecided (a segment pointing forward), so that X points to the subject's left.
Status LimbFrame(const Eigen::Vector3d& lateral, const Eigen::Vector3d& up, const char* part,
                 Eigen::Matrix3d* frame) {
  Eigen::Vector3d x = lateral.normalized();
  const double forward = x.cross(up.normalized()).z();
  if (std::abs(forward) > 1e-6 ? forward < 0 : x.x() < 0) x = -x;
  Eigen::Vector3d y = up - x * x.dot(up);
  if (!x.allFinite() || y.norm() < 1e-6 * std::max(1.0, up.norm())) {
    return Status::Error(std::string("joint angles: the ") + part +
                         "'s joint-to-joint line is parallel to its flexion axis (no frame)");
  }
  y.normalize();
  frame->col(0) = x;
  frame->col(1) = y;
  frame->col(2) = x.cross(y);
  return Status::Ok();
}

// R = Rx(a) Rz(b) Ry(c) -> (a, b, c).
Eigen::Vector3d CardanXZY(const Eigen::Matrix3d& r) {
  const double b = std::asin(std::clamp(-r(0, 1), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(1, 1)), b, std::atan2(r(0, 2), r(0, 0))};
}

// R = Ry(c) Rz(b) Rx(a) -> (a, b, c): tilt, obliquity, rotation.
Eigen::Vector3d CardanYZX(const Eigen::Matrix3d& r) {
  const double b = std::asin(std::clamp(r(1, 0), -1.0, 1.0));
  return {std::atan2(-r(1, 2), r(1, 1)), b, std::atan2(-r(2, 0), r(0, 0))};
}

struct LimbJoint {
  const char* name;
  Part left_proximal, left_distal;
  double flexion_sign;  // anatomical flexion = flexion_sign * a
};

// Right parts sit 3 after their left counterparts in the Part enum.
Part RightOf(Part left) { return PartFromIndex(PartIndex(left) + 3); }

const LimbJoint kLimbJoints[] = {
    {"hip", Part::kPelvis, Part::kLeftThigh, -1.0},
    {"knee", Part::kLeftThigh, Part::kLeftShank, 1.0},
    {"ankle", Part::kLeftShank, Part::kLeftFoot, -1.0},
    {"shoulder", Part::kChest, Part::kLeftUpperArm, -1.0},
    {"elbow", Part::kLeftUpperArm, Part::kLeftForearm, -1.0},
    {"wrist", Part::kLeftForearm, Part::kLeftHand, -1.0},
};
const char* const kLimbAngleNames[][3] = {
    {"flexion", "adduction", "rotation"},      {"flexion", "adduction", "rotation"},
    {"dorsiflexion", "inversion", "rotation"}, {"flexion", "adduction", "rotation"},
    {"flexion", "adduction", "pronation"},     {"flexion", "adduction", "rotation"}};

}  // namespace

const std::vector<std::string>& JointAngleNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out = {"pelvis_tilt", "pelvis_obliquity", "pelvis_rotation"};
    for (const char* joint : {"lumbar", "thoracic", "neck"}) {
      for (const char* angle : {"flexion", "bending", "rotation"}) {
        out.push_back(std::string(joint) + "_" + angle);
      }
    }
    for (const char* side : {"left_", "right_"}) {
      for (size_t j = 0; j < std::size(kLimbJoints); ++j) {
        for (const char* angle : kLimbAngleNames[j]) {
          out.push_back(std::string(side) + kLimbJoints[j].name + "_" + angle);
        }
      }
    }
    return out;
  }();
  return names;
}

Status MakeAnatomicalFrames(const Skeleton& skeleton, AnatomicalFrames* frames) {
  AnatomicalFrames out;
  for (Eigen::Matrix3d& frame : out.rest) frame.setIdentity();
  auto centre = [&](Part part) { return skeleton.rest_joint_centre(part); };
  MOCAP_RETURN_IF_ERROR(LimbFrame(centre(Part::kLeftThigh) - centre(Part::kRightThigh),
                                  Eigen::Vector3d::UnitY(), "pelvis",
                                  &out.rest[PartIndex(Part::kPelvis)]));
  for (int side = 0; side < 2; ++side) {
    const bool left = side == 0;
    const std::string prefix = left ? "left_" : "right_";
    auto part = [&](Part left_part) { return left ? left_part : RightOf(left_part); };
    const int knee = skeleton.DofIndex(prefix + "knee_flexion");
    const int elbow = skeleton.DofIndex(prefix + "elbow_flexion");
    CHECK_GE(knee, 0);
    CHECK_GE(elbow, 0);
    const Eigen::Vector3d knee_axis = skeleton.dof(knee).axis;
    const Eigen::Vector3d elbow_axis = skeleton.dof(elbow).axis;
    const Part thigh = part(Part::kLeftThigh), shank = part(Part::kLeftShank),
               foot = part(Part::kLeftFoot), upper_arm = part(Part::kLeftUpperArm),
               forearm = part(Part::kLeftForearm), hand = part(Part::kLeftHand);
    Eigen::Matrix3d* f = out.rest.data();
    MOCAP_RETURN_IF_ERROR(
        LimbFrame(knee_axis, centre(thigh) - centre(shank), "thigh", &f[PartIndex(thigh)]));
    MOCAP_RETURN_IF_ERROR(
        LimbFrame(knee_axis, centre(shank) - centre(foot), "shank", &f[PartIndex(shank)]));
    MOCAP_RETURN_IF_ERROR(LimbFrame(elbow_axis, centre(upper_arm) - centre(forearm), "upper arm",
                                    &f[PartIndex(upper_arm)]));
    MOCAP_RETURN_IF_ERROR(
        LimbFrame(elbow_axis, centre(forearm) - centre(hand), "forearm", &f[PartIndex(forearm)]));
    f[PartIndex(foot)] = f[PartIndex(shank)];
    f[PartIndex(hand)] = f[PartIndex(forearm)];
  }
  *frames = out;
  return Status::Ok();
}

Eigen::VectorXd JointAnglesOfPose(const Skeleton& skeleton, const AnatomicalFrames& frames,
                                  const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(skeleton, pose);
  std::array<Eigen::Matrix3d, kNumParts> world;
  for (int p = 0; p < kNumParts; ++p) {
    world[p] = posed.world_from_rest(PartFromIndex(p)).linear() * frames.rest[p];
  }
  auto relative = [&](Part proximal, Part distal) {
    return Eigen::Matrix3d(world[PartIndex(proximal)].transpose() * world[PartIndex(distal)]);
  };
  Eigen::VectorXd out(JointAngleNames().size());
  int k = 0;
  const Eigen::Vector3d pelvis = CardanYZX(world[PartIndex(Part::kPelvis)]);
  for (int i = 0; i < 3; ++i) out[k++] = pelvis[i];
  const std::pair<Part, Part> trunk[] = {
      {Part::kPelvis, Part::kAbdomen}, {Part::kAbdomen, Part::kChest}, {Part::kChest, Part::kHead}};
  for (const auto& [proximal, distal] : trunk) {
    const Eigen::Vector3d a = CardanXZY(relative(proximal, distal));
    for (int i = 0; i < 3; ++i) out[k++] = a[i];
  }
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;  // mirrors ab/adduction and rotation on the right
    for (const LimbJoint& joint : kLimbJoints) {
      const Part proximal =
          side == 0 || joint.left_proximal == Part::kPelvis || joint.left_proximal == Part::kChest
              ? joint.left_proximal
              : RightOf(joint.left_proximal);
      const Part distal = side == 0 ? joint.left_distal : RightOf(joint.left_distal);
      const Eigen::Vector3d a = CardanXZY(relative(proximal, distal));
      out[k++] = joint.flexion_sign * a[0];
      out[k++] = -s * a[1];
      out[k++] = -s * a[2];
    }
  }
  CHECK_EQ(k, out.size());
  return out * kDegreesPerRadian;
}

Status ComputeJointAngleTrack(const Skeleton& skeleton, const std::vector<int>& frames,
                              const std::vector<double>& times, const std::vector<BodyPose>& poses,
                              JointAngleTrack* track) {
  CHECK_EQ(frames.size(), poses.size());
  CHECK_EQ(times.size(), poses.size());
  AnatomicalFrames anatomical;
  MOCAP_RETURN_IF_ERROR(MakeAnatomicalFrames(skeleton, &anatomical));
  JointAngleTrack out;
  out.names = JointAngleNames();
  out.frames = frames;
  out.times = times;
  for (size_t i = 0; i < poses.size(); ++i) {
    Eigen::VectorXd degrees = JointAnglesOfPose(skeleton, anatomical, poses[i]);
    if (!out.degrees.empty()) {
      const Eigen::VectorXd& previous = out.degrees.back();
      for (Eigen::Index c = 0; c < degrees.size(); ++c) {
        degrees[c] += 360.0 * std::round((previous[c] - degrees[c]) / 360.0);
      }
    }
    out.degrees.push_back(std::move(degrees));
    out.pelvis_positions.push_back(poses[i].head<3>());
  }
  *track = std::move(out);
  return Status::Ok();
}

}  // namespace mocap
