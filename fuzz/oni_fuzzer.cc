// .oni recordings (sensor/oni_writer.h): InspectOniFile walks every record before OpenNI's player
// is allowed to see a file, so it must survive anything.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "mocap/sensor/oni_writer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string path = fuzz::WriteScratchFile("in.oni", fuzz::Bytes(data, size));
  OniFileInfo info;
  fuzz::CheckMessage(InspectOniFile(path, &info), path);
  return 0;
}
