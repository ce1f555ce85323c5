#pragma once

// Test helper shared by the writers of io/bvh_threejs_test and body/motion_bvh_threejs_test:
// what an independent importer must find in a BVH file, as JSON (joint count with end sites,
// frame count, frame time, and our forward-kinematics joint positions on three frames).

#include <cstdio>
#include <string>

#include "mocap/io/bvh.h"

namespace mocap {

inline std::string BvhThreejsExpectation(const BvhSkeleton& skeleton, const BvhMotion& motion) {
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "%.17g", motion.frame_time);
  std::string json = "{\"joints\": " + std::to_string(skeleton.num_joints()) +
                     ", \"frames\": " + std::to_string(motion.num_frames()) +
                     ", \"frame_time\": " + buffer + ", \"checks\": [";
  const int last = motion.num_frames() - 1;
  const int frames[] = {0, last / 2, last};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3Xd positions =
        BvhGlobalPositions(skeleton, motion.frames.row(frames[k]).transpose());
    json += std::string(k > 0 ? ", " : "") + "{\"frame\": " + std::to_string(frames[k]) +
            ", \"positions\": [";
    for (int j = 0; j < positions.cols(); ++j) {
      std::snprintf(buffer, sizeof(buffer), "%s[%.9g, %.9g, %.9g]", j > 0 ? ", " : "",
                    positions(0, j), positions(1, j), positions(2, j));
      json += buffer;
    }
    json += "]}";
  }
  return json + "]}\n";
}

}  // namespace mocap
