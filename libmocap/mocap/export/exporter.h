#pragma once

// mocap-export's library side (docs/outputs.md): a result folder to one of the formats people
// take a capture into: glTF / GLB (skinned body and animation), C3D, TRC and MOT (OpenSim), BVH
// and CSV, in chosen units and up axis, optionally smoothed, optionally with the joint angles as
// CSV beside it. Every file is written atomically and only ever replaces a file of the same
// kind that we wrote (a marker inside it, see ExportFileKind).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"
#include "mocap/io/result_io.h"

namespace mocap {

enum class ExportFormat { kGltf, kGlb, kC3d, kTrc, kMot, kBvh, kCsv };
// "gltf", "glb", "c3d", "trc", "mot", "bvh", "csv".
const char* ExportFormatName(ExportFormat format);
bool ExportFormatFromName(const std::string& name, ExportFormat* format);

// y: our world (+Y up, right-handed). z: +Z up, right-handed, as biomechanics tools expect:
// (x, y, z) -> (z, x, y), so our forward (+Z) becomes +X, our left (+X) +Y and up +Z.
enum class UpAxis { kY, kZ };

struct ExportOptions {
  ExportFormat format = ExportFormat::kCsv;
  // "m", "cm" or "mm"; empty = the format's default (mm for C3D and TRC, m otherwise).
  std::string units;
  UpAxis up = UpAxis::kY;
  // The body for glTF, BVH and the angles: "builtin:default" or a body folder; empty = the one
  // the result names (summary.json "body").
  std::string body;
  // Zero-lag Butterworth cut-off in Hz (export/zero_lag_filter.h); 0 = no smoothing.
  double filter_cutoff_hz = 0.0;
  // Also write the joint angles as CSV to AnglesCsvPath(out).
  bool angles = false;

  // Usage problems: glTF is metres and +Y up by definition, BVH is +Y up; units m / cm / mm; a
  // negative cut-off. (A cut-off above half the frame rate is found once the result is read.)
  Status Validate() const;
  std::string EffectiveUnits() const;
  bool NeedsBody() const;
};

// Per format: the OutputKind whose is_ours recognises a file we wrote (glTF / GLB:
// asset.generator "libmocap ..."; C3D: MANUFACTURER:COMPANY "libmocap"; TRC: "libmocap
// mocap-export" as line 1's fifth field; MOT: a "generator=libmocap mocap-export" header line;
// BVH: our skeleton's joint names; CSV: a first line "# libmocap mocap-export ...").
OutputKind ExportFileKind(ExportFormat format);
// The .bin beside a .gltf: ours when the .gltf of the same stem is ours and refers to it.
OutputKind GltfBinKind(const std::string& gltf_path);
OutputKind AnglesCsvKind();

// "walk.c3d" -> "walk.angles.csv"; "walk.gltf" -> "walk.bin" for BinPath.
std::string AnglesCsvPath(const std::string& out);
std::string GltfBinPath(const std::string& out);
// Every file an export to `out` writes, in writing order (the main file last).
std::vector<std::string> ExportOutputPaths(const std::string& out, const ExportOptions& options);

// Usage: --out ends in the format's extension (".gltf", ".glb", ".c3d", ... any case).
Status CheckExportExtension(const std::string& out, ExportFormat format);
// Before the work: every output path is absent or ours (its kind's marker) and writable.
Status CheckExportOutputs(const std::string& out, const ExportOptions& options);

struct ExportSummary {
  int frames = 0;                    // tracked frames exported
  double fps = 0.0;                  // frame rate found in the result
  std::vector<std::string> written;  // the files
  std::string body;                  // the body used ("" when none was needed)
  std::string BriefReport() const;
};

// The frame rate of a result's joints: 1 / the median time step per frame number, snapped to
// an integer within 0.1 %; 30 for a single frame. Errors: times that disagree with it by more
// than a quarter frame.
Status ResultFrameRate(const std::vector<int>& frames, const std::vector<double>& times,
                       double* fps);

// The body a result was tracked with and its poses: `spec` ("builtin:default" or a body folder;
// empty = summary.json's "body", which names a folder as mocap-track was given it, so a relative
// one not found from here is also tried beside the result folder) is loaded, poses.csv is read
// as its 36 DoFs per tracked frame (root rotation kept continuous), and the body must be the
// result's: its sites at the first pose within 1 cm of the first frame's joints. *resolved gets
// the spec as used.
Status LoadResultBody(const std::string& result_dir, const ResultFolder& result,
                      const std::string& spec, BodyModel* body, std::vector<BodyPose>* poses,
                      std::string* resolved);

// Our world point in the export's units and axes.
Eigen::Vector3d ExportPoint(const Eigen::Vector3d& world_metres, const ExportOptions& options);

// Reads the result folder, converts and writes. Errors name the file and the problem.
Status ExportResult(const std::string& result_dir, const std::string& out,
                    const ExportOptions& options, ExportSummary* summary);

}  // namespace mocap
