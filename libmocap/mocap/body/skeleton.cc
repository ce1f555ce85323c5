#include "mocap/body/skeleton.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glog/logging.h>

#include "mocap/core/rotation.h"
#include "mocap/core/text.h"
#include "mocap/io/csv.h"

namespace mocap {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

constexpr const char* kPartNames[kNumParts] = {
    "pelvis",    "abdomen",         "chest",         "head",       "left_upper_arm", "left_forearm",
    "left_hand", "right_upper_arm", "right_forearm", "right_hand", "left_thigh",     "left_shank",
    "left_foot", "right_thigh",     "right_shank",   "right_foot"};

constexpr const char* kJointNames[kNumParts] = {
    "root",       "waist",          "upper_back",  "neck",        "left_shoulder", "left_elbow",
    "left_wrist", "right_shoulder", "right_elbow", "right_wrist", "left_hip",      "left_knee",
    "left_ankle", "right_hip",      "right_knee",  "right_ankle"};

// -1 for the root.
constexpr int kParents[kNumParts] = {-1, 0, 1, 2, 2, 4, 5, 2, 7, 8, 0, 10, 11, 0, 13, 14};

// Suffixes of each joint's DoFs, in rotation order (the fixed layout of skeleton.h).
struct JointLayout {
  int num_dofs;
  const char* suffixes[3];
};
constexpr JointLayout kJointLayouts[kNumParts] = {
    {0, {}},                                 // root: handled separately
    {2, {"flexion", "side_bend", nullptr}},  // waist
    {1, {"twist", nullptr, nullptr}},        // upper_back
    {3, {"flexion", "side_bend", "twist"}},  // neck
    {3, {"flexion", "abduction", "twist"}},  // left_shoulder
    {2, {"flexion", "twist", nullptr}},      // left_elbow
    {1, {"flexion", nullptr, nullptr}},      // left_wrist
    {3, {"flexion", "abduction", "twist"}},  // right_shoulder
    {2, {"flexion", "twist", nullptr}},      // right_elbow
    {1, {"flexion", nullptr, nullptr}},      // right_wrist
    {3, {"flexion", "abduction", "twist"}},  // left_hip
    {2, {"flexion", "twist", nullptr}},      // left_knee
    {1, {"flexion", nullptr, nullptr}},      // left_ankle
    {3, {"flexion", "abduction", "twist"}},  // right_hip
    {2, {"flexion", "twist", nullptr}},      // right_knee
    {1, {"flexion", nullptr, nullptr}},      // right_ankle
};

constexpr const char* kRootDofNames[kNumRootDofs] = {"root_tx", "root_ty", "root_tz",
                                                     "root_rx", "root_ry", "root_rz"};

// The fixed 36-DoF layout with default (identity-ish) axes and no limits on the hinges yet.
std::vector<Dof> LayoutDofs() {
  std::vector<Dof> dofs;
  dofs.reserve(kNumBodyDofs);
  for (int i = 0; i < kNumRootDofs; ++i) {
    Dof dof;
    dof.name = kRootDofNames[i];
    dof.type = i < 3 ? DofType::kTranslation : DofType::kRootRotation;
    dof.part = Part::kPelvis;
    dof.axis = Eigen::Vector3d::Unit(i % 3);
    dofs.push_back(dof);
  }
  for (int p = 1; p < kNumParts; ++p) {
    for (int k = 0; k < kJointLayouts[p].num_dofs; ++k) {
      Dof dof;
      dof.name = std::string(kJointNames[p]) + "_" + kJointLayouts[p].suffixes[k];
      dof.type = DofType::kHinge;
      dof.part = PartFromIndex(p);
      dofs.push_back(dof);
    }
  }
  CHECK_EQ(static_cast<int>(dofs.size()), kNumBodyDofs);
  return dofs;
}

const std::vector<Dof>& ReferenceLayout() {
  static const std::vector<Dof>* layout = new std::vector<Dof>(LayoutDofs());
  return *layout;
}

// A standard adult (about 1.75 m) in an A-pose, feet on the floor y = 0: the default skeleton.
std::array<Eigen::Vector3d, kNumParts> DefaultJointCentres(Eigen::Vector3d* head_centre) {
  std::array<Eigen::Vector3d, kNumParts> j;
  const double s = std::sqrt(0.5);  // arms 45 degrees from the body
  j[PartIndex(Part::kPelvis)] = {0, 0.95, 0};
  j[PartIndex(Part::kAbdomen)] = {0, 1.05, -0.01};
  j[PartIndex(Part::kChest)] = {0, 1.25, -0.01};
  j[PartIndex(Part::kHead)] = {0, 1.50, -0.01};
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;  // the subject's left is +X
    const Eigen::Vector3d shoulder(0.18 * x, 1.42, -0.01);
    const Eigen::Vector3d arm_dir(s * x, -s, 0);
    const Eigen::Vector3d elbow = shoulder + 0.29 * arm_dir;
    const Eigen::Vector3d wrist = elbow + 0.25 * arm_dir;
    const Eigen::Vector3d hip(0.09 * x, 0.93, 0);
    const Eigen::Vector3d knee(0.10 * x, 0.51, 0.005);
    const Eigen::Vector3d ankle(0.105 * x, 0.08, -0.01);
    const Part arm = side == 0 ? Part::kLeftUpperArm : Part::kRightUpperArm;
    const Part leg = side == 0 ? Part::kLeftThigh : Part::kRightThigh;
    j[PartIndex(arm)] = shoulder;
    j[PartIndex(arm) + 1] = elbow;
    j[PartIndex(arm) + 2] = wrist;
    j[PartIndex(leg)] = hip;
    j[PartIndex(leg) + 1] = knee;
    j[PartIndex(leg) + 2] = ankle;
  }
  *head_centre = Eigen::Vector3d(0, 1.63, 0.0);
  return j;
}

// Unit direction from a to b; straight down when the two coincide (a degenerate rest).
Eigen::Vector3d BoneDirection(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double n = d.norm();
  if (!std::isfinite(n)) return d;  // left as it is for Validate to report
  if (n < 1e-9) return Eigen::Vector3d(0, -1, 0);
  return d / n;
}

// Flexion axis of a limb with rest direction d: positive rotation swings the limb forward (+Z).
// d x forward does that (the swing a x d = forward - d (d . forward) has a positive forward
// component); near a forward-pointing bone it is ill-conditioned, so fall back to -X made
// perpendicular to d (the flexion axis of a hanging limb).
Eigen::Vector3d ForwardFlexionAxis(const Eigen::Vector3d& d) {
  const Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d c = d.cross(forward);
  if (c.norm() > 0.2) return c.normalized();
  const Eigen::Vector3d lateral = -Eigen::Vector3d::UnitX();
  return (lateral - d * d.dot(lateral)).normalized();
}

void SetHinge(Skeleton* s, const std::string& name, const Eigen::Vector3d& axis, double lower,
              double upper) {
  const int index = s->DofIndex(name);
  CHECK_GE(index, 0) << name;
  Dof& dof = s->mutable_dof(index);
  dof.axis = axis;
  dof.lower = lower;
  dof.upper = upper;
}

// Rest abduction of a limb in the frontal plane: 0 hanging down, 90 degrees in a T-pose.
double RestAbduction(const Eigen::Vector3d& d, double side) {
  return std::atan2(side * d.x(), -d.y());
}

// Axes, limits and sites from the rest joint centres (all set through the public API).
void Configure(const std::array<Eigen::Vector3d, kNumParts>& joints,
               const Eigen::Vector3d& head_centre, Skeleton* s) {
  for (int p = 0; p < kNumParts; ++p) s->set_rest_joint_centre(PartFromIndex(p), joints[p]);
  auto joint = [&](Part part) { return joints[PartIndex(part)]; };

  // Spine and neck: fixed body axes. Flexion about +X bends forward (+Y turns to +Z), side bend
  // about +Z tilts toward the subject's right, twist about +Y turns the face toward its left.
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(),
                        ez = Eigen::Vector3d::UnitZ();
  SetHinge(s, "waist_flexion", ex, -30 * kDeg, 90 * kDeg);
  SetHinge(s, "waist_side_bend", ez, -35 * kDeg, 35 * kDeg);
  SetHinge(s, "upper_back_twist", ey, -45 * kDeg, 45 * kDeg);
  SetHinge(s, "neck_flexion", ex, -60 * kDeg, 70 * kDeg);
  SetHinge(s, "neck_side_bend", ez, -45 * kDeg, 45 * kDeg);
  SetHinge(s, "neck_twist", ey, -80 * kDeg, 80 * kDeg);

  for (int side_index = 0; side_index < 2; ++side_index) {
    const bool left = side_index == 0;
    const double side = left ? 1.0 : -1.0;  // +1 where the midline-outward direction is +X
    const std::string prefix = left ? "left_" : "right_";
    const Part upper_arm = left ? Part::kLeftUpperArm : Part::kRightUpperArm;
    const Part forearm = left ? Part::kLeftForearm : Part::kRightForearm;
    const Part hand = left ? Part::kLeftHand : Part::kRightHand;
    const Part thigh = left ? Part::kLeftThigh : Part::kRightThigh;
    const Part shank = left ? Part::kLeftShank : Part::kRightShank;
    const Part foot = left ? Part::kLeftFoot : Part::kRightFoot;

    // Shoulder and hip: flexion a (forward swing), abduction b = side * (a x d) (outward swing:
    // on the left a rotation about +Z-ish, mirrored on the right), twist d.
    auto ball_joint = [&](const std::string& name, const Eigen::Vector3d& d, double flex_lo,
                          double flex_hi, double abd_lo, double abd_hi, double twist) {
      const Eigen::Vector3d a = ForwardFlexionAxis(d);
      const Eigen::Vector3d b = side * a.cross(d).normalized();
      // Abduction limits are anatomical (from a hanging limb), so shift them by the rest's own.
      const double rest = RestAbduction(d, side);
      SetHinge(s, prefix + name + "_flexion", a, flex_lo, flex_hi);
      SetHinge(s, prefix + name + "_abduction", b, abd_lo - rest, abd_hi - rest);
      SetHinge(s, prefix + name + "_twist", d, -twist, twist);
    };
    const Eigen::Vector3d upper_arm_d = BoneDirection(joint(upper_arm), joint(forearm));
    const Eigen::Vector3d forearm_d = BoneDirection(joint(forearm), joint(hand));
    const Eigen::Vector3d thigh_d = BoneDirection(joint(thigh), joint(shank));
    const Eigen::Vector3d shank_d = BoneDirection(joint(shank), joint(foot));

    ball_joint("shoulder", upper_arm_d, -90 * kDeg, 180 * kDeg, -40 * kDeg, 180 * kDeg, 90 * kDeg);
    // Elbow: positive flexion brings the forearm forward (the anatomical sense for a hanging
    // arm); twist is pronation / supination, kept small: retargeting settles better with it,
    // though real forearms reach about +-80 degrees.
    SetHinge(s, prefix + "elbow_flexion", ForwardFlexionAxis(forearm_d), 0, 150 * kDeg);
    SetHinge(s, prefix + "elbow_twist", forearm_d, -45 * kDeg, 45 * kDeg);
    // Wrist: the hand continues the forearm; positive flexion swings it forward.
    SetHinge(s, prefix + "wrist_flexion", ForwardFlexionAxis(forearm_d), -70 * kDeg, 80 * kDeg);

    ball_joint("hip", thigh_d, -30 * kDeg, 130 * kDeg, -35 * kDeg, 60 * kDeg, 45 * kDeg);
    // Knee: positive flexion bends the shank backward (the anatomical sense).
    SetHinge(s, prefix + "knee_flexion", -ForwardFlexionAxis(shank_d), 0, 150 * kDeg);
    SetHinge(s, prefix + "knee_twist", shank_d, -20 * kDeg, 20 * kDeg);
    // Ankle: positive flexion is dorsiflexion (toes up), negative plantar flexion.
    SetHinge(s, prefix + "ankle_flexion", ForwardFlexionAxis(shank_d), -50 * kDeg, 30 * kDeg);
  }

  // The 15 evaluation joints of DESIGN.md §5; each at the joint centre of the part it rides on.
  std::vector<Site> sites;
  sites.reserve(15);
  sites.push_back({"head", Part::kHead, head_centre});
  sites.push_back({"neck", Part::kHead, joint(Part::kHead)});
  sites.push_back({"torso", Part::kChest, joint(Part::kChest)});
  const std::pair<const char*, Part> limb_sites[] = {
      {"shoulder", Part::kLeftUpperArm}, {"elbow", Part::kLeftForearm}, {"wrist", Part::kLeftHand},
      {"hip", Part::kLeftThigh},         {"knee", Part::kLeftShank},    {"ankle", Part::kLeftFoot}};
  for (const auto& [name, left_part] : limb_sites) {
    // Right parts sit 3 after their left counterparts in the enum.
    const Part right_part = PartFromIndex(PartIndex(left_part) + 3);
    sites.push_back({std::string("left_") + name, left_part, joint(left_part)});
    sites.push_back({std::string("right_") + name, right_part, joint(right_part)});
  }
  s->set_sites(std::move(sites));
}

bool IsUnit(const Eigen::Vector3d& v) { return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-6; }

std::string VectorString(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

}  // namespace

const char* PartName(Part part) {
  const int index = PartIndex(part);
  return index >= 0 && index < kNumParts ? kPartNames[index] : "unknown";
}

bool PartFromName(const std::string& name, Part* part) {
  for (int p = 0; p < kNumParts; ++p) {
    if (name == kPartNames[p]) {
      *part = PartFromIndex(p);
      return true;
    }
  }
  return false;
}

bool ParentPart(Part part, Part* parent) {
  const int index = PartIndex(part);
  if (index <= 0 || index >= kNumParts) return false;
  *parent = PartFromIndex(kParents[index]);
  return true;
}

const char* JointName(Part part) {
  const int index = PartIndex(part);
  return index >= 0 && index < kNumParts ? kJointNames[index] : "unknown";
}

Skeleton::Skeleton() : dofs_(ReferenceLayout()) {
  IndexDofs();
  Eigen::Vector3d head_centre;
  const auto joints = DefaultJointCentres(&head_centre);
  Configure(joints, head_centre, this);
}

Skeleton Skeleton::FromJointCentres(const std::array<Eigen::Vector3d, kNumParts>& joint_centres,
                                    const Eigen::Vector3d& head_centre) {
  Skeleton skeleton;
  Configure(joint_centres, head_centre, &skeleton);
  return skeleton;
}

void Skeleton::IndexDofs() {
  for (auto& list : joint_dofs_) list.clear();
  for (int i = 0; i < static_cast<int>(dofs_.size()); ++i) {
    const int p = PartIndex(dofs_[i].part);
    if (p >= 0 && p < kNumParts) joint_dofs_[p].push_back(i);
  }
}

int Skeleton::DofIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(dofs_.size()); ++i) {
    if (dofs_[i].name == name) return i;
  }
  return -1;
}

int Skeleton::SiteIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(sites_.size()); ++i) {
    if (sites_[i].name == name) return i;
  }
  return -1;
}

bool Skeleton::ClampToLimits(BodyPose* pose) const {
  bool unchanged = true;
  for (int i = 0; i < kNumBodyDofs; ++i) {
    double& q = (*pose)[i];
    if (!std::isfinite(q)) {
      // Nothing sensible to clamp a NaN to; the caller sees the false.
      unchanged = false;
      continue;
    }
    const double clamped = std::min(std::max(q, dofs_[i].lower), dofs_[i].upper);
    if (clamped != q) {
      q = clamped;
      unchanged = false;
    }
  }
  return unchanged;
}

bool Skeleton::WithinLimits(const BodyPose& pose, double tolerance) const {
  for (int i = 0; i < kNumBodyDofs; ++i) {
    const double q = pose[i];
    if (!std::isfinite(q)) return false;
    if (q < dofs_[i].lower - tolerance || q > dofs_[i].upper + tolerance) return false;
  }
  return true;
}

Status Skeleton::Validate() const {
  const std::vector<Dof>& reference = ReferenceLayout();
  if (dofs_.size() != reference.size()) {
    return Status::Error("skeleton has " + std::to_string(dofs_.size()) + " DoFs, expected " +
                         std::to_string(kNumBodyDofs));
  }
  for (int p = 0; p < kNumParts; ++p) {
    if (!joints_[p].allFinite()) {
      return Status::Error(std::string("joint centre of ") + kPartNames[p] +
                           " is not finite: " + VectorString(joints_[p]));
    }
  }
  for (int i = 0; i < kNumBodyDofs; ++i) {
    const Dof& dof = dofs_[i];
    const Dof& ref = reference[i];
    const std::string where = "DoF " + std::to_string(i) + " (" + ref.name + ")";
    if (dof.name != ref.name) {
      return Status::Error(where + " is named " + Excerpt(dof.name));
    }
    if (dof.type != ref.type) return Status::Error(where + " has the wrong type");
    if (dof.part != ref.part) return Status::Error(where + " is attached to the wrong part");
    if (!IsUnit(dof.axis)) {
      return Status::Error(where + " axis " + VectorString(dof.axis) + " is not a unit vector");
    }
    if (dof.type != DofType::kHinge && dof.axis != ref.axis) {
      return Status::Error(where + " axis must be " + VectorString(ref.axis));
    }
    if (std::isnan(dof.lower) || std::isnan(dof.upper)) {
      return Status::Error(where + " has a NaN limit");
    }
    if (dof.lower > dof.upper) {
      return Status::Error(where + " has lower limit " + FormatDouble(dof.lower) +
                           " above upper limit " + FormatDouble(dof.upper));
    }
  }
  for (size_t i = 0; i < sites_.size(); ++i) {
    const Site& site = sites_[i];
    for (size_t k = 0; k < i; ++k) {
      if (sites_[k].name == site.name)
        return Status::Error("site " + Excerpt(site.name) + " appears twice");
    }
    if (PartIndex(site.part) >= kNumParts) {
      return Status::Error("site " + Excerpt(site.name) + " is on unknown part " +
                           std::to_string(PartIndex(site.part)));
    }
    if (!site.rest_position.allFinite()) {
      return Status::Error("site " + Excerpt(site.name) + " has a non-finite position");
    }
  }
  return Status::Ok();
}

BodyPose Skeleton::RestPose() const {
  BodyPose pose = BodyPose::Zero();
  pose.head<3>() = joints_[PartIndex(Part::kPelvis)];
  return pose;
}

// ---------------------------------------------------------------------------------------------

void PosedSkeleton::Compute(const Skeleton& skeleton, const BodyPose& pose) {
  CHECK_EQ(static_cast<int>(skeleton.dofs().size()), kNumBodyDofs);
  skeleton_ = &skeleton;
  pose_ = pose;
  if (dofs_moving_[0].empty()) {
    // The layout is fixed, so the chains are the same for every skeleton: build them once.
    for (int p = 0; p < kNumParts; ++p) {
      std::vector<int>& list = dofs_moving_[p];
      list.reserve(kNumBodyDofs);
      for (int i = 0; i < kNumRootDofs; ++i) list.push_back(i);
      for (int q = p; q > 0; q = kParents[q]) {
        for (int index : skeleton.JointDofs(PartFromIndex(q))) list.push_back(index);
      }
      std::sort(list.begin(), list.end());
    }
  }

  const Eigen::Vector3d t = pose.head<3>();
  const Eigen::Vector3d w = pose.segment<3>(3);
  const Eigen::Matrix3d root_rotation = RotationFromVector(w);
  root_left_jacobian_ = SO3LeftJacobian(w);
  Eigen::Isometry3d& root = world_from_rest_[0];
  root.linear() = root_rotation;
  root.translation() = t - root_rotation * skeleton.rest_joint_centre(Part::kPelvis);
  root.makeAffine();
  joint_world_[0] = t;

  for (int p = 1; p < kNumParts; ++p) {
    const Eigen::Isometry3d& parent = world_from_rest_[kParents[p]];
    const Eigen::Vector3d& centre = skeleton.rest_joint_centres()[p];
    joint_world_[p] = parent * centre;
    Eigen::Matrix3d linear = parent.linear();
    for (int index : skeleton.JointDofs(PartFromIndex(p))) {
      const Dof& dof = skeleton.dof(index);
      dof_world_axis_[index] = linear * dof.axis;
      linear = linear * Eigen::AngleAxisd(pose[index], dof.axis).toRotationMatrix();
    }
    Eigen::Isometry3d& transform = world_from_rest_[p];
    transform.linear() = linear;
    transform.translation() = joint_world_[p] - linear * centre;
    transform.makeAffine();
  }
}

void PosedSkeleton::Jacobian(Part part, const Eigen::Vector3d& world_point,
                             PointJacobian* jacobian) const {
  jacobian->setZero();
  AddJacobian(part, world_point, 1.0, jacobian);
}

void PosedSkeleton::AddJacobian(Part part, const Eigen::Vector3d& world_point, double weight,
                                PointJacobian* jacobian) const {
  CHECK(skeleton_ != nullptr) << "PosedSkeleton::Compute() was not called";
  PointJacobian& j = *jacobian;
  j.block<3, 3>(0, 0).diagonal().array() += weight;
  // x = t + R(w) y with y independent of w: dx/dw = -Skew(x - t) J_l(w).
  j.block<3, 3>(0, 3).noalias() -=
      weight * Skew(world_point - joint_world_[0]) * root_left_jacobian_;
  for (int p = PartIndex(part); p > 0; p = kParents[p]) {
    const Eigen::Vector3d lever = world_point - joint_world_[p];
    for (int index : skeleton_->JointDofs(PartFromIndex(p))) {
      j.col(index) += weight * dof_world_axis_[index].cross(lever);
    }
  }
}

Twist PosedSkeleton::DofTwist(int dof) const {
  CHECK(skeleton_ != nullptr) << "PosedSkeleton::Compute() was not called";
  CHECK(dof >= 0 && dof < kNumBodyDofs) << dof;
  Twist twist;
  if (dof < 3) {
    twist << Eigen::Vector3d::Zero(), Eigen::Vector3d::Unit(dof);
  } else if (dof < kNumRootDofs) {
    // dx/dw_i = -Skew(x - t) J_l e_i = w_i x (x - t) with w_i = J_l e_i.
    const Eigen::Vector3d angular = root_left_jacobian_.col(dof - 3);
    twist << angular, joint_world_[0].cross(angular);
  } else {
    const Eigen::Vector3d& angular = dof_world_axis_[dof];
    twist << angular, joint_world_[PartIndex(skeleton_->dof(dof).part)].cross(angular);
  }
  return twist;
}

}  // namespace mocap
