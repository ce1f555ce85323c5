#pragma once

// The sequence driver (docs/tracking.md, "Tracking a sequence"): everything between a FrameSource
// and a tracking result, so that a tool or a user program is options plus one call:
//
//   mocap::SequenceFrameSource source;
//   MOCAP_RETURN_IF_ERROR(source.Open("SEQ"));
//   mocap::SequenceTrackingResult result;
//   MOCAP_RETURN_IF_ERROR(mocap::TrackSequence(&source, body, {}, nullptr, &result));
//   std::cout << result.summary.BriefReport() << "\n";
//
// Per frame: the frame source's next synchronised frame -> (first frame, or after a failure)
// initialisation by the pose detector, the truth or a given pose -> Tracker::Track -> the
// callback (progress, live preview, incremental writing) -> joints, poses and statistics.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/body/motion.h"
#include "mocap/core/status.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/result_io.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/tracking/tracker.h"

namespace mocap {

class PoseDetector;

enum class InitMode {
  kAuto,   // the pose detector (the shipped body-part forest unless another is given)
  kTruth,  // the first tracked frame's row of a poses CSV (SEQ/truth/poses.csv): tests only
  kPose,   // a given pose
};
const char* InitModeName(InitMode mode);                         // "auto", "truth", "pose"
bool InitModeFromName(const std::string& name, InitMode* mode);  // false for other names

struct SequenceTrackerOptions {
  TrackerOptions tracker;
  // Rig cameras tracked, in this order (the first fixes the world); empty = all.
  std::vector<int> cameras;
  InitMode init = InitMode::kAuto;
  // kAuto: the body-part forest file; "" = the shipped one (FindShippedForest()). Ignored when a
  // detector is passed to TrackSequence.
  std::string detector_path;
  // kTruth: the poses CSV whose row for the first tracked frame starts the tracker (nothing after
  // that frame is read from it).
  std::string truth_poses_path;
  // kPose: the pose the first tracked frame starts from.
  BodyPose initial_pose = BodyPose::Zero();
  // When set, the calibration to track with instead of the source's rig: the same cameras in the
  // same order (mocap-calibrate tracks an uncalibrated camera in a world of its own, and the rig
  // refinement tracks with each pass's rig).
  std::optional<CameraRig> rig;
  // Learn every tracked camera's background from the source before tracking
  // (FrameSource::SampleDepthFrames; a source that cannot be read ahead tracks without one)...
  bool learn_backgrounds = true;
  // ... unless given here: one per tracked camera (metres, 0 = unknown; LearnBackgrounds).
  std::vector<FloatImage> backgrounds;
  // Live sources (frames with a capture time): each frame's solve stops before it would end
  // later than this many frame intervals after the frame's capture (SolverOptions::deadline;
  // docs/live.md, "A deadline per frame"). By then the next frame is waiting and the one after
  // it is due: a longer solve would drop it. 0 = no deadline. Recorded sequences never have one.
  double live_deadline_intervals = 1.8;
  // Names recorded in the summary.
  std::string writer = "libmocap";
  std::string body_name;

  Status Validate() const;
};

// What the callback sees of each frame.
struct SequenceFrameReport {
  const MultiFrame* frame = nullptr;           // as the source delivered it
  const TrackerFrameResult* result = nullptr;  // nullptr for a skipped frame
  Tracker* tracker = nullptr;                  // e.g. for Tracker::RenderOverlay
  std::string skip_reason;                     // why the frame has no joints (result == nullptr)
  int frames_done = 0;    // frames read so far, this one and those a live source dropped included
  int frames_total = -1;  // the source's num_frames() (-1: unknown)
  // Live sources: milliseconds from the frame's capture to its joints (-1: not live or skipped).
  double latency_ms = -1.0;
};

// The skipped_frames reason of a frame a live source dropped (docs/live.md).
inline constexpr const char* kDroppedFrameReason =
    "dropped: captured while the tracker was busy with an earlier frame (live)";
// Returning an error stops the run with that status (e.g. Status::Cancelled).
using SequenceFrameCallback = std::function<Status(const SequenceFrameReport& report)>;

struct SequenceTrackingResult {
  JointTrack joints;  // the 15 evaluation joints of every tracked frame
  PoseTrack poses;    // 36 body DoFs and 6 per extra camera, named
  Motion motion;      // the body poses at the rig's fps
  TrackingSummary summary;
};

// Tracks every frame of `source` with `body` (both must outlive the call). `detector` (optional,
// not owned) replaces the one kAuto would load. Frames in which a tracked camera has no image
// are skipped with a reason, as are frames before the first detection (nobody in view yet).
// Errors: invalid options, an unreadable frame, a missing forest or truth row, a callback's error,
// and a source in which no frame could be tracked (NotFound).
Status TrackSequence(FrameSource* source, const BodyModel& body,
                     const SequenceTrackerOptions& options, const SequenceFrameCallback& callback,
                     SequenceTrackingResult* result, PoseDetector* detector = nullptr);

// Whether tracking with these options reads colour images (a configured term that needs them, or
// the overlay): a sequence source need not decode colour otherwise (~5 ms per image).
bool TrackingUsesColor(const TrackerOptions& options);

// The result as a result folder's contents (motion.bvh in our skeleton's BVH).
ResultFolder MakeResultFolder(const Skeleton& skeleton, const SequenceTrackingResult& result);

// Learns each camera's background from the source itself (docs/tracking.md): up to
// options.max_frames depth frames sampled evenly over all the camera's frames, "the farthest
// stable depth" per pixel (BackgroundModel). `cameras` are rig camera indices. Errors: unreadable
// frames; NotFound from a source that cannot be read ahead.
Status LearnBackgrounds(FrameSource* source, const std::vector<int>& cameras,
                        const BackgroundModelOptions& options,
                        std::vector<FloatImage>* backgrounds);

}  // namespace mocap
