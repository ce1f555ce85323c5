#pragma once

#include <limits>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/core/limits.h"
#include "mocap/core/status.h"

namespace mocap {

// Exit codes of every tool (DESIGN.md §7).
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;
constexpr int kExitBadUsage = 2;

// Validators for int options. CLI::NonNegativeNumber's message writes out the largest double
// ("not in range 0.000000 to 1797...", 300 digits; issue 15); these name the int range.
inline CLI::Range NonNegativeInt() { return CLI::Range(0, std::numeric_limits<int>::max()); }
inline CLI::Range PositiveInt() { return CLI::Range(1, std::numeric_limits<int>::max()); }
// 0 (all cores) to kMaxThreads.
inline CLI::Range ThreadCount() { return CLI::Range(0, kMaxThreads); }

// Sets up logging for a command-line tool (warnings and errors to stderr, no log files).
void InitTool(const char* argv0);

// Prints "<tool>: <message>" on one line to stderr and returns kExitBadInput, or returns kExitOk.
int ReportStatus(const std::string& tool, const Status& status);

// Parses the command line; on --help returns kExitOk through *exit_code, on bad usage prints
// CLI11's message and sets kExitBadUsage. Returns true when the tool should go on.
bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code);

// The shipped body-part forest of the pose detector (data/detector/ in the source tree,
// share/mocap/ when installed).
constexpr const char* kForestFileName = "parts.forest";
// $MOCAP_DETECTOR if set, else share/mocap/parts.forest beside the running executable's
// installation (../share/mocap from its bin/), else the source tree's data/detector copy; "" when
// none of them exists.
std::string DefaultDetectorPath(const char* argv0);

// "A:B" (frames A <= index < B; either side may be empty: *end = -1 for an open end). False on
// a malformed range.
bool ParseFrameRange(const std::string& text, int* begin, int* end);

// A progress line on a terminal ("tool: 120/300 frames"), nothing when stderr is not a terminal.
class ProgressLine {
 public:
  ProgressLine(std::string tool, std::string unit, int total);
  ~ProgressLine();
  void Update(int done);

 private:
  std::string tool_;
  std::string unit_;
  int total_;
  bool enabled_;
};

}  // namespace mocap
