#include "mocap/sensor/frame_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <glog/logging.h>

#include "mocap/io/file_util.h"
#include "mocap/sensor/openni_source.h"

namespace mocap {

std::vector<int> MatchTimestamps(const std::vector<int64_t>& driver,
                                 const std::vector<int64_t>& other, int64_t max_offset_us) {
  std::vector<int> match(driver.size(), -1);
  const int n = static_cast<int>(other.size());
  int first_unused = 0;
  for (size_t i = 0; i < driver.size(); ++i) {
    const int64_t t = driver[i];
    // Nearest of the two rows around t among the unused ones (earlier wins a tie).
    const int k = static_cast<int>(std::lower_bound(other.begin() + first_unused, other.end(), t) -
                                   other.begin());
    int best = -1;
    int64_t best_offset = 0;
    for (int j : {k - 1, k}) {
      if (j < first_unused || j >= n) continue;
      const int64_t offset = other[j] > t ? other[j] - t : t - other[j];
      if (best < 0 || offset < best_offset) {
        best = j;
        best_offset = offset;
      }
    }
    if (best >= 0 && best_offset < max_offset_us) {
      match[i] = best;
      first_unused = best + 1;
    }
  }
  return match;
}

Status SequenceFrameSource::Open(const std::string& dir, const SequenceFrameSourceOptions& options,
                                 const SequenceReaderOptions& reader_options) {
  MOCAP_RETURN_IF_ERROR(reader_.Open(dir, reader_options));
  MOCAP_RETURN_IF_ERROR(ComputeSequenceIdentity(dir, &identity_));
  options_ = options;
  const int num_cameras = reader_.num_cameras();
  if (options.driver_camera >= num_cameras) {
    return Status::Error(dir + ": driver camera " + std::to_string(options.driver_camera) +
                         " does not exist (the rig has " + std::to_string(num_cameras) +
                         " cameras)");
  }
  driver_ = options.driver_camera;
  if (driver_ < 0) {
    driver_ = 0;
    for (int c = 1; c < num_cameras; ++c)
      if (reader_.num_frames(c) > reader_.num_frames(driver_)) driver_ = c;
  }

  // The driving frames in range, then every other camera's match for them.
  std::vector<int> driver_rows;
  std::vector<int64_t> driver_times;
  const std::vector<SequenceFrame>& driver_frames = reader_.frames(driver_);
  for (size_t row = 0; row < driver_frames.size(); ++row) {
    const int index = driver_frames[row].index;
    if (index < options.begin_frame) continue;
    if (options.end_frame >= 0 && index >= options.end_frame) break;
    driver_rows.push_back(static_cast<int>(row));
    driver_times.push_back(driver_frames[row].timestamp_us);
  }
  const int64_t half_period_us = static_cast<int64_t>(std::llround(5e5 / reader_.rig().fps));
  schedule_.assign(driver_rows.size(), std::vector<int>(num_cameras, -1));
  for (int c = 0; c < num_cameras; ++c) {
    std::vector<int> rows;
    if (c == driver_) {
      rows = driver_rows;
    } else {
      std::vector<int64_t> times;
      for (const SequenceFrame& frame : reader_.frames(c)) times.push_back(frame.timestamp_us);
      rows = MatchTimestamps(driver_times, times, half_period_us);
    }
    for (size_t i = 0; i < rows.size(); ++i) schedule_[i][c] = rows[i];
  }
  next_ = 0;
  return Status::Ok();
}

Status SequenceFrameSource::Next(MultiFrame* frame, bool* end) {
  if (next_ >= schedule_.size()) {
    *end = true;
    return Status::Ok();
  }
  *end = false;
  const std::vector<int>& rows = schedule_[next_];
  const int num_cameras = reader_.num_cameras();
  frame->cameras.resize(num_cameras);  // keeps the image buffers of earlier frames
  const SequenceFrame& driving = reader_.frames(driver_)[rows[driver_]];
  frame->index = driving.index;
  frame->timestamp_us = driving.timestamp_us;
  for (int c = 0; c < num_cameras; ++c) {
    CameraFrame& camera = frame->cameras[c];
    camera.present = rows[c] >= 0;
    camera.has_color = false;
    if (!camera.present) {
      camera.source_index = -1;
      camera.timestamp_us = 0;
      continue;
    }
    const SequenceFrame& entry = reader_.frames(c)[rows[c]];
    camera.source_index = entry.index;
    camera.timestamp_us = entry.timestamp_us;
    MOCAP_RETURN_IF_ERROR(reader_.ReadDepthAt(c, rows[c], &camera.depth));
    if (options_.read_color && !entry.color.empty()) {
      MOCAP_RETURN_IF_ERROR(reader_.ReadColorAt(c, rows[c], &camera.color));
      camera.has_color = true;
    }
  }
  ++next_;
  return Status::Ok();
}

Status FrameSource::SampleDepthFrames(int /*camera*/, int /*max_frames*/,
                                      const std::function<Status(const DepthImage&)>& /*visit*/) {
  return Status::NotFound("this source cannot be read ahead (a live device)");
}

Status FrameSource::Rewind() { return Status::NotFound("this source cannot start again"); }

Status SequenceFrameSource::SampleDepthFrames(
    int camera, int max_frames, const std::function<Status(const DepthImage&)>& visit) {
  CHECK(camera >= 0 && camera < reader_.num_cameras());
  const int count = reader_.num_frames(camera);
  // A camera may have no frames in a sequence, but nothing can be learnt from it.
  if (count == 0) {
    return Status::Error(reader_.CameraPath(camera, "frames.csv") + ": camera '" +
                            reader_.rig().cameras[camera].camera.name +
                            "' has no frames (the file holds only its header)");
  }
  const int samples = std::min(count, max_frames);
  DepthImage depth;
  for (int k = 0; k < samples; ++k) {
    // Evenly over the whole sequence, so that the person has moved between samples.
    const int position =
        samples > 1
            ? static_cast<int>(std::lround(static_cast<double>(k) * (count - 1) / (samples - 1)))
            : 0;
    MOCAP_RETURN_IF_ERROR(reader_.ReadDepthAt(camera, position, &depth));
    MOCAP_RETURN_IF_ERROR(visit(depth));
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// CombinedFrameSource

Status CombinedFrameSource::Open(std::vector<std::unique_ptr<FrameSource>> sources,
                                 const CameraRig& rig) {
  if (sources.empty()) return Status::Error("no frame sources to combine");
  if (rig.cameras.size() != sources.size()) {
    return Status::Error("the rig has " + std::to_string(rig.cameras.size()) + " cameras for " +
                         std::to_string(sources.size()) + " sources");
  }
  for (size_t s = 0; s < sources.size(); ++s) {
    const CameraRig& own = sources[s]->rig();
    const std::string& name = rig.cameras[s].camera.name;
    if (own.cameras.size() != 1) {
      return Status::Error("camera " + name + ": its source has " +
                           std::to_string(own.cameras.size()) + " cameras, expected one");
    }
    const CameraIntrinsics& k = rig.cameras[s].camera.intrinsics;
    const CameraIntrinsics& stream = own.cameras[0].camera.intrinsics;
    if (k.width != stream.width || k.height != stream.height) {
      return Status::Error("camera " + name + ": the rig says " + std::to_string(k.width) + "x" +
                           std::to_string(k.height) + ", its stream is " +
                           std::to_string(stream.width) + "x" + std::to_string(stream.height));
    }
  }
  sources_ = std::move(sources);
  rig_ = rig;
  pending_.assign(sources_.size(), MultiFrame());
  has_pending_.assign(sources_.size(), false);
  ended_.assign(sources_.size(), false);
  return Status::Ok();
}

int CombinedFrameSource::num_frames() const {
  return sources_.empty() ? 0 : sources_[0]->num_frames();
}

Status CombinedFrameSource::Peek(int s) {
  if (has_pending_[s] || ended_[s]) return Status::Ok();
  bool end = false;
  MOCAP_RETURN_IF_ERROR(
      sources_[s]->Next(&pending_[s], &end).WithContext("camera " + rig_.cameras[s].camera.name));
  ended_[s] = end;
  has_pending_[s] = !end;
  return Status::Ok();
}

Status CombinedFrameSource::Next(MultiFrame* frame, bool* end) {
  MOCAP_RETURN_IF_ERROR(Peek(0));
  if (!has_pending_[0]) {
    *end = true;
    return Status::Ok();
  }
  *end = false;
  const int num_sources = static_cast<int>(sources_.size());
  frame->cameras.resize(num_sources);
  frame->index = pending_[0].index;
  frame->timestamp_us = pending_[0].timestamp_us;
  const int64_t half_period_us = static_cast<int64_t>(std::llround(5e5 / rig_.fps));
  for (int s = 0; s < num_sources; ++s) {
    CameraFrame& camera = frame->cameras[s];
    camera.present = false;
    // Frames too old for this or any later driving frame are dropped; a frame within half a
    // period joins; a later one waits for its own driving frame.
    while (true) {
      MOCAP_RETURN_IF_ERROR(Peek(s));
      if (!has_pending_[s]) break;
      const int64_t offset = pending_[s].timestamp_us - frame->timestamp_us;
      if (s > 0 && offset <= -half_period_us) {
        has_pending_[s] = false;
        continue;
      }
      if (s == 0 || offset < half_period_us) {
        std::swap(camera, pending_[s].cameras[0]);  // buffers swap: no copy, no allocation
        camera.present = true;
        has_pending_[s] = false;
      }
      break;
    }
  }
  return Status::Ok();
}

Status CombinedFrameSource::SampleDepthFrames(
    int camera, int max_frames, const std::function<Status(const DepthImage&)>& visit) {
  CHECK(camera >= 0 && camera < static_cast<int>(sources_.size()));
  return sources_[camera]->SampleDepthFrames(0, max_frames, visit);
}

SourceIdentity CombinedFrameSource::identity() const {
  SourceIdentity out;
  uint64_t frames = Fnv1a64(""), rig = Fnv1a64("");
  for (const auto& source : sources_) {
    const SourceIdentity own = source->identity();
    out.path += (out.path.empty() ? "" : ",") + own.path;
    frames = Fnv1a64(own.frames_hash, frames);
  }
  for (const RigCamera& camera : rig_.cameras) {
    std::string text = camera.camera.name;
    const Eigen::Matrix4d m = camera.camera.world_from_camera.matrix();
    for (int k = 0; k < 16; ++k) text += " " + std::to_string(m(k / 4, k % 4));
    rig = Fnv1a64(text, rig);
  }
  out.frames_hash = HexDigits(frames);
  out.rig_hash = HexDigits(rig);
  return out;
}

// ---------------------------------------------------------------------------------------------

Status OpenFrameSource(const std::vector<std::string>& specs, const std::string& rig_path,
                       const SequenceFrameSourceOptions& sequence_options,
                       std::unique_ptr<FrameSource>* source) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (specs.empty()) return Status::Error("no sequence folder, recording or device given");
  if (specs.size() == 1 && fs::is_directory(specs[0], error)) {
    if (!rig_path.empty()) {
      return Status::Error(specs[0] +
                           ": a sequence folder has its own rig.yaml; --rig is for "
                           ".oni recordings and devices");
    }
    auto sequence = std::make_unique<SequenceFrameSource>();
    MOCAP_RETURN_IF_ERROR(sequence->Open(specs[0], sequence_options));
    *source = std::move(sequence);
    return Status::Ok();
  }
  if (sequence_options.begin_frame != 0 || sequence_options.end_frame >= 0) {
    return Status::Error("a frame range is only for sequence folders");
  }
  CameraRig rig;
  if (!rig_path.empty()) {
    MOCAP_RETURN_IF_ERROR(ReadRig(rig_path, &rig));
    if (rig.cameras.size() != specs.size()) {
      return Status::Error(rig_path + ": has " + std::to_string(rig.cameras.size()) +
                           " cameras for " + std::to_string(specs.size()) +
                           " recordings or devices");
    }
  } else if (specs.size() > 1) {
    return Status::Error(
        "several recordings or devices need a rig file (--rig RIG.yaml) with "
        "one camera each: their calibration");
  }
  std::vector<std::unique_ptr<FrameSource>> sources;
  for (size_t s = 0; s < specs.size(); ++s) {
    const std::string& spec = specs[s];
    const bool oni = spec.size() > 4 && spec.compare(spec.size() - 4, 4, ".oni") == 0;
    if (!oni && spec != "device" && spec.find("://") == std::string::npos) {
      return Status::Error(spec + (fs::is_directory(spec, error)
                                       ? ": a sequence folder cannot be combined with others"
                                   : fs::exists(spec, error)
                                       ? ": not a sequence folder or an .oni recording"
                                       : ": no such file or folder"));
    }
    auto openni = std::make_unique<OpenNiFrameSource>();
    OpenNiSourceOptions options;
    options.read_color = sequence_options.read_color;
    options.camera_name =
        rig.cameras.empty() ? "cam" + std::to_string(s) : rig.cameras[s].camera.name;
    MOCAP_RETURN_IF_ERROR(openni->Open(spec, options));
    sources.push_back(std::move(openni));
  }
  if (rig.cameras.empty()) {
    *source = std::move(sources[0]);
    return Status::Ok();
  }
  auto combined = std::make_unique<CombinedFrameSource>();
  MOCAP_RETURN_IF_ERROR(combined->Open(std::move(sources), rig).WithContext(rig_path));
  *source = std::move(combined);
  return Status::Ok();
}

Status OpenFrameSource(const std::string& spec, std::unique_ptr<FrameSource>* source) {
  return OpenFrameSource(std::vector<std::string>{spec}, "", SequenceFrameSourceOptions(), source);
}

}  // namespace mocap
