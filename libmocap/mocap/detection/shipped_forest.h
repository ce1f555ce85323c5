#pragma once

// Where the shipped body-part forest of the pose detector is (docs/detection.md): the file
// automatic initialisation uses when no other is given.

#include <string>

namespace mocap {

constexpr const char* kShippedForestFileName = "parts.forest";

// $MOCAP_DETECTOR when set; else share/mocap/parts.forest beside the running program's
// installation (../share/mocap from its bin/) or under the library's install prefix; else the
// source tree's data/detector copy (for programs run from the build tree). "" when none exists.
std::string FindShippedForest();

}  // namespace mocap
