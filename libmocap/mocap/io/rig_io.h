#pragma once

// The camera rig of a sequence (SEQ/rig.yaml, DESIGN.md §5) and the built-in two-Kinect rig of
// DESIGN.md §8. (Issue 3, ready for the simulator.) yaml-cpp is used only in rig_io.cc.
//
// File form (4x4 matrices row-major; reading also accepts a flat list of 16 numbers):
//   fps: 30
//   cameras:
//     - name: cam0
//       depth: {width: 640, height: 480, fx: 580, fy: 580, cx: 319.5, cy: 239.5,
//               distortion: [0, 0, 0, 0, 0], scale: 0.001}
//       color: {registered: true}          # or {width, height, fx, fy, cx, cy, distortion,
//                                          #     depth_from_color: 4x4}; no key = no colour
//       world_from_camera: [[1,0,0,0], [0,1,0,0], [0,0,1,0], [0,0,0,1]]
// See docs/sequence_format.md for every rule.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

struct RigCamera {
  // Name (also the camera's folder in a sequence), depth intrinsics and world_from_camera.
  Camera camera;
  // Metres per depth unit in the PNGs; 0.001 is millimetres (DESIGN.md §3).
  double depth_scale = 0.001;
  // True when the camera has a colour stream.
  bool has_color = false;
  // True when colour is registered to depth (same pixel grid; `color` then equals the depth
  // intrinsics and depth_from_color is the identity).
  bool color_registered = true;
  CameraIntrinsics color;
  Eigen::Isometry3d depth_from_color = Eigen::Isometry3d::Identity();
  // False when rig.yaml has no world_from_camera for this camera (an uncalibrated rig, e.g. from
  // mocap-convert; mocap-calibrate fills it in). world_from_camera is then the identity.
  bool has_extrinsics = true;
};

struct CameraRig {
  double fps = 30;  // frames per second of the depth streams
  std::vector<RigCamera> cameras;

  // Index of the camera with this name, or -1.
  int FindCamera(const std::string& name) const;
};

struct RigReadOptions {
  // A camera without world_from_camera is an error (true) or gets the identity and
  // has_extrinsics = false (false; for tools that calibrate the rig).
  bool require_extrinsics = true;
  // A camera without a `depth` block is an error (false) or gets the Kinect v1 intrinsics
  // (CameraIntrinsics::KinectV1, millimetre depth) with a warning naming the file and the camera
  // (true; mocap-calibrate's rigs may hold nothing but the camera names).
  bool default_intrinsics = false;
};

// Reads rig.yaml. Every error is one line naming the file and the key, e.g.
// "SEQ/rig.yaml: cameras[1].depth.fx: missing key".
Status ReadRig(const std::string& path, CameraRig* rig, const RigReadOptions& options = {});
// The same over YAML text; `name` stands for the file name in messages.
Status ParseRigYaml(const std::string& name, const std::string& yaml, CameraRig* rig,
                    const RigReadOptions& options = {});
// Checks a rig in memory with the rules ReadRig applies (valid intrinsics, rigid transforms,
// unique folder-safe names, fps > 0, at least one camera). `context` prefixes messages.
Status ValidateRig(const CameraRig& rig, const std::string& context);
// Writes rig.yaml atomically (after ValidateRig). Numbers are written so they read back exactly.
Status WriteRig(const std::string& path, const CameraRig& rig,
                const std::string& writer = "libmocap");
// The first line of a rig file written by `writer` ("# libmocap camera rig, written by W"): the
// marker by which a tool knows a rig file it may replace (RigFileKind).
std::string RigFileMarker(const std::string& writer);
OutputKind RigFileKind(const std::string& writer);
// Writes a rig file that replaces only a rig file of the same writer (or nothing).
Status ReplaceRigFile(const std::string& path, const CameraRig& rig, const std::string& writer);
std::string RigToYaml(const CameraRig& rig);

// world_from_camera of a camera at `position` looking at `target`, OpenCV axes (x right, y down,
// z forward), with world `up` appearing upwards in the image. When the view direction is
// parallel to `up`, another up (world +Z, else +X) is used instead of failing.
Eigen::Isometry3d MakeLookAtCamera(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up = Eigen::Vector3d::UnitY());

// DESIGN.md §8: two Kinect v1 depth cameras ("cam0", "cam1"; KinectV1 intrinsics, registered
// colour, 30 fps) 2.5 m from the subject's centre (0, 1, 0), 1.0 m high, 90° apart at ±45°
// around the subject's facing direction +Z: cam0 at (+1.768, 1, 1.768) (the subject's left
// front), cam1 at (-1.768, 1, 1.768); both look at (0, 1, 0).
CameraRig TwoKinectRig();

// "builtin:two-kinect" or the path of a rig.yaml.
Status ParseRigSpec(const std::string& spec, CameraRig* rig, const RigReadOptions& options = {});

}  // namespace mocap
