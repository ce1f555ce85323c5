#include "mocap/io/opensim_files.h"

#include <cmath>
#include <limits>

#include "mocap/io/csv.h"

namespace mocap {
namespace {

bool PlainField(const std::string& text) {
  return text.find_first_of("\t\r\n") == std::string::npos;
}

// Lines without their "\r\n" / "\n"; the last line may lack its break.
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(at, end - at);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    at = end + 1;
  }
  return lines;
}

std::vector<std::string> Split(const std::string& line, char separator) {
  std::vector<std::string> fields;
  size_t at = 0;
  while (true) {
    const size_t end = line.find(separator, at);
    fields.push_back(line.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return fields;
}

std::vector<std::string> NonEmpty(const std::vector<std::string>& fields) {
  std::vector<std::string> out;
  for (const std::string& f : fields) {
    if (!f.empty()) out.push_back(f);
  }
  return out;
}

Status LineError(const std::string& name, int line, const std::string& what) {
  return Status::Error(name + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

Status FormatTrc(const TrcData& data, std::string* text) {
  const size_t n = data.markers.size();
  if (data.times.size() != data.positions.size() ||
      data.frame_numbers.size() != data.positions.size()) {
    return Status::Error("TRC: frame numbers, times and positions differ in length");
  }
  if (!(data.data_rate > 0) || !(data.camera_rate > 0)) {
    return Status::Error("TRC: the data and camera rates must be positive");
  }
  for (const std::string& marker : data.markers) {
    if (marker.empty() || !PlainField(marker) || marker.find(' ') != std::string::npos) {
      return Status::Error("TRC: marker name '" + marker + "' is empty or has spaces or tabs");
    }
  }
  if (!PlainField(data.file_name) || !PlainField(data.generator) || !PlainField(data.units)) {
    return Status::Error("TRC: header fields may not hold tabs or line breaks");
  }
  std::string out = "PathFileType\t4\t(X/Y/Z)\t" + data.file_name;
  if (!data.generator.empty()) out += "\t" + data.generator;
  out +=
      "\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
      "\tOrigNumFrames\n";
  const std::string frames = std::to_string(data.positions.size());
  out += FormatDouble(data.data_rate) + "\t" + FormatDouble(data.camera_rate) + "\t" + frames +
         "\t" + std::to_string(n) + "\t" + data.units + "\t" + FormatDouble(data.data_rate) + "\t" +
         std::to_string(data.orig_data_start_frame) + "\t" + frames + "\n";
  out += "Frame#\tTime";
  for (const std::string& marker : data.markers) out += "\t" + marker + "\t\t";
  out += "\n\t";
  for (size_t m = 1; m <= n; ++m) {
    const std::string k = std::to_string(m);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (size_t row = 0; row < data.positions.size(); ++row) {
    if (data.positions[row].size() != n) {
      return Status::Error("TRC: row " + std::to_string(row) + " has the wrong number of markers");
    }
    if (!std::isfinite(data.times[row])) return Status::Error("TRC: a time is not finite");
    out += std::to_string(data.frame_numbers[row]) + "\t" + FormatDouble(data.times[row]);
    for (const Eigen::Vector3d& p : data.positions[row]) {
      if (p.hasNaN()) {
        out += "\t\t\t";
        continue;
      }
      if (!p.allFinite()) return Status::Error("TRC: a marker position is infinite");
      for (int k = 0; k < 3; ++k) out += "\t" + FormatDouble(p[k]);
    }
    out += "\n";
  }
  *text = std::move(out);
  return Status::Ok();
}

Status ParseTrc(const std::string& text, const std::string& name, TrcData* data) {
  const std::vector<std::string> lines = Lines(text);
  if (lines.size() < 5) return Status::Error(name + ": not a TRC file (fewer than 5 lines)");
  TrcData out;
  const std::vector<std::string> first = Split(lines[0], '\t');
  if (first.empty() || first[0].rfind("PathFileType", 0) != 0) {
    return LineError(name, 1, "not a TRC file (expected 'PathFileType')");
  }
  if (first.size() > 3) out.file_name = first[3];
  if (first.size() > 4) out.generator = first[4];
  const std::vector<std::string> keys = NonEmpty(Split(lines[1], '\t'));
  const std::vector<std::string> values = NonEmpty(Split(lines[2], '\t'));
  const std::vector<std::string> expected_keys = {
      "DataRate", "CameraRate",   "NumFrames",          "NumMarkers",
      "Units",    "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"};
  if (keys != expected_keys) return LineError(name, 2, "expected the 8 TRC header keys");
  if (values.size() != keys.size()) return LineError(name, 3, "expected 8 header values");
  double num_frames = 0, num_markers = 0, start = 0;
  if (!ParseDouble(values[0], &out.data_rate) || !ParseDouble(values[1], &out.camera_rate) ||
      !ParseDouble(values[2], &num_frames) || !ParseDouble(values[3], &num_markers) ||
      !ParseDouble(values[6], &start) || num_markers < 0 || num_frames < 0) {
    return LineError(name, 3, "a header value is not a number");
  }
  out.units = values[4];
  out.orig_data_start_frame = static_cast<int>(start);
  const std::vector<std::string> labels = NonEmpty(Split(lines[3], '\t'));
  if (labels.size() != static_cast<size_t>(num_markers) + 2 || labels[0] != "Frame#" ||
      labels[1] != "Time") {
    return LineError(name, 4,
                     "expected Frame#, Time and " + std::to_string(static_cast<int>(num_markers)) +
                         " marker names");
  }
  out.markers.assign(labels.begin() + 2, labels.end());
  const std::vector<std::string> xyz = NonEmpty(Split(lines[4], '\t'));
  for (size_t m = 0; m < out.markers.size(); ++m) {
    const std::string k = std::to_string(m + 1);
    if (xyz.size() < 3 * (m + 1) || xyz[3 * m] != "X" + k || xyz[3 * m + 1] != "Y" + k ||
        xyz[3 * m + 2] != "Z" + k) {
      return LineError(name, 5, "expected X" + k + " Y" + k + " Z" + k);
    }
  }
  size_t line = 5;
  while (line < lines.size() && lines[line].empty()) ++line;
  const size_t width = 2 + 3 * out.markers.size();
  for (; line < lines.size(); ++line) {
    if (lines[line].empty()) break;  // a blank line ends the data (as OpenSim reads it)
    std::vector<std::string> fields = Split(lines[line], '\t');
    while (fields.size() > width && fields.back().empty()) fields.pop_back();  // trailing tabs
    const int number = static_cast<int>(line) + 1;
    if (fields.size() != width) {
      return LineError(
          name, number,
          "expected " + std::to_string(width) + " fields, found " + std::to_string(fields.size()));
    }
    int64_t frame = 0;
    double time = 0;
    if (!ParseInt64(fields[0], &frame) || !ParseDouble(fields[1], &time)) {
      return LineError(name, number, "bad frame number or time");
    }
    std::vector<Eigen::Vector3d> row(out.markers.size());
    for (size_t m = 0; m < out.markers.size(); ++m) {
      const std::string* f = &fields[2 + 3 * m];
      if (f[0].empty() && f[1].empty() && f[2].empty()) {
        row[m].setConstant(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        if (!ParseDouble(f[k], &row[m][k])) {
          return LineError(name, number,
                           "marker '" + out.markers[m] + "': not a number '" + f[k] + "'");
        }
      }
    }
    out.frame_numbers.push_back(static_cast<int>(frame));
    out.times.push_back(time);
    out.positions.push_back(std::move(row));
  }
  if (out.positions.size() != static_cast<size_t>(num_frames)) {
    return Status::Error(name + ": NumFrames is " + std::to_string(static_cast<int>(num_frames)) +
                         " but " + std::to_string(out.positions.size()) + " rows follow");
  }
  *data = std::move(out);
  return Status::Ok();
}

std::string MotData::HeaderValue(const std::string& key) const {
  for (const auto& [k, v] : header) {
    if (k == key) return v;
  }
  return "";
}

Status FormatMot(const MotData& data, std::string* text) {
  if (data.times.size() != data.rows.size()) {
    return Status::Error("MOT: times and rows differ in length");
  }
  if (!PlainField(data.name)) return Status::Error("MOT: the name may not hold tabs or breaks");
  for (const std::string& column : data.columns) {
    if (column.empty() || !PlainField(column) || column.find(' ') != std::string::npos) {
      return Status::Error("MOT: column name '" + column + "' is empty or has spaces or tabs");
    }
  }
  std::string out = data.name + "\nversion=1\nnRows=" + std::to_string(data.rows.size()) +
                    "\nnColumns=" + std::to_string(data.columns.size() + 1) +
                    "\ninDegrees=" + (data.in_degrees ? "yes" : "no") + "\n";
  for (const auto& [key, value] : data.header) {
    if (key.empty() || !PlainField(key) || !PlainField(value) ||
        key.find('=') != std::string::npos) {
      return Status::Error("MOT: bad header line '" + key + "=" + value + "'");
    }
    out += key + "=" + value + "\n";
  }
  out += "endheader\ntime";
  for (const std::string& column : data.columns) out += "\t" + column;
  out += "\n";
  for (size_t r = 0; r < data.rows.size(); ++r) {
    if (static_cast<size_t>(data.rows[r].size()) != data.columns.size()) {
      return Status::Error("MOT: row " + std::to_string(r) + " has the wrong number of values");
    }
    if (!std::isfinite(data.times[r]) || !data.rows[r].allFinite()) {
      return Status::Error("MOT: row " + std::to_string(r) + " is not finite");
    }
    out += FormatDouble(data.times[r]);
    for (Eigen::Index c = 0; c < data.rows[r].size(); ++c)
      out += "\t" + FormatDouble(data.rows[r][c]);
    out += "\n";
  }
  *text = std::move(out);
  return Status::Ok();
}

Status ParseMot(const std::string& text, const std::string& name, MotData* data) {
  const std::vector<std::string> lines = Lines(text);
  MotData out;
  size_t line = 0;
  if (lines.empty()) return Status::Error(name + ": empty file");
  out.name = lines[0];
  int64_t rows = -1, columns = -1;
  for (line = 1; line < lines.size() && lines[line] != "endheader"; ++line) {
    const size_t equals = lines[line].find('=');
    if (equals == std::string::npos) continue;  // free text in the header is allowed
    const std::string key = lines[line].substr(0, equals);
    const std::string value = lines[line].substr(equals + 1);
    if (key == "nRows") {
      if (!ParseInt64(value, &rows)) return LineError(name, line + 1, "bad nRows");
    } else if (key == "nColumns") {
      if (!ParseInt64(value, &columns)) return LineError(name, line + 1, "bad nColumns");
    } else if (key == "inDegrees") {
      out.in_degrees = value == "yes";
    } else if (key != "version") {
      out.header.emplace_back(key, value);
    }
  }
  if (line >= lines.size()) return Status::Error(name + ": no 'endheader' line");
  ++line;
  if (line >= lines.size()) return Status::Error(name + ": no column labels after endheader");
  const std::vector<std::string> labels = Split(lines[line], '\t');
  if (labels.empty() || labels[0] != "time") {
    return LineError(name, line + 1, "the labels must start with 'time'");
  }
  out.columns.assign(labels.begin() + 1, labels.end());
  if (columns >= 0 && static_cast<size_t>(columns) != labels.size()) {
    return LineError(name, line + 1,
                     "nColumns is " + std::to_string(columns) + " but " +
                         std::to_string(labels.size()) + " labels follow");
  }
  for (++line; line < lines.size(); ++line) {
    if (lines[line].empty()) continue;
    const std::vector<std::string> fields = Split(lines[line], '\t');
    if (fields.size() != labels.size()) {
      return LineError(name, line + 1,
                       "expected " + std::to_string(labels.size()) + " values, found " +
                           std::to_string(fields.size()));
    }
    double time = 0;
    Eigen::VectorXd row(out.columns.size());
    if (!ParseDouble(fields[0], &time)) return LineError(name, line + 1, "bad time");
    for (size_t c = 0; c < out.columns.size(); ++c) {
      if (!ParseDouble(fields[c + 1], &row[c])) {
        return LineError(name, line + 1, "column '" + out.columns[c] + "': not a number");
      }
    }
    out.times.push_back(time);
    out.rows.push_back(std::move(row));
  }
  if (rows >= 0 && static_cast<size_t>(rows) != out.rows.size()) {
    return Status::Error(name + ": nRows is " + std::to_string(rows) + " but " +
                         std::to_string(out.rows.size()) + " rows follow");
  }
  *data = std::move(out);
  return Status::Ok();
}

}  // namespace mocap
