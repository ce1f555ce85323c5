#include "app_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <glog/logging.h>

namespace mocap {

void InitTool(const char* argv0) {
  google::InitGoogleLogging(argv0);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_WARNING;
}

int ReportStatus(const std::string& tool, const Status& status) {
  if (status.ok()) return kExitOk;
  std::cerr << tool << ": " << status.message() << std::endl;
  return kExitBadInput;
}

bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    *exit_code = app.exit(e);
    return false;
  } catch (const CLI::CallForAllHelp& e) {
    *exit_code = app.exit(e);
    return false;
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    *exit_code = kExitBadUsage;
    return false;
  }
  return true;
}

ProgressLine::ProgressLine(std::string tool, std::string unit, int total)
    : tool_(std::move(tool)), unit_(std::move(unit)), total_(total), enabled_(isatty(2) != 0) {}

ProgressLine::~ProgressLine() {
  if (enabled_) std::fprintf(stderr, "\n");
}

void ProgressLine::Update(int done) {
  if (!enabled_) return;
  std::fprintf(stderr, "\r%s: %d/%d %s", tool_.c_str(), done, total_, unit_.c_str());
  std::fflush(stderr);
}

bool ParseFrameRange(const std::string& text, int* begin, int* end) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  auto parse = [](const std::string& part, int fallback, int* value) {
    if (part.empty()) {
      *value = fallback;
      return true;
    }
    if (part.find_first_not_of("0123456789") != std::string::npos || part.size() > 9) return false;
    *value = std::stoi(part);
    return true;
  };
  if (!parse(text.substr(0, colon), 0, begin) || !parse(text.substr(colon + 1), -1, end)) {
    return false;
  }
  return *end < 0 || *end > *begin;
}

std::string DefaultDetectorPath(const char* argv0) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (const char* path = std::getenv("MOCAP_DETECTOR"); path != nullptr && *path != '\0') {
    return path;
  }
  fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (error) exe = fs::absolute(argv0, error);
  if (!error) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "mocap" / kForestFileName;
    if (fs::is_regular_file(installed, error)) return installed.string();
  }
  const fs::path source = fs::path(MOCAP_SOURCE_DATA_DIR) / "detector" / kForestFileName;
  if (fs::is_regular_file(source, error)) return source.string();
  return "";
}

}  // namespace mocap
