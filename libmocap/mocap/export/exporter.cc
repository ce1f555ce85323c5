#include "mocap/export/exporter.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "mocap/body/body_io.h"
#include "mocap/body/motion.h"
#include "mocap/export/gltf_writer.h"
#include "mocap/export/joint_angles.h"
#include "mocap/export/zero_lag_filter.h"
#include "mocap/io/bvh.h"
#include "mocap/io/c3d.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"
#include "mocap/io/opensim_files.h"
#include "mocap/io/result_io.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

constexpr const char* kGenerator = "libmocap mocap-export";
constexpr const char* kCsvMarker = "# libmocap mocap-export";

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string Extension(const std::string& path) {
  return Lower(fs::path(path).extension().string());
}

std::string FileName(const std::string& path) { return fs::path(path).filename().string(); }

double UnitsPerMetre(const std::string& units) {
  return units == "mm" ? 1000.0 : units == "cm" ? 100.0 : 1.0;
}

// "our world, +Y up" / "+Z up: x = our forward, y = our left, z = up", for headers.
std::string AxesText(UpAxis up) {
  return up == UpAxis::kY ? "+Y up (the result's world axes)"
                          : "+Z up (x = world +Z, y = world +X, z = world +Y)";
}

Status NotOurs(const std::string& path, const std::string& what) {
  return Status::Error(path + ": exists and was not written by mocap-export (" + what +
                       "); refusing to replace it (remove it yourself or choose another --out)");
}

// The first line of a text file (at most 4 KiB read), "" when unreadable.
std::string FirstLine(const std::string& path) {
  std::string text;
  if (!ReadFile(path, &text).ok()) return "";
  const size_t end = text.find('\n');
  std::string line = text.substr(0, end);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

const char* JointDescription(const std::string& joint) {
  static const std::pair<const char*, const char*> kDescriptions[] = {
      {"head", "centre of the head"},
      {"neck", "base of the neck"},
      {"torso", "mid-spine (abdomen-chest joint)"},
      {"left_shoulder", "left shoulder joint centre"},
      {"right_shoulder", "right shoulder joint centre"},
      {"left_elbow", "left elbow joint centre"},
      {"right_elbow", "right elbow joint centre"},
      {"left_wrist", "left wrist joint centre"},
      {"right_wrist", "right wrist joint centre"},
      {"left_hip", "left hip joint centre"},
      {"right_hip", "right hip joint centre"},
      {"left_knee", "left knee joint centre"},
      {"right_knee", "right knee joint centre"},
      {"left_ankle", "left ankle joint centre"},
      {"right_ankle", "right ankle joint centre"}};
  for (const auto& [name, description] : kDescriptions) {
    if (joint == name) return description;
  }
  return "joint";
}

// summary.json names the body as mocap-track was given it, relative to where it ran; when that
// is not found from here, the result folder's parent (where the run usually was) is tried.
std::string ResolveBodySpec(const std::string& spec, const std::string& result_dir) {
  std::error_code error;
  if (spec.rfind("builtin:", 0) == 0 || fs::path(spec).is_absolute() || fs::exists(spec, error)) {
    return spec;
  }
  const fs::path beside = fs::path(WithoutTrailingSlashes(result_dir)).parent_path() / spec;
  return fs::exists(beside, error) ? beside.string() : spec;
}

// The tracked poses of a result, as the body's 36 DoFs per frame.
Status PosesOfResult(const ResultFolder& result, const Skeleton& skeleton,
                     const std::string& result_dir, std::vector<BodyPose>* poses) {
  const PoseTrack& track = result.poses;
  const std::string poses_path = JoinPath(result_dir, "poses.csv");
  if (track.num_frames() == 0) return Status::Error(poses_path + ": missing or empty");
  if (track.frames != result.joints.frames) {
    return Status::Error(poses_path + ": its frames differ from joints.csv's");
  }
  std::vector<int> column(kNumBodyDofs, -1);
  for (int k = 0; k < kNumBodyDofs; ++k) {
    for (size_t c = 0; c < track.column_names.size(); ++c) {
      if (track.column_names[c] == skeleton.dof(k).name) column[k] = static_cast<int>(c);
    }
    if (column[k] < 0) {
      return Status::Error(poses_path + ": no column '" + skeleton.dof(k).name + "'");
    }
  }
  poses->clear();
  for (int f = 0; f < track.num_frames(); ++f) {
    BodyPose pose;
    for (int k = 0; k < kNumBodyDofs; ++k) pose[k] = track.values[f][column[k]];
    if (!poses->empty()) {
      pose.segment<3>(3) =
          ContinuousRotationVector(pose.segment<3>(3), poses->back().segment<3>(3));
    }
    poses->push_back(pose);
  }
  return Status::Ok();
}

// The body must be the one the result was tracked with: its sites at the first pose are the
// result's joints.
Status CheckBodyMatches(const BodyModel& body, const std::string& body_spec,
                        const ResultFolder& result, const BodyPose& first_pose) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, first_pose);
  double worst = 0.0;
  for (size_t j = 0; j < result.joints.joint_names.size(); ++j) {
    const int site = body.skeleton.SiteIndex(result.joints.joint_names[j]);
    if (site < 0) continue;
    worst = std::max(
        worst,
        (posed.SitePosition(body.skeleton.sites()[site]) - result.joints.positions[0][j]).norm());
  }
  if (worst > 0.01) {
    std::ostringstream message;
    message.precision(3);
    message << body_spec << ": not the body this result was tracked with (its joints lie up to "
            << worst * 100 << " cm from the result's); pass that body with --body";
    return Status::Error(message.str());
  }
  return Status::Ok();
}

// Joints rows (3 per joint) for filtering, and back.
std::vector<Eigen::VectorXd> JointRows(const JointTrack& track) {
  std::vector<Eigen::VectorXd> rows;
  for (const auto& frame : track.positions) {
    Eigen::VectorXd row(3 * frame.size());
    for (size_t j = 0; j < frame.size(); ++j) row.segment<3>(3 * j) = frame[j];
    rows.push_back(row);
  }
  return rows;
}

std::string CsvWithMarker(const std::string& what, const CsvWriter& csv) {
  return std::string(kCsvMarker) + ": " + what + " (docs/outputs.md)\n" + csv.contents();
}

std::string JointsCsv(const JointTrack& joints, const ExportOptions& options) {
  std::vector<std::string> header = {"frame", "time", "joint", "x", "y", "z"};
  const bool confidence = !joints.confidence.empty();
  if (confidence) header.push_back("confidence");
  CsvWriter csv(header);
  for (int f = 0; f < joints.num_frames(); ++f) {
    for (size_t j = 0; j < joints.joint_names.size(); ++j) {
      const Eigen::Vector3d p = ExportPoint(joints.positions[f][j], options);
      csv.Add(joints.frames[f]).Add(joints.times[f]).Add(joints.joint_names[j]);
      csv.Add(p.x()).Add(p.y()).Add(p.z());
      if (confidence) csv.Add(joints.confidence[f][j]);
      csv.EndRow();
    }
  }
  return CsvWithMarker(
      "joints in " + options.EffectiveUnits() + ", " + AxesText(options.up) + ", time in seconds",
      csv);
}

std::string AnglesCsv(const JointAngleTrack& angles, const ExportOptions& options) {
  std::vector<std::string> header = {"frame", "time"};
  header.insert(header.end(), angles.names.begin(), angles.names.end());
  for (const char* axis : {"pelvis_tx", "pelvis_ty", "pelvis_tz"}) header.push_back(axis);
  CsvWriter csv(header);
  for (size_t f = 0; f < angles.degrees.size(); ++f) {
    csv.Add(angles.frames[f]).Add(angles.times[f]);
    for (Eigen::Index k = 0; k < angles.degrees[f].size(); ++k) csv.Add(angles.degrees[f][k]);
    const Eigen::Vector3d p = ExportPoint(angles.pelvis_positions[f], options);
    csv.Add(p.x()).Add(p.y()).Add(p.z());
    csv.EndRow();
  }
  return CsvWithMarker("joint angles in degrees (ISB-style), pelvis position in " +
                           options.EffectiveUnits() + ", " + AxesText(options.up),
                       csv);
}

Status MotText(const JointAngleTrack& angles, const ExportOptions& options, const std::string& name,
               std::string* text) {
  MotData mot;
  mot.name = name;
  mot.header = {{"generator", kGenerator},
                {"angles", "degrees, ISB-style joint coordinate convention (docs/outputs.md)"},
                {"translation_units", options.EffectiveUnits()},
                {"up", options.up == UpAxis::kY ? "y" : "z"}};
  mot.columns = angles.names;
  for (const char* axis : {"pelvis_tx", "pelvis_ty", "pelvis_tz"}) mot.columns.push_back(axis);
  for (size_t f = 0; f < angles.degrees.size(); ++f) {
    Eigen::VectorXd row(mot.columns.size());
    row.head(angles.degrees[f].size()) = angles.degrees[f];
    row.tail<3>() = ExportPoint(angles.pelvis_positions[f], options);
    mot.times.push_back(angles.times[f]);
    mot.rows.push_back(row);
  }
  return FormatMot(mot, text);
}

Status TrcText(const JointTrack& joints, double fps, const ExportOptions& options,
               const std::string& out, std::string* text) {
  TrcData trc;
  trc.file_name = FileName(out);
  trc.generator = kGenerator;
  trc.data_rate = trc.camera_rate = fps;
  trc.units = options.EffectiveUnits();
  trc.orig_data_start_frame = joints.frames.front() + 1;
  trc.markers = joints.joint_names;
  for (int f = 0; f < joints.num_frames(); ++f) {
    trc.frame_numbers.push_back(joints.frames[f] + 1);
    trc.times.push_back(joints.times[f]);
    std::vector<Eigen::Vector3d> row;
    for (const Eigen::Vector3d& p : joints.positions[f]) row.push_back(ExportPoint(p, options));
    trc.positions.push_back(std::move(row));
  }
  return FormatTrc(trc, text);
}

// The residual byte that carries a confidence c: 1 + round(254 (1 - c)); 0 without confidence.
double ResidualSteps(const JointTrack& joints, int f, size_t j) {
  if (joints.confidence.empty()) return 0.0;
  return 1.0 + std::round(254.0 * (1.0 - std::clamp(joints.confidence[f][j], 0.0, 1.0)));
}

Status C3dBytes(const JointTrack& joints, double fps, const ExportOptions& options,
                std::string* bytes) {
  C3dPointData data;
  data.frame_rate = fps;
  data.units = options.EffectiveUnits();
  data.first_frame = joints.frames.front() + 1;
  data.labels = joints.joint_names;
  for (const std::string& joint : joints.joint_names) {
    data.descriptions.push_back(JointDescription(joint));
  }
  data.x_screen = "+X";
  data.y_screen = options.up == UpAxis::kY ? "+Y" : "+Z";
  data.software = kGenerator;
  data.software_version = "0.1.0";
  const int span = joints.frames.back() - joints.frames.front() + 1;
  const size_t n = joints.joint_names.size();
  data.positions.assign(span, std::vector<Eigen::Vector3d>(n, Eigen::Vector3d::Zero()));
  std::vector<int> row_of(span, -1);
  for (int f = 0; f < joints.num_frames(); ++f) {
    const int k = joints.frames[f] - joints.frames.front();
    row_of[k] = f;
    for (size_t j = 0; j < n; ++j)
      data.positions[k][j] = ExportPoint(joints.positions[f][j], options);
  }
  const double step = std::abs(C3dPointScale(data));
  data.residuals.assign(span, std::vector<double>(n, -1.0));  // frames without joints: invalid
  for (int k = 0; k < span; ++k) {
    if (row_of[k] < 0) continue;
    for (size_t j = 0; j < n; ++j)
      data.residuals[k][j] = step * ResidualSteps(joints, row_of[k], j);
  }
  data.extra_parameters = {
      C3dParameter::String("MOCAP", "RESIDUALS",
                           joints.confidence.empty()
                               ? "0: computed by the tracker, no confidence; -1: not tracked"
                               : "byte = 1 + round(254 (1 - confidence)) in steps of "
                                 "|POINT:SCALE|; -1: not tracked",
                           "How the residuals encode the tracker's confidence"),
      C3dParameter::String("MOCAP", "AXES", AxesText(options.up), "Axes of the points")};
  return FormatC3d(data, bytes);
}

// Every frame from the first to the last tracked one; untracked frames get the DoFs
// interpolated linearly between their tracked neighbours (BVH has no gaps).
Motion DenseMotion(const std::vector<int>& frames, const std::vector<BodyPose>& poses, double fps) {
  Motion motion;
  motion.fps = fps;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (i > 0) {
      const int gap = frames[i] - frames[i - 1];
      for (int k = 1; k < gap; ++k) {
        const double s = static_cast<double>(k) / gap;
        motion.poses.push_back((1 - s) * poses[i - 1] + s * poses[i]);
      }
    }
    motion.poses.push_back(poses[i]);
  }
  return motion;
}

Status ReplaceText(const std::string& path, ExportFormat format, const std::string& text) {
  return ReplaceFileAtomically(path, ExportFileKind(format), text);
}

}  // namespace

const char* ExportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::kGltf:
      return "gltf";
    case ExportFormat::kGlb:
      return "glb";
    case ExportFormat::kC3d:
      return "c3d";
    case ExportFormat::kTrc:
      return "trc";
    case ExportFormat::kMot:
      return "mot";
    case ExportFormat::kBvh:
      return "bvh";
    case ExportFormat::kCsv:
      return "csv";
  }
  return "unknown";
}

bool ExportFormatFromName(const std::string& name, ExportFormat* format) {
  for (ExportFormat f :
       {ExportFormat::kGltf, ExportFormat::kGlb, ExportFormat::kC3d, ExportFormat::kTrc,
        ExportFormat::kMot, ExportFormat::kBvh, ExportFormat::kCsv}) {
    if (name == ExportFormatName(f)) {
      *format = f;
      return true;
    }
  }
  return false;
}

Status ExportOptions::Validate() const {
  if (!units.empty() && units != "m" && units != "cm" && units != "mm") {
    return Status::Error("--units " + units + ": expected m, cm or mm");
  }
  const bool gltf = format == ExportFormat::kGltf || format == ExportFormat::kGlb;
  if (gltf && !units.empty() && units != "m") {
    return Status::Error("--units " + units + ": glTF is in metres by definition");
  }
  if ((gltf || format == ExportFormat::kBvh) && up == UpAxis::kZ) {
    return Status::Error(std::string("--up z: ") + (gltf ? "glTF" : "BVH") +
                         " is +Y up by definition (importers such as Blender's convert it)");
  }
  if (!(filter_cutoff_hz >= 0) || !std::isfinite(filter_cutoff_hz)) {
    return Status::Error("--filter: the cut-off must be a positive number of Hz");
  }
  return Status::Ok();
}

std::string ExportOptions::EffectiveUnits() const {
  if (!units.empty()) return units;
  return format == ExportFormat::kC3d || format == ExportFormat::kTrc ? "mm" : "m";
}

bool ExportOptions::NeedsBody() const {
  return angles || format == ExportFormat::kGltf || format == ExportFormat::kGlb ||
         format == ExportFormat::kBvh || format == ExportFormat::kMot;
}

Status LoadResultBody(const std::string& result_dir, const ResultFolder& result,
                      const std::string& spec, BodyModel* body, std::vector<BodyPose>* poses,
                      std::string* resolved) {
  const std::string given = spec.empty() ? result.summary.body : spec;
  if (given.empty()) {
    return Status::Error(JoinPath(result_dir, "summary.json") +
                         ": names no body; pass the body it was tracked with (--body)");
  }
  if (result.joints.num_frames() == 0) {
    return Status::Error(JoinPath(result_dir, "joints.csv") + ": no frames");
  }
  const std::string path = ResolveBodySpec(given, result_dir);
  MOCAP_RETURN_IF_ERROR(LoadBody(path, "", body));
  MOCAP_RETURN_IF_ERROR(PosesOfResult(result, body->skeleton, result_dir, poses));
  MOCAP_RETURN_IF_ERROR(CheckBodyMatches(*body, path, result, poses->front()));
  *resolved = path;
  return Status::Ok();
}

Eigen::Vector3d ExportPoint(const Eigen::Vector3d& p, const ExportOptions& options) {
  const Eigen::Vector3d axes = options.up == UpAxis::kY ? p : Eigen::Vector3d(p.z(), p.x(), p.y());
  return axes * UnitsPerMetre(options.EffectiveUnits());
}

OutputKind ExportFileKind(ExportFormat format) {
  OutputKind kind;
  kind.folder = false;
  kind.description = std::string(ExportFormatName(format)) + " file";
  switch (format) {
    case ExportFormat::kGltf:
    case ExportFormat::kGlb:
      kind.is_ours = [](const std::string& path) {
        std::string bytes;
        if (ReadFile(path, &bytes).ok() && GltfGenerator(bytes).rfind("libmocap", 0) == 0) {
          return Status::Ok();
        }
        return NotOurs(path, "its asset.generator is not libmocap's");
      };
      break;
    case ExportFormat::kC3d:
      kind.is_ours = [](const std::string& path) {
        C3dFile file;
        const C3dParameter* company = nullptr;
        if (ReadC3d(path, &file).ok()) company = file.Find("MANUFACTURER", "COMPANY");
        if (company != nullptr && company->AsStrings() == std::vector<std::string>{"libmocap"}) {
          return Status::Ok();
        }
        return NotOurs(path, "no MANUFACTURER:COMPANY libmocap parameter");
      };
      break;
    case ExportFormat::kTrc:
      kind.is_ours = [](const std::string& path) {
        const std::string line = FirstLine(path);
        const size_t tab = line.rfind('\t');
        if (line.rfind("PathFileType\t", 0) == 0 && tab != std::string::npos &&
            line.substr(tab + 1) == kGenerator) {
          return Status::Ok();
        }
        return NotOurs(path, "its first line does not end in 'libmocap mocap-export'");
      };
      break;
    case ExportFormat::kMot:
      kind.is_ours = [](const std::string& path) {
        std::string text;
        if (ReadFile(path, &text).ok()) {
          const size_t end = text.find("\nendheader");
          if (end != std::string::npos &&
              text.substr(0, end + 1).find("\ngenerator=libmocap mocap-export\n") !=
                  std::string::npos) {
            return Status::Ok();
          }
        }
        return NotOurs(path, "no generator=libmocap mocap-export header line");
      };
      break;
    case ExportFormat::kBvh:
      kind.is_ours = [](const std::string& path) {
        BvhSkeleton file, ours = MotionBvhSkeleton(Skeleton());
        BvhMotion motion;
        bool same = ReadBvh(path, &file, &motion).ok() && file.num_joints() == ours.num_joints();
        for (int j = 0; same && j < ours.num_joints(); ++j) {
          same = file.joints[j].name == ours.joints[j].name;
        }
        if (same) return Status::Ok();
        return NotOurs(path, "not a BVH of our body's skeleton");
      };
      break;
    case ExportFormat::kCsv:
      kind.is_ours = [](const std::string& path) {
        if (FirstLine(path).rfind(kCsvMarker, 0) == 0) return Status::Ok();
        return NotOurs(path, "its first line is not '# libmocap mocap-export ...'");
      };
      break;
  }
  return kind;
}

OutputKind GltfBinKind(const std::string& gltf_path) {
  OutputKind kind;
  kind.folder = false;
  kind.description = "glTF buffer file";
  kind.is_ours = [gltf_path](const std::string& path) {
    std::string gltf;
    if (ReadFile(gltf_path, &gltf).ok() && GltfGenerator(gltf).rfind("libmocap", 0) == 0 &&
        GltfBufferUri(gltf) == FileName(path)) {
      return Status::Ok();
    }
    return NotOurs(path, "no glTF of ours beside it refers to it");
  };
  return kind;
}

OutputKind AnglesCsvKind() {
  OutputKind kind = ExportFileKind(ExportFormat::kCsv);
  kind.description = "joint angles CSV file";
  return kind;
}

std::string AnglesCsvPath(const std::string& out) {
  return fs::path(out).replace_extension(".angles.csv").string();
}

std::string GltfBinPath(const std::string& out) {
  return fs::path(out).replace_extension(".bin").string();
}

std::vector<std::string> ExportOutputPaths(const std::string& out, const ExportOptions& options) {
  std::vector<std::string> paths;
  if (options.format == ExportFormat::kGltf) paths.push_back(GltfBinPath(out));
  if (options.angles) paths.push_back(AnglesCsvPath(out));
  paths.push_back(out);
  return paths;
}

Status CheckExportExtension(const std::string& out, ExportFormat format) {
  const std::string wanted = std::string(".") + ExportFormatName(format);
  if (Extension(out) != wanted || FileName(out) == wanted) {
    return Status::Error("--out " + out + ": a " + ExportFormatName(format) +
                         " export needs a file name ending in " + wanted);
  }
  return Status::Ok();
}

Status CheckExportOutputs(const std::string& out, const ExportOptions& options) {
  for (const std::string& path : ExportOutputPaths(out, options)) {
    const OutputKind kind = path == out                  ? ExportFileKind(options.format)
                            : path == AnglesCsvPath(out) ? AnglesCsvKind()
                                                         : GltfBinKind(out);
    MOCAP_RETURN_IF_ERROR(CheckOutput(path, kind));
  }
  return Status::Ok();
}

std::string ExportSummary::BriefReport() const {
  std::ostringstream out;
  out << frames << " frames at " << fps << " fps";
  if (!body.empty()) out << ", body " << body;
  out << "; wrote";
  for (size_t i = 0; i < written.size(); ++i) out << (i ? ", " : " ") << written[i];
  return out.str();
}

Status ResultFrameRate(const std::vector<int>& frames, const std::vector<double>& times,
                       double* fps) {
  if (frames.size() < 2) {
    *fps = 30.0;
    return Status::Ok();
  }
  std::vector<double> steps;
  for (size_t i = 1; i < frames.size(); ++i) {
    steps.push_back((times[i] - times[i - 1]) / (frames[i] - frames[i - 1]));
  }
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double step = steps[steps.size() / 2];
  if (!(step > 0)) return Status::Error("the result's times do not increase with its frames");
  double rate = 1.0 / step;
  if (std::abs(rate - std::round(rate)) < 1e-3 * rate) rate = std::round(rate);
  for (size_t i = 0; i < frames.size(); ++i) {
    const double expected = times[0] + (frames[i] - frames[0]) / rate;
    if (std::abs(times[i] - expected) > 0.25 / rate) {
      return Status::Error("frame " + std::to_string(frames[i]) + " at " + FormatDouble(times[i]) +
                           " s is off the frame rate " + FormatDouble(rate) +
                           " fps (times must be evenly spaced)");
    }
  }
  *fps = rate;
  return Status::Ok();
}

Status ExportResult(const std::string& result_dir, const std::string& out,
                    const ExportOptions& options, ExportSummary* summary) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(CheckExportOutputs(out, options));
  ResultFolder result;
  MOCAP_RETURN_IF_ERROR(ReadResultFolder(result_dir, &result));
  JointTrack& joints = result.joints;
  const std::string joints_path = JoinPath(result_dir, "joints.csv");
  if (joints.num_frames() == 0) return Status::Error(joints_path + ": no frames to export");
  ExportSummary out_summary;
  out_summary.frames = joints.num_frames();
  MOCAP_RETURN_IF_ERROR(
      ResultFrameRate(joints.frames, joints.times, &out_summary.fps).WithContext(joints_path));
  const double fps = out_summary.fps;
  ZeroLagFilterOptions filter;
  filter.cutoff_hz = options.filter_cutoff_hz;
  filter.rate_hz = fps;
  const bool smooth = options.filter_cutoff_hz > 0;
  if (smooth) MOCAP_RETURN_IF_ERROR(filter.Validate().WithContext("--filter"));

  BodyModel body;
  std::vector<BodyPose> poses;
  if (options.NeedsBody()) {
    MOCAP_RETURN_IF_ERROR(
        LoadResultBody(result_dir, result, options.body, &body, &poses, &out_summary.body));
    if (smooth) {
      std::vector<Eigen::VectorXd> rows(poses.begin(), poses.end());
      ZeroLagLowPassRows(joints.frames, filter, &rows);
      for (size_t f = 0; f < poses.size(); ++f) poses[f] = rows[f];
    }
  }
  if (smooth) {
    std::vector<Eigen::VectorXd> rows = JointRows(joints);
    ZeroLagLowPassRows(joints.frames, filter, &rows);
    for (int f = 0; f < joints.num_frames(); ++f) {
      for (size_t j = 0; j < joints.joint_names.size(); ++j) {
        joints.positions[f][j] = rows[f].segment<3>(3 * j);
      }
    }
  }
  JointAngleTrack angles;
  if (options.angles || options.format == ExportFormat::kMot) {
    MOCAP_RETURN_IF_ERROR(
        ComputeJointAngleTrack(body.skeleton, joints.frames, joints.times, poses, &angles));
  }

  // The main file's contents, then everything written in ExportOutputPaths order.
  std::string main, bin;
  const std::string stem = fs::path(out).stem().string();
  switch (options.format) {
    case ExportFormat::kGltf:
    case ExportFormat::kGlb: {
      GltfExportOptions gltf;
      gltf.binary = options.format == ExportFormat::kGlb;
      gltf.bin_uri = FileName(GltfBinPath(out));
      gltf.name = stem;
      GltfFiles files;
      MOCAP_RETURN_IF_ERROR(MakeGltf(body, joints.times, poses, gltf, &files));
      main = std::move(files.main);
      bin = std::move(files.bin);
      break;
    }
    case ExportFormat::kC3d:
      MOCAP_RETURN_IF_ERROR(C3dBytes(joints, fps, options, &main).WithContext(out));
      break;
    case ExportFormat::kTrc:
      MOCAP_RETURN_IF_ERROR(TrcText(joints, fps, options, out, &main).WithContext(out));
      break;
    case ExportFormat::kMot:
      MOCAP_RETURN_IF_ERROR(MotText(angles, options, stem, &main).WithContext(out));
      break;
    case ExportFormat::kBvh: {
      MotionBvhOptions bvh_options;
      bvh_options.units_per_metre = UnitsPerMetre(options.EffectiveUnits());
      BvhSkeleton skeleton;
      BvhMotion motion;
      MakeMotionBvh(body.skeleton, DenseMotion(joints.frames, poses, fps), bvh_options, &skeleton,
                    &motion);
      main = FormatBvh(skeleton, motion);
      break;
    }
    case ExportFormat::kCsv:
      main = JointsCsv(joints, options);
      break;
  }
  for (const std::string& path : ExportOutputPaths(out, options)) {
    if (path == out) {
      MOCAP_RETURN_IF_ERROR(ReplaceText(path, options.format, main));
    } else if (path == AnglesCsvPath(out)) {
      MOCAP_RETURN_IF_ERROR(
          ReplaceFileAtomically(path, AnglesCsvKind(), AnglesCsv(angles, options)));
    } else {
      MOCAP_RETURN_IF_ERROR(ReplaceFileAtomically(path, GltfBinKind(out), bin));
    }
    out_summary.written.push_back(path);
  }
  *summary = std::move(out_summary);
  return Status::Ok();
}

}  // namespace mocap
