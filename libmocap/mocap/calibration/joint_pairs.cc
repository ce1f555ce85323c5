#include "mocap/calibration/joint_pairs.h"

#include <glog/logging.h>

namespace mocap {

Status PairJointTracks(const JointTrack& source, const JointTrack& target,
                       std::vector<std::vector<Eigen::Vector3d>>* source_joints,
                       std::vector<std::vector<Eigen::Vector3d>>* target_joints,
                       std::vector<std::string>* joint_names) {
  CHECK(source_joints != nullptr);
  CHECK(target_joints != nullptr);
  std::vector<int> source_index, target_index;
  std::vector<std::string> names;
  for (size_t j = 0; j < source.joint_names.size(); ++j) {
    const int t = target.JointIndex(source.joint_names[j]);
    if (t < 0) continue;
    source_index.push_back(static_cast<int>(j));
    target_index.push_back(t);
    names.push_back(source.joint_names[j]);
  }
  if (names.size() < 3) {
    return Status::Error("joint tracks: only " + std::to_string(names.size()) +
                         " joints in common, at least 3 needed");
  }
  source_joints->clear();
  target_joints->clear();
  for (int row = 0; row < source.num_frames(); ++row) {
    const int other = target.FindFrame(source.frames[row]);
    if (other < 0) continue;
    std::vector<Eigen::Vector3d> s, t;
    for (size_t k = 0; k < names.size(); ++k) {
      s.push_back(source.positions[row][source_index[k]]);
      t.push_back(target.positions[other][target_index[k]]);
    }
    source_joints->push_back(std::move(s));
    target_joints->push_back(std::move(t));
  }
  if (source_joints->empty()) return Status::Error("joint tracks: no frame number in common");
  if (joint_names != nullptr) *joint_names = std::move(names);
  return Status::Ok();
}

}  // namespace mocap
