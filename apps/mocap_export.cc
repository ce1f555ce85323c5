// mocap-export RESULT --format gltf|glb|c3d|trc|mot|bvh|csv --out FILE [--units m|cm|mm]
//              [--up y|z] [--body BODY] [--filter butterworth:HZ] [--angles]
// Writes a tracking result in a format other tools read (docs/outputs.md): parse -> check the
// output before any work -> export (export/exporter.h), which writes atomically.
#include <iostream>
#include <string>

#include "app_util.h"
#include "mocap/export/exporter.h"
#include "mocap/export/zero_lag_filter.h"

namespace mocap {
namespace {

const char* const kTool = "mocap-export";

int Run(int argc, char** argv) {
  CLI::App app("Exports a tracking result as glTF, C3D, TRC, MOT, BVH or CSV.", kTool);
  std::string result_dir, out, format_name, units, up = "y", filter;
  ExportOptions options;
  ShowDefaultsInHelp(app);
  app.add_option("RESULT", result_dir, "result folder of mocap-track")->required();
  app.add_option("--format", format_name, "gltf, glb, c3d, trc, mot, bvh or csv")
      ->required()
      ->check(CLI::IsMember({"gltf", "glb", "c3d", "trc", "mot", "bvh", "csv"}));
  app.add_option("--out", out, "file to write (with the format's extension)")->required();
  app.add_option("--units", units, "m, cm or mm (default: mm for c3d and trc, m otherwise)")
      ->check(CLI::IsMember({"m", "cm", "mm"}));
  app.add_option("--up", up, "y: the result's world (+Y up); z: +Z up (biomechanics)")
      ->check(CLI::IsMember({"y", "z"}));
  app.add_option("--body", options.body,
                 "body of glTF, BVH and angles (default: the one summary.json names)");
  app.add_option("--filter", filter, "zero-lag low-pass for the export, e.g. butterworth:6");
  app.add_flag("--angles", options.angles, "also write the joint angles to FILE.angles.csv");
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  ExportFormatFromName(format_name, &options.format);  // checked by CLI11
  options.units = units;
  options.up = up == "z" ? UpAxis::kZ : UpAxis::kY;
  Status usage = CheckExportExtension(out, options.format);
  if (usage.ok() && !filter.empty()) {
    usage = ParseFilterSpec(filter, &options.filter_cutoff_hz).WithContext("--filter " + filter);
  }
  if (usage.ok()) usage = options.Validate();
  if (!usage.ok()) return ReportUsageError(kTool, usage);

  Status status = CheckExportOutputs(out, options);  // a foreign or unwritable --out: no work
  ExportSummary summary;
  if (status.ok()) status = ExportResult(result_dir, out, options, &summary);
  if (!status.ok()) return ReportStatus(kTool, status);
  std::cerr << kTool << ": " << summary.BriefReport() << "\n";
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
