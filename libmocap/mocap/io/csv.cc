#include "mocap/io/csv.h"

#include <charconv>
#include <cmath>
#include <unordered_set>

#include <glog/logging.h>

#include "mocap/core/text.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace {

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  return text;
}

// Splits one line into fields; false on an unterminated quote.
bool SplitLine(std::string_view line, std::vector<std::string>* fields) {
  fields->clear();
  size_t i = 0;
  while (true) {
    std::string field;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i < line.size() && line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field.push_back('"');
            i += 2;
          } else {
            ++i;
            closed = true;
            break;
          }
        } else {
          field.push_back(line[i++]);
        }
      }
      if (!closed) return false;
      while (i < line.size() && line[i] != ',') ++i;  // ignore anything after the closing quote
    } else {
      const size_t start = i;
      while (i < line.size() && line[i] != ',') ++i;
      field = std::string(Trim(line.substr(start, i - start)));
    }
    fields->push_back(std::move(field));
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return true;
}

}  // namespace

bool ParseDouble(std::string_view text, double* value) {
  text = Trim(text);
  if (text.empty()) return false;
  if (text.front() == '+') text.remove_prefix(1);
  double parsed = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (error != std::errc() || end != text.data() + text.size()) return false;
  if (!std::isfinite(parsed)) return false;
  *value = parsed;
  return true;
}

bool ParseInt64(std::string_view text, int64_t* value) {
  text = Trim(text);
  if (text.empty()) return false;
  if (text.front() == '+') text.remove_prefix(1);
  int64_t parsed = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (error != std::errc() || end != text.data() + text.size()) return false;
  *value = parsed;
  return true;
}

std::string FormatDouble(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  CHECK(error == std::errc());
  return std::string(buffer, end);
}

Status CsvReader::Open(const std::string& path) {
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  return OpenText(path, std::move(text));
}

Status CsvReader::OpenText(const std::string& name, std::string text) {
  path_ = name;
  text_ = std::move(text);
  // A UTF-8 byte order mark (spreadsheet programs write one) is not part of the first column name.
  position_ = text_.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  next_line_ = 1;
  line_ = 0;
  header_.clear();
  bool end = false;
  MOCAP_RETURN_IF_ERROR(Next(&end));
  if (end) return Status::Error(path_ + ": empty file (expected a header line)");
  header_ = fields_;
  std::unordered_set<std::string> seen;
  for (const std::string& name_in_header : header_) {
    if (name_in_header.empty()) return Error("empty column name in the header");
    if (!seen.insert(name_in_header).second) {
      return Error("duplicate column " + Excerpt(name_in_header) + " in the header");
    }
  }
  return Status::Ok();
}

int CsvReader::Column(const std::string& name) const {
  for (size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

Status CsvReader::RequireColumn(const std::string& name, int* column) const {
  *column = Column(name);
  if (*column < 0) {
    std::string header;
    for (const std::string& field : header_) header += (header.empty() ? "" : ",") + field;
    return Status::Error(path_ + ": missing column '" + name + "' (the header is " +
                         Excerpt(header, 60) + ")");
  }
  return Status::Ok();
}

Status CsvReader::Next(bool* end) {
  while (position_ < text_.size()) {
    size_t stop = text_.find('\n', position_);
    if (stop == std::string::npos) stop = text_.size();
    const std::string_view line(text_.data() + position_, stop - position_);
    position_ = stop + 1;
    line_ = next_line_++;
    if (Trim(line).empty()) continue;
    if (!SplitLine(line, &fields_)) return Error("unterminated quote");
    if (!header_.empty() && fields_.size() != header_.size()) {
      return Error("expected " + std::to_string(header_.size()) + " fields, found " +
                   std::to_string(fields_.size()));
    }
    *end = false;
    return Status::Ok();
  }
  *end = true;
  return Status::Ok();
}

const std::string& CsvReader::field(int column) const {
  CHECK_GE(column, 0);
  CHECK_LT(static_cast<size_t>(column), fields_.size());
  return fields_[column];
}

Status CsvReader::GetString(int column, std::string* value) const {
  *value = field(column);
  return Status::Ok();
}

Status CsvReader::GetDouble(int column, double* value) const {
  if (ParseDouble(field(column), value)) return Status::Ok();
  return ColumnError(column, "not a number " + Excerpt(field(column)));
}

Status CsvReader::GetInt(int column, int64_t* value) const {
  if (ParseInt64(field(column), value)) return Status::Ok();
  return ColumnError(column, "not an integer " + Excerpt(field(column)));
}

Status CsvReader::GetInt(int column, int* value) const {
  int64_t wide = 0;
  if (!ParseInt64(field(column), &wide) || wide < INT32_MIN || wide > INT32_MAX) {
    return ColumnError(column, "not an integer " + Excerpt(field(column)));
  }
  *value = static_cast<int>(wide);
  return Status::Ok();
}

Status CsvReader::Error(const std::string& message) const {
  return Status::Error(path_ + ":" + std::to_string(line_) + ": " + message);
}

Status CsvReader::ColumnError(int column, const std::string& message) const {
  const std::string name = column >= 0 && static_cast<size_t>(column) < header_.size()
                               ? Excerpt(header_[column])
                               : "'" + std::to_string(column) + "'";
  return Error("column " + name + ": " + message);
}

CsvWriter::CsvWriter(std::vector<std::string> header) : num_columns_(header.size()) {
  CHECK(!header.empty());
  for (const std::string& name : header) Add(name);
  EndRow();
  num_rows_ = 0;
}

CsvWriter& CsvWriter::Add(std::string_view value) {
  CHECK_LT(fields_in_row_, num_columns_) << "too many fields in a CSV row";
  if (fields_in_row_ > 0) contents_.push_back(',');
  const bool quote = value.find_first_of(",\"\n\r") != std::string_view::npos ||
                     (!value.empty() && (value.front() == ' ' || value.back() == ' '));
  if (quote) {
    CHECK(value.find_first_of("\n\r") == std::string_view::npos)
        << "CSV fields cannot hold line breaks";
    contents_.push_back('"');
    for (char c : value) {
      if (c == '"') contents_.push_back('"');
      contents_.push_back(c);
    }
    contents_.push_back('"');
  } else {
    contents_.append(value);
  }
  ++fields_in_row_;
  return *this;
}

CsvWriter& CsvWriter::Add(double value) { return Add(std::string_view(FormatDouble(value))); }

CsvWriter& CsvWriter::AddInteger(int64_t value) {
  return Add(std::string_view(std::to_string(value)));
}

void CsvWriter::EndRow() {
  CHECK_EQ(fields_in_row_, num_columns_) << "a CSV row needs one field per column";
  contents_.push_back('\n');
  fields_in_row_ = 0;
  ++num_rows_;
}

Status CsvWriter::Write(const std::string& path) const {
  CHECK_EQ(fields_in_row_, 0u) << "a CSV row is still open";
  return WriteFileAtomically(path, contents_);
}

}  // namespace mocap
