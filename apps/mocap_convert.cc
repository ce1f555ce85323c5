// mocap-convert IN.oni [IN2.oni ...] --out SEQ [--rig RIG.yaml] [--no-color]
// OpenNI2 recordings (one per camera) to a sequence folder (DESIGN.md §5,
// docs/sequence_format.md).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app_util.h"
#include "mocap/sensor/oni_convert.h"

int main(int argc, char** argv) {
  using namespace mocap;
  InitTool(argv[0]);
  const std::string tool = "mocap-convert";
  CLI::App app("Converts OpenNI2 recordings (.oni, one per camera) to a sequence folder.", tool);
  std::vector<std::string> inputs;
  std::string out_dir;
  OniConvertOptions options;
  bool no_color = false;
  app.add_option("inputs", inputs, "recordings, camera 0 first")->required();
  app.add_option("--out", out_dir, "sequence folder to write")->required();
  app.add_option("--rig", options.rig_path,
                 "rig.yaml for the cameras (default: intrinsics from the recordings, camera 0 "
                 "as the world)");
  app.add_flag("--no-color", no_color, "leave the colour streams out");
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  options.color = !no_color;

  std::unique_ptr<ProgressLine> progress;  // made once the number of frames is known
  options.progress = [&](int done, int total) {
    if (!progress) progress = std::make_unique<ProgressLine>(tool, "frames", total, quiet);
    progress->Update(done);
  };
  OniConvertSummary summary;
  const Status status = ConvertOniToSequence(inputs, out_dir, options, &summary);
  if (!status.ok()) return ReportStatus(tool, status);
  if (progress) progress->Finish("");
  for (size_t i = 0; i < summary.frames.size(); ++i) {
    const int dropped = summary.dropped_frames[i];
    std::cerr << tool << ": " << summary.rig.cameras[i].camera.name << ": " << summary.frames[i]
              << " frames"
              << (dropped ? " (" + std::to_string(dropped) + " skipped by the player)" : "")
              << "\n";
  }
  if (summary.needs_calibration) {
    std::cerr << tool << ": warning: " << out_dir
              << "/rig.yaml has no extrinsics for some cameras; run mocap-calibrate " << out_dir
              << "\n";
  } else if (options.rig_path.empty()) {
    std::cerr << tool << ": warning: the world frame is camera 0's own (not floor-aligned); run "
              << "mocap-calibrate " << out_dir << "\n";
  }
  return kExitOk;
}
