#pragma once

// Pairs the joints two cameras saw (joints.csv tracks, io/motion_csv.h, each in its own camera's
// frame) into the frames x joints arrays AbsoluteOrientationFromJoints takes.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/io/motion_csv.h"

namespace mocap {

// Frames present in both tracks (by frame number) and joints present in both (by name, in the
// order of `source`). Errors when no frame or fewer than 3 joints are common. `joint_names` may be
// null.
Status PairJointTracks(const JointTrack& source, const JointTrack& target,
                       std::vector<std::vector<Eigen::Vector3d>>* source_joints,
                       std::vector<std::vector<Eigen::Vector3d>>* target_joints,
                       std::vector<std::string>* joint_names = nullptr);

}  // namespace mocap
