#pragma once

// The result folder of a tracked sequence (DESIGN.md §5, docs/sequence_format.md, "Result
// folder"): the one writer (mocap-track, TrackSequence's callers) and the one reader (mocap-eval,
// exports) of
//   RESULT/joints.csv    frame,time,joint,x,y,z       world metres, the 15 evaluation joints
//   RESULT/poses.csv     frame,time,<36 body DoFs>,<6 per extra camera>
//   RESULT/summary.json  TrackingSummary (below)
//   RESULT/motion.bvh    the tracked motion on the body's skeleton
// io knows nothing of bodies: the BVH arrives as text from the body module.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/sequence.h"

namespace mocap {

// summary.json's "format" marker: what makes a folder a result folder of ours.
constexpr const char* kResultFormat = "mocap-result";
constexpr int kResultFormatVersion = 2;

// A frame the tracker ran on but produced no joints for, and why ("nobody in view", "camera cam1
// has no frame at this time").
struct SkippedFrame {
  int frame = -1;
  std::string reason;
};

// What summary.json holds. Reading accepts files of older writers: a key that is absent leaves
// its field empty (std::nullopt, an empty list or string).
struct TrackingSummary {
  std::string format;  // kResultFormat when written by us (empty: an older writer)
  int format_version = 0;
  std::string writer;                             // e.g. "mocap-track"
  std::optional<int> frames;                      // frames with joints
  std::optional<std::vector<int>> reinit_frames;  // re-initialised after a failure
  std::vector<SkippedFrame> skipped_frames;
  std::vector<int> failed_frames;  // flagged by the failure detector
  // Frames in which a limb was lost at the final state (its distal parts seen through), and in
  // which the limb search recovered one (docs/tracking.md, "Lost limbs").
  std::vector<int> lost_limb_frames;
  std::vector<int> limb_recovery_frames;
  // Frames at which the heading check switched to a rival heading (docs/tracking.md, "Heading").
  std::vector<int> heading_switch_frames;
  // Frames at which the detector ran but the track explained the views better than every
  // detection and went on (docs/tracking.md, "The track as a candidate").
  std::vector<int> kept_track_frames;
  std::vector<std::string> cameras;
  std::optional<std::vector<double>> effective_ratio;  // per camera, mean over frames
  std::string temporal;
  std::string init;
  std::string body;
  struct Timing {
    double mean = 0, median = 0, p95 = 0;
  };
  std::optional<Timing> ms_per_frame;
  std::vector<std::pair<std::string, double>> stage_ms;  // mean per frame
  std::vector<std::pair<std::string, double>> term_ms;   // mean per frame
  double solver_iterations = 0.0;                        // mean per frame
  int threads = 0;
  double peak_memory_mb = 0.0;
  SourceIdentity sequence;
  // Live runs only (docs/live.md): frames the capture delivered, those dropped because the tracker
  // was busy (each also in skipped_frames), the capture-to-joints latency of tracked frames, and
  // the tracked frames whose pose solve stopped at its deadline ("A deadline per frame"; absent
  // in older summaries: 0).
  struct Live {
    int frames_captured = 0;
    int frames_dropped = 0;
    Timing latency_ms;
    int frames_cut = 0;
  };
  std::optional<Live> live;

  // One paragraph: frames, re-initialised / skipped / failed, effective ratios, speed.
  std::string BriefReport() const;
  std::string ToJson() const;
};

// Parses summary.json text (`name` for messages). Errors: not JSON, a key of the wrong type or
// a bad number, naming the key.
Status ParseTrackingSummary(const std::string& text, const std::string& name,
                            TrackingSummary* summary);
Status ReadTrackingSummary(const std::string& path, TrackingSummary* summary);

struct ResultFolder {
  JointTrack joints;
  PoseTrack poses;
  TrackingSummary summary;
  std::string motion_bvh;  // BVH text; empty = no motion.bvh
};

// The output kind of result folders: absent, empty, or holding only the files above with a
// summary.json of format kResultFormat. Anything else is refused: a result folder of an older
// writer (no marker) and files a user put into one are never deleted.
OutputKind ResultFolderKind();

// Writes the files into the existing folder `folder` (e.g. a StagedFolder's, begun with
// ResultFolderKind() before the work); the summary, with the format marker, last.
Status WriteResultFiles(const std::string& folder, const ResultFolder& result);
// The whole folder atomically (ReplaceFolderAtomically of WriteResultFiles).
Status WriteResultFolder(const std::string& dir, const ResultFolder& result);
// Reads joints.csv (required), poses.csv and summary.json (when present; motion_bvh stays
// empty). Every error is one line naming the file.
Status ReadResultFolder(const std::string& dir, ResultFolder* result);

}  // namespace mocap
