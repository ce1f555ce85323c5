#include "mocap/body/motion.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glog/logging.h>

#include "mocap/core/rotation.h"
#include "mocap/io/motion_csv.h"

namespace mocap {

namespace {

// The parent of every part (-1 for the pelvis).
int ParentIndex(int part) {
  Part parent;
  return ParentPart(PartFromIndex(part), &parent) ? PartIndex(parent) : -1;
}

// Euler orders as axis triples: R = R_i(a) R_j(b) R_k(c) (BVH channels listed i, j, k).
using EulerOrder = std::array<int, 3>;
constexpr EulerOrder kEulerOrders[6] = {{1, 0, 2}, {1, 2, 0}, {2, 0, 1},
                                        {2, 1, 0}, {0, 1, 2}, {0, 2, 1}};

BvhChannel RotationChannel(int axis) { return static_cast<BvhChannel>(3 + axis); }

// Local (parent-relative) rotation of every part in a pose; the pelvis's is its world rotation.
void LocalRotations(const Skeleton& skeleton, const BodyPose& pose,
                    std::array<Eigen::Matrix3d, kNumParts>* local) {
  (*local)[0] = RotationFromVector(pose.segment<3>(3));
  for (int p = 1; p < kNumParts; ++p) {
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (int index : skeleton.JointDofs(PartFromIndex(p))) {
      r = r * Eigen::AngleAxisd(pose[index], skeleton.dof(index).axis).toRotationMatrix();
    }
    (*local)[p] = r;
  }
}

// The default Euler order of each part: the middle axis is the one the joint turns least about
// (side bend for the spine and neck, twist for the legs), and yaw comes first at the root.
EulerOrder DefaultOrder(int part) {
  switch (PartFromIndex(part)) {
    case Part::kPelvis:
      return {1, 0, 2};  // Y X Z
    case Part::kAbdomen:
    case Part::kChest:
    case Part::kHead:
      return {1, 2, 0};  // Y Z X
    case Part::kLeftThigh:
    case Part::kRightThigh:
    case Part::kLeftShank:
    case Part::kRightShank:
    case Part::kLeftFoot:
    case Part::kRightFoot:
      return {1, 2, 0};  // Y Z X
    default:
      return {2, 0, 1};  // Z X Y
  }
}

double StatureScale(const Skeleton& skeleton) {
  // The default skeleton is 1.75 m tall with its neck at 1.50 and its ankles at 0.08.
  const double neck = skeleton.rest_joint_centre(Part::kHead).y();
  const double ankle = 0.5 * (skeleton.rest_joint_centre(Part::kLeftFoot).y() +
                              skeleton.rest_joint_centre(Part::kRightFoot).y());
  const double span = neck - ankle;
  return span > 1e-6 ? span / 1.42 : 1.0;
}

Eigen::Vector3d HeadCentre(const Skeleton& skeleton) {
  const int site = skeleton.SiteIndex("head");
  if (site >= 0) return skeleton.sites()[site].rest_position;
  return skeleton.rest_joint_centre(Part::kHead) +
         Eigen::Vector3d(0, 0.13 * StatureScale(skeleton), 0);
}

}  // namespace

Status ValidateMotion(const Motion& motion) {
  if (!(motion.fps > 0) || !std::isfinite(motion.fps)) {
    return Status::Error("motion: fps must be a positive number, not " +
                         std::to_string(motion.fps));
  }
  if (motion.poses.empty()) return Status::Error("motion: no frames");
  for (int f = 0; f < motion.num_frames(); ++f) {
    if (!motion.poses[f].allFinite()) {
      return Status::Error("motion: frame " + std::to_string(f) + " has a non-finite value");
    }
  }
  return Status::Ok();
}

bool MotionWithinLimits(const Skeleton& skeleton, const Motion& motion, double tolerance,
                        int* first_bad) {
  for (int f = 0; f < motion.num_frames(); ++f) {
    if (!skeleton.WithinLimits(motion.poses[f], tolerance)) {
      if (first_bad) *first_bad = f;
      return false;
    }
  }
  if (first_bad) *first_bad = -1;
  return true;
}

Status WriteMotionCsv(const std::string& path, const Skeleton& skeleton, const Motion& motion) {
  MOCAP_RETURN_IF_ERROR(ValidateMotion(motion).WithContext(path));
  PoseTrack track;
  for (const Dof& dof : skeleton.dofs()) track.column_names.push_back(dof.name);
  for (int f = 0; f < motion.num_frames(); ++f) {
    track.AddFrame(f, f / motion.fps, motion.poses[f]);
  }
  return WritePosesCsv(path, track);
}

Status ReadMotionCsv(const std::string& path, const Skeleton& skeleton, Motion* motion) {
  CHECK(motion != nullptr);
  PoseTrack track;
  MOCAP_RETURN_IF_ERROR(ReadPosesCsv(path, &track));
  if (track.num_frames() == 0) return Status::Error(path + ": no frames");
  std::vector<int> column(kNumBodyDofs, -1);
  for (int i = 0; i < kNumBodyDofs; ++i) {
    const std::string& name = skeleton.dof(i).name;
    for (size_t c = 0; c < track.column_names.size(); ++c) {
      if (track.column_names[c] == name) column[i] = static_cast<int>(c);
    }
    if (column[i] < 0) return Status::Error(path + ": missing column '" + name + "'");
  }
  Motion result;
  const int n = track.num_frames();
  if (n > 1) {
    const double span = track.times[n - 1] - track.times[0];
    if (!(span > 0)) return Status::Error(path + ": times do not increase");
    const double dt = span / (n - 1);
    for (int f = 0; f < n; ++f) {
      if (std::abs(track.times[f] - track.times[0] - f * dt) > 0.25 * dt) {
        return Status::Error(path + ": frame " + std::to_string(track.frames[f]) + " at time " +
                             std::to_string(track.times[f]) +
                             " s: frames are not evenly spaced in time");
      }
    }
    result.fps = 1.0 / dt;
  }
  result.poses.resize(n);
  for (int f = 0; f < n; ++f) {
    for (int i = 0; i < kNumBodyDofs; ++i) result.poses[f][i] = track.values[f][column[i]];
  }
  *motion = std::move(result);
  return Status::Ok();
}

Eigen::Vector3d ContinuousRotationVector(const Eigen::Vector3d& w,
                                         const Eigen::Vector3d& previous) {
  constexpr double kTwoPi = 2 * 3.14159265358979323846;
  const double angle = w.norm();
  Eigen::Vector3d axis;
  if (angle > 1e-9) {
    axis = w / angle;
  } else if (previous.norm() > 1e-9) {
    axis = previous.normalized();
  } else {
    return w;
  }
  // Along the axis the candidates are (angle + 2 pi k) axis: the nearest k to the projection of
  // previous, and its neighbours for the off-axis part.
  const double k0 = std::round((axis.dot(previous) - angle) / kTwoPi);
  Eigen::Vector3d best = w;
  for (double k = k0 - 1; k <= k0 + 1; ++k) {
    const Eigen::Vector3d candidate = (angle + kTwoPi * k) * axis;
    if ((candidate - previous).squaredNorm() < (best - previous).squaredNorm()) best = candidate;
  }
  return best;
}

std::array<Eigen::Vector3d, 3> FootContactPoints(const Skeleton& skeleton, bool left) {
  const Eigen::Vector3d ankle =
      skeleton.rest_joint_centre(left ? Part::kLeftFoot : Part::kRightFoot);
  const double s = StatureScale(skeleton);
  // Our bodies stand on y = 0 at rest; a skeleton placed elsewhere gets a floor 8 cm (for 1.75 m)
  // under the ankle.
  const double floor = (ankle.y() > 0.02 * s && ankle.y() < 0.2 * s) ? 0.0 : ankle.y() - 0.08 * s;
  return {Eigen::Vector3d(ankle.x(), floor, ankle.z() - 0.05 * s),   // heel
          Eigen::Vector3d(ankle.x(), floor, ankle.z() + 0.13 * s),   // ball
          Eigen::Vector3d(ankle.x(), floor, ankle.z() + 0.19 * s)};  // toe tip
}

double LowestFootHeight(const Skeleton& skeleton, const BodyPose& pose) {
  PosedSkeleton posed;
  posed.Compute(skeleton, pose);
  double lowest = std::numeric_limits<double>::infinity();
  for (bool left : {true, false}) {
    const Eigen::Isometry3d& world_from_rest =
        posed.world_from_rest(left ? Part::kLeftFoot : Part::kRightFoot);
    for (const Eigen::Vector3d& point : FootContactPoints(skeleton, left)) {
      lowest = std::min(lowest, (world_from_rest * point).y());
    }
  }
  return lowest;
}

namespace {

BvhSkeleton BvhSkeletonWithOrders(const Skeleton& skeleton, const MotionBvhOptions& options,
                                  const std::array<EulerOrder, kNumParts>& orders) {
  const double scale = options.units_per_metre;
  BvhSkeleton bvh;
  // Joints in depth-first order of our part tree; end sites after their part's children.
  std::vector<std::vector<int>> children(kNumParts);
  for (int p = 1; p < kNumParts; ++p) children[ParentIndex(p)].push_back(p);
  const double s = StatureScale(skeleton);
  auto end_site = [&](int p) -> Eigen::Vector3d {
    const Eigen::Vector3d& joint = skeleton.rest_joint_centres()[p];
    switch (PartFromIndex(p)) {
      case Part::kHead:
        return 2.0 * (HeadCentre(skeleton) - joint);
      case Part::kLeftHand:
      case Part::kRightHand: {
        const Eigen::Vector3d forearm = joint - skeleton.rest_joint_centres()[ParentIndex(p)];
        return 0.75 * forearm;
      }
      case Part::kLeftFoot:
      case Part::kRightFoot:
        return FootContactPoints(skeleton, PartFromIndex(p) == Part::kLeftFoot)[2] - joint;
      default:
        return Eigen::Vector3d(0, 0.1 * s, 0);
    }
  };
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const int p = stack.back();
    stack.pop_back();
    BvhJoint joint;
    joint.name = PartName(PartFromIndex(p));
    if (p == 0) {
      joint.parent = -1;
      joint.offset.setZero();  // the position channels hold the world root position
      joint.channels = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
    } else {
      joint.parent = bvh.FindJoint(PartName(PartFromIndex(ParentIndex(p))));
      joint.offset = scale * (skeleton.rest_joint_centres()[p] -
                              skeleton.rest_joint_centres()[ParentIndex(p)]);
    }
    for (int axis : orders[p]) joint.channels.push_back(RotationChannel(axis));
    bvh.joints.push_back(joint);
    const int index = bvh.num_joints() - 1;
    if (children[p].empty()) {
      BvhJoint tip;
      tip.name = joint.name + "_end";
      tip.parent = index;
      tip.end_site = true;
      tip.offset = scale * end_site(p);
      bvh.joints.push_back(tip);
    }
    for (auto it = children[p].rbegin(); it != children[p].rend(); ++it) stack.push_back(*it);
  }
  return bvh;
}

std::array<EulerOrder, kNumParts> DefaultOrders() {
  std::array<EulerOrder, kNumParts> orders;
  for (int p = 0; p < kNumParts; ++p) orders[p] = DefaultOrder(p);
  return orders;
}

// Per part, the Euler order whose middle angle stays furthest from +-90 degrees over the motion.
std::array<EulerOrder, kNumParts> BestOrders(const Skeleton& skeleton, const Motion& motion) {
  std::array<EulerOrder, kNumParts> orders = DefaultOrders();
  std::array<std::array<double, 6>, kNumParts> worst{};  // max |sin(middle angle)|
  std::array<Eigen::Matrix3d, kNumParts> local;
  for (const BodyPose& pose : motion.poses) {
    LocalRotations(skeleton, pose, &local);
    for (int p = 0; p < kNumParts; ++p) {
      for (int o = 0; o < 6; ++o) {
        const EulerOrder& order = kEulerOrders[o];
        const double e = ((order[1] - order[0] + 3) % 3 == 1) ? 1.0 : -1.0;
        worst[p][o] = std::max(worst[p][o], std::abs(e * local[p](order[0], order[2])));
      }
    }
  }
  for (int p = 0; p < kNumParts; ++p) {
    int best = -1;
    for (int o = 0; o < 6; ++o) {
      if (kEulerOrders[o] == DefaultOrder(p)) best = o;
    }
    // Keep the default unless another order is clearly better (stable files for most motions).
    for (int o = 0; o < 6; ++o) {
      if (worst[p][o] < worst[p][best] - 0.05) best = o;
    }
    orders[p] = kEulerOrders[best];
  }
  return orders;
}

}  // namespace

BvhSkeleton MotionBvhSkeleton(const Skeleton& skeleton, const MotionBvhOptions& options) {
  return BvhSkeletonWithOrders(skeleton, options, DefaultOrders());
}

Eigen::VectorXd MotionBvhFrame(const Skeleton& skeleton, const BvhSkeleton& bvh,
                               const BodyPose& pose, const MotionBvhOptions& options,
                               const Eigen::VectorXd* previous) {
  CHECK_EQ(bvh.num_channels(), kNumParts * 3 + 3) << "not a MotionBvhSkeleton";
  std::array<Eigen::Matrix3d, kNumParts> local;
  LocalRotations(skeleton, pose, &local);
  Eigen::VectorXd frame(bvh.num_channels());
  int channel = 0;
  for (const BvhJoint& joint : bvh.joints) {
    if (joint.end_site) continue;
    Part part;
    CHECK(PartFromName(joint.name, &part)) << joint.name;
    const int p = PartIndex(part);
    if (p == 0) {
      frame.head<3>() = options.units_per_metre * pose.head<3>();
      channel = 3;
    }
    const size_t first = joint.channels.size() - 3;
    const std::array<BvhChannel, 3> rotation_channels = {
        joint.channels[first], joint.channels[first + 1], joint.channels[first + 2]};
    Eigen::Vector3d previous_angles;
    if (previous != nullptr) previous_angles = previous->segment<3>(channel);
    frame.segment<3>(channel) = BvhEulerAngles(local[p], rotation_channels,
                                               previous != nullptr ? &previous_angles : nullptr);
    channel += 3;
  }
  return frame;
}

void MakeMotionBvh(const Skeleton& skeleton, const Motion& motion, const MotionBvhOptions& options,
                   BvhSkeleton* bvh, BvhMotion* bvh_motion) {
  *bvh = BvhSkeletonWithOrders(skeleton, options, BestOrders(skeleton, motion));
  bvh_motion->frame_time = 1.0 / motion.fps;
  bvh_motion->frames.resize(motion.num_frames(), bvh->num_channels());
  Eigen::VectorXd previous;
  for (int f = 0; f < motion.num_frames(); ++f) {
    const Eigen::VectorXd frame =
        MotionBvhFrame(skeleton, *bvh, motion.poses[f], options, f > 0 ? &previous : nullptr);
    bvh_motion->frames.row(f) = frame.transpose();
    previous = frame;
  }
}

Status WriteMotionBvh(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                      const MotionBvhOptions& options) {
  MOCAP_RETURN_IF_ERROR(ValidateMotion(motion).WithContext(path));
  if (!(options.units_per_metre > 0) || !std::isfinite(options.units_per_metre)) {
    return Status::Error(path + ": units_per_metre must be positive");
  }
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, motion, options, &bvh, &bvh_motion);
  return WriteBvh(path, bvh, bvh_motion);
}

Status WriteMotionBvh(const std::string& path, const Skeleton& skeleton, const Motion& motion) {
  return WriteMotionBvh(path, skeleton, motion, MotionBvhOptions());
}

Eigen::Vector3d CenterMotionHorizontally(int begin, int end, Motion* motion) {
  begin = std::clamp(begin, 0, motion->num_frames());
  end = std::clamp(end, begin, motion->num_frames());
  if (begin == end) return Eigen::Vector3d::Zero();
  Eigen::Vector3d low = motion->poses[begin].head<3>(), high = low;
  for (int f = begin; f < end; ++f) {
    low = low.cwiseMin(motion->poses[f].head<3>());
    high = high.cwiseMax(motion->poses[f].head<3>());
  }
  const Eigen::Vector3d shift(-0.5 * (low.x() + high.x()), 0.0, -0.5 * (low.z() + high.z()));
  for (BodyPose& pose : motion->poses) pose.head<3>() += shift;
  return shift;
}

}  // namespace mocap
