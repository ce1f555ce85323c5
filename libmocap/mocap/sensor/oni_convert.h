#pragma once

// .oni recordings (one per camera) to a sequence folder: what mocap-convert does.

#include <functional>
#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/io/rig_io.h"

namespace mocap {

struct OniConvertOptions {
  // A rig.yaml for the cameras (one per input, in order; extrinsics may be missing). Empty: the
  // intrinsics come from each stream's fields of view, camera i is named "cam<i>", camera 0 is
  // the world frame (identity) and the others have no extrinsics until mocap-calibrate.
  std::string rig_path;
  // Copy the colour streams too.
  bool color = true;
  // Called after each frame written: (frames done, frames in all).
  std::function<void(int, int)> progress;
};

struct OniConvertSummary {
  std::vector<int> frames;          // per camera
  std::vector<int> dropped_frames;  // per camera, frames the player skipped
  bool needs_calibration = false;   // some camera has no world_from_camera
  CameraRig rig;                    // as written to SEQ/rig.yaml
};

// Reads every recording in order and writes SEQ/ (DESIGN.md §5). Each file's timestamps start
// at 0 with its first depth frame: separate recordings are assumed to have started together.
Status ConvertOniToSequence(const std::vector<std::string>& inputs, const std::string& out_dir,
                            const OniConvertOptions& options, OniConvertSummary* summary);

}  // namespace mocap
