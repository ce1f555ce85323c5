#pragma once

// The capture region of a rig (docs/detection.md): where its cameras look, and the cut of a
// depth image to a vertical cylinder around that point. Without a learned background this is
// how detection and scanning find the person: the walls of a room go, a person standing near
// the centre stays.

#include <vector>

#include <Eigen/Core>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"

namespace mocap {

// The point the cameras look at: nearest (least squares) to every optical axis; with one camera
// (or parallel axes) 2.5 m in front of the first. Detection looks for the person around it.
Eigen::Vector3d CaptureCentre(const std::vector<Camera>& cameras);

// Zeroes the depth (uint16 mm, the camera's size) of every pixel whose world point lies farther
// than radius_m from the vertical through `centre`: the walls of a room go, a person standing
// near the centre stays. The background-free foreground of detection.
void KeepInsideCaptureCylinder(const Camera& camera, const Eigen::Vector3d& centre, double radius_m,
                               DepthImage* depth_mm);

}  // namespace mocap
