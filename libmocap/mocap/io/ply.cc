#include "mocap/io/ply.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include <glog/logging.h>

#include "mocap/core/text.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"

namespace mocap {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool PlyTypeFromName(const std::string& name, PlyType* type) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, t] : kNames) {
    if (name == n) {
      *type = t;
      return true;
    }
  }
  return false;
}

int PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsIntegerType(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

std::vector<std::string> SplitWords(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  std::string word;
  while (in >> word) words.push_back(word);
  return words;
}

bool HostIsLittleEndian() {
  const uint16_t probe = 1;
  unsigned char first_byte;
  std::memcpy(&first_byte, &probe, 1);
  return first_byte == 1;
}

// Reads the data section value by value, in any of the three encodings.
class PlyValueReader {
 public:
  PlyValueReader(const std::string& data, size_t position, PlyFormat format)
      : data_(data), position_(position), format_(format) {}

  // False at the end of the data or on a token that is not a number.
  bool Read(PlyType type, double* value) {
    if (format_ == PlyFormat::kAscii) return ReadAscii(type, value);
    const int size = PlyTypeSize(type);
    if (data_.size() - position_ < static_cast<size_t>(size)) return false;
    unsigned char bytes[8];
    std::memcpy(bytes, data_.data() + position_, size);
    position_ += size;
    if ((format_ == PlyFormat::kBinaryBig) == HostIsLittleEndian()) {
      std::reverse(bytes, bytes + size);
    }
    switch (type) {
      case PlyType::kInt8:
        *value = static_cast<int8_t>(bytes[0]);
        break;
      case PlyType::kUint8:
        *value = bytes[0];
        break;
      case PlyType::kInt16: {
        int16_t v;
        std::memcpy(&v, bytes, 2);
        *value = v;
        break;
      }
      case PlyType::kUint16: {
        uint16_t v;
        std::memcpy(&v, bytes, 2);
        *value = v;
        break;
      }
      case PlyType::kInt32: {
        int32_t v;
        std::memcpy(&v, bytes, 4);
        *value = v;
        break;
      }
      case PlyType::kUint32: {
        uint32_t v;
        std::memcpy(&v, bytes, 4);
        *value = v;
        break;
      }
      case PlyType::kFloat32: {
        float v;
        std::memcpy(&v, bytes, 4);
        *value = v;
        break;
      }
      case PlyType::kFloat64: {
        double v;
        std::memcpy(&v, bytes, 8);
        *value = v;
        break;
      }
    }
    return true;
  }

  // Bytes (binary) or characters (ASCII) left.
  size_t remaining() const { return data_.size() - position_; }
  // True when only whitespace (ASCII) or nothing (binary) is left.
  bool AtEnd() {
    if (format_ == PlyFormat::kAscii) SkipSpace();
    return position_ == data_.size();
  }

 private:
  void SkipSpace() {
    while (position_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[position_]))) {
      ++position_;
    }
  }

  bool ReadAscii(PlyType type, double* value) {
    SkipSpace();
    const size_t start = position_;
    while (position_ < data_.size() &&
           !std::isspace(static_cast<unsigned char>(data_[position_]))) {
      ++position_;
    }
    if (start == position_) return false;
    const std::string_view token(data_.data() + start, position_ - start);
    if (IsIntegerType(type)) {
      int64_t v = 0;
      if (!ParseInt64(token, &v)) return false;
      *value = static_cast<double>(v);
      return true;
    }
    // Non-finite coordinates are let through here and reported with their vertex below.
    if (token == "nan" || token == "-nan" || token == "NaN") {
      *value = std::numeric_limits<double>::quiet_NaN();
      return true;
    }
    if (token == "inf" || token == "-inf" || token == "+inf") {
      *value = (token[0] == '-' ? -1 : 1) * std::numeric_limits<double>::infinity();
      return true;
    }
    return ParseDouble(token, value);
  }

  const std::string& data_;
  size_t position_;
  PlyFormat format_;
};

Status ParsePly(const std::string& path, const std::string& data, Eigen::Matrix3Xd* vertices,
                Eigen::Matrix3Xi* triangles) {
  auto error = [&](const std::string& message) { return Status::Error(path + ": " + message); };
  // The header is text up to and including the "end_header" line.
  size_t position = 0;
  std::vector<std::string> lines;
  bool ended = false;
  while (position < data.size() && lines.size() < 100000) {
    size_t end = data.find('\n', position);
    if (end == std::string::npos) break;
    std::string line = data.substr(position, end - position);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    position = end + 1;
    lines.push_back(line);
    if (line == "end_header") {
      ended = true;
      break;
    }
  }
  if (lines.empty() || lines[0] != "ply") return error("not a PLY file (no 'ply' line)");
  if (!ended) return error("the PLY header has no end_header line");

  PlyFormat format = PlyFormat::kAscii;
  bool has_format = false;
  std::vector<PlyElement> elements;
  for (size_t i = 1; i + 1 < lines.size(); ++i) {
    const std::vector<std::string> w = SplitWords(lines[i]);
    const std::string where = "header line " + std::to_string(i + 1) + ": ";
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0") return error(where + "expected 'format <encoding> 1.0'");
      if (w[1] == "ascii") {
        format = PlyFormat::kAscii;
      } else if (w[1] == "binary_little_endian") {
        format = PlyFormat::kBinaryLittle;
      } else if (w[1] == "binary_big_endian") {
        format = PlyFormat::kBinaryBig;
      } else {
        return error(where + "unknown encoding " + Excerpt(w[1]));
      }
      has_format = true;
    } else if (w[0] == "element") {
      int64_t count = -1;
      if (w.size() != 3 || !ParseInt64(w[2], &count) || count < 0 ||
          count > std::numeric_limits<int>::max()) {
        return error(where + "expected 'element <name> <count>'");
      }
      elements.push_back({w[1], count, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) return error(where + "a property before any element");
      PlyProperty property;
      bool ok;
      if (w.size() == 5 && w[1] == "list") {
        property.is_list = true;
        property.name = w[4];
        ok = PlyTypeFromName(w[2], &property.count_type) && IsIntegerType(property.count_type) &&
             PlyTypeFromName(w[3], &property.type);
      } else {
        property.name = w.size() == 3 ? w[2] : "";
        ok = w.size() == 3 && PlyTypeFromName(w[1], &property.type);
      }
      if (!ok) return error(where + "bad property " + Excerpt(lines[i]));
      elements.back().properties.push_back(property);
    } else {
      return error(where + "unknown keyword " + Excerpt(w[0]));
    }
  }
  if (!has_format) return error("the PLY header has no format line");

  // Where x, y, z and the face indices are.
  const PlyElement* vertex_element = nullptr;
  const PlyElement* face_element = nullptr;
  std::array<int, 3> xyz = {-1, -1, -1};
  int indices = -1;
  for (const PlyElement& element : elements) {
    if (element.name == "vertex" && vertex_element == nullptr) {
      vertex_element = &element;
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        for (int k = 0; k < 3; ++k) {
          if (property.name == std::string(1, "xyz"[k])) {
            if (property.is_list) return error("vertex property " + property.name + " is a list");
            xyz[k] = p;
          }
        }
      }
    } else if (element.name == "face" && face_element == nullptr) {
      face_element = &element;
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        if (property.name == "vertex_indices" || property.name == "vertex_index") {
          if (!property.is_list || !IsIntegerType(property.type)) {
            return error("face property " + property.name + " must be a list of integers");
          }
          indices = p;
        }
      }
    }
  }
  if (vertex_element == nullptr) return error("no vertex element");
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return error("the vertices lack x, y or z");
  if (face_element == nullptr) return error("no face element");
  if (indices < 0) return error("the faces have no vertex_indices list");

  PlyValueReader reader(data, position, format);
  const int num_vertices = static_cast<int>(vertex_element->count);
  const int num_faces = static_cast<int>(face_element->count);
  Eigen::Matrix3Xd v(3, 0);
  Eigen::Matrix3Xi f(3, 0);
  for (const PlyElement& element : elements) {
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    // Every instance takes at least one byte (binary) or two characters (ASCII), so a count
    // beyond that is a lie and must not be allocated for.
    if (static_cast<size_t>(element.count) > reader.remaining()) {
      return error("truncated: the header promises " + std::to_string(element.count) + " " +
                   NameOrExcerpt(element.name) + " entries");
    }
    if (is_vertex) v.resize(3, num_vertices);
    if (is_face) f.resize(3, num_faces);
    for (int64_t i = 0; i < element.count; ++i) {
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        const std::string where = NameOrExcerpt(element.name) + " " + std::to_string(i);
        double value = 0;
        if (!property.is_list) {
          if (!reader.Read(property.type, &value)) {
            return error("truncated or malformed data at " + where);
          }
          if (is_vertex) {
            for (int k = 0; k < 3; ++k) {
              if (p == xyz[k]) {
                if (!std::isfinite(value)) return error(where + " has a non-finite coordinate");
                v(k, i) = value;
              }
            }
          }
          continue;
        }
        double count_value = 0;
        // A list longer than the rest of the file is a lie (and must not overflow an int).
        if (!reader.Read(property.count_type, &count_value) || count_value < 0 ||
            count_value > static_cast<double>(reader.remaining())) {
          return error("truncated or malformed data at " + where);
        }
        const int count = static_cast<int>(count_value);
        if (is_face && p == indices && count != 3) {
          return error(where + " has " + std::to_string(count) +
                       " vertices (the mesh must be made of triangles)");
        }
        for (int k = 0; k < count; ++k) {
          if (!reader.Read(property.type, &value)) {
            return error("truncated or malformed data at " + where);
          }
          if (is_face && p == indices) {
            if (value < 0 || value >= num_vertices) {
              return error(where + " has vertex index " + FormatDouble(value) + " (there are " +
                           std::to_string(num_vertices) + " vertices)");
            }
            f(k, i) = static_cast<int>(value);
          }
        }
      }
    }
  }
  if (!reader.AtEnd()) return error("unexpected data after the last element");
  *vertices = std::move(v);
  *triangles = std::move(f);
  return Status::Ok();
}

}  // namespace

OutputKind PlyFileKind() {
  return FileKindByPrefix("PLY file", "ply\nformat binary_little_endian 1.0\ncomment libmocap");
}

Status WritePlyMesh(const std::string& path, const Eigen::Matrix3Xd& vertices,
                    const Eigen::Matrix3Xi& triangles) {
  CHECK(HostIsLittleEndian()) << "the PLY writer copies native doubles into a little-endian file";
  const int num_vertices = static_cast<int>(vertices.cols());
  for (int f = 0; f < triangles.cols(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (triangles(k, f) < 0 || triangles(k, f) >= num_vertices) {
        return Status::Error(path + ": triangle " + std::to_string(f) + " has vertex index " +
                             std::to_string(triangles(k, f)) + " (there are " +
                             std::to_string(num_vertices) + " vertices)");
      }
    }
  }
  std::string out =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment libmocap body rest mesh: metres, skeleton frame (+Y up, faces +Z, left +X)\n"
      "element vertex " +
      std::to_string(num_vertices) +
      "\n"
      "property double x\n"
      "property double y\n"
      "property double z\n"
      "element face " +
      std::to_string(triangles.cols()) +
      "\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  const size_t header_size = out.size();
  out.resize(header_size + vertices.cols() * 24 + triangles.cols() * 13);
  char* p = out.data() + header_size;
  for (int v = 0; v < num_vertices; ++v) {
    const double xyz[3] = {vertices(0, v), vertices(1, v), vertices(2, v)};
    std::memcpy(p, xyz, 24);
    p += 24;
  }
  for (int f = 0; f < triangles.cols(); ++f) {
    *p++ = 3;
    const int32_t index[3] = {triangles(0, f), triangles(1, f), triangles(2, f)};
    std::memcpy(p, index, 12);
    p += 12;
  }
  return WriteFileAtomically(path, out);
}

Status ReadPlyMesh(const std::string& path, Eigen::Matrix3Xd* vertices,
                   Eigen::Matrix3Xi* triangles) {
  std::string data;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &data));
  return ParsePly(path, data, vertices, triangles);
}

}  // namespace mocap
