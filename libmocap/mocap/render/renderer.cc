#include "mocap/render/renderer.h"

#include <embree3/rtcore.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <glog/logging.h>

#include "mocap/core/parallel.h"

namespace mocap {
namespace {

// Geometry masks: rays with kMaskDynamic see only the dynamic meshes (dynamic_only).
constexpr unsigned kMaskDynamic = 1u;
constexpr unsigned kMaskStatic = 2u;

// A mesh is cut into about this many clusters of nearby triangles; the union of the clusters'
// projected bounds is a much tighter crop than the projection of the mesh's bounds (a body's box
// seen from 2.5 m covers ~6x the pixels the body does).
constexpr int kClustersPerMesh = 256;
constexpr int kMinClusterTriangles = 32;

// Per-pixel undistorted normalised ray directions (x/z, y/z) of one set of intrinsics. A ray with
// direction (x/z, y/z, 1) in the camera frame hits at t = z, so Embree's t is the depth itself.
// Without distortion x/z depends on the column only and y/z on the row only: two small arrays
// instead of a 2.4 MB table to stream through.
struct RayTable {
  CameraIntrinsics intrinsics;
  bool separable = false;
  std::vector<float> column_x, row_y;    // separable: x/z per column, y/z per row
  std::vector<float> xy;                 // otherwise: 2 per pixel, row-major
  Eigen::AlignedBox2d normalized_range;  // bounds of all rays

  Eigen::Vector2f Ray(int x, int y) const {
    if (separable) return {column_x[x], row_y[y]};
    const float* p = &xy[(static_cast<size_t>(y) * intrinsics.width + x) * 2];
    return {p[0], p[1]};
  }
};

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.distortion == b.distortion;
}

std::shared_ptr<const RayTable> MakeRayTable(const CameraIntrinsics& intrinsics) {
  auto table = std::make_shared<RayTable>();
  table->intrinsics = intrinsics;
  if (!intrinsics.HasDistortion()) {
    // The same arithmetic as Unproject.
    table->separable = true;
    for (int x = 0; x < intrinsics.width; ++x)
      table->column_x.push_back(static_cast<float>((x - intrinsics.cx) / intrinsics.fx));
    for (int y = 0; y < intrinsics.height; ++y)
      table->row_y.push_back(static_cast<float>((y - intrinsics.cy) / intrinsics.fy));
    table->normalized_range.extend(Eigen::Vector2d(table->column_x.front(), table->row_y.front()));
    table->normalized_range.extend(Eigen::Vector2d(table->column_x.back(), table->row_y.back()));
    return table;
  }
  table->xy.resize(static_cast<size_t>(intrinsics.width) * intrinsics.height * 2);
  for (int y = 0; y < intrinsics.height; ++y) {
    for (int x = 0; x < intrinsics.width; ++x) {
      const Eigen::Vector3d p = intrinsics.Unproject(Eigen::Vector2d(x, y), 1.0);  // undistorts
      const size_t i = (static_cast<size_t>(y) * intrinsics.width + x) * 2;
      table->xy[i] = static_cast<float>(p.x());
      table->xy[i + 1] = static_cast<float>(p.y());
      table->normalized_range.extend(Eigen::Vector2d(table->xy[i], table->xy[i + 1]));
    }
  }
  return table;
}

void OnEmbreeError(void* /*user*/, RTCError code, const char* message) {
  LOG(ERROR) << "Embree error " << static_cast<int>(code) << ": " << (message ? message : "");
}

// Inclusive pixel rectangle.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

PixelRect Intersect(const PixelRect& a, const PixelRect& b) {
  return {std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
}

enum class Visibility { kNone, kInCone, kAnywhere };

// The cone (in normalised image coordinates) that holds the box seen from the camera: the
// perspective image of a convex box is the convex hull of its projected corners.
Visibility BoxCone(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& camera_from_world,
                   Eigen::AlignedBox2d* cone) {
  if (box.isEmpty()) return Visibility::kNone;
  int behind = 0;
  bool near_plane = false;
  cone->setEmpty();
  // Corners = centre +- the three rotated half edges.
  const Eigen::Vector3d centre = camera_from_world * box.center();
  const Eigen::Vector3d half = box.sizes() / 2;
  const Eigen::Matrix3d edges = camera_from_world.linear() * half.asDiagonal();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c = centre + (i & 1 ? 1.0 : -1.0) * edges.col(0) +
                              (i & 2 ? 1.0 : -1.0) * edges.col(1) +
                              (i & 4 ? 1.0 : -1.0) * edges.col(2);
    if (c.z() <= 0.0) ++behind;
    if (c.z() < 1e-6) {
      near_plane = true;
      continue;
    }
    cone->extend(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
  }
  if (behind == 8) return Visibility::kNone;
  if (near_plane) return Visibility::kAnywhere;
  // Margin for the float arithmetic of the ray table and of Embree.
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(1e-5) +
                                 1e-5 * cone->min().cwiseAbs().cwiseMax(cone->max().cwiseAbs());
  cone->min() -= margin;
  cone->max() += margin;
  return Visibility::kInCone;
}

// The pixels whose rays may lie inside `cone` (a superset).
PixelRect ConePixels(const CameraIntrinsics& intrinsics, const Eigen::AlignedBox2d& range,
                     const Eigen::AlignedBox2d& cone_in) {
  const Eigen::AlignedBox2d cone = cone_in.intersection(range);
  if (cone.isEmpty()) return PixelRect();
  Eigen::AlignedBox2d pixels;
  const auto add = [&](const Eigen::Vector2d& n) {
    pixels.extend(Eigen::Vector2d(intrinsics.fx * n.x() + intrinsics.cx,
                                  intrinsics.fy * n.y() + intrinsics.cy));
  };
  if (!intrinsics.HasDistortion()) {
    add(cone.min());
    add(cone.max());
  } else {
    // Within the image's own field of view the distortion is one-to-one, so the image of the
    // rectangle's boundary encloses the image of its inside; samples every ~16 pixels, and the
    // margin below covers the curve between them.
    const Eigen::Vector2d lo = cone.min(), hi = cone.max();
    const double edge_pixels =
        std::max(intrinsics.fx * (hi.x() - lo.x()), intrinsics.fy * (hi.y() - lo.y()));
    const int samples = std::max(1, std::min(64, static_cast<int>(std::ceil(edge_pixels / 16.0))));
    for (int i = 0; i <= samples; ++i) {
      const double s = static_cast<double>(i) / samples;
      const double x = lo.x() + s * (hi.x() - lo.x()), y = lo.y() + s * (hi.y() - lo.y());
      add(intrinsics.Distort({x, lo.y()}));
      add(intrinsics.Distort({x, hi.y()}));
      add(intrinsics.Distort({lo.x(), y}));
      add(intrinsics.Distort({hi.x(), y}));
    }
  }
  const double margin = intrinsics.HasDistortion() ? 2.0 : 1.0;
  const auto to_int = [](double v) { return static_cast<int>(std::max(-1e6, std::min(1e6, v))); };
  return {
      to_int(std::floor(pixels.min().x() - margin)), to_int(std::floor(pixels.min().y() - margin)),
      to_int(std::ceil(pixels.max().x() + margin)), to_int(std::ceil(pixels.max().y() + margin))};
}

int RoundUpToMultiple(int value, int stride) {  // value >= 0
  return (value + stride - 1) / stride * stride;
}

// std::fill, as a memset when every byte of the value is the same (0 and -1 backgrounds): the
// compiler does not vectorise the loop for 8- and 12-byte elements.
template <typename T>
void FillPixels(T* begin, size_t count, const T& value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (std::all_of(bytes, bytes + sizeof(T), [&](unsigned char b) { return b == bytes[0]; })) {
    std::memset(static_cast<void*>(begin), bytes[0], count * sizeof(T));
  } else {
    std::fill(begin, begin + count, value);
  }
}

bool SpanEmpty(const Eigen::Vector2i& span) { return span.y() < span.x(); }
const Eigen::Vector2i kEmptySpan(1, 0);

template <int N>
struct Packet;
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static constexpr int kWidth = 4, kHeight = 2;
  static void Intersect(const int* valid, RTCScene scene, RTCIntersectContext* context,
                        RayHit* rays) {
    rtcIntersect8(valid, scene, context, rays);
  }
};
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static constexpr int kWidth = 4, kHeight = 4;
  static void Intersect(const int* valid, RTCScene scene, RTCIntersectContext* context,
                        RayHit* rays) {
    rtcIntersect16(valid, scene, context, rays);
  }
};

}  // namespace

Status RenderOptions::Validate() const {
  std::ostringstream message;
  if (stride < 1) {
    message << "stride " << stride << " must be at least 1";
  } else if (packet_size != 1 && packet_size != 8 && packet_size != 16) {
    message << "packet_size " << packet_size << " must be 1, 8 or 16";
  } else if (threads < 0) {
    message << "threads " << threads << " must be >= 0 (0 = all)";
  }
  if (message.str().empty()) return Status::Ok();
  return Status::Error(message.str());
}

struct MeshData {
  RTCGeometry geometry = nullptr;
  MeshKind kind = MeshKind::kDynamic;
  int num_vertices = 0;
  int num_triangles = 0;
  float* vertices = nullptr;           // Embree's vertex buffer, 3 floats per vertex
  std::vector<uint8_t> corner_labels;  // labels of each triangle's 3 vertices; empty = unlabelled
  Eigen::AlignedBox3d bounds;
  // Clusters of nearby triangles: the vertices of cluster c are
  // cluster_vertices[cluster_begin[c] .. cluster_begin[c + 1]), their bounds cluster_bounds[c]
  // (which hold every triangle of the cluster, inside too, since a box is convex).
  std::vector<int> cluster_begin;
  std::vector<int> cluster_vertices;
  std::vector<Eigen::AlignedBox3d> cluster_bounds;
  bool dirty = true;
};

namespace {

// Splits the triangles at the median of their centroids along the longest axis until each part
// has at most `max_triangles`.
void BuildClusters(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                   int max_triangles, MeshData* mesh) {
  const int num_triangles = static_cast<int>(triangles.cols());
  std::vector<int> order(num_triangles);
  std::vector<Eigen::Vector3d> centroids(num_triangles);
  for (int f = 0; f < num_triangles; ++f) {
    order[f] = f;
    centroids[f] = (vertices.col(triangles(0, f)) + vertices.col(triangles(1, f)) +
                    vertices.col(triangles(2, f))) /
                   3.0;
  }
  std::vector<int> last_cluster(vertices.cols(), -1);
  std::vector<std::pair<int, int>> todo = {{0, num_triangles}};
  mesh->cluster_begin = {0};
  while (!todo.empty()) {
    const auto [begin, end] = todo.back();
    todo.pop_back();
    if (end - begin > max_triangles) {
      Eigen::AlignedBox3d box;
      for (int i = begin; i < end; ++i) box.extend(centroids[order[i]]);
      int axis;
      box.sizes().maxCoeff(&axis);
      const int middle = begin + (end - begin) / 2;
      std::nth_element(order.begin() + begin, order.begin() + middle, order.begin() + end,
                       [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
      todo.push_back({middle, end});
      todo.push_back({begin, middle});
      continue;
    }
    const int cluster = static_cast<int>(mesh->cluster_begin.size()) - 1;
    for (int i = begin; i < end; ++i) {
      for (int k = 0; k < 3; ++k) {
        const int v = triangles(k, order[i]);
        if (last_cluster[v] == cluster) continue;
        last_cluster[v] = cluster;
        mesh->cluster_vertices.push_back(v);
      }
    }
    mesh->cluster_begin.push_back(static_cast<int>(mesh->cluster_vertices.size()));
  }
  mesh->cluster_bounds.resize(mesh->cluster_begin.size() - 1);
}

}  // namespace

struct Renderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<MeshData> meshes;
  bool committed = true;

  mutable std::mutex mutex;                                         // guards the cache below
  mutable std::vector<std::shared_ptr<const RayTable>> ray_tables;  // most recently used first

  std::shared_ptr<const RayTable> Rays(const CameraIntrinsics& intrinsics) const;

  // Everything one Render() call needs, shared by its row bands.
  struct Job {
    const RenderOptions* options;
    const RayTable* rays;
    const std::vector<Eigen::Vector2i>* spans;  // per row, the pixels to cast (on the stride grid)
    const uint8_t* coverage;                    // within the spans, the pixels to cast; null = all
    int first_row;                              // first row with a span, on the stride grid
    Eigen::Vector3f origin;                     // camera centre in the world
    Eigen::Matrix3f world_from_camera;
    unsigned mask;
    // The maps' pixels (row-major, `width` per row); null for maps not asked for.
    int width;
    float* depth;
    uint16_t* depth_mm;
    uint8_t* silhouette;
    uint8_t* part;
    int32_t* triangle;
    int32_t* mesh;
    Eigen::Vector2f* barycentric;
    Eigen::Vector3f* normal;
  };

  // The pixels to cast: the region of interest, narrowed to the projections of the clusters'
  // bounds when cropping, on the stride grid. Per row the span from the first to the last; when
  // cropping, also marks them in *coverage (width x height, all 0 before) and returns true.
  bool ComputeSpans(const Camera& camera, const RenderOptions& options, const RayTable& rays,
                    std::vector<Eigen::Vector2i>* spans, std::vector<uint8_t>* coverage) const;
  void WriteHit(const Job& job, int x, int y, float t, float u, float v, float ngx, float ngy,
                float ngz, unsigned prim, unsigned geom) const;
  template <int N>
  void RenderBand(const Job& job, int band) const;
  void RenderBandSingle(const Job& job, int band) const;
};

std::shared_ptr<const RayTable> Renderer::Impl::Rays(const CameraIntrinsics& intrinsics) const {
  constexpr size_t kMaxTables = 8;
  std::lock_guard<std::mutex> lock(mutex);
  for (size_t i = 0; i < ray_tables.size(); ++i) {
    if (SameIntrinsics(ray_tables[i]->intrinsics, intrinsics)) {
      if (i != 0)
        std::rotate(ray_tables.begin(), ray_tables.begin() + i, ray_tables.begin() + i + 1);
      return ray_tables.front();
    }
  }
  if (ray_tables.size() >= kMaxTables) ray_tables.pop_back();
  ray_tables.insert(ray_tables.begin(), MakeRayTable(intrinsics));
  return ray_tables.front();
}

bool Renderer::Impl::ComputeSpans(const Camera& camera, const RenderOptions& options,
                                  const RayTable& rays, std::vector<Eigen::Vector2i>* spans,
                                  std::vector<uint8_t>* coverage) const {
  const CameraIntrinsics& intrinsics = camera.intrinsics;
  const int width = intrinsics.width, height = intrinsics.height, stride = options.stride;
  spans->assign(height, kEmptySpan);  // no allocation once sized
  PixelRect roi{0, 0, width - 1, height - 1};
  if (!options.roi.isEmpty()) {
    roi = Intersect(roi, {options.roi.min().x(), options.roi.min().y(), options.roi.max().x(),
                          options.roi.max().y()});
  }
  if (roi.empty()) return false;
  // Rows and span starts on the stride grid only.
  const auto cover = [&](const PixelRect& rect, bool mark) {
    const int x0 = RoundUpToMultiple(rect.x0, stride);
    if (x0 > rect.x1) return;
    for (int y = RoundUpToMultiple(rect.y0, stride); y <= rect.y1; y += stride) {
      Eigen::Vector2i& span = (*spans)[y];
      if (SpanEmpty(span)) {
        span = Eigen::Vector2i(x0, rect.x1);
      } else {
        span = Eigen::Vector2i(std::min(span.x(), x0), std::max(span.y(), rect.x1));
      }
      if (mark)
        std::fill_n(coverage->data() + static_cast<size_t>(y) * width + x0, rect.x1 - x0 + 1, 1);
    }
  };
  if (!options.crop_to_bounds) {
    cover(roi, false);
    return false;
  }
  // First find out whether any cluster reaches the camera plane (no cropping then).
  const Eigen::Isometry3d camera_from_world = camera.camera_from_world();
  const auto visit = [&](const auto& function) {
    for (const MeshData& mesh : meshes) {
      if (options.dynamic_only && mesh.kind != MeshKind::kDynamic) continue;
      for (size_t c = 0; c < mesh.cluster_bounds.size(); ++c) {
        Eigen::AlignedBox2d cone;
        const Visibility visibility = BoxCone(mesh.cluster_bounds[c], camera_from_world, &cone);
        if (visibility != Visibility::kNone && !function(visibility, mesh, c, cone)) return false;
      }
    }
    return true;
  };
  const bool bounded =
      visit([](Visibility visibility, const MeshData&, size_t, const Eigen::AlignedBox2d&) {
        return visibility != Visibility::kAnywhere;
      });
  if (!bounded) {
    cover(roi, false);
    return false;
  }
  if (coverage->size() != static_cast<size_t>(width) * height)
    coverage->assign(static_cast<size_t>(width) * height, 0);
  const Eigen::Matrix3f rotation = camera_from_world.linear().cast<float>();
  const Eigen::Vector3f translation = camera_from_world.translation().cast<float>();
  visit([&](Visibility, const MeshData& mesh, size_t c, const Eigen::AlignedBox2d& box_cone) {
    // The box's cone, tightened to the cone of the cluster's vertices (a triangle's image is the
    // convex hull of its corners' images). The box lies in front of the camera, so they do too.
    Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Vector2f hi = -lo;
    for (int i = mesh.cluster_begin[c]; i < mesh.cluster_begin[c + 1]; ++i) {
      const Eigen::Vector3f p = rotation * Eigen::Map<const Eigen::Vector3f>(
                                               mesh.vertices + 3 * mesh.cluster_vertices[i]) +
                                translation;
      const Eigen::Vector2f n(p.x() / p.z(), p.y() / p.z());
      lo = lo.cwiseMin(n);
      hi = hi.cwiseMax(n);
    }
    // Margin for the float arithmetic here, in the ray table and in Embree.
    const Eigen::Vector2d margin =
        Eigen::Vector2d::Constant(1e-5) +
        1e-5 * lo.cast<double>().cwiseAbs().cwiseMax(hi.cast<double>().cwiseAbs());
    const Eigen::AlignedBox2d cone = box_cone.intersection(
        Eigen::AlignedBox2d(lo.cast<double>() - margin, hi.cast<double>() + margin));
    const PixelRect rect = Intersect(roi, ConePixels(intrinsics, rays.normalized_range, cone));
    if (!rect.empty()) cover(rect, true);
    return true;
  });
  return true;
}

inline void Renderer::Impl::WriteHit(const Job& job, int x, int y, float t, float u, float v,
                                     float ngx, float ngy, float ngz, unsigned prim,
                                     unsigned geom) const {
  const size_t i = static_cast<size_t>(y) * job.width + x;
  const MeshData& mesh = meshes[geom];
  if (job.depth) {
    job.depth[i] = t;
    const float mm = t * 1000.0f + 0.5f;
    job.depth_mm[i] = (mm >= 1.0f && mm < 65536.0f) ? static_cast<uint16_t>(mm) : 0;
  }
  if (job.silhouette) {
    const bool dynamic = mesh.kind == MeshKind::kDynamic;
    job.silhouette[i] = dynamic ? 1 : 0;
    if (dynamic && !mesh.corner_labels.empty()) {
      const float w0 = 1.0f - u - v;
      const int corner = (w0 >= u && w0 >= v) ? 0 : (u >= v ? 1 : 2);
      job.part[i] = mesh.corner_labels[3 * static_cast<size_t>(prim) + corner];
    }
  }
  if (job.triangle) {
    job.triangle[i] = static_cast<int32_t>(prim);
    job.mesh[i] = static_cast<int32_t>(geom);
    job.barycentric[i] = Eigen::Vector2f(u, v);
  }
  if (job.normal) {
    // Embree's Ng is (p1 - p0) x (p2 - p0), unnormalised, in the world frame.
    const Eigen::Vector3f n = job.world_from_camera.transpose() * Eigen::Vector3f(ngx, ngy, ngz);
    const float norm = n.norm();
    if (norm > 0.0f) job.normal[i] = n / norm;
  }
}

// One band = the grid rows of one row of packets (kHeight rows `stride` apart).
template <int N>
void Renderer::Impl::RenderBand(const Job& job, int band) const {
  using P = Packet<N>;
  const int stride = job.options->stride;
  const int width = job.rays->intrinsics.width, height = job.rays->intrinsics.height;
  const std::vector<Eigen::Vector2i>& spans = *job.spans;
  alignas(64) int valid[N];
  alignas(64) typename P::RayHit rays;
  int lane_x[N], lane_y[N];
  Eigen::Vector2i lane_span[N];
  const uint8_t* lane_coverage[N];  // the lane's row of the coverage mask
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

  // The band's columns: the union of its rows' spans.
  int x_begin = std::numeric_limits<int>::max(), x_end = -1;
  for (int lane = 0; lane < N; ++lane) {
    const int y = job.first_row + (band * P::kHeight + lane / P::kWidth) * stride;
    lane_y[lane] = y;
    lane_span[lane] = y < height ? spans[y] : kEmptySpan;
    lane_coverage[lane] =
        job.coverage && y < height ? job.coverage + static_cast<size_t>(y) * width : nullptr;
    if (SpanEmpty(lane_span[lane])) continue;
    x_begin = std::min(x_begin, lane_span[lane].x());
    x_end = std::max(x_end, lane_span[lane].y());
  }
  if (x_end < 0) return;

  // Fields Embree only reads, set once per band.
  for (int lane = 0; lane < N; ++lane) {
    rays.ray.org_x[lane] = job.origin.x();
    rays.ray.org_y[lane] = job.origin.y();
    rays.ray.org_z[lane] = job.origin.z();
    rays.ray.tnear[lane] = 0.0f;
    rays.ray.time[lane] = 0.0f;
    rays.ray.mask[lane] = job.mask;
    rays.ray.id[lane] = lane;
    rays.ray.flags[lane] = 0;
  }
  const Eigen::Vector3f axis_x = job.world_from_camera.col(0);
  const Eigen::Vector3f axis_y = job.world_from_camera.col(1);
  const Eigen::Vector3f axis_z = job.world_from_camera.col(2);

  for (int x_first = x_begin; x_first <= x_end; x_first += P::kWidth * stride) {
    int active = 0;
    for (int lane = 0; lane < N; ++lane) {
      const int x = x_first + (lane % P::kWidth) * stride;
      lane_x[lane] = x;
      valid[lane] = 0;
      if (x < lane_span[lane].x() || x > lane_span[lane].y()) continue;
      if (lane_coverage[lane] && !lane_coverage[lane][x]) continue;
      const Eigen::Vector2f xy = job.rays->Ray(x, lane_y[lane]);
      const Eigen::Vector3f dir = xy.x() * axis_x + xy.y() * axis_y + axis_z;
      valid[lane] = -1;
      ++active;
      rays.ray.dir_x[lane] = dir.x();
      rays.ray.dir_y[lane] = dir.y();
      rays.ray.dir_z[lane] = dir.z();
      rays.ray.tfar[lane] = std::numeric_limits<float>::infinity();
      rays.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
      rays.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
    }
    if (active == 0) continue;
    P::Intersect(valid, scene, &context, &rays);
    for (int lane = 0; lane < N; ++lane) {
      if (!valid[lane] || rays.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
      WriteHit(job, lane_x[lane], lane_y[lane], rays.ray.tfar[lane], rays.hit.u[lane],
               rays.hit.v[lane], rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane],
               rays.hit.primID[lane], rays.hit.geomID[lane]);
    }
  }
}

void Renderer::Impl::RenderBandSingle(const Job& job, int band) const {
  const int y = job.first_row + band * job.options->stride;
  const Eigen::Vector2i span = (*job.spans)[y];
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  const uint8_t* coverage =
      job.coverage ? job.coverage + static_cast<size_t>(y) * job.rays->intrinsics.width : nullptr;
  for (int x = span.x(); x <= span.y(); x += job.options->stride) {
    if (coverage && !coverage[x]) continue;
    const Eigen::Vector2f xy = job.rays->Ray(x, y);
    const Eigen::Vector3f dir = xy.x() * job.world_from_camera.col(0) +
                                xy.y() * job.world_from_camera.col(1) +
                                job.world_from_camera.col(2);
    rh.ray.org_x = job.origin.x();
    rh.ray.org_y = job.origin.y();
    rh.ray.org_z = job.origin.z();
    rh.ray.dir_x = dir.x();
    rh.ray.dir_y = dir.y();
    rh.ray.dir_z = dir.z();
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.time = 0.0f;
    rh.ray.mask = job.mask;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
    WriteHit(job, x, y, rh.ray.tfar, rh.hit.u, rh.hit.v, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z,
             rh.hit.primID, rh.hit.geomID);
  }
}

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  CHECK(impl_->device != nullptr) << "Embree device creation failed (error "
                                  << static_cast<int>(rtcGetDeviceError(nullptr)) << ")";
  rtcSetDeviceErrorFunction(impl_->device, OnEmbreeError, nullptr);
  impl_->scene = rtcNewScene(impl_->device);
  CHECK(impl_->scene != nullptr) << "Embree scene creation failed";
  // Dynamic: a two-level BVH whose per-mesh BVHs refit on commit (0.25 ms for the body instead of
  // several for a rebuild); robust: no cracks between triangles that share an edge.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
}

Renderer::~Renderer() {
  if (!impl_) return;  // moved from
  for (MeshData& mesh : impl_->meshes) rtcReleaseGeometry(mesh.geometry);
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&& other) noexcept {
  if (this != &other) {
    Renderer dying(std::move(*this));
    impl_ = std::move(other.impl_);
  }
  return *this;
}

int Renderer::AddMesh(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                      MeshKind kind, const std::vector<uint8_t>* vertex_labels) {
  const int num_vertices = static_cast<int>(vertices.cols());
  const int num_triangles = static_cast<int>(triangles.cols());
  CHECK_GT(num_vertices, 0);
  CHECK_GT(num_triangles, 0);
  CHECK(triangles.minCoeff() >= 0 && triangles.maxCoeff() < num_vertices)
      << "triangle vertex index out of range";
  if (vertex_labels) CHECK_EQ(static_cast<int>(vertex_labels->size()), num_vertices);

  MeshData mesh;
  mesh.kind = kind;
  mesh.num_vertices = num_vertices;
  mesh.num_triangles = num_triangles;
  if (vertex_labels && kind == MeshKind::kDynamic) {
    // Per triangle corner: one memory access per hit instead of two dependent ones.
    mesh.corner_labels.resize(3 * static_cast<size_t>(num_triangles));
    for (int f = 0; f < num_triangles; ++f)
      for (int k = 0; k < 3; ++k) mesh.corner_labels[3 * f + k] = (*vertex_labels)[triangles(k, f)];
  }
  BuildClusters(
      vertices, triangles,
      std::max(kMinClusterTriangles, (num_triangles + kClustersPerMesh - 1) / kClustersPerMesh),
      &mesh);
  mesh.geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  CHECK(mesh.geometry != nullptr);
  // Embree allocates these buffers with the padding its SIMD loads need.
  mesh.vertices = static_cast<float*>(rtcSetNewGeometryBuffer(mesh.geometry, RTC_BUFFER_TYPE_VERTEX,
                                                              0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), num_vertices));
  uint32_t* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(mesh.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), num_triangles));
  CHECK(mesh.vertices != nullptr && indices != nullptr);
  for (int f = 0; f < num_triangles; ++f)
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = static_cast<uint32_t>(triangles(k, f));
  rtcSetGeometryBuildQuality(
      mesh.geometry, kind == MeshKind::kDynamic ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_HIGH);
  rtcSetGeometryMask(mesh.geometry, kind == MeshKind::kDynamic ? kMaskDynamic : kMaskStatic);
  const int id = static_cast<int>(impl_->meshes.size());
  rtcAttachGeometryByID(impl_->scene, mesh.geometry, static_cast<unsigned>(id));
  impl_->meshes.push_back(std::move(mesh));
  UpdateVertices(id, vertices);
  return id;
}

void Renderer::UpdateVertices(int mesh_id, const Eigen::Matrix3Xd& vertices) {
  CHECK(mesh_id >= 0 && mesh_id < num_meshes()) << "no mesh " << mesh_id;
  MeshData& mesh = impl_->meshes[mesh_id];
  CHECK_EQ(static_cast<int>(vertices.cols()), mesh.num_vertices);
  float* out = mesh.vertices;
  for (int i = 0; i < mesh.num_vertices; ++i) {
    out[3 * i] = static_cast<float>(vertices(0, i));
    out[3 * i + 1] = static_cast<float>(vertices(1, i));
    out[3 * i + 2] = static_cast<float>(vertices(2, i));
  }
  // Bounds of the float vertices Embree sees, so that cropping is exact.
  mesh.bounds.setEmpty();
  for (size_t c = 0; c + 1 < mesh.cluster_begin.size(); ++c) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Vector3f hi = -lo;
    for (int i = mesh.cluster_begin[c]; i < mesh.cluster_begin[c + 1]; ++i) {
      const Eigen::Map<const Eigen::Vector3f> p(out + 3 * mesh.cluster_vertices[i]);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    mesh.cluster_bounds[c] = Eigen::AlignedBox3d(lo.cast<double>(), hi.cast<double>());
    mesh.bounds.extend(mesh.cluster_bounds[c]);
  }
  mesh.dirty = true;
  impl_->committed = false;
}

void Renderer::Commit() {
  for (MeshData& mesh : impl_->meshes) {
    if (!mesh.dirty) continue;
    rtcUpdateGeometryBuffer(mesh.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(mesh.geometry);
    mesh.dirty = false;
  }
  rtcCommitScene(impl_->scene);
  impl_->committed = true;
}

Eigen::AlignedBox3d Renderer::Bounds(bool dynamic_only) const {
  Eigen::AlignedBox3d box;
  for (const MeshData& mesh : impl_->meshes) {
    if (dynamic_only && mesh.kind != MeshKind::kDynamic) continue;
    box.extend(mesh.bounds);
  }
  return box;
}

int Renderer::num_meshes() const { return static_cast<int>(impl_->meshes.size()); }

MeshKind Renderer::mesh_kind(int mesh_id) const {
  CHECK(mesh_id >= 0 && mesh_id < num_meshes()) << "no mesh " << mesh_id;
  return impl_->meshes[mesh_id].kind;
}

void Renderer::Render(const Camera& camera, const RenderOptions& options, RenderMaps* maps) const {
  CHECK(maps != nullptr);
  const Status options_status = options.Validate();
  CHECK(options_status.ok()) << options_status.message();
  const Status camera_status = camera.intrinsics.Validate();
  CHECK(camera_status.ok()) << "camera " << camera.name << ": " << camera_status.message();
  CHECK(impl_->committed) << "Renderer::Commit() must follow AddMesh / UpdateVertices";

  const CameraIntrinsics& intrinsics = camera.intrinsics;
  const int width = intrinsics.width, height = intrinsics.height;
  std::vector<Eigen::Vector2i>& spans = maps->written_rows_;
  // Background everywhere first: only where the last render wrote if the map is as it left it,
  // else the whole map. Resize keeps the capacity, so neither allocates.
  const bool known = maps->written_known_ && static_cast<int>(spans.size()) == height;
  const auto reset = [&](auto* image, bool wanted, auto background) {
    if (!wanted) {
      image->Resize(0, 0, background);
    } else if (!known || image->width() != width || image->height() != height) {
      image->Resize(width, height, background);
    } else {
      for (int y = 0; y < height; ++y) {
        if (SpanEmpty(spans[y])) continue;
        FillPixels(image->row(y) + spans[y].x(), spans[y].y() - spans[y].x() + 1, background);
      }
    }
  };
  reset(&maps->depth, options.output_depth, 0.0f);
  reset(&maps->depth_mm, options.output_depth, uint16_t{0});
  reset(&maps->silhouette, options.output_labels, uint8_t{0});
  reset(&maps->part, options.output_labels, kNoPart);
  reset(&maps->triangle, options.output_triangles, int32_t{-1});
  reset(&maps->mesh, options.output_triangles, int32_t{-1});
  reset(&maps->barycentric, options.output_triangles, Eigen::Vector2f(0, 0));
  reset(&maps->normal, options.output_normals, Eigen::Vector3f(0, 0, 0));

  const std::shared_ptr<const RayTable> rays = impl_->Rays(intrinsics);
  // The spans of this render replace those of the last one: they are what it will write.
  const bool masked = impl_->ComputeSpans(camera, options, *rays, &spans, &maps->coverage_);
  maps->written_known_ = true;
  int first_row = height, last_row = -1;
  maps->rays_cast_ = 0;
  for (int y = 0; y < height; ++y) {
    if (SpanEmpty(spans[y])) continue;
    first_row = std::min(first_row, y);
    last_row = y;
    if (!masked) {
      maps->rays_cast_ += (spans[y].y() - spans[y].x()) / options.stride + 1;
      continue;
    }
    const uint8_t* coverage = maps->coverage_.data() + static_cast<size_t>(y) * width;
    for (int x = spans[y].x(); x <= spans[y].y(); x += options.stride)
      maps->rays_cast_ += coverage[x];
  }
  if (last_row < 0) return;

  Impl::Job job;
  job.options = &options;
  job.rays = rays.get();
  job.spans = &spans;
  job.coverage = masked ? maps->coverage_.data() : nullptr;
  job.first_row = first_row;
  job.origin = camera.world_from_camera.translation().cast<float>();
  job.world_from_camera = camera.world_from_camera.linear().cast<float>();
  job.mask = options.dynamic_only ? kMaskDynamic : (kMaskDynamic | kMaskStatic);
  job.width = width;
  job.depth = options.output_depth ? maps->depth.data() : nullptr;
  job.depth_mm = options.output_depth ? maps->depth_mm.data() : nullptr;
  job.silhouette = options.output_labels ? maps->silhouette.data() : nullptr;
  job.part = options.output_labels ? maps->part.data() : nullptr;
  job.triangle = options.output_triangles ? maps->triangle.data() : nullptr;
  job.mesh = options.output_triangles ? maps->mesh.data() : nullptr;
  job.barycentric = options.output_triangles ? maps->barycentric.data() : nullptr;
  job.normal = options.output_normals ? maps->normal.data() : nullptr;

  const int grid_rows = (last_row - first_row) / options.stride + 1;
  const int band_rows = options.packet_size == 16 ? 4 : options.packet_size == 8 ? 2 : 1;
  const int bands = (grid_rows + band_rows - 1) / band_rows;
  const auto render_bands = [&](int begin, int end) {
    // Flush denormals to zero while Embree runs, as it asks; restored for the caller.
    const unsigned csr = _mm_getcsr();
    _mm_setcsr(csr | 0x8040u);  // FTZ | DAZ
    for (int band = begin; band < end; ++band) {
      switch (options.packet_size) {
        case 16:
          impl_->RenderBand<16>(job, band);
          break;
        case 8:
          impl_->RenderBand<8>(job, band);
          break;
        default:
          impl_->RenderBandSingle(job, band);
          break;
      }
    }
    _mm_setcsr(csr);
  };
  // The library's shared pool (core/parallel.h): an arena of the renderer's own kept the
  // machine's worker thread idling in it while the tracker's other parallel work waited.
  const int threads = options.threads == 0
                          ? std::max(1, static_cast<int>(std::thread::hardware_concurrency()))
                          : options.threads;
  ParallelForRanges(bands, threads, render_bands);
  if (masked) {  // back to all 0; every marked pixel lies in a span
    for (int y = first_row; y <= last_row; ++y) {
      if (SpanEmpty(spans[y])) continue;
      std::fill_n(maps->coverage_.data() + static_cast<size_t>(y) * width + spans[y].x(),
                  spans[y].y() - spans[y].x() + 1, 0);
    }
  }
}

}  // namespace mocap
