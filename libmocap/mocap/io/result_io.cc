#include "mocap/io/result_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mocap/io/file_util.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

constexpr const char* kJointsFile = "joints.csv";
constexpr const char* kPosesFile = "poses.csv";
constexpr const char* kSummaryFile = "summary.json";
constexpr const char* kMotionFile = "motion.bvh";

using Json = nlohmann::ordered_json;

double Finite(double value) { return std::isfinite(value) ? value : 0.0; }

Json NamedValues(const std::vector<std::pair<std::string, double>>& values) {
  Json object = Json::object();
  for (const auto& [name, value] : values) object[name] = Finite(value);
  return object;
}

Json TimingJson(const TrackingSummary::Timing& timing) {
  return {{"mean", Finite(timing.mean)},
          {"median", Finite(timing.median)},
          {"p95", Finite(timing.p95)}};
}

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

// Readers of the typed keys; each returns an error naming the file and key.
class SummaryParser {
 public:
  SummaryParser(const nlohmann::json& json, std::string name)
      : json_(json), name_(std::move(name)) {}

  Status KeyError(const std::string& key, const std::string& what) const {
    return Status::Error(name_ + ": key '" + key + "': " + what);
  }
  static bool FiniteNumber(const nlohmann::json& value) {
    return value.is_number() && std::isfinite(value.get<double>());
  }
  bool Has(const char* key) const { return json_.contains(key) && !json_[key].is_null(); }

  Status String(const char* key, std::string* out) const {
    if (!Has(key)) return Status::Ok();
    if (!json_[key].is_string()) return KeyError(key, "expected a string");
    *out = json_[key].get<std::string>();
    return Status::Ok();
  }
  Status Count(const char* key, int* out) const {
    if (!Has(key)) return Status::Ok();
    const nlohmann::json& value = json_[key];
    if (!value.is_number_integer() || value.get<int64_t>() < 0 ||
        value.get<int64_t>() > (int64_t{1} << 30)) {
      return KeyError(key, "expected a non-negative integer");
    }
    *out = value.get<int>();
    return Status::Ok();
  }
  Status Number(const char* key, double* out) const {
    if (!Has(key)) return Status::Ok();
    if (!FiniteNumber(json_[key])) return KeyError(key, "expected a finite number");
    *out = json_[key].get<double>();
    return Status::Ok();
  }
  Status Frames(const char* key, std::vector<int>* out) const {
    if (!Has(key)) return Status::Ok();
    const nlohmann::json& value = json_[key];
    if (!value.is_array()) return KeyError(key, "expected a list of frame numbers");
    out->clear();
    for (const nlohmann::json& item : value) {
      if (!item.is_number_integer() || std::llabs(item.get<int64_t>()) > (int64_t{1} << 30)) {
        return KeyError(key, "expected integers");
      }
      out->push_back(item.get<int>());
    }
    return Status::Ok();
  }
  Status Numbers(const char* key, std::vector<double>* out) const {
    if (!Has(key)) return Status::Ok();
    const nlohmann::json& value = json_[key];
    if (!value.is_array()) return KeyError(key, "expected a list of numbers");
    out->clear();
    for (const nlohmann::json& item : value) {
      if (!FiniteNumber(item)) return KeyError(key, "expected finite numbers");
      out->push_back(item.get<double>());
    }
    return Status::Ok();
  }
  Status Names(const char* key, std::vector<std::string>* out) const {
    if (!Has(key)) return Status::Ok();
    const nlohmann::json& value = json_[key];
    if (!value.is_array()) return KeyError(key, "expected a list of names");
    out->clear();
    for (const nlohmann::json& item : value) {
      if (!item.is_string()) return KeyError(key, "expected strings");
      out->push_back(item.get<std::string>());
    }
    return Status::Ok();
  }
  Status NamedNumbers(const char* key, std::vector<std::pair<std::string, double>>* out) const {
    if (!Has(key)) return Status::Ok();
    const nlohmann::json& value = json_[key];
    if (!value.is_object()) return KeyError(key, "expected {name: number, ...}");
    out->clear();
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (!FiniteNumber(it.value()))
        return KeyError(key + std::string(".") + it.key(), "expected a finite number");
      out->emplace_back(it.key(), it.value().get<double>());
    }
    return Status::Ok();
  }

 private:
  const nlohmann::json& json_;
  std::string name_;
};

// {mean, median, p95} at `key`.
Status ParseTiming(const nlohmann::json& value, const std::string& key, const SummaryParser& parse,
                   TrackingSummary::Timing* timing) {
  if (!value.is_object()) return parse.KeyError(key, "expected {mean, median, p95}");
  for (const auto& [name, field] : {std::pair<const char*, double*>{"mean", &timing->mean},
                                    {"median", &timing->median},
                                    {"p95", &timing->p95}}) {
    if (!value.contains(name) || !SummaryParser::FiniteNumber(value[name])) {
      return parse.KeyError(key + "." + name, "expected a finite number");
    }
    *field = value[name].get<double>();
  }
  return Status::Ok();
}

}  // namespace

std::string TrackingSummary::BriefReport() const {
  std::ostringstream out;
  out << frames.value_or(0) << " frames tracked";
  out << ", " << (reinit_frames ? reinit_frames->size() : 0) << " re-initialised, "
      << skipped_frames.size() << " skipped, " << failed_frames.size() << " flagged as failed, "
      << lost_limb_frames.size() << " with a lost limb (" << limb_recovery_frames.size()
      << " limb recoveries)";
  if (!heading_switch_frames.empty()) {
    out << ", " << heading_switch_frames.size() << " heading switch"
        << (heading_switch_frames.size() == 1 ? "" : "es");
  }
  if (!kept_track_frames.empty()) {
    out << ", " << kept_track_frames.size() << " detection"
        << (kept_track_frames.size() == 1 ? "" : "s") << " the track beat";
  }
  if (effective_ratio && !effective_ratio->empty()) {
    out << "; effective ratio";
    for (size_t c = 0; c < effective_ratio->size(); ++c) {
      out << (c ? " / " : " ") << Fixed((*effective_ratio)[c], 3);
      if (c < cameras.size()) out << " (" << cameras[c] << ")";
    }
  }
  if (ms_per_frame) {
    out << "; " << Fixed(ms_per_frame->median, 1) << " ms per frame (median, p95 "
        << Fixed(ms_per_frame->p95, 1) << ")";
  }
  if (peak_memory_mb > 0.0) out << "; peak memory " << Fixed(peak_memory_mb, 0) << " MB";
  if (live) {
    out << "; live: " << live->frames_dropped << " of " << live->frames_captured
        << " captured frames dropped, latency " << Fixed(live->latency_ms.median, 1)
        << " ms (median, p95 " << Fixed(live->latency_ms.p95, 1) << ")";
    if (live->frames_cut > 0) out << ", " << live->frames_cut << " solves cut at their deadline";
  }
  return out.str();
}

std::string TrackingSummary::ToJson() const {
  Json json;
  json["format"] = kResultFormat;
  json["format_version"] = kResultFormatVersion;
  json["writer"] = writer;
  json["frames"] = frames.value_or(0);
  json["reinit_frames"] = reinit_frames.value_or(std::vector<int>());
  Json skipped = Json::array();
  for (const SkippedFrame& frame : skipped_frames) {
    skipped.push_back({{"frame", frame.frame}, {"reason", frame.reason}});
  }
  json["skipped_frames"] = skipped;
  json["failed_frames"] = failed_frames;
  json["lost_limb_frames"] = lost_limb_frames;
  json["limb_recovery_frames"] = limb_recovery_frames;
  json["heading_switch_frames"] = heading_switch_frames;
  json["kept_track_frames"] = kept_track_frames;
  Json ratios = Json::array();
  for (double ratio : effective_ratio.value_or(std::vector<double>()))
    ratios.push_back(Finite(ratio));
  json["effective_ratio"] = ratios;
  json["cameras"] = cameras;
  json["temporal"] = temporal;
  json["init"] = init;
  json["body"] = body;
  json["ms_per_frame"] = TimingJson(ms_per_frame.value_or(Timing()));
  json["stage_ms"] = NamedValues(stage_ms);
  json["term_ms"] = NamedValues(term_ms);
  json["solver_iterations"] = Finite(solver_iterations);
  json["threads"] = threads;
  json["peak_memory_mb"] = Finite(peak_memory_mb);
  json["sequence"] = {{"path", sequence.path},
                      {"frames_hash", sequence.frames_hash},
                      {"rig_hash", sequence.rig_hash}};
  if (live) {
    json["live"] = {{"frames_captured", live->frames_captured},
                    {"frames_dropped", live->frames_dropped},
                    {"latency_ms", TimingJson(live->latency_ms)},
                    {"frames_cut", live->frames_cut}};
  }
  return json.dump(2) + "\n";
}

Status ParseTrackingSummary(const std::string& text, const std::string& name,
                            TrackingSummary* summary) {
  const nlohmann::json json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return Status::Error(name + ": not valid JSON");
  if (!json.is_object()) return Status::Error(name + ": expected a JSON object");
  const SummaryParser parse(json, name);
  TrackingSummary out;
  MOCAP_RETURN_IF_ERROR(parse.String("format", &out.format));
  MOCAP_RETURN_IF_ERROR(parse.Count("format_version", &out.format_version));
  MOCAP_RETURN_IF_ERROR(parse.String("writer", &out.writer));
  if (parse.Has("frames")) {
    int frames = 0;
    MOCAP_RETURN_IF_ERROR(parse.Count("frames", &frames));
    out.frames = frames;
  }
  if (parse.Has("reinit_frames")) {
    std::vector<int> frames;
    MOCAP_RETURN_IF_ERROR(parse.Frames("reinit_frames", &frames));
    out.reinit_frames = frames;
  }
  // {frame, reason} objects, or the bare frame numbers of older writers.
  if (parse.Has("skipped_frames")) {
    const nlohmann::json& value = json["skipped_frames"];
    if (!value.is_array()) return parse.KeyError("skipped_frames", "expected a list");
    for (const nlohmann::json& item : value) {
      if (item.is_number_integer() && std::llabs(item.get<int64_t>()) <= (int64_t{1} << 30)) {
        out.skipped_frames.push_back({item.get<int>(), ""});
      } else if (item.is_object() && item.contains("frame") && item["frame"].is_number_integer() &&
                 std::llabs(item["frame"].get<int64_t>()) <= (int64_t{1} << 30) &&
                 item.contains("reason") && item["reason"].is_string()) {
        out.skipped_frames.push_back({item["frame"].get<int>(), item["reason"].get<std::string>()});
      } else {
        return parse.KeyError("skipped_frames", "expected frame numbers or {frame, reason}");
      }
    }
  }
  MOCAP_RETURN_IF_ERROR(parse.Frames("failed_frames", &out.failed_frames));
  MOCAP_RETURN_IF_ERROR(parse.Frames("lost_limb_frames", &out.lost_limb_frames));
  MOCAP_RETURN_IF_ERROR(parse.Frames("limb_recovery_frames", &out.limb_recovery_frames));
  MOCAP_RETURN_IF_ERROR(parse.Frames("heading_switch_frames", &out.heading_switch_frames));
  MOCAP_RETURN_IF_ERROR(parse.Frames("kept_track_frames", &out.kept_track_frames));
  MOCAP_RETURN_IF_ERROR(parse.Names("cameras", &out.cameras));
  if (parse.Has("effective_ratio")) {
    std::vector<double> ratios;
    MOCAP_RETURN_IF_ERROR(parse.Numbers("effective_ratio", &ratios));
    out.effective_ratio = ratios;
  }
  MOCAP_RETURN_IF_ERROR(parse.String("temporal", &out.temporal));
  MOCAP_RETURN_IF_ERROR(parse.String("init", &out.init));
  MOCAP_RETURN_IF_ERROR(parse.String("body", &out.body));
  if (parse.Has("ms_per_frame")) {
    TrackingSummary::Timing timing;
    MOCAP_RETURN_IF_ERROR(ParseTiming(json["ms_per_frame"], "ms_per_frame", parse, &timing));
    out.ms_per_frame = timing;
  }
  MOCAP_RETURN_IF_ERROR(parse.NamedNumbers("stage_ms", &out.stage_ms));
  MOCAP_RETURN_IF_ERROR(parse.NamedNumbers("term_ms", &out.term_ms));
  MOCAP_RETURN_IF_ERROR(parse.Number("solver_iterations", &out.solver_iterations));
  MOCAP_RETURN_IF_ERROR(parse.Count("threads", &out.threads));
  MOCAP_RETURN_IF_ERROR(parse.Number("peak_memory_mb", &out.peak_memory_mb));
  if (parse.Has("sequence")) {
    const nlohmann::json& value = json["sequence"];
    if (!value.is_object())
      return parse.KeyError("sequence", "expected {path, frames_hash, rig_hash}");
    const SummaryParser sequence(value, name);
    MOCAP_RETURN_IF_ERROR(sequence.String("path", &out.sequence.path).WithContext("sequence"));
    MOCAP_RETURN_IF_ERROR(sequence.String("frames_hash", &out.sequence.frames_hash));
    MOCAP_RETURN_IF_ERROR(sequence.String("rig_hash", &out.sequence.rig_hash));
  }
  if (parse.Has("live")) {
    const nlohmann::json& value = json["live"];
    if (!value.is_object()) {
      return parse.KeyError("live", "expected {frames_captured, frames_dropped, latency_ms}");
    }
    const SummaryParser live(value, name);
    TrackingSummary::Live figures;
    MOCAP_RETURN_IF_ERROR(live.Count("frames_captured", &figures.frames_captured));
    MOCAP_RETURN_IF_ERROR(live.Count("frames_dropped", &figures.frames_dropped));
    if (!live.Has("latency_ms")) return parse.KeyError("live.latency_ms", "missing");
    MOCAP_RETURN_IF_ERROR(
        ParseTiming(value["latency_ms"], "live.latency_ms", parse, &figures.latency_ms));
    if (live.Has("frames_cut")) {
      MOCAP_RETURN_IF_ERROR(live.Count("frames_cut", &figures.frames_cut));
    }
    out.live = figures;
  }
  *summary = std::move(out);
  return Status::Ok();
}

Status ReadTrackingSummary(const std::string& path, TrackingSummary* summary) {
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  return ParseTrackingSummary(text, path, summary);
}

OutputKind ResultFolderKind() {
  OutputKind kind;
  kind.description = "result folder";
  kind.folder = true;
  kind.is_ours = [](const std::string& path) {
    return CheckOwnedFolder(
        path, "mocap-track", {kJointsFile, kPosesFile, kSummaryFile, kMotionFile},
        [](const std::string& dir) {
          const std::string summary_path = JoinPath(dir, kSummaryFile);
          TrackingSummary summary;
          std::error_code error;
          const bool parsed = fs::is_regular_file(summary_path, error) &&
                              ReadTrackingSummary(summary_path, &summary).ok();
          if (parsed && summary.format == kResultFormat) return Status::Ok();
          return Status::Error(
              dir + ": not a result folder of ours (" + kSummaryFile +
              (parsed ? " has no \"format\": \"" + std::string(kResultFormat) + "\" marker"
                      : " is missing or unreadable") +
              "); refusing to replace it (remove it yourself or choose another "
              "--out)");
        });
  };
  return kind;
}

Status WriteResultFiles(const std::string& folder, const ResultFolder& result) {
  TrackingSummary summary = result.summary;
  summary.format = kResultFormat;
  summary.format_version = kResultFormatVersion;
  MOCAP_RETURN_IF_ERROR(WriteJointsCsv(JoinPath(folder, kJointsFile), result.joints));
  MOCAP_RETURN_IF_ERROR(WritePosesCsv(JoinPath(folder, kPosesFile), result.poses));
  if (!result.motion_bvh.empty()) {
    MOCAP_RETURN_IF_ERROR(WriteFileAtomically(JoinPath(folder, kMotionFile), result.motion_bvh));
  }
  // The marker goes in last: a folder without it is never taken for a finished result.
  return WriteFileAtomically(JoinPath(folder, kSummaryFile), summary.ToJson());
}

Status WriteResultFolder(const std::string& dir, const ResultFolder& result) {
  return ReplaceFolderAtomically(dir, ResultFolderKind(), [&](const std::string& folder) {
    return WriteResultFiles(folder, result);
  });
}

Status ReadResultFolder(const std::string& dir, ResultFolder* result) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    return Status::NotFound(dir + (fs::exists(dir, error) ? ": not a result folder (not a folder)"
                                                          : ": no such result folder"));
  }
  ResultFolder out;
  MOCAP_RETURN_IF_ERROR(ReadJointsCsv(JoinPath(dir, kJointsFile), &out.joints));
  const std::string poses_path = JoinPath(dir, kPosesFile);
  if (fs::exists(poses_path, error)) MOCAP_RETURN_IF_ERROR(ReadPosesCsv(poses_path, &out.poses));
  const std::string summary_path = JoinPath(dir, kSummaryFile);
  if (fs::exists(summary_path, error)) {
    MOCAP_RETURN_IF_ERROR(ReadTrackingSummary(summary_path, &out.summary));
  }
  *result = std::move(out);
  return Status::Ok();
}

}  // namespace mocap
