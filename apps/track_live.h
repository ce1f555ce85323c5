#pragma once

// mocap-track's live options (docs/live.md): --live, --devices, --replay-realtime,
// --replay-speed, --record.

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/core/status.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/sensor/live_source.h"

namespace mocap {

struct TrackLiveOptions {
  bool live = false;             // OpenNI2 devices as they capture
  bool replay_realtime = false;  // SEQ played at its own timestamps, tracked as if live
  std::string devices = "all";
  LiveFrameSourceOptions capture;

  void AddTo(CLI::App& app);
  bool is_live() const { return live || replay_realtime; }
  // What the options need of each other and of SEQ (bad usage, exit 2).
  Status CheckUsage(const std::vector<std::string>& inputs, bool init_truth) const;
  // The frame source: the devices for --live, else `inputs` (OpenFrameSource), captured live for
  // --live and --replay-realtime (the capture starts here: call it last).
  Status OpenSource(std::vector<std::string> inputs, const std::string& rig_path,
                    const SequenceFrameSourceOptions& range,
                    std::unique_ptr<FrameSource>* source) const;
};

}  // namespace mocap
