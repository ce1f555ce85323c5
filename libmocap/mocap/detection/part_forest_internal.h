#pragma once

// What the three parts of the part forest (part_forest.cc: inference, part_forest_io.cc: the file
// format, part_forest_training.cc: training) must agree on. Not part of the public API.

#include "mocap/detection/part_forest.h"

namespace mocap {
namespace part_forest_internal {

constexpr int kMaxThresholds = 255;
// Offsets are divided by max(d, kMinDepth), which bounds them (and keeps FastRound exact).
constexpr float kMinDepth = 0.1f;

// Round to nearest for |v| < 16384 without a libm call (the offsets are bounded, see kMinDepth).
inline int FastRound(float v) { return static_cast<int>(v + 16384.5f) - 16384; }

}  // namespace part_forest_internal
}  // namespace mocap
