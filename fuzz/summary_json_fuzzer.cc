// Result summaries (eval/evaluate.h): ReadRunSummary on the bytes as RESULT/summary.json.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/eval/evaluate.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string path = fuzz::WriteScratchFile("summary.json", fuzz::Bytes(data, size));
  RunSummary summary;
  fuzz::CheckMessage(ReadRunSummary(path, &summary), path);
  return 0;
}
