// Tracks a sequence folder and writes its result folder: what mocap-track does, as a program of
// one's own (docs/architecture.md, "Using the library").
#include <iostream>

#include "mocap/body/body_io.h"
#include "mocap/io/result_io.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/tracking/sequence_tracker.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: track_sequence SEQ RESULT\n";
    return 2;
  }
  mocap::SequenceFrameSource source;
  mocap::BodyModel body;
  mocap::SequenceTrackingResult result;
  mocap::Status status = source.Open(argv[1]);
  if (status.ok()) status = mocap::LoadBody("builtin:default", "", &body);
  if (status.ok()) status = mocap::TrackSequence(&source, body, {}, nullptr, &result);
  if (status.ok()) {
    status = mocap::WriteResultFolder(argv[2], mocap::MakeResultFolder(body.skeleton, result));
  }
  if (!status.ok()) {
    std::cerr << "track_sequence: " << status.message() << "\n";
    return 1;
  }
  std::cout << result.summary.BriefReport() << "\n";
}
