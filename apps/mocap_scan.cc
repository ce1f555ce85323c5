// mocap-scan SEQ --out BODY_DIR [--frames A:B] [--pose FILE.csv] [--joints FILE.csv]
//            [--cloud FILE.ply]
// Subject shape modelling (DESIGN.md §1.2, docs/shape.md): from the frames in which the subject
// stands still (detected unless --frames is given), the template's shape and pose are fitted to
// the cameras' fused cloud, deformed onto it and brought back to the rest pose; the result is a
// body folder for mocap-track --body, with a per-vertex confidence.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/ply.h"
#include "mocap/io/sequence.h"
#include "mocap/shape/scan.h"

namespace mocap {
namespace {

const char* const kTool = "mocap-scan";

// The scan pose as a one-row poses.csv (DESIGN.md §5) and the scanned body's evaluation joints
// at it as a one-frame joints.csv, both at the middle fused frame.
Status WritePoseFiles(const BodyModel& body, const ScanSummary& summary, double fps,
                      const std::string& pose_path, const std::string& joints_path) {
  const int frame = summary.frames[summary.frames.size() / 2];
  const double time = frame / fps;
  if (!pose_path.empty()) {
    PoseTrack track;
    for (const Dof& dof : body.skeleton.dofs()) track.column_names.push_back(dof.name);
    track.AddFrame(frame, time, Eigen::VectorXd(summary.pose));
    MOCAP_RETURN_IF_ERROR(CheckOutput(pose_path, PosesCsvKind()));
    MOCAP_RETURN_IF_ERROR(WritePosesCsv(pose_path, track));
  }
  if (!joints_path.empty()) {
    PosedSkeleton posed;
    posed.Compute(body.skeleton, summary.pose);
    JointTrack joints;
    std::vector<Eigen::Vector3d> positions;
    for (const Site& site : body.skeleton.sites()) {
      joints.joint_names.push_back(site.name);
      positions.push_back(posed.SitePosition(site));
    }
    joints.AddFrame(frame, time, positions);
    MOCAP_RETURN_IF_ERROR(CheckOutput(joints_path, JointsCsvKind()));
    MOCAP_RETURN_IF_ERROR(WriteJointsCsv(joints_path, joints));
  }
  return Status::Ok();
}

// Every output is checked before the scan's work: a foreign folder or file is refused.
Status CheckOutputs(const std::string& out, const std::string& pose_path,
                    const std::string& joints_path, const std::string& cloud_path) {
  MOCAP_RETURN_IF_ERROR(CheckOutput(out, BodyFolderKind()));
  if (!pose_path.empty()) MOCAP_RETURN_IF_ERROR(CheckOutput(pose_path, PosesCsvKind()));
  if (!joints_path.empty()) MOCAP_RETURN_IF_ERROR(CheckOutput(joints_path, JointsCsvKind()));
  if (!cloud_path.empty()) MOCAP_RETURN_IF_ERROR(CheckOutput(cloud_path, PlyFileKind()));
  return Status::Ok();
}

int Run(int argc, char** argv) {
  CLI::App app("Builds the subject's body folder from frames in which they stand still.", kTool);
  std::string seq, out, frames_text, pose_path, joints_path, cloud_path;
  ScanOptions options;
  app.add_option("SEQ", seq, "sequence folder (a calibrated rig)")->required();
  app.add_option("--out", out, "body folder to write")->required();
  app.add_option("--frames", frames_text,
                 "frame range A:B (A <= frame < B) in which the subject stands still "
                 "(default: detected)");
  app.add_option("--pose", pose_path, "also write the fitted scan pose (poses.csv form)");
  app.add_option("--joints", joints_path,
                 "also write the scanned body's joints at the scan pose (joints.csv form)");
  app.add_option("--cloud", cloud_path, "also write the fused cloud (PLY points)");
  app.add_option("--shape-sweeps", options.shape.sweeps,
                 "sweeps of the shape-vector search (0: height only)")
      ->check(NonNegativeInt());
  app.add_option("--threads", options.num_threads, "template generator threads (0 = all cores)")
      ->check(ThreadCount());
  app.add_option("--turn-step", options.turn.frame_step,
                 "every N-th frame after the still ones (the subject turning) fills in the sides "
                 "and the back (0: the still frames alone)")
      ->check(NonNegativeInt());
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  // --shape-sweeps 0 (height only) holds for the search after the turning frames too.
  options.turn_shape.sweeps = std::min(options.turn_shape.sweeps, options.shape.sweeps);
  if (!frames_text.empty()) {
    if (!ParseFrameRange(frames_text, &options.begin_frame, &options.end_frame).ok() ||
        (options.end_frame >= 0 && options.end_frame <= options.begin_frame)) {
      std::cerr << kTool << ": --frames " << frames_text << ": expected A:B with A < B\n";
      return kExitBadUsage;
    }
    options.use_range = true;
  }

  // The body folder is replaced whole: the other outputs may not lie inside it.
  const Status apart = CheckOutputsApart(
      {"--out", out}, {{"--pose", pose_path}, {"--joints", joints_path}, {"--cloud", cloud_path}});
  if (!apart.ok()) return ReportUsageError(kTool, apart);
  Status status = CheckOutputs(out, pose_path, joints_path, cloud_path);
  if (!status.ok()) return ReportStatus(kTool, status);
  SequenceReader reader;
  status = reader.Open(seq);
  if (!status.ok()) return ReportStatus(kTool, status);
  BodyModel body;
  ScanSummary summary;
  ScanCloud cloud;
  ProgressLine progress(kTool, "steps", kScanSteps, quiet);
  options.progress = [&](const std::string& stage, int step, int steps) {
    progress.Label(step < steps ? stage : "");
    progress.Update(step);
  };
  status = ScanSubject(reader, options, &body, &summary, cloud_path.empty() ? nullptr : &cloud);
  if (!status.ok()) return ReportStatus(kTool, status);
  status = WriteBodyFolder(out, body);
  if (!status.ok()) return ReportStatus(kTool, status);
  status = WritePoseFiles(body, summary, reader.rig().fps, pose_path, joints_path);
  if (!status.ok()) return ReportStatus(kTool, status);
  if (!cloud_path.empty()) {
    status = CheckOutput(cloud_path, PlyFileKind());
    if (status.ok()) status = WritePlyMesh(cloud_path, cloud.points, Eigen::Matrix3Xi(3, 0));
    if (!status.ok()) return ReportStatus(kTool, status);
  }
  progress.Finish("");
  std::cout << summary.Text();
  return kExitOk;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  mocap::InitTool(argv[0]);
  return mocap::Run(argc, argv);
}
