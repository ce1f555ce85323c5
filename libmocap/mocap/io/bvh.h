#pragma once

// Biovision Hierarchy (BVH) motion files: a general reader and writer, and forward kinematics.
//
// Conventions (those of the common importers: Blender, three.js, MotionBuilder):
// - A joint's local transform is T(offset + position channels) * R, where R composes the rotation
//   channels in the order they are listed, as intrinsic rotations: R = R_c1 * R_c2 * R_c3. So
//   "CHANNELS 3 Zrotation Xrotation Yrotation" means R = Rz * Rx * Ry. Angles are in degrees.
// - Position channels are added to the joint's OFFSET (for the usual root with a zero offset
//   they are the root position).
// - Units are whatever the file uses (centimetres, inches, metres, ...): nothing is converted.
// - "End Site" blocks become joints without channels, named "<parent name>_end" with end_site set,
//   so forward kinematics also gives the tips (head top, toe ends, finger tips).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/status.h"

namespace mocap {

enum class BvhChannel : uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation,
};

// "Xposition", ..., "Zrotation".
const char* BvhChannelName(BvhChannel channel);
// False for unknown names (the match is exact, as in the files).
bool BvhChannelFromName(const std::string& name, BvhChannel* channel);

struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhSkeleton::joints; -1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent joint, in its frame
  std::vector<BvhChannel> channels;                  // in file order; empty for end sites
  bool end_site = false;                             // written as "End Site"
};

// The HIERARCHY part. Joints are in file order (depth first), so a parent always comes before
// its children. Several roots are allowed.
struct BvhSkeleton {
  std::vector<BvhJoint> joints;

  int num_joints() const { return static_cast<int>(joints.size()); }
  // Total number of channels, i.e. the number of values in one frame.
  int num_channels() const;
  // Index of the joint's first channel in a frame, for every joint (end sites get the index where
  // their channels would start).
  std::vector<int> ChannelOffsets() const;
  // Index of a joint by name, -1 when unknown (end sites too, by their "<parent>_end" name).
  int FindJoint(const std::string& name) const;
  // Structure checks the writer relies on: parents before children, end sites are leaves without
  // channels, no repeated channel in a joint, finite offsets, non-empty names without whitespace.
  Status Validate() const;
};

// The MOTION part: one row per frame, one column per channel (rotations in degrees).
struct BvhMotion {
  double frame_time = 1.0 / 30.0;  // seconds
  Eigen::MatrixXd frames;          // num_frames x num_channels

  int num_frames() const { return static_cast<int>(frames.rows()); }
  double fps() const { return 1.0 / frame_time; }
};

// Reads a .bvh file. Errors name the file and the line ("walk.bvh:12: unknown channel 'Xrot'").
Status ReadBvh(const std::string& path, BvhSkeleton* skeleton, BvhMotion* motion);
// The same from text; `source_name` stands for the file name in messages.
Status ParseBvh(const std::string& text, const std::string& source_name, BvhSkeleton* skeleton,
                BvhMotion* motion);

// Writes a .bvh file atomically (temp file + rename), with tab indentation and values printed
// with 12 significant digits. The skeleton must validate and the frame width must match.
Status WriteBvh(const std::string& path, const BvhSkeleton& skeleton, const BvhMotion& motion);
std::string FormatBvh(const BvhSkeleton& skeleton, const BvhMotion& motion);

// Local rotation of a joint for the given frame values (the joint's own slice of a frame).
Eigen::Matrix3d BvhJointRotation(const std::vector<BvhChannel>& channels, const double* values);

// The inverse for three rotation channels: Euler angles in degrees, in channel order, with
// rotation == R_c1 * R_c2 * R_c3 exactly. Of the two solutions and their multiples of 360 degrees,
// the one nearest `previous_degrees` when given (so angles stay continuous over frames), else the
// one with the middle angle in [-90, 90] and the others in (-180, 180]. At gimbal lock the first
// angle is taken from `previous_degrees` (or 0).
Eigen::Vector3d BvhEulerAngles(const Eigen::Matrix3d& rotation,
                               const std::array<BvhChannel, 3>& channels,
                               const Eigen::Vector3d* previous_degrees = nullptr);

// Forward kinematics of one frame: world_from_joint for every joint (rotation = the joint's
// global orientation, translation = its global position). `frame` has num_channels() values;
// the rest pose is a frame of zeros. The output is resized; reuse it to avoid allocation.
void BvhForwardKinematics(const BvhSkeleton& skeleton,
                          const Eigen::Ref<const Eigen::VectorXd>& frame,
                          std::vector<Eigen::Isometry3d>* world_from_joint);
// Global joint positions of one frame, 3 x num_joints.
Eigen::Matrix3Xd BvhGlobalPositions(const BvhSkeleton& skeleton,
                                    const Eigen::Ref<const Eigen::VectorXd>& frame);
// Global joint positions in the rest pose (offsets accumulated, all channels zero).
Eigen::Matrix3Xd BvhRestPositions(const BvhSkeleton& skeleton);

}  // namespace mocap
