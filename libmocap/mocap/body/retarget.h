#pragma once

// Retargeting motion capture (BVH of any skeleton) onto our body (docs/motion.md).
//
// Skeletons differ in their joints, rest poses (T or A), local frames, units and axes, so local
// angles cannot be copied. Instead, per frame, the source's world joint positions give a set of
// world directions — the bones (shoulder -> elbow, hip -> knee, ...), the hips' and shoulders'
// left-right axes, the pelvis's up and the face's forward direction — and our pose is solved so
// that our corresponding directions match them, within our joint limits (damped Gauss-Newton on
// the unit-vector residuals with the analytic PosedSkeleton Jacobians, warm-started from the
// previous frame). The root translation follows the source's pelvis, scaled by the ratio of the
// leg lengths, and the result stands on the floor y = 0.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/motion.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"
#include "mocap/io/bvh.h"

namespace mocap {

// The directions of our body that retargeting matches.
enum class RetargetVector : uint8_t {
  kPelvisLeft = 0,  // right hip -> left hip
  kPelvisUp,        // the pelvis's up direction (perpendicular to the hip axis)
  kTrunk,           // pelvis centre -> base of the neck
  kShoulders,       // right shoulder -> left shoulder
  kHead,            // base of the neck -> centre of the head
  kHeadForward,     // where the face looks (perpendicular to kHead)
  kLeftUpperArm,    // shoulder -> elbow
  kLeftForearm,     // elbow -> wrist
  kLeftHand,        // wrist -> finger base
  kRightUpperArm,
  kRightForearm,
  kRightHand,
  kLeftThigh,  // hip -> knee
  kLeftShank,  // knee -> ankle
  kLeftFoot,   // ankle -> ball of the foot
  kRightThigh,
  kRightShank,
  kRightFoot,
};
constexpr int kNumRetargetVectors = 18;

// "pelvis_left", "pelvis_up", "trunk", "shoulders", "head", "head_forward", "left_upper_arm", ...,
// "right_foot" (limb vectors are named like the part they ride on).
const char* RetargetVectorName(RetargetVector vector);
bool RetargetVectorFromName(const std::string& name, RetargetVector* vector);

// A direction measured on the source skeleton, in one of two forms.
struct SourceVector {
  // From the mean position of the `from` joints to the mean of the `to` joints ...
  std::vector<std::string> from;
  std::vector<std::string> to;
  // ... or, when `joint` is set, the joint's global rotation applied to `axis` (given in the
  // source's rest frame: for a skeleton whose rest is an upright pose this is the anatomical axis,
  // e.g. (0, 0, 1) for where a head faces).
  std::string joint;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();
  // Relative weight in the fit; 0 means the default weight of the target vector.
  double weight = 0;

  bool defined() const { return !joint.empty() || (!from.empty() && !to.empty()); }
};

// How a source skeleton maps onto ours.
struct RetargetMap {
  std::string name;
  // Joint names that identify this skeleton (all present) for auto-detection.
  std::vector<std::string> signature;
  // The source's vertical axis: "y", "z", "-y", "-z", "x", "-x", or "auto" (from the first frame:
  // the axis nearest to feet -> head). The source's left is then +X after the conversion.
  std::string up_axis = "y";
  // Source units per metre applied to the root translation; 0 takes the ratio of our leg length
  // to the source's (which also keeps the feet near the floor for a shorter or taller subject).
  double scale = 0;
  // Joints whose mean is the pelvis centre between the hip joints (usually the two hips).
  std::vector<std::string> root;
  // Indexed by RetargetVector. pelvis_left, trunk, the upper arms, forearms, thighs and shanks are
  // required; the others refine twist and may be left undefined.
  std::array<SourceVector, kNumRetargetVectors> vectors;

  SourceVector& vector(RetargetVector v) { return vectors[static_cast<int>(v)]; }
  const SourceVector& vector(RetargetVector v) const { return vectors[static_cast<int>(v)]; }

  // The required vectors and the root are defined, weights finite and >= 0, up_axis known.
  Status Validate() const;
  // Every joint the map names exists in the skeleton; the message names the first that does not.
  Status CheckSkeleton(const BvhSkeleton& skeleton) const;
};

// The built-in maps: "cc" (CMU clips on the iClone CC skeleton, CC_Base_*), "max" (CMU's
// ASF-derived BVH: Hips, LeftHip, LeftKnee, ...), "mb" (CMU's MotionBuilder-friendly cmu_mb
// skeleton: LeftUpLeg, LeftLeg, ...), "makehuman" (MakeHuman's default 163-bone rig; Z-up) and
// "mocap" (the BVH files this library writes, joints named after our parts).
std::vector<std::string> BuiltinRetargetMapNames();
// A built-in name (optionally prefixed "builtin:") or a YAML file (format in docs/motion.md).
// Errors name the file and the problem.
Status LoadRetargetMap(const std::string& path_or_builtin_name, RetargetMap* map);
// Parses a YAML map from text; `source_name` stands for the file name in messages.
Status ParseRetargetMapYaml(const std::string& text, const std::string& source_name,
                            RetargetMap* map);
// The first built-in map whose signature joints all exist in the skeleton.
Status DetectRetargetMap(const BvhSkeleton& skeleton, RetargetMap* map);

// The most output frames one retargeting produces (over 9 hours at 30 fps).
constexpr int kMaxRetargetFrames = 1000000;

struct RetargetOptions {
  // Output frame rate; <= 0 keeps the source's frames one to one.
  double fps = 30;
  // Retarget only the first max_frames output frames (0 = all): a caller that uses the start of
  // a long clip does not solve the rest. The placement (center_start, floor_feet) then comes
  // from those frames. Independently of it, a clip of more than kMaxRetargetFrames output frames
  // is an error rather than an allocation sized by what a file claims.
  int max_frames = 0;
  // Turn about the vertical so that the subject faces +Z in the first frame.
  bool align_heading = true;
  // Move horizontally so that the first frame's pelvis is above the origin.
  bool center_start = true;
  // Move vertically so that the feet touch the floor y = 0: the 5th percentile over frames of the
  // lowest foot point (so a jump still leaves the floor and a noisy frame does not lift the rest).
  bool floor_feet = true;
  // Gauss-Newton iterations per frame (the first frame gets four times as many).
  int max_iterations = 25;
  // Weight (per radian) of the pull toward the previous frame's pose: resolves what the
  // directions leave open (the twist of a straight limb) without visible lag.
  double smoothness = 0.05;
  // Weight (per radian) of the pull of the twist DoFs toward zero.
  double twist_prior = 0.02;

  // fps finite, max_frames >= 0, iterations >= 1, weights finite and >= 0.
  Status Validate() const;
};

struct RetargetSummary {
  std::string map_name;
  int source_frames = 0;
  double source_fps = 0;
  int frames = 0;
  // Source units -> metres for the root translation (the leg-length ratio or the map's scale), and
  // the source and target leg lengths (hip -> knee -> ankle) it came from.
  double scale = 1;
  double source_leg_length = 0;
  double target_leg_length = 0;
  // Rotation from the source's world to ours (axis conversion, then the heading alignment), and
  // the translation applied after the scale: world = scale * world_from_source * p + offset.
  Eigen::Matrix3d world_from_source = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  // Angle in degrees between each of our vectors and the source's, mean and max over frames (NaN
  // for vectors the map leaves undefined).
  std::array<double, kNumRetargetVectors> mean_error_deg{};
  std::array<double, kNumRetargetVectors> max_error_deg{};
  // Frames where some joint ended at one of its limits.
  int frames_at_limits = 0;
  // Per DoF, the frames where it ended at one of its limits.
  std::array<int, kNumBodyDofs> frames_at_limit_per_dof{};
  double mean_iterations = 0;
  // Frames whose warm-started solve left a bone more than 5 degrees off and were solved again
  // from a neutral start.
  int restarted_frames = 0;

  // One line: map, frames, scale, mean and worst direction error.
  std::string BriefReport() const;
  // One line per vector.
  std::string FullReport() const;
};

// Retargets a BVH motion onto the target skeleton (see the top of this file).
Status RetargetBvh(const BvhSkeleton& source, const BvhMotion& motion, const RetargetMap& map,
                   const Skeleton& target, const RetargetOptions& options, Motion* result,
                   RetargetSummary* summary = nullptr);

struct LoadMotionOptions {
  // Retarget map for .bvh files: "" detects it from the joint names; else a built-in name or a
  // YAML path.
  std::string map;
  RetargetOptions retarget;
};

// A motion from a spec: "builtin:NAME" (builtin_motions.h), a .bvh file (retargeted), or a
// poses .csv file (our own DoFs, read as they are).
Status LoadMotion(const std::string& spec, const Skeleton& target, Motion* motion);
Status LoadMotion(const std::string& spec, const Skeleton& target, const LoadMotionOptions& options,
                  Motion* motion, RetargetSummary* summary = nullptr);

}  // namespace mocap
