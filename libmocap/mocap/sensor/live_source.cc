#include "mocap/sensor/live_source.h"

#include <utility>

namespace mocap {

int64_t SteadyMicroseconds() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

RealtimeReplaySource::RealtimeReplaySource(std::unique_ptr<FrameSource> recorded, double speed)
    : recorded_(std::move(recorded)), speed_(speed > 0.0 ? speed : 1.0) {}

Status RealtimeReplaySource::Next(MultiFrame* frame, bool* end) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (interrupted_) {
      *end = true;
      return Status::Ok();
    }
  }
  // Read (decode) first, then wait for the frame's time: the wait hides the reading.
  MOCAP_RETURN_IF_ERROR(recorded_->Next(frame, end));
  if (*end) return Status::Ok();
  if (!started_) {
    started_ = true;
    start_ = std::chrono::steady_clock::now();
    first_timestamp_us_ = frame->timestamp_us;
    return Status::Ok();
  }
  const double offset_us = static_cast<double>(frame->timestamp_us - first_timestamp_us_) / speed_;
  const auto due = start_ + std::chrono::microseconds(static_cast<int64_t>(offset_us));
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_until(lock, due, [this] { return interrupted_; });
  if (interrupted_) *end = true;
  return Status::Ok();
}

void RealtimeReplaySource::Interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  wake_.notify_all();
  recorded_->Interrupt();
}

Status LiveFrameSourceOptions::Validate() const {
  if (!(replay_speed > 0.0)) return Status::Error("the replay speed must be > 0");
  if (record_pending_frames < 1) {
    return Status::Error("the recording must be able to hold at least one frame");
  }
  return Status::Ok();
}

LiveFrameSource::~LiveFrameSource() {
  const Status status = Stop();
  (void)status;  // reported by Next() or Stop() to a caller who asked
}

Status LiveFrameSource::Open(std::unique_ptr<FrameSource> capture,
                             const LiveFrameSourceOptions& options) {
  if (capture_ != nullptr) return Status::Error("the live source is already open");
  MOCAP_RETURN_IF_ERROR(options.Validate());
  if (capture == nullptr) return Status::Error("no capture source");
  if (!options.record_dir.empty()) {
    SequenceWriterOptions writer_options;
    writer_options.writer = "mocap-track";
    writer_options.write_threads = 1;  // leave the other core to the tracker
    writer_options.max_pending_frames = options.record_pending_frames;
    MOCAP_RETURN_IF_ERROR(recorder_.Open(options.record_dir, capture->rig(), writer_options)
                              .WithContext("recording"));
  }
  capture_ = std::move(capture);
  options_ = options;
  return Status::Ok();
}

void LiveFrameSource::CaptureLoop() {
  MultiFrame captured;
  Status status;
  while (!stopping_.load()) {
    bool end = false;
    status = capture_->Next(&captured, &end);
    if (!status.ok() || end) break;
    captured.capture_time_us = SteadyMicroseconds();
    captured.dropped_before.clear();
    ++frames_captured_;
    // Every captured frame is recorded, the ones the tracker will not see too. The writer copies
    // the images and writes them on its own thread (waiting only when it is far behind).
    for (size_t c = 0; c < captured.cameras.size() && recorder_.is_open(); ++c) {
      const CameraFrame& camera = captured.cameras[c];
      if (!camera.present) continue;
      const bool color = options_.record_color && camera.has_color;
      status = recorder_
                   .AddFrame(static_cast<int>(c), captured.index, camera.timestamp_us, camera.depth,
                             color ? &camera.color : nullptr)
                   .WithContext("recording");
      if (!status.ok()) break;
    }
    if (!status.ok()) break;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (slot_full_) {
        dropped_.push_back(slot_.index);
        ++frames_dropped_;
      }
      std::swap(slot_, captured);  // `captured` takes the old buffers for the next frame
      slot_full_ = true;
    }
    frame_ready_.notify_one();
  }
  if (recorder_.is_open()) {
    const Status closed = recorder_.Close().WithContext("recording");
    if (status.ok()) status = closed;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    capture_ended_ = true;
    capture_status_ = status;
  }
  frame_ready_.notify_all();
}

Status LiveFrameSource::Next(MultiFrame* frame, bool* end) {
  if (capture_ == nullptr) return Status::Error("the live source is not open");
  // The capture starts when the consumer is ready for its first frame (after the tracker's set-up:
  // the frames of a forest being loaded would only be dropped).
  if (!thread_.joinable() && !stopped_) thread_ = std::thread([this] { CaptureLoop(); });
  std::unique_lock<std::mutex> lock(mutex_);
  frame_ready_.wait(lock, [this] { return slot_full_ || capture_ended_; });
  if (slot_full_) {
    std::swap(*frame, slot_);
    slot_full_ = false;
    frame->dropped_before.swap(dropped_);
    dropped_.clear();
    *end = false;
    return Status::Ok();
  }
  *end = true;
  if (!capture_status_.ok() && !status_reported_) {
    status_reported_ = true;
    return capture_status_;
  }
  return Status::Ok();
}

Status LiveFrameSource::SampleDepthFrames(int, int,
                                          const std::function<Status(const DepthImage&)>&) {
  return Status::NotFound("a live capture cannot be read ahead (its background is not learned)");
}

void LiveFrameSource::Interrupt() {
  stopping_.store(true);
  if (capture_ != nullptr) capture_->Interrupt();
}

Status LiveFrameSource::Stop() {
  if (capture_ == nullptr) return Status::Ok();
  if (!stopped_) {
    Interrupt();
    if (thread_.joinable()) {
      thread_.join();
    } else {  // never started: the recording (if any) closes empty, Next() ends at once
      const Status closed =
          recorder_.is_open() ? recorder_.Close().WithContext("recording") : Status::Ok();
      std::lock_guard<std::mutex> lock(mutex_);
      capture_ended_ = true;
      capture_status_ = closed;
    }
    stopped_ = true;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  return capture_status_;
}

Status StartLiveCapture(bool paced, const LiveFrameSourceOptions& options,
                        std::unique_ptr<FrameSource>* source) {
  std::unique_ptr<FrameSource> capture = std::move(*source);
  if (paced) {
    capture = std::make_unique<RealtimeReplaySource>(std::move(capture), options.replay_speed);
  }
  auto live = std::make_unique<LiveFrameSource>();
  MOCAP_RETURN_IF_ERROR(live->Open(std::move(capture), options));
  *source = std::move(live);
  return Status::Ok();
}

}  // namespace mocap
