// mocap-track SEQ|REC.oni...|--live [--devices all|URI,...] --out RESULT [--rig RIG.yaml]
//             [--body builtin:default|BODY_DIR] [--cameras 0,1] [--temporal none|linear|quadratic]
//             [--init auto|truth] [--frames A:B] [--threads N] [--overlay DIR]
//             [--overlay-video FILE.mp4] [--weights NAME=W,...] [--limb-search auto|on|off]
//             [--heading-check N] [--turn-search on|off] [--replay-realtime] [--live-deadline X]
//             [--record SEQ]
//             [--stream stdout|udp:PORT]
// Tracks the body through a sequence folder, OpenNI2 recordings or live devices (DESIGN.md §5, §7;
// docs/tracking.md, docs/live.md) with the library's sequence driver, and writes the result
// folder atomically.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/io/file_util.h"
#include "mocap/io/joint_stream.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/result_io.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/tracking/overlay_writer.h"
#include "mocap/tracking/sequence_tracker.h"
#include "track_live.h"

namespace mocap {
namespace {

const char* const kTool = "mocap-track";

int Run(int argc, char** argv) {
  CLI::App app("Tracks the body through a depth sequence.", kTool);
  std::vector<std::string> inputs;
  std::string out, rig_path, body_spec = "builtin:default", cameras_text, frames_text;
  std::string temporal_name = "linear", init_name = "auto", weights_text, overlay_dir;
  std::string overlay_video, limb_search = "auto", turn_search = "on", stream_spec;
  SequenceTrackerOptions options;
  TrackLiveOptions live;
  ShowDefaultsInHelp(app);
  app.add_option("SEQ", inputs, "sequence folder, or one .oni recording / device per camera");
  live.AddTo(app);
  app.add_option("--stream", stream_spec, "send each frame's joints: stdout or udp:[HOST:]PORT");
  app.add_option("--out", out, "result folder to write")->required();
  app.add_option("--rig", rig_path, "rig.yaml of the cameras of .oni recordings or devices");
  app.add_option("--body", body_spec, "builtin:default or a body folder");
  app.add_option("--cameras", cameras_text, "camera indices to track with, e.g. 0,1 (default all)");
  app.add_option("--temporal", temporal_name, "prediction model")
      ->check(CLI::IsMember({"none", "linear", "quadratic"}));
  app.add_option("--init", init_name, "initialisation: auto (pose detector) or truth")
      ->check(CLI::IsMember({"auto", "truth"}));
  app.add_option("--detector", options.detector_path,
                 "body-part forest (default: the shipped one)");
  app.add_option("--frames", frames_text, "frame range A:B (A <= frame < B) of a sequence folder");
  app.add_option("--weights", weights_text, "term weights, e.g. extra=0.3,previous=5 (0 = off)");
  app.add_option("--overlay", overlay_dir, "write the fit pictures here (<camera>/000000.png)");
  app.add_option("--overlay-video", overlay_video, "the fit pictures side by side as an .mp4")
      ->check([](const std::string& path) {
        return path.size() > 4 && path.compare(path.size() - 4, 4, ".mp4") == 0
                   ? ""
                   : "expected FILE.mp4";
      });
  app.add_option("--threads", options.tracker.threads, "threads")->check(CLI::Range(1, 256));
  app.add_option("--iterations", options.tracker.solver.max_iterations,
                 "solver iterations per frame at most")
      ->check(CLI::Range(1, 1000));
  app.add_option("--stride", options.tracker.solver.render_stride,
                 "render and data-term pixel stride (1 = every pixel)")
      ->check(CLI::Range(1, 16));
  app.add_option("--cost-tolerance", options.tracker.solver.cost_tolerance,
                 "stop when a step lowers the energy by less than this fraction")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--limb-search", limb_search,
                 "search for a lost limb alone (docs/tracking.md, \"Lost limbs\"); auto: "
                 "not in live runs")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  app.add_option("--heading-check", options.tracker.heading_check_frames,
                 "frames a near-tied rival heading is solved alongside (0 = no heading check)")
      ->check(CLI::Range(0, 100));
  app.add_option("--live-deadline", options.live_deadline_intervals,
                 "live: a frame's solve stops before it would end this many frame intervals "
                 "after the frame's capture (docs/live.md, \"A deadline per frame\"); 0 = none")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--turn-search", turn_search,
                 "when the fit explains less than half of the views, try the body turned about "
                 "its pelvis (docs/tracking.md, \"Turns\")")
      ->check(CLI::IsMember({"on", "off"}));
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  // Everything the command line alone can get wrong is bad usage (exit 2), found before any work.
  SequenceFrameSourceOptions range;
  TemporalModelFromName(temporal_name, &options.tracker.temporal);  // checked by CLI11
  InitModeFromName(init_name, &options.init);
  // auto: off for live runs, where a search's 0.1-0.4 s drops the frames that would have kept the
  // limb (docs/live.md, "Lost limbs live"); on otherwise.
  options.tracker.limb_search.enabled =
      limb_search == "on" || (limb_search == "auto" && !live.is_live());
  if (turn_search == "off") options.tracker.turn_search_angles.clear();
  // Live runs do not ask the detector again for a poor fit: a detection's 0.3-0.5 s drops 9-15
  // frames at 30 fps, once in every 10 tracked frames while the fit stays poor (docs/live.md,
  // "A poor fit live").
  if (live.is_live()) options.tracker.poor_fit_redetect_below_ratio = 0.0;
  Status usage = live.CheckUsage(inputs, options.init == InitMode::kTruth);
  if (usage.ok() && options.init == InitMode::kTruth) {  // tests only: a simulated sequence's truth
    options.truth_poses_path = JoinPath(JoinPath(inputs[0], "truth"), "poses.csv");
  }
  if (usage.ok()) {
    usage = ParseFrameRange(frames_text, &range.begin_frame, &range.end_frame)
                .WithContext("--frames " + frames_text);
  }
  if (usage.ok()) usage = ParseIndexList(cameras_text, &options.cameras).WithContext("--cameras");
  if (usage.ok()) {
    usage = ParseTermWeights(weights_text, &options.tracker.terms).WithContext("--weights");
  }
  if (usage.ok()) usage = options.Validate();
  // Each folder output is replaced whole at the end: none may hold another output.
  if (usage.ok()) {
    usage = CheckOutputsApart({"--out", out}, {{"--overlay", overlay_dir},
                                               {"--overlay-video", overlay_video},
                                               {"--record", live.capture.record_dir}});
  }
  if (usage.ok()) {
    usage = CheckOutputsApart({"--overlay", overlay_dir}, {{"--overlay-video", overlay_video},
                                                           {"--record", live.capture.record_dir}});
  }
  if (usage.ok()) {
    usage = CheckOutputsApart({"--record", live.capture.record_dir},
                              {{"--overlay-video", overlay_video}});
  }
  JointStream stream;
  if (usage.ok() && !stream_spec.empty()) usage = stream.Open(stream_spec, EvaluationJointNames());
  if (!usage.ok()) return ReportUsageError(kTool, usage);

  StagedFolder result_folder;  // refuses a foreign --out before the work starts
  Status status = result_folder.Begin(out, ResultFolderKind());
  BodyModel body;
  if (status.ok()) status = LoadBody(body_spec, "", &body);
  std::unique_ptr<FrameSource> source;
  range.read_color = TrackingUsesColor(options.tracker) || !overlay_dir.empty();
  // A live capture starts with the first frame the tracker asks for (docs/live.md).
  if (status.ok()) status = live.OpenSource(inputs, rig_path, range, &source);
  if (live.is_live()) CatchInterrupt();
  if (!status.ok()) return ReportStatus(kTool, status);
  OverlayWriter overlays;
  if (!overlay_dir.empty()) status = overlays.Begin(overlay_dir, source->rig(), options.cameras);
  if (status.ok() && !overlay_video.empty()) {
    status = overlays.BeginVideo(overlay_video, source->rig(), options.cameras);
  }
  if (!status.ok()) return ReportStatus(kTool, status);

  options.writer = kTool;
  options.body_name = body_spec;
  // joints.csv grows in the staged folder frame by frame (docs/outputs.md: following a run);
  // WriteResultFiles rewrites it whole before the folder is committed.
  JointsCsvAppender running_joints;
  status =
      running_joints.Open(JoinPath(result_folder.folder(), "joints.csv"), EvaluationJointNames());
  if (!status.ok()) return ReportStatus(kTool, status);
  ProgressLine progress(kTool, "frames", source->num_frames(), quiet);
  progress.Note("writing joints.csv as it runs: " + running_joints.path());
  auto each_frame = [&](const SequenceFrameReport& report) {
    progress.Update(report.frames_done);
    if (report.result != nullptr) {
      MOCAP_RETURN_IF_ERROR(running_joints.Append(
          report.frame->index, 1e-6 * static_cast<double>(report.frame->timestamp_us),
          report.result->joints));
      if (stream.is_open()) {
        MOCAP_RETURN_IF_ERROR(stream.Send(report.frame->index,
                                          1e-6 * static_cast<double>(report.frame->timestamp_us),
                                          report.latency_ms, report.result->joints));
      }
    }
    if (Interrupted()) source->Interrupt();  // Ctrl-C: end after this frame, keep the results
    return overlays.Write(report);
  };
  SequenceTrackingResult result;
  status = TrackSequence(source.get(), body, options, each_frame, &result);
  running_joints.Close();
  if (status.ok()) {
    status = WriteResultFiles(result_folder.folder(), MakeResultFolder(body.skeleton, result));
  }
  if (status.ok()) status = result_folder.Commit();
  if (status.ok()) status = overlays.Commit();
  if (!status.ok()) return ReportStatus(kTool, status);
  progress.Finish(result.summary.BriefReport());
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
