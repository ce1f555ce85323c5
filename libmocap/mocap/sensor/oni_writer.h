#pragma once

// Writes OpenNI2 recordings (.oni) of our own: one uncompressed depth stream (16-bit mm) and
// optionally one uncompressed RGB888 colour stream, in the record structure OpenNI2's file
// player reads (file format 1.0.1.0; see docs/sequence_format.md for the layout). Written from
// the format's published structure, not from OpenNI code; no OpenNI library is needed to write.
//
// Used to make test recordings that Debian's OpenNI2 plays back, and to export sequences.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

struct OniWriterOptions {
  double fps = 30;  // frame rate stored in the stream's video mode (rounded to an integer)
  // Largest depth value the stream claims (OpenNI's max value property), millimetres.
  int max_depth_mm = 10000;
  // Write a colour stream too (frames then go through AddColor).
  bool with_color = false;
};

// What a recording holds, from walking its records without decoding frames.
struct OniStreamInfo {
  uint32_t node_id = 0;
  int node_type = 0;  // 2 depth, 3 image (colour), 5 IR
  std::string name;
  std::string codec;   // four characters: "NONE", "16zT", "JPEG", ...
  int num_frames = 0;  // frame records found
  int width = 0;
  int height = 0;
  int fps = 0;
  int oni_pixel_format = 0;   // 100 depth 1 mm, 200 RGB888, ... (0 when not recorded)
  double horizontal_fov = 0;  // radians (0 when not recorded)
  double vertical_fov = 0;
};
struct OniFileInfo {
  std::vector<OniStreamInfo> streams;
};

// Checks a recording's structure (header, every record's magic and sizes, the end record) so
// that a truncated or corrupt file is reported as "FILE: <problem>" instead of being handed to
// OpenNI's player, which does not survive every corruption.
Status InspectOniFile(const std::string& path, OniFileInfo* info);

class OniWriter {
 public:
  OniWriter() = default;
  OniWriter(const OniWriter&) = delete;
  OniWriter& operator=(const OniWriter&) = delete;
  // An unclosed writer removes its temporary file: nothing half-written is left.
  ~OniWriter();

  // Starts a recording of depth images of the intrinsics' size; the fields of view stored in the
  // file come from the focal lengths (OpenNI assumes a centred principal point, no distortion).
  // `color` gives the colour stream's size and fields of view when options.with_color.
  Status Open(const std::string& path, const CameraIntrinsics& depth,
              const OniWriterOptions& options = {}, const CameraIntrinsics* color = nullptr);

  // Timestamps are microseconds and must not decrease within a stream. Frames of the two
  // streams are stored in the order they are added (add them in time order).
  Status AddDepth(const DepthImage& depth, uint64_t timestamp_us);
  Status AddColor(const ColorImage& color, uint64_t timestamp_us);

  // Writes the seek tables and the end record, patches the frame counts into the header records
  // and renames the file into place.
  Status Close();

 private:
  struct Stream {
    uint32_t node_id = 0;
    int node_type = 0;
    std::string name;
    int width = 0;
    int height = 0;
    int bytes_per_pixel = 0;
    uint64_t node_added_position = 0;
    uint64_t last_data_position = 0;
    uint64_t max_timestamp = 0;
    std::vector<uint64_t> timestamps;
    std::vector<uint64_t> positions;
  };

  Status AddFrame(Stream* stream, const void* data, size_t bytes, uint64_t timestamp_us);
  Status WriteNode(Stream* stream, int xn_pixel_format, int oni_pixel_format,
                   const CameraIntrinsics& intrinsics);
  Status WriteNodeAdded(const Stream& stream, uint64_t seek_table_position);
  Status Write(const void* data, size_t bytes);
  Status Fail(const std::string& message);

  std::FILE* file_ = nullptr;
  std::string path_;
  std::string temporary_;
  OniWriterOptions options_;
  Stream depth_;
  Stream color_;
  uint64_t position_ = 0;
};

}  // namespace mocap
