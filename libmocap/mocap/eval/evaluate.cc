#include "mocap/eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "mocap/geometry/absolute_orientation.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace fs = std::filesystem;

const char* AlignName(Align align) { return align == Align::kRigid ? "rigid" : "none"; }

bool AlignFromName(const std::string& name, Align* align) {
  if (name == "none") {
    *align = Align::kNone;
  } else if (name == "rigid") {
    *align = Align::kRigid;
  } else {
    return false;
  }
  return true;
}

Status FitRigidTransform(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                         Eigen::Matrix4d* target_from_source) {
  if (source.cols() != target.cols()) {
    return Status::Error("rigid alignment: point sets of different sizes");
  }
  if (source.cols() < 3) return Status::Error("rigid alignment: fewer than 3 points");
  // The calibration's weighted Umeyama, unweighted and without scale.
  Eigen::Isometry3d transform;
  const Status status = FitAbsoluteOrientation(source, target, Eigen::VectorXd::Ones(source.cols()),
                                               AbsoluteOrientationOptions(), &transform);
  if (!status.ok()) return Status::Error("rigid alignment: " + status.message());
  *target_from_source = transform.matrix();
  return Status::Ok();
}

namespace {

std::string Span(const JointTrack& track) {
  if (track.frames.empty()) return "no frames";
  return "frames " + std::to_string(track.frames.front()) + ".." +
         std::to_string(track.frames.back());
}

// Maps the 15 evaluation joints to a track's joint columns.
Status JointColumns(const JointTrack& track, const std::string& name, std::vector<int>* columns) {
  columns->clear();
  for (const std::string& joint : EvaluationJointNames()) {
    const int column = track.JointIndex(joint);
    if (column < 0) return Status::Error(name + ": no joint '" + joint + "'");
    columns->push_back(column);
  }
  for (int i = 0; i < track.num_frames(); ++i) {
    if (track.positions.size() != track.frames.size() ||
        track.positions[i].size() != track.joint_names.size()) {
      return Status::Error(name + ": frame " + std::to_string(track.frames[i]) +
                           " has the wrong number of joints");
    }
    if (i > 0 && track.frames[i] <= track.frames[i - 1]) {
      return Status::Error(name + ": frame numbers do not increase at frame " +
                           std::to_string(track.frames[i]));
    }
  }
  return Status::Ok();
}

// The truth pelvis frame: x from the right to the left hip, y up the spine (hip centre to
// torso) made orthogonal to x, z = x cross y (forward for a subject facing +Z).
bool PelvisFrame(const Eigen::Vector3d& left_hip, const Eigen::Vector3d& right_hip,
                 const Eigen::Vector3d& torso, Eigen::Matrix3d* world_from_pelvis) {
  const Eigen::Vector3d x = left_hip - right_hip;
  if (!(x.norm() > 1e-6)) return false;
  const Eigen::Vector3d x_unit = x.normalized();
  const Eigen::Vector3d up = torso - 0.5 * (left_hip + right_hip);
  const Eigen::Vector3d y = up - up.dot(x_unit) * x_unit;
  if (!(y.norm() > 1e-6)) return false;
  const Eigen::Vector3d y_unit = y.normalized();
  world_from_pelvis->col(0) = x_unit;
  world_from_pelvis->col(1) = y_unit;
  world_from_pelvis->col(2) = x_unit.cross(y_unit);
  return true;
}

// `skipped`: frames the tracker declared it could not track (summary.json skipped_frames),
// which may be missing from the result inside its span.
Status EvaluateNamed(const JointTrack& result, const JointTrack& truth, const EvalOptions& options,
                     const std::string& result_name, const std::string& truth_name,
                     const std::vector<int>& skipped, EvalReport* report) {
  if (!(options.pck_threshold_m > 0.0)) return Status::Error("eval: PCK threshold must be > 0");
  std::vector<int> result_columns, truth_columns;
  MOCAP_RETURN_IF_ERROR(JointColumns(result, result_name, &result_columns));
  MOCAP_RETURN_IF_ERROR(JointColumns(truth, truth_name, &truth_columns));
  const std::vector<std::string>& names = EvaluationJointNames();
  const int num_joints = static_cast<int>(names.size());

  // Frame pairs (result row, truth row).
  std::vector<std::pair<int, int>> pairs;
  int without_truth = 0;
  for (int i = 0; i < result.num_frames(); ++i) {
    const int t = truth.FindFrame(result.frames[i]);
    if (t < 0) {
      ++without_truth;
    } else {
      pairs.emplace_back(i, t);
    }
  }
  if (pairs.empty()) {
    return Status::Error(result_name + ": no frame in common with " + truth_name + " (result " +
                         Span(result) + ", truth " + Span(truth) + ")");
  }
  int skipped_by_tracker = 0;
  for (int t = 0; t < truth.num_frames(); ++t) {
    const int frame = truth.frames[t];
    if (frame > result.frames.front() && frame < result.frames.back() &&
        result.FindFrame(frame) < 0) {
      if (std::find(skipped.begin(), skipped.end(), frame) != skipped.end()) {
        ++skipped_by_tracker;
        continue;
      }
      return Status::Error(result_name + ": frame " + std::to_string(frame) +
                           " is missing (the truth has it and the result spans " + Span(result) +
                           ")");
    }
  }
  const int num_pairs = static_cast<int>(pairs.size());

  // Gather positions; check they are finite.
  Eigen::Matrix3Xd estimates(3, num_pairs * num_joints);
  Eigen::Matrix3Xd truths(3, num_pairs * num_joints);
  for (int k = 0; k < num_pairs; ++k) {
    for (int j = 0; j < num_joints; ++j) {
      const Eigen::Vector3d& p = result.positions[pairs[k].first][result_columns[j]];
      const Eigen::Vector3d& q = truth.positions[pairs[k].second][truth_columns[j]];
      if (!p.allFinite()) {
        return Status::Error(result_name + ": frame " +
                             std::to_string(result.frames[pairs[k].first]) + " joint " + names[j] +
                             ": non-finite position");
      }
      if (!q.allFinite()) {
        return Status::Error(truth_name + ": frame " +
                             std::to_string(truth.frames[pairs[k].second]) + " joint " + names[j] +
                             ": non-finite position");
      }
      estimates.col(k * num_joints + j) = p;
      truths.col(k * num_joints + j) = q;
    }
  }

  EvalReport out;
  out.frames = num_pairs;
  out.frames_without_truth = without_truth;
  out.frames_skipped_by_tracker = skipped_by_tracker;
  out.joint_names = names;
  out.pck_threshold_m = options.pck_threshold_m;
  out.align = options.align;
  if (options.align == Align::kRigid) {
    const Status status = FitRigidTransform(estimates, truths, &out.alignment);
    if (!status.ok()) return status.WithContext(result_name);
    estimates = (out.alignment.topLeftCorner<3, 3>() * estimates).colwise() +
                Eigen::Vector3d(out.alignment.topRightCorner<3, 1>());
  }

  // Truth pelvis frames.
  const int left_hip = EvaluationJointIndex("left_hip");
  const int right_hip = EvaluationJointIndex("right_hip");
  const int torso = EvaluationJointIndex("torso");
  std::vector<Eigen::Matrix3d> pelvis(num_pairs);
  for (int k = 0; k < num_pairs; ++k) {
    if (!PelvisFrame(truths.col(k * num_joints + left_hip), truths.col(k * num_joints + right_hip),
                     truths.col(k * num_joints + torso), &pelvis[k])) {
      return Status::Error(truth_name + ": frame " + std::to_string(truth.frames[pairs[k].second]) +
                           ": no pelvis frame (hips coincide or torso in line with them)");
    }
  }

  out.per_joint_mm.assign(num_joints, 0.0);
  out.per_joint_pck10.assign(num_joints, 0.0);
  out.per_joint_offset.assign(num_joints, Eigen::Vector3d::Zero());
  out.per_joint_offset_corrected_mm.assign(num_joints, 0.0);
  // Offsets in the pelvis frame, and their per-joint means.
  Eigen::Matrix3Xd offsets(3, num_pairs * num_joints);
  for (int k = 0; k < num_pairs; ++k) {
    for (int j = 0; j < num_joints; ++j) {
      const int c = k * num_joints + j;
      const Eigen::Vector3d difference = estimates.col(c) - truths.col(c);
      const double error = difference.norm();
      out.per_joint_mm[j] += 1000.0 * error;
      out.per_joint_pck10[j] += error <= options.pck_threshold_m ? 1.0 : 0.0;
      offsets.col(c) = pelvis[k].transpose() * difference;
      out.per_joint_offset[j] += offsets.col(c);
    }
  }
  for (int j = 0; j < num_joints; ++j) out.per_joint_offset[j] /= num_pairs;
  for (int k = 0; k < num_pairs; ++k) {
    for (int j = 0; j < num_joints; ++j) {
      out.per_joint_offset_corrected_mm[j] +=
          1000.0 * (offsets.col(k * num_joints + j) - out.per_joint_offset[j]).norm();
    }
  }
  double sum = 0, sum13 = 0, corrected = 0, pck = 0;
  int count13 = 0;
  for (int j = 0; j < num_joints; ++j) {
    out.per_joint_mm[j] /= num_pairs;
    out.per_joint_pck10[j] /= num_pairs;
    out.per_joint_offset_corrected_mm[j] /= num_pairs;
    sum += out.per_joint_mm[j];
    corrected += out.per_joint_offset_corrected_mm[j];
    pck += out.per_joint_pck10[j];
    if (names[j] != "left_ankle" && names[j] != "right_ankle") {
      sum13 += out.per_joint_mm[j];
      ++count13;
    }
  }
  // Every frame has every joint, so the mean of the per-joint means is the mean over all.
  out.mpjpe_mm = sum / num_joints;
  out.mpjpe13_mm = sum13 / count13;
  out.mpjpe_offset_corrected_mm = corrected / num_joints;
  out.pck10 = pck / num_joints;
  *report = std::move(out);
  return Status::Ok();
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

}  // namespace

Status Evaluate(const JointTrack& result, const JointTrack& truth, const EvalOptions& options,
                EvalReport* report) {
  return EvaluateNamed(result, truth, options, "result", "truth", {}, report);
}

Status EvaluateRun(const std::string& result_dir, const std::string& truth,
                   const EvalOptions& options, EvalReport* report) {
  std::error_code error;
  ResultFolder result;
  MOCAP_RETURN_IF_ERROR(ReadResultFolder(result_dir, &result));
  const std::string result_path = JoinPath(result_dir, "joints.csv");
  const bool truth_is_sequence = fs::is_directory(truth, error);
  const std::string truth_path =
      truth_is_sequence ? JoinPath(JoinPath(truth, "truth"), "joints.csv") : truth;
  if (!fs::exists(truth_path, error)) {
    return Status::Error(truth_path + ": no such file (the sequence has no ground truth)");
  }
  JointTrack truth_track;
  MOCAP_RETURN_IF_ERROR(ReadJointsCsv(truth_path, &truth_track));

  // The result says which recording it came from; scoring it against another is an error.
  std::vector<std::string> warnings;
  const SourceIdentity& recorded = result.summary.sequence;
  if (truth_is_sequence && !recorded.frames_hash.empty()) {
    SourceIdentity identity;
    MOCAP_RETURN_IF_ERROR(ComputeSequenceIdentity(truth, &identity));
    if (identity.frames_hash != recorded.frames_hash) {
      const std::string what = result_dir + ": tracked from " + recorded.path +
                               ", whose frames differ from " + truth + "'s";
      if (!options.allow_other_sequence) {
        return Status::Error(what + "; not comparing (--allow-other-sequence to compare anyway)");
      }
      warnings.push_back(what);
    } else if (identity.rig_hash != recorded.rig_hash) {
      warnings.push_back(result_dir + ": tracked with another rig.yaml than " + truth +
                         "'s (the same recording, calibrated otherwise)");
    }
  }

  JointTrack& result_track = result.joints;
  if (options.begin_frame > 0 || options.end_frame >= 0) {
    JointTrack range;
    range.joint_names = result_track.joint_names;
    for (int k = 0; k < result_track.num_frames(); ++k) {
      const int frame = result_track.frames[k];
      if (frame < options.begin_frame || (options.end_frame >= 0 && frame >= options.end_frame)) {
        continue;
      }
      range.AddFrame(frame, result_track.times[k], result_track.positions[k]);
    }
    if (range.num_frames() == 0) {
      return Status::Error(result_path + ": no frame in the range " +
                           std::to_string(options.begin_frame) + ":" +
                           (options.end_frame >= 0 ? std::to_string(options.end_frame) : ""));
    }
    result_track = std::move(range);
  }
  EvalReport out;
  const TrackingSummary& summary = result.summary;
  std::vector<int> skipped;
  for (const SkippedFrame& frame : summary.skipped_frames) skipped.push_back(frame.frame);
  MOCAP_RETURN_IF_ERROR(EvaluateNamed(result_track, truth_track, options, result_path, truth_path,
                                      skipped, &out));
  out.effective_ratio = summary.effective_ratio;
  out.ms_per_frame = summary.ms_per_frame;
  if (summary.reinit_frames && summary.frames && *summary.frames > 0) {
    out.reinit_fraction = static_cast<double>(summary.reinit_frames->size()) / *summary.frames;
  }
  out.warnings = std::move(warnings);
  *report = std::move(out);
  return Status::Ok();
}

OutputKind EvalJsonKind() {
  OutputKind kind;
  kind.description = "evaluation JSON";
  kind.folder = false;
  kind.is_ours = [](const std::string& path) {
    std::string text;
    if (ReadFile(path, &text).ok()) {
      const nlohmann::json json = nlohmann::json::parse(text, nullptr, false);
      if (json.is_object() && json.contains("format") && json["format"] == "mocap-eval") {
        return Status::Ok();
      }
    }
    return Status::Error(path +
                         ": exists and is not an evaluation JSON of ours; refusing to "
                         "overwrite it (choose another --json file)");
  };
  return kind;
}

Status WriteEvalJson(const std::string& path, const EvalReport& report) {
  return ReplaceFileAtomically(path, EvalJsonKind(), EvalReportToJson(report));
}

std::string EvalReportToJson(const EvalReport& report) {
  nlohmann::ordered_json json;
  json["format"] = "mocap-eval";
  json["mpjpe_mm"] = report.mpjpe_mm;
  json["mpjpe13_mm"] = report.mpjpe13_mm;
  nlohmann::ordered_json per_joint = nlohmann::ordered_json::object();
  for (size_t j = 0; j < report.joint_names.size(); ++j) {
    per_joint[report.joint_names[j]] = report.per_joint_mm[j];
  }
  json["per_joint_mm"] = per_joint;
  json["mpjpe_offset_corrected_mm"] = report.mpjpe_offset_corrected_mm;
  json["pck10"] = report.pck10;
  json["effective_ratio"] =
      report.effective_ratio ? nlohmann::ordered_json(*report.effective_ratio) : nullptr;
  json["reinit_fraction"] =
      report.reinit_fraction ? nlohmann::ordered_json(*report.reinit_fraction) : nullptr;
  if (report.ms_per_frame) {
    json["ms_per_frame"] = {{"mean", report.ms_per_frame->mean},
                            {"median", report.ms_per_frame->median},
                            {"p95", report.ms_per_frame->p95}};
  } else {
    json["ms_per_frame"] = nullptr;
  }
  json["frames"] = report.frames;
  if (report.align == Align::kRigid) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int r = 0; r < 4; ++r) {
      rows.push_back({report.alignment(r, 0), report.alignment(r, 1), report.alignment(r, 2),
                      report.alignment(r, 3)});
    }
    json["alignment"] = rows;
  }
  return json.dump(2) + "\n";
}

std::string FormatEvalTable(const EvalReport& report) {
  std::string out;
  char line[160];
  std::snprintf(line, sizeof(line), "%-16s %10s %12s %9s\n", "joint", "error mm", "offset-corr",
                ("PCK" + Format("%.0f", 100 * report.pck_threshold_m) + " %").c_str());
  out += line;
  for (size_t j = 0; j < report.joint_names.size(); ++j) {
    std::snprintf(line, sizeof(line), "%-16s %10.1f %12.1f %9.1f\n", report.joint_names[j].c_str(),
                  report.per_joint_mm[j], report.per_joint_offset_corrected_mm[j],
                  100.0 * report.per_joint_pck10[j]);
    out += line;
  }
  std::snprintf(line, sizeof(line), "%-16s %10.1f %12.1f %9.1f\n", "mean (15)", report.mpjpe_mm,
                report.mpjpe_offset_corrected_mm, 100.0 * report.pck10);
  out += line;
  std::snprintf(line, sizeof(line), "%-16s %10.1f\n", "mean (13)", report.mpjpe13_mm);
  out += line;
  out += "frames: " + std::to_string(report.frames);
  if (report.frames_without_truth > 0) {
    out += " (" + std::to_string(report.frames_without_truth) +
           " result frames without truth skipped)";
  }
  if (report.frames_skipped_by_tracker > 0) {
    out += " (" + std::to_string(report.frames_skipped_by_tracker) +
           " truth frames the tracker skipped, not evaluated)";
  }
  out += ", align: " + std::string(AlignName(report.align)) + "\n";
  if (report.effective_ratio) {
    out += "effective ratio:";
    for (double ratio : *report.effective_ratio) out += Format(" %.1f %%", 100.0 * ratio);
    out += "\n";
  }
  if (report.reinit_fraction) {
    out += "re-initialised: " + Format("%.2f %%", 100.0 * *report.reinit_fraction) + "\n";
  }
  if (report.ms_per_frame) {
    out += "ms per frame: mean " + Format("%.1f", report.ms_per_frame->mean) + ", median " +
           Format("%.1f", report.ms_per_frame->median) + ", p95 " +
           Format("%.1f", report.ms_per_frame->p95) + "\n";
  }
  return out;
}

}  // namespace mocap
