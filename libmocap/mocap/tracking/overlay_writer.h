#pragma once

// The fit pictures of a tracked sequence (mocap-track --overlay DIR; docs/tracking.md): per frame
// and camera the observed depth tinted by region (Tracker::RenderOverlay) as
// DIR/<camera>/000000.png, and where the camera has colour registered to depth the model over the
// colour image as DIR/<camera>/color_000000.png. The folder is written beside DIR and swapped in
// when the run ends (atomic_output.h), and only ever replaces a folder of overlays of ours
// (DIR/overlay.json marks it).
//
// mocap-track --overlay-video FILE.mp4: the same depth pictures of every tracked camera side by
// side (one camera: its picture alone), one video frame per tracked frame at the rig's frame
// rate, MPEG-4 (OpenCV videoio, FFmpeg's mp4v). The video is encoded into a private temporary
// folder, then put in place with ReplaceFileAtomically; a top-level ISO-BMFF 'free' box at its
// end ("libmocap mocap-track overlay video", ignored by players) marks it as ours.

#include <memory>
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
// Overlay videos: an .mp4 whose top-level boxes include our 'free' marker box.
OutputKind OverlayVideoKind();

class OverlayWriter {
 public:
  OverlayWriter();
  ~OverlayWriter();

  // Checks `dir` and starts the temporary folder. `cameras` are the tracked cameras' rig indices
  // (SequenceTrackerOptions::cameras, all when empty).
  Status Begin(const std::string& dir, const CameraRig& rig, const std::vector<int>& cameras);
  // Checks `path` (an .mp4, absent or a video of ours) and opens the video in a temporary folder.
  // Either Begin, or both, before the first Write.
  Status BeginVideo(const std::string& path, const CameraRig& rig, const std::vector<int>& cameras);
  // The pictures of one tracked frame (nothing for a skipped one, nothing when not begun).
  Status Write(const SequenceFrameReport& report);
  // Swaps the folder in and puts the video in place (each when begun).
  Status Commit();

 private:
  struct Video;  // the OpenCV writer (overlay_writer.cc)

  bool folder_ = false;
  std::unique_ptr<Video> video_;
  StagedFolder staged_;
  CameraRig rig_;
  std::vector<int> cameras_;
  ColorImage picture_;
};

}  // namespace mocap
