#pragma once

// A small CSV reader and writer with a header line (the frames.csv / joints.csv / poses.csv files
// of DESIGN.md §5). Typed getters reject NaN, infinities and garbage with one line naming the
// file, the line and the column: "joints.csv:12: column 'x': not a number 'abc'".
//
// Dialect: comma separated, first line is the header, fields may be double-quoted (a quote in a
// quoted field is doubled), no line breaks inside fields, blank lines are skipped, "\r\n" is
// accepted, surrounding spaces of a field are ignored.

#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "mocap/core/status.h"

namespace mocap {

class CsvReader {
 public:
  // Reads the whole file and parses its header. An empty file or a file without a header is an
  // error, as are duplicate or empty column names.
  Status Open(const std::string& path);
  // The same over text already in memory; `name` stands for the file name in messages.
  Status OpenText(const std::string& name, std::string text);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  // Index of a column, or -1 when the header does not have it.
  int Column(const std::string& name) const;
  // Like Column() but an error ("f.csv: missing column 'x'") when absent.
  Status RequireColumn(const std::string& name, int* column) const;

  // Advances to the next row; *end is true (and the status ok) after the last one. A row whose
  // number of fields differs from the header's is an error.
  Status Next(bool* end);

  // The current row (valid after Next() returned a row).
  int line() const { return line_; }  // 1-based line number in the file
  const std::string& field(int column) const;
  Status GetString(int column, std::string* value) const;
  Status GetDouble(int column, double* value) const;  // finite numbers only
  Status GetInt(int column, int64_t* value) const;    // decimal integers only
  Status GetInt(int column, int* value) const;

  // "file:line: message" for the current row.
  Status Error(const std::string& message) const;
  // "file:line: column 'name': message".
  Status ColumnError(int column, const std::string& message) const;

 private:
  std::string path_;
  std::string text_;
  size_t position_ = 0;
  int line_ = 0;
  int next_line_ = 1;
  std::vector<std::string> header_;
  std::vector<std::string> fields_;
};

class CsvWriter {
 public:
  explicit CsvWriter(std::vector<std::string> header);

  // Appends one field to the current row. Strings are quoted when they need it; doubles are
  // written in the shortest form that reads back to the same value.
  CsvWriter& Add(std::string_view value);
  CsvWriter& Add(const char* value) { return Add(std::string_view(value)); }
  CsvWriter& Add(const std::string& value) { return Add(std::string_view(value)); }
  CsvWriter& Add(double value);
  template <typename T, std::enable_if_t<std::is_integral_v<T>, int> = 0>
  CsvWriter& Add(T value) {
    return AddInteger(static_cast<int64_t>(value));
  }
  // Ends the row; CHECKs that it has as many fields as the header.
  void EndRow();

  int num_rows() const { return num_rows_; }
  const std::string& contents() const { return contents_; }
  // Writes the file atomically (temporary file + rename). CHECKs that no row is open.
  Status Write(const std::string& path) const;

 private:
  CsvWriter& AddInteger(int64_t value);

  size_t num_columns_;
  size_t fields_in_row_ = 0;
  int num_rows_ = 0;
  std::string contents_;
};

// Shortest decimal text that parses back to exactly `value` ("0.1", "1e-07", "nan" for NaN).
std::string FormatDouble(double value);
// Strict parsers: the whole text (after trimming spaces) must be a number; doubles must be finite.
bool ParseDouble(std::string_view text, double* value);
bool ParseInt64(std::string_view text, int64_t* value);

}  // namespace mocap
