#include "app_util.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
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

namespace {

// Absolute, with the existing part resolved (symbolic links, "..") and no trailing separator.
std::filesystem::path ComparablePath(const std::string& path) {
  std::error_code error;
  std::filesystem::path result =
      std::filesystem::weakly_canonical(std::filesystem::absolute(path), error);
  if (error) result = std::filesystem::absolute(path).lexically_normal();
  if (!result.has_filename() && result.has_parent_path()) result = result.parent_path();
  return result;
}

// Whether `inner` is `outer` or lies below it.
bool SameOrInside(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

Status CheckOutputsApart(const NamedOutput& folder, const std::vector<NamedOutput>& others) {
  if (folder.path.empty()) return Status::Ok();
  const std::filesystem::path outer = ComparablePath(folder.path);
  for (const NamedOutput& other : others) {
    if (other.path.empty()) continue;
    const std::filesystem::path inner = ComparablePath(other.path);
    if (SameOrInside(inner, outer)) {
      return Status::Error(other.option + " " + other.path + " lies inside " + folder.option + " " +
                           folder.path +
                           ", which is replaced whole when the run ends: write it elsewhere");
    }
    if (SameOrInside(outer, inner)) {
      return Status::Error(folder.option + " " + folder.path + " lies inside " + other.option +
                           " " + other.path + ": write them side by side");
    }
  }
  return Status::Ok();
}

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

#ifndef MOCAP_VERSION
#define MOCAP_VERSION "unknown"
#endif
#ifndef MOCAP_BUILD_ID
#define MOCAP_BUILD_ID ""
#endif

std::string VersionText(const std::string& tool) {
  const std::string build_id = MOCAP_BUILD_ID;
  return tool + " " + MOCAP_VERSION + " (libmocap " + MOCAP_VERSION + ", " +
         (build_id.empty() ? std::string("built ") + __DATE__ : build_id) + ")";
}

namespace {

// The bound variables still hold their defaults before parsing: --help shows them (the same as
// ShowDefaultsInHelp, also for options added before it or without it).
void CaptureDefaults(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) option->capture_default_str();
  for (CLI::App* subcommand : app.get_subcommands([](CLI::App*) { return true; }))
    CaptureDefaults(*subcommand);
}

}  // namespace

namespace {
volatile std::sig_atomic_t interrupted = 0;

void OnInterrupt(int signal) {
  interrupted = 1;
  std::signal(signal, SIG_DFL);  // the second one is not caught
}
}  // namespace

void CatchInterrupt() {
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
}

bool Interrupted() { return interrupted != 0; }

void AddQuietFlag(CLI::App& app, bool* quiet) {
  app.add_flag("--quiet", *quiet, "no progress lines (errors and the final report still print)");
}

bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code) {
  app.set_version_flag("--version", VersionText(app.get_name()), "print the version and exit");
  CaptureDefaults(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    *exit_code = app.exit(e);
    return false;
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

ProgressLine::ProgressLine(std::string tool, std::string unit, int total, bool quiet)
    : ProgressLine(std::move(tool), std::move(unit), total, [quiet] {
        ProgressLineOptions options;
        options.quiet = quiet;
        return options;
      }()) {}

ProgressLine::ProgressLine(std::string tool, std::string unit, int total,
                           ProgressLineOptions options)
    : tool_(std::move(tool)), unit_(std::move(unit)), total_(total), options_(std::move(options)) {
  if (options_.out == nullptr) options_.out = stderr;
  terminal_ = options_.terminal < 0 ? isatty(fileno(options_.out)) != 0 : options_.terminal != 0;
  start_ = Now();
}

ProgressLine::~ProgressLine() {
  if (line_open_) std::fprintf(options_.out, "\n");
}

double ProgressLine::Now() const {
  if (options_.clock) return options_.clock();
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

// 75 -> "1:15", 3725 -> "1:02:05".
std::string Duration(double seconds) {
  const long total = std::lround(std::max(0.0, std::min(seconds, 1e8)));
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof(text), "%ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(text, sizeof(text), "%ld:%02ld", total / 60, total % 60);
  }
  return text;
}

}  // namespace

std::string ProgressLine::Text(bool final_line) const {
  std::string text = tool_ + ": ";
  if (!stage_.empty()) text += stage_ + ": ";
  text += std::to_string(done_);
  if (total_ > 0) text += "/" + std::to_string(total_);
  text += " " + unit_;
  // The rate from the stage's first update on (what came before it, e.g. learning the
  // backgrounds, is not the work counted); the time taken is the whole stage's.
  const double now = Now();
  const double span = now - first_update_time_;
  const bool has_rate = first_update_done_ >= 0 && done_ > first_update_done_ && span > 0.0;
  const double rate = has_rate ? (done_ - first_update_done_) / span : 0.0;
  if (has_rate) {
    char number[32];
    std::snprintf(number, sizeof(number), "%.1f", rate);
    text += ", " + std::string(number) + (unit_ == "frames" ? " fps" : " " + unit_ + "/s");
  }
  if (final_line && now > start_) {
    text += ", took " + Duration(now - start_);
  } else if (!final_line && has_rate && total_ > 0 && done_ < total_) {
    text += ", ETA " + Duration((total_ - done_) / rate);
  }
  return text;
}

void ProgressLine::Print(bool final_line) {
  const std::string text = Text(final_line);
  if (terminal_) {
    if (!note_.empty()) {
      std::fprintf(options_.out, "%s%s: %s\n", line_open_ ? "\n" : "", tool_.c_str(),
                   note_.c_str());
      line_open_ = false;
      last_width_ = 0;
    }
    // Spaces over the rest of a longer previous line.
    const size_t pad = last_width_ > text.size() ? last_width_ - text.size() : 0;
    std::fprintf(options_.out, "\r%s%*s", text.c_str(), static_cast<int>(pad), "");
    last_width_ = text.size();
    line_open_ = true;
  } else {
    if (!note_.empty()) std::fprintf(options_.out, "%s: %s\n", tool_.c_str(), note_.c_str());
    std::fprintf(options_.out, "%s\n", text.c_str());
  }
  note_.clear();
  std::fflush(options_.out);
  last_print_ = Now();
}

void ProgressLine::Update(int done) {
  if (options_.quiet || finished_) return;
  stage_open_ = true;
  done_ = done;
  const double now = Now();
  if (first_update_done_ < 0) {
    first_update_done_ = done;
    first_update_time_ = now;
  }
  if (terminal_) {
    if (now - last_print_ >= options_.redraw_s || (total_ > 0 && done >= total_)) Print(false);
  } else if (now - std::max(last_print_, start_) >= options_.interval_s) {
    Print(false);
  }
}

void ProgressLine::Note(const std::string& text) {
  if (options_.quiet || finished_) return;
  note_ = text;
  if (terminal_) Print(false);
}

void ProgressLine::EndStage() {
  if (options_.quiet || finished_ || !stage_open_) return;
  stage_open_ = false;
  if (done_ == 0 && !line_open_) return;  // nothing to say of it
  if (terminal_) {
    if (line_open_) {
      Print(true);
      std::fprintf(options_.out, "\n");
      std::fflush(options_.out);
    }
    line_open_ = false;
    last_width_ = 0;
  } else if (Now() - last_print_ >= options_.min_interval_s) {
    Print(true);
  }
}

void ProgressLine::Stage(const std::string& name, const std::string& unit, int total) {
  if (finished_) return;
  EndStage();
  stage_open_ = true;
  stage_ = name;
  unit_ = unit;
  total_ = total;
  done_ = 0;
  first_update_done_ = -1;
  start_ = Now();
}

void ProgressLine::Finish(const std::string& text) {
  if (finished_) return;
  note_.clear();  // of the running run (e.g. a staged folder that is gone by now)
  if (!options_.quiet && stage_open_) {
    if (terminal_) {
      EndStage();
    } else {
      Print(true);  // the run's last count and rate, whatever the interval
    }
  }
  finished_ = true;
  if (!text.empty()) {
    std::fprintf(options_.out, "%s: %s\n", tool_.c_str(), text.c_str());
    std::fflush(options_.out);
  }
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
