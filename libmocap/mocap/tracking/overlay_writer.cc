#include "mocap/tracking/overlay_writer.h"

#include <cstdio>
#include <filesystem>

#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"

namespace mocap {
namespace {

constexpr const char* kMarkerFile = "overlay.json";
constexpr const char* kMarker = "{\"format\": \"mocap-overlay\"}\n";

std::string FrameFileName(int frame) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06d.png", frame);
  return buffer;
}

}  // namespace

OutputKind OverlayFolderKind(const std::vector<std::string>& camera_names) {
  OutputKind kind;
  kind.description = "overlay folder";
  std::vector<std::string> names = camera_names;
  names.push_back(kMarkerFile);
  kind.is_ours = [names](const std::string& path) {
    return CheckOwnedFolder(path, "mocap-track --overlay", names, [](const std::string& dir) {
      std::string text;
      if (ReadFile(JoinPath(dir, kMarkerFile), &text).ok() && text == kMarker) return Status::Ok();
      return Status::Error(dir + ": not an overlay folder of ours (no " + std::string(kMarkerFile) +
                           "); refusing to replace it (choose another --overlay folder)");
    });
  };
  return kind;
}

Status OverlayWriter::Begin(const std::string& dir, const CameraRig& rig,
                            const std::vector<int>& cameras) {
  rig_ = rig;
  cameras_ = cameras;
  if (cameras_.empty()) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) cameras_.push_back(static_cast<int>(c));
  }
  std::vector<std::string> names;
  for (int c : cameras_) names.push_back(rig.cameras[c].camera.name);
  MOCAP_RETURN_IF_ERROR(staged_.Begin(dir, OverlayFolderKind(names)));
  for (const std::string& name : names) {
    MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(staged_.folder(), name)));
  }
  return WriteFileAtomically(JoinPath(staged_.folder(), kMarkerFile), kMarker);
}

Status OverlayWriter::Write(const SequenceFrameReport& report) {
  if (report.result == nullptr) return Status::Ok();
  Tracker* tracker = report.tracker;
  for (size_t k = 0; k < cameras_.size(); ++k) {
    const RigCamera& camera = rig_.cameras[cameras_[k]];
    const std::string dir = JoinPath(staged_.folder(), camera.camera.name);
    tracker->RenderOverlay(static_cast<int>(k), &picture_);
    MOCAP_RETURN_IF_ERROR(
        WriteColorPng(JoinPath(dir, FrameFileName(report.frame->index)), picture_));
    const CameraFrame& frame = report.frame->cameras[cameras_[k]];
    if (frame.has_color && camera.color_registered) {
      tracker->RenderColorOverlay(static_cast<int>(k), frame.color, &picture_);
      MOCAP_RETURN_IF_ERROR(
          WriteColorPng(JoinPath(dir, "color_" + FrameFileName(report.frame->index)), picture_));
    }
  }
  return Status::Ok();
}

Status OverlayWriter::Commit() { return staged_.Commit(); }

}  // namespace mocap
