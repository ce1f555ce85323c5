#pragma once

#include <limits>
#include <string>
#include <vector>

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

// Prints "<tool>: <message>" on one line to stderr and returns kExitBadUsage: for options that
// parse but do not make sense (checked before any work).
int ReportUsageError(const std::string& tool, const Status& status);

// --help shows every option's default (call before adding the options).
void ShowDefaultsInHelp(CLI::App& app);

// Parses the command line; on --help returns kExitOk through *exit_code, on bad usage prints
// CLI11's message and sets kExitBadUsage. Returns true when the tool should go on.
bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code);

// "0,1" -> {0, 1}: distinct non-negative integers; "" leaves *indices empty.
Status ParseIndexList(const std::string& text, std::vector<int>* indices);

// "A:B" (frames A <= index < B; either side may be empty: *end = -1 for an open end); "" leaves
// both as they are. Errors: a malformed range, B <= A, a bound beyond 10^9.
Status ParseFrameRange(const std::string& text, int* begin, int* end);

// A progress line on a terminal ("tool: 120/300 frames"), nothing when stderr is not a terminal.
class ProgressLine {
 public:
  ProgressLine(std::string tool, std::string unit, int total);
  ~ProgressLine();
  void Update(int done);
  // Ends the line; then prints `text` (a run's brief report) on its own line to stderr.
  void Finish(const std::string& text);

 private:
  std::string tool_;
  std::string unit_;
  int total_;
  bool enabled_;
};

}  // namespace mocap
