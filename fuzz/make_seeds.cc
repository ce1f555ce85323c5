// Writes the seed files that no command-line tool writes, with the library's own writers
// (docs/fuzzing.md lists the tools that write the others): a short BVH of our skeleton, the
// issue-15 BVH that claims 10^8 frames of nothing, a small .oni recording with colour, and small
// PLY meshes. Usage: fuzz_make_seeds OUT_DIR (creates OUT_DIR/<parser>/...).
#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "mocap/body/body_io.h"
#include "mocap/body/builtin_motions.h"
#include "mocap/body/motion.h"
#include "mocap/io/file_util.h"
#include "mocap/sensor/oni_writer.h"

namespace mocap {
namespace {

Status WriteSeeds(const std::string& out) {
  for (const char* parser : {"bvh", "oni", "body_folder"})
    MOCAP_RETURN_IF_ERROR(EnsureDirectory(JoinPath(out, parser)));
  // Three frames of a built-in motion as our BVH (what mocap-track writes as motion.bvh).
  const Skeleton skeleton;
  Motion motion;
  MOCAP_RETURN_IF_ERROR(MakeBuiltinMotion("wave", skeleton, &motion));
  motion.poses.resize(3);
  MOCAP_RETURN_IF_ERROR(WriteMotionBvh(JoinPath(out, "bvh/wave_3_frames.bvh"), skeleton, motion));
  MotionBvhOptions centimetres;
  centimetres.units_per_metre = 100;
  motion.poses.resize(1);
  MOCAP_RETURN_IF_ERROR(
      WriteMotionBvh(JoinPath(out, "bvh/wave_1_frame_cm.bvh"), skeleton, motion, centimetres));

  // A 4x3 recording, two depth frames and their colour.
  CameraIntrinsics k;
  k.width = 4;
  k.height = 3;
  k.fx = k.fy = 3;
  k.cx = 1.5;
  k.cy = 1;
  OniWriterOptions options;
  options.with_color = true;
  OniWriter writer;
  MOCAP_RETURN_IF_ERROR(writer.Open(JoinPath(out, "oni/4x3_two_frames.oni"), k, options, &k));
  for (int f = 0; f < 2; ++f) {
    MOCAP_RETURN_IF_ERROR(
        writer.AddDepth(DepthImage(4, 3, static_cast<uint16_t>(1000 + f)), 1000 + 33333 * f));
    MOCAP_RETURN_IF_ERROR(
        writer.AddColor(ColorImage(4, 3, Rgb8{10, 20, static_cast<uint8_t>(f)}), 1300 + 33333 * f));
  }
  MOCAP_RETURN_IF_ERROR(writer.Close());

  // A tetrahedron as binary PLY (our writer), prefixed with the body_folder harness's selector
  // byte 1 (mesh.ply).
  Eigen::Matrix3Xd vertices(3, 4);
  vertices << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3Xi triangles(3, 4);
  triangles << 0, 0, 0, 1, 2, 1, 3, 2, 1, 3, 2, 3;
  const std::string ply = JoinPath(out, "tetrahedron.ply");
  MOCAP_RETURN_IF_ERROR(WritePlyMesh(ply, vertices, triangles));
  std::string bytes;
  MOCAP_RETURN_IF_ERROR(ReadFile(ply, &bytes));
  std::remove(ply.c_str());
  return WriteFileAtomically(JoinPath(out, "body_folder/mesh_tetrahedron_binary.ply"),
                             std::string(1, '\x01') + bytes);
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR\n");
    return 2;
  }
  const mocap::Status status = mocap::WriteSeeds(argv[1]);
  if (!status.ok()) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", status.message().c_str());
    return 1;
  }
  return 0;
}
