#pragma once

// Motions authored in the project (no external data), for tests, demos and synthetic sequences
// ("builtin:NAME" wherever a motion is read). Each is keyframed in our DoF names with C2-smooth
// interpolation (quintic ease between keys, smooth periodic terms for stepping and waving), stays
// within the joint limits, and is placed so that its feet stand on the floor y = 0: the root
// height follows from the legs' forward kinematics (a smooth minimum over the heels, balls and
// toes of both feet: exact for a flat foot, within 4 mm otherwise), and where both feet are planted
// the root also moves horizontally so that they do not slide. 30 frames per second; 4 to 10 s each.
//
//   arms-cross   stands, crosses the arms in front of the chest, holds, uncrosses (6 s)
//   turn-360     marches in place while turning a full circle to its left (10 s)
//   squat-stand  squats down with the arms forward and stands up again (6 s)
//   swing        a right-handed, baseball-like swing: stance, load, swing, follow-through (6 s)
//   wave         raises the right hand and waves (5 s)
//   scan-pose    holds the A-pose for 2 s, then turns slowly a half circle (8 s)
//
// The root rotation vector is kept continuous in time, so its length may exceed pi (turn-360 ends
// at 2 pi about +Y).

#include <string>
#include <vector>

#include "mocap/body/motion.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"

namespace mocap {

std::vector<std::string> BuiltinMotionNames();

// Fails (naming the known motions) for an unknown name.
Status MakeBuiltinMotion(const std::string& name, const Skeleton& skeleton, Motion* motion);

}  // namespace mocap
