#pragma once

// glTF 2.0 of a tracked subject (docs/outputs.md, "glTF"): the body's rest mesh skinned to its
// skeleton (one node per part, ≤ 4 joints per vertex, inverse bind matrices) and the motion as an
// animation (a rotation channel per part and the root's translation, keyed at every tracked frame,
// time in seconds from the first). Metres, +Y up, the subject's rest facing +Z: glTF's own axes.
// Serialised with tinygltf (kept out of this header).

#include <string>
#include <vector>

#include "mocap/body/body_model.h"
#include "mocap/core/status.h"

namespace mocap {

// asset.generator of our files: what marks a glTF as ours.
constexpr const char* kGltfGenerator = "libmocap mocap-export";

struct GltfExportOptions {
  bool binary = true;                // one .glb; false: a .gltf (JSON) referring to a separate .bin
  std::string bin_uri = "body.bin";  // the .bin's name as the .gltf refers to it
  std::string name = "subject";      // the mesh, skin and animation names
};

struct GltfFiles {
  std::string main;  // the .glb bytes, or the .gltf JSON text
  std::string bin;   // the .bin bytes (empty for .glb)
};

// `times` in seconds (strictly increasing), one per pose. Errors: sizes that disagree, times
// that do not increase, a body that fails BodyModel::Validate.
Status MakeGltf(const BodyModel& body, const std::vector<double>& times,
                const std::vector<BodyPose>& poses, const GltfExportOptions& options,
                GltfFiles* files);

// asset.generator of a .gltf (JSON) or .glb file's bytes; "" when it is neither or has none.
std::string GltfGenerator(const std::string& bytes);
// buffers[0].uri of a .gltf's JSON ("" when none).
std::string GltfBufferUri(const std::string& bytes);

}  // namespace mocap
