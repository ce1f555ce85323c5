#pragma once

// Joint-position metrics of DESIGN.md §6 (what `mocap-eval` computes; docs/metrics.md says
// exactly how, with the decisions taken).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/result_io.h"

namespace mocap {

enum class Align {
  kNone,   // compare in the truth's world frame as they are
  kRigid,  // first fit one rotation + translation (no scale) from result to truth
};
const char* AlignName(Align align);                         // "none", "rigid"
bool AlignFromName(const std::string& name, Align* align);  // false for other names

struct EvalOptions {
  Align align = Align::kNone;
  // PCK threshold: a joint estimate counts as correct within this distance (DESIGN: 10 cm).
  double pck_threshold_m = 0.10;
  // Only result frames with begin_frame <= frame < end_frame (end_frame < 0: no upper bound)
  // are evaluated (EvaluateRun), e.g. the frames after a recovery.
  int begin_frame = 0;
  int end_frame = -1;
  // EvaluateRun compares the result's recorded sequence (summary.json "sequence") with a truth
  // sequence folder: other frames (another recording) are an error unless this is set; another
  // rig.yaml only (the same recording, calibrated otherwise) is a warning.
  bool allow_other_sequence = false;
};

struct EvalReport {
  int frames = 0;  // frames evaluated (in both result and truth)
  // Result frames skipped because the truth has no such frame (gaps in optical mocap).
  int frames_without_truth = 0;
  // Truth frames inside the result's span that the result lacks because the tracker skipped them
  // (EvaluateRun: listed in summary.json skipped_frames, e.g. nobody in view). Not evaluated.
  int frames_skipped_by_tracker = 0;
  std::vector<std::string> joint_names;  // EvaluationJointNames(): the 15, canonical order
  double mpjpe_mm = 0;                   // mean over frames and the 15 joints
  double mpjpe13_mm = 0;                 // the same without the ankles
  std::vector<double> per_joint_mm;      // mean over frames, per joint
  double mpjpe_offset_corrected_mm = 0;  // after removing each joint's mean offset (pelvis frame)
  std::vector<double> per_joint_offset_corrected_mm;
  double pck10 = 0;  // share (0..1) of joint estimates within the threshold
  std::vector<double> per_joint_pck10;
  double pck_threshold_m = 0.10;
  // Each joint's mean offset (result - truth) in the truth pelvis frame (x left, y up,
  // z forward), metres: what the offset correction removed.
  std::vector<Eigen::Vector3d> per_joint_offset;
  Align align = Align::kNone;
  Eigen::Matrix4d alignment = Eigen::Matrix4d::Identity();  // truth_from_result (kRigid)
  // From summary.json when present.
  std::optional<std::vector<double>> effective_ratio;
  std::optional<double> reinit_fraction;  // len(reinit_frames) / frames
  std::optional<TrackingSummary::Timing> ms_per_frame;
  // What the reader should know, one line each (e.g. the result was tracked with another rig).
  std::vector<std::string> warnings;
};

// Compares two joint tracks, matching frames by frame number. Both must hold all 15
// evaluation joints with finite positions. The frames evaluated are the result's frames that the
// truth has; a truth frame inside the result's span [first, last] that the result lacks is an
// error (a tracker must report every frame it ran on), as is no overlap at all. Errors say
// "result" or "truth" and the frame / joint; EvaluateRun adds the file names.
Status Evaluate(const JointTrack& result, const JointTrack& truth, const EvalOptions& options,
                EvalReport* report);

// Reads the result folder (ReadResultFolder), the truth (TRUTH/truth/joints.csv when `truth` is a
// folder, else `truth` itself as a joints.csv), checks that the result came from that sequence
// (see EvalOptions::allow_other_sequence), and evaluates. Every error is one line naming the file.
Status EvaluateRun(const std::string& result_dir, const std::string& truth,
                   const EvalOptions& options, EvalReport* report);

// The JSON of DESIGN.md §6: exactly mpjpe_mm, mpjpe13_mm, per_joint_mm, mpjpe_offset_corrected_mm,
// pck10, effective_ratio, reinit_fraction, ms_per_frame, frames (null where the summary gave
// nothing), plus alignment (4x4, row by row) with Align::kRigid.
std::string EvalReportToJson(const EvalReport& report);

// What mocap-eval --json writes: an existing file is replaced only when it is such a JSON of ours
// ("format": "mocap-eval").
OutputKind EvalJsonKind();
Status WriteEvalJson(const std::string& path, const EvalReport& report);

// A readable table: per joint error, offset-corrected error and PCK, then the means.
std::string FormatEvalTable(const EvalReport& report);

// The per-joint error chart (after the paper's Fig. 9): one pair of bars per joint (error and
// offset-corrected error, mm) and the means as lines, written atomically as PNG.
Status WriteErrorChart(const EvalReport& report, const std::string& png_path);

// Kabsch / Umeyama without scale: the rotation and translation minimising
// sum |R source_i + t - target_i|^2 (3 x N each), as truth_from_result style a 4x4. An error
// when the points are fewer than 3 or (nearly) collinear.
Status FitRigidTransform(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                         Eigen::Matrix4d* target_from_source);

}  // namespace mocap
