// Sequence folders (io/sequence.h): the bytes as cam0/frames.csv of a one-camera sequence whose
// rig.yaml and images are valid; SequenceReader::Open with and without the file checks, then the
// first frames' images are read as mocap-track would.
#include <algorithm>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"

namespace {

// SEQ/rig.yaml (4x3 camera with registered colour) and one depth and colour image.
std::string MakeSequence() {
  using namespace mocap;
  const std::string dir = JoinPath(fuzz::ScratchDir(), "seq");
  CameraRig rig;
  RigCamera camera;
  camera.camera.name = "cam0";
  camera.camera.intrinsics.width = 4;
  camera.camera.intrinsics.height = 3;
  camera.camera.intrinsics.fx = camera.camera.intrinsics.fy = 4;
  camera.camera.intrinsics.cx = 1.5;
  camera.camera.intrinsics.cy = 1;
  camera.has_color = true;
  camera.color_registered = true;
  camera.color = camera.camera.intrinsics;
  rig.cameras.push_back(camera);
  const std::string camera_dir = JoinPath(dir, "cam0");
  if (!EnsureDirectory(JoinPath(camera_dir, "depth")).ok() ||
      !EnsureDirectory(JoinPath(camera_dir, "color")).ok() ||
      !WriteRig(JoinPath(dir, "rig.yaml"), rig).ok() ||
      !WriteDepthPng(JoinPath(camera_dir, "depth/000000.png"), DepthImage(4, 3, 1000)).ok() ||
      !WriteColorPng(JoinPath(camera_dir, "color/000000.png"), ColorImage(4, 3, Rgb8{1, 2, 3}))
           .ok())
    std::abort();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  static const std::string dir = MakeSequence();
  fuzz::WriteScratchFile("seq/cam0/frames.csv", fuzz::Bytes(data, size));
  for (const bool check_files : {true, false}) {
    SequenceReaderOptions options;
    options.check_files = check_files;
    SequenceReader reader;
    const Status status = reader.Open(dir, options);
    fuzz::CheckMessage(status, dir);
    if (!status.ok()) continue;
    DepthImage depth;
    ColorImage color;
    for (int i = 0; i < std::min(reader.num_frames(0), 3); ++i) {
      fuzz::CheckMessage(reader.ReadDepthAt(0, i, &depth), dir);
      fuzz::CheckMessage(reader.ReadColorAt(0, i, &color), dir);
    }
  }
  return 0;
}
