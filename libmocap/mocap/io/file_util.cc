#include "mocap/io/file_util.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mocap {

namespace fs = std::filesystem;

namespace {

// A name unique within the process and across processes (pid), hidden so that folder listings
// never show a temporary as a frame.
std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const std::string name = "." + target.filename().string() + ".tmp" +
                           std::to_string(static_cast<long>(getpid())) + "_" +
                           std::to_string(counter.fetch_add(1));
  return (target.parent_path() / name).string();
}

}  // namespace

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string temporary = TemporaryPathFor(path);
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) {
    return Status::Error(path + ": cannot write (" + std::strerror(errno) + ")");
  }
  const size_t written =
      contents.empty() ? 0 : std::fwrite(contents.data(), 1, contents.size(), file);
  const bool flushed = std::fflush(file) == 0;
  const bool closed = std::fclose(file) == 0;
  if (written != contents.size() || !flushed || !closed) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    return Status::Error(path + ": write failed (" + reason + ")");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    return Status::Error(path + ": cannot replace (" + reason + ")");
  }
  return Status::Ok();
}

Status ReadFile(const std::string& path, std::string* contents) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (!fs::exists(status)) return Status::Error(path + ": no such file");
  if (fs::is_directory(status)) return Status::Error(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return Status::Error(path + ": read failed");
  *contents = std::move(buffer).str();
  return Status::Ok();
}

Status EnsureDirectory(const std::string& path) {
  std::error_code error;
  if (fs::is_directory(path, error)) return Status::Ok();
  if (fs::exists(path, error)) return Status::Error(path + ": exists and is not a folder");
  fs::create_directories(path, error);
  if (error) return Status::Error(path + ": cannot create folder (" + error.message() + ")");
  return Status::Ok();
}

std::string JoinPath(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  if (a.back() == '/') return a + b;
  return a + "/" + b;
}

}  // namespace mocap
