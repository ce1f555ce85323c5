#pragma once

// C3D, the biomechanics exchange format for 3-D points (docs/outputs.md, "C3D"), written and read
// to "The C3D File Format User Guide" (c3d.org): 512-byte blocks; block 1 the header (a 12-word
// record: parameter block, key 0x50, points, analog measurements, first / last frame, maximum
// gap, POINT:SCALE, DATA_START, analog samples, frame rate; word 150 the 4-character event-label
// key 12345); the parameter section (a 4-byte header with its block count and the processor
// type, then group and parameter records linked by byte offsets); then the point data, frame by
// frame. We write Intel (little-endian) floating-point files (negative POINT:SCALE) without
// analog data; the reader also takes integer point data, and refuses the DEC and MIPS formats.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"

namespace mocap {

// One parameter record: GROUP:NAME, its type (-1 characters, 1 bytes, 2 16-bit integers, 4 floats),
// dimensions (Fortran order: the first varies fastest; empty for a scalar) and raw data.
struct C3dParameter {
  std::string group;
  std::string name;
  std::string description;
  int type = 2;
  std::vector<int> dimensions;
  std::vector<uint8_t> data;  // little-endian values, dimensions' product * |type| bytes
  bool locked = false;

  static C3dParameter Integers(std::string group, std::string name, std::vector<int> values,
                               std::string description, bool scalar = true);
  static C3dParameter Floats(std::string group, std::string name, std::vector<float> values,
                             std::string description, bool scalar = true);
  // A single string (dimensions [length]) or a list padded with spaces to the longest
  // (dimensions [length, count]; `min_length` pads further, 4 for the classic labels).
  static C3dParameter String(std::string group, std::string name, const std::string& value,
                             std::string description);
  static C3dParameter Strings(std::string group, std::string name,
                              const std::vector<std::string>& values, std::string description,
                              int min_length = 1);

  int num_values() const;
  // The values as numbers (integers read as signed 16-bit, bytes as signed 8-bit).
  std::vector<double> Numbers() const;
  // A character parameter as its strings, trailing spaces removed (one for a scalar string).
  std::vector<std::string> AsStrings() const;
};

struct C3dGroup {
  int id = 0;  // positive; stored negated in the group record
  std::string name;
  std::string description;
  bool locked = false;
};

// What a C3D file holds, as read (every header word kept for checks) or to be written.
struct C3dFile {
  // Header section (block 1), in file units.
  int parameter_block = 2;          // word 1, byte 1
  int key = 0x50;                   // word 1, byte 2
  int header_points = 0;            // word 2
  int header_analog_per_frame = 0;  // word 3: analog channels x samples per frame
  int first_frame = 1;              // word 4 (1-based)
  int last_frame = 0;               // word 5
  int max_interpolation_gap = 0;    // word 6
  float header_scale = -1.0f;       // words 7-8
  int header_data_start = 0;        // word 9
  int header_analog_samples = 0;    // word 10: analog samples per 3-D frame
  float header_frame_rate = 0.0f;   // words 11-12
  int label_range_key = 0;          // word 148 (12345 with a label and range section)
  int label_range_block = 0;        // word 149
  int event_label_key = 12345;      // word 150 (12345: 4-character event labels)
  int num_events = 0;               // word 151
  // Parameter section header.
  int parameter_blocks = 0;  // byte 3
  int processor_type = 84;   // byte 4: 83 + 1 (Intel)

  std::vector<C3dGroup> groups;
  std::vector<C3dParameter> parameters;

  // The point data: frames x points, in POINT:UNITS. A residual < 0 marks an invalid point (its
  // coordinates are meaningless); 0 a computed (not measured) one.
  std::vector<std::vector<Eigen::Vector3f>> positions;
  std::vector<std::vector<float>> residuals;   // in POINT:UNITS
  std::vector<std::vector<int>> camera_masks;  // 7 bits per point

  // nullptr when absent (names compare case-insensitively, as the user guide asks).
  const C3dParameter* Find(const std::string& group, const std::string& name) const;
  const C3dGroup* FindGroup(const std::string& name) const;
};

// The 3-D points to write: one label per point, frames x points positions in `units`.
struct C3dPointData {
  double frame_rate = 30.0;  // Hz
  std::string units = "mm";  // POINT:UNITS
  int first_frame = 1;       // C3D frame number of the first frame (1-based)
  std::vector<std::string> labels;
  std::vector<std::string> descriptions;  // empty or one per label
  std::vector<std::vector<Eigen::Vector3d>> positions;
  // Per frame and point, in `units`; empty = every point valid with residual 0 (computed). A
  // negative residual marks an invalid point (written as -1, coordinates 0).
  std::vector<std::vector<double>> residuals;
  std::string x_screen = "+X";  // POINT:X_SCREEN / Y_SCREEN: which axes a viewer puts right / up
  std::string y_screen = "+Y";
  std::string software = "libmocap";  // MANUFACTURER:SOFTWARE (our marker)
  std::string software_version;       // MANUFACTURER:VERSION_LABEL
  // Further parameters, e.g. a description of the residuals (their groups are created).
  std::vector<C3dParameter> extra_parameters;
};

// POINT:SCALE for the data: -(largest absolute coordinate / 32000) (negative: floating point),
// at least 1e-6 in magnitude. It also sets the residual step.
float C3dPointScale(const C3dPointData& data);

// The file's bytes. Errors: no labels, sizes that disagree, non-finite values, more than 255
// points or 65535 frames, a parameter section over 255 blocks.
Status FormatC3d(const C3dPointData& data, std::string* bytes);

// Reads a C3D file (`name` for messages). Errors name the file and what is wrong: too short, no
// 0x50 key, a processor type other than Intel, parameter records running off the section, a
// missing POINT:USED / FRAMES / DATA_START / SCALE, point data past the end of the file.
Status ParseC3d(const std::string& bytes, const std::string& name, C3dFile* file);
Status ReadC3d(const std::string& path, C3dFile* file);

}  // namespace mocap
