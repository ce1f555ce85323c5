// Body folders (body/body_io.h): the first byte picks one file of a valid body folder
// (skeleton.yaml, mesh.ply, skinning.csv with the labels, confidence.csv), the rest of the bytes
// replace it, and ReadBodyFolder reads the folder. A small template body (3000-6000 vertices) keeps
// the unchanged files cheap to read.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "fuzz_util.h"
#include "mocap/body/body_io.h"
#include "mocap/body/template_body.h"
#include "mocap/io/file_util.h"

namespace {

const char* const kFiles[] = {mocap::kSkeletonFileName, mocap::kMeshFileName,
                              mocap::kSkinningFileName, mocap::kConfidenceFileName};

std::string MakeBody() {
  using namespace mocap;
  const std::string dir = JoinPath(mocap::fuzz::ScratchDir(), "body");
  // Small templates are not always closed (docs/body_template.md): take the first that is.
  BodyModel body;
  Status status;
  for (const int vertices : {3000, 4000, 5000, 6000}) {
    TemplateBodyOptions options;
    options.target_vertices = vertices;
    options.num_threads = 1;
    status = MakeTemplateBody(BodyShape(), options, &body);
    if (status.ok()) break;
  }
  if (status.ok()) status = WriteBodyFolder(dir, body);
  if (!status.ok()) {
    std::fprintf(stderr, "fuzz: cannot make the body folder: %s\n", status.message().c_str());
    std::abort();
  }
  return dir;
}

std::string* body_dir = nullptr;

}  // namespace

// Building the template takes seconds under the sanitizers: here, not in the first input's time.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  body_dir = new std::string(MakeBody());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string& dir = *body_dir;
  if (size == 0) return 0;
  const std::string name = kFiles[data[0] % 4];
  const std::string path = JoinPath(dir, name);
  std::string original;
  const bool existed = ReadFile(path, &original).ok();
  fuzz::WriteScratchFile("body/" + name, fuzz::Bytes(data + 1, size - 1));
  BodyModel body;
  fuzz::CheckMessage(ReadBodyFolder(dir, &body), dir);
  if (existed) {
    fuzz::WriteScratchFile("body/" + name, original);
  } else {
    std::filesystem::remove(path);
  }
  return 0;
}
