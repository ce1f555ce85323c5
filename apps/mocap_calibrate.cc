// mocap-calibrate SEQ --out RIG.yaml [--reference cam0] [--frames A:B]
//                 [--joints cam0=FILE.csv,cam1=FILE.csv] [--body BODY] [--detector FOREST]
//                 [--check FILE.png]
// Checkerboard-free calibration (DESIGN.md §1.1, docs/calibration.md): every camera registered to
// the reference from the person's joints (RANSAC absolute orientation), refined by ICP on the
// depth clouds, the world frame from the reference's floor and the person's hips. The joints
// are the given files, or else each camera tracked alone by the library's own tracker.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/calibration/camera_joints.h"
#include "mocap/calibration/rig_calibration.h"
#include "mocap/detection/part_forest.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/detection/shipped_forest.h"
#include "mocap/geometry/depth_cloud.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"
#include "mocap/sensor/frame_source.h"

namespace mocap {
namespace {

const char* const kTool = "mocap-calibrate";

// "cam0=a.csv,cam1=b.csv" -> per rig camera the file ("" = none). Errors name the item.
Status ParseJointFiles(const std::string& text, const CameraRig& rig,
                       std::vector<std::string>* files) {
  files->assign(rig.cameras.size(), "");
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const size_t equals = item.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == item.size()) {
      return Status::Error("--joints " + item + ": expected CAMERA=FILE.csv");
    }
    const std::string name = item.substr(0, equals);
    const int camera = rig.FindCamera(name);
    if (camera < 0)
      return Status::Error("--joints " + item + ": no camera " + name + " in the rig");
    if (!(*files)[camera].empty()) return Status::Error("--joints: camera " + name + " twice");
    (*files)[camera] = item.substr(equals + 1);
  }
  for (size_t c = 0; c < files->size(); ++c) {
    if ((*files)[c].empty()) {
      return Status::Error("--joints: no joints file for camera " + rig.cameras[c].camera.name);
    }
  }
  return Status::Ok();
}

// A plan view (looking down -Y) of every camera's depth cloud of one frame in the calibrated
// world, one colour per camera, like the paper's Fig. 3: where the rig is right the floor's
// objects, the walls and the person coincide.
Status WriteCheckPicture(const SequenceReader& reader, const CameraRig& rig, int frame,
                         const std::string& path) {
  constexpr int kSize = 800;
  constexpr double kMetresAcross = 8.0;
  static const Rgb8 kColours[] = {{230, 60, 50}, {40, 120, 230}, {40, 190, 70}, {220, 170, 30}};
  ColorImage image(kSize, kSize, Rgb8{20, 20, 20});
  DepthImage depth_mm;
  FloatImage depth;
  Eigen::Matrix3Xd points, normals;
  DepthCloudOptions cloud;
  cloud.stride = 2;
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    MOCAP_RETURN_IF_ERROR(reader.ReadDepth(c, frame, &depth_mm));
    depth.Resize(depth_mm.width(), depth_mm.height());
    for (size_t i = 0; i < depth_mm.size(); ++i) depth.data()[i] = 0.001f * depth_mm.data()[i];
    MOCAP_RETURN_IF_ERROR(
        DepthCloud(depth, rig.cameras[c].camera.intrinsics, cloud, &points, &normals));
    const Eigen::Isometry3d& world_from_camera = rig.cameras[c].camera.world_from_camera;
    for (int i = 0; i < points.cols(); ++i) {
      const Eigen::Vector3d p = world_from_camera * points.col(i);
      if (p.y() < 0.05) continue;  // the floor would cover everything
      const int u = static_cast<int>(std::lround((p.x() / kMetresAcross + 0.5) * kSize));
      const int v = static_cast<int>(std::lround((p.z() / kMetresAcross + 0.5) * kSize));
      if (u < 0 || v < 0 || u >= kSize || v >= kSize) continue;
      image(u, v) = kColours[c % 4];
    }
    // The camera's centre as a 7 x 7 square.
    const Eigen::Vector3d centre = world_from_camera.translation();
    const int cu = static_cast<int>(std::lround((centre.x() / kMetresAcross + 0.5) * kSize));
    const int cv = static_cast<int>(std::lround((centre.z() / kMetresAcross + 0.5) * kSize));
    for (int dv = -3; dv <= 3; ++dv) {
      for (int du = -3; du <= 3; ++du) {
        if (image.Contains(cu + du, cv + dv)) image(cu + du, cv + dv) = Rgb8{255, 255, 255};
      }
    }
  }
  return ReplaceColorPng(path, image);
}

int Run(int argc, char** argv) {
  CLI::App app(
      "Calibrates a rig from a sequence of a person moving: joints, then ICP, then the floor.",
      kTool);
  std::string seq, out, reference_name, frames_text, joints_text, check_path;
  app.add_option("SEQ", seq, "sequence folder (rig.yaml needs only intrinsics)")->required();
  app.add_option("--out", out, "rig.yaml to write")->required();
  app.add_option("--reference", reference_name, "camera that anchors the others (default first)");
  app.add_option("--frames", frames_text, "frame range A:B (A <= frame < B)");
  app.add_option("--joints", joints_text,
                 "per-camera joints in that camera's frame: cam0=FILE.csv,cam1=FILE.csv "
                 "(docs/calibration.md)");
  std::string body_spec = "builtin:default";
  app.add_option("--body", body_spec,
                 "the subject's body (builtin:default or a body folder, e.g. from mocap-scan) for "
                 "tracking each camera alone and the refinement by tracking; default the "
                 "template");
  std::string detector_path;
  app.add_option("--detector", detector_path,
                 "body-part forest for tracking each camera alone when --joints is not given "
                 "(default: the shipped one)");
  int icp_frames = RigCalibrationOptions().icp_frames;
  app.add_option("--icp-frames", icp_frames,
                 "frames for the ICP stage (0 skips it: cameras that share little static scene)")
      ->check(NonNegativeInt());
  int refine_passes = RigRefinementOptions().passes;
  app.add_option("--refine-passes", refine_passes,
                 "at most this many passes of the refinement by tracking both cameras, fewer "
                 "once converged (0 skips it)")
      ->check(NonNegativeInt());
  app.add_option("--check", check_path, "write a plan view of both clouds (PNG) to this file");
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  RigCalibrationOptions options;
  options.icp_frames = icp_frames;
  if (!frames_text.empty() &&
      !ParseFrameRange(frames_text, &options.begin_frame, &options.end_frame).ok()) {
    std::cerr << kTool << ": --frames " << frames_text << ": expected A:B with A < B\n";
    return kExitBadUsage;
  }
  // --joints CAMERA=FILE,...: the form is usage; which cameras exist is the rig's to say.
  for (size_t start = 0; !joints_text.empty() && start <= joints_text.size();) {
    const size_t comma = std::min(joints_text.find(',', start), joints_text.size());
    const std::string item = joints_text.substr(start, comma - start);
    const size_t equals = item.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == item.size()) {
      return ReportUsageError(kTool,
                              Status::Error("--joints " + item + ": expected CAMERA=FILE.csv"));
    }
    start = comma + 1;
  }
  // The outputs first: a foreign --out or --check file is refused before any work.
  Status status = CheckOutput(out, RigFileKind(kTool));
  if (status.ok() && !check_path.empty()) status = CheckOutput(check_path, PngFileKind());
  if (!status.ok()) return ReportStatus(kTool, status);
  SequenceReaderOptions reader_options;
  reader_options.require_extrinsics = false;
  reader_options.default_intrinsics = true;  // with a warning (rig_io.h)
  SequenceFrameSourceOptions source_options;
  source_options.begin_frame = options.begin_frame;
  source_options.end_frame = options.end_frame;
  source_options.read_color = false;
  SequenceFrameSource source;
  status = source.Open(seq, source_options, reader_options);
  if (!status.ok()) return ReportStatus(kTool, status);
  const SequenceReader& reader = source.reader();
  const CameraRig& rig = reader.rig();
  if (!reference_name.empty()) {
    options.reference = rig.FindCamera(reference_name);
    if (options.reference < 0) {
      return ReportStatus(kTool, Status::Error("--reference: no camera " + reference_name + " in " +
                                               JoinPath(seq, "rig.yaml")));
    }
  }
  // The shipped (or --detector) forest and the body (the template, or the subject's with
  // --body): for tracking each camera alone (without --joints) and for the refinement by
  // tracking both. Without a forest and with --joints the refinement is skipped. With the
  // template on a subject of another build, the refinement often tracks no frame without
  // failure (docs/calibration.md, section 8); the subject's scanned body fixes that.
  if (detector_path.empty()) detector_path = FindShippedForest();
  if (detector_path.empty() && joints_text.empty()) {
    return ReportStatus(kTool, Status::Error("no --joints and no detector forest found (looked "
                                             "for $MOCAP_DETECTOR and share/mocap/" +
                                             std::string(kShippedForestFileName) +
                                             "); pass --joints or --detector FILE"));
  }
  PartForest forest;
  BodyModel body;
  std::unique_ptr<PoseDetector> detector;
  status = LoadBody(body_spec, "", &body);
  if (!status.ok()) return ReportStatus(kTool, status);
  if (!detector_path.empty()) {
    status = forest.Read(detector_path);
    if (!status.ok()) return ReportStatus(kTool, status);
    detector = std::make_unique<PoseDetector>(&forest, &body);
  }

  // One line per stage on stderr (the stage's name, frames, rate, ETA); the reports on stdout.
  ProgressLine progress(kTool, "frames", 0, quiet);
  std::vector<JointTrack> joints(rig.cameras.size());
  std::vector<std::string> weak_stages;  // printed at the end, one line each
  // Each camera's floor in its own frame from tracking it alone (unknown with --joints: then
  // CalibrateRig fits them itself for the free-space check).
  std::vector<Plane> floors;
  if (!joints_text.empty()) {
    std::vector<std::string> files;
    status = ParseJointFiles(joints_text, rig, &files);
    if (!status.ok()) return ReportStatus(kTool, status);
    for (size_t c = 0; c < files.size(); ++c) {
      status = ReadJointsCsv(files[c], &joints[c]);
      if (!status.ok()) return ReportStatus(kTool, status);
    }
  } else {
    // Each camera tracked alone (template body, automatic initialisation) in its own floor's
    // world; both cameras share the template's proportions, so their joints agree up to the
    // tracking error.
    CameraJointsOptions joint_options;
    joint_options.progress = [&](int done, int /*total*/) { progress.Update(done); };
    for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
      CameraJointsSummary summary;
      progress.Stage("tracking " + rig.cameras[c].camera.name + " alone", "frames",
                     source.num_frames());
      status =
          TrackCameraJoints(&source, c, body, detector.get(), joint_options, &joints[c], &summary);
      if (!status.ok()) return ReportStatus(kTool, status);
      progress.EndStage();
      floors.push_back(summary.floor_in_camera);
      std::cout << rig.cameras[c].camera.name << ": tracked alone, joints in "
                << joints[c].num_frames() << " of " << summary.frames_tracked << " frames ("
                << summary.reinitialised << " detections)\n";
      if (!summary.floor_fallback.empty()) {
        weak_stages.push_back(rig.cameras[c].camera.name +
                              ": tracked alone: too little floor in the learned background (" +
                              summary.floor_fallback + ")");
      }
    }
  }

  CameraRig calibrated;
  RigCalibrationReport report;
  const int num_cameras = static_cast<int>(rig.cameras.size());
  progress.Stage("registering cameras (joints, ICP, floor)", "cameras", num_cameras);
  progress.Update(0);
  status = CalibrateRig(reader, joints, options, &calibrated, &report, floors);
  if (!status.ok()) return ReportStatus(kTool, status);
  weak_stages.insert(weak_stages.end(), report.weak_stages.begin(), report.weak_stages.end());
  report.weak_stages.clear();  // printed with the others below
  progress.Update(num_cameras);
  progress.EndStage();
  std::cout << report.Text();
  // Last stage: both cameras tracked together with the calibrated rig; the tracker's per-frame
  // camera corrections, averaged, go into the rig (docs/calibration.md).
  if (detector == nullptr) {
    std::cout << "refinement by tracking: skipped (no detector forest)\n";
    weak_stages.push_back("refinement by tracking: skipped (no detector forest)");
  } else {
    RigRefinementOptions refine;
    refine.passes = refine_passes;
    int pass_shown = -1;
    refine.progress = [&](int pass, int done, int /*total*/) {
      if (pass != pass_shown) {
        progress.Stage("refining rig pass " + std::to_string(pass + 1), "frames",
                       source.num_frames());
        pass_shown = pass;
      }
      progress.Update(done);
    };
    RigRefinementSummary refined;
    const CameraRig before_refinement = calibrated;
    status = RefineRigByTracking(&source, body, detector.get(), refine, &calibrated, &refined);
    progress.EndStage();
    if (status.code() == StatusCode::kNotFound) {
      // A weak stage, not a failed calibration: the rig of the stages before (and of the passes
      // that found frames) stands.
      std::cout << "refinement by tracking: weak, stopped (" << status.message()
                << "); the rig keeps the earlier stages' calibration\n";
      weak_stages.push_back("refinement by tracking: stopped (" + status.message() + ")");
      if (!refined.passes.empty() && refined.passes.back().frames_used == 0)
        refined.passes.pop_back();
    } else if (!status.ok()) {
      return ReportStatus(kTool, status);
    }
    for (size_t pass = 0; pass < refined.passes.size(); ++pass) {
      const RigRefinementPass& done = refined.passes[pass];
      std::cout << "refinement by tracking, pass " << pass + 1 << ": " << done.frames_used
                << " frames";
      for (size_t c = 1; c < calibrated.cameras.size(); ++c) {
        std::cout << "; " << calibrated.cameras[c].camera.name << " moved by "
                  << done.correction_deg[c] << " deg, " << 1000 * done.correction_m[c] << " mm";
      }
      std::cout << "\n";
    }
    if (refine_passes > 0 && status.ok()) {
      if (refined.converged) {
        std::cout << "refinement by tracking: converged after " << refined.passes.size()
                  << " passes (the last moved every camera by < " << refine.converged_deg
                  << " deg, " << 1000 * refine.converged_m << " mm)\n";
      } else {
        std::cout << "refinement by tracking: not converged after " << refined.passes.size()
                  << " passes\n";
        weak_stages.push_back("refinement by tracking: not converged after " +
                              std::to_string(refined.passes.size()) +
                              " passes (the last still moved the rig)");
      }
    }
    // The refined rig checked against the depth like the earlier stages' (docs/calibration.md,
    // section 8): with the template body on a subject of another build the refinement can walk a
    // good rig away, and then the rig before it is kept.
    if (!refined.passes.empty() && (status.ok() || status.code() == StatusCode::kNotFound)) {
      // The rig before it was scored by CalibrateRig's own check (result_free_space: the same
      // floors, frames and person centres).
      std::vector<FreeSpaceScore> after;
      status = ScoreRigByFreeSpace(reader, joints, calibrated, options, &after, floors);
      if (!status.ok()) return ReportStatus(kTool, status);
      std::vector<double> costs_before, costs_after;
      std::ostringstream costs;
      costs.precision(3);
      for (size_t c = 0; c < after.size(); ++c) {
        const FreeSpaceScore& before = report.cameras[c].result_free_space;
        if (before.tested == 0 || after[c].tested == 0) continue;
        costs_before.push_back(FreeSpaceCost(before));
        costs_after.push_back(FreeSpaceCost(after[c]));
        costs << (costs.tellp() > 0 ? ", " : "") << calibrated.cameras[c].camera.name << " "
              << costs_before.back() << " -> " << costs_after.back();
      }
      // A refinement that did not converge is kept only where the depth agrees better.
      const bool keep_before =
          RefinedRigIsRefused(costs_before, costs_after, status.ok() && refined.converged, options);
      if (costs.tellp() > 0) {
        std::cout << "free-space check of the refined rig: cost " << costs.str()
                  << (keep_before ? "; not used, the rig before the refinement stands" : "")
                  << "\n";
      }
      if (keep_before) {
        calibrated = before_refinement;
        weak_stages.push_back(
            "refinement by tracking: its rig contradicts the depth (free-space "
            "cost " +
            costs.str() + "); the rig before it is kept");
      }
    }
  }
  for (const std::string& weak : weak_stages) std::cout << "weak stage: " << weak << "\n";
  if (!check_path.empty()) {
    status = WriteCheckPicture(reader, calibrated, report.world_frame_index, check_path);
    if (!status.ok()) return ReportStatus(kTool, status);
    std::cout << "check picture: " << check_path << "\n";
  }
  status = ReplaceRigFile(out, calibrated, kTool);
  if (!status.ok()) return ReportStatus(kTool, status);
  progress.Finish("");
  std::cout << "wrote " << out << "\n";
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
