#pragma once

// Finding the frames in which the subject stands still (docs/shape.md): a frame's motion score
// is the share of the person's pixels whose depth changed beyond the sensor noise since `lag`
// frames before, in the camera where it is largest; the still frames are the longest run of
// frames whose score stays near the sequence's quietest.

#include <string>
#include <vector>

#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

class SequenceReader;

struct StillFrameOptions {
  // Frames compared: t against t - lag (a slow turn moves the surface by only millimetres from
  // one frame to the next, below the noise).
  int lag = 10;
  // A pixel changed when its depth differs by more than max(min_change_m, change_sigmas *
  // sqrt(2) * KinectAxialNoiseSigma(z)), or when it is the person's in one frame only.
  double min_change_m = 0.03;
  double change_sigmas = 3.0;
  // Pixels count as the person's when their world point is within capture_radius_m of the
  // vertical through the point the cameras look at and at least floor_margin_m above the floor.
  double capture_radius_m = 1.2;
  double floor_margin_m = 0.1;
  // Every stride-th pixel in x and y is compared.
  int stride = 2;
  // The scores are smoothed by a running median over this many frames (odd), which removes
  // single-frame noise spikes; a frame is then still when its score is at most
  // still_factor * q + still_margin, q the 10th percentile of the scores (the noise floor: the
  // share of pixels that change with the sensor noise alone, ~9 % at 2.5 m with Kinect v1 noise).
  int median_frames = 5;
  double still_factor = 1.1;
  double still_margin = 0.005;
  // A noise floor above this means the subject never stands still (or the scene is not a
  // person in front of depth cameras).
  double max_still_score = 0.2;
  // The run must hold at least this many frames.
  int min_frames = 5;

  Status Validate() const;
};

// Share (0..1) of the person's pixels that changed between two depth images of one camera
// (uint16 mm, same size); `mask_world` is the world position test of StillFrameOptions, applied
// through the caller's `is_person` image (1 = inside the capture region in either frame).
double DepthChangeScore(const DepthImage& before, const DepthImage& after,
                        const LabelImage& is_person, const StillFrameOptions& options);

// The longest run [*begin, *end) of frames whose (median-smoothed) score passes the still test;
// scores[i] < 0 marks a frame that cannot be used (missing in a camera), which breaks a run.
// Errors: no run of min_frames frames.
Status LongestStillRun(const std::vector<double>& scores, const StillFrameOptions& options,
                       int* begin, int* end);

// The motion score of every frame of the sequence (positions in camera 0's frame list; the first
// `lag` frames are scored against frame `lag`), then LongestStillRun. *frame_indices gets the
// frame indices (the `index` column) of the still run. Errors: unreadable frames, no still run.
Status FindStillFrames(const SequenceReader& reader, const StillFrameOptions& options,
                       std::vector<int>* frame_indices, std::vector<double>* scores = nullptr);

}  // namespace mocap
