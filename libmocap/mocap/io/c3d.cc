#include "mocap/io/c3d.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "mocap/io/file_util.h"

namespace mocap {
namespace {

constexpr int kBlock = 512;
constexpr int kIntelProcessor = 84;  // 83 + processor type 1
constexpr int kEventLabelKey = 12345;

void PutByte(std::string* out, size_t at, int value) {
  (*out)[at] = static_cast<char>(static_cast<uint8_t>(value & 0xff));
}
void PutWord(std::string* out, size_t at, int value) {
  PutByte(out, at, value);
  PutByte(out, at + 1, value >> 8);
}
void PutFloat(std::string* out, size_t at, float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  for (int i = 0; i < 4; ++i) PutByte(out, at + i, static_cast<int>(bits >> (8 * i)));
}

uint8_t Byte(const std::string& in, size_t at) { return static_cast<uint8_t>(in[at]); }
int SignedByte(const std::string& in, size_t at) { return static_cast<int8_t>(Byte(in, at)); }
int Word(const std::string& in, size_t at) { return Byte(in, at) | (Byte(in, at + 1) << 8); }
int SignedWord(const std::string& in, size_t at) { return static_cast<int16_t>(Word(in, at)); }
float Float(const std::string& in, size_t at) {
  uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= static_cast<uint32_t>(Byte(in, at + i)) << (8 * i);
  float value;
  std::memcpy(&value, &bits, 4);
  return value;
}

std::string Upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > 127 || !(name[0] >= 'A' && name[0] <= 'Z')) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// The bytes of one group or parameter record; `last` ends the section (next offset 0).
std::string GroupRecord(const C3dGroup& group, bool last) {
  std::string record;
  record += static_cast<char>(group.locked ? -static_cast<int>(group.name.size())
                                           : static_cast<int>(group.name.size()));
  record += static_cast<char>(-group.id);
  record += group.name;
  const std::string description = group.description.substr(0, 255);
  const int offset = last ? 0 : 2 + 1 + static_cast<int>(description.size());
  record += static_cast<char>(offset & 0xff);
  record += static_cast<char>((offset >> 8) & 0xff);
  record += static_cast<char>(description.size());
  record += description;
  return record;
}

std::string ParameterRecord(const C3dParameter& parameter, int group_id, bool last) {
  std::string record;
  record += static_cast<char>(parameter.locked ? -static_cast<int>(parameter.name.size())
                                               : static_cast<int>(parameter.name.size()));
  record += static_cast<char>(group_id);
  record += parameter.name;
  const std::string description = parameter.description.substr(0, 255);
  const int offset = last ? 0
                          : 2 + 1 + 1 + static_cast<int>(parameter.dimensions.size()) +
                                static_cast<int>(parameter.data.size()) + 1 +
                                static_cast<int>(description.size());
  record += static_cast<char>(offset & 0xff);
  record += static_cast<char>((offset >> 8) & 0xff);
  record += static_cast<char>(parameter.type);
  record += static_cast<char>(parameter.dimensions.size());
  for (int d : parameter.dimensions) record += static_cast<char>(d);
  record.append(parameter.data.begin(), parameter.data.end());
  record += static_cast<char>(description.size());
  record += description;
  return record;
}

Status CheckParameter(const C3dParameter& parameter) {
  const std::string where = parameter.group + ":" + parameter.name;
  if (!ValidName(parameter.group) || !ValidName(parameter.name)) {
    return Status::Error(where +
                         ": C3D names are upper-case A-Z, 0-9 and _, starting with a letter");
  }
  if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4) {
    return Status::Error(where + ": unknown parameter type " + std::to_string(parameter.type));
  }
  if (parameter.dimensions.size() > 7) return Status::Error(where + ": more than 7 dimensions");
  for (int d : parameter.dimensions) {
    if (d < 0 || d > 255) return Status::Error(where + ": a dimension is not in 0..255");
  }
  if (parameter.data.size() !=
      static_cast<size_t>(parameter.num_values()) * std::abs(parameter.type)) {
    return Status::Error(where + ": data size does not match its dimensions");
  }
  return Status::Ok();
}

}  // namespace

C3dParameter C3dParameter::Integers(std::string group, std::string name, std::vector<int> values,
                                    std::string description, bool scalar) {
  C3dParameter p;
  p.group = std::move(group);
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = 2;
  if (!(scalar && values.size() == 1)) p.dimensions = {static_cast<int>(values.size())};
  for (int v : values) {
    p.data.push_back(static_cast<uint8_t>(v & 0xff));
    p.data.push_back(static_cast<uint8_t>((v >> 8) & 0xff));
  }
  return p;
}

C3dParameter C3dParameter::Floats(std::string group, std::string name, std::vector<float> values,
                                  std::string description, bool scalar) {
  C3dParameter p;
  p.group = std::move(group);
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = 4;
  if (!(scalar && values.size() == 1)) p.dimensions = {static_cast<int>(values.size())};
  for (float v : values) {
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    for (int i = 0; i < 4; ++i) p.data.push_back(static_cast<uint8_t>(bits >> (8 * i)));
  }
  return p;
}

C3dParameter C3dParameter::String(std::string group, std::string name, const std::string& value,
                                  std::string description) {
  C3dParameter p;
  p.group = std::move(group);
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = -1;
  p.dimensions = {static_cast<int>(value.size())};
  p.data.assign(value.begin(), value.end());
  return p;
}

C3dParameter C3dParameter::Strings(std::string group, std::string name,
                                   const std::vector<std::string>& values, std::string description,
                                   int min_length) {
  C3dParameter p;
  p.group = std::move(group);
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = -1;
  size_t length = static_cast<size_t>(std::max(min_length, 1));
  for (const std::string& v : values) length = std::max(length, v.size());
  p.dimensions = {static_cast<int>(length), static_cast<int>(values.size())};
  for (const std::string& v : values) {
    std::string padded = v;
    padded.resize(length, ' ');
    p.data.insert(p.data.end(), padded.begin(), padded.end());
  }
  return p;
}

int C3dParameter::num_values() const {
  int n = 1;
  for (int d : dimensions) n *= d;
  return n;
}

std::vector<double> C3dParameter::Numbers() const {
  std::vector<double> values;
  const std::string bytes(data.begin(), data.end());
  const int size = std::abs(type);
  for (size_t at = 0; size > 0 && at + size <= bytes.size(); at += size) {
    if (type == 4) {
      values.push_back(Float(bytes, at));
    } else if (type == 2) {
      values.push_back(SignedWord(bytes, at));
    } else {
      values.push_back(SignedByte(bytes, at));
    }
  }
  return values;
}

std::vector<std::string> C3dParameter::AsStrings() const {
  std::vector<std::string> out;
  if (type != -1) return out;
  const std::string bytes(data.begin(), data.end());
  const size_t length = dimensions.empty() ? bytes.size() : static_cast<size_t>(dimensions[0]);
  if (length == 0) return out;
  for (size_t at = 0; at + length <= bytes.size(); at += length) {
    std::string value = bytes.substr(at, length);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\0')) value.pop_back();
    out.push_back(value);
  }
  return out;
}

const C3dParameter* C3dFile::Find(const std::string& group, const std::string& name) const {
  for (const C3dParameter& p : parameters) {
    if (Upper(p.group) == Upper(group) && Upper(p.name) == Upper(name)) return &p;
  }
  return nullptr;
}

const C3dGroup* C3dFile::FindGroup(const std::string& name) const {
  for (const C3dGroup& g : groups) {
    if (Upper(g.name) == Upper(name)) return &g;
  }
  return nullptr;
}

float C3dPointScale(const C3dPointData& data) {
  double largest = 0.0;
  for (const auto& frame : data.positions) {
    for (const Eigen::Vector3d& p : frame) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  }
  return -static_cast<float>(std::max(largest / 32000.0, 1e-6));
}

Status FormatC3d(const C3dPointData& data, std::string* bytes) {
  const int num_points = static_cast<int>(data.labels.size());
  const int num_frames = static_cast<int>(data.positions.size());
  if (num_points == 0) return Status::Error("C3D: no points to write");
  if (num_points > 255) return Status::Error("C3D: more than 255 points");
  if (num_frames == 0) return Status::Error("C3D: no frames to write");
  if (data.first_frame < 1 || data.first_frame + num_frames - 1 > 65535) {
    return Status::Error("C3D: frame numbers must lie in 1..65535");
  }
  if (!(data.frame_rate > 0.0) || !std::isfinite(data.frame_rate)) {
    return Status::Error("C3D: the frame rate must be positive");
  }
  if (!data.descriptions.empty() && data.descriptions.size() != data.labels.size()) {
    return Status::Error("C3D: one description per label expected");
  }
  if (!data.residuals.empty() && data.residuals.size() != data.positions.size()) {
    return Status::Error("C3D: one residual row per frame expected");
  }
  for (int f = 0; f < num_frames; ++f) {
    if (static_cast<int>(data.positions[f].size()) != num_points ||
        (!data.residuals.empty() && static_cast<int>(data.residuals[f].size()) != num_points)) {
      return Status::Error("C3D: frame " + std::to_string(f) + " has the wrong number of points");
    }
    for (int p = 0; p < num_points; ++p) {
      const bool valid = data.residuals.empty() || data.residuals[f][p] >= 0.0;
      if ((valid && !data.positions[f][p].allFinite()) ||
          (!data.residuals.empty() && !std::isfinite(data.residuals[f][p]))) {
        return Status::Error("C3D: frame " + std::to_string(f) + ", point '" + data.labels[p] +
                             "' is not finite");
      }
    }
  }
  const float scale = C3dPointScale(data);
  const float residual_step = std::abs(scale);

  // Groups and parameters (DATA_START is patched in once the section's size is known).
  const std::vector<C3dGroup> groups = {
      {1, "POINT", "3-D point parameters", false},
      {2, "ANALOG", "Analog data parameters (none stored)", false},
      {3, "TRIAL", "Trial parameters", false},
      {4, "MANUFACTURER", "The software that wrote the file", false}};
  const int last_frame = data.first_frame + num_frames - 1;
  std::vector<C3dParameter> parameters = {
      C3dParameter::Integers("POINT", "USED", {num_points}, "Number of 3-D points per frame"),
      C3dParameter::Floats("POINT", "SCALE", {scale},
                           "Negative: floating-point data; its size is the residual step"),
      C3dParameter::Floats("POINT", "RATE", {static_cast<float>(data.frame_rate)},
                           "3-D frame rate in Hz"),
      C3dParameter::Integers("POINT", "DATA_START", {0}, "First block of the point data"),
      // More than 32767 frames are stored as the unsigned 16-bit value, as the guide allows.
      C3dParameter::Integers("POINT", "FRAMES", {num_frames}, "Number of 3-D frames"),
      C3dParameter::Strings("POINT", "LABELS", data.labels, "Point labels", 4),
      C3dParameter::Strings("POINT", "DESCRIPTIONS",
                            data.descriptions.empty() ? data.labels : data.descriptions,
                            "Point descriptions", 4),
      C3dParameter::String("POINT", "UNITS", data.units, "Units of the point coordinates"),
      C3dParameter::String("POINT", "X_SCREEN", data.x_screen, "Axis pointing right on screen"),
      C3dParameter::String("POINT", "Y_SCREEN", data.y_screen, "Axis pointing up on screen"),
      C3dParameter::Integers("ANALOG", "USED", {0}, "Number of analog channels"),
      C3dParameter::Floats("ANALOG", "RATE", {static_cast<float>(data.frame_rate)},
                           "Analog sample rate in Hz"),
      C3dParameter::Floats("ANALOG", "GEN_SCALE", {1.0f}, "General analog scale factor"),
      C3dParameter::Integers("TRIAL", "ACTUAL_START_FIELD", {data.first_frame & 0xffff, 0},
                             "First frame (low and high words)", false),
      C3dParameter::Integers("TRIAL", "ACTUAL_END_FIELD", {last_frame & 0xffff, 0},
                             "Last frame (low and high words)", false),
      C3dParameter::Floats("TRIAL", "CAMERA_RATE", {static_cast<float>(data.frame_rate)},
                           "Camera frame rate in Hz"),
      C3dParameter::String("MANUFACTURER", "COMPANY", "libmocap", "Company"),
      C3dParameter::String("MANUFACTURER", "SOFTWARE", data.software, "Software"),
      C3dParameter::String("MANUFACTURER", "VERSION_LABEL",
                           data.software_version.empty() ? "0" : data.software_version,
                           "Software version")};
  std::vector<C3dGroup> all_groups = groups;
  for (const C3dParameter& extra : data.extra_parameters) {
    bool known = false;
    for (const C3dGroup& g : all_groups) known = known || g.name == extra.group;
    if (!known) {
      if (all_groups.size() >= 127) return Status::Error("C3D: too many groups");
      all_groups.push_back(
          {static_cast<int>(all_groups.size()) + 1, extra.group, extra.group + " parameters"});
    }
    parameters.push_back(extra);
  }
  for (const C3dParameter& p : parameters) MOCAP_RETURN_IF_ERROR(CheckParameter(p));
  for (const C3dGroup& g : all_groups) {
    if (!ValidName(g.name)) return Status::Error("C3D: bad group name '" + g.name + "'");
  }

  auto section = [&](int data_start) {
    for (C3dParameter& p : parameters) {
      if (p.group == "POINT" && p.name == "DATA_START") {
        p = C3dParameter::Integers("POINT", "DATA_START", {data_start}, p.description);
      }
    }
    std::string records;
    for (const C3dGroup& g : all_groups) records += GroupRecord(g, false);
    for (size_t i = 0; i < parameters.size(); ++i) {
      int id = 0;
      for (const C3dGroup& g : all_groups) {
        if (g.name == parameters[i].group) id = g.id;
      }
      records += ParameterRecord(parameters[i], id, i + 1 == parameters.size());
    }
    return records;
  };
  // The section's size does not depend on DATA_START's value (a fixed-size integer).
  const size_t record_bytes = 4 + section(0).size();
  const int parameter_blocks = static_cast<int>((record_bytes + kBlock - 1) / kBlock);
  if (parameter_blocks > 255) return Status::Error("C3D: the parameter section is too large");
  const int data_start = 2 + parameter_blocks;
  if (data_start > 32767) return Status::Error("C3D: the parameter section is too large");
  const std::string records = section(data_start);

  const size_t data_bytes = static_cast<size_t>(num_frames) * num_points * 16;
  const size_t data_blocks = (data_bytes + kBlock - 1) / kBlock;
  std::string out(static_cast<size_t>(data_start - 1 + data_blocks) * kBlock, '\0');

  // Header (block 1).
  PutByte(&out, 0, 2);
  PutByte(&out, 1, 0x50);
  PutWord(&out, 2, num_points);
  PutWord(&out, 4, 0);  // analog measurements per frame
  PutWord(&out, 6, data.first_frame);
  PutWord(&out, 8, last_frame);
  PutWord(&out, 10, 0);  // maximum interpolation gap: nothing is interpolated
  PutFloat(&out, 12, scale);
  PutWord(&out, 16, data_start);
  PutWord(&out, 18, 0);  // analog samples per 3-D frame
  PutFloat(&out, 20, static_cast<float>(data.frame_rate));
  PutWord(&out, 2 * 149, kEventLabelKey);  // word 150
  PutWord(&out, 2 * 150, 0);               // word 151: no events

  // Parameter section (blocks 2 ..): the ADTech first word, block count, processor type.
  const size_t parameters_at = kBlock;
  PutByte(&out, parameters_at, 0x01);
  PutByte(&out, parameters_at + 1, 0x50);
  PutByte(&out, parameters_at + 2, parameter_blocks);
  PutByte(&out, parameters_at + 3, kIntelProcessor);
  out.replace(parameters_at + 4, records.size(), records);

  // Point data: X, Y, Z and the residual word (camera mask << 8 | residual / step) as floats.
  size_t at = static_cast<size_t>(data_start - 1) * kBlock;
  for (int f = 0; f < num_frames; ++f) {
    for (int p = 0; p < num_points; ++p) {
      const double residual = data.residuals.empty() ? 0.0 : data.residuals[f][p];
      if (residual < 0.0) {
        for (int k = 0; k < 3; ++k) PutFloat(&out, at + 4 * k, 0.0f);
        PutFloat(&out, at + 12, -1.0f);
      } else {
        const Eigen::Vector3d& x = data.positions[f][p];
        for (int k = 0; k < 3; ++k) PutFloat(&out, at + 4 * k, static_cast<float>(x[k]));
        const double steps = std::round(residual / residual_step);
        PutFloat(&out, at + 12, static_cast<float>(std::min(steps, 255.0)));
      }
      at += 16;
    }
  }
  *bytes = std::move(out);
  return Status::Ok();
}

Status ParseC3d(const std::string& bytes, const std::string& name, C3dFile* file) {
  auto error = [&](const std::string& what) { return Status::Error(name + ": " + what); };
  if (bytes.size() < 2 * kBlock) return error("too short for a C3D file (header and parameters)");
  C3dFile out;
  out.parameter_block = Byte(bytes, 0);
  out.key = Byte(bytes, 1);
  if (out.key != 0x50) return error("not a C3D file (no 0x50 key in the header's second byte)");
  if (out.parameter_block < 2) return error("the parameter section pointer is not a block >= 2");
  const size_t parameters_at = static_cast<size_t>(out.parameter_block - 1) * kBlock;
  if (parameters_at + 4 > bytes.size()) return error("the parameter section lies past the end");
  out.parameter_blocks = Byte(bytes, parameters_at + 2);
  out.processor_type = Byte(bytes, parameters_at + 3);
  if (out.processor_type != kIntelProcessor) {
    return error("processor type " + std::to_string(out.processor_type) +
                 " is not supported (only Intel, 84, is read)");
  }
  out.header_points = Word(bytes, 2);
  out.header_analog_per_frame = Word(bytes, 4);
  out.first_frame = Word(bytes, 6);
  out.last_frame = Word(bytes, 8);
  out.max_interpolation_gap = Word(bytes, 10);
  out.header_scale = Float(bytes, 12);
  out.header_data_start = Word(bytes, 16);
  out.header_analog_samples = Word(bytes, 18);
  out.header_frame_rate = Float(bytes, 20);
  out.label_range_key = Word(bytes, 2 * 147);
  out.label_range_block = Word(bytes, 2 * 148);
  out.event_label_key = Word(bytes, 2 * 149);
  out.num_events = Word(bytes, 2 * 150);

  // Records: group (negative id) or parameter (positive id), each pointing to the next.
  const size_t section_end =
      std::min(bytes.size(), parameters_at + static_cast<size_t>(out.parameter_blocks) * kBlock);
  std::vector<std::pair<int, C3dParameter>> raw_parameters;
  size_t at = parameters_at + 4;
  while (true) {
    if (at + 2 > section_end) return error("a parameter record runs past the parameter section");
    const int name_length = std::abs(SignedByte(bytes, at));
    const int id = SignedByte(bytes, at + 1);
    if (name_length == 0) break;  // padding after the last record
    if (at + 2 + name_length + 2 > section_end) {
      return error("a parameter record runs past the parameter section");
    }
    const std::string record_name = bytes.substr(at + 2, name_length);
    const size_t offset_at = at + 2 + name_length;
    const int offset = SignedWord(bytes, offset_at);
    const bool locked = SignedByte(bytes, at) < 0;
    size_t p = offset_at + 2;
    if (id < 0) {
      if (p + 1 > section_end) return error("group '" + record_name + "' is truncated");
      const int description_length = Byte(bytes, p);
      if (p + 1 + description_length > section_end) {
        return error("group '" + record_name + "' is truncated");
      }
      out.groups.push_back({-id, record_name, bytes.substr(p + 1, description_length), locked});
    } else if (id > 0) {
      C3dParameter parameter;
      parameter.name = record_name;
      parameter.locked = locked;
      if (p + 2 > section_end) return error("parameter '" + record_name + "' is truncated");
      parameter.type = SignedByte(bytes, p);
      const int num_dimensions = Byte(bytes, p + 1);
      p += 2;
      if (num_dimensions > 7 || p + num_dimensions > section_end) {
        return error("parameter '" + record_name + "' has bad dimensions");
      }
      for (int d = 0; d < num_dimensions; ++d) parameter.dimensions.push_back(Byte(bytes, p + d));
      p += num_dimensions;
      if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 &&
          parameter.type != 4) {
        return error("parameter '" + record_name + "' has unknown type " +
                     std::to_string(parameter.type));
      }
      const size_t data_size =
          static_cast<size_t>(parameter.num_values()) * std::abs(parameter.type);
      if (p + data_size + 1 > section_end) {
        return error("parameter '" + record_name + "' runs past the parameter section");
      }
      parameter.data.assign(bytes.begin() + p, bytes.begin() + p + data_size);
      p += data_size;
      const int description_length = Byte(bytes, p);
      if (p + 1 + description_length > section_end) {
        return error("parameter '" + record_name + "' is truncated");
      }
      parameter.description = bytes.substr(p + 1, description_length);
      raw_parameters.emplace_back(id, std::move(parameter));
    } else {
      return error("a parameter record has group id 0");
    }
    if (offset == 0) break;
    if (offset < 0) return error("a parameter record points backwards");
    at = offset_at + offset;
  }
  for (auto& [id, parameter] : raw_parameters) {
    for (const C3dGroup& g : out.groups) {
      if (g.id == id) parameter.group = g.name;
    }
    if (parameter.group.empty()) {
      return error("parameter '" + parameter.name + "' belongs to no group (id " +
                   std::to_string(id) + ")");
    }
    out.parameters.push_back(std::move(parameter));
  }

  auto scalar = [&](const char* parameter_name, double* value) -> Status {
    const C3dParameter* p = out.Find("POINT", parameter_name);
    if (p == nullptr || p->Numbers().empty()) {
      return error(std::string("no POINT:") + parameter_name + " parameter");
    }
    *value = p->Numbers()[0];
    return Status::Ok();
  };
  double used = 0, frames = 0, data_start = 0, scale = 0;
  MOCAP_RETURN_IF_ERROR(scalar("USED", &used));
  MOCAP_RETURN_IF_ERROR(scalar("FRAMES", &frames));
  MOCAP_RETURN_IF_ERROR(scalar("DATA_START", &data_start));
  MOCAP_RETURN_IF_ERROR(scalar("SCALE", &scale));
  if (used < 0 || data_start < 1 || scale == 0.0 || !std::isfinite(scale)) {
    return error("POINT:USED, DATA_START or SCALE out of range");
  }
  const int num_points = static_cast<int>(used);
  // FRAMES above 32767 is the unsigned value of the 16-bit word.
  const int num_frames = static_cast<int>(frames < 0 ? frames + 65536 : frames);
  const int analog = out.header_analog_per_frame;
  const bool floating = scale < 0;
  const size_t point_bytes = floating ? 16 : 8;
  const size_t frame_bytes = num_points * point_bytes + analog * (floating ? 4 : 2);
  const size_t data_at = static_cast<size_t>(data_start - 1) * kBlock;
  if (data_at + frame_bytes * num_frames > bytes.size()) {
    return error("the point data runs past the end of the file (" + std::to_string(num_frames) +
                 " frames of " + std::to_string(num_points) + " points declared)");
  }
  const float step = std::abs(static_cast<float>(scale));
  out.positions.assign(num_frames, std::vector<Eigen::Vector3f>(num_points));
  out.residuals.assign(num_frames, std::vector<float>(num_points));
  out.camera_masks.assign(num_frames, std::vector<int>(num_points));
  for (int f = 0; f < num_frames; ++f) {
    for (int p = 0; p < num_points; ++p) {
      const size_t q = data_at + f * frame_bytes + p * point_bytes;
      int word = 0;
      if (floating) {
        for (int k = 0; k < 3; ++k) out.positions[f][p][k] = Float(bytes, q + 4 * k);
        word = static_cast<int>(Float(bytes, q + 12));
      } else {
        for (int k = 0; k < 3; ++k) out.positions[f][p][k] = SignedWord(bytes, q + 2 * k) * step;
        word = SignedWord(bytes, q + 6);
      }
      if (word < 0) {
        out.residuals[f][p] = -1.0f;
        out.camera_masks[f][p] = 0;
      } else {
        out.residuals[f][p] = (word & 0xff) * step;
        out.camera_masks[f][p] = (word >> 8) & 0x7f;
      }
    }
  }
  *file = std::move(out);
  return Status::Ok();
}

Status ReadC3d(const std::string& path, C3dFile* file) {
  std::string bytes;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &bytes));
  return ParseC3d(bytes, path, file);
}

}  // namespace mocap
