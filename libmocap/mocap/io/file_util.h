#pragma once

// Small file helpers shared by every writer: nothing is ever left half-written (issue 3).

#include <string>

#include "mocap/core/status.h"

namespace mocap {

// Writes `contents` to a temporary file in the same folder as `path` and renames it over `path`,
// so readers see either the old file or the complete new one. The folder must exist.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file. The error names the file ("x.csv: no such file").
Status ReadFile(const std::string& path, std::string* contents);

// Creates the folder and its parents when missing; an error when the path exists as a file.
Status EnsureDirectory(const std::string& path);

// Joins two path parts with one '/' (a plain string helper, no normalisation).
std::string JoinPath(const std::string& a, const std::string& b);

}  // namespace mocap
