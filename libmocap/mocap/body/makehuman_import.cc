#include "mocap/body/makehuman_import.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include "mocap/body/mesh_check.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/text.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"

namespace mocap {
namespace {

using Json = nlohmann::json;

constexpr double kMetresPerObjUnit = 0.1;  // base.obj is in decimetres

// The 31 cmu_mb bones and the part each is merged into. The clavicles (LeftShoulder /
// RightShoulder) go to the chest: our model has no clavicle joint, and hanging the trapezius on
// the upper arm would swing it about the shoulder joint; the shoulder-cap blend between the
// clavicle and arm bones then becomes a chest / upper-arm blend. The hip-joint stubs
// (LHipJoint / RHipJoint, pelvis to hip) stay with the pelvis.
constexpr std::pair<const char*, Part> kBoneParts[] = {
    {"Hips", Part::kPelvis},
    {"LHipJoint", Part::kPelvis},
    {"RHipJoint", Part::kPelvis},
    {"LowerBack", Part::kAbdomen},
    {"Spine", Part::kChest},
    {"Spine1", Part::kChest},
    {"LeftShoulder", Part::kChest},
    {"RightShoulder", Part::kChest},
    {"Neck", Part::kHead},
    {"Neck1", Part::kHead},
    {"Head", Part::kHead},
    {"LeftArm", Part::kLeftUpperArm},
    {"LeftForeArm", Part::kLeftForearm},
    {"LeftHand", Part::kLeftHand},
    {"LeftFingerBase", Part::kLeftHand},
    {"LeftHandFinger1", Part::kLeftHand},
    {"LThumb", Part::kLeftHand},
    {"RightArm", Part::kRightUpperArm},
    {"RightForeArm", Part::kRightForearm},
    {"RightHand", Part::kRightHand},
    {"RightFingerBase", Part::kRightHand},
    {"RightHandFinger1", Part::kRightHand},
    {"RThumb", Part::kRightHand},
    {"LeftUpLeg", Part::kLeftThigh},
    {"LeftLeg", Part::kLeftShank},
    {"LeftFoot", Part::kLeftFoot},
    {"LeftToeBase", Part::kLeftFoot},
    {"RightUpLeg", Part::kRightThigh},
    {"RightLeg", Part::kRightShank},
    {"RightFoot", Part::kRightFoot},
    {"RightToeBase", Part::kRightFoot},
};

// Each part's joint is the head of the part's proximal bone (the root is handled separately,
// midway between the hips).
constexpr std::pair<Part, const char*> kJointBones[] = {
    {Part::kAbdomen, "LowerBack"},
    {Part::kChest, "Spine"},
    {Part::kHead, "Neck"},
    {Part::kLeftUpperArm, "LeftArm"},
    {Part::kLeftForearm, "LeftForeArm"},
    {Part::kLeftHand, "LeftHand"},
    {Part::kRightUpperArm, "RightArm"},
    {Part::kRightForearm, "RightForeArm"},
    {Part::kRightHand, "RightHand"},
    {Part::kLeftThigh, "LeftUpLeg"},
    {Part::kLeftShank, "LeftLeg"},
    {Part::kLeftFoot, "LeftFoot"},
    {Part::kRightThigh, "RightUpLeg"},
    {Part::kRightShank, "RightLeg"},
    {Part::kRightFoot, "RightFoot"},
};

struct ObjMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<int>> faces;  // 0-based
};

std::string_view NextToken(std::string_view line, size_t* position) {
  while (*position < line.size() && (line[*position] == ' ' || line[*position] == '\t')) {
    ++*position;
  }
  const size_t start = *position;
  while (*position < line.size() && line[*position] != ' ' && line[*position] != '\t') {
    ++*position;
  }
  return line.substr(start, *position - start);
}

// The lines of a file's text one at a time, without "\n" or "\r\n", numbered from 1 for the
// "file:line: problem" messages of the .obj and .target readers.
class TextLines {
 public:
  TextLines(const std::string& path, const std::string& text) : path_(path), text_(text) {}
  bool Next(std::string_view* line) {
    if (position_ >= text_.size()) return false;
    size_t end = text_.find('\n', position_);
    if (end == std::string::npos) end = text_.size();
    *line = std::string_view(text_.data() + position_, end - position_);
    position_ = end + 1;
    ++number_;
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    return true;
  }
  int number() const { return number_; }
  Status Error(const std::string& message) const {
    return Status::Error(path_ + ":" + std::to_string(number_) + ": " + message);
  }

 private:
  const std::string& path_;
  const std::string& text_;
  size_t position_ = 0;
  int number_ = 0;
};

Status ReadObj(const std::string& path, ObjMesh* mesh) {
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  TextLines lines(path, text);
  std::string_view line;
  while (lines.Next(&line)) {
    size_t at = 0;
    const std::string_view keyword = NextToken(line, &at);
    if (keyword == "v") {
      Eigen::Vector3d v;
      for (int k = 0; k < 3; ++k) {
        if (!ParseDouble(NextToken(line, &at), &v[k])) return lines.Error("bad vertex");
      }
      mesh->vertices.push_back(v);
    } else if (keyword == "f") {
      std::vector<int> face;
      for (std::string_view token = NextToken(line, &at); !token.empty();
           token = NextToken(line, &at)) {
        int64_t index = 0;
        if (!ParseInt64(token.substr(0, token.find('/')), &index)) return lines.Error("bad face");
        const int64_t count = static_cast<int64_t>(mesh->vertices.size());
        if (index < 0) index += count + 1;  // relative to the last vertex
        if (index < 1 || index > count) {
          return lines.Error("face vertex " + std::to_string(index) + " out of range (" +
                             std::to_string(count) + " vertices so far)");
        }
        face.push_back(static_cast<int>(index - 1));
      }
      if (face.size() < 3) return lines.Error("a face with fewer than 3 vertices");
      mesh->faces.push_back(std::move(face));
    }
  }
  if (mesh->vertices.empty()) return Status::Error(path + ": no vertices");
  return Status::Ok();
}

Status ReadJson(const std::string& path, Json* json) {
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  try {
    *json = Json::parse(text);
  } catch (const Json::exception& e) {
    return Status::Error(path + ": bad JSON (" + e.what() + ")");
  }
  if (!json->is_object()) return Status::Error(path + ": expected a JSON object");
  return Status::Ok();
}

// Vertex groups: {name: [[first, last], ...]} with inclusive ranges.
Status GroupVertices(const Json& groups, const std::string& path, const std::string& name,
                     int num_vertices, std::vector<int>* vertices) {
  vertices->clear();
  const auto it = groups.find(name);
  if (it == groups.end()) return Status::Error(path + ": no vertex group '" + name + "'");
  if (!it->is_array()) return Status::Error(path + ": group '" + name + "' is not a list");
  for (const Json& range : *it) {
    if (!range.is_array() || range.size() != 2 || !range[0].is_number_integer() ||
        !range[1].is_number_integer()) {
      return Status::Error(path + ": group '" + name + "' holds a bad range");
    }
    const int64_t first = range[0].get<int64_t>(), last = range[1].get<int64_t>();
    if (first < 0 || last < first || last >= num_vertices) {
      return Status::Error(path + ": group '" + name + "' has range [" + std::to_string(first) +
                           ", " + std::to_string(last) + "] outside the " +
                           std::to_string(num_vertices) + " vertices of base.obj");
    }
    for (int64_t v = first; v <= last; ++v) vertices->push_back(static_cast<int>(v));
  }
  if (vertices->empty()) return Status::Error(path + ": group '" + name + "' is empty");
  return Status::Ok();
}

// The obj vertices whose mean is a rig joint (a bone's head or tail): a joint cube, or listed
// vertices.
Status RigJointVertices(const Json& rig, const std::string& rig_path, const std::string& bone,
                        const char* end, const Json& groups, const std::string& groups_path,
                        int num_obj, std::vector<int>* vertices) {
  vertices->clear();
  const auto b = rig.find(bone);
  if (b == rig.end() || !b->is_object()) {
    return Status::Error(rig_path + ": no bone '" + bone + "'");
  }
  const auto j = b->find(end);
  if (j == b->end() || !j->is_object()) {
    return Status::Error(rig_path + ": bone '" + bone + "' has no " + end);
  }
  const std::string strategy = j->value("strategy", "");
  if (strategy == "CUBE") {
    const std::string cube = j->value("cube_name", "");
    MOCAP_RETURN_IF_ERROR(GroupVertices(groups, groups_path, cube, num_obj, vertices));
  } else if (strategy == "MEAN" || strategy == "VERTEX") {
    const auto list = j->find(strategy == "MEAN" ? "vertex_indices" : "vertex_index");
    if (list != j->end() && list->is_number_integer()) {
      vertices->push_back(list->get<int>());
    } else if (list != j->end() && list->is_array()) {
      for (const Json& v : *list) {
        if (!v.is_number_integer()) break;
        vertices->push_back(v.get<int>());
      }
    }
    if (vertices->empty()) {
      return Status::Error(rig_path + ": bone '" + bone + "' " + end + " lists no vertices");
    }
  } else {
    return Status::Error(rig_path + ": bone '" + bone + "' " + end + " has unsupported strategy '" +
                         strategy + "'");
  }
  for (int v : *vertices) {
    if (v < 0 || v >= num_obj) {
      return Status::Error(rig_path + ": bone '" + bone + "' " + end + " uses vertex " +
                           std::to_string(v) + " outside base.obj");
    }
  }
  return Status::Ok();
}

Eigen::Vector3d MeanOf(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& which) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int v : which) sum += points[v];
  return sum / static_cast<double>(which.size());
}

}  // namespace

std::string MakeHumanImportSummary::ToString() const {
  std::ostringstream out;
  out << "base.obj: " << obj_vertices << " vertices; body " << body_vertices << " vertices, "
      << body_quads << " quads + " << body_triangles_in << " triangles -> " << triangles
      << " triangles";
  if (dropped_faces > 0) out << ", " << dropped_faces << " faces on helper vertices dropped";
  out << ", " << holes_filled << " holes filled (" << fill_triangles << " triangles)";
  if (!targets.empty()) {
    out << ", " << targets.size() << (targets.size() == 1 ? " target" : " targets") << " moved "
        << vertices_moved << " body vertices (" << joints_carried << " joints carried by the body)";
  }
  out << std::fixed << std::setprecision(3);
  if (scale != 1.0) {
    out << ", height " << morphed_height << " m scaled by " << std::setprecision(4) << scale
        << std::setprecision(3) << " to " << height << " m";
  } else {
    out << ", height " << height << " m";
  }
  return out.str();
}

std::string MakeHumanImportSummary::TargetsReport() const {
  std::ostringstream out;
  for (const MakeHumanTargetReport& t : targets) {
    out << "target " << t.path << " x " << FormatDouble(t.weight) << ": " << t.vertices
        << " vertices (" << t.body_vertices << " body), "
        << (t.moves_rig ? "moves the rig's joint cubes" : "joints follow the body") << "\n";
  }
  return out.str();
}

Status MakeHumanImportOptions::Validate() const {
  for (const MakeHumanTarget& t : targets) {
    if (!std::isfinite(t.weight) || t.weight < MakeHumanTarget::kMinWeight ||
        t.weight > MakeHumanTarget::kMaxWeight) {
      return Status::Error("target " + t.path + ": weight " + FormatDouble(t.weight) +
                           " is not in [" + FormatDouble(MakeHumanTarget::kMinWeight) + ", " +
                           FormatDouble(MakeHumanTarget::kMaxWeight) + "]");
    }
  }
  if (height != 0.0 && !(height >= kMinHeight && height <= kMaxHeight)) {
    return Status::Error("height " + FormatDouble(height) + " m is not in [" +
                         FormatDouble(kMinHeight) + ", " + FormatDouble(kMaxHeight) + "] m");
  }
  return Status::Ok();
}

Status ReadMakeHumanTarget(const std::string& path, int num_obj_vertices,
                           std::vector<std::pair<int, Eigen::Vector3d>>* offsets) {
  offsets->clear();
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  std::unordered_map<int, int> first_line;  // vertex -> line that listed it
  TextLines lines(path, text);
  std::string_view line;
  while (lines.Next(&line)) {
    size_t at = 0;
    const std::string_view first = NextToken(line, &at);
    if (first.empty() || first[0] == '#') continue;
    std::string_view rest[3];
    for (auto& token : rest) token = NextToken(line, &at);
    if (rest[2].empty() || !NextToken(line, &at).empty()) {
      return lines.Error("expected 'index dx dy dz'");
    }
    int64_t index = 0;
    if (!ParseInt64(first, &index) || index < 0) {
      return lines.Error("bad vertex index " + Excerpt(first));
    }
    if (index >= num_obj_vertices) {
      return lines.Error("vertex index " + std::to_string(index) + " beyond the " +
                         std::to_string(num_obj_vertices) + " vertices of base.obj");
    }
    Eigen::Vector3d offset;
    for (int k = 0; k < 3; ++k) {
      if (!ParseDouble(rest[k], &offset[k])) {
        return lines.Error("bad offset " + Excerpt(rest[k]) + " (not a finite number)");
      }
    }
    const auto [it, inserted] = first_line.emplace(static_cast<int>(index), lines.number());
    if (!inserted) {
      return lines.Error("vertex " + std::to_string(index) + " listed twice (also on line " +
                         std::to_string(it->second) + ")");
    }
    offsets->emplace_back(static_cast<int>(index), offset);
  }
  if (offsets->empty()) return Status::Error(path + ": no vertex offsets");
  return Status::Ok();
}

Eigen::VectorXd MeanValueCoordinates(const Eigen::Matrix3Xd& vertices,
                                     const Eigen::Matrix3Xi& triangles,
                                     const Eigen::Vector3d& point) {
  // Ju, Schaefer, Warren, "Mean value coordinates for closed triangular meshes" (SIGGRAPH 2005),
  // the robust form of their figure 4.
  constexpr double kEpsilon = 1e-12;
  constexpr double kPi = 3.14159265358979323846;
  const int n = static_cast<int>(vertices.cols());
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(n);
  Eigen::Matrix3Xd unit(3, n);
  Eigen::VectorXd distance(n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d d = vertices.col(v) - point;
    distance[v] = d.norm();
    if (distance[v] < kEpsilon) {  // on a vertex
      weights[v] = 1.0;
      return weights;
    }
    unit.col(v) = d / distance[v];
  }
  for (int f = 0; f < triangles.cols(); ++f) {
    const int p[3] = {triangles(0, f), triangles(1, f), triangles(2, f)};
    double theta[3], c[3], s[3];
    for (int i = 0; i < 3; ++i) {
      const double l = (unit.col(p[(i + 1) % 3]) - unit.col(p[(i + 2) % 3])).norm();
      theta[i] = 2.0 * std::asin(std::min(1.0, 0.5 * l));
    }
    const double h = 0.5 * (theta[0] + theta[1] + theta[2]);
    if (kPi - h < kEpsilon) {  // on the triangle: its barycentric coordinates
      weights.setZero();
      for (int i = 0; i < 3; ++i) {
        weights[p[i]] = std::sin(theta[i]) * distance[p[(i + 1) % 3]] * distance[p[(i + 2) % 3]];
      }
      return weights / weights.sum();
    }
    const double sign = unit.col(p[0]).dot(unit.col(p[1]).cross(unit.col(p[2]))) > 0 ? 1.0 : -1.0;
    bool coplanar = false;
    for (int i = 0; i < 3; ++i) {
      c[i] = 2.0 * std::sin(h) * std::sin(h - theta[i]) /
                 (std::sin(theta[(i + 1) % 3]) * std::sin(theta[(i + 2) % 3])) -
             1.0;
      s[i] = sign * std::sqrt(std::max(0.0, 1.0 - c[i] * c[i]));
      coplanar = coplanar || std::abs(s[i]) <= kEpsilon;
    }
    if (coplanar) continue;  // in the triangle's plane, outside it: no contribution
    for (int i = 0; i < 3; ++i) {
      const int a = (i + 1) % 3, b = (i + 2) % 3;
      weights[p[i]] += (theta[i] - c[a] * theta[b] - c[b] * theta[a]) /
                       (distance[p[i]] * std::sin(theta[a]) * s[b]);
    }
  }
  return weights / weights.sum();
}

bool CmuMbBonePart(const std::string& bone, Part* part) {
  for (const auto& [name, p] : kBoneParts) {
    if (bone == name) {
      *part = p;
      return true;
    }
  }
  return false;
}

int FillBoundaryLoops(Eigen::Matrix3Xi* triangles, int* added) {
  // Half-edges a -> b used by the triangles; a boundary half-edge has no b -> a twin.
  auto key = [](int a, int b) {
    return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b);
  };
  std::unordered_map<uint64_t, int> used;
  used.reserve(triangles->cols() * 3);
  for (int f = 0; f < triangles->cols(); ++f) {
    for (int k = 0; k < 3; ++k) ++used[key((*triangles)(k, f), (*triangles)((k + 1) % 3, f))];
  }
  // Boundary half-edges by their start, ordered so that the result is deterministic.
  std::multimap<int, int> next;
  for (const auto& [edge, count] : used) {
    const int a = static_cast<int>(edge >> 32), b = static_cast<int>(edge & 0xffffffffu);
    if (used.count(key(b, a)) == 0) next.emplace(a, b);
  }
  std::vector<Eigen::Vector3i> fill;
  int loops = 0;
  // Triangle (a0, a_{i+1}, a_i) runs each boundary edge a_i -> a_{i+1} backwards.
  auto close = [&](const std::vector<int>& loop, size_t first) {
    if (loop.size() - first < 3) return;
    for (size_t i = first + 1; i + 1 < loop.size(); ++i) {
      fill.emplace_back(loop[first], loop[i + 1], loop[i]);
    }
    ++loops;
  };
  std::vector<int> path;
  std::unordered_map<int, size_t> on_path;
  while (!next.empty()) {
    // Walk a0 -> a1 -> ... along the boundary; where the walk comes back to a vertex it has
    // passed (two holes touching at a vertex), the part since then is a loop of its own.
    auto it = next.begin();
    path.assign(1, it->first);
    on_path.clear();
    on_path[it->first] = 0;
    int current = it->second;
    next.erase(it);
    while (true) {
      if (current == path[0]) {
        close(path, 0);
        break;
      }
      const auto seen = on_path.find(current);
      if (seen != on_path.end()) {
        const size_t k = seen->second;
        close(path, k);
        for (size_t i = k + 1; i < path.size(); ++i) on_path.erase(path[i]);
        path.resize(k + 1);
      } else {
        on_path[current] = path.size();
        path.push_back(current);
      }
      const auto step = next.find(current);
      if (step == next.end()) break;  // an open chain (non-manifold): left as it is
      current = step->second;
      next.erase(step);
    }
  }
  const int old_count = static_cast<int>(triangles->cols());
  triangles->conservativeResize(3, old_count + static_cast<int>(fill.size()));
  for (size_t i = 0; i < fill.size(); ++i) triangles->col(old_count + i) = fill[i];
  if (added != nullptr) *added = static_cast<int>(fill.size());
  return loops;
}

Status ImportMakeHuman(const std::string& makehuman_dir, BodyModel* body,
                       MakeHumanImportSummary* summary) {
  return ImportMakeHuman(makehuman_dir, MakeHumanImportOptions(), body, summary);
}

Status ImportMakeHuman(const std::string& makehuman_dir, const MakeHumanImportOptions& options,
                       BodyModel* body, MakeHumanImportSummary* summary) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("MakeHuman import"));
  MakeHumanImportSummary report;
  BodyModel result;  // *body changes only on success
  const std::string obj_path = JoinPath(makehuman_dir, "base.obj");
  const std::string groups_path = JoinPath(makehuman_dir, "basemesh_vertex_groups.json");
  const std::string rig_path = JoinPath(makehuman_dir, "rigs/rig.cmu_mb.json");
  const std::string weights_path = JoinPath(makehuman_dir, "rigs/weights.cmu_mb.json");

  ObjMesh obj;
  MOCAP_RETURN_IF_ERROR(ReadObj(obj_path, &obj));
  const int num_obj = static_cast<int>(obj.vertices.size());
  report.obj_vertices = num_obj;

  // Morph targets on all obj vertices: base + sum of weight * offset.
  const std::vector<Eigen::Vector3d> base_vertices = obj.vertices;
  std::vector<std::vector<std::pair<int, Eigen::Vector3d>>> target_offsets(options.targets.size());
  for (size_t t = 0; t < options.targets.size(); ++t) {
    const MakeHumanTarget& target = options.targets[t];
    MOCAP_RETURN_IF_ERROR(ReadMakeHumanTarget(target.path, num_obj, &target_offsets[t]));
    for (const auto& [v, offset] : target_offsets[t]) obj.vertices[v] += target.weight * offset;
  }
  Json groups, rig, weights_file;
  MOCAP_RETURN_IF_ERROR(ReadJson(groups_path, &groups));
  MOCAP_RETURN_IF_ERROR(ReadJson(rig_path, &rig));
  MOCAP_RETURN_IF_ERROR(ReadJson(weights_path, &weights_file));

  // The body is the vertex group "body", which must be the first vertices of the obj.
  std::vector<int> body_group;
  MOCAP_RETURN_IF_ERROR(GroupVertices(groups, groups_path, "body", num_obj, &body_group));
  for (int i = 0; i < static_cast<int>(body_group.size()); ++i) {
    if (body_group[i] != i) {
      return Status::Error(groups_path + ": group 'body' is not the first vertices of base.obj");
    }
  }
  const int num_body = static_cast<int>(body_group.size());
  report.body_vertices = num_body;

  // Faces on body vertices only; quads split along the shorter diagonal of the base mesh (better
  // triangles; the same ones whatever the targets, which keeps the joints linear in them).
  std::vector<Eigen::Vector3i> tris;
  tris.reserve(2 * obj.faces.size());
  for (const std::vector<int>& face : obj.faces) {
    const int in_body = static_cast<int>(
        std::count_if(face.begin(), face.end(), [&](int v) { return v < num_body; }));
    if (in_body == 0) continue;
    if (in_body < static_cast<int>(face.size())) {
      ++report.dropped_faces;
      continue;
    }
    if (face.size() == 3) {
      ++report.body_triangles_in;
      tris.emplace_back(face[0], face[1], face[2]);
    } else if (face.size() == 4) {
      ++report.body_quads;
      const auto& p = base_vertices;  // the same triangles for every morph
      if ((p[face[0]] - p[face[2]]).squaredNorm() <= (p[face[1]] - p[face[3]]).squaredNorm()) {
        tris.emplace_back(face[0], face[1], face[2]);
        tris.emplace_back(face[0], face[2], face[3]);
      } else {
        tris.emplace_back(face[0], face[1], face[3]);
        tris.emplace_back(face[1], face[2], face[3]);
      }
    } else {
      for (size_t k = 1; k + 1 < face.size(); ++k) tris.emplace_back(face[0], face[k], face[k + 1]);
    }
  }
  Eigen::Matrix3Xi triangles(3, tris.size());
  for (size_t f = 0; f < tris.size(); ++f) triangles.col(f) = tris[f];
  report.holes_filled = FillBoundaryLoops(&triangles, &report.fill_triangles);
  report.triangles = static_cast<int>(triangles.cols());

  // Units and frame: base.obj is already +Y up, facing +Z, the character's left at +X (its
  // "Left" vertex group and Left* bones lie at x > 0); only the scale and the origin change.
  Eigen::Matrix3Xd vertices(3, num_body);
  for (int v = 0; v < num_body; ++v) vertices.col(v) = obj.vertices[v] * kMetresPerObjUnit;
  const MeshTopologyReport topology = AnalyseMeshTopology(vertices, triangles);
  if (!topology.watertight()) {
    return Status::Error(obj_path + ": the body mesh is not watertight after filling " +
                         std::to_string(report.holes_filled) + " holes (" + topology.ToString() +
                         ")");
  }

  // Skinning: bone weights summed per part.
  const auto weight_map = weights_file.find("weights");
  if (weight_map == weights_file.end() || !weight_map->is_object()) {
    return Status::Error(weights_path + ": no 'weights' object");
  }
  std::vector<std::array<double, kNumParts>> part_weights(num_body);
  for (auto& w : part_weights) w.fill(0.0);
  std::vector<double> head_bone_weight(num_body, 0.0);
  for (const auto& [bone, list] : weight_map->items()) {
    Part part;
    if (!CmuMbBonePart(bone, &part)) {
      return Status::Error(weights_path + ": unknown cmu_mb bone '" + bone + "'");
    }
    if (!list.is_array())
      return Status::Error(weights_path + ": bone '" + bone + "' is not a list");
    for (const Json& pair : list) {
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_integer() ||
          !pair[1].is_number()) {
        return Status::Error(weights_path + ": bone '" + bone + "' holds a bad [vertex, weight]");
      }
      const int64_t v = pair[0].get<int64_t>();
      const double weight = pair[1].get<double>();
      if (v < 0 || v >= num_obj) {
        return Status::Error(weights_path + ": bone '" + bone + "' weights vertex " +
                             std::to_string(v) + " outside base.obj");
      }
      if (!std::isfinite(weight) || weight < 0) {
        return Status::Error(weights_path + ": bone '" + bone + "' has weight " +
                             FormatDouble(weight) + " on vertex " + std::to_string(v));
      }
      if (v >= num_body) continue;  // helper geometry
      part_weights[v][PartIndex(part)] += weight;
      if (bone == "Head") head_bone_weight[v] += weight;
    }
  }
  result.weights.assign(num_body, SkinWeights());
  result.labels.assign(num_body, 0);
  std::array<int, kNumParts> order;
  for (int v = 0; v < num_body; ++v) {
    const std::array<double, kNumParts>& w = part_weights[v];
    std::iota(order.begin(), order.end(), 0);
    // Largest first; ties by part index so the result does not depend on the sort.
    std::partial_sort(order.begin(), order.begin() + 4, order.end(),
                      [&](int a, int b) { return w[a] > w[b] || (w[a] == w[b] && a < b); });
    const double kept = w[order[0]] + w[order[1]] + w[order[2]] + w[order[3]];
    if (!(kept > 0)) {
      return Status::Error(weights_path + ": body vertex " + std::to_string(v) +
                           " has no skinning weight");
    }
    SkinWeights& out = result.weights[v];
    for (int k = 0; k < 4; ++k) {
      out.parts[k] = static_cast<uint8_t>(order[k]);
      out.weights[k] = static_cast<float>(w[order[k]] / kept);
    }
    result.labels[v] = static_cast<uint8_t>(order[0]);
  }

  // Joint centres (obj coordinates, scaled below) from the rig's joint cubes, which the targets
  // move with the mesh. A target that lists none of a joint's cube vertices (MakeHuman's weight
  // and muscle targets leave the rig alone) carries the joint with the body instead: the joint
  // keeps its mean value coordinates in the base body mesh, i.e. it moves by their weighted mean
  // of the target's body-vertex offsets (exact for translations and scalings; a limb growing
  // evenly all round leaves its joints in place). docs/body_model.md has the measurements.
  std::vector<std::vector<char>> target_lists(options.targets.size());
  for (size_t t = 0; t < options.targets.size(); ++t) {
    target_lists[t].assign(num_obj, 0);
    for (const auto& entry : target_offsets[t]) target_lists[t][entry.first] = 1;
  }
  Eigen::Matrix3Xd base_body(3, num_body);
  for (int v = 0; v < num_body; ++v) base_body.col(v) = base_vertices[v];
  std::vector<char> target_moves_rig(options.targets.size(), 0);
  std::array<Eigen::Vector3d, kNumParts> joints;
  for (const auto& [part, bone] : kJointBones) {
    std::vector<int> sources;
    MOCAP_RETURN_IF_ERROR(
        RigJointVertices(rig, rig_path, bone, "head", groups, groups_path, num_obj, &sources));
    Eigen::Vector3d& joint = joints[PartIndex(part)];
    joint = MeanOf(obj.vertices, sources);
    Eigen::VectorXd coordinates;  // computed when first needed
    for (size_t t = 0; t < options.targets.size(); ++t) {
      const bool listed = std::any_of(sources.begin(), sources.end(),
                                      [&](int v) { return target_lists[t][v] != 0; });
      if (listed) {
        target_moves_rig[t] = 1;
        continue;
      }
      if (coordinates.size() == 0) {
        coordinates = MeanValueCoordinates(base_body, triangles, MeanOf(base_vertices, sources));
        ++report.joints_carried;
      }
      Eigen::Vector3d carried = Eigen::Vector3d::Zero();
      for (const auto& [v, offset] : target_offsets[t]) {
        if (v < num_body) carried += coordinates[v] * offset;
      }
      joint += options.targets[t].weight * carried;
    }
  }
  joints[PartIndex(Part::kPelvis)] =
      0.5 * (joints[PartIndex(Part::kLeftThigh)] + joints[PartIndex(Part::kRightThigh)]);
  for (auto& j : joints) j *= kMetresPerObjUnit;
  for (size_t t = 0; t < options.targets.size(); ++t) {
    MakeHumanTargetReport entry;
    entry.path = options.targets[t].path;
    entry.weight = options.targets[t].weight;
    entry.vertices = static_cast<int>(target_offsets[t].size());
    entry.body_vertices =
        static_cast<int>(std::count_if(target_offsets[t].begin(), target_offsets[t].end(),
                                       [&](const auto& e) { return e.first < num_body; }));
    entry.moves_rig = target_moves_rig[t] != 0;
    report.targets.push_back(entry);
  }
  for (int v = 0; v < num_body; ++v) {
    if (obj.vertices[v] != base_vertices[v]) ++report.vertices_moved;
  }
  // The head centre: middle of the box around the vertices the Head bone mostly moves (the
  // vertex centroid would sit too far forward, the face being much denser than the skull).
  Eigen::Vector3d head_min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d head_max = -head_min;
  for (int v = 0; v < num_body; ++v) {
    if (head_bone_weight[v] > 0.5) {
      head_min = head_min.cwiseMin(vertices.col(v));
      head_max = head_max.cwiseMax(vertices.col(v));
    }
  }
  if (!(head_min.array() <= head_max.array()).all()) {
    return Status::Error(weights_path + ": no vertex is mostly on the Head bone");
  }
  Eigen::Vector3d head_centre = 0.5 * (head_min + head_max);

  // Feet on y = 0 and the root joint above the origin.
  const Eigen::Vector3d offset(-joints[PartIndex(Part::kPelvis)].x(), -vertices.row(1).minCoeff(),
                               -joints[PartIndex(Part::kPelvis)].z());
  vertices.colwise() += offset;
  for (auto& j : joints) j += offset;
  head_centre += offset;
  report.morphed_height = vertices.row(1).maxCoeff();
  // A uniform scale about the point on the floor under the root: the feet stay on y = 0.
  if (options.height > 0) {
    report.scale = options.height / report.morphed_height;
    vertices *= report.scale;
    for (auto& j : joints) j *= report.scale;
    head_centre *= report.scale;
  }
  report.height = vertices.row(1).maxCoeff();

  result.rest_vertices = std::move(vertices);
  result.triangles = std::move(triangles);
  result.skeleton = Skeleton::FromJointCentres(joints, head_centre);
  MOCAP_RETURN_IF_ERROR(result.Validate().WithContext(makehuman_dir + ": imported body"));
  *body = std::move(result);
  if (summary != nullptr) *summary = report;
  return Status::Ok();
}

}  // namespace mocap
