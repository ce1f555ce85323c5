#include "fuzz_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <glog/logging.h>

#include "mocap/core/text.h"

namespace mocap::fuzz {

namespace fs = std::filesystem;

namespace {

// Longest acceptable message beyond the file names it holds: a few excerpts and a sentence.
constexpr size_t kMaxMessageChars = 400;

void RemoveScratch() {
  std::error_code ignored;
  fs::remove_all(ScratchDir(), ignored);
}

// Warnings (unknown keys, ...) would be printed for most inputs and slow the fuzzer down.
[[maybe_unused]] const bool kQuietLogging = [] {
  FLAGS_minloglevel = google::GLOG_ERROR;
  return true;
}();

}  // namespace

const std::string& ScratchDir() {
  // Never destroyed: RemoveScratch runs at exit, after the destructors of function statics.
  static const std::string* const dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path base = tmp != nullptr && *tmp != '\0' ? fs::path(tmp) : fs::path("/tmp");
    const fs::path path = base / ("mocap-fuzz-" + std::to_string(getpid()));
    fs::create_directories(path);
    std::atexit(RemoveScratch);
    return new std::string(path.string());
  }();
  return *dir;
}

std::string WriteScratchFile(const std::string& name, std::string_view bytes) {
  const fs::path path = fs::path(ScratchDir()) / name;
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path.string();
}

void CheckMessage(const Status& status, const std::string& must_name) {
  if (status.ok()) return;
  const std::string& message = status.message();
  const char* problem = nullptr;
  if (message.empty()) {
    problem = "empty message";
  } else if (!IsPrintableLine(message)) {
    problem = "not one printable line";
  } else if (message.find(must_name) == std::string::npos) {
    problem = "does not name the file";
  } else {
    // Every mention of the file's name is free; the rest must be short.
    size_t names = 0;
    for (size_t at = message.find(must_name); at != std::string::npos;
         at = message.find(must_name, at + 1)) {
      ++names;
    }
    if (message.size() > kMaxMessageChars + names * must_name.size()) problem = "too long";
  }
  if (problem == nullptr) return;
  std::fprintf(stderr, "fuzz: bad error message (%s), %zu bytes: %s\n", problem, message.size(),
               Excerpt(message, 600).c_str());
  std::abort();
}

}  // namespace mocap::fuzz
