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

  const SequenceReader& reader() const { return reader_; }
  int driver_camera() const { return driver_; }
  // Restarts from the first frame.
  void Rewind() { next_ = 0; }

 private:
  SequenceReader reader_;
  SequenceFrameSourceOptions options_;
  int driver_ = 0;
  // schedule_[i][c]: the row of camera c that joins the i-th multi-frame, or -1.
  std::vector<std::vector<int>> schedule_;
  size_t next_ = 0;
};

// For each driving timestamp, the row of `other` (increasing timestamps) that joins it, or -1:
// the nearest not yet used row strictly within `max_offset_us`. Exposed for tests.
std::vector<int> MatchTimestamps(const std::vector<int64_t>& driver,
                                 const std::vector<int64_t>& other, int64_t max_offset_us);

// Opens a frame source from a command-line spec: a sequence folder, an .oni recording, or
// "device" / an OpenNI2 device URI (openni_source.h).
Status OpenFrameSource(const std::string& spec, std::unique_ptr<FrameSource>* source);

}  // namespace mocap
