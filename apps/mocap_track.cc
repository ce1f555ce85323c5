// mocap-track SEQ --out RESULT [--body builtin:default|BODY_DIR] [--cameras 0,1]
//             [--temporal none|linear|quadratic] [--init auto|truth] [--frames A:B] [--threads N]
// Tracks the body through a sequence (DESIGN.md §5, §7; docs/tracking.md) and writes the result
// folder (joints.csv, poses.csv, summary.json, motion.bvh) atomically.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <iostream>
#include <numeric>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/body/motion.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"
#include "mocap/io/motion_csv.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/tracking/tracker.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

const char* const kTool = "mocap-track";

// "0,1" -> {0, 1}: distinct non-negative integers. False when malformed.
bool ParseCameraList(const std::string& text, std::vector<int>* cameras) {
  cameras->clear();
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item.empty() || item.size() > 6 ||
        item.find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
    const int camera = std::stoi(item);
    if (std::find(cameras->begin(), cameras->end(), camera) != cameras->end()) return false;
    cameras->push_back(camera);
  }
  return !cameras->empty();
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = fraction * (values.size() - 1);
  const size_t low = static_cast<size_t>(std::floor(position));
  const size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (position - low) * (values[high] - values[low]);
}

std::string FrameFileName(int frame) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06d.png", frame);
  return buffer;
}

double Mean(const std::vector<double>& values) {
  return values.empty() ? 0.0
                        : std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

std::string Number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", std::isfinite(value) ? value : 0.0);
  return buffer;
}

// Writes the files into a fresh folder beside `out` and renames it into place. An existing `out`
// is replaced only when it is empty or looks like a result folder.
Status WriteResultFolder(const std::string& out, const Skeleton& skeleton, const JointTrack& joints,
                         const PoseTrack& poses, const Motion& motion,
                         const std::string& summary_json) {
  std::error_code error;
  const fs::path target(out);
  if (fs::exists(target, error)) {
    if (!fs::is_directory(target, error)) return Status::Error(out + ": exists and is not a folder");
    if (!fs::is_empty(target, error) && !fs::exists(target / "summary.json", error)) {
      return Status::Error(out + ": exists and is not a result folder; refusing to replace it");
    }
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!parent.empty()) MOCAP_RETURN_IF_ERROR(EnsureDirectory(parent.string()));
  const fs::path temp = parent / (".tmp-" + target.filename().string() + "-" +
                                  std::to_string(static_cast<long>(getpid())));
  fs::remove_all(temp, error);
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(temp.string()));
  Status status = WriteJointsCsv((temp / "joints.csv").string(), joints);
  if (status.ok()) status = WritePosesCsv((temp / "poses.csv").string(), poses);
  if (status.ok()) status = WriteMotionBvh((temp / "motion.bvh").string(), skeleton, motion);
  if (status.ok()) status = WriteFileAtomically((temp / "summary.json").string(), summary_json);
  if (status.ok()) {
    // Replace: move the old folder aside first, so that `out` is never half-written.
    const fs::path old = parent / (".old-" + target.filename().string() + "-" +
                                   std::to_string(static_cast<long>(getpid())));
    const bool had_old = fs::exists(target, error);
    if (had_old) fs::rename(target, old, error);
    if (!error) fs::rename(temp, target, error);
    if (error) {
      status = Status::Error(out + ": cannot move the result into place: " + error.message());
    } else if (had_old) {
      fs::remove_all(old, error);
    }
  }
  if (!status.ok()) fs::remove_all(temp, error);
  return status;
}

int Run(int argc, char** argv) {
  CLI::App app("Tracks the body through a depth sequence.", kTool);
  std::string seq, out, body_spec = "builtin:default", cameras_text, temporal_name = "quadratic",
                        init = "auto", frames_text;
  std::string weights_text, overlay_dir, detector_path;
  int threads = 1;
  int max_iterations = -1, render_stride = -1;
  double cost_tolerance = -1.0;
  app.add_option("SEQ", seq, "sequence folder")->required();
  app.add_option("--out", out, "result folder to write")->required();
  app.add_option("--body", body_spec, "builtin:default or a body folder");
  app.add_option("--cameras", cameras_text, "camera indices to track with, e.g. 0,1 (default all)");
  app.add_option("--temporal", temporal_name, "prediction model: none, linear, quadratic")
      ->check(CLI::IsMember({"none", "linear", "quadratic"}));
  app.add_option("--init", init, "initialisation: auto (pose detector) or truth")
      ->check(CLI::IsMember({"auto", "truth"}));
  app.add_option("--detector", detector_path,
                 "body-part forest for --init auto (default: the shipped one)");
  app.add_option("--frames", frames_text, "frame range A:B (A <= frame < B)");
  app.add_option("--weights", weights_text,
                 "term weights to change, e.g. extra=0.3,previous=5 (docs/tracking.md)");
  app.add_option("--overlay", overlay_dir,
                 "write a fit picture per frame and camera here (<camera>/000000.png)");
  app.add_option("--threads", threads, "render threads")->check(CLI::Range(1, 256));
  app.add_option("--iterations", max_iterations,
                 "at most this many solver iterations per frame (default 10)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--stride", render_stride,
                 "render and data-term pixel stride (default 2; 1 = every pixel)")
      ->check(CLI::Range(1, 16));
  app.add_option("--cost-tolerance", cost_tolerance,
                 "stop when a step lowers the energy by less than this fraction (default 1e-3)")
      ->check(CLI::Range(0.0, 1.0));
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  int begin = 0, end = -1;
  if (!frames_text.empty() && !ParseFrameRange(frames_text, &begin, &end)) {
    std::cerr << kTool << ": --frames " << frames_text << ": expected A:B with A < B\n";
    return kExitBadUsage;
  }
  std::vector<int> selected;
  if (!cameras_text.empty() && !ParseCameraList(cameras_text, &selected)) {
    std::cerr << kTool << ": --cameras " << cameras_text
              << ": expected distinct camera indices such as 0,1\n";
    return kExitBadUsage;
  }
  TrackerOptions options;
  TemporalModelFromName(temporal_name, &options.temporal);  // checked by CLI11
  options.threads = threads;
  if (max_iterations > 0) options.solver.max_iterations = max_iterations;
  if (render_stride > 0) options.solver.render_stride = render_stride;
  if (cost_tolerance >= 0.0) options.solver.cost_tolerance = cost_tolerance;
  if (!weights_text.empty()) {
    std::stringstream stream(weights_text);
    std::string item;
    while (std::getline(stream, item, ',')) {
      const size_t equals = item.find('=');
      char* end_of_number = nullptr;
      const double weight =
          equals == std::string::npos ? 0.0 : std::strtod(item.c_str() + equals + 1, &end_of_number);
      if (equals == std::string::npos || end_of_number == item.c_str() + equals + 1 ||
          *end_of_number != '\0' || !std::isfinite(weight) || weight < 0.0) {
        std::cerr << kTool << ": --weights " << item << ": expected NAME=WEIGHT (>= 0)\n";
        return kExitBadUsage;
      }
      const std::string name = item.substr(0, equals);
      bool found = false;
      for (TermConfig& config : options.terms) {
        if (config.name == name) {
          config.weight = weight;
          found = true;
        }
      }
      if (!found) options.terms.push_back({name, weight});  // Validate names unknown terms
    }
  }

  SequenceFrameSourceOptions source_options;
  source_options.begin_frame = begin;
  source_options.end_frame = end;
  // Colour only feeds the rgb term: decoding it costs ~5 ms per image otherwise wasted.
  source_options.read_color = false;
  for (const TermConfig& config : options.terms) {
    if (config.name == "rgb" && config.weight > 0.0) source_options.read_color = true;
  }
  if (!overlay_dir.empty()) source_options.read_color = true;  // the colour overlay
  SequenceFrameSource source;
  Status status = source.Open(seq, source_options);
  if (!status.ok()) return ReportStatus(kTool, status);
  const CameraRig& rig = source.rig();
  if (selected.empty()) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) selected.push_back(static_cast<int>(c));
  }
  for (int c : selected) {
    if (c >= static_cast<int>(rig.cameras.size())) {
      return ReportStatus(kTool, Status::Error("--cameras: " + seq + " has " +
                                               std::to_string(rig.cameras.size()) +
                                               " cameras, no camera " + std::to_string(c)));
    }
  }
  if (source.num_frames() <= 0) {
    return ReportStatus(kTool, Status::Error(seq + ": no frames in the range " +
                                             (frames_text.empty() ? "" : frames_text)));
  }
  // --init auto: the shipped (or --detector) forest; read before the slow steps.
  PartForest forest;
  if (init == "auto") {
    if (detector_path.empty()) detector_path = DefaultDetectorPath(argv[0]);
    if (detector_path.empty()) {
      return ReportStatus(kTool, Status::Error("--init auto: no detector forest found (looked "
                                               "for $MOCAP_DETECTOR and share/mocap/" +
                                               std::string(kForestFileName) +
                                               "); pass --detector FILE or use --init truth"));
    }
    status = forest.Read(detector_path);
    if (!status.ok()) return ReportStatus(kTool, status);
  }

  BodyModel body;
  status = LoadBody(body_spec, "", &body);
  if (!status.ok()) return ReportStatus(kTool, status);

  std::vector<Camera> cameras;
  for (int c : selected) cameras.push_back(rig.cameras[c].camera);
  Tracker tracker(body, cameras, options);
  status = tracker.Init();
  if (!status.ok()) return ReportStatus(kTool, status);
  std::unique_ptr<PoseDetector> detector;
  if (init == "auto") {
    detector = std::make_unique<PoseDetector>(&forest, &body);
    tracker.SetDetector(detector.get());
  }

  // Backgrounds learned from the sequence (all its frames, not only the tracked range).
  std::vector<FloatImage> backgrounds;
  status = LearnBackgrounds(source.reader(), selected, options.background, &backgrounds);
  if (!status.ok()) return ReportStatus(kTool, status);
  for (size_t k = 0; k < selected.size(); ++k) {
    status = tracker.SetBackground(static_cast<int>(k), backgrounds[k]);
    if (!status.ok()) return ReportStatus(kTool, status.WithContext(rig.cameras[selected[k]].camera.name));
  }

  // --init truth: the first tracked frame's pose from SEQ/truth/poses.csv, nothing after it.
  const std::string truth_path = JoinPath(JoinPath(seq, "truth"), "poses.csv");
  PoseTrack truth;
  std::vector<int> truth_column(kNumBodyDofs, -1);
  if (init == "truth") {
    status = ReadPosesCsv(truth_path, &truth);
    if (!status.ok()) return ReportStatus(kTool, status);
  }
  for (int k = 0; k < kNumBodyDofs && init == "truth"; ++k) {
    const std::string& name = body.skeleton.dof(k).name;
    for (size_t j = 0; j < truth.column_names.size(); ++j) {
      if (truth.column_names[j] == name) truth_column[k] = static_cast<int>(j);
    }
    if (truth_column[k] < 0) {
      return ReportStatus(kTool, Status::Error(truth_path + ": no column " + name));
    }
  }

  JointTrack joints;
  joints.joint_names = EvaluationJointNames();
  PoseTrack poses;
  for (int k = 0; k < kNumBodyDofs; ++k) poses.column_names.push_back(body.skeleton.dof(k).name);
  static const char* const kCorrectionNames[] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  for (size_t k = 1; k < selected.size(); ++k) {
    for (const char* name : kCorrectionNames) {
      poses.column_names.push_back(rig.cameras[selected[k]].camera.name + "_" + name);
    }
  }
  Motion motion;
  motion.fps = rig.fps;
  std::vector<int> failed_frames, reinit_frames, skipped_frames;
  std::vector<std::vector<double>> ratios(selected.size());
  std::vector<double> total_ms, preprocess_ms, render_ms, terms_ms, solve_ms, iterations;
  std::vector<std::string> term_names;
  std::vector<double> term_ms_sum;  // per term, summed over frames

  if (!overlay_dir.empty()) {
    for (int c : selected) {
      status = EnsureDirectory(JoinPath(overlay_dir, rig.cameras[c].camera.name));
      if (!status.ok()) return ReportStatus(kTool, status);
    }
  }
  ColorImage overlay;

  ProgressLine progress(kTool, "frames", source.num_frames());
  MultiFrame frame;
  TrackerFrameResult result;
  std::vector<const DepthImage*> depths(selected.size());
  std::vector<const ColorImage*> colors;
  if (tracker.uses_color()) {
    colors.assign(selected.size(), nullptr);
    for (int c : selected) {
      if (!rig.cameras[c].has_color || !rig.cameras[c].color_registered) {
        std::cerr << kTool << ": warning: camera " << rig.cameras[c].camera.name
                  << " has no colour registered to depth; the rgb term skips it\n";
      }
    }
  }
  for (int done = 0;; ++done) {
    bool finished = false;
    status = source.Next(&frame, &finished);
    if (!status.ok()) return ReportStatus(kTool, status);
    if (finished) break;
    bool complete = true;
    for (size_t k = 0; k < selected.size(); ++k) {
      const CameraFrame& camera_frame = frame.cameras[selected[k]];
      complete = complete && camera_frame.present;
      depths[k] = &camera_frame.depth;
      if (!colors.empty()) {
        const RigCamera& rig_camera = rig.cameras[selected[k]];
        colors[k] = camera_frame.has_color && rig_camera.color_registered ? &camera_frame.color
                                                                          : nullptr;
      }
    }
    if (!complete) continue;  // a camera has no frame near this time: nothing to fit
    const double time = static_cast<double>(frame.timestamp_us) * 1e-6;
    if (!tracker.initialised() && init == "truth") {
      int row = -1;
      for (int r = 0; r < truth.num_frames(); ++r) {
        if (truth.frames[r] == frame.index) row = r;
      }
      if (row < 0) {
        return ReportStatus(kTool, Status::Error(truth_path + ": no pose for frame " +
                                                 std::to_string(frame.index)));
      }
      BodyPose pose;
      for (int k = 0; k < kNumBodyDofs; ++k) pose[k] = truth.values[row][truth_column[k]];
      tracker.Initialise(pose);
    }
    const bool had_state = tracker.initialised();
    status = tracker.Track(time, depths, colors, &result);
    if (!status.ok() && !had_state && init == "auto") {
      skipped_frames.push_back(frame.index);  // nobody found yet: try the next frame
      progress.Update(done + 1);
      continue;
    }
    if (!status.ok()) {
      return ReportStatus(kTool, status.WithContext("frame " + std::to_string(frame.index)));
    }
    for (size_t k = 0; k < selected.size() && !overlay_dir.empty(); ++k) {
      tracker.RenderOverlay(static_cast<int>(k), &overlay);
      const std::string camera_dir =
          JoinPath(overlay_dir, rig.cameras[selected[k]].camera.name);
      status = WriteColorPng(JoinPath(camera_dir, FrameFileName(frame.index)), overlay);
      if (!status.ok()) return ReportStatus(kTool, status);
      const CameraFrame& camera_frame = frame.cameras[selected[k]];
      if (camera_frame.has_color && rig.cameras[selected[k]].color_registered) {
        tracker.RenderColorOverlay(static_cast<int>(k), camera_frame.color, &overlay);
        status = WriteColorPng(JoinPath(camera_dir, "color_" + FrameFileName(frame.index)),
                               overlay);
        if (!status.ok()) return ReportStatus(kTool, status);
      }
    }
    joints.AddFrame(frame.index, time, result.joints);
    poses.AddFrame(frame.index, time, result.state);
    motion.poses.push_back(BodyPoseOfState(result.state));
    if (result.failure.failed) failed_frames.push_back(frame.index);
    if (result.detected && had_state) reinit_frames.push_back(frame.index);
    for (size_t k = 0; k < selected.size(); ++k) ratios[k].push_back(result.effective_ratio[k]);
    total_ms.push_back(result.times.total);
    preprocess_ms.push_back(result.times.preprocess);
    render_ms.push_back(result.times.render);
    terms_ms.push_back(result.times.terms);
    solve_ms.push_back(result.times.solve);
    iterations.push_back(result.solver.iterations);
    for (const TermSummary& term : result.solver.terms) {
      const auto found = std::find(term_names.begin(), term_names.end(), term.name);
      if (found == term_names.end()) {
        term_names.push_back(term.name);
        term_ms_sum.push_back(term.time_ms);
      } else {
        term_ms_sum[found - term_names.begin()] += term.time_ms;
      }
    }
    progress.Update(done + 1);
  }
  if (joints.num_frames() == 0) {
    return ReportStatus(kTool, Status::Error(
                                   skipped_frames.empty()
                                       ? seq + ": no frame has every selected camera"
                                       : seq + ": the pose detector found nobody in any frame"));
  }

  auto list = [](const std::vector<int>& values) {
    std::string text = "[";
    for (size_t k = 0; k < values.size(); ++k) text += (k ? ", " : "") + std::to_string(values[k]);
    return text + "]";
  };
  std::ostringstream json;
  json << "{\n  \"frames\": " << joints.num_frames() << ",\n";
  // Frames the detector re-initialised after a failure (not the first initialisation), and the
  // leading frames skipped because it found nobody yet.
  json << "  \"reinit_frames\": " << list(reinit_frames) << ",\n";
  json << "  \"skipped_frames\": " << list(skipped_frames) << ",\n";
  json << "  \"failed_frames\": " << list(failed_frames) << ",\n";
  json << "  \"effective_ratio\": [";
  for (size_t k = 0; k < ratios.size(); ++k) json << (k ? ", " : "") << Number(Mean(ratios[k]));
  json << "],\n  \"cameras\": [";
  for (size_t k = 0; k < selected.size(); ++k) {
    json << (k ? ", " : "") << "\"" << rig.cameras[selected[k]].camera.name << "\"";
  }
  json << "],\n  \"temporal\": \"" << TemporalModelName(options.temporal) << "\",\n";
  json << "  \"init\": \"" << init << "\",\n";
  json << "  \"ms_per_frame\": {\"mean\": " << Number(Mean(total_ms))
       << ", \"median\": " << Number(Percentile(total_ms, 0.5))
       << ", \"p95\": " << Number(Percentile(total_ms, 0.95)) << "},\n";
  json << "  \"stage_ms\": {\"preprocess\": " << Number(Mean(preprocess_ms))
       << ", \"render\": " << Number(Mean(render_ms)) << ", \"terms\": " << Number(Mean(terms_ms))
       << ", \"solve\": " << Number(Mean(solve_ms)) << "},\n";
  json << "  \"term_ms\": {";
  for (size_t t = 0; t < term_names.size(); ++t) {
    json << (t ? ", " : "") << "\"" << term_names[t]
         << "\": " << Number(term_ms_sum[t] / static_cast<double>(total_ms.size()));
  }
  json << "},\n  \"solver_iterations\": " << Number(Mean(iterations)) << ",\n";
  json << "  \"threads\": " << threads << ",\n";
  // Peak resident memory of the whole run (Linux reports ru_maxrss in KiB).
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  json << "  \"peak_memory_mb\": " << Number(usage.ru_maxrss / 1024.0) << "\n}\n";

  status = WriteResultFolder(out, body.skeleton, joints, poses, motion, json.str());
  if (!status.ok()) return ReportStatus(kTool, status);
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
