#pragma once

// The frames in which the subject turns after standing still (the second half of scan-pose),
// added to the fused cloud so that it shows the sides and the back (docs/shape.md): each frame's
// cloud is registered by fitting the pose of the body fitted to the still cloud (starting from
// the previous frame's pose), and each of its points is carried into the still pose by the
// skinning transform of its nearest vertex: through the rest pose, from the frame's pose to the
// still one.

#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"
#include "mocap/shape/scan_cloud.h"
#include "mocap/shape/shape_fit.h"

namespace mocap {

class SequenceReader;

struct TurnFrameOptions {
  // Every frame_step-th frame after the still ones (0: none), at most max_frames of them.
  int frame_step = 3;
  int max_frames = 60;
  // The pose fit of each frame (4 rounds from the previous frame's pose: the turn is slow).
  PoseFitOptions pose;
  // Frames whose pose fit ends with a larger point-to-plane rms are left out (a bad fit would
  // smear the cloud). Single Kinect v1 frames alone give 8-10 mm at 2.5 m.
  double max_rms_m = 0.02;
  // Points farther than this from the posed body are left out (a hand not followed).
  double max_distance_m = 0.03;
  // Points within this of the cloud given (the still frames') are left out: averaged over many
  // frames, that cloud is the better measurement (single Kinect frames are ~1 cm noisy at
  // 2.5 m); the turning frames fill in the sides and the back.
  double fill_distance_m = 0.02;
  // Each frame adds at most this many points (evenly subsampled): single frames are noisier than
  // the averaged still ones, and many frames see the same surface.
  int points_per_frame = 2000;

  TurnFrameOptions();
  Status Validate() const;
};

struct TurnFrameSummary {
  int frames_tried = 0;
  std::vector<int> frames_used;  // frame indices
  int points_added = 0;
};

// Registers `frames` (frame indices, in order; every camera must have each) with `body`, whose
// pose in the still cloud is `still_pose`, and appends their points, carried into the still
// pose, to *cloud where it has none (fill_distance_m). Each frame's cameras become new entries of
// cloud->camera_centres (moved with the person's pelvis), so "which surface could a camera see"
// stays true. Errors: unreadable or missing frames, invalid options.
Status AddTurnFrames(const SequenceReader& reader, const std::vector<int>& frames,
                     const ScanCloudOptions& cloud_options, const BodyModel& body,
                     const BodyPose& still_pose, const TurnFrameOptions& options, ScanCloud* cloud,
                     TurnFrameSummary* summary);

}  // namespace mocap
