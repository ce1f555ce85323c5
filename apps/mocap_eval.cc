// mocap-eval --result RESULT --truth SEQ [--json FILE] [--align none|rigid] [--chart FILE.png]
//            [--frames A:B]
// Joint-position metrics of a tracking result against ground truth (DESIGN.md §6,
// docs/metrics.md): a table on stdout, optionally the JSON and the per-joint chart.
#include <iostream>
#include <string>

#include "app_util.h"
#include "mocap/eval/evaluate.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"

int main(int argc, char** argv) {
  using namespace mocap;
  InitTool(argv[0]);
  const std::string tool = "mocap-eval";
  CLI::App app("Compares a tracking result's joints with the ground truth of a sequence.", tool);
  std::string result_dir, truth, json_path, chart_path, align_name = "none", frames_text;
  app.add_option("--result", result_dir, "result folder (joints.csv, summary.json)")->required();
  app.add_option("--truth", truth, "sequence folder with truth/joints.csv, or a joints.csv")
      ->required();
  app.add_option("--json", json_path, "write the metrics as JSON to this file");
  app.add_option("--align", align_name, "none, or rigid: fit one rigid transform first")
      ->check(CLI::IsMember({"none", "rigid"}));
  app.add_option("--chart", chart_path, "write the per-joint error chart (PNG) to this file");
  app.add_option("--frames", frames_text, "evaluate only the frames A:B (A <= frame < B)");
  bool allow_other = false;
  app.add_flag("--allow-other-sequence", allow_other,
               "compare even when the result was tracked from another recording");
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  EvalOptions options;
  AlignFromName(align_name, &options.align);  // checked by CLI11
  if (!frames_text.empty() &&
      !ParseFrameRange(frames_text, &options.begin_frame, &options.end_frame).ok()) {
    std::cerr << tool << ": --frames " << frames_text << ": expected A:B with A < B\n";
    return kExitBadUsage;
  }
  options.allow_other_sequence = allow_other;
  // The outputs first: nothing is read while a foreign --json or --chart file is in the way.
  Status checked = json_path.empty() ? Status::Ok() : CheckOutput(json_path, EvalJsonKind());
  if (checked.ok() && !chart_path.empty()) checked = CheckOutput(chart_path, PngFileKind());
  if (!checked.ok()) return ReportStatus(tool, checked);
  EvalReport report;
  const Status status = EvaluateRun(result_dir, truth, options, &report);
  if (!status.ok()) return ReportStatus(tool, status);
  for (const std::string& warning : report.warnings)
    std::cerr << tool << ": warning: " << warning << "\n";
  std::cout << FormatEvalTable(report);
  if (!json_path.empty()) {
    const Status written = WriteEvalJson(json_path, report);
    if (!written.ok()) return ReportStatus(tool, written);
  }
  if (!chart_path.empty()) {
    const Status written = WriteErrorChart(report, chart_path);
    if (!written.ok()) return ReportStatus(tool, written);
  }
  return kExitOk;
}
