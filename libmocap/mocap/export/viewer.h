#pragma once

// mocap-view's page (docs/outputs.md, "Viewer"): one self-contained HTML file showing a tracking
// result in a browser with no network: three.js (its three.module.min.js, vendored from npm into
// the build) and all data are inline. It draws the skinned body (when the result's body folder
// is available), the skeleton of the 15 joints, the floor, the cameras of the sequence's rig
// (summary.json's sequence path -> rig.yaml) and, with truth, the true skeleton and each joint's
// error; play / pause, a frame slider and mouse orbit / zoom.

#include <string>
#include <vector>

#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

// <meta name="generator" content="libmocap mocap-view">: what makes a page ours.
constexpr const char* kViewerGenerator = "libmocap mocap-view";

struct ViewerOptions {
  // three.module.min.js to embed (required; mocap-view finds the vendored copy).
  std::string three_js_path;
  // "" = the body summary.json names (shown when found and matching, else the skeleton alone);
  // "none" = skeleton only; anything else must load and match.
  std::string body;
  // A sequence folder with truth/joints.csv, or a joints.csv: per-joint errors.
  std::string truth;
  // "" = summary.json's sequence path; "none" = no cameras; else a rig.yaml or sequence folder.
  std::string rig;
  std::string title;  // "" = the result folder's name
};

struct ViewerSummary {
  int frames = 0;
  double fps = 0.0;
  int mesh_vertices = 0;  // 0: skeleton only
  int cameras = 0;
  int truth_frames = 0;  // frames with truth
  double mean_error_mm = 0.0;
  size_t page_bytes = 0;
  std::vector<std::string> warnings;  // what was left out and why
  std::string BriefReport() const;
};

// The page kind: a file whose head holds our generator meta tag.
OutputKind ViewerPageKind();

// Reads the result (and body, rig, truth), builds the page and writes it atomically to `out`.
Status WriteViewer(const std::string& result_dir, const std::string& out,
                   const ViewerOptions& options, ViewerSummary* summary);

}  // namespace mocap
