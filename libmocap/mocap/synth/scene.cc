#include "mocap/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glog/logging.h>

#include "mocap/io/rig_io.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Polygon = std::vector<Eigen::Vector3d>;

// Sutherland–Hodgman: the part of a convex polygon with normal . p >= offset.
Polygon ClipPolygon(const Polygon& polygon, const Eigen::Vector3d& normal, double offset) {
  Polygon out;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = polygon[i];
    const Eigen::Vector3d& b = polygon[(i + 1) % n];
    const double da = normal.dot(a) - offset, db = normal.dot(b) - offset;
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

// Appends a convex polygon as a triangle fan whose normal points along `facing`.
void AddPolygon(const Polygon& polygon, const Eigen::Vector3d& facing, int surface,
                std::vector<Eigen::Vector3d>* vertices, std::vector<Eigen::Vector3i>* triangles,
                std::vector<int>* surfaces) {
  if (polygon.size() < 3) return;
  const int base = static_cast<int>(vertices->size());
  for (const Eigen::Vector3d& p : polygon) vertices->push_back(p);
  for (size_t k = 1; k + 1 < polygon.size(); ++k) {
    const Eigen::Vector3d cross = (polygon[k] - polygon[0]).cross(polygon[k + 1] - polygon[0]);
    if (cross.norm() < 1e-12) continue;
    const int i0 = base, i1 = base + static_cast<int>(k), i2 = i1 + 1;
    triangles->push_back(cross.dot(facing) >= 0 ? Eigen::Vector3i(i0, i1, i2)
                                                : Eigen::Vector3i(i0, i2, i1));
    surfaces->push_back(surface);
  }
}

// Value noise in [0, 1]: hashed lattice values, trilinear with smoothstep.
double LatticeValue(int64_t x, int64_t y, int64_t z) {
  uint64_t h = static_cast<uint64_t>(x) * 0x9E3779B185EBCA87ull ^
               static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<uint64_t>(z) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<double>(h & 0xFFFFFF) / 16777215.0;
}

double ValueNoise(const Eigen::Vector3d& p) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                iz = static_cast<int64_t>(fz);
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  double result = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz);
    result += w * LatticeValue(ix + dx, iy + dy, iz + dz);
  }
  return result;
}

// Two octaves, centred on 0, in about [-0.5, 0.5].
double Pattern(const Eigen::Vector3d& p) {
  return 0.65 * (ValueNoise(p) - 0.5) +
         0.35 * (ValueNoise(2.03 * p + Eigen::Vector3d(17, 3, 5)) - 0.5);
}

int Checker(double a, double b, double cell) {
  return (static_cast<int64_t>(std::floor(a / cell)) + static_cast<int64_t>(std::floor(b / cell))) &
         1;
}

uint8_t ToByte(double v) {
  return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

}  // namespace

Status SceneOptions::Validate() const {
  std::ostringstream m;
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(wall_distance) || !positive(wall_height) || !positive(extent))
    m << "scene: wall_distance, wall_height and extent must be positive";
  else if (!(std::isfinite(wall_margin) && wall_margin >= 0 && std::isfinite(camera_clearance) &&
             camera_clearance >= 0))
    m << "scene: wall_margin and camera_clearance must be >= 0";
  else if (!(merge_angle_deg >= 0 && merge_angle_deg < 90))
    m << "scene: merge_angle_deg must be in [0, 90)";
  return m.str().empty() ? Status::Ok() : Status::Error(m.str());
}

Status MakeStaticScene(const CameraRig& rig, const std::vector<Eigen::Vector3d>& subject_positions,
                       const SceneOptions& options, StaticScene* scene) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  if (subject_positions.empty()) return Status::Error("scene: no subject positions");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : subject_positions) {
    if (!p.allFinite()) return Status::Error("scene: subject position is not finite");
    centre += p;
  }
  centre /= static_cast<double>(subject_positions.size());
  centre.y() = 0;

  // One wall per distinct horizontal viewing direction, facing the camera.
  std::vector<Eigen::Vector3d> normals;
  const double merge_cos = std::cos(options.merge_angle_deg * kPi / 180);
  for (const RigCamera& camera : rig.cameras) {
    const Eigen::Vector3d axis = camera.camera.world_from_camera.linear().col(2);
    const Eigen::Vector3d horizontal(axis.x(), 0, axis.z());
    if (horizontal.norm() < 0.3) continue;  // looking down (or up) steeply: no back wall
    const Eigen::Vector3d normal = -horizontal.normalized();
    bool merged = false;
    for (const Eigen::Vector3d& n : normals) merged = merged || n.dot(normal) > merge_cos;
    if (!merged) normals.push_back(normal);
  }
  // The point the cameras look at (nearest, in the floor plane, to every camera's horizontal
  // axis): the walls stay wall_distance behind it too, so that a subject who walks away from the
  // middle of the rig (a walk out of view) does not drag a wall into it.
  Eigen::Matrix2d normal_matrix = Eigen::Matrix2d::Zero();
  Eigen::Vector2d normal_rhs = Eigen::Vector2d::Zero();
  for (const RigCamera& camera : rig.cameras) {
    const Eigen::Vector3d axis = camera.camera.world_from_camera.linear().col(2);
    const Eigen::Vector2d direction(axis.x(), axis.z());
    if (direction.norm() < 0.3) continue;
    const Eigen::Vector3d c = camera.camera.world_from_camera.translation();
    const Eigen::Matrix2d across =
        Eigen::Matrix2d::Identity() - direction.normalized() * direction.normalized().transpose();
    normal_matrix += across;
    normal_rhs += across * Eigen::Vector2d(c.x(), c.z());
  }
  const bool has_rig_centre = std::abs(normal_matrix.determinant()) > 0.05;
  const Eigen::Vector2d rig_centre_2d =
      has_rig_centre ? Eigen::Vector2d(normal_matrix.ldlt().solve(normal_rhs))
                     : Eigen::Vector2d::Zero();
  const Eigen::Vector3d rig_centre(rig_centre_2d.x(), 0.0, rig_centre_2d.y());

  std::vector<double> offsets;
  for (const Eigen::Vector3d& n : normals) {
    double offset = n.dot(centre) - options.wall_distance;
    if (has_rig_centre) offset = std::min(offset, n.dot(rig_centre) - options.wall_distance);
    for (const Eigen::Vector3d& p : subject_positions)
      offset = std::min(offset, n.dot(Eigen::Vector3d(p.x(), 0, p.z())) - options.wall_margin);
    for (const RigCamera& camera : rig.cameras) {
      const Eigen::Vector3d c = camera.camera.world_from_camera.translation();
      offset = std::min(offset, n.dot(Eigen::Vector3d(c.x(), 0, c.z())) - options.camera_clearance);
    }
    offsets.push_back(offset);
  }

  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int> surfaces;
  const double e = options.extent;
  Polygon floor = {centre + Eigen::Vector3d(-e, 0, -e), centre + Eigen::Vector3d(e, 0, -e),
                   centre + Eigen::Vector3d(e, 0, e), centre + Eigen::Vector3d(-e, 0, e)};
  for (size_t j = 0; j < normals.size(); ++j) floor = ClipPolygon(floor, normals[j], offsets[j]);
  AddPolygon(floor, Eigen::Vector3d::UnitY(), 0, &vertices, &triangles, &surfaces);
  for (size_t i = 0; i < normals.size(); ++i) {
    const Eigen::Vector3d& n = normals[i];
    const Eigen::Vector3d base = centre + (offsets[i] - n.dot(centre)) * n;
    const Eigen::Vector3d tangent(n.z(), 0, -n.x());
    const Eigen::Vector3d up(0, options.wall_height, 0);
    Polygon wall = {base - e * tangent, base + e * tangent, base + e * tangent + up,
                    base - e * tangent + up};
    for (size_t j = 0; j < normals.size(); ++j)
      if (j != i) wall = ClipPolygon(wall, normals[j], offsets[j]);
    AddPolygon(wall, n, 1 + static_cast<int>(i), &vertices, &triangles, &surfaces);
  }

  scene->vertices.resize(3, static_cast<int>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) scene->vertices.col(i) = vertices[i];
  scene->triangles.resize(3, static_cast<int>(triangles.size()));
  for (size_t i = 0; i < triangles.size(); ++i) scene->triangles.col(i) = triangles[i];
  scene->surface = surfaces;
  scene->wall_normals = normals;
  scene->wall_offsets = offsets;
  return Status::Ok();
}

SceneShader::SceneShader(const ShadingOptions& options, const BodyModel* body,
                         const StaticScene* scene)
    : options_(options), body_(body), scene_(scene) {
  options_.light_direction.normalize();
}

Eigen::Vector3d SceneShader::BodyAlbedo(Part part, const Eigen::Vector3d& rest) const {
  const double cell = options_.body_cell;
  const double noise = Pattern(rest / cell);
  switch (part) {
    case Part::kAbdomen:
    case Part::kChest:
    case Part::kLeftUpperArm:
    case Part::kRightUpperArm: {
      // A striped shirt: horizontal stripes in the rest pose, plus a fine weave.
      const bool stripe = (static_cast<int64_t>(std::floor(rest.y() / (1.5 * cell))) & 1) != 0;
      const Eigen::Vector3d base =
          stripe ? Eigen::Vector3d(0.78, 0.22, 0.18) : Eigen::Vector3d(0.92, 0.86, 0.74);
      return base * (1.0 + 0.35 * noise);
    }
    case Part::kPelvis:
    case Part::kLeftThigh:
    case Part::kLeftShank:
    case Part::kRightThigh:
    case Part::kRightShank: {
      const double check = Checker(rest.x() + rest.z(), rest.y(), cell) ? 1.0 : 0.82;
      return Eigen::Vector3d(0.20, 0.28, 0.50) * check * (1.0 + 0.4 * noise);
    }
    case Part::kLeftFoot:
    case Part::kRightFoot:
      return rest.y() < 0.025 ? Eigen::Vector3d(0.85, 0.85, 0.82)
                              : Eigen::Vector3d(0.16, 0.15, 0.14) * (1.0 + 0.5 * noise);
    case Part::kHead: {
      // Hair on the top and back of the head, so its turn shows.
      const Skeleton& s = body_->skeleton;
      const int head_site = s.SiteIndex("head");
      const Eigen::Vector3d centre =
          head_site >= 0 ? s.sites()[head_site].rest_position : s.rest_joint_centre(Part::kHead);
      const Eigen::Vector3d d = rest - centre;
      if (d.y() > 0.03 || (d.z() < -0.02 && d.y() > -0.06))
        return Eigen::Vector3d(0.22, 0.14, 0.08) * (1.0 + 0.5 * noise);
      return Eigen::Vector3d(0.86, 0.66, 0.54) * (1.0 + 0.15 * noise);
    }
    default:  // forearms, hands: skin
      return Eigen::Vector3d(0.86, 0.66, 0.54) * (1.0 + 0.15 * noise);
  }
}

Eigen::Vector3d SceneShader::SceneAlbedo(int surface, const Eigen::Vector3d& p) const {
  if (surface <= 0) {
    const double tile = options_.floor_tile;
    const Eigen::Vector3d base = Checker(p.x(), p.z(), tile) ? Eigen::Vector3d(0.70, 0.62, 0.50)
                                                             : Eigen::Vector3d(0.50, 0.42, 0.32);
    // Grain along x within tiles, and dark grout lines between them.
    const double grain = Pattern(Eigen::Vector3d(p.x() / 0.3, 0, p.z() / 0.03));
    const double u = p.x() / tile - std::floor(p.x() / tile),
                 v = p.z() / tile - std::floor(p.z() / tile);
    const double grout = (u < 0.02 || v < 0.02) ? 0.6 : 1.0;
    return base * (1.0 + 0.35 * grain) * grout;
  }
  const int wall = surface - 1;
  Eigen::Vector3d tangent(1, 0, 0);
  if (scene_ != nullptr && wall < static_cast<int>(scene_->wall_normals.size())) {
    const Eigen::Vector3d& n = scene_->wall_normals[wall];
    tangent = Eigen::Vector3d(n.z(), 0, -n.x());
  }
  const double s = tangent.dot(p), y = p.y();
  const double panel = options_.wall_panel;
  static const Eigen::Vector3d kTints[3] = {
      {0.80, 0.82, 0.86}, {0.84, 0.80, 0.72}, {0.74, 0.82, 0.76}};
  const Eigen::Vector3d base = kTints[wall % 3];
  const double check = Checker(s, y, panel) ? 1.0 : 0.86;
  const double noise = Pattern(Eigen::Vector3d(s / 0.12, y / 0.12, wall * 7.0));
  // A darker skirting board along the floor.
  const double skirting = y < 0.1 ? 0.55 : 1.0;
  return base * check * (1.0 + 0.3 * noise) * skirting;
}

void SceneShader::Shade(const Camera& camera, const RenderMaps& maps, int body_mesh, int scene_mesh,
                        const Eigen::Matrix3Xd& body_normals, ColorImage* color,
                        int only_mesh) const {
  const CameraIntrinsics& k = camera.intrinsics;
  CHECK_EQ(maps.depth.width(), k.width);
  CHECK_EQ(maps.mesh.width(), k.width);
  CHECK_EQ(maps.barycentric.width(), k.width);
  if (color->width() != k.width || color->height() != k.height) {
    CHECK_LT(only_mesh, 0) << "Shade(only_mesh) needs a colour image of the camera's size";
    color->Resize(k.width, k.height);
  }
  const Eigen::Isometry3d& world_from_camera = camera.world_from_camera;
  const Eigen::Vector3d eye = world_from_camera.translation();
  const Rgb8 background = options_.background;
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const int mesh = maps.mesh(x, y);
      if (only_mesh >= 0 && mesh != only_mesh) continue;
      const int triangle = maps.triangle(x, y);
      const float z = maps.depth(x, y);
      if (mesh < 0 || triangle < 0 || !(z > 0)) {
        (*color)(x, y) = background;
        continue;
      }
      const Eigen::Vector3d point = world_from_camera * k.Unproject(Eigen::Vector2d(x, y), z);
      const Eigen::Vector2f& uv = maps.barycentric(x, y);
      const double w1 = uv.x(), w2 = uv.y(), w0 = 1.0 - w1 - w2;
      Eigen::Vector3d albedo, normal;
      if (mesh == body_mesh && body_ != nullptr && triangle < body_->num_triangles()) {
        const Eigen::Vector3i t = body_->triangles.col(triangle);
        const Eigen::Vector3d rest = w0 * body_->rest_vertices.col(t[0]) +
                                     w1 * body_->rest_vertices.col(t[1]) +
                                     w2 * body_->rest_vertices.col(t[2]);
        const int corner = (w0 >= w1 && w0 >= w2) ? 0 : (w1 >= w2 ? 1 : 2);
        albedo = BodyAlbedo(PartFromIndex(body_->labels[t[corner]]), rest);
        if (body_normals.cols() == body_->num_vertices())
          normal = w0 * body_normals.col(t[0]) + w1 * body_normals.col(t[1]) +
                   w2 * body_normals.col(t[2]);
        else
          normal = world_from_camera.linear() * maps.normal(x, y).cast<double>();
      } else if (mesh == scene_mesh && scene_ != nullptr &&
                 triangle < static_cast<int>(scene_->surface.size())) {
        const int surface = scene_->surface[triangle];
        albedo = SceneAlbedo(surface, point);
        normal = surface == 0 ? Eigen::Vector3d::UnitY() : scene_->wall_normals[surface - 1];
      } else {
        albedo = Eigen::Vector3d(0.5, 0.5, 0.5);
        normal = Eigen::Vector3d::Zero();
      }
      const double length = normal.norm();
      double light = options_.ambient;
      if (length > 1e-12) {
        normal /= length;
        if (normal.dot(eye - point) < 0) normal = -normal;  // shade the side the camera sees
        light += options_.diffuse * std::max(0.0, normal.dot(options_.light_direction));
      } else {
        light += 0.5 * options_.diffuse;
      }
      const Eigen::Vector3d c = albedo * light;
      (*color)(x, y) = Rgb8{ToByte(c.x()), ToByte(c.y()), ToByte(c.z())};
    }
  }
}

}  // namespace mocap
