#include "mocap/sensor/frame_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <glog/logging.h>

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

Status OpenFrameSource(const std::string& spec, std::unique_ptr<FrameSource>* source) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::is_directory(spec, error)) {
    auto sequence = std::make_unique<SequenceFrameSource>();
    MOCAP_RETURN_IF_ERROR(sequence->Open(spec));
    *source = std::move(sequence);
    return Status::Ok();
  }
  const bool oni = spec.size() > 4 && spec.compare(spec.size() - 4, 4, ".oni") == 0;
  if (oni || spec == "device" || spec.find("://") != std::string::npos) {
    auto openni = std::make_unique<OpenNiFrameSource>();
    MOCAP_RETURN_IF_ERROR(openni->Open(spec));
    *source = std::move(openni);
    return Status::Ok();
  }
  return Status::Error(spec + (fs::exists(spec, error)
                                   ? ": not a sequence folder or an .oni recording"
                                   : ": no such file or folder"));
}

}  // namespace mocap
