// mocap-view RESULT --out FILE.html [--truth SEQ|joints.csv] [--body BODY|none] [--rig RIG|none]
//            [--three three.module.min.js]
// Writes one self-contained HTML page to look at a tracking result in a browser, offline
// (docs/outputs.md, "Viewer"): the body and skeleton over time, play / scrub, the cameras, and
// per-joint error with --truth. three.js comes from the build's vendored copy
// (<prefix>/share/mocap/three.module.min.js beside bin/) unless --three or MOCAP_THREE_JS says.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "app_util.h"
#include "mocap/export/viewer.h"

namespace mocap {
namespace {

const char* const kTool = "mocap-view";
constexpr const char* kThreeFile = "three.module.min.js";

// The vendored three.js: MOCAP_THREE_JS, else share/mocap/ beside this tool's bin/ folder.
std::string DefaultThreeJs() {
  if (const char* env = std::getenv("MOCAP_THREE_JS")) return env;
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "";
  return (exe.parent_path().parent_path() / "share" / "mocap" / kThreeFile).string();
}

int Run(int argc, char** argv) {
  CLI::App app("Writes a self-contained HTML page that plays a tracking result.", kTool);
  std::string result_dir, out;
  ViewerOptions options;
  ShowDefaultsInHelp(app);
  app.add_option("RESULT", result_dir, "result folder of mocap-track")->required();
  app.add_option("--out", out, "the page to write (.html)")->required();
  app.add_option("--truth", options.truth, "sequence folder (truth/joints.csv) or a joints.csv");
  app.add_option("--body", options.body,
                 "body folder or builtin:default (default: the result's; none)");
  app.add_option("--rig", options.rig, "rig.yaml or sequence folder (default: the result's; none)");
  app.add_option("--three", options.three_js_path,
                 "three.module.min.js to embed (default: vendored)");
  app.add_option("--title", options.title, "page title (default: the result folder's name)");
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  const std::string extension = std::filesystem::path(out).extension().string();
  if (extension != ".html" && extension != ".htm") {
    return ReportUsageError(kTool, Status::Error("--out " + out + ": the page needs a .html name"));
  }
  if (options.three_js_path.empty()) {
    options.three_js_path = DefaultThreeJs();
    std::error_code error;
    if (!std::filesystem::exists(options.three_js_path, error)) {
      return ReportStatus(
          kTool, Status::NotFound(
                     std::string(kThreeFile) + " not found at " + options.three_js_path +
                     " (the build vendors it from npm; pass --three FILE or set MOCAP_THREE_JS)"));
    }
  }
  ViewerSummary summary;
  const Status status = WriteViewer(result_dir, out, options, &summary);
  if (!status.ok()) return ReportStatus(kTool, status);
  for (const std::string& warning : summary.warnings) {
    std::cerr << kTool << ": warning: " << warning << "\n";
  }
  std::cerr << kTool << ": " << out << ": " << summary.BriefReport() << "\n";
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
