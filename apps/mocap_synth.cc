// mocap-synth: a synthetic sequence of a body moving in front of simulated Kinect v1 sensors
// (DESIGN.md §7, §8; docs/simulator.md).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/body/body_shape.h"
#include "mocap/body/motion.h"
#include "mocap/body/retarget.h"
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/synth/simulator.h"

int main(int argc, char** argv) {
  using namespace mocap;
  InitTool(argv[0]);
  const std::string tool = "mocap-synth";
  CLI::App app{
      "Synthesises a depth (and colour) sequence with ground truth: a body following a "
      "motion, seen by simulated Kinect v1 sensors in a room.",
      tool};
  std::string motion_spec, out_dir, subject = "builtin:default", shape,
                                    rig_spec = "builtin:two-kinect";
  std::string noise = "kinect-v1";
  LoadMotionOptions motion_options;
  SimulatorOptions options;
  bool interference = false, center = false;
  std::vector<std::string> absent_texts, dark_texts;
  app.add_option("--motion", motion_spec, "FILE.bvh, a poses .csv, or builtin:NAME")->required();
  app.add_option("--map", motion_options.map,
                 "retarget map for a .bvh motion: a built-in name (cc, max, mb, makehuman, mocap) "
                 "or a YAML file (docs/motion.md); default: detected from the joint names");
  app.add_option("--out", out_dir, "output sequence folder")->required();
  app.add_option("--subject", subject, "builtin:default or a body folder")->capture_default_str();
  app.add_option("--shape", shape, "body shape of builtin:default, e.g. height=1.8,hip_width=1.1");
  app.add_option("--rig", rig_spec, "builtin:two-kinect or a rig.yaml")->capture_default_str();
  app.add_option("--frames", options.frames, "output frames (0 = to the end of the motion)")
      ->check(NonNegativeInt());
  app.add_option("--start", options.start, "first motion frame")->check(NonNegativeInt());
  app.add_option("--noise", noise, "sensor model")
      ->check(CLI::IsMember({"kinect-v1", "none"}))
      ->capture_default_str();
  int64_t seed = static_cast<int64_t>(options.seed);
  app.add_option("--seed", seed, "random seed (>= 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--interference", interference,
               "add the mutual interference of the sensors (extra dropouts, kinect-v1 only)");
  app.add_flag("--center", center,
               "shift the motion horizontally so the root's path over the output frames is "
               "centred on the rig's target (x = z = 0)");
  app.add_option("--absent", absent_texts,
                 "output frames A:B in which the person is out of view (repeatable)");
  app.add_option("--dark", dark_texts,
                 "CAMERA=A:B: that camera delivers empty frames A <= frame < B (repeatable)");
  app.add_flag("--camera-joints", options.camera_joints,
               "also write truth/joints_<camera>.csv: the truth joints in each camera's frame "
               "(what a per-camera skeleton tracker reports; input of mocap-calibrate --joints)");
  app.add_option("--threads", options.threads, "worker threads (0 = all cores)")
      ->check(ThreadCount());
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  ParseSensorNoise(noise, &options.noise);
  options.seed = static_cast<uint64_t>(seed);
  for (const std::string& text : absent_texts) {
    SimulatorOptions::FrameRange range;
    if (!ParseFrameRange(text, &range.begin, &range.end).ok() || range.end < 0) {
      std::cerr << tool << ": --absent " << text << ": expected A:B with A < B\n";
      return kExitBadUsage;
    }
    options.absent.push_back(range);
  }
  if (interference) options.kinect.interference_fraction = 0.03;

  // The cheap checks first: building the template body takes seconds.
  Status status = CheckOutput(out_dir, SimulatedSequenceKind());
  if (!status.ok()) return ReportStatus(tool, status);
  CameraRig rig;
  status = ParseRigSpec(rig_spec, &rig);
  if (!status.ok()) return ReportStatus(tool, status);
  for (const std::string& text : dark_texts) {
    const size_t equals = text.find('=');
    SimulatorOptions::DarkCamera dark;
    if (equals == std::string::npos ||
        !ParseFrameRange(text.substr(equals + 1), &dark.frames.begin, &dark.frames.end).ok() ||
        dark.frames.end < 0) {
      std::cerr << tool << ": --dark " << text << ": expected CAMERA=A:B with A < B\n";
      return kExitBadUsage;
    }
    dark.camera = rig.FindCamera(text.substr(0, equals));
    if (dark.camera < 0) {
      return ReportStatus(tool, Status::Error("--dark " + text + ": no camera " +
                                              text.substr(0, equals) + " in the rig"));
    }
    options.dark.push_back(dark);
  }
  if (motion_spec.rfind("builtin:", 0) != 0 && !std::filesystem::is_regular_file(motion_spec))
    return ReportStatus(tool, Status::Error(motion_spec + ": no such file"));
  if (subject == "builtin:default") {
    BodyShape body_shape;
    status = BodyShape::Parse(shape, &body_shape);
    if (!status.ok()) return ReportUsageError(tool, status.WithContext("--shape"));
  }
  BodyModel body;
  status = LoadBody(subject, shape, &body);
  if (!status.ok()) return ReportStatus(tool, status);
  if (options.frames > 0) {
    // Only the motion frames the output uses are retargeted (issue 15: a long clip was solved
    // whole for --frames 15), counted at the retargeted motion's rate.
    const double used = options.start +
                        std::ceil((options.frames - 1.0) * motion_options.retarget.fps / rig.fps) +
                        2;
    motion_options.retarget.max_frames =
        static_cast<int>(std::min<double>(used, kMaxRetargetFrames));
  }
  Motion motion;
  status = LoadMotion(motion_spec, body.skeleton, motion_options, &motion);
  if (!status.ok()) return ReportStatus(tool, status);
  if (center) {
    // The motion frames the output covers (at the motion's own rate).
    const double rig_fps = rig.fps > 0 ? rig.fps : 30.0;
    const int end =
        options.frames > 0
            ? options.start +
                  static_cast<int>(std::ceil((options.frames - 1) * motion.fps / rig_fps)) + 1
            : motion.num_frames();
    CenterMotionHorizontally(options.start, end, &motion);
  }

  std::unique_ptr<ProgressLine> progress;
  options.progress = [&](int done, int total) {
    if (!progress) progress = std::make_unique<ProgressLine>(tool, "frames", total, quiet);
    progress->Update(done);
  };
  status = SimulateSequence(body, motion, rig, options, out_dir);
  if (!status.ok()) return ReportStatus(tool, status);
  if (progress) progress->Finish("");
  return kExitOk;
}
