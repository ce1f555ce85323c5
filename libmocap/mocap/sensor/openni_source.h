#pragma once

// Frames from an OpenNI2 device ("device" = the first one, or a device URI) or an .oni
// recording, as a one-camera FrameSource. OpenNI2 is used only in openni_source.cc.
//
// Recordings are read in order, every frame once (playback in manual-trigger mode where the
// player supports it, else real time); seeking is never used (PlaybackControl::seek crashes in
// Debian's OpenNI2 2.2). Files are checked with InspectOniFile() first, so a truncated or corrupt
// recording is an error naming the file rather than a crash in the player. The intrinsics come
// from the stream's fields of view (principal point at the centre, no distortion).

#include <memory>
#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/sensor/frame_source.h"

namespace mocap {

struct OpenNiSourceOptions {
  // Name of the one camera in rig().
  std::string camera_name = "cam0";
  // Also read the colour stream when there is one.
  bool read_color = true;
  // Waiting longer than this for a frame is an error (a device that stopped, a broken file).
  int timeout_ms = 5000;
  // Live devices: the depth mode to ask for.
  int width = 640;
  int height = 480;
  int fps = 30;
};

class OpenNiFrameSource : public FrameSource {
 public:
  OpenNiFrameSource();
  ~OpenNiFrameSource() override;

  // "device", an OpenNI2 device URI, or the path of an .oni recording.
  Status Open(const std::string& spec, const OpenNiSourceOptions& options = {});

  // Each depth frame makes one MultiFrame (one camera); its colour is the colour frame nearest
  // in time when it is within half a frame period, else has_color is false. Timestamps are the
  // recording's own, relative to its first depth frame.
  Status Next(MultiFrame* frame, bool* end) override;
  const CameraRig& rig() const override;
  // Depth frames in a recording; -1 for a live device.
  int num_frames() const override;
  // Depth frames the player skipped so far (only in real-time playback).
  int dropped_frames() const;
  // Recordings: reads the file once more with a player of its own (seeking is unsafe) and visits
  // evenly spaced depth frames. Live devices: NotFound.
  Status SampleDepthFrames(int camera, int max_frames,
                           const std::function<Status(const DepthImage&)>& visit) override;
  // Recordings: the path, and a hash of the file's size and its first and last MiB; devices:
  // the URI only.
  SourceIdentity identity() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The URIs of every OpenNI2 device attached now (`mocap-track --live --devices all`), in
// OpenNI2's order. Errors: OpenNI2 does not initialise; NotFound when no device is attached.
Status ListOpenNiDevices(std::vector<std::string>* uris);
// `--devices`: "all" (ListOpenNiDevices) or comma-separated device URIs.
Status ResolveDevices(const std::string& devices, std::vector<std::string>* uris);

// True when OpenNI2 initialises (its drivers are found); `error` says why not.
bool OpenNiAvailable(std::string* error);

}  // namespace mocap
