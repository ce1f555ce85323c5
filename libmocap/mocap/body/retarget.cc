#include "mocap/body/retarget.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>
#include <Eigen/Cholesky>

#include "mocap/body/builtin_motions.h"
#include "mocap/core/rotation.h"
#include "mocap/core/text.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

constexpr const char* kVectorNames[kNumRetargetVectors] = {
    "pelvis_left",   "pelvis_up",      "trunk",        "shoulders",  "head",
    "head_forward",  "left_upper_arm", "left_forearm", "left_hand",  "right_upper_arm",
    "right_forearm", "right_hand",     "left_thigh",   "left_shank", "left_foot",
    "right_thigh",   "right_shank",    "right_foot"};

// Default weights: the bones that carry the pose count fully; the axes that only set twist, and
// the short, noisy hands and feet, less.
constexpr double kDefaultWeights[kNumRetargetVectors] = {
    1.0, 0.7, 1.0, 0.5, 0.7, 0.3, 1.0, 1.0, 0.3, 1.0, 1.0, 0.3, 1.0, 1.0, 0.5, 1.0, 1.0, 0.5};

// pelvis_up is measured perpendicular to pelvis_left, head_forward perpendicular to head.
int OrthogonalPartner(int v) {
  if (v == static_cast<int>(RetargetVector::kPelvisUp))
    return static_cast<int>(RetargetVector::kPelvisLeft);
  if (v == static_cast<int>(RetargetVector::kHeadForward))
    return static_cast<int>(RetargetVector::kHead);
  return -1;
}

constexpr RetargetVector kRequired[] = {
    RetargetVector::kPelvisLeft,  RetargetVector::kTrunk,         RetargetVector::kLeftUpperArm,
    RetargetVector::kLeftForearm, RetargetVector::kRightUpperArm, RetargetVector::kRightForearm,
    RetargetVector::kLeftThigh,   RetargetVector::kLeftShank,     RetargetVector::kRightThigh,
    RetargetVector::kRightShank};

// The built-in maps, in the YAML form a user would write (docs/motion.md). Detection tries them
// in this order.
struct BuiltinMap {
  const char* name;
  const char* yaml;
};
const BuiltinMap kBuiltinMaps[] = {
    {"mocap", R"(
name: mocap
signature: [pelvis, abdomen, chest, head, left_upper_arm, left_forearm, left_thigh, left_shank]
up_axis: y
root: [left_thigh, right_thigh]
vectors:
  pelvis_left: {from: right_thigh, to: left_thigh}
  pelvis_up: {joint: pelvis, axis: [0, 1, 0]}
  trunk: {from: pelvis, to: head}
  shoulders: {from: right_upper_arm, to: left_upper_arm}
  head: {from: head, to: head_end}
  head_forward: {joint: head, axis: [0, 0, 1]}
  left_upper_arm: {from: left_upper_arm, to: left_forearm}
  left_forearm: {from: left_forearm, to: left_hand}
  left_hand: {from: left_hand, to: left_hand_end}
  right_upper_arm: {from: right_upper_arm, to: right_forearm}
  right_forearm: {from: right_forearm, to: right_hand}
  right_hand: {from: right_hand, to: right_hand_end}
  left_thigh: {from: left_thigh, to: left_shank}
  left_shank: {from: left_shank, to: left_foot}
  left_foot: {joint: left_foot, axis: [0, -0.2079117, 0.9781476]}
  right_thigh: {from: right_thigh, to: right_shank}
  right_shank: {from: right_shank, to: right_foot}
  right_foot: {joint: right_foot, axis: [0, -0.2079117, 0.9781476]}
)"},
    {"cc", R"(
name: cc
signature: [CC_Base_Hip, CC_Base_Pelvis, CC_Base_L_Thigh, CC_Base_L_Calf, CC_Base_L_Upperarm,
            CC_Base_L_Forearm]
up_axis: y
root: [CC_Base_L_Thigh, CC_Base_R_Thigh]
vectors:
  pelvis_left: {from: CC_Base_R_Thigh, to: CC_Base_L_Thigh}
  pelvis_up: {joint: CC_Base_Pelvis, axis: [0, 1, 0]}
  trunk: {from: CC_Base_Hip, to: CC_Base_NeckTwist01}
  shoulders: {from: CC_Base_R_Upperarm, to: CC_Base_L_Upperarm}
  head: {joint: CC_Base_Head, axis: [0, 1, 0]}
  head_forward: {joint: CC_Base_Head, axis: [0, 0, 1]}
  left_upper_arm: {from: CC_Base_L_Upperarm, to: CC_Base_L_Forearm}
  left_forearm: {from: CC_Base_L_Forearm, to: CC_Base_L_Hand}
  left_hand: {from: CC_Base_L_Hand, to: CC_Base_L_Mid1}
  right_upper_arm: {from: CC_Base_R_Upperarm, to: CC_Base_R_Forearm}
  right_forearm: {from: CC_Base_R_Forearm, to: CC_Base_R_Hand}
  right_hand: {from: CC_Base_R_Hand, to: CC_Base_R_Mid1}
  left_thigh: {from: CC_Base_L_Thigh, to: CC_Base_L_Calf}
  left_shank: {from: CC_Base_L_Calf, to: CC_Base_L_Foot}
  left_foot: {from: CC_Base_L_Foot, to: CC_Base_L_ToeBase}
  right_thigh: {from: CC_Base_R_Thigh, to: CC_Base_R_Calf}
  right_shank: {from: CC_Base_R_Calf, to: CC_Base_R_Foot}
  right_foot: {from: CC_Base_R_Foot, to: CC_Base_R_ToeBase}
)"},
    {"max", R"(
name: max
signature: [Hips, LHipJoint, LeftHip, LeftKnee, LeftAnkle, LeftShoulder, LeftElbow, LeftWrist, Neck]
up_axis: y
root: [LeftHip, RightHip]
vectors:
  pelvis_left: {from: RightHip, to: LeftHip}
  pelvis_up: {joint: Hips, axis: [0, 1, 0]}
  trunk: {from: Hips, to: Neck}
  shoulders: {from: RightShoulder, to: LeftShoulder}
  head: {from: Neck, to: Head_end}
  head_forward: {joint: Head, axis: [0, 0, 1]}
  left_upper_arm: {from: LeftShoulder, to: LeftElbow}
  left_forearm: {from: LeftElbow, to: LeftWrist}
  left_hand: {from: LeftWrist, to: LFingers}
  right_upper_arm: {from: RightShoulder, to: RightElbow}
  right_forearm: {from: RightElbow, to: RightWrist}
  right_hand: {from: RightWrist, to: RFingers}
  left_thigh: {from: LeftHip, to: LeftKnee}
  left_shank: {from: LeftKnee, to: LeftAnkle}
  left_foot: {from: LeftAnkle, to: LeftToe}
  right_thigh: {from: RightHip, to: RightKnee}
  right_shank: {from: RightKnee, to: RightAnkle}
  right_foot: {from: RightAnkle, to: RightToe}
)"},
    {"mb", R"(
name: mb
signature: [Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftArm, LeftForeArm, LeftHand, Neck1]
up_axis: y
root: [LeftUpLeg, RightUpLeg]
vectors:
  pelvis_left: {from: RightUpLeg, to: LeftUpLeg}
  pelvis_up: {joint: Hips, axis: [0, 1, 0]}
  trunk: {from: Hips, to: Neck1}
  shoulders: {from: RightArm, to: LeftArm}
  head: {from: Neck1, to: Head_end}
  head_forward: {joint: Head, axis: [0, 0, 1]}
  left_upper_arm: {from: LeftArm, to: LeftForeArm}
  left_forearm: {from: LeftForeArm, to: LeftHand}
  left_hand: {from: LeftHand, to: LeftHandIndex1}
  right_upper_arm: {from: RightArm, to: RightForeArm}
  right_forearm: {from: RightForeArm, to: RightHand}
  right_hand: {from: RightHand, to: RightHandIndex1}
  left_thigh: {from: LeftUpLeg, to: LeftLeg}
  left_shank: {from: LeftLeg, to: LeftFoot}
  left_foot: {from: LeftFoot, to: LeftToeBase}
  right_thigh: {from: RightUpLeg, to: RightLeg}
  right_shank: {from: RightLeg, to: RightFoot}
  right_foot: {from: RightFoot, to: RightToeBase}
)"},
    {"makehuman", R"(
name: makehuman
signature: [root, upperleg01.L, lowerleg01.L, foot.L, upperarm01.L, lowerarm01.L, wrist.L, neck01,
            head]
up_axis: z
root: [upperleg01.L, upperleg01.R]
vectors:
  pelvis_left: {from: upperleg01.R, to: upperleg01.L}
  pelvis_up: {joint: root, axis: [0, 0, 1]}
  trunk: {from: [upperleg01.L, upperleg01.R], to: neck01}
  shoulders: {from: upperarm01.R, to: upperarm01.L}
  head: {joint: head, axis: [0, 0, 1]}
  head_forward: {joint: head, axis: [0, -1, 0]}
  left_upper_arm: {from: upperarm01.L, to: lowerarm01.L}
  left_forearm: {from: lowerarm01.L, to: wrist.L}
  left_hand: {from: wrist.L, to: finger3-1.L}
  right_upper_arm: {from: upperarm01.R, to: lowerarm01.R}
  right_forearm: {from: lowerarm01.R, to: wrist.R}
  right_hand: {from: wrist.R, to: finger3-1.R}
  left_thigh: {from: upperleg01.L, to: lowerleg01.L}
  left_shank: {from: lowerleg01.L, to: foot.L}
  left_foot: {from: foot.L, to: toe3-1.L}
  right_thigh: {from: upperleg01.R, to: lowerleg01.R}
  right_shank: {from: lowerleg01.R, to: foot.R}
  right_foot: {from: foot.R, to: toe3-1.R}
)"},
};

// ----------------------------------------------------------------------------------------------
// YAML

class YamlParser {
 public:
  explicit YamlParser(std::string file) : file_(std::move(file)) {}

  Status Error(const YAML::Node& node, const std::string& key, const std::string& message) const {
    std::string where = file_;
    if (node.IsDefined() && !node.Mark().is_null())
      where += ":" + std::to_string(node.Mark().line + 1);
    return Status::Error(where + ": " + key + ": " + message);
  }

  static std::string Describe(const YAML::Node& node) {
    if (!node.IsDefined() || node.IsNull()) return "nothing";
    if (node.IsSequence()) return "a list";
    if (node.IsMap()) return "a map";
    return Excerpt(node.Scalar());
  }

  Status Number(const YAML::Node& node, const std::string& key, double* value) const {
    if (!node.IsScalar()) return Error(node, key, "expected a number, found " + Describe(node));
    std::string text = node.Scalar();
    if (!text.empty() && text.front() == '+') text.erase(0, 1);
    double parsed = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
    if (error != std::errc() || end != text.data() + text.size() || text.empty() ||
        !std::isfinite(parsed)) {
      return Error(node, key, "expected a finite number, found " + Describe(node));
    }
    *value = parsed;
    return Status::Ok();
  }

  Status String(const YAML::Node& node, const std::string& key, std::string* value) const {
    if (!node.IsScalar() || node.Scalar().empty()) {
      return Error(node, key, "expected a name, found " + Describe(node));
    }
    *value = node.Scalar();
    return Status::Ok();
  }

  // A name or a list of names.
  Status Names(const YAML::Node& node, const std::string& key,
               std::vector<std::string>* names) const {
    names->clear();
    if (node.IsScalar()) {
      names->emplace_back();
      return String(node, key, &names->back());
    }
    if (!node.IsSequence() || node.size() == 0) {
      return Error(node, key, "expected a joint name or a list of names, found " + Describe(node));
    }
    for (size_t i = 0; i < node.size(); ++i) {
      names->emplace_back();
      MOCAP_RETURN_IF_ERROR(String(node[i], key + "[" + std::to_string(i) + "]", &names->back()));
    }
    return Status::Ok();
  }

  Status Vector3(const YAML::Node& node, const std::string& key, Eigen::Vector3d* v) const {
    if (!node.IsSequence() || node.size() != 3) {
      return Error(node, key, "expected [x, y, z], found " + Describe(node));
    }
    for (int k = 0; k < 3; ++k) MOCAP_RETURN_IF_ERROR(Number(node[k], key, &(*v)[k]));
    if (v->norm() < 1e-9) return Error(node, key, "the axis is zero");
    v->normalize();
    return Status::Ok();
  }

  Status Parse(const YAML::Node& root, RetargetMap* map) const {
    if (!root.IsMap()) return Error(root, "map", "expected a YAML map, found " + Describe(root));
    RetargetMap result;
    for (const auto& item : root) {
      const std::string key = item.first.Scalar();
      const YAML::Node& value = item.second;
      if (key == "name") {
        MOCAP_RETURN_IF_ERROR(String(value, key, &result.name));
      } else if (key == "signature") {
        MOCAP_RETURN_IF_ERROR(Names(value, key, &result.signature));
      } else if (key == "up_axis") {
        MOCAP_RETURN_IF_ERROR(String(value, key, &result.up_axis));
      } else if (key == "scale") {
        MOCAP_RETURN_IF_ERROR(Number(value, key, &result.scale));
      } else if (key == "root") {
        MOCAP_RETURN_IF_ERROR(Names(value, key, &result.root));
      } else if (key == "vectors") {
        if (!value.IsMap()) return Error(value, key, "expected a map, found " + Describe(value));
        for (const auto& entry : value) {
          const std::string name = entry.first.Scalar();
          RetargetVector which;
          if (!RetargetVectorFromName(name, &which)) {
            return Error(entry.first, key + "." + NameOrExcerpt(name),
                         "unknown vector (expected one of pelvis_left, "
                         "pelvis_up, trunk, ..., right_foot)");
          }
          MOCAP_RETURN_IF_ERROR(ParseVector(entry.second, key + "." + name, &result.vector(which)));
        }
      } else {
        return Error(item.first, NameOrExcerpt(key), "unknown key");
      }
    }
    MOCAP_RETURN_IF_ERROR(result.Validate().WithContext(file_));
    *map = std::move(result);
    return Status::Ok();
  }

 private:
  Status ParseVector(const YAML::Node& node, const std::string& key, SourceVector* vector) const {
    if (!node.IsMap()) return Error(node, key, "expected a map, found " + Describe(node));
    SourceVector result;
    bool have_axis = false;
    for (const auto& item : node) {
      const std::string field = item.first.Scalar();
      const std::string path = key + "." + NameOrExcerpt(field);
      if (field == "from") {
        MOCAP_RETURN_IF_ERROR(Names(item.second, path, &result.from));
      } else if (field == "to") {
        MOCAP_RETURN_IF_ERROR(Names(item.second, path, &result.to));
      } else if (field == "joint") {
        MOCAP_RETURN_IF_ERROR(String(item.second, path, &result.joint));
      } else if (field == "axis") {
        MOCAP_RETURN_IF_ERROR(Vector3(item.second, path, &result.axis));
        have_axis = true;
      } else if (field == "weight") {
        MOCAP_RETURN_IF_ERROR(Number(item.second, path, &result.weight));
        if (result.weight < 0) return Error(item.second, path, "must not be negative");
      } else {
        return Error(item.first, path, "unknown key (expected from, to, joint, axis, weight)");
      }
    }
    const bool pair = !result.from.empty() || !result.to.empty();
    if (pair && !result.joint.empty())
      return Error(node, key, "give either from/to or joint/axis, not both");
    if (pair && (result.from.empty() || result.to.empty()))
      return Error(node, key, "needs both from and to");
    if (!pair && result.joint.empty()) return Error(node, key, "needs from/to or joint/axis");
    if (!result.joint.empty() && !have_axis) return Error(node, key, "joint needs an axis");
    *vector = std::move(result);
    return Status::Ok();
  }

  std::string file_;
};

// ----------------------------------------------------------------------------------------------
// The map compiled against one source skeleton: joint indices.

struct CompiledVector {
  bool defined = false;
  std::vector<int> from, to;
  int joint = -1;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();
  double weight = 0;
};

struct CompiledMap {
  std::array<CompiledVector, kNumRetargetVectors> vectors;
  std::vector<int> root;
};

CompiledMap Compile(const RetargetMap& map, const BvhSkeleton& skeleton) {
  CompiledMap compiled;
  auto indices = [&](const std::vector<std::string>& names) {
    std::vector<int> result;
    for (const std::string& name : names) result.push_back(skeleton.FindJoint(name));
    return result;
  };
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    const SourceVector& source = map.vectors[v];
    CompiledVector& out = compiled.vectors[v];
    out.defined = source.defined();
    out.from = indices(source.from);
    out.to = indices(source.to);
    out.joint = source.joint.empty() ? -1 : skeleton.FindJoint(source.joint);
    out.axis = source.axis.normalized();
    out.weight = source.weight > 0 ? source.weight : kDefaultWeights[v];
  }
  compiled.root = indices(map.root);
  return compiled;
}

// One source frame measured in our world: unit directions (valid flags) and the pelvis centre.
struct SourceSample {
  std::array<Eigen::Vector3d, kNumRetargetVectors> direction;
  std::array<bool, kNumRetargetVectors> valid{};
  Eigen::Vector3d root = Eigen::Vector3d::Zero();  // source units, rotated into our axes
};

Eigen::Vector3d MeanPosition(const std::vector<Eigen::Isometry3d>& world,
                             const std::vector<int>& joints) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j : joints) sum += world[j].translation();
  return sum / static_cast<double>(joints.size());
}

// Raw (unnormalised, unrotated) vectors of one frame.
void MeasureFrame(const BvhSkeleton& skeleton, const CompiledMap& map,
                  const Eigen::Ref<const Eigen::VectorXd>& frame,
                  std::vector<Eigen::Isometry3d>* world, SourceSample* sample) {
  BvhForwardKinematics(skeleton, frame, world);
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    const CompiledVector& c = map.vectors[v];
    sample->valid[v] = false;
    if (!c.defined) continue;
    Eigen::Vector3d d;
    if (c.joint >= 0) {
      d = (*world)[c.joint].linear() * c.axis;
    } else {
      d = MeanPosition(*world, c.to) - MeanPosition(*world, c.from);
    }
    sample->direction[v] = d;
    sample->valid[v] = d.allFinite() && d.norm() > 1e-12;
  }
  sample->root = MeanPosition(*world, map.root);
}

// Normalises, rotates into our world and orthogonalises the twist references.
void FinishSample(const Eigen::Matrix3d& rotation, SourceSample* sample) {
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    if (sample->valid[v]) sample->direction[v] = (rotation * sample->direction[v]).normalized();
  }
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    const int partner = OrthogonalPartner(v);
    if (partner < 0 || !sample->valid[v] || !sample->valid[partner]) continue;
    const Eigen::Vector3d& a = sample->direction[partner];
    Eigen::Vector3d d = sample->direction[v] - a * a.dot(sample->direction[v]);
    if (d.norm() < 1e-6) {
      sample->valid[v] = false;
    } else {
      sample->direction[v] = d.normalized();
    }
  }
  sample->root = rotation * sample->root;
}

Eigen::Matrix3d UpAxisRotation(const std::string& axis) {
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ez = Eigen::Vector3d::UnitZ();
  if (axis == "y") return Eigen::Matrix3d::Identity();
  if (axis == "-y") return Eigen::AngleAxisd(kPi, ex).toRotationMatrix();
  if (axis == "z") return Eigen::AngleAxisd(-kPi / 2, ex).toRotationMatrix();
  if (axis == "-z") return Eigen::AngleAxisd(kPi / 2, ex).toRotationMatrix();
  if (axis == "x") return Eigen::AngleAxisd(kPi / 2, ez).toRotationMatrix();
  if (axis == "-x") return Eigen::AngleAxisd(-kPi / 2, ez).toRotationMatrix();
  LOG(FATAL) << "unknown up axis " << axis;
  return Eigen::Matrix3d::Identity();
}

// ----------------------------------------------------------------------------------------------
// Our side: each vector from a point on one part to a point on another (rest coordinates).

struct TargetVector {
  Part part_a = Part::kPelvis, part_b = Part::kPelvis;
  Eigen::Vector3d rest_a = Eigen::Vector3d::Zero(), rest_b = Eigen::Vector3d::Zero();
};

double StatureScale(const Skeleton& skeleton) {
  const double neck = skeleton.rest_joint_centre(Part::kHead).y();
  const double ankle = 0.5 * (skeleton.rest_joint_centre(Part::kLeftFoot).y() +
                              skeleton.rest_joint_centre(Part::kRightFoot).y());
  return neck - ankle > 1e-6 ? (neck - ankle) / 1.42 : 1.0;
}

std::array<TargetVector, kNumRetargetVectors> TargetVectors(const Skeleton& skeleton) {
  auto joint = [&](Part part) { return skeleton.rest_joint_centre(part); };
  const double s = StatureScale(skeleton);
  const int head_site = skeleton.SiteIndex("head");
  const Eigen::Vector3d head_centre = head_site >= 0
                                          ? skeleton.sites()[head_site].rest_position
                                          : joint(Part::kHead) + Eigen::Vector3d(0, 0.13 * s, 0);
  std::array<TargetVector, kNumRetargetVectors> t;
  auto set = [&](RetargetVector v, Part pa, const Eigen::Vector3d& a, Part pb,
                 const Eigen::Vector3d& b) {
    t[static_cast<int>(v)] = {pa, pb, a, b};
  };
  const Eigen::Vector3d root = joint(Part::kPelvis);
  const Eigen::Vector3d left = (joint(Part::kLeftThigh) - joint(Part::kRightThigh)).normalized();
  const Eigen::Vector3d up = (Eigen::Vector3d::UnitY() - left * left.y()).normalized();
  const Eigen::Vector3d head_axis = (head_centre - joint(Part::kHead)).normalized();
  const Eigen::Vector3d forward =
      (Eigen::Vector3d::UnitZ() - head_axis * head_axis.z()).normalized();
  set(RetargetVector::kPelvisLeft, Part::kPelvis, joint(Part::kRightThigh), Part::kPelvis,
      joint(Part::kLeftThigh));
  set(RetargetVector::kPelvisUp, Part::kPelvis, root, Part::kPelvis, root + 0.1 * s * up);
  set(RetargetVector::kTrunk, Part::kPelvis, root, Part::kChest, joint(Part::kHead));
  set(RetargetVector::kShoulders, Part::kChest, joint(Part::kRightUpperArm), Part::kChest,
      joint(Part::kLeftUpperArm));
  set(RetargetVector::kHead, Part::kHead, joint(Part::kHead), Part::kHead, head_centre);
  set(RetargetVector::kHeadForward, Part::kHead, head_centre, Part::kHead,
      head_centre + 0.1 * s * forward);
  // The ball of the foot at rest: 12 degrees below the horizontal from the ankle, about where the
  // source skeletons' toe joints are when the foot is flat.
  const Eigen::Vector3d foot_direction(0, -std::sin(12 * kDegree), std::cos(12 * kDegree));
  for (int side = 0; side < 2; ++side) {
    const bool l = side == 0;
    const Part upper = l ? Part::kLeftUpperArm : Part::kRightUpperArm;
    const Part fore = l ? Part::kLeftForearm : Part::kRightForearm;
    const Part hand = l ? Part::kLeftHand : Part::kRightHand;
    const Part thigh = l ? Part::kLeftThigh : Part::kRightThigh;
    const Part shank = l ? Part::kLeftShank : Part::kRightShank;
    const Part foot = l ? Part::kLeftFoot : Part::kRightFoot;
    set(l ? RetargetVector::kLeftUpperArm : RetargetVector::kRightUpperArm, upper, joint(upper),
        upper, joint(fore));
    set(l ? RetargetVector::kLeftForearm : RetargetVector::kRightForearm, fore, joint(fore), fore,
        joint(hand));
    set(l ? RetargetVector::kLeftHand : RetargetVector::kRightHand, hand, joint(hand), hand,
        joint(hand) + 0.75 * (joint(hand) - joint(fore)));
    set(l ? RetargetVector::kLeftThigh : RetargetVector::kRightThigh, thigh, joint(thigh), thigh,
        joint(shank));
    set(l ? RetargetVector::kLeftShank : RetargetVector::kRightShank, shank, joint(shank), shank,
        joint(foot));
    set(l ? RetargetVector::kLeftFoot : RetargetVector::kRightFoot, foot, joint(foot), foot,
        joint(foot) + 0.13 * s * foot_direction);
  }
  return t;
}

double LegLength(const Skeleton& skeleton) {
  double total = 0;
  for (Part hip : {Part::kLeftThigh, Part::kRightThigh}) {
    const Part knee = PartFromIndex(PartIndex(hip) + 1), ankle = PartFromIndex(PartIndex(hip) + 2);
    total += (skeleton.rest_joint_centre(knee) - skeleton.rest_joint_centre(hip)).norm() +
             (skeleton.rest_joint_centre(ankle) - skeleton.rest_joint_centre(knee)).norm();
  }
  return total / 2;
}

// ----------------------------------------------------------------------------------------------
// The per-frame fit: damped Gauss-Newton (Levenberg-Marquardt) with box constraints by projection.

constexpr int kFirstSolved = 3;  // root translation does not change directions
constexpr int kNumSolved = kNumBodyDofs - kFirstSolved;

class FrameSolver {
 public:
  FrameSolver(const Skeleton& skeleton, const RetargetOptions& options, const CompiledMap& map)
      : skeleton_(skeleton), options_(options), targets_(TargetVectors(skeleton)) {
    for (int v = 0; v < kNumRetargetVectors; ++v) weight_[v] = map.vectors[v].weight;
    for (int i = kFirstSolved; i < kNumBodyDofs; ++i) {
      const std::string& name = skeleton.dof(i).name;
      twist_[i] = name.size() > 6 && name.compare(name.size() - 6, 6, "_twist") == 0;
    }
    const int rows = 3 * kNumRetargetVectors + 2 * kNumSolved;
    residual_.resize(rows);
    jacobian_.resize(rows, kNumSolved);
  }

  // Solves one frame from the start pose q (root translation untouched); returns iterations.
  int Solve(const SourceSample& sample, const BodyPose& previous, bool have_previous,
            int max_iterations, BodyPose* q) {
    sample_ = &sample;
    previous_ = previous;
    have_previous_ = have_previous;
    double lambda = 1e-3;
    double cost = Evaluate(*q, true);
    int iteration = 0;
    for (; iteration < max_iterations; ++iteration) {
      hessian_.noalias() = jacobian_.transpose() * jacobian_;
      gradient_.noalias() = jacobian_.transpose() * residual_;
      // DoFs held at a limit by the gradient stay there (projected steps along them would only
      // crawl): they leave the system for this iteration.
      for (int i = 0; i < kNumSolved; ++i) {
        const Dof& dof = skeleton_.dof(i + kFirstSolved);
        const double value = (*q)[i + kFirstSolved];
        const bool held = (value <= dof.lower + 1e-12 && gradient_[i] > 0) ||
                          (value >= dof.upper - 1e-12 && gradient_[i] < 0);
        if (held) {
          hessian_.row(i).setZero();
          hessian_.col(i).setZero();
          hessian_(i, i) = 1;
          gradient_[i] = 0;
        }
      }
      bool improved = false;
      double step_size = 0, decrease = 0;
      for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
        damped_ = hessian_;
        damped_.diagonal() +=
            lambda * hessian_.diagonal() + Eigen::Matrix<double, kNumSolved, 1>::Constant(1e-9);
        step_ = -damped_.ldlt().solve(gradient_);
        BodyPose candidate = *q;
        candidate.tail<kNumSolved>() += step_;
        skeleton_.ClampToLimits(&candidate);
        const double candidate_cost = Evaluate(candidate, false);
        if (candidate_cost < cost) {
          step_size = (candidate - *q).cwiseAbs().maxCoeff();
          decrease = cost - candidate_cost;
          *q = candidate;
          cost = candidate_cost;
          Evaluate(*q, true);
          lambda = std::max(lambda / 3, 1e-7);
          improved = true;
        } else {
          lambda *= 4;
        }
      }
      if (!improved || step_size < 1e-6 || decrease < 1e-10 * cost) break;
    }
    return iteration + 1;
  }

  // The cost of a pose for the current sample and previous pose.
  double Cost(const BodyPose& q) { return Evaluate(q, false); }

  // The largest angle (radians) between our bones and the sample's over the fully weighted
  // vectors (the bones that carry the pose): large when a frame fell into a wrong basin.
  double WorstBoneError(const BodyPose& q) {
    posed_.Compute(skeleton_, q);
    double worst = 0;
    for (int v = 0; v < kNumRetargetVectors; ++v) {
      if (!sample_->valid[v] || kDefaultWeights[v] < 1.0) continue;
      const Eigen::Vector3d u = Direction(v);
      worst = std::max(
          worst, std::atan2(u.cross(sample_->direction[v]).norm(), u.dot(sample_->direction[v])));
    }
    return worst;
  }

  // Angle (radians) between our vector v and the sample's, NaN when the sample lacks it.
  double Error(const BodyPose& q, int v) {
    if (!sample_->valid[v]) return kNaN;
    posed_.Compute(skeleton_, q);
    const Eigen::Vector3d u = Direction(v);
    return std::atan2(u.cross(sample_->direction[v]).norm(), u.dot(sample_->direction[v]));
  }
  void SetSample(const SourceSample& sample) { sample_ = &sample; }

  // Our side of every vector (rest endpoints on their parts).
  const std::array<TargetVector, kNumRetargetVectors>& targets() const { return targets_; }

 private:
  Eigen::Vector3d Direction(int v) const {
    const TargetVector& t = targets_[v];
    const Eigen::Vector3d a = posed_.world_from_rest(t.part_a) * t.rest_a;
    const Eigen::Vector3d b = posed_.world_from_rest(t.part_b) * t.rest_b;
    return (b - a).normalized();
  }

  // Fills residual_ (and jacobian_ when asked); returns the cost 0.5 |r|^2.
  double Evaluate(const BodyPose& q, bool with_jacobian) {
    posed_.Compute(skeleton_, q);
    residual_.setZero();
    if (with_jacobian) jacobian_.setZero();
    int row = 0;
    for (int v = 0; v < kNumRetargetVectors; ++v, row += 3) {
      if (!sample_->valid[v]) continue;
      const TargetVector& t = targets_[v];
      const Eigen::Vector3d a = posed_.world_from_rest(t.part_a) * t.rest_a;
      const Eigen::Vector3d b = posed_.world_from_rest(t.part_b) * t.rest_b;
      const Eigen::Vector3d d = b - a;
      const double length = d.norm();
      const Eigen::Vector3d u = d / length;
      const double w = weight_[v];
      residual_.segment<3>(row) = w * (u - sample_->direction[v]);
      if (with_jacobian) {
        posed_.Jacobian(t.part_b, b, &point_jacobian_b_);
        posed_.Jacobian(t.part_a, a, &point_jacobian_a_);
        const Eigen::Matrix3d projector =
            (Eigen::Matrix3d::Identity() - u * u.transpose()) * (w / length);
        jacobian_.block<3, kNumSolved>(row, 0).noalias() =
            projector * (point_jacobian_b_ - point_jacobian_a_).rightCols<kNumSolved>();
      }
    }
    // Priors: toward the previous frame, and the twists toward zero.
    for (int i = kFirstSolved; i < kNumBodyDofs; ++i, ++row) {
      if (!have_previous_) continue;
      residual_[row] = options_.smoothness * (q[i] - previous_[i]);
      if (with_jacobian) jacobian_(row, i - kFirstSolved) = options_.smoothness;
    }
    for (int i = kFirstSolved; i < kNumBodyDofs; ++i, ++row) {
      if (!twist_[i]) continue;
      residual_[row] = options_.twist_prior * q[i];
      if (with_jacobian) jacobian_(row, i - kFirstSolved) = options_.twist_prior;
    }
    return 0.5 * residual_.squaredNorm();
  }

  const Skeleton& skeleton_;
  const RetargetOptions& options_;
  const std::array<TargetVector, kNumRetargetVectors> targets_;
  std::array<double, kNumRetargetVectors> weight_{};
  std::array<bool, kNumBodyDofs> twist_{};
  const SourceSample* sample_ = nullptr;
  BodyPose previous_ = BodyPose::Zero();
  bool have_previous_ = false;
  PosedSkeleton posed_;
  PointJacobian point_jacobian_a_, point_jacobian_b_;
  Eigen::VectorXd residual_;
  Eigen::Matrix<double, Eigen::Dynamic, kNumSolved> jacobian_;
  Eigen::Matrix<double, kNumSolved, kNumSolved> hessian_, damped_;
  Eigen::Matrix<double, kNumSolved, 1> gradient_, step_;
};

// The root rotation that turns our rest pelvis frame onto the sample's (a start for frame one).
Eigen::Matrix3d InitialRootRotation(const std::array<TargetVector, kNumRetargetVectors>& targets,
                                    const SourceSample& sample) {
  const int left = static_cast<int>(RetargetVector::kPelvisLeft);
  int up = static_cast<int>(RetargetVector::kPelvisUp);
  if (!sample.valid[up]) up = static_cast<int>(RetargetVector::kTrunk);
  if (!sample.valid[left] || !sample.valid[up]) return Eigen::Matrix3d::Identity();
  auto frame = [](Eigen::Vector3d l, Eigen::Vector3d u) {
    l.normalize();
    u = (u - l * l.dot(u)).normalized();
    Eigen::Matrix3d m;
    m << l, u, l.cross(u);
    return m;
  };
  const TargetVector& tl = targets[left];
  const TargetVector& tu = targets[up];
  const Eigen::Matrix3d ours = frame(tl.rest_b - tl.rest_a, tu.rest_b - tu.rest_a);
  const Eigen::Matrix3d theirs = frame(sample.direction[left], sample.direction[up]);
  if (!ours.allFinite() || !theirs.allFinite()) return Eigen::Matrix3d::Identity();
  return theirs * ours.transpose();
}

// A start away from the limits (elbows and knees a little bent), so that a fresh solve can move
// every joint either way.
BodyPose NeutralPose(const Skeleton& skeleton) {
  BodyPose pose = skeleton.RestPose();
  for (const char* name : {"left_elbow_flexion", "right_elbow_flexion"})
    pose[skeleton.DofIndex(name)] = 30 * kDegree;
  for (const char* name : {"left_knee_flexion", "right_knee_flexion"})
    pose[skeleton.DofIndex(name)] = 15 * kDegree;
  skeleton.ClampToLimits(&pose);
  return pose;
}

}  // namespace

const char* RetargetVectorName(RetargetVector vector) {
  const int v = static_cast<int>(vector);
  return v >= 0 && v < kNumRetargetVectors ? kVectorNames[v] : "unknown";
}

bool RetargetVectorFromName(const std::string& name, RetargetVector* vector) {
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    if (name == kVectorNames[v]) {
      *vector = static_cast<RetargetVector>(v);
      return true;
    }
  }
  return false;
}

Status RetargetMap::Validate() const {
  const std::string what = "retarget map " + Excerpt(name);
  static const std::set<std::string> kAxes = {"y", "-y", "z", "-z", "x", "-x", "auto"};
  if (kAxes.count(up_axis) == 0) {
    return Status::Error(what + ": up_axis must be one of y, -y, z, -z, x, -x, auto (not " +
                         Excerpt(up_axis) + ")");
  }
  if (!std::isfinite(scale) || scale < 0) return Status::Error(what + ": scale must be >= 0");
  if (root.empty()) return Status::Error(what + ": root (the pelvis joints) is missing");
  for (RetargetVector v : kRequired) {
    if (!vector(v).defined()) {
      return Status::Error(what + ": vector '" + RetargetVectorName(v) + "' is required");
    }
  }
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    const SourceVector& s = vectors[v];
    if (!std::isfinite(s.weight) || s.weight < 0) {
      return Status::Error(what + ": vector '" + kVectorNames[v] + "' has a bad weight");
    }
    if (!s.joint.empty() && !(s.axis.allFinite() && s.axis.norm() > 1e-9)) {
      return Status::Error(what + ": vector '" + kVectorNames[v] + "' has a bad axis");
    }
  }
  return Status::Ok();
}

Status RetargetMap::CheckSkeleton(const BvhSkeleton& skeleton) const {
  auto check = [&](const std::string& joint, const std::string& where) {
    if (skeleton.FindJoint(joint) < 0) {
      return Status::Error("retarget map " + Excerpt(name) + ": " + where + ": no joint " +
                           Excerpt(joint) + " in the BVH skeleton");
    }
    return Status::Ok();
  };
  for (const std::string& joint : root) MOCAP_RETURN_IF_ERROR(check(joint, "root"));
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    const SourceVector& s = vectors[v];
    for (const std::string& joint : s.from) MOCAP_RETURN_IF_ERROR(check(joint, kVectorNames[v]));
    for (const std::string& joint : s.to) MOCAP_RETURN_IF_ERROR(check(joint, kVectorNames[v]));
    if (!s.joint.empty()) MOCAP_RETURN_IF_ERROR(check(s.joint, kVectorNames[v]));
  }
  return Status::Ok();
}

std::vector<std::string> BuiltinRetargetMapNames() {
  std::vector<std::string> names;
  for (const BuiltinMap& map : kBuiltinMaps) names.push_back(map.name);
  return names;
}

Status ParseRetargetMapYaml(const std::string& text, const std::string& source_name,
                            RetargetMap* map) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::Error(source_name + ":" + std::to_string(e.mark.line + 1) +
                         ": bad YAML: " + Excerpt(e.msg, 120));
  }
  try {
    return YamlParser(source_name).Parse(root, map);
  } catch (const YAML::Exception& e) {
    return Status::Error(source_name + ": bad retarget map: " + Excerpt(e.msg, 120));
  }
}

Status LoadRetargetMap(const std::string& path_or_builtin_name, RetargetMap* map) {
  std::string name = path_or_builtin_name;
  if (name.rfind("builtin:", 0) == 0) name = name.substr(8);
  for (const BuiltinMap& builtin : kBuiltinMaps) {
    if (name == builtin.name) {
      const Status status =
          ParseRetargetMapYaml(builtin.yaml, std::string("builtin:") + builtin.name, map);
      CHECK(status.ok()) << status.message();
      return status;
    }
  }
  if (path_or_builtin_name.rfind("builtin:", 0) == 0) {
    std::string known;
    for (const BuiltinMap& builtin : kBuiltinMaps)
      known += std::string(known.empty() ? "" : ", ") + builtin.name;
    return Status::Error(path_or_builtin_name + ": unknown built-in retarget map (known: " + known +
                         ")");
  }
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path_or_builtin_name, &text));
  return ParseRetargetMapYaml(text, path_or_builtin_name, map);
}

Status DetectRetargetMap(const BvhSkeleton& skeleton, RetargetMap* map) {
  for (const BuiltinMap& builtin : kBuiltinMaps) {
    RetargetMap candidate;
    MOCAP_RETURN_IF_ERROR(LoadRetargetMap(builtin.name, &candidate));
    bool all = !candidate.signature.empty();
    for (const std::string& joint : candidate.signature)
      all = all && skeleton.FindJoint(joint) >= 0;
    if (all && candidate.CheckSkeleton(skeleton).ok()) {
      *map = std::move(candidate);
      return Status::Ok();
    }
  }
  std::string names;
  for (const BuiltinMap& builtin : kBuiltinMaps) {
    if (!names.empty()) names += ", ";
    names += builtin.name;
  }
  return Status::Error("no built-in retarget map (" + names + ") fits this BVH skeleton (root " +
                       Excerpt(skeleton.joints.empty() ? std::string() : skeleton.joints[0].name) +
                       "): give a retarget map, a YAML file as docs/motion.md describes");
}

Status RetargetOptions::Validate() const {
  if (!std::isfinite(fps)) return Status::Error("retarget options: fps must be finite");
  if (max_frames < 0) return Status::Error("retarget options: max_frames must be >= 0");
  if (max_iterations < 1) return Status::Error("retarget options: max_iterations must be >= 1");
  if (!std::isfinite(smoothness) || smoothness < 0 || !std::isfinite(twist_prior) ||
      twist_prior < 0) {
    return Status::Error("retarget options: smoothness and twist_prior must be finite and >= 0");
  }
  return Status::Ok();
}

std::string RetargetSummary::BriefReport() const {
  double mean = 0, worst = 0;
  int count = 0;
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    if (std::isnan(mean_error_deg[v])) continue;
    mean += mean_error_deg[v];
    worst = std::max(worst, max_error_deg[v]);
    ++count;
  }
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer),
                "map %s: %d source frames at %.4g fps -> %d frames; scale %.4g; direction error "
                "mean %.2f deg (worst %.1f); %d frames at a joint limit; %.1f iterations/frame; "
                "%d frames restarted",
                map_name.c_str(), source_frames, source_fps, frames, scale,
                count > 0 ? mean / count : 0.0, worst, frames_at_limits, mean_iterations,
                restarted_frames);
  return buffer;
}

std::string RetargetSummary::FullReport() const {
  std::string report = BriefReport() + "\n";
  char buffer[128];
  for (int v = 0; v < kNumRetargetVectors; ++v) {
    std::snprintf(buffer, sizeof(buffer), "  %-16s mean %6.2f deg  max %6.2f deg\n",
                  kVectorNames[v], mean_error_deg[v], max_error_deg[v]);
    report += buffer;
  }
  std::string limited;
  for (int i = 0; i < kNumBodyDofs; ++i) {
    if (frames_at_limit_per_dof[i] == 0) continue;
    limited += std::string(limited.empty() ? "" : ", ") + Skeleton().dof(i).name + " " +
               std::to_string(frames_at_limit_per_dof[i]);
  }
  if (!limited.empty()) report += "  frames at a limit: " + limited + "\n";
  return report;
}

Status RetargetBvh(const BvhSkeleton& source, const BvhMotion& motion, const RetargetMap& map,
                   const Skeleton& target, const RetargetOptions& options, Motion* result,
                   RetargetSummary* summary) {
  CHECK(result != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(map.Validate());
  MOCAP_RETURN_IF_ERROR(map.CheckSkeleton(source));
  MOCAP_RETURN_IF_ERROR(target.Validate());
  if (motion.num_frames() == 0) return Status::Error("BVH motion has no frames");
  if (motion.frames.cols() != source.num_channels()) {
    return Status::Error("BVH motion has " + std::to_string(motion.frames.cols()) +
                         " values per frame, the skeleton " +
                         std::to_string(source.num_channels()));
  }
  if (!motion.frames.allFinite()) return Status::Error("BVH motion has non-finite values");
  if (!(motion.frame_time > 0)) return Status::Error("BVH frame time must be positive");

  const CompiledMap compiled = Compile(map, source);
  std::vector<Eigen::Isometry3d> world;

  // Axes and heading from the first frame.
  SourceSample first;
  MeasureFrame(source, compiled, motion.frames.row(0).transpose(), &world, &first);
  Eigen::Matrix3d axes;
  if (map.up_axis == "auto") {
    // The world axis nearest to ankles -> neck.
    const CompiledVector& trunk = compiled.vectors[static_cast<int>(RetargetVector::kTrunk)];
    const CompiledVector& left_shank =
        compiled.vectors[static_cast<int>(RetargetVector::kLeftShank)];
    const CompiledVector& right_shank =
        compiled.vectors[static_cast<int>(RetargetVector::kRightShank)];
    Eigen::Vector3d up = Eigen::Vector3d::UnitY();
    if (trunk.joint < 0 && left_shank.joint < 0 && right_shank.joint < 0) {
      up = MeanPosition(world, trunk.to) -
           0.5 * (MeanPosition(world, left_shank.to) + MeanPosition(world, right_shank.to));
    }
    int axis = 1;
    up.cwiseAbs().maxCoeff(&axis);
    const char* names[3][2] = {{"x", "-x"}, {"y", "-y"}, {"z", "-z"}};
    axes = UpAxisRotation(names[axis][up[axis] >= 0 ? 0 : 1]);
  } else {
    axes = UpAxisRotation(map.up_axis);
  }
  Eigen::Matrix3d world_from_source = axes;
  {
    SourceSample probe = first;
    FinishSample(axes, &probe);
    const int left = static_cast<int>(RetargetVector::kPelvisLeft);
    if (options.align_heading && probe.valid[left]) {
      const Eigen::Vector3d forward = probe.direction[left].cross(Eigen::Vector3d::UnitY());
      if (std::hypot(forward.x(), forward.z()) > 1e-6) {
        const double yaw = std::atan2(forward.x(), forward.z());
        world_from_source =
            Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitY()).toRotationMatrix() * axes;
      }
    }
  }

  // Scale from the leg lengths of the first frame.
  const double target_leg = LegLength(target);
  double source_leg = 0;
  {
    int legs = 0;
    for (RetargetVector thigh : {RetargetVector::kLeftThigh, RetargetVector::kRightThigh}) {
      const CompiledVector& t = compiled.vectors[static_cast<int>(thigh)];
      const CompiledVector& s = compiled.vectors[static_cast<int>(thigh) + 1];
      if (t.joint >= 0 || s.joint >= 0) continue;
      source_leg += (MeanPosition(world, t.to) - MeanPosition(world, t.from)).norm() +
                    (MeanPosition(world, s.to) - MeanPosition(world, s.from)).norm();
      ++legs;
    }
    if (legs > 0) source_leg /= legs;
  }
  double scale = map.scale;
  if (scale <= 0) {
    if (!(source_leg > 1e-9)) {
      return Status::Error("retarget map " + Excerpt(map.name) +
                           ": cannot measure the source's legs; give a scale in the map");
    }
    scale = target_leg / source_leg;
  }

  // Output frame times.
  const int source_frames = motion.num_frames();
  const double source_duration = (source_frames - 1) * motion.frame_time;
  const double fps = options.fps > 0 ? options.fps : 1.0 / motion.frame_time;
  // In double first: a tiny source frame time or a long clip must not overflow the count.
  const double all_frames =
      options.fps > 0 ? std::floor(source_duration * fps + 1e-6) + 1 : source_frames;
  if (!(all_frames <= kMaxRetargetFrames) && options.max_frames == 0) {
    std::ostringstream message;
    message << "BVH motion: " << source_duration << " s at " << fps << " fps would be more than "
            << kMaxRetargetFrames << " frames";
    return Status::Error(message.str());
  }
  const int frames = static_cast<int>(
      options.max_frames > 0 ? std::min(all_frames, static_cast<double>(std::min(
                                                        options.max_frames, kMaxRetargetFrames)))
                             : all_frames);

  FrameSolver solver(target, options, compiled);
  const auto& targets = solver.targets();
  // Our hips' midpoint relative to the root joint, in rest coordinates of the pelvis.
  const Eigen::Vector3d hips_from_root = 0.5 * (target.rest_joint_centre(Part::kLeftThigh) +
                                                target.rest_joint_centre(Part::kRightThigh)) -
                                         target.rest_joint_centre(Part::kPelvis);

  Motion out;
  out.fps = fps;
  out.poses.resize(frames);
  std::vector<SourceSample> samples(frames);
  SourceSample a, b;
  int cached_a = -1, cached_b = -1;
  BodyPose q = target.RestPose();
  BodyPose previous = q;
  Eigen::Vector3d previous_output_rotation = Eigen::Vector3d::Zero();
  double iterations = 0;
  int at_limits = 0, retries = 0;
  std::array<int, kNumBodyDofs> at_limit_per_dof{};
  constexpr double kRetryError = 5 * kDegree;
  for (int k = 0; k < frames; ++k) {
    // The source sample at this frame's time: a blend of the two nearest source frames.
    const double s = options.fps > 0 ? (k / fps) / motion.frame_time : k;
    const int i0 = std::min(static_cast<int>(std::floor(s + 1e-9)), source_frames - 1);
    const int i1 = std::min(i0 + 1, source_frames - 1);
    const double alpha = std::clamp(s - i0, 0.0, 1.0);
    if (cached_a != i0) {
      if (cached_b == i0) {
        a = b;
      } else {
        MeasureFrame(source, compiled, motion.frames.row(i0).transpose(), &world, &a);
      }
      cached_a = i0;
    }
    if (cached_b != i1) {
      MeasureFrame(source, compiled, motion.frames.row(i1).transpose(), &world, &b);
      cached_b = i1;
    }
    SourceSample& sample = samples[k];
    for (int v = 0; v < kNumRetargetVectors; ++v) {
      sample.valid[v] = a.valid[v] && b.valid[v];
      if (sample.valid[v]) {
        sample.direction[v] =
            (1 - alpha) * a.direction[v].normalized() + alpha * b.direction[v].normalized();
        sample.valid[v] = sample.direction[v].norm() > 1e-9;
      }
    }
    sample.root = (1 - alpha) * a.root + alpha * b.root;
    FinishSample(world_from_source, &sample);

    const Eigen::Vector3d fresh_root = VectorFromRotation(InitialRootRotation(targets, sample));
    if (k == 0) {
      q = NeutralPose(target);
      q.segment<3>(3) = fresh_root;
    } else {
      // Restart from the previous solution with its root rotation angle in [0, pi].
      q = previous;
      q.segment<3>(3) = VectorFromRotation(RotationFromVector(previous.segment<3>(3)));
      previous.segment<3>(3) = q.segment<3>(3);
    }
    const int max_iterations = k == 0 ? 4 * options.max_iterations : options.max_iterations;
    iterations += solver.Solve(sample, previous, k > 0, max_iterations, &q);
    // Warm starts follow the motion, but a frame that lands in a wrong basin (a limb stuck
    // against a limit) would drag the next ones along: retry it from a neutral start.
    if (solver.WorstBoneError(q) > kRetryError) {
      BodyPose fresh = NeutralPose(target);
      fresh.segment<3>(3) = fresh_root;
      iterations += solver.Solve(sample, previous, k > 0, 4 * options.max_iterations, &fresh);
      ++retries;
      if (solver.Cost(fresh) < solver.Cost(q)) q = fresh;
    }
    previous = q;

    // Root translation: our hips' midpoint onto the source's pelvis centre.
    const Eigen::Matrix3d root_rotation = RotationFromVector(q.segment<3>(3));
    const Eigen::Vector3d pelvis = scale * sample.root;
    BodyPose pose = q;
    pose.head<3>() = pelvis - root_rotation * hips_from_root;
    // Keep the root rotation vector continuous in time (|w| may exceed pi).
    const Eigen::Vector3d w =
        k == 0 ? q.segment<3>(3).eval()
               : ContinuousRotationVector(q.segment<3>(3), previous_output_rotation);
    pose.segment<3>(3) = w;
    previous_output_rotation = w;
    out.poses[k] = pose;
    bool limit = false;
    for (int i = kNumRootDofs; i < kNumBodyDofs; ++i) {
      const Dof& dof = target.dof(i);
      if (q[i] <= dof.lower + 1e-9 || q[i] >= dof.upper - 1e-9) {
        limit = true;
        ++at_limit_per_dof[i];
      }
    }
    at_limits += limit;
  }

  // Placement: start above the origin, feet on the floor.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (options.center_start) {
    offset.x() = -out.poses[0][0];
    offset.z() = -out.poses[0][2];
  }
  for (BodyPose& pose : out.poses) pose.head<3>() += offset;
  if (options.floor_feet) {
    std::vector<double> lowest(frames);
    for (int k = 0; k < frames; ++k) lowest[k] = LowestFootHeight(target, out.poses[k]);
    std::vector<double> sorted = lowest;
    const size_t index = static_cast<size_t>(0.05 * (sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + index, sorted.end());
    const double floor = sorted[index];
    offset.y() = -floor;
    for (BodyPose& pose : out.poses) pose[1] -= floor;
  }

  if (summary != nullptr) {
    RetargetSummary report;
    report.map_name = map.name;
    report.source_frames = source_frames;
    report.source_fps = 1.0 / motion.frame_time;
    report.frames = frames;
    report.scale = scale;
    report.source_leg_length = source_leg;
    report.target_leg_length = target_leg;
    report.world_from_source = world_from_source;
    report.offset = offset;
    report.frames_at_limits = at_limits;
    report.frames_at_limit_per_dof = at_limit_per_dof;
    report.mean_iterations = iterations / frames;
    report.restarted_frames = retries;
    for (int v = 0; v < kNumRetargetVectors; ++v) {
      double sum = 0, worst = 0;
      int count = 0;
      for (int k = 0; k < frames; ++k) {
        solver.SetSample(samples[k]);
        const double error = solver.Error(out.poses[k], v);
        if (std::isnan(error)) continue;
        sum += error;
        worst = std::max(worst, error);
        ++count;
      }
      report.mean_error_deg[v] = count > 0 ? sum / count / kDegree : kNaN;
      report.max_error_deg[v] = count > 0 ? worst / kDegree : kNaN;
    }
    *summary = std::move(report);
  }
  *result = std::move(out);
  return Status::Ok();
}

Status LoadMotion(const std::string& spec, const Skeleton& target, Motion* motion) {
  return LoadMotion(spec, target, LoadMotionOptions(), motion);
}

Status LoadMotion(const std::string& spec, const Skeleton& target, const LoadMotionOptions& options,
                  Motion* motion, RetargetSummary* summary) {
  CHECK(motion != nullptr);
  if (spec.rfind("builtin:", 0) == 0) return MakeBuiltinMotion(spec.substr(8), target, motion);
  auto ends_with = [&](const std::string& suffix) {
    if (spec.size() < suffix.size()) return false;
    std::string tail = spec.substr(spec.size() - suffix.size());
    for (char& c : tail) c = static_cast<char>(std::tolower(c));
    return tail == suffix;
  };
  if (ends_with(".csv")) return ReadMotionCsv(spec, target, motion);
  if (!ends_with(".bvh")) {
    return Status::Error(spec +
                         ": unknown motion (expected builtin:NAME, a .bvh or a poses .csv file)");
  }
  BvhSkeleton skeleton;
  BvhMotion bvh;
  MOCAP_RETURN_IF_ERROR(ReadBvh(spec, &skeleton, &bvh));
  RetargetMap map;
  if (options.map.empty()) {
    MOCAP_RETURN_IF_ERROR(DetectRetargetMap(skeleton, &map).WithContext(spec));
  } else {
    MOCAP_RETURN_IF_ERROR(LoadRetargetMap(options.map, &map));
  }
  return RetargetBvh(skeleton, bvh, map, target, options.retarget, motion, summary)
      .WithContext(spec);
}

}  // namespace mocap
