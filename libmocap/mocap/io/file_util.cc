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

const char* TemporarySuffixMarker() { return ".mocap-tmp."; }

std::string TemporarySibling(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const std::string name = "." + target.filename().string() + TemporarySuffixMarker() +
                           std::to_string(static_cast<long>(getpid())) + "." +
                           std::to_string(counter.fetch_add(1));
  return (target.parent_path() / name).string();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents, bool durable) {
  const std::string temporary = TemporarySibling(path);
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) {
    return Status::Error(path + ": cannot write (" + std::strerror(errno) + ")");
  }
  const size_t written =
      contents.empty() ? 0 : std::fwrite(contents.data(), 1, contents.size(), file);
  const bool flushed = std::fflush(file) == 0 && (!durable || fsync(fileno(file)) == 0);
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

uint64_t Fnv1a64(const std::string& data, uint64_t seed) {
  uint64_t hash = seed;
  for (unsigned char byte : data) {
    hash ^= byte;
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string HexDigits(uint64_t value) {
  char buffer[17];
  std::snprintf(buffer, sizeof(buffer), "%016llx", static_cast<unsigned long long>(value));
  return buffer;
}

std::string JoinPath(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  if (a.back() == '/') return a + b;
  return a + "/" + b;
}

}  // namespace mocap
