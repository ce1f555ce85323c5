// CSV (io/csv.h) and the CSV tracks on top of it: the bytes as a plain CSV (every field through
// the typed getters), as joints.csv and poses.csv (io/motion_csv.h) and as a body's poses CSV
// (body/motion.h, ReadMotionCsv).
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/body/motion.h"
#include "mocap/body/skeleton.h"
#include "mocap/io/csv.h"
#include "mocap/io/motion_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string text(fuzz::Bytes(data, size));
  {
    CsvReader csv;
    Status status = csv.OpenText("in.csv", text);
    fuzz::CheckMessage(status, "in.csv");
    for (bool end = false; status.ok();) {
      status = csv.Next(&end);
      fuzz::CheckMessage(status, "in.csv");
      if (!status.ok() || end) break;
      for (int c = 0; c < static_cast<int>(csv.header().size()); ++c) {
        double d = 0;
        int64_t i = 0;
        int small = 0;
        fuzz::CheckMessage(csv.GetDouble(c, &d), "in.csv");
        fuzz::CheckMessage(csv.GetInt(c, &i), "in.csv");
        fuzz::CheckMessage(csv.GetInt(c, &small), "in.csv");
      }
    }
  }
  const std::string path = fuzz::WriteScratchFile("track.csv", text);
  JointTrack joints;
  fuzz::CheckMessage(ReadJointsCsv(path, &joints), path);
  PoseTrack poses;
  fuzz::CheckMessage(ReadPosesCsv(path, &poses), path);
  static const Skeleton skeleton;
  Motion motion;
  fuzz::CheckMessage(ReadMotionCsv(path, skeleton, &motion), path);
  return 0;
}
