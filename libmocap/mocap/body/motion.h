#pragma once

// A motion of our body: a pose per frame at a fixed rate, with its two file forms — the poses CSV
// of DESIGN.md §5 (frame,time,<36 DoF names>) and a BVH of the body's own skeleton.

#include <string>
#include <vector>

#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"
#include "mocap/io/bvh.h"

namespace mocap {

struct Motion {
  double fps = 30;              // frames per second; frame i is at time i / fps
  std::vector<BodyPose> poses;  // the 36 DoFs of skeleton.h per frame

  int num_frames() const { return static_cast<int>(poses.size()); }
  double duration() const { return poses.size() > 1 ? (poses.size() - 1) / fps : 0.0; }
};

// Positive finite fps, at least one frame, finite values; the message says what is wrong.
Status ValidateMotion(const Motion& motion);
// Every frame within the skeleton's limits (root DoFs are unlimited); *first_bad (optional) gets
// the first frame that is not, -1 when all are.
bool MotionWithinLimits(const Skeleton& skeleton, const Motion& motion, double tolerance = 1e-9,
                        int* first_bad = nullptr);

// poses.csv: header frame,time,<the 36 DoF names of the skeleton in layout order>, one row per
// frame, time = frame / fps. Written atomically.
Status WriteMotionCsv(const std::string& path, const Skeleton& skeleton, const Motion& motion);
// Reads a poses CSV: every DoF column must be present (in any order; further columns, e.g. the
// extra cameras of a tracking result, are ignored); frames must be evenly spaced in time (the fps
// comes from the times; 30 for a single frame). Errors name the file and, where there is one, the
// line.
Status ReadMotionCsv(const std::string& path, const Skeleton& skeleton, Motion* motion);

struct MotionBvhOptions {
  // BVH units per metre: 1 writes metres (our unit); 100 writes centimetres, which some tools
  // (MotionBuilder, Maya) assume.
  double units_per_metre = 1.0;
};

// The BVH skeleton of our body: the 16 parts as joints named by PartName() ("pelvis", ...,
// "right_foot"), offsets from the rest joint centres, the root with 6 channels
// (Xposition Yposition Zposition Yrotation Xrotation Zrotation) and every other part with 3
// rotation channels (in an Euler order per joint chosen away from its gimbal lock), plus end sites
// at the head top, finger ends and toes.
BvhSkeleton MotionBvhSkeleton(const Skeleton& skeleton, const MotionBvhOptions& options = {});
// The BVH channel values of one pose (the exact Euler decomposition of every joint's rotation, so
// BVH forward kinematics reproduces our joint positions); `previous` (optional, the previous
// frame's values) picks the Euler solution nearest to it, so channels stay continuous in time.
Eigen::VectorXd MotionBvhFrame(const Skeleton& skeleton, const BvhSkeleton& bvh,
                               const BodyPose& pose, const MotionBvhOptions& options = {},
                               const Eigen::VectorXd* previous = nullptr);
// Writes the motion as a BVH of our skeleton (atomically).
Status WriteMotionBvh(const std::string& path, const Skeleton& skeleton, const Motion& motion);
Status WriteMotionBvh(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                      const MotionBvhOptions& options);
// The same in memory.
void MakeMotionBvh(const Skeleton& skeleton, const Motion& motion, const MotionBvhOptions& options,
                   BvhSkeleton* bvh, BvhMotion* bvh_motion);

// Shifts the whole motion horizontally (world x and z; y is up) so that the bounding box of the
// root's positions over frames [begin, end) (clamped to the motion) is centred on x = z = 0, the
// point a rig is aimed at: clips recorded walking across a large studio then stay inside the
// cameras' view as far as their extent allows. Returns the shift applied (x, 0, z).
Eigen::Vector3d CenterMotionHorizontally(int begin, int end, Motion* motion);

// The rotation vector of the same rotation as w (w + 2 pi k w/|w| for an integer k) nearest to
// `previous`: keeps a root rotation continuous over frames, its length passing pi when the body
// turns on. A zero w takes the direction of `previous`.
Eigen::Vector3d ContinuousRotationVector(const Eigen::Vector3d& w, const Eigen::Vector3d& previous);

// The rest positions (on the foot part) of the heel, the ball and the toe tip of a foot, on the
// floor in the rest pose: what touches the ground. Used to keep feet on the floor.
std::array<Eigen::Vector3d, 3> FootContactPoints(const Skeleton& skeleton, bool left);
// Lowest world height of the foot contact points of both feet in a pose.
double LowestFootHeight(const Skeleton& skeleton, const BodyPose& pose);

}  // namespace mocap
