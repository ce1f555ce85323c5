#pragma once

// Anatomical joint angles of tracked poses in an ISB-style joint coordinate convention
// (docs/outputs.md, "Joint angles", gives every axis and sign).
//
// Every part has an anatomical frame fixed to it, built from the rest skeleton as ISB builds
// frames from landmarks: X points to the subject's left (medio-lateral), Y up along the segment
// (toward its proximal joint), Z forward (X x Y). Trunk parts (abdomen, chest, head) use the
// skeleton frame; the pelvis X runs from the right to the left hip joint. Thigh and shank take X
// from the knee's flexion axis (the femoral epicondyles in ISB), upper arm and forearm from the
// elbow's; their Y is the segment's joint-to-joint line made perpendicular to X. The foot and
// the hand take the frames of the shank and the forearm (neutral = the rest pose).
//
// A joint's angles decompose the distal frame in the proximal one as intrinsic rotations about
// X (flexion), then the floating Z (ab/adduction), then the distal Y (axial rotation):
// R = Rx(a) Rz(b) Ry(c), the Grood & Suntay / ISB order; the anatomical names and signs
// (mirrored so that left and right mean the same) are applied per joint. The pelvis is relative
// to the world: R = Ry(rotation) Rz(obliquity) Rx(tilt) (rotation first, Baker 2001), so any
// heading is free of gimbal lock. Angles are degrees, unwrapped over time.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"

namespace mocap {

// The angle columns in output order: pelvis_tilt, pelvis_obliquity, pelvis_rotation, lumbar_*,
// thoracic_*, neck_* (flexion, bending, rotation), then per side (left, right) hip (flexion,
// adduction, rotation), knee (flexion, adduction, rotation), ankle (dorsiflexion, inversion,
// rotation), shoulder (flexion, adduction, rotation), elbow (flexion, adduction, pronation),
// wrist (flexion, adduction, rotation): 48 names.
const std::vector<std::string>& JointAngleNames();

// The rest anatomical frame of every part (columns X, Y, Z in rest coordinates).
struct AnatomicalFrames {
  std::array<Eigen::Matrix3d, kNumParts> rest;
};
// Errors: a segment whose joint-to-joint line is parallel to its flexion axis (no frame).
Status MakeAnatomicalFrames(const Skeleton& skeleton, AnatomicalFrames* frames);

// The 48 angles (degrees, in JointAngleNames() order) of one pose, each in (-180, 180].
Eigen::VectorXd JointAnglesOfPose(const Skeleton& skeleton, const AnatomicalFrames& frames,
                                  const BodyPose& pose);

// Angles over frames: values[i] for frames[i]; pelvis_positions[i] the root joint centre (world
// metres, our axes).
struct JointAngleTrack {
  std::vector<std::string> names;
  std::vector<int> frames;
  std::vector<double> times;
  std::vector<Eigen::VectorXd> degrees;
  std::vector<Eigen::Vector3d> pelvis_positions;
};
// Each angle is unwrapped over consecutive rows (a multiple of 360 added to stay within 180 of
// the previous row), so a subject that keeps turning has a pelvis rotation past 180.
Status ComputeJointAngleTrack(const Skeleton& skeleton, const std::vector<int>& frames,
                              const std::vector<double>& times, const std::vector<BodyPose>& poses,
                              JointAngleTrack* track);

}  // namespace mocap
