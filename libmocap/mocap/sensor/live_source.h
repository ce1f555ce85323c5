#pragma once

// Live capture (docs/live.md): frames taken as the cameras deliver them, while the tracker works
// on an earlier one.
//
// LiveFrameSource runs a capture thread over another source (OpenNI2 devices, or a recording
// paced by RealtimeReplaySource) and hands the consumer the newest frame it has not seen yet.
// There is one slot, never a queue: a frame that is overwritten before the consumer asks for one
// is dropped, and the next delivered frame lists it (MultiFrame::dropped_before), so a slow
// tracker falls behind by at most one frame and its latency stays bounded. Every delivered frame
// carries the time it was captured (MultiFrame::capture_time_us, steady clock) for the
// capture-to-joints latency. The capture thread can also record every frame it captures, dropped
// or not, to a new sequence folder.
//
// Live sources are causal: they cannot be read ahead (SampleDepthFrames is NotFound, so the
// tracker learns no background from the future) nor rewound.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "mocap/core/status.h"
#include "mocap/io/sequence.h"
#include "mocap/sensor/frame_source.h"

namespace mocap {

// Microseconds on the steady clock: the clock of MultiFrame::capture_time_us.
int64_t SteadyMicroseconds();

// Plays another source's frames at their own timestamps in wall-clock time, as a camera would
// deliver them: the first frame at once, frame i when (timestamp_i - timestamp_0) / speed has
// passed since. A frame is read (decoded) before its time comes, then held until it. Used for
// `mocap-track --replay-realtime` and to test live capture without a device.
class RealtimeReplaySource : public FrameSource {
 public:
  // `speed` > 0: 2 plays twice as fast as recorded.
  explicit RealtimeReplaySource(std::unique_ptr<FrameSource> recorded, double speed = 1.0);

  Status Next(MultiFrame* frame, bool* end) override;
  const CameraRig& rig() const override { return recorded_->rig(); }
  int num_frames() const override { return recorded_->num_frames(); }
  SourceIdentity identity() const override { return recorded_->identity(); }
  // A Next() waiting for its frame's time in another thread returns at once with *end = true.
  void Interrupt() override;

 private:
  std::unique_ptr<FrameSource> recorded_;
  double speed_;
  bool started_ = false;
  std::chrono::steady_clock::time_point start_;
  int64_t first_timestamp_us_ = 0;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool interrupted_ = false;
};

struct LiveFrameSourceOptions {
  // When not empty: a new sequence folder (absent or empty) that receives every captured frame,
  // the dropped ones too, with the rig (SequenceWriter; its marker is what makes it ours).
  std::string record_dir;
  // Frames the recording may hold in memory while its PNGs are written (SequenceWriterOptions::
  // max_pending_frames); when the disk is slower than that, capture waits for it.
  int record_pending_frames = 30;
  // Also record colour images when the capture has them.
  bool record_color = true;
  // StartLiveCapture with `paced`: the RealtimeReplaySource's speed.
  double replay_speed = 1.0;

  Status Validate() const;
};

class LiveFrameSource : public FrameSource {
 public:
  LiveFrameSource() = default;
  LiveFrameSource(const LiveFrameSource&) = delete;
  LiveFrameSource& operator=(const LiveFrameSource&) = delete;
  // Stops the capture (interrupting it) and closes the recording.
  ~LiveFrameSource() override;

  // Takes `capture` and opens the recording; capturing starts at the first Next() (when the
  // consumer is ready: frames taken during its set-up would only be dropped).
  Status Open(std::unique_ptr<FrameSource> capture, const LiveFrameSourceOptions& options = {});

  // The newest captured frame not yet delivered, waiting for one; *end after the capture ended
  // and its last frame was delivered. A capture or recording error is returned once it happened
  // (after the frames captured before it).
  Status Next(MultiFrame* frame, bool* end) override;
  const CameraRig& rig() const override { return capture_->rig(); }
  // As many as the capture may deliver: the consumer sees fewer (the rest are dropped).
  int num_frames() const override { return capture_->num_frames(); }
  SourceIdentity identity() const override { return capture_->identity(); }
  // NotFound: a live capture is causal.
  Status SampleDepthFrames(int camera, int max_frames,
                           const std::function<Status(const DepthImage&)>& visit) override;
  void Interrupt() override;

  // Stops capturing, waits for the capture thread and closes the recording; its error, if any.
  // Next() then ends after the frame in the slot. Called by the destructor.
  Status Stop();

  int frames_captured() const { return frames_captured_.load(); }
  int frames_dropped() const { return frames_dropped_.load(); }

 private:
  void CaptureLoop();

  std::unique_ptr<FrameSource> capture_;
  LiveFrameSourceOptions options_;
  SequenceWriter recorder_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable frame_ready_;
  MultiFrame slot_;  // the newest captured frame (when slot_full_)
  bool slot_full_ = false;
  std::vector<int> dropped_;  // frames overwritten in the slot since the last delivery
  bool capture_ended_ = false;
  Status capture_status_;
  bool status_reported_ = false;
  std::atomic<bool> stopping_{false};
  std::atomic<int> frames_captured_{0};
  std::atomic<int> frames_dropped_{0};
  bool stopped_ = false;
};

// Replaces `*source` by a LiveFrameSource capturing from it (from its first Next()); when `paced`,
// its frames are first paced by a RealtimeReplaySource (a recording tracked as if live).
Status StartLiveCapture(bool paced, const LiveFrameSourceOptions& options,
                        std::unique_ptr<FrameSource>* source);

}  // namespace mocap
