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

int ReportUsageError(const std::string& tool, const Status& status) {
  if (status.ok()) return kExitOk;
  std::cerr << tool << ": " << status.message() << std::endl;
  return kExitBadUsage;
}

void ShowDefaultsInHelp(CLI::App& app) { app.option_defaults()->always_capture_default(); }

Status ParseIndexList(const std::string& text, std::vector<int>* indices) {
  indices->clear();
  if (text.empty()) return Status::Ok();
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    start = comma + 1;
    if (item.empty() || item.size() > 6 ||
        item.find_first_not_of("0123456789") != std::string::npos) {
      return Status::Error("expected distinct camera indices such as 0,1");
    }
    const int index = std::stoi(item);
    for (int other : *indices) {
      if (other == index) return Status::Error("camera " + item + " is listed twice");
    }
    indices->push_back(index);
  }
  return Status::Ok();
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

void ProgressLine::Finish(const std::string& text) {
  if (enabled_) std::fprintf(stderr, "\n");
  enabled_ = false;
  if (!text.empty()) std::fprintf(stderr, "%s: %s\n", tool_.c_str(), text.c_str());
}

void ProgressLine::Update(int done) {
  if (!enabled_) return;
  std::fprintf(stderr, "\r%s: %d/%d %s", tool_.c_str(), done, total_, unit_.c_str());
  std::fflush(stderr);
}

Status ParseFrameRange(const std::string& text, int* begin, int* end) {
  if (text.empty()) return Status::Ok();
  const size_t colon = text.find(':');
  const Status malformed = Status::Error("expected A:B with 0 <= A < B (either may be left out)");
  if (colon == std::string::npos) return malformed;
  auto parse = [](const std::string& part, int fallback, int* value) {
    if (part.empty()) {
      *value = fallback;
      return true;
    }
    if (part.find_first_not_of("0123456789") != std::string::npos || part.size() > 9) return false;
    *value = std::stoi(part);
    return true;
  };
  int first = 0, last = -1;
  if (!parse(text.substr(0, colon), 0, &first) || !parse(text.substr(colon + 1), -1, &last) ||
      (last >= 0 && last <= first)) {
    return malformed;
  }
  *begin = first;
  *end = last;
  return Status::Ok();
}

}  // namespace mocap
