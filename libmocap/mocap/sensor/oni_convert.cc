#include "mocap/sensor/oni_convert.h"

#include <memory>

#include "mocap/io/sequence.h"
#include "mocap/sensor/openni_source.h"

namespace mocap {

constexpr const char* kConvertWriter = "mocap-convert";

Status ConvertOniToSequence(const std::vector<std::string>& inputs, const std::string& out_dir,
                            const OniConvertOptions& options, OniConvertSummary* summary) {
  if (inputs.empty()) return Status::Error("no input recordings");
  std::vector<std::unique_ptr<OpenNiFrameSource>> sources;
  CameraRig rig;
  if (!options.rig_path.empty()) {
    RigReadOptions rig_options;
    rig_options.require_extrinsics = false;
    MOCAP_RETURN_IF_ERROR(ReadRig(options.rig_path, &rig, rig_options));
    if (rig.cameras.size() != inputs.size()) {
      return Status::Error(options.rig_path + ": has " + std::to_string(rig.cameras.size()) +
                           " cameras for " + std::to_string(inputs.size()) + " recordings");
    }
  }
  int total_frames = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    OpenNiSourceOptions source_options;
    source_options.camera_name = "cam" + std::to_string(i);
    source_options.read_color = options.color;
    auto source = std::make_unique<OpenNiFrameSource>();
    MOCAP_RETURN_IF_ERROR(source->Open(inputs[i], source_options));
    const RigCamera& found = source->rig().cameras[0];
    if (options.rig_path.empty()) {
      if (i == 0) rig.fps = source->rig().fps;
      RigCamera camera = found;
      camera.has_extrinsics = i == 0;  // camera 0 defines the world until calibration
      rig.cameras.push_back(camera);
    } else {
      RigCamera& given = rig.cameras[i];
      const CameraIntrinsics& k = given.camera.intrinsics;
      if (k.width != found.camera.intrinsics.width || k.height != found.camera.intrinsics.height) {
        return Status::Error(inputs[i] + ": depth is " +
                             std::to_string(found.camera.intrinsics.width) + "x" +
                             std::to_string(found.camera.intrinsics.height) + ", " +
                             options.rig_path + " says " + std::to_string(k.width) + "x" +
                             std::to_string(k.height) + " for camera '" + given.camera.name + "'");
      }
      if (!found.has_color) given.has_color = false;
    }
    total_frames += std::max(0, source->num_frames());
    sources.push_back(std::move(source));
  }

  // Written beside out_dir and swapped in at the end; only a sequence of ours is replaced.
  StagedFolder staged;
  MOCAP_RETURN_IF_ERROR(staged.Begin(out_dir, SequenceFolderKind(kConvertWriter)));
  SequenceWriter writer;
  SequenceWriterOptions writer_options;
  writer_options.writer = kConvertWriter;
  MOCAP_RETURN_IF_ERROR(writer.Open(staged.folder(), rig, writer_options));
  OniConvertSummary result;
  result.frames.assign(inputs.size(), 0);
  result.dropped_frames.assign(inputs.size(), 0);
  MultiFrame frame;
  int done = 0;
  for (size_t i = 0; i < sources.size(); ++i) {
    int64_t previous = -1;
    while (true) {
      bool end = false;
      MOCAP_RETURN_IF_ERROR(sources[i]->Next(&frame, &end));
      if (end) break;
      const CameraFrame& camera = frame.cameras[0];
      // Strictly increasing timestamps for frames.csv, even if a recording repeats one.
      const int64_t timestamp = std::max(camera.timestamp_us, previous + 1);
      previous = timestamp;
      const bool color = camera.has_color && rig.cameras[i].has_color;
      MOCAP_RETURN_IF_ERROR(writer
                                .AddFrame(static_cast<int>(i), frame.index, timestamp, camera.depth,
                                          color ? &camera.color : nullptr)
                                .WithContext(inputs[i]));
      ++result.frames[i];
      if (options.progress) options.progress(++done, total_frames);
    }
    result.dropped_frames[i] = sources[i]->dropped_frames();
    sources[i].reset();  // release the player before opening the next
  }
  MOCAP_RETURN_IF_ERROR(writer.Close());
  MOCAP_RETURN_IF_ERROR(staged.Commit());
  for (const RigCamera& camera : rig.cameras) result.needs_calibration |= !camera.has_extrinsics;
  result.rig = rig;
  if (summary) *summary = std::move(result);
  return Status::Ok();
}

}  // namespace mocap
