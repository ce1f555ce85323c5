// Test helper of tests/mocap_export_test.cmake: reads a file mocap-export wrote back with our
// own readers and holds it against the result folder it came from.
//   export_check RESULT FILE FORMAT UNITS UP [--filter HZ]
// C3D: header and parameter fields against each other and the result (key, parameter block,
// processor, POINT:USED / FRAMES / RATE / SCALE / DATA_START / UNITS / LABELS, first and last
// frame), every point and residual; TRC and MOT: every column and value, and that writing what
// was read gives the same text back; CSV: every value; BVH: our skeleton, frame count and time,
// joint positions by BVH forward kinematics. Exit 0 when all hold, 1 otherwise.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "mocap/body/body_io.h"
#include "mocap/body/motion.h"
#include "mocap/export/exporter.h"
#include "mocap/export/joint_angles.h"
#include "mocap/export/zero_lag_filter.h"
#include "mocap/io/bvh.h"
#include "mocap/io/c3d.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"
#include "mocap/io/opensim_files.h"
#include "mocap/io/result_io.h"

namespace mocap {
namespace {

int failures = 0;

void Check(bool ok, const std::string& what) {
  if (!ok) {
    std::cerr << "FAIL " << what << "\n";
    ++failures;
  }
}

bool Near(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance; }

// The result's joints as the export saw them (smoothed like it when asked).
JointTrack ExpectedJoints(const ResultFolder& result, double fps, double cutoff) {
  JointTrack joints = result.joints;
  if (cutoff <= 0) return joints;
  ZeroLagFilterOptions filter;
  filter.cutoff_hz = cutoff;
  filter.rate_hz = fps;
  std::vector<Eigen::VectorXd> rows;
  for (const auto& frame : joints.positions) {
    Eigen::VectorXd row(3 * frame.size());
    for (size_t j = 0; j < frame.size(); ++j) row.segment<3>(3 * j) = frame[j];
    rows.push_back(row);
  }
  ZeroLagLowPassRows(joints.frames, filter, &rows);
  for (size_t f = 0; f < rows.size(); ++f) {
    for (size_t j = 0; j < joints.joint_names.size(); ++j) {
      joints.positions[f][j] = rows[f].segment<3>(3 * j);
    }
  }
  return joints;
}

void CheckC3d(const std::string& path, const JointTrack& joints, double fps,
              const ExportOptions& options) {
  C3dFile file;
  const Status read = ReadC3d(path, &file);
  Check(read.ok(), read.message());
  if (!read.ok()) return;
  std::string bytes;
  Check(ReadFile(path, &bytes).ok() && bytes.size() % 512 == 0, "file size is whole blocks");
  const int n = static_cast<int>(joints.joint_names.size());
  const int span = joints.frames.back() - joints.frames.front() + 1;
  auto number = [&](const char* group, const char* name) {
    const C3dParameter* p = file.Find(group, name);
    Check(p != nullptr && !p->Numbers().empty(), std::string(group) + ":" + name + " present");
    return p != nullptr && !p->Numbers().empty() ? p->Numbers()[0] : std::nan("");
  };
  Check(file.key == 0x50 && file.parameter_block == 2, "header word 1: block 2, key 0x50");
  Check(file.processor_type == 84, "processor type 84 (Intel)");
  Check(file.header_points == n && number("POINT", "USED") == n, "points: header = USED = 15");
  Check(file.first_frame == joints.frames.front() + 1, "first frame = result's first + 1");
  Check(file.last_frame == joints.frames.back() + 1, "last frame = result's last + 1");
  Check(number("POINT", "FRAMES") == span, "POINT:FRAMES = last - first + 1");
  Check(file.header_frame_rate == static_cast<float>(fps) &&
            number("POINT", "RATE") == file.header_frame_rate,
        "rate: header = POINT:RATE = the result's fps");
  Check(file.header_scale < 0 && number("POINT", "SCALE") == file.header_scale,
        "scale: negative (float), header = POINT:SCALE");
  Check(number("POINT", "DATA_START") == file.header_data_start &&
            file.header_data_start == 2 + file.parameter_blocks,
        "DATA_START: header = parameter, right after the parameter blocks");
  Check(number("ANALOG", "USED") == 0 && file.header_analog_per_frame == 0, "no analog data");
  Check(file.event_label_key == 12345, "header word 150 = 12345");
  const C3dParameter* units = file.Find("POINT", "UNITS");
  Check(
      units != nullptr && units->AsStrings() == std::vector<std::string>{options.EffectiveUnits()},
      "POINT:UNITS");
  const C3dParameter* labels = file.Find("POINT", "LABELS");
  Check(labels != nullptr && labels->AsStrings() == joints.joint_names, "POINT:LABELS");
  const C3dParameter* company = file.Find("MANUFACTURER", "COMPANY");
  Check(company != nullptr && company->AsStrings() == std::vector<std::string>{"libmocap"},
        "MANUFACTURER:COMPANY");
  Check(static_cast<int>(file.positions.size()) == span, "frames of point data");
  if (static_cast<int>(file.positions.size()) != span) return;
  const double step = std::abs(file.header_scale);
  double worst = 0;
  int invalid = 0;
  for (int k = 0; k < span; ++k) {
    const int row = joints.FindFrame(joints.frames.front() + k);
    for (int j = 0; j < n; ++j) {
      if (row < 0) {
        Check(file.residuals[k][j] == -1.0f, "untracked frame marked invalid");
        ++invalid;
        continue;
      }
      const Eigen::Vector3d expected = ExportPoint(joints.positions[row][j], options);
      worst = std::max(worst, (file.positions[k][j].cast<double>() - expected).norm() /
                                  std::max(1.0, expected.norm()));
      const double residual_steps = file.residuals[k][j] / step;
      if (joints.confidence.empty()) {
        Check(file.residuals[k][j] == 0.0f, "residual 0 without confidence");
      } else {
        const double confidence = 1.0 - (std::round(residual_steps) - 1.0) / 254.0;
        Check(Near(confidence, joints.confidence[row][j], 0.5 / 254 + 1e-6),
              "residual carries the confidence");
      }
    }
  }
  Check(worst < 1e-6,
        "points equal the result's joints (relative error " + std::to_string(worst) + ")");
  std::cout << path << ": C3D " << span << " frames x " << n << " points, " << invalid / n
            << " untracked frames, worst relative point error " << worst << "\n";
}

void CheckTrc(const std::string& path, const JointTrack& joints, double fps,
              const ExportOptions& options) {
  std::string text;
  TrcData trc;
  Check(ReadFile(path, &text).ok(), "readable");
  const Status parsed = ParseTrc(text, path, &trc);
  Check(parsed.ok(), parsed.message());
  if (!parsed.ok()) return;
  Check(trc.generator == "libmocap mocap-export", "line 1 generator");
  Check(trc.data_rate == fps && trc.camera_rate == fps, "DataRate = CameraRate = fps");
  Check(trc.units == options.EffectiveUnits(), "Units");
  Check(trc.markers == joints.joint_names, "marker names = the 15 joints");
  Check(static_cast<int>(trc.positions.size()) == joints.num_frames(),
        "NumFrames = tracked frames");
  for (int f = 0; f < joints.num_frames() && f < static_cast<int>(trc.positions.size()); ++f) {
    Check(trc.frame_numbers[f] == joints.frames[f] + 1, "Frame# = frame + 1");
    Check(trc.times[f] == joints.times[f], "Time = the result's time");
    for (size_t j = 0; j < joints.joint_names.size(); ++j) {
      Check(trc.positions[f][j] == ExportPoint(joints.positions[f][j], options),
            "marker " + joints.joint_names[j] + " in frame " + std::to_string(joints.frames[f]));
    }
  }
  std::string again;
  Check(FormatTrc(trc, &again).ok() && again == text, "TRC round trip gives the same text");
  std::cout << path << ": TRC " << trc.positions.size() << " rows x " << trc.markers.size()
            << " markers, " << trc.units << ", exact\n";
}

void CheckMot(const std::string& path, const ResultFolder& result, const BodyModel& body,
              double fps, const ExportOptions& options) {
  std::string text;
  MotData mot;
  Check(ReadFile(path, &text).ok(), "readable");
  const Status parsed = ParseMot(text, path, &mot);
  Check(parsed.ok(), parsed.message());
  if (!parsed.ok()) return;
  std::vector<std::string> columns = JointAngleNames();
  for (const char* axis : {"pelvis_tx", "pelvis_ty", "pelvis_tz"}) columns.push_back(axis);
  Check(mot.columns == columns, "MOT columns = the 48 angles and the pelvis position");
  Check(mot.in_degrees, "inDegrees=yes");
  Check(mot.HeaderValue("generator") == "libmocap mocap-export", "generator header line");
  Check(static_cast<int>(mot.rows.size()) == result.joints.num_frames(), "nRows = tracked frames");
  // The angles from the result's poses through the body, as the export computes them.
  std::vector<BodyPose> poses;
  const PoseTrack& track = result.poses;
  for (int f = 0; f < track.num_frames(); ++f) {
    BodyPose pose;
    for (int k = 0; k < kNumBodyDofs; ++k) {
      for (size_t c = 0; c < track.column_names.size(); ++c) {
        if (track.column_names[c] == body.skeleton.dof(k).name) pose[k] = track.values[f][c];
      }
    }
    if (!poses.empty()) {
      pose.segment<3>(3) = ContinuousRotationVector(pose.segment<3>(3), poses.back().segment<3>(3));
    }
    poses.push_back(pose);
  }
  if (options.filter_cutoff_hz > 0) {
    ZeroLagFilterOptions filter;
    filter.cutoff_hz = options.filter_cutoff_hz;
    filter.rate_hz = fps;
    std::vector<Eigen::VectorXd> rows(poses.begin(), poses.end());
    ZeroLagLowPassRows(track.frames, filter, &rows);
    for (size_t f = 0; f < poses.size(); ++f) poses[f] = rows[f];
  }
  JointAngleTrack angles;
  Check(ComputeJointAngleTrack(body.skeleton, track.frames, track.times, poses, &angles).ok(),
        "angles");
  double worst = 0;
  for (size_t f = 0; f < mot.rows.size() && f < angles.degrees.size(); ++f) {
    Check(mot.times[f] == result.joints.times[f], "time column");
    worst = std::max(worst, (mot.rows[f].head(48) - angles.degrees[f]).cwiseAbs().maxCoeff());
    worst =
        std::max(worst, (mot.rows[f].tail<3>() - ExportPoint(angles.pelvis_positions[f], options))
                            .cwiseAbs()
                            .maxCoeff());
  }
  Check(worst == 0.0, "MOT values = the joint angles (worst " + std::to_string(worst) + ")");
  std::string again;
  Check(FormatMot(mot, &again).ok() && again == text, "MOT round trip gives the same text");
  std::cout << path << ": MOT " << mot.rows.size() << " rows x " << mot.columns.size()
            << " columns, exact\n";
}

void CheckCsv(const std::string& path, const JointTrack& joints, const ExportOptions& options) {
  std::string text;
  Check(ReadFile(path, &text).ok(), "readable");
  Check(text.rfind("# libmocap mocap-export", 0) == 0, "marker line");
  CsvReader csv;
  const Status opened = csv.OpenText(path, text.substr(text.find('\n') + 1));
  Check(opened.ok(), opened.message());
  if (!opened.ok()) return;
  std::vector<std::string> header = {"frame", "time", "joint", "x", "y", "z"};
  if (!joints.confidence.empty()) header.push_back("confidence");
  Check(csv.header() == header, "CSV columns");
  int rows = 0;
  for (int f = 0; f < joints.num_frames(); ++f) {
    for (size_t j = 0; j < joints.joint_names.size(); ++j) {
      bool end = false;
      if (!csv.Next(&end).ok() || end) {
        Check(false, "a row per frame and joint");
        return;
      }
      int frame = 0;
      double time = 0;
      Eigen::Vector3d p;
      Check(csv.GetInt(0, &frame).ok() && frame == joints.frames[f], "frame");
      Check(csv.GetDouble(1, &time).ok() && time == joints.times[f], "time");
      Check(csv.field(2) == joints.joint_names[j], "joint");
      for (int k = 0; k < 3; ++k) Check(csv.GetDouble(3 + k, &p[k]).ok(), "number");
      Check(p == ExportPoint(joints.positions[f][j], options), "position");
      ++rows;
    }
  }
  bool end = false;
  Check(csv.Next(&end).ok() && end, "no further rows");
  std::cout << path << ": CSV " << rows << " rows, exact\n";
}

void CheckBvh(const std::string& path, const JointTrack& joints, double fps,
              const ExportOptions& options) {
  BvhSkeleton skeleton;
  BvhMotion motion;
  const Status read = ReadBvh(path, &skeleton, &motion);
  Check(read.ok(), read.message());
  if (!read.ok()) return;
  const int span = joints.frames.back() - joints.frames.front() + 1;
  Check(skeleton.num_joints() == 21, "21 BVH joints (16 parts, 5 end sites)");
  Check(motion.num_frames() == span, "a BVH frame per frame from the first to the last");
  Check(Near(motion.frame_time, 1.0 / fps, 1e-9), "Frame Time = 1 / fps");
  const double scale = options.EffectiveUnits() == "mm"   ? 1000
                       : options.EffectiveUnits() == "cm" ? 100
                                                          : 1;
  const std::pair<const char*, const char*> at_joint[] = {{"neck", "head"},
                                                          {"torso", "chest"},
                                                          {"left_elbow", "left_forearm"},
                                                          {"right_knee", "right_shank"},
                                                          {"left_ankle", "left_foot"},
                                                          {"right_hip", "right_thigh"}};
  double worst = 0;
  for (int f = 0; f < joints.num_frames(); ++f) {
    const int k = joints.frames[f] - joints.frames.front();
    const Eigen::Matrix3Xd positions =
        BvhGlobalPositions(skeleton, motion.frames.row(k).transpose());
    for (const auto& [joint, part] : at_joint) {
      const int j = joints.JointIndex(joint);
      const int b = skeleton.FindJoint(part);
      if (j < 0 || b < 0) continue;
      worst = std::max(worst, (positions.col(b) / scale - joints.positions[f][j]).norm());
    }
  }
  Check(worst < 1e-6, "BVH joints = the result's (worst " + std::to_string(worst) + " m)");
  std::cout << path << ": BVH " << motion.num_frames() << " frames, joints within " << worst
            << " m\n";
}

int Run(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: export_check RESULT FILE FORMAT UNITS UP [--filter HZ]\n";
    return 2;
  }
  const std::string result_dir = argv[1], path = argv[2];
  ExportOptions options;
  if (!ExportFormatFromName(argv[3], &options.format)) return 2;
  options.units = argv[4] == std::string("-") ? "" : argv[4];
  options.up = argv[5] == std::string("z") ? UpAxis::kZ : UpAxis::kY;
  if (argc >= 8 && argv[6] == std::string("--filter"))
    options.filter_cutoff_hz = std::stod(argv[7]);
  ResultFolder result;
  const Status read = ReadResultFolder(result_dir, &result);
  if (!read.ok()) {
    std::cerr << read.message() << "\n";
    return 1;
  }
  double fps = 0;
  Check(ResultFrameRate(result.joints.frames, result.joints.times, &fps).ok(), "frame rate");
  const JointTrack joints = ExpectedJoints(result, fps, options.filter_cutoff_hz);
  switch (options.format) {
    case ExportFormat::kC3d:
      CheckC3d(path, joints, fps, options);
      break;
    case ExportFormat::kTrc:
      CheckTrc(path, joints, fps, options);
      break;
    case ExportFormat::kCsv:
      CheckCsv(path, joints, options);
      break;
    case ExportFormat::kBvh:
      CheckBvh(path, joints, fps, options);
      break;
    case ExportFormat::kMot: {
      BodyModel body;
      const Status loaded = LoadBody(result.summary.body, "", &body);
      Check(loaded.ok(), loaded.message());
      if (loaded.ok()) CheckMot(path, result, body, fps, options);
      break;
    }
    default:
      std::cerr << "export_check: glTF is checked by tests/node/gltf_check.mjs\n";
      return 2;
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) { return mocap::Run(argc, argv); }
