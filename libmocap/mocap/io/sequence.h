#pragma once

// Sequence folders (DESIGN.md §5; the exact form is in docs/sequence_format.md):
//   SEQ/rig.yaml, SEQ/<cam>/frames.csv (index,timestamp_us,depth,color),
//   SEQ/<cam>/depth/000000.png (uint16 mm), SEQ/<cam>/color/000000.png (optional),
//   SEQ/truth/joints.csv (optional).
// (Issue 3, ready for the simulator.)

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"

namespace mocap {

// One row of SEQ/<cam>/frames.csv. Paths are relative to SEQ/<cam>; color is "" when the frame
// has no colour image.
struct SequenceFrame {
  int index = 0;
  int64_t timestamp_us = 0;
  std::string depth;
  std::string color;
};

struct SequenceWriterOptions {
  // The tool named in SEQ/sequence.yaml, the marker of a sequence folder of ours: only the same
  // writer may replace the folder later (SequenceFolderKind).
  std::string writer = "libmocap";
  // Threads that encode and write the PNGs in the background, so that AddFrame returns while
  // its images are still being written (PNG encoding is the slow part); 0 writes them inside
  // AddFrame.
  int write_threads = 2;
  // At most this many AddFrame calls may have images still waiting to be written (each holds a
  // copy of its images); AddFrame waits for a free place, which bounds the memory.
  int max_pending_frames = 8;
};

// Writes a new sequence folder (absent or empty; to replace a sequence, write into a StagedFolder
// of SequenceFolderKind, atomic_output.h). Open() creates SEQ/ and writes rig.yaml; AddFrame()
// checks its input and has the PNGs written (in the background by default, see
// SequenceWriterOptions); Close() waits for them and writes every frames.csv, truth/joints.csv and
// last sequence.yaml (the marker naming the writer and every entry it wrote). Every file is written
// atomically. A background write that fails is reported, naming the file, by the next AddFrame
// and by Close (no frames.csv is written then); nothing more is written after it. Not
// thread-safe: call from one thread.
class SequenceWriter {
 public:
  SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  // Closes the sequence if still open (waits for the background writes; errors are logged).
  ~SequenceWriter();

  Status Open(const std::string& dir, const CameraRig& rig,
              const SequenceWriterOptions& options = {});

  // Writes SEQ/<cam>/depth/<frame_index, 6 digits>.png and, when `color` is given and the rig's
  // camera has colour, SEQ/<cam>/color/<...>.png. Frame indices and timestamps must increase per
  // camera; image sizes must match the rig's intrinsics.
  Status AddFrame(int camera_index, int frame_index, int64_t timestamp_us, const DepthImage& depth,
                  const ColorImage* color = nullptr);

  // Ground truth for SEQ/truth/joints.csv, written by Close().
  void SetTruth(const JointTrack& truth);

  // Waits for every image, then writes the frames.csv files and the truth; the writer can then
  // be opened again.
  Status Close();

  bool is_open() const { return open_; }
  const std::string& dir() const { return dir_; }
  const CameraRig& rig() const { return rig_; }

 private:
  struct Background;  // the worker threads and their queue (sequence.cc)

  bool open_ = false;
  std::string dir_;
  std::string writer_;
  CameraRig rig_;
  std::vector<std::vector<SequenceFrame>> frames_;
  bool has_truth_ = false;
  JointTrack truth_;
  std::unique_ptr<Background> background_;  // null when writing inside AddFrame
};

struct SequenceReaderOptions {
  // Passed to ReadRig: false lets an uncalibrated rig (no world_from_camera) through.
  bool require_extrinsics = true;
  // Passed to ReadRig: true gives a camera without depth intrinsics the Kinect v1 ones.
  bool default_intrinsics = false;
  // Check at Open() that every listed PNG exists and that each camera's first depth (and colour)
  // image has the rig's size and the right type. Every read checks its own image again.
  bool check_files = true;
};

// Reads a sequence folder. Open() validates rig.yaml, every frames.csv (well-formed rows,
// increasing indices and timestamps, safe relative paths), that every rig camera has a folder
// and no folder with a frames.csv is missing from the rig; images are checked on reading (size
// against the rig, type). Const methods are safe to call from several threads.
class SequenceReader {
 public:
  Status Open(const std::string& dir, const SequenceReaderOptions& options = {});

  const std::string& dir() const { return dir_; }
  const CameraRig& rig() const { return rig_; }
  int num_cameras() const { return static_cast<int>(rig_.cameras.size()); }
  int num_frames(int camera) const;
  const std::vector<SequenceFrame>& frames(int camera) const;
  // Position (row) of the frame with this index in the camera's list, or -1.
  int FindFrame(int camera, int frame_index) const;

  // By frame index (the `index` column); an error when the camera has no such frame.
  Status ReadDepth(int camera, int frame_index, DepthImage* depth) const;
  Status ReadColor(int camera, int frame_index, ColorImage* color) const;
  // By position in frames(camera). Depth comes back in millimetres whatever the rig's scale.
  Status ReadDepthAt(int camera, int position, DepthImage* depth) const;
  Status ReadColorAt(int camera, int position, ColorImage* color) const;

  // SEQ/<cam>/<relative> for a frame's file.
  std::string CameraPath(int camera, const std::string& relative) const;

  bool has_truth() const;
  Status ReadTruth(JointTrack* truth) const;  // SEQ/truth/joints.csv

 private:
  std::string dir_;
  CameraRig rig_;
  std::vector<std::vector<SequenceFrame>> frames_;
};

// Where a result came from: enough to tell whether a truth folder is the same recording.
struct SourceIdentity {
  std::string path;         // the source as the tool was given it
  std::string frames_hash;  // the recording: every camera's frames.csv (or the .oni files)
  std::string rig_hash;     // its calibration: rig.yaml
  bool empty() const { return path.empty() && frames_hash.empty() && rig_hash.empty(); }
};

// Sequence folders written by `writer` (SequenceWriterOptions::writer): an existing folder is
// replaceable when it is empty, or when its sequence.yaml names this writer and the folder holds
// nothing but the entries sequence.yaml lists (a file a user added is never lost).
OutputKind SequenceFolderKind(const std::string& writer);

// The identity of the sequence folder `dir`: its path as given, and FNV-1a 64-bit hashes (hex)
// of every camera's frames.csv in rig order and of rig.yaml. Errors: unreadable files.
Status ComputeSequenceIdentity(const std::string& dir, SourceIdentity* identity);

// The standard file names: "depth/000042.png", "color/000042.png", "frames.csv".
std::string DepthFrameName(int frame_index);
std::string ColorFrameName(int frame_index);

}  // namespace mocap
