#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"

namespace mocap {

// Dynamic meshes (the body) move every frame and make the silhouette; static meshes (floor, walls)
// are built once and only occlude.
enum class MeshKind { kDynamic, kStatic };

// Part label of pixels that show no labelled dynamic mesh.
constexpr uint8_t kNoPart = 255;

struct RenderOptions {
  // Cast a ray only through pixels whose x and y are multiples of `stride` (a grid fixed to the
  // image origin, so strided renders agree with the full one); the other pixels stay background.
  int stride = 1;
  // Region of interest in pixels, both corners inclusive; empty (the default) = the whole image.
  Eigen::AlignedBox2i roi;
  // Cast rays only inside the projections of the current bounds of the rendered meshes (of small
  // clusters of each mesh's triangles, in fact). Exact: no pixel outside can see them. The main
  // speed trick, since a body covers a small part of the image; static meshes such as a floor
  // cover the whole image (render with dynamic_only to leave them out).
  bool crop_to_bounds = true;
  // Ignore static meshes (render the body alone, as if the room were not there).
  bool dynamic_only = false;
  // Which maps to produce; the maps not asked for are left empty (0 x 0).
  bool output_depth = true;      // depth and depth_mm
  bool output_labels = true;     // silhouette and part
  bool output_triangles = true;  // triangle, mesh and barycentric
  bool output_normals = false;   // normal
  // Rays per Embree query: 1 (rtcIntersect1), 8 or 16 (coherent packets of 4 x 2 / 4 x 4 pixels).
  // 16 is the fastest here (docs/rendering.md).
  int packet_size = 16;
  // Threads over image rows (TBB). One by default: the tracker already renders cameras in parallel.
  int threads = 1;

  Status Validate() const;
};

// The per-pixel results of Render(), all sized to the camera image. Reuse one RenderMaps across
// calls: the buffers keep their capacity, so rendering does not allocate, and Render() resets to
// background only the pixels it may have written the time before instead of clearing whole images.
// So after writing into the maps yourself, call Invalidate(): the next Render() then resets them
// whole. (Copies carry the bookkeeping along and stay correct.)
struct RenderMaps {
  FloatImage depth;       // metres along the optical axis (camera z) of the nearest hit; 0 = none
  DepthImage depth_mm;    // the same in millimetres rounded, as a sensor reports it; 0 = none or
                          // outside 1..65535 mm
  LabelImage silhouette;  // 1 where a dynamic mesh is the nearest hit, else 0
  LabelImage part;        // vertex label of the hit triangle's vertex with the largest barycentric
                          // weight; kNoPart for background, static meshes and unlabelled meshes
  IndexImage triangle;    // index of the hit triangle within its mesh; -1 = none
  IndexImage mesh;        // id of the hit mesh (as returned by AddMesh); -1 = none
  // Embree's (u, v) on the hit triangle: hit = (1-u-v) p0 + u p1 + v p2; (0, 0) = none.
  Image<Eigen::Vector2f> barycentric;
  // Unit face normal of the hit triangle in the camera frame, along (p1-p0) x (p2-p0): outward
  // for meshes counter-clockwise seen from outside, and NOT flipped towards the camera (a back
  // face has normal . ray > 0). (0, 0, 0) = none.
  Image<Eigen::Vector3f> normal;

  void Invalidate() { written_known_ = false; }
  // Every image 0 x 0 with its memory kept, as if never rendered: a later Render() of the same
  // size allocates nothing (Tracker::WarmUpMaps touches the maps' memory this way).
  void ClearKeepingMemory() {
    depth.ResizeKeep(0, 0);
    depth_mm.ResizeKeep(0, 0);
    silhouette.ResizeKeep(0, 0);
    part.ResizeKeep(0, 0);
    triangle.ResizeKeep(0, 0);
    mesh.ResizeKeep(0, 0);
    barycentric.ResizeKeep(0, 0);
    normal.ResizeKeep(0, 0);
    Invalidate();
  }
  // Rays the last Render() cast: the size of its crop, for benchmarks and tuning.
  int64_t rays_cast() const { return rays_cast_; }

 private:
  friend class Renderer;
  bool written_known_ = false;  // whether `written_rows_` is trustworthy
  int64_t rays_cast_ = 0;
  // Per image row, the first and last pixel the last Render() may have changed (none when
  // first > last). Render() also uses it for the rows' ray spans, so it needs no buffer of its own.
  std::vector<Eigen::Vector2i> written_rows_;
  // Scratch for Render(): 1 where a pixel's ray may hit a cropped mesh; all 0 between calls.
  std::vector<uint8_t> coverage_;
};

// Ray casting of triangle meshes into pinhole cameras with Embree. Build once (AddMesh), then per
// frame UpdateVertices + Commit (a BVH refit) and Render into every camera.
class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Adds a mesh (metres, world frame; triangles are vertex indices) and returns its id (0, 1, ...).
  // `vertex_labels`, if given, holds one part label per vertex (used for dynamic meshes only).
  // Indices must be in range and sizes must agree (CHECKed). Call Commit() before rendering.
  int AddMesh(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles, MeshKind kind,
              const std::vector<uint8_t>* vertex_labels = nullptr);

  // New positions for a mesh's vertices (same count, same triangles). Writes straight into
  // Embree's vertex buffer without allocating; takes effect at the next Commit().
  void UpdateVertices(int mesh_id, const Eigen::Matrix3Xd& vertices);

  // Builds the BVH after AddMesh, refits it after UpdateVertices.
  void Commit();

  // Renders every mesh into the camera. Thread-safe: concurrent calls with different maps are fine
  // (but not concurrent with AddMesh / UpdateVertices / Commit). The camera must be valid.
  void Render(const Camera& camera, const RenderOptions& options, RenderMaps* maps) const;

  // Bounds of the current vertices of all meshes, or of the dynamic ones only; empty if none.
  Eigen::AlignedBox3d Bounds(bool dynamic_only) const;

  int num_meshes() const;
  MeshKind mesh_kind(int mesh_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocap
