#include "mocap/tracking/overlay_writer.h"

#include <stdlib.h>  // mkdtemp
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarkerFile = "overlay.json";
constexpr const char* kMarker = "{\"format\": \"mocap-overlay\"}\n";
// The payload of the 'free' box that marks our videos.
constexpr const char* kVideoMarker = "libmocap mocap-track overlay video\n";

std::string MarkerBox() {
  const std::string payload = kVideoMarker;
  const uint32_t size = static_cast<uint32_t>(8 + payload.size());
  std::string box;
  for (int shift = 24; shift >= 0; shift -= 8) box += static_cast<char>((size >> shift) & 0xff);
  return box + "free" + payload;
}

// Walks the top-level boxes of an ISO-BMFF (MP4) file looking for our marker box.
bool HasMarkerBox(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const uint64_t length = static_cast<uint64_t>(in.tellg());
  uint64_t at = 0;
  const std::string payload = kVideoMarker;
  for (int boxes = 0; at + 8 <= length && boxes < 100000; ++boxes) {
    unsigned char header[16];
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(reinterpret_cast<char*>(header), 8)) return false;
    uint64_t size = (uint64_t{header[0]} << 24) | (header[1] << 16) | (header[2] << 8) | header[3];
    const std::string type(reinterpret_cast<char*>(header) + 4, 4);
    uint64_t header_size = 8;
    if (size == 1) {  // a 64-bit size follows
      if (!in.read(reinterpret_cast<char*>(header) + 8, 8)) return false;
      size = 0;
      for (int i = 8; i < 16; ++i) size = (size << 8) | header[i];
      header_size = 16;
    } else if (size == 0) {
      size = length - at;  // to the end of the file
    }
    if (size < header_size || at + size > length) return false;
    if (type == "free" && size - header_size == payload.size()) {
      std::string content(payload.size(), '\0');
      if (in.read(content.data(), static_cast<std::streamsize>(content.size())) &&
          content == payload) {
        return true;
      }
    }
    at += size;
  }
  return false;
}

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

OutputKind OverlayVideoKind() {
  OutputKind kind;
  kind.description = "overlay video";
  kind.folder = false;
  kind.is_ours = [](const std::string& path) {
    if (HasMarkerBox(path)) return Status::Ok();
    return Status::Error(path +
                         ": exists and is not an overlay video of ours (no libmocap marker "
                         "box); refusing to replace it (choose another --overlay-video)");
  };
  return kind;
}

// The video being encoded: side-by-side pictures into an .mp4 in a private temporary folder.
struct OverlayWriter::Video {
  std::string target;
  std::string folder;  // the temporary folder (removed on destruction)
  std::string file;
  cv::VideoWriter writer;
  cv::Mat frame;               // BGR, all cameras side by side
  std::vector<int> x_offsets;  // per tracked camera
  int frames = 0;

  ~Video() {
    writer.release();
    std::error_code ignored;
    if (!folder.empty()) fs::remove_all(folder, ignored);
  }
};

OverlayWriter::OverlayWriter() = default;
OverlayWriter::~OverlayWriter() = default;

namespace {

std::vector<int> TrackedCameras(const CameraRig& rig, const std::vector<int>& cameras) {
  std::vector<int> out = cameras;
  if (out.empty()) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) out.push_back(static_cast<int>(c));
  }
  return out;
}

}  // namespace

Status OverlayWriter::BeginVideo(const std::string& path, const CameraRig& rig,
                                 const std::vector<int>& cameras) {
  if (fs::path(path).extension() != ".mp4") {
    return Status::Error(path + ": the overlay video must be an .mp4 file");
  }
  MOCAP_RETURN_IF_ERROR(CheckOutput(path, OverlayVideoKind()));
  rig_ = rig;
  cameras_ = TrackedCameras(rig, cameras);
  auto video = std::make_unique<Video>();
  video->target = path;
  int width = 0, height = 0;
  for (int c : cameras_) {
    video->x_offsets.push_back(width);
    width += rig.cameras[c].camera.intrinsics.width;
    height = std::max(height, rig.cameras[c].camera.intrinsics.height);
  }
  // Even sizes, as the encoders want.
  video->frame = cv::Mat(height + height % 2, width + width % 2, CV_8UC3, cv::Scalar(0, 0, 0));
  std::string pattern = (fs::temp_directory_path() / "mocap-overlay-video.XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status::IoError(path + ": cannot make a temporary folder for the video in " +
                           fs::temp_directory_path().string());
  }
  video->folder = pattern;
  video->file = (fs::path(pattern) / "overlay.mp4").string();
  const bool opened =
      video->writer.open(video->file, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                         rig.fps, video->frame.size(), true);
  if (!opened) {
    return Status::IoError(path +
                           ": OpenCV cannot encode MPEG-4 video here (videoio without "
                           "FFmpeg?)");
  }
  video_ = std::move(video);
  return Status::Ok();
}

Status OverlayWriter::Begin(const std::string& dir, const CameraRig& rig,
                            const std::vector<int>& cameras) {
  rig_ = rig;
  cameras_ = TrackedCameras(rig, cameras);
  folder_ = true;
  std::vector<std::string> names;
  for (int c : cameras_) names.push_back(rig.cameras[c].camera.name);
  MOCAP_RETURN_IF_ERROR(staged_.Begin(dir, OverlayFolderKind(names)));
  for (const std::string& name : names) {
    MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(staged_.folder(), name)));
  }
  return WriteFileAtomically(JoinPath(staged_.folder(), kMarkerFile), kMarker);
}

Status OverlayWriter::Write(const SequenceFrameReport& report) {
  if (report.result == nullptr || (!folder_ && !video_)) return Status::Ok();
  Tracker* tracker = report.tracker;
  for (size_t k = 0; k < cameras_.size(); ++k) {
    const RigCamera& camera = rig_.cameras[cameras_[k]];
    tracker->RenderOverlay(static_cast<int>(k), &picture_);
    if (video_) {
      for (int y = 0; y < picture_.height(); ++y) {
        const Rgb8* in = picture_.row(y);
        uint8_t* out = video_->frame.ptr<uint8_t>(y) + 3 * video_->x_offsets[k];
        for (int x = 0; x < picture_.width(); ++x, out += 3) {
          out[0] = in[x].b, out[1] = in[x].g, out[2] = in[x].r;
        }
      }
    }
    if (!folder_) continue;
    const std::string dir = JoinPath(staged_.folder(), camera.camera.name);
    MOCAP_RETURN_IF_ERROR(
        WriteColorPng(JoinPath(dir, FrameFileName(report.frame->index)), picture_));
    const CameraFrame& frame = report.frame->cameras[cameras_[k]];
    if (frame.has_color && camera.color_registered) {
      tracker->RenderColorOverlay(static_cast<int>(k), frame.color, &picture_);
      MOCAP_RETURN_IF_ERROR(
          WriteColorPng(JoinPath(dir, "color_" + FrameFileName(report.frame->index)), picture_));
    }
  }
  if (video_) {
    video_->writer.write(video_->frame);
    ++video_->frames;
  }
  return Status::Ok();
}

Status OverlayWriter::Commit() {
  if (folder_) {
    MOCAP_RETURN_IF_ERROR(staged_.Commit());
    folder_ = false;
  }
  if (!video_) return Status::Ok();
  video_->writer.release();
  if (video_->frames == 0) {
    return Status::Error(video_->target + ": no tracked frames to put in the overlay video");
  }
  std::string bytes;
  MOCAP_RETURN_IF_ERROR(ReadFile(video_->file, &bytes));
  const Status status =
      ReplaceFileAtomically(video_->target, OverlayVideoKind(), bytes + MarkerBox());
  video_.reset();  // removes the temporary folder
  return status;
}

}  // namespace mocap
