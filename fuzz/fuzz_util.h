#pragma once

// Shared by the libFuzzer harnesses (docs/fuzzing.md): scratch files for parsers that take a
// path, and the rule every error message must keep.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "mocap/core/status.h"

namespace mocap::fuzz {

// A folder of this process's own under $TMPDIR (or /tmp), removed at exit.
const std::string& ScratchDir();
// Writes the bytes to ScratchDir()/name (sub-folders are created) and returns the path.
std::string WriteScratchFile(const std::string& name, std::string_view bytes);

// Aborts (a finding) unless a failed status keeps the rule of docs/architecture.md: one printable
// line that names the file (`must_name` is a part of the message) and is short enough to read,
// whatever the input held. An ok status passes.
void CheckMessage(const Status& status, const std::string& must_name);

inline std::string_view Bytes(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace mocap::fuzz
