#include "track_live.h"

#include "mocap/sensor/openni_source.h"

namespace mocap {

void TrackLiveOptions::AddTo(CLI::App& app) {
  app.add_flag("--live", live, "track OpenNI2 devices as they capture (docs/live.md)");
  app.add_option("--devices", devices, "--live: all, or the device URIs, comma-separated");
  app.add_flag("--replay-realtime", replay_realtime,
               "play SEQ at its own timestamps and track it as if live");
  app.add_option("--replay-speed", capture.replay_speed, "--replay-realtime: 2 = twice as fast")
      ->check(CLI::Range(0.01, 100.0));
  app.add_option("--record", capture.record_dir,
                 "live: also record every captured frame to this new sequence folder");
}

Status TrackLiveOptions::CheckUsage(const std::vector<std::string>& inputs, bool init_truth) const {
  if (live && replay_realtime) {
    return Status::Error("--live and --replay-realtime exclude each other");
  }
  if (live && !inputs.empty()) {
    return Status::Error("--live tracks the devices of --devices, not " + inputs[0]);
  }
  if (!live && inputs.empty()) return Status::Error("SEQ is required (or --live)");
  if (live && init_truth) return Status::Error("--init truth needs a sequence, not --live");
  if (!capture.record_dir.empty() && !is_live()) {
    return Status::Error("--record is for --live and --replay-realtime runs");
  }
  return capture.Validate();
}

Status TrackLiveOptions::OpenSource(std::vector<std::string> inputs, const std::string& rig_path,
                                    const SequenceFrameSourceOptions& range,
                                    std::unique_ptr<FrameSource>* source) const {
  if (live) MOCAP_RETURN_IF_ERROR(ResolveDevices(devices, &inputs));
  MOCAP_RETURN_IF_ERROR(OpenFrameSource(inputs, rig_path, range, source));
  if (is_live()) MOCAP_RETURN_IF_ERROR(StartLiveCapture(replay_realtime, capture, source));
  return Status::Ok();
}

}  // namespace mocap
