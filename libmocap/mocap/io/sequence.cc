#include "mocap/io/sequence.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <set>
#include <system_error>
#include <thread>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>

#include "mocap/core/text.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

constexpr char kFramesCsv[] = "frames.csv";
constexpr char kTruthJoints[] = "truth/joints.csv";

std::string FrameName(const char* folder, int frame_index) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s/%06d.png", folder, frame_index);
  return name;
}

constexpr char kMarkerFile[] = "sequence.yaml";

std::string MarkerLine(const std::string& writer) {
  return "# libmocap sequence, written by " + writer + "\n";
}

// The entries a sequence.yaml lists, false when `dir` has no sequence.yaml of `writer`.
bool ReadMarker(const std::string& dir, const std::string& writer,
                std::vector<std::string>* entries) {
  std::string text;
  if (!ReadFile(JoinPath(dir, kMarkerFile), &text).ok()) return false;
  const std::string line = MarkerLine(writer);
  if (text.compare(0, line.size(), line) != 0) return false;
  try {
    const YAML::Node node = YAML::Load(text);
    if (!node.IsMap() || !node["contents"] || !node["contents"].IsSequence()) return false;
    entries->clear();
    for (const YAML::Node& entry : node["contents"]) entries->push_back(entry.as<std::string>());
  } catch (const YAML::Exception&) {
    return false;
  }
  return true;
}

// Image paths in frames.csv: relative, inside the camera folder, and printable names of a usable
// length (they appear in every message about their image; issue 15).
constexpr size_t kMaxImagePathChars = 255;

bool IsSafeRelativePath(const std::string& path) {
  if (path.empty() || path.front() == '/') return false;
  if (path.size() > kMaxImagePathChars || !IsPrintableLine(path)) return false;
  for (const fs::path& part : fs::path(path)) {
    if (part == "..") return false;
  }
  return true;
}

constexpr const char* kPathRule =
    "relative to the camera folder (printable, at most 255 characters, no '..')";

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

std::string DepthFrameName(int frame_index) { return FrameName("depth", frame_index); }
std::string ColorFrameName(int frame_index) { return FrameName("color", frame_index); }

// ---------------------------------------------------------------------------------------------
// SequenceWriter

// The PNGs of a frame are encoded and written by a few worker threads while the caller goes on
// (encoding costs about as much as simulating a frame). Jobs are recycled, so the image copies
// reuse their memory; at most max_pending jobs exist, which bounds the memory.
struct SequenceWriter::Background {
  struct Job {
    std::string depth_path;
    DepthImage depth;
    std::string color_path;  // "" when the frame has no colour image
    ColorImage color;
  };

  Background(int num_threads, int max_pending_jobs) : max_pending(std::max(1, max_pending_jobs)) {
    try {
      for (int i = 0; i < num_threads; ++i) threads.emplace_back([this] { Run(); });
    } catch (const std::system_error& e) {
      // Fewer threads (or none: then the caller writes itself) rather than no sequence.
      LOG(WARNING) << "SequenceWriter: could only start " << threads.size() << " writing threads ("
                   << e.what() << ")";
    }
  }
  // Close() has reported any write error; here the threads are only joined.
  ~Background() { static_cast<void>(Finish()); }

  // Waits until fewer than max_pending jobs are in flight; then returns a job to fill, or null
  // (and *status) after a failed write.
  std::unique_ptr<Job> Acquire(Status* status) {
    std::unique_lock<std::mutex> lock(mutex);
    space.wait(lock, [&] { return in_flight < max_pending || !error.ok(); });
    if (!error.ok()) {
      *status = error;
      return nullptr;
    }
    ++in_flight;
    if (free_jobs.empty()) return std::make_unique<Job>();
    std::unique_ptr<Job> job = std::move(free_jobs.back());
    free_jobs.pop_back();
    return job;
  }

  void Submit(std::unique_ptr<Job> job) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      queue.push_back(std::move(job));
    }
    work.notify_one();
  }

  Status FirstError() {
    std::lock_guard<std::mutex> lock(mutex);
    return error;
  }

  // Waits for every queued job, stops the threads; returns the first failure.
  Status Finish() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stopping = true;
    }
    work.notify_all();
    for (std::thread& thread : threads) thread.join();
    threads.clear();
    return error;
  }

  void Run() {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      work.wait(lock, [&] { return stopping || !queue.empty(); });
      if (queue.empty()) return;  // stopping, and everything is written
      std::unique_ptr<Job> job = std::move(queue.front());
      queue.pop_front();
      // After a failure the sequence is broken anyway: drop the rest instead of writing it.
      const bool write = error.ok();
      lock.unlock();
      Status status;
      if (write) {
        status = WriteDepthPng(job->depth_path, job->depth);
        if (status.ok() && !job->color_path.empty()) {
          status = WriteColorPng(job->color_path, job->color);
        }
      }
      lock.lock();
      if (!status.ok() && error.ok()) error = status;
      free_jobs.push_back(std::move(job));
      --in_flight;
      space.notify_one();
    }
  }

  const int max_pending;
  std::mutex mutex;
  std::condition_variable work;   // workers wait for a job
  std::condition_variable space;  // Acquire waits for a free place
  std::deque<std::unique_ptr<Job>> queue;
  std::vector<std::unique_ptr<Job>> free_jobs;
  int in_flight = 0;  // jobs handed out and not yet written
  bool stopping = false;
  Status error;  // the first failed write
  std::vector<std::thread> threads;
};

SequenceWriter::SequenceWriter() = default;

SequenceWriter::~SequenceWriter() {
  if (open_) {
    const Status status = Close();
    if (!status.ok()) LOG(ERROR) << status.message();
  }
}

Status SequenceWriter::Open(const std::string& dir, const CameraRig& rig,
                            const SequenceWriterOptions& options) {
  CHECK(!open_) << "SequenceWriter::Open on an open writer";
  MOCAP_RETURN_IF_ERROR(ValidateRig(rig, JoinPath(dir, "rig.yaml")));
  std::error_code error;
  if (fs::exists(dir, error)) {
    if (!fs::is_directory(dir, error)) return Status::Error(dir + ": exists and is not a folder");
    // Empty, or a fresh StagedFolder (only its own hidden marker).
    for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
      if (it->path().filename().string().rfind(".mocap-", 0) != 0) {
        return Status::Error(dir + ": is not empty; a sequence is written into a new folder");
      }
    }
  }
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(dir));
  for (const RigCamera& camera : rig.cameras) {
    const std::string camera_dir = JoinPath(dir, camera.camera.name);
    MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(camera_dir, "depth")));
    if (camera.has_color) MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(camera_dir, "color")));
  }
  MOCAP_RETURN_IF_ERROR(WriteRig(JoinPath(dir, "rig.yaml"), rig));
  dir_ = dir;
  rig_ = rig;
  writer_ = options.writer;
  frames_.assign(rig.cameras.size(), {});
  has_truth_ = false;
  truth_ = JointTrack();
  background_.reset();
  if (options.write_threads > 0) {
    background_ = std::make_unique<Background>(options.write_threads, options.max_pending_frames);
    if (background_->threads.empty()) background_.reset();
  }
  open_ = true;
  return Status::Ok();
}

Status SequenceWriter::AddFrame(int camera_index, int frame_index, int64_t timestamp_us,
                                const DepthImage& depth, const ColorImage* color) {
  CHECK(open_) << "SequenceWriter::AddFrame before Open";
  CHECK_GE(camera_index, 0);
  CHECK_LT(camera_index, static_cast<int>(rig_.cameras.size()));
  if (background_ != nullptr) MOCAP_RETURN_IF_ERROR(background_->FirstError());
  const RigCamera& camera = rig_.cameras[camera_index];
  const std::string camera_dir = JoinPath(dir_, camera.camera.name);
  const std::string context = camera_dir + ": frame " + std::to_string(frame_index);
  if (frame_index < 0) return Status::Error(context + ": negative frame index");
  std::vector<SequenceFrame>& frames = frames_[camera_index];
  if (!frames.empty() &&
      (frame_index <= frames.back().index || timestamp_us <= frames.back().timestamp_us)) {
    return Status::Error(context + ": frame indices and timestamps must increase (previous frame " +
                         std::to_string(frames.back().index) + " at " +
                         std::to_string(frames.back().timestamp_us) + " us)");
  }
  const CameraIntrinsics& k = camera.camera.intrinsics;
  if (depth.width() != k.width || depth.height() != k.height) {
    return Status::Error(context + ": depth image is " + SizeText(depth.width(), depth.height()) +
                         ", the rig says " + SizeText(k.width, k.height));
  }
  const bool with_color = color != nullptr && camera.has_color;
  if (with_color) {
    const CameraIntrinsics& kc = camera.color_registered ? k : camera.color;
    if (color->width() != kc.width || color->height() != kc.height) {
      return Status::Error(context + ": colour image is " +
                           SizeText(color->width(), color->height()) + ", the rig says " +
                           SizeText(kc.width, kc.height));
    }
  }
  SequenceFrame frame;
  frame.index = frame_index;
  frame.timestamp_us = timestamp_us;
  frame.depth = DepthFrameName(frame_index);
  if (with_color) frame.color = ColorFrameName(frame_index);
  if (background_ != nullptr) {
    Status status;
    std::unique_ptr<Background::Job> job = background_->Acquire(&status);
    if (job == nullptr) return status;
    job->depth_path = JoinPath(camera_dir, frame.depth);
    job->depth = depth;
    job->color_path = with_color ? JoinPath(camera_dir, frame.color) : std::string();
    if (with_color) job->color = *color;
    background_->Submit(std::move(job));
  } else {
    MOCAP_RETURN_IF_ERROR(WriteDepthPng(JoinPath(camera_dir, frame.depth), depth));
    if (with_color) MOCAP_RETURN_IF_ERROR(WriteColorPng(JoinPath(camera_dir, frame.color), *color));
  }
  frames.push_back(std::move(frame));
  return Status::Ok();
}

void SequenceWriter::SetTruth(const JointTrack& truth) {
  truth_ = truth;
  has_truth_ = true;
}

Status SequenceWriter::Close() {
  CHECK(open_) << "SequenceWriter::Close before Open";
  open_ = false;
  if (background_ != nullptr) {
    // Every listed image must be on disk before frames.csv names it.
    const Status status = background_->Finish();
    background_.reset();
    MOCAP_RETURN_IF_ERROR(status);
  }
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    CsvWriter csv({"index", "timestamp_us", "depth", "color"});
    for (const SequenceFrame& frame : frames_[c]) {
      csv.Add(frame.index).Add(frame.timestamp_us).Add(frame.depth).Add(frame.color);
      csv.EndRow();
    }
    MOCAP_RETURN_IF_ERROR(
        csv.Write(JoinPath(JoinPath(dir_, rig_.cameras[c].camera.name), kFramesCsv)));
  }
  if (has_truth_) {
    MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(dir_, "truth")));
    MOCAP_RETURN_IF_ERROR(WriteJointsCsv(JoinPath(dir_, kTruthJoints), truth_));
  }
  // The marker last: every entry a writer of this sequence puts at the top of the folder
  // (truth/ may be filled by the caller after Close).
  std::string marker = MarkerLine(writer_) + "format: mocap-sequence\nwriter: " + writer_ +
                       "\ncontents: [rig.yaml, truth";
  for (const RigCamera& camera : rig_.cameras) marker += ", " + camera.camera.name;
  return WriteFileAtomically(JoinPath(dir_, kMarkerFile), marker + "]\n");
}

OutputKind SequenceFolderKind(const std::string& writer) {
  OutputKind kind;
  kind.description = "sequence folder";
  kind.is_ours = [writer](const std::string& dir) {
    std::vector<std::string> entries;
    if (!ReadMarker(dir, writer, &entries)) {
      std::error_code error;
      if (fs::is_empty(dir, error)) return Status::Ok();
      return Status::Error(dir + ": not a sequence folder written by " + writer + " (no " +
                           kMarkerFile + " of it); refusing to replace it (choose another --out)");
    }
    entries.push_back(kMarkerFile);
    return CheckOwnedFolder(dir, writer, entries, [](const std::string&) { return Status::Ok(); });
  };
  return kind;
}

Status ComputeSequenceIdentity(const std::string& dir, SourceIdentity* identity) {
  SourceIdentity out;
  out.path = dir;
  const std::string rig_path = JoinPath(dir, "rig.yaml");
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(rig_path, &text));
  out.rig_hash = HexDigits(Fnv1a64(text));
  RigReadOptions rig_options;
  rig_options.require_extrinsics = false;
  rig_options.default_intrinsics = true;
  CameraRig rig;
  MOCAP_RETURN_IF_ERROR(ReadRig(rig_path, &rig, rig_options));
  uint64_t frames_hash = Fnv1a64("");
  for (const RigCamera& camera : rig.cameras) {
    MOCAP_RETURN_IF_ERROR(ReadFile(JoinPath(JoinPath(dir, camera.camera.name), kFramesCsv), &text));
    frames_hash = Fnv1a64(camera.camera.name + "\n" + text, frames_hash);
  }
  out.frames_hash = HexDigits(frames_hash);
  *identity = std::move(out);
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// SequenceReader

Status SequenceReader::Open(const std::string& dir, const SequenceReaderOptions& options) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    return Status::Error(dir + (fs::exists(dir, error) ? ": not a folder" : ": no such folder"));
  }
  CameraRig rig;
  RigReadOptions rig_options;
  rig_options.require_extrinsics = options.require_extrinsics;
  rig_options.default_intrinsics = options.default_intrinsics;
  MOCAP_RETURN_IF_ERROR(ReadRig(JoinPath(dir, "rig.yaml"), &rig, rig_options));

  // Every folder that looks like a camera's must be in the rig.
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (name == "truth") continue;
    if (fs::exists(entry.path() / kFramesCsv) && rig.FindCamera(name) < 0) {
      return Status::Error(entry.path().string() + ": camera folder '" + name +
                           "' is not in rig.yaml");
    }
  }

  std::vector<std::vector<SequenceFrame>> all_frames(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const RigCamera& camera = rig.cameras[c];
    const std::string camera_dir = JoinPath(dir, camera.camera.name);
    const std::string csv_path = JoinPath(camera_dir, kFramesCsv);
    if (!fs::is_directory(camera_dir, error)) {
      return Status::Error(camera_dir + ": no folder for camera '" + camera.camera.name +
                           "' of rig.yaml");
    }
    CsvReader csv;
    MOCAP_RETURN_IF_ERROR(csv.Open(csv_path));
    int c_index, c_time, c_depth;
    MOCAP_RETURN_IF_ERROR(csv.RequireColumn("index", &c_index));
    MOCAP_RETURN_IF_ERROR(csv.RequireColumn("timestamp_us", &c_time));
    MOCAP_RETURN_IF_ERROR(csv.RequireColumn("depth", &c_depth));
    const int c_color = csv.Column("color");
    std::vector<SequenceFrame>& frames = all_frames[c];
    while (true) {
      bool end = false;
      MOCAP_RETURN_IF_ERROR(csv.Next(&end));
      if (end) break;
      SequenceFrame frame;
      MOCAP_RETURN_IF_ERROR(csv.GetInt(c_index, &frame.index));
      MOCAP_RETURN_IF_ERROR(csv.GetInt(c_time, &frame.timestamp_us));
      frame.depth = csv.field(c_depth);
      if (c_color >= 0) frame.color = csv.field(c_color);
      if (frame.index < 0) return csv.ColumnError(c_index, "negative frame index");
      if (!frames.empty() && frame.index <= frames.back().index) {
        return csv.ColumnError(c_index, "frame indices must increase (" +
                                            std::to_string(frame.index) + " after " +
                                            std::to_string(frames.back().index) + ")");
      }
      if (!frames.empty() && frame.timestamp_us <= frames.back().timestamp_us) {
        return csv.ColumnError(c_time, "timestamps must increase (" +
                                           std::to_string(frame.timestamp_us) + " after " +
                                           std::to_string(frames.back().timestamp_us) + ")");
      }
      if (!IsSafeRelativePath(frame.depth)) {
        return csv.ColumnError(c_depth, Excerpt(frame.depth) + " is not a path " + kPathRule);
      }
      if (!frame.color.empty()) {
        if (!camera.has_color) {
          return csv.ColumnError(c_color, "a colour image, but rig.yaml gives camera '" +
                                              camera.camera.name + "' no colour");
        }
        if (!IsSafeRelativePath(frame.color)) {
          return csv.ColumnError(c_color, Excerpt(frame.color) + " is not a path " + kPathRule);
        }
      }
      if (options.check_files) {
        for (const std::string* file : {&frame.depth, &frame.color}) {
          if (file->empty()) continue;
          const std::string full = JoinPath(camera_dir, *file);
          if (!fs::is_regular_file(full, error)) {
            return csv.Error("missing image " + Excerpt(full, camera_dir.size() + 100));
          }
        }
      }
      frames.push_back(std::move(frame));
    }
    if (options.check_files && !frames.empty()) {
      // The first images stand for the rest: a wrong size or type is found before any work.
      PngInfo info;
      const CameraIntrinsics& k = camera.camera.intrinsics;
      const std::string depth_path = JoinPath(camera_dir, frames.front().depth);
      MOCAP_RETURN_IF_ERROR(ReadPngInfo(depth_path, &info));
      if (info.bit_depth != 16 || info.channels != 1) {
        return Status::Error(depth_path +
                             ": expected a 16-bit single-channel PNG (depth in mm), "
                             "found " +
                             std::to_string(info.bit_depth) + "-bit " +
                             std::to_string(info.channels) + "-channel");
      }
      if (info.width != k.width || info.height != k.height) {
        return Status::Error(depth_path + ": image is " + SizeText(info.width, info.height) +
                             ", rig.yaml says " + SizeText(k.width, k.height) + " for camera '" +
                             camera.camera.name + "'");
      }
    }
  }
  dir_ = dir;
  rig_ = std::move(rig);
  frames_ = std::move(all_frames);
  return Status::Ok();
}

int SequenceReader::num_frames(int camera) const { return static_cast<int>(frames(camera).size()); }

const std::vector<SequenceFrame>& SequenceReader::frames(int camera) const {
  CHECK_GE(camera, 0);
  CHECK_LT(camera, num_cameras());
  return frames_[camera];
}

int SequenceReader::FindFrame(int camera, int frame_index) const {
  const std::vector<SequenceFrame>& list = frames(camera);
  const auto it =
      std::lower_bound(list.begin(), list.end(), frame_index,
                       [](const SequenceFrame& frame, int index) { return frame.index < index; });
  return it != list.end() && it->index == frame_index ? static_cast<int>(it - list.begin()) : -1;
}

std::string SequenceReader::CameraPath(int camera, const std::string& relative) const {
  return JoinPath(JoinPath(dir_, rig_.cameras[camera].camera.name), relative);
}

Status SequenceReader::ReadDepth(int camera, int frame_index, DepthImage* depth) const {
  const int position = FindFrame(camera, frame_index);
  if (position < 0) {
    return Status::Error(CameraPath(camera, kFramesCsv) + ": no frame " +
                         std::to_string(frame_index));
  }
  return ReadDepthAt(camera, position, depth);
}

Status SequenceReader::ReadColor(int camera, int frame_index, ColorImage* color) const {
  const int position = FindFrame(camera, frame_index);
  if (position < 0) {
    return Status::Error(CameraPath(camera, kFramesCsv) + ": no frame " +
                         std::to_string(frame_index));
  }
  return ReadColorAt(camera, position, color);
}

Status SequenceReader::ReadDepthAt(int camera, int position, DepthImage* depth) const {
  CHECK_GE(position, 0);
  CHECK_LT(position, num_frames(camera));
  const RigCamera& rig_camera = rig_.cameras[camera];
  const std::string path = CameraPath(camera, frames_[camera][position].depth);
  MOCAP_RETURN_IF_ERROR(ReadDepthPng(path, depth));
  const CameraIntrinsics& k = rig_camera.camera.intrinsics;
  if (depth->width() != k.width || depth->height() != k.height) {
    return Status::Error(path + ": image is " + SizeText(depth->width(), depth->height()) +
                         ", rig.yaml says " + SizeText(k.width, k.height) + " for camera '" +
                         rig_camera.camera.name + "'");
  }
  if (std::abs(rig_camera.depth_scale - 0.001) > 1e-12) {
    // Other units (e.g. 0.1 mm) are converted so that every consumer sees millimetres.
    const double factor = rig_camera.depth_scale * 1000.0;
    uint16_t* data = depth->data();
    for (size_t i = 0; i < depth->size(); ++i) {
      const double mm = std::round(data[i] * factor);
      data[i] = static_cast<uint16_t>(std::min(mm, 65535.0));
    }
  }
  return Status::Ok();
}

Status SequenceReader::ReadColorAt(int camera, int position, ColorImage* color) const {
  CHECK_GE(position, 0);
  CHECK_LT(position, num_frames(camera));
  const RigCamera& rig_camera = rig_.cameras[camera];
  const SequenceFrame& frame = frames_[camera][position];
  if (frame.color.empty()) {
    return Status::Error(CameraPath(camera, kFramesCsv) + ": frame " + std::to_string(frame.index) +
                         " has no colour image");
  }
  const std::string path = CameraPath(camera, frame.color);
  MOCAP_RETURN_IF_ERROR(ReadColorImage(path, color));
  const CameraIntrinsics& k =
      rig_camera.color_registered ? rig_camera.camera.intrinsics : rig_camera.color;
  if (color->width() != k.width || color->height() != k.height) {
    return Status::Error(path + ": image is " + SizeText(color->width(), color->height()) +
                         ", rig.yaml says " + SizeText(k.width, k.height) + " for the colour of '" +
                         rig_camera.camera.name + "'");
  }
  return Status::Ok();
}

bool SequenceReader::has_truth() const {
  std::error_code error;
  return fs::is_regular_file(JoinPath(dir_, kTruthJoints), error);
}

Status SequenceReader::ReadTruth(JointTrack* truth) const {
  return ReadJointsCsv(JoinPath(dir_, kTruthJoints), truth);
}

}  // namespace mocap
