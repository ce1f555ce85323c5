#pragma once

#include <cstdio>
#include <functional>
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

// "mocap-track 0.1.0 (libmocap 0.1.0, <git describe at configure time, or the build date>)".
std::string VersionText(const std::string& tool);

// Parses the command line; on --help and --version (added here to every tool: VersionText of
// the app's name on stdout) returns kExitOk through *exit_code, on bad usage prints CLI11's
// message and sets kExitBadUsage. Returns true when the tool should go on. Every option's
// default is shown in --help (captured here, before parsing).
bool ParseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code);

// Ctrl-C (SIGINT) or SIGTERM asks a live run to end well (its results written): after
// CatchInterrupt(), the first such signal turns Interrupted() true; a second one ends the process
// as usual.
void CatchInterrupt();
bool Interrupted();

// --quiet: no progress lines (errors and the run's brief report are still printed).
void AddQuietFlag(CLI::App& app, bool* quiet);

// "0,1" -> {0, 1}: distinct non-negative integers; "" leaves *indices empty.
Status ParseIndexList(const std::string& text, std::vector<int>* indices);

// A tool's output named by its option, e.g. {"--overlay", "/tmp/run/pictures"}.
struct NamedOutput {
  std::string option;
  std::string path;  // empty: not asked for
};

// The tool replaces `folder` whole when it ends (a staged folder with our marker), so no other
// output may be the folder, lie inside it (the staging would find a file it did not write, and
// the next run would refuse the folder), or contain it. Paths compare after making them absolute
// and resolving what exists of them. Errors name both options and paths.
Status CheckOutputsApart(const NamedOutput& folder, const std::vector<NamedOutput>& others);

// "A:B" (frames A <= index < B; either side may be empty: *end = -1 for an open end); "" leaves
// both as they are. Errors: a malformed range, B <= A, a bound beyond 10^9.
Status ParseFrameRange(const std::string& text, int* begin, int* end);

struct ProgressLineOptions {
  FILE* out = stderr;
  // -1: whether `out` is a terminal (isatty); 0 / 1 to say so (tests).
  int terminal = -1;
  bool quiet = false;  // nothing but Finish's text
  // Off a terminal: a plain line every interval_s seconds, and a stage's last line (or Finish's)
  // when at least min_interval_s passed since the previous line. On a terminal the line is
  // rewritten at most every redraw_s.
  double interval_s = 5.0;
  double min_interval_s = 1.0;
  double redraw_s = 0.1;
  // Seconds on any steady clock; empty = std::chrono::steady_clock.
  std::function<double()> clock;
};

// Progress of a long run on stderr: "tool: [stage: ]120/300 frames, 14.2 fps, ETA 0:13". On a
// terminal one line rewritten in place (\r); otherwise a plain line every few seconds and one
// at Finish, so a log shows how far a run got and how fast it went.
class ProgressLine {
 public:
  ProgressLine(std::string tool, std::string unit, int total, bool quiet = false);
  ProgressLine(std::string tool, std::string unit, int total, ProgressLineOptions options);
  ~ProgressLine();
  // Starts a new stage (its own count, rate and ETA): "refining rig pass 2" of `total` `unit`.
  void Stage(const std::string& name, const std::string& unit, int total);
  // Renames the stage, keeping its count, rate and ETA (steps of one run: "fusing the frames").
  void Label(const std::string& name) { stage_ = name; }
  // `done` of the stage's total (total <= 0: unknown, no ETA).
  void Update(int done);
  // Ends the stage's line before other output (on a terminal: its last count, then a newline;
  // off a terminal: its last count unless a line was printed less than min_interval_s ago).
  void EndStage();
  // A line of its own (e.g. where a running result can be followed), printed with the next
  // progress line (not at Finish); nothing when quiet.
  void Note(const std::string& text);
  // Ends the line (off a terminal: the final count and rate); then prints `text` (a run's brief
  // report, also when quiet) on its own line.
  void Finish(const std::string& text);

 private:
  double Now() const;
  std::string Text(bool final_line) const;
  void Print(bool final_line);

  std::string tool_;
  std::string unit_;
  std::string stage_;
  int total_;
  ProgressLineOptions options_;
  bool terminal_ = false;
  bool finished_ = false;
  bool stage_open_ = true;
  bool line_open_ = false;  // a \r line is on the terminal
  int done_ = 0;
  double start_ = 0.0;
  int first_update_done_ = -1;  // the stage's first update: -1 = none yet
  double first_update_time_ = 0.0;
  double last_print_ = -1e300;  // -inf: nothing printed yet
  size_t last_width_ = 0;
  std::string note_;
};

}  // namespace mocap
