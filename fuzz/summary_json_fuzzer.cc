// Result summaries (io/result_io.h): ReadTrackingSummary on the bytes as RESULT/summary.json.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/io/result_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string path = fuzz::WriteScratchFile("summary.json", fuzz::Bytes(data, size));
  TrackingSummary summary;
  fuzz::CheckMessage(ReadTrackingSummary(path, &summary), path);
  return 0;
}
