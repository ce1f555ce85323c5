#pragma once

// Synchronised multi-camera frames from a sequence folder (this file) or an OpenNI2 device or
// recording (openni_source.h), behind one interface.
//
// Synchronisation (docs/sequence_format.md): one camera drives — by default the camera with the
// most frames, the lowest index on a tie (camera 0 in a complete sequence). Each driving frame
// makes one MultiFrame with the driver's index and timestamp; every other camera contributes the
// not yet used frame whose timestamp is nearest, when it is less than half a frame period
// (1 / (2 fps)) away, and is absent (present = false) otherwise. A camera that drops a frame
// therefore leaves a gap; it never shifts the pairing of later frames.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"

namespace mocap {

struct CameraFrame {
  bool present = false;  // false: the camera has no frame near this time
  DepthImage depth;      // millimetres, 0 = no measurement
  ColorImage color;
  bool has_color = false;
  int64_t timestamp_us = 0;
  int source_index = -1;  // the frame's own index in the camera's stream
};

struct MultiFrame {
  int index = -1;                    // the driving camera's frame index
  int64_t timestamp_us = 0;          // the driving camera's timestamp
  std::vector<CameraFrame> cameras;  // one per rig camera, in rig order
  // Live sources only (live_source.h): when the frame was captured (SteadyMicroseconds(); 0 = not
  // live), and the indices of the frames captured and dropped since the previous delivered one.
  int64_t capture_time_us = 0;
  std::vector<int> dropped_before;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Fills the next frame, reusing the buffers already in *frame; *end is true (and *frame
  // untouched) after the last one. An unreadable image is an error naming the file.
  virtual Status Next(MultiFrame* frame, bool* end) = 0;
  virtual const CameraRig& rig() const = 0;
  // Number of frames Next() will yield in all, or -1 when unknown (a live device).
  virtual int num_frames() const { return -1; }
  // Up to `max_frames` depth images of rig camera `camera` spread evenly over the whole source,
  // each passed to `visit` in turn (to learn the camera's background before tracking,
  // LearnBackgrounds). Independent of Next()'s position. Sources that cannot look ahead (a live
  // device) return a NotFound status; so does this default.
  virtual Status SampleDepthFrames(int camera, int max_frames,
                                   const std::function<Status(const DepthImage&)>& visit);
  // Starts again from the first frame (the calibration's passes over a sequence). Sources that
  // cannot (a live device, OpenNI2 recordings: their player cannot seek safely) return NotFound;
  // so does this default.
  virtual Status Rewind();
  // Asks a Next() that waits in another thread (for a device, or a paced replay) to return soon,
  // with *end = true; later calls end at once. The default does nothing (Next() never waits long).
  virtual void Interrupt() {}
  // What the source is: its path and content hashes (result folders record it, mocap-eval checks
  // it against the truth). Empty when unknown.
  virtual SourceIdentity identity() const { return {}; }
};

struct SequenceFrameSourceOptions {
  // The driving camera; -1 picks the camera with the most frames (lowest index on a tie).
  int driver_camera = -1;
  // Only driving frames with begin_frame <= index < end_frame (end_frame < 0: to the end).
  int begin_frame = 0;
  int end_frame = -1;
  // Read the colour images when the sequence has them.
  bool read_color = true;
};

class SequenceFrameSource : public FrameSource {
 public:
  // Opens the sequence (SequenceReader::Open with `reader_options`) and plans the pairing.
  Status Open(const std::string& dir, const SequenceFrameSourceOptions& options = {},
              const SequenceReaderOptions& reader_options = {});

  Status Next(MultiFrame* frame, bool* end) override;
  const CameraRig& rig() const override { return reader_.rig(); }
  int num_frames() const override { return static_cast<int>(schedule_.size()); }
  // Evenly over all the camera's frames, not only the range of the options.
  Status SampleDepthFrames(int camera, int max_frames,
                           const std::function<Status(const DepthImage&)>& visit) override;
  SourceIdentity identity() const override { return identity_; }

  const SequenceReader& reader() const { return reader_; }
  int driver_camera() const { return driver_; }
  Status Rewind() override {
    next_ = 0;
    return Status::Ok();
  }

 private:
  SequenceReader reader_;
  SequenceFrameSourceOptions options_;
  int driver_ = 0;
  SourceIdentity identity_;
  // schedule_[i][c]: the row of camera c that joins the i-th multi-frame, or -1.
  std::vector<std::vector<int>> schedule_;
  size_t next_ = 0;
};

// For each driving timestamp, the row of `other` (increasing timestamps) that joins it, or -1:
// the nearest not yet used row strictly within `max_offset_us`. Exposed for tests.
std::vector<int> MatchTimestamps(const std::vector<int64_t>& driver,
                                 const std::vector<int64_t>& other, int64_t max_offset_us);

// Several single-camera sources (e.g. one .oni recording per camera) as one rig: camera i of the
// rig is source i's only camera. Frames are paired as SequenceFrameSource pairs them, but as
// they arrive (one frame of look-ahead per source): source 0 drives, every other source
// contributes its frame nearest in time within half a frame period, or is absent.
class CombinedFrameSource : public FrameSource {
 public:
  // `rig` names the cameras and holds their calibration (one camera per source, in order); its
  // intrinsics replace the sources' own. Errors: a count that differs, a source with more than
  // one camera, a camera whose image size differs from the source's.
  Status Open(std::vector<std::unique_ptr<FrameSource>> sources, const CameraRig& rig);

  Status Next(MultiFrame* frame, bool* end) override;
  const CameraRig& rig() const override { return rig_; }
  int num_frames() const override;
  Status SampleDepthFrames(int camera, int max_frames,
                           const std::function<Status(const DepthImage&)>& visit) override;
  SourceIdentity identity() const override;
  void Interrupt() override {
    for (auto& source : sources_) source->Interrupt();
  }

 private:
  // Fills pending_[s] with source s's next frame unless it holds one or the source ended.
  Status Peek(int s);

  std::vector<std::unique_ptr<FrameSource>> sources_;
  CameraRig rig_;
  std::vector<MultiFrame> pending_;
  std::vector<bool> has_pending_, ended_;
};

// Opens a frame source from command-line specs: one sequence folder (with `options`); or one or
// more .oni recordings / OpenNI2 devices ("device" = the first one, or a device URI), one per
// camera, combined (CombinedFrameSource) with the rig of `rig_path` (required for more than one;
// for one, it replaces the stream's own intrinsics and gives the extrinsics; options.read_color
// applies, a frame range is an error). Errors name the spec.
Status OpenFrameSource(const std::vector<std::string>& specs, const std::string& rig_path,
                       const SequenceFrameSourceOptions& options,
                       std::unique_ptr<FrameSource>* source);
// One spec, no rig file.
Status OpenFrameSource(const std::string& spec, std::unique_ptr<FrameSource>* source);

}  // namespace mocap
