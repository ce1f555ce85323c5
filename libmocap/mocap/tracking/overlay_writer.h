#pragma once

// The fit pictures of a tracked sequence (mocap-track --overlay DIR; docs/tracking.md): per frame
// and camera the observed depth tinted by region (Tracker::RenderOverlay) as
// DIR/<camera>/000000.png, and where the camera has colour registered to depth the model over the
// colour image as DIR/<camera>/color_000000.png. The folder is written beside DIR and swapped in
// when the run ends (atomic_output.h), and only ever replaces a folder of overlays of ours
// (DIR/overlay.json marks it).

#include <string>
#include <vector>

#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"
#include "mocap/io/rig_io.h"
#include "mocap/tracking/sequence_tracker.h"

namespace mocap {

// Overlay folders for cameras of these names.
OutputKind OverlayFolderKind(const std::vector<std::string>& camera_names);

class OverlayWriter {
 public:
  // Checks `dir` and starts the temporary folder. `cameras` are the tracked cameras' rig indices
  // (SequenceTrackerOptions::cameras, all when empty).
  Status Begin(const std::string& dir, const CameraRig& rig, const std::vector<int>& cameras);
  // The pictures of one tracked frame (nothing for a skipped one).
  Status Write(const SequenceFrameReport& report);
  // Swaps the folder in.
  Status Commit();

 private:
  StagedFolder staged_;
  CameraRig rig_;
  std::vector<int> cameras_;
  ColorImage picture_;
};

}  // namespace mocap
