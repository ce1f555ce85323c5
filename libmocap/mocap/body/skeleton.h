#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/status.h"

namespace mocap {

// The 16 rigid parts of DESIGN.md §4, in tree order (a parent always comes before its children).
enum class Part : uint8_t {
  kPelvis = 0,
  kAbdomen,
  kChest,
  kHead,
  kLeftUpperArm,
  kLeftForearm,
  kLeftHand,
  kRightUpperArm,
  kRightForearm,
  kRightHand,
  kLeftThigh,
  kLeftShank,
  kLeftFoot,
  kRightThigh,
  kRightShank,
  kRightFoot,
};
constexpr int kNumParts = 16;
constexpr int kNumJointDofs = 30;
constexpr int kNumRootDofs = 6;
constexpr int kNumBodyDofs = kNumRootDofs + kNumJointDofs;  // 36

using BodyPose = Eigen::Matrix<double, kNumBodyDofs, 1>;
using PointJacobian = Eigen::Matrix<double, 3, kNumBodyDofs>;
// (angular, linear) velocity of a rigid motion per unit of a DoF: see PosedSkeleton::DofTwist.
using Twist = Eigen::Matrix<double, 6, 1>;

inline int PartIndex(Part part) { return static_cast<int>(part); }
inline Part PartFromIndex(int index) { return static_cast<Part>(index); }

// "pelvis", "abdomen", "chest", "head", "left_upper_arm", "left_forearm", "left_hand", ...,
// "right_foot".
const char* PartName(Part part);
// False for unknown names.
bool PartFromName(const std::string& name, Part* part);
// The parent part; the pelvis is the root and has none (returns false).
bool ParentPart(Part part, Part* parent);
// Name of the joint that attaches the part to its parent: "root" for the pelvis, then "waist",
// "upper_back", "neck", "left_shoulder", "left_elbow", "left_wrist", ..., "right_ankle".
const char* JointName(Part part);

enum class DofType : uint8_t {
  kTranslation,   // root translation along a world axis (metres)
  kRootRotation,  // one component of the root's rotation vector (radians)
  kHinge,         // rotation about an axis through the part's joint (radians)
};

// One degree of freedom. The fixed layout (index: name) is
//   0-2 root_tx root_ty root_tz (world position of the pelvis joint), 3-5 root_rx root_ry root_rz
//   (rotation vector), 6-7 waist_flexion waist_side_bend, 8 upper_back_twist,
//   9-11 neck_flexion neck_side_bend neck_twist,
//   12-14 left_shoulder_flexion left_shoulder_abduction left_shoulder_twist,
//   15-16 left_elbow_flexion left_elbow_twist, 17 left_wrist_flexion, 18-23 the same on the right,
//   24-26 left_hip_flexion left_hip_abduction left_hip_twist, 27-28 left_knee_flexion
//   left_knee_twist, 29 left_ankle_flexion, 30-35 the same on the right.
// A joint with several hinges rotates by R(a1, q1) R(a2, q2) R(a3, q3) in that DoF order.
struct Dof {
  std::string name;
  DofType type = DofType::kHinge;
  Part part = Part::kPelvis;  // the part whose joint this DoF moves
  // Hinge: unit axis in the rest frame of the skeleton (rest orientations are the identity, so
  // this is also the world axis at rest). Translation / root rotation: the world unit axis.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

// A named point rigidly attached to a part, given in rest coordinates: the 15 evaluation joints of
// DESIGN.md §5 ("head", "neck", "torso", "left_shoulder", ..., "right_ankle") are sites.
struct Site {
  std::string name;
  Part part = Part::kPelvis;
  Eigen::Vector3d rest_position = Eigen::Vector3d::Zero();
};

// The articulated skeleton in its rest pose. Rest orientations of all parts are the identity: a
// part's rest frame is the skeleton frame (+Y up, the subject faces +Z, its left is +X), so the
// world_from_rest transform of a part at pose q maps rest coordinates to world coordinates.
// The rest pose is the pose with every joint DoF zero.
class Skeleton {
 public:
  // The fixed 36-DoF layout with FromJointCentres' axes, limits and sites for a standard adult
  // (about 1.75 m, A-pose, feet on y = 0).
  Skeleton();

  // A skeleton with the standard DoF axes and anatomical limits, built from the rest joint centres
  // (index by PartIndex; the pelvis entry is the root joint centre, between the hips) and the rest
  // centre of the head. Axes follow the limbs' rest directions, so A-pose and T-pose rests both
  // work: flexion swings a limb forward or back, abduction sideways, twist turns about the bone.
  // Signs (d = rest bone direction, joint -> child joint; the hand and foot use the forearm and
  // shank directions, the spine and neck fixed body axes):
  //   waist / neck flexion about +X: bends forward; side bend about +Z: tilts toward the
  //   subject's right; upper_back / neck twist about +Y: turns the face toward the subject's left.
  //   shoulder / hip flexion a = normalised d x (+Z): swings the limb forward (in a T-pose the
  //   shoulder's is horizontal flexion); abduction b = +-(a x d): swings it away from the midline
  //   (mirrored left / right), its limits shifted by the rest's own abduction; twist = d (on both
  //   sides, so twists are not mirror-symmetric). elbow flexion a: the forearm comes forward;
  //   knee flexion -a: the shank bends backward; wrist flexion a: the hand comes forward; ankle
  //   flexion a: dorsiflexion (toes up). A bone within ~12 degrees of +Z uses -X made
  //   perpendicular to d as a; a zero-length bone is taken to point down.
  static Skeleton FromJointCentres(const std::array<Eigen::Vector3d, kNumParts>& joint_centres,
                                   const Eigen::Vector3d& head_centre);

  const std::array<Eigen::Vector3d, kNumParts>& rest_joint_centres() const { return joints_; }
  const Eigen::Vector3d& rest_joint_centre(Part part) const { return joints_[PartIndex(part)]; }
  const std::vector<Dof>& dofs() const { return dofs_; }
  const Dof& dof(int index) const { return dofs_[index]; }
  Dof& mutable_dof(int index) { return dofs_[index]; }
  const std::vector<Site>& sites() const { return sites_; }
  void set_sites(std::vector<Site> sites) { sites_ = std::move(sites); }
  void set_rest_joint_centre(Part part, const Eigen::Vector3d& centre) {
    joints_[PartIndex(part)] = centre;
  }

  // Index of a DoF or site by name, -1 when unknown.
  int DofIndex(const std::string& name) const;
  int SiteIndex(const std::string& name) const;
  // The DoF indices of a part's own joint, in rotation order.
  const std::vector<int>& JointDofs(Part part) const { return joint_dofs_[PartIndex(part)]; }

  // Clamps every DoF into its limits; returns true when nothing had to change.
  bool ClampToLimits(BodyPose* pose) const;
  // True when every DoF is finite and within its limits (with a small tolerance).
  bool WithinLimits(const BodyPose& pose, double tolerance = 1e-9) const;

  // Checks the invariants a loaded skeleton must meet (finite values, unit axes, lower <= upper,
  // 36 DoFs in the fixed layout); the message says what is wrong.
  Status Validate() const;

  // The rest pose (all joint DoFs zero) placed with the pelvis joint at its rest centre.
  BodyPose RestPose() const;

 private:
  void IndexDofs();

  std::array<Eigen::Vector3d, kNumParts> joints_;
  std::vector<Dof> dofs_;
  std::array<std::vector<int>, kNumParts> joint_dofs_;
  std::vector<Site> sites_;
};

// Forward kinematics of one pose, with what the analytic derivatives need (world joint pivots and
// world hinge axes). Compute() allocates nothing, so one object can be reused every iteration.
class PosedSkeleton {
 public:
  void Compute(const Skeleton& skeleton, const BodyPose& pose);

  const Eigen::Isometry3d& world_from_rest(Part part) const {
    return world_from_rest_[PartIndex(part)];
  }
  // World position of a part's joint centre.
  const Eigen::Vector3d& joint_position(Part part) const { return joint_world_[PartIndex(part)]; }
  // World position of a site.
  Eigen::Vector3d SitePosition(const Site& site) const {
    return world_from_rest(site.part) * site.rest_position;
  }

  // d(world_point)/d(pose) for a point rigidly attached to `part`, at its current world position.
  // Columns of DoFs that do not move the part are zero.
  void Jacobian(Part part, const Eigen::Vector3d& world_point, PointJacobian* jacobian) const;
  // The same, adding weight * Jacobian into *jacobian (for linear-blend skinning).
  void AddJacobian(Part part, const Eigen::Vector3d& world_point, double weight,
                   PointJacobian* jacobian) const;

  // The motion a DoF gives every point rigidly attached to a part it moves, as a twist
  // (angular w, linear v): d(world_point)/dq = w x world_point + v (Jacobian columns without
  // the point, so a sum over many points can be formed once: docs/energy.md, "Twists").
  // Translations: (0, axis); root rotation: (J_l e_i, t x J_l e_i); hinges: (axis, c x axis).
  Twist DofTwist(int dof) const;

  // DoF indices that move a part (its chain up to the root), ascending.
  const std::vector<int>& DofsMoving(Part part) const { return dofs_moving_[PartIndex(part)]; }

 private:
  const Skeleton* skeleton_ = nullptr;
  BodyPose pose_ = BodyPose::Zero();
  std::array<Eigen::Isometry3d, kNumParts> world_from_rest_;
  std::array<Eigen::Vector3d, kNumParts> joint_world_;
  std::array<Eigen::Vector3d, kNumBodyDofs> dof_world_axis_;  // hinges only
  Eigen::Matrix3d root_left_jacobian_ = Eigen::Matrix3d::Identity();
  std::array<std::vector<int>, kNumParts> dofs_moving_;
};

}  // namespace mocap
