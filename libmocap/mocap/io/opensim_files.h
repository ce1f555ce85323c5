#pragma once

// OpenSim's two text formats (docs/outputs.md, "TRC" and "MOT"):
//  - TRC marker files (Motion Analysis' Track Row Column, as OpenSim's TRCFileAdapter reads them):
//      PathFileType  4  (X/Y/Z)  <file name>  [<generator>]
//      DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame
//      OrigNumFrames
//      <the eight values>
//      Frame#  Time  <marker 1>  ""  ""  <marker 2> ...
//      ""  ""  X1  Y1  Z1  X2 ...
//      <blank line>
//      <one row per frame: frame number, time in seconds, X Y Z per marker>
//    tab-separated; a missing marker is three empty fields.
//  - MOT storage files: a name line, key=value header lines (version=1, nRows, nColumns counting
//    the time column, inDegrees, further keys), "endheader", a tab-separated label line starting
//    with "time", then one row per time.
// Numbers are written in the shortest form that reads back exactly.

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"

namespace mocap {

struct TrcData {
  std::string file_name;  // line 1's fourth field (the file's own name)
  std::string generator;  // line 1's fifth field; empty = none (ours: "libmocap mocap-export")
  double data_rate = 30.0;
  double camera_rate = 30.0;
  std::string units = "mm";
  int orig_data_start_frame = 1;
  std::vector<std::string> markers;
  std::vector<int> frame_numbers;
  std::vector<double> times;
  // Per row and marker; a NaN coordinate marks a missing marker (written as empty fields).
  std::vector<std::vector<Eigen::Vector3d>> positions;
};

// Errors: marker names with tabs or line breaks, sizes that disagree, non-positive rates.
Status FormatTrc(const TrcData& data, std::string* text);
// Reads what FormatTrc writes and TRC files of other writers (trailing tabs, CRLF, extra fields
// on line 1). Errors name the file and line.
Status ParseTrc(const std::string& text, const std::string& name, TrcData* data);

struct MotData {
  std::string name;  // line 1
  bool in_degrees = true;
  // Further header lines as key=value (written after inDegrees, before endheader).
  std::vector<std::pair<std::string, std::string>> header;
  std::vector<std::string> columns;  // after "time"
  std::vector<double> times;
  std::vector<Eigen::VectorXd> rows;  // one value per column

  // The value of a header key, "" when absent.
  std::string HeaderValue(const std::string& key) const;
};

Status FormatMot(const MotData& data, std::string* text);
Status ParseMot(const std::string& text, const std::string& name, MotData* data);

}  // namespace mocap
