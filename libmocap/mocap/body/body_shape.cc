#include "mocap/body/body_shape.h"

#include <charconv>
#include <cmath>
#include <cstddef>
#include <set>
#include <system_error>

namespace mocap {
namespace {

using ShapeField = BodyShapeField;

std::string KnownKeys() {
  std::string keys;
  for (const ShapeField& field : BodyShapeFields()) {
    if (!keys.empty()) keys += ", ";
    keys += field.name;
  }
  return keys;
}

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

std::string FormatNumber(double value) {
  char buffer[64];
  // Shortest text that reads back to the same double, independent of the locale.
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

Status CheckField(const ShapeField& field, double value) {
  if (!std::isfinite(value)) {
    return Status::Error(std::string("body shape: ") + field.name + " is not a finite number");
  }
  if (value < field.lower || value > field.upper) {
    return Status::Error(std::string("body shape: ") + field.name + "=" + FormatNumber(value) +
                         " is out of range [" + FormatNumber(field.lower) + ", " +
                         FormatNumber(field.upper) + "]");
  }
  return Status::Ok();
}

}  // namespace

Status BodyShape::Parse(const std::string& text, BodyShape* shape) {
  BodyShape parsed;
  std::set<std::string> seen;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string item = Trim(text.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) {
      if (comma == text.size()) break;  // a trailing comma or an empty text
      return Status::Error("body shape: empty item in '" + text + "'");
    }
    const size_t equals = item.find('=');
    if (equals == std::string::npos) {
      return Status::Error("body shape: '" + item + "' is not key=value");
    }
    const std::string key = Trim(item.substr(0, equals));
    const std::string value_text = Trim(item.substr(equals + 1));
    const ShapeField* field = nullptr;
    for (const ShapeField& candidate : BodyShapeFields()) {
      if (key == candidate.name) field = &candidate;
    }
    if (field == nullptr) {
      return Status::Error("body shape: unknown key '" + key + "' (known: " + KnownKeys() + ")");
    }
    if (!seen.insert(key).second) {
      return Status::Error("body shape: key '" + key + "' given twice");
    }
    double value = 0.0;
    const char* first = value_text.data();
    const char* last = first + value_text.size();
    const std::from_chars_result result = std::from_chars(first, last, value);
    if (value_text.empty() || result.ec != std::errc() || result.ptr != last) {
      return Status::Error("body shape: " + key + " has value '" + value_text +
                           "', which is not a number");
    }
    MOCAP_RETURN_IF_ERROR(CheckField(*field, value));
    parsed.*(field->member) = value;
  }
  *shape = parsed;
  return Status::Ok();
}

std::string BodyShape::ToString() const {
  std::string text;
  for (const ShapeField& field : BodyShapeFields()) {
    if (!text.empty()) text += ",";
    text += std::string(field.name) + "=" + FormatNumber(this->*(field.member));
  }
  return text;
}

Status BodyShape::Validate() const {
  for (const ShapeField& field : BodyShapeFields()) {
    MOCAP_RETURN_IF_ERROR(CheckField(field, this->*(field.member)));
  }
  return Status::Ok();
}

const std::vector<BodyShapeField>& BodyShapeFields() {
  // One table drives Parse, ToString and Validate, so they cannot disagree.
  static const std::vector<BodyShapeField> fields = {
      {"height", &BodyShape::height, 1.2, 2.2},
      {"shoulder_width", &BodyShape::shoulder_width, 0.75, 1.3},
      {"hip_width", &BodyShape::hip_width, 0.75, 1.35},
      {"arm_length", &BodyShape::arm_length, 0.8, 1.2},
      {"leg_length", &BodyShape::leg_length, 0.8, 1.2},
      {"torso_girth", &BodyShape::torso_girth, 0.75, 1.4},
      {"belly", &BodyShape::belly, 0.5, 2.0},
      {"arm_girth", &BodyShape::arm_girth, 0.7, 1.4},
      {"leg_girth", &BodyShape::leg_girth, 0.7, 1.4},
      {"head_size", &BodyShape::head_size, 0.8, 1.2},
  };
  return fields;
}

const BodyShapeField* FindBodyShapeField(const std::string& name) {
  for (const BodyShapeField& field : BodyShapeFields()) {
    if (name == field.name) return &field;
  }
  return nullptr;
}

}  // namespace mocap
