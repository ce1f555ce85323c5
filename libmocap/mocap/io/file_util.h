#pragma once

// Small file helpers shared by every writer: nothing is ever left half-written (issue 3).

#include <cstdint>
#include <string>

#include "mocap/core/status.h"

namespace mocap {

// Writes `contents` to a temporary file in the same folder as `path` and renames it over `path`,
// so readers see either the old file or the complete new one. The folder must exist. `durable`
// also flushes the file to disk before the rename (for a file replaced in place; files inside a
// folder that is swapped in as a whole are flushed together by ReplaceFolderAtomically).
Status WriteFileAtomically(const std::string& path, const std::string& contents,
                           bool durable = false);

// A fresh hidden name beside `path` for a temporary: ".NAME.mocap-tmp.PID.N" (unique within the
// process and across processes; RemoveStaleTemporaries in atomic_output.h knows the pattern).
std::string TemporarySibling(const std::string& path);
// The part of that pattern after the name: ".mocap-tmp.".
const char* TemporarySuffixMarker();

// Reads a whole file. The error names the file ("x.csv: no such file").
Status ReadFile(const std::string& path, std::string* contents);

// Creates the folder and its parents when missing; an error when the path exists as a file.
Status EnsureDirectory(const std::string& path);

// 64-bit FNV-1a of `data`, continuing from `seed` (chain calls to hash several pieces), and its
// 16-digit lower-case hex form. An identity check, not a cryptographic hash.
uint64_t Fnv1a64(const std::string& data, uint64_t seed = 14695981039346656037ull);
std::string HexDigits(uint64_t value);

// Joins two path parts with one '/' (a plain string helper, no normalisation).
std::string JoinPath(const std::string& a, const std::string& b);

}  // namespace mocap
