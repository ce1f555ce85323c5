#include "mocap/body/body_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>

#include "mocap/body/body_shape.h"
#include "mocap/body/template_body.h"
#include "mocap/core/text.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBuiltinDefault = "builtin:default";
constexpr const char* kFormatName = "libmocap-body";

// The evaluation joints of DESIGN.md §5: every body must carry them as sites.
constexpr const char* kEvaluationSites[] = {
    "head",       "neck",        "torso",      "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist",   "left_hip",
    "right_hip",  "left_knee",   "right_knee", "left_ankle",    "right_ankle"};

// ---------------------------------------------------------------------------------------------
// Numbers as text.

// Shortest text that reads back to exactly the same double; YAML's spelling of infinities.
std::string YamlNumber(double value) {
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  return FormatDouble(value);
}

// Shortest text that reads back (through a double) to exactly the same float.
std::string FloatText(float value) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  CHECK(error == std::errc());
  return std::string(buffer, end);
}

std::string VectorYaml(const Eigen::Vector3d& v) {
  return "[" + YamlNumber(v.x()) + ", " + YamlNumber(v.y()) + ", " + YamlNumber(v.z()) + "]";
}

// Names are written unquoted, so they are restricted to what needs no quoting in YAML or CSV
// and cannot be read as YAML's null.
bool IsPlainName(const std::string& name) {
  if (name.empty() || name == "null" || name == "Null" || name == "NULL") return false;
  if (!(std::isalnum(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) {
      return false;
    }
  }
  return true;
}

const char* DofTypeName(DofType type) {
  switch (type) {
    case DofType::kTranslation:
      return "translation";
    case DofType::kRootRotation:
      return "root_rotation";
    case DofType::kHinge:
      return "hinge";
  }
  return "unknown";
}

bool DofTypeFromName(const std::string& name, DofType* type) {
  for (DofType t : {DofType::kTranslation, DofType::kRootRotation, DofType::kHinge}) {
    if (name == DofTypeName(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// skeleton.yaml

Status SkeletonYaml(const Skeleton& skeleton, std::string* text) {
  std::ostringstream out;
  out << kSkeletonMarker
      << " (docs/body_model.md): metres and radians, rest pose in the\n"
         "# skeleton frame (+Y up, the subject faces +Z, its left is +X).\n";
  out << "format: " << kFormatName << "\n";
  out << "version: " << kBodyFolderVersion << "\n";
  out << "parts:\n";
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    Part parent;
    out << "  - {name: " << PartName(part)
        << ", parent: " << (ParentPart(part, &parent) ? PartName(parent) : "~")
        << ", joint: " << JointName(part)
        << ", rest_joint_centre: " << VectorYaml(skeleton.rest_joint_centre(part)) << "}\n";
  }
  out << "dofs:\n";
  for (const Dof& dof : skeleton.dofs()) {
    if (!IsPlainName(dof.name)) return Status::Error("DoF name \"" + dof.name + "\" is not plain");
    out << "  - {name: " << dof.name << ", type: " << DofTypeName(dof.type)
        << ", part: " << PartName(dof.part) << ", axis: " << VectorYaml(dof.axis)
        << ", lower: " << YamlNumber(dof.lower) << ", upper: " << YamlNumber(dof.upper) << "}\n";
  }
  out << "sites:\n";
  for (const Site& site : skeleton.sites()) {
    if (!IsPlainName(site.name)) {
      return Status::Error("site name \"" + site.name +
                           "\" must be letters, digits, '_', '-' and '.' (not first)");
    }
    out << "  - {name: " << site.name << ", part: " << PartName(site.part)
        << ", rest_position: " << VectorYaml(site.rest_position) << "}\n";
  }
  *text = out.str();
  return Status::Ok();
}

// Reads skeleton.yaml; every error is "path:line: problem".
class SkeletonYamlReader {
 public:
  explicit SkeletonYamlReader(std::string path) : path_(std::move(path)) {}

  Status Read(const std::string& text, Skeleton* skeleton) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      return Status::Error(path_ + ":" + std::to_string(e.mark.line + 1) + ": bad YAML (" +
                           Excerpt(e.msg, 120) + ")");
    }
    try {
      return ReadRoot(root, skeleton);
    } catch (const YAML::Exception& e) {
      // Defensive: the checks below should leave nothing for yaml-cpp to throw about.
      return Status::Error(path_ + ":" + std::to_string(e.mark.line + 1) + ": " +
                           Excerpt(e.msg, 120));
    }
  }

 private:
  Status Error(const YAML::Node& node, const std::string& message) const {
    const YAML::Mark mark = node.Mark();
    if (mark.is_null()) return Status::Error(path_ + ": " + message);
    return Status::Error(path_ + ":" + std::to_string(mark.line + 1) + ": " + message);
  }

  // Only the listed keys may appear (a misspelt key is an error, not a silent default).
  Status CheckKeys(const YAML::Node& map, const std::set<std::string>& allowed,
                   const std::string& what) const {
    for (const auto& item : map) {
      if (!item.first.IsScalar() || allowed.count(item.first.Scalar()) == 0) {
        return Error(item.first, "unknown key " +
                                     Excerpt(item.first.IsScalar() ? item.first.Scalar() : "?") +
                                     " in " + what);
      }
    }
    return Status::Ok();
  }

  Status GetMap(const YAML::Node& parent, const std::string& key, const std::string& what,
                YAML::Node* node) const {
    const YAML::Node child = parent[key];
    if (!child) return Error(parent, what + " has no '" + key + "'");
    *node = child;
    return Status::Ok();
  }

  Status GetString(const YAML::Node& parent, const std::string& key, const std::string& what,
                   std::string* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(GetMap(parent, key, what, &node));
    if (!node.IsScalar()) return Error(node, "'" + key + "' of " + what + " must be a name");
    *value = node.Scalar();
    return Status::Ok();
  }

  Status GetPart(const YAML::Node& parent, const std::string& key, const std::string& what,
                 Part* part) const {
    std::string name;
    MOCAP_RETURN_IF_ERROR(GetString(parent, key, what, &name));
    if (!PartFromName(name, part)) {
      return Error(parent[key], "unknown part " + Excerpt(name) + " in " + what);
    }
    return Status::Ok();
  }

  // A finite number, or with allow_infinite also .inf / -.inf; never NaN.
  Status ToNumber(const YAML::Node& node, const std::string& what, bool allow_infinite,
                  double* value) const {
    if (!node.IsScalar()) return Error(node, what + " must be a number");
    const std::string& text = node.Scalar();
    if (ParseDouble(text, value)) return Status::Ok();
    if (allow_infinite) {
      static const std::set<std::string> kPlus = {".inf",  ".Inf",  ".INF",
                                                  "+.inf", "+.Inf", "+.INF"};
      static const std::set<std::string> kMinus = {"-.inf", "-.Inf", "-.INF"};
      if (kPlus.count(text)) {
        *value = std::numeric_limits<double>::infinity();
        return Status::Ok();
      }
      if (kMinus.count(text)) {
        *value = -std::numeric_limits<double>::infinity();
        return Status::Ok();
      }
    }
    return Error(node, what + " is not a finite number: " + Excerpt(text));
  }

  Status GetNumber(const YAML::Node& parent, const std::string& key, const std::string& what,
                   bool allow_infinite, double* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(GetMap(parent, key, what, &node));
    return ToNumber(node, "'" + key + "' of " + what, allow_infinite, value);
  }

  Status GetVector(const YAML::Node& parent, const std::string& key, const std::string& what,
                   Eigen::Vector3d* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(GetMap(parent, key, what, &node));
    const std::string field = "'" + key + "' of " + what;
    if (!node.IsSequence() || node.size() != 3) {
      return Error(node, field + " must be a list of 3 numbers");
    }
    for (int k = 0; k < 3; ++k) {
      MOCAP_RETURN_IF_ERROR(ToNumber(node[k], field, false, &(*value)[k]));
    }
    return Status::Ok();
  }

  Status GetList(const YAML::Node& root, const std::string& key, YAML::Node* node) const {
    MOCAP_RETURN_IF_ERROR(GetMap(root, key, "the skeleton", node));
    if (!node->IsSequence()) return Error(*node, "'" + key + "' must be a list");
    for (const YAML::Node& item : *node) {
      if (!item.IsMap()) return Error(item, "every entry of '" + key + "' must be a map");
    }
    return Status::Ok();
  }

  Status ReadRoot(const YAML::Node& root, Skeleton* skeleton) {
    if (!root.IsMap())
      return Error(root, "expected a map with format, version, parts, dofs, sites");
    MOCAP_RETURN_IF_ERROR(
        CheckKeys(root, {"format", "version", "parts", "dofs", "sites"}, "the skeleton"));
    std::string format;
    MOCAP_RETURN_IF_ERROR(GetString(root, "format", "the skeleton", &format));
    if (format != kFormatName) {
      return Error(root["format"],
                   "format is " + Excerpt(format) + ", expected '" + kFormatName + "'");
    }
    double version = 0;
    MOCAP_RETURN_IF_ERROR(GetNumber(root, "version", "the skeleton", false, &version));
    if (version != kBodyFolderVersion) {
      return Error(root["version"], "unsupported version " + root["version"].Scalar() +
                                        " (this build reads version " +
                                        std::to_string(kBodyFolderVersion) + ")");
    }

    Skeleton result;  // the fixed layout; the file fills in its numbers
    YAML::Node parts, dofs, sites;
    MOCAP_RETURN_IF_ERROR(GetList(root, "parts", &parts));
    MOCAP_RETURN_IF_ERROR(GetList(root, "dofs", &dofs));
    MOCAP_RETURN_IF_ERROR(GetList(root, "sites", &sites));

    std::array<bool, kNumParts> seen{};
    for (const YAML::Node& entry : parts) {
      MOCAP_RETURN_IF_ERROR(
          CheckKeys(entry, {"name", "parent", "joint", "rest_joint_centre"}, "a part"));
      Part part;
      MOCAP_RETURN_IF_ERROR(GetPart(entry, "name", "a part", &part));
      const std::string what = std::string("part '") + PartName(part) + "'";
      if (seen[PartIndex(part)]) return Error(entry, what + " appears twice");
      seen[PartIndex(part)] = true;
      Part expected_parent;
      const bool has_parent = ParentPart(part, &expected_parent);
      const YAML::Node parent = entry["parent"];
      if (!parent) return Error(entry, what + " has no 'parent'");
      if (!has_parent) {
        if (!parent.IsNull()) return Error(parent, what + " is the root: its parent must be ~");
      } else {
        if (!parent.IsScalar() || parent.Scalar() != PartName(expected_parent)) {
          return Error(parent, what + " must have parent '" + PartName(expected_parent) + "'");
        }
      }
      if (const YAML::Node joint = entry["joint"]) {
        if (!joint.IsScalar() || joint.Scalar() != JointName(part)) {
          return Error(joint, what + " has joint " +
                                  Excerpt(joint.IsScalar() ? joint.Scalar() : "?") +
                                  ", expected '" + JointName(part) + "'");
        }
      }
      Eigen::Vector3d centre;
      MOCAP_RETURN_IF_ERROR(GetVector(entry, "rest_joint_centre", what, &centre));
      result.set_rest_joint_centre(part, centre);
    }
    for (int p = 0; p < kNumParts; ++p) {
      if (!seen[p])
        return Error(parts, std::string("part '") + PartName(PartFromIndex(p)) + "' is missing");
    }

    if (static_cast<int>(dofs.size()) != kNumBodyDofs) {
      return Error(dofs, "there are " + std::to_string(dofs.size()) + " DoFs, expected " +
                             std::to_string(kNumBodyDofs) + " in the fixed layout");
    }
    for (int i = 0; i < kNumBodyDofs; ++i) {
      const YAML::Node entry = dofs[i];
      MOCAP_RETURN_IF_ERROR(
          CheckKeys(entry, {"name", "type", "part", "axis", "lower", "upper"}, "a DoF"));
      Dof& dof = result.mutable_dof(i);  // holds the layout's name, type and part
      const std::string what = "DoF " + std::to_string(i) + " ('" + dof.name + "')";
      std::string name, type_name;
      MOCAP_RETURN_IF_ERROR(GetString(entry, "name", what, &name));
      if (name != dof.name) {
        return Error(entry["name"], what + " is named " + Excerpt(name) +
                                        ": the DoFs must follow the fixed layout");
      }
      MOCAP_RETURN_IF_ERROR(GetString(entry, "type", what, &type_name));
      DofType type;
      if (!DofTypeFromName(type_name, &type)) {
        return Error(entry["type"], what + " has unknown type " + Excerpt(type_name) +
                                        " (translation, root_rotation or hinge)");
      }
      if (type != dof.type) {
        return Error(entry["type"], what + " must have type " + DofTypeName(dof.type));
      }
      Part part;
      MOCAP_RETURN_IF_ERROR(GetPart(entry, "part", what, &part));
      if (part != dof.part) {
        return Error(entry["part"], what + " must be on part '" + PartName(dof.part) + "'");
      }
      MOCAP_RETURN_IF_ERROR(GetVector(entry, "axis", what, &dof.axis));
      MOCAP_RETURN_IF_ERROR(GetNumber(entry, "lower", what, true, &dof.lower));
      MOCAP_RETURN_IF_ERROR(GetNumber(entry, "upper", what, true, &dof.upper));
    }

    std::vector<Site> site_list;
    site_list.reserve(sites.size());
    for (const YAML::Node& entry : sites) {
      MOCAP_RETURN_IF_ERROR(CheckKeys(entry, {"name", "part", "rest_position"}, "a site"));
      Site site;
      MOCAP_RETURN_IF_ERROR(GetString(entry, "name", "a site", &site.name));
      if (!IsPlainName(site.name)) {
        return Error(entry["name"], "site name " + Excerpt(site.name) +
                                        " must be letters, digits, '_', '-' and '.' (not first)");
      }
      const std::string what = "site " + Excerpt(site.name);
      for (const Site& other : site_list) {
        if (other.name == site.name) return Error(entry, what + " appears twice");
      }
      MOCAP_RETURN_IF_ERROR(GetPart(entry, "part", what, &site.part));
      MOCAP_RETURN_IF_ERROR(GetVector(entry, "rest_position", what, &site.rest_position));
      site_list.push_back(std::move(site));
    }
    for (const char* name : kEvaluationSites) {
      const bool found = std::any_of(site_list.begin(), site_list.end(),
                                     [&](const Site& s) { return s.name == name; });
      if (!found) return Error(sites, std::string("evaluation site '") + name + "' is missing");
    }
    result.set_sites(std::move(site_list));

    MOCAP_RETURN_IF_ERROR(result.Validate().WithContext(path_));
    *skeleton = std::move(result);
    return Status::Ok();
  }

  std::string path_;
};

// ---------------------------------------------------------------------------------------------
// skinning.csv

std::vector<std::string> SkinningHeader() {
  std::vector<std::string> header = {"vertex", "label"};
  for (int k = 0; k < 4; ++k) {
    header.push_back("part" + std::to_string(k));
    header.push_back("weight" + std::to_string(k));
  }
  return header;
}

std::string SkinningCsv(const BodyModel& body) {
  CsvWriter writer(SkinningHeader());
  for (int v = 0; v < body.num_vertices(); ++v) {
    writer.Add(v).Add(PartName(PartFromIndex(body.labels[v])));
    const SkinWeights& w = body.weights[v];
    for (int k = 0; k < 4; ++k) {
      writer.Add(PartName(PartFromIndex(w.parts[k])))
          .Add(std::string_view(FloatText(w.weights[k])));
    }
    writer.EndRow();
  }
  return writer.contents();
}

Status ReadSkinningCsv(const std::string& path, std::vector<SkinWeights>* weights,
                       std::vector<uint8_t>* labels) {
  CsvReader reader;
  MOCAP_RETURN_IF_ERROR(reader.Open(path));
  const std::vector<std::string> names = SkinningHeader();
  std::array<int, 10> column{};
  for (int c = 0; c < 10; ++c) MOCAP_RETURN_IF_ERROR(reader.RequireColumn(names[c], &column[c]));
  weights->clear();
  labels->clear();
  auto get_part = [&](int c, uint8_t* index) {
    std::string name;
    MOCAP_RETURN_IF_ERROR(reader.GetString(column[c], &name));
    Part part;
    if (!PartFromName(name, &part))
      return reader.ColumnError(column[c], "unknown part " + Excerpt(name));
    *index = static_cast<uint8_t>(PartIndex(part));
    return Status::Ok();
  };
  while (true) {
    bool end = false;
    MOCAP_RETURN_IF_ERROR(reader.Next(&end));
    if (end) break;
    int64_t vertex = 0;
    MOCAP_RETURN_IF_ERROR(reader.GetInt(column[0], &vertex));
    if (vertex != static_cast<int64_t>(labels->size())) {
      return reader.ColumnError(column[0], "vertex " + std::to_string(vertex) + " where " +
                                               std::to_string(labels->size()) +
                                               " was expected (one row per vertex, in order)");
    }
    uint8_t label = 0;
    MOCAP_RETURN_IF_ERROR(get_part(1, &label));
    SkinWeights w;
    for (int k = 0; k < 4; ++k) {
      MOCAP_RETURN_IF_ERROR(get_part(2 + 2 * k, &w.parts[k]));
      double weight = 0;
      MOCAP_RETURN_IF_ERROR(reader.GetDouble(column[3 + 2 * k], &weight));
      if (weight < 0 || weight > 1) {
        return reader.ColumnError(column[3 + 2 * k],
                                  "weight " + FormatDouble(weight) + " is outside [0, 1]");
      }
      w.weights[k] = static_cast<float>(weight);
    }
    const double sum = double(w.weights[0]) + w.weights[1] + w.weights[2] + w.weights[3];
    if (std::abs(sum - 1.0) > 1e-3) {
      return reader.Error("the weights of vertex " + std::to_string(vertex) + " sum to " +
                          FormatDouble(sum) + ", not 1");
    }
    labels->push_back(label);
    weights->push_back(w);
  }
  if (labels->empty()) return Status::Error(path + ": no rows (one per mesh vertex expected)");
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// confidence.csv

std::string ConfidenceCsv(const std::vector<float>& confidence) {
  CsvWriter writer({"vertex", "confidence"});
  for (size_t v = 0; v < confidence.size(); ++v) {
    writer.Add(static_cast<int>(v)).Add(std::string_view(FloatText(confidence[v])));
    writer.EndRow();
  }
  return writer.contents();
}

Status ReadConfidenceCsv(const std::string& path, std::vector<float>* confidence) {
  CsvReader reader;
  MOCAP_RETURN_IF_ERROR(reader.Open(path));
  int vertex_column = 0, value_column = 0;
  MOCAP_RETURN_IF_ERROR(reader.RequireColumn("vertex", &vertex_column));
  MOCAP_RETURN_IF_ERROR(reader.RequireColumn("confidence", &value_column));
  confidence->clear();
  while (true) {
    bool end = false;
    MOCAP_RETURN_IF_ERROR(reader.Next(&end));
    if (end) break;
    int64_t vertex = 0;
    MOCAP_RETURN_IF_ERROR(reader.GetInt(vertex_column, &vertex));
    if (vertex != static_cast<int64_t>(confidence->size())) {
      return reader.ColumnError(vertex_column, "vertex " + std::to_string(vertex) + " where " +
                                                   std::to_string(confidence->size()) +
                                                   " was expected (one row per vertex, in order)");
    }
    double value = 0;
    MOCAP_RETURN_IF_ERROR(reader.GetDouble(value_column, &value));
    if (value < 0 || value > 1) {
      return reader.ColumnError(value_column,
                                "confidence " + FormatDouble(value) + " is outside [0, 1]");
    }
    confidence->push_back(static_cast<float>(value));
  }
  if (confidence->empty()) return Status::Error(path + ": no rows (one per mesh vertex expected)");
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// Folders

}  // namespace

OutputKind BodyFolderKind() {
  OutputKind kind;
  kind.description = "body folder";
  kind.is_ours = [](const std::string& dir) {
    return CheckOwnedFolder(
        dir, "libmocap", {kSkeletonFileName, kMeshFileName, kSkinningFileName, kConfidenceFileName},
        [](const std::string& folder) {
          std::string text;
          if (ReadFile(JoinPath(folder, kSkeletonFileName), &text).ok() &&
              text.rfind(kSkeletonMarker, 0) == 0) {
            return Status::Ok();
          }
          return Status::Error(folder + ": not a body folder of ours (its " +
                               std::string(kSkeletonFileName) +
                               " was not written by libmocap); refusing to replace it");
        });
  };
  return kind;
}

Status WriteBodyFolder(const std::string& dir, const BodyModel& body) {
  if (dir.empty()) return Status::Error("no body folder name given");
  MOCAP_RETURN_IF_ERROR(body.Validate().WithContext("cannot write " + dir));
  std::string skeleton_text;
  MOCAP_RETURN_IF_ERROR(SkeletonYaml(body.skeleton, &skeleton_text).WithContext(dir));
  return ReplaceFolderAtomically(dir, BodyFolderKind(), [&](const std::string& folder) -> Status {
    MOCAP_RETURN_IF_ERROR(WriteFileAtomically(JoinPath(folder, kSkeletonFileName), skeleton_text));
    MOCAP_RETURN_IF_ERROR(
        WritePlyMesh(JoinPath(folder, kMeshFileName), body.rest_vertices, body.triangles));
    MOCAP_RETURN_IF_ERROR(
        WriteFileAtomically(JoinPath(folder, kSkinningFileName), SkinningCsv(body)));
    if (!body.confidence.empty()) {
      MOCAP_RETURN_IF_ERROR(WriteFileAtomically(JoinPath(folder, kConfidenceFileName),
                                                ConfidenceCsv(body.confidence)));
    }
    return Status::Ok();
  });
}

Status ReadBodyFolder(const std::string& dir, BodyModel* body) {
  std::error_code error;
  if (!fs::exists(dir, error)) return Status::Error(dir + ": no such body folder");
  if (!fs::is_directory(dir, error)) return Status::Error(dir + ": is not a folder");
  BodyModel result;

  const std::string skeleton_path = JoinPath(dir, kSkeletonFileName);
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(skeleton_path, &text));
  MOCAP_RETURN_IF_ERROR(SkeletonYamlReader(skeleton_path).Read(text, &result.skeleton));

  const std::string mesh_path = JoinPath(dir, kMeshFileName);
  MOCAP_RETURN_IF_ERROR(ReadPlyMesh(mesh_path, &result.rest_vertices, &result.triangles));
  if (result.num_vertices() == 0) return Status::Error(mesh_path + ": the mesh has no vertices");
  if (result.num_triangles() == 0) return Status::Error(mesh_path + ": the mesh has no triangles");

  const std::string skinning_path = JoinPath(dir, kSkinningFileName);
  MOCAP_RETURN_IF_ERROR(ReadSkinningCsv(skinning_path, &result.weights, &result.labels));
  if (static_cast<int>(result.labels.size()) != result.num_vertices()) {
    return Status::Error(skinning_path + ": " + std::to_string(result.labels.size()) +
                         " rows for the " + std::to_string(result.num_vertices()) +
                         " vertices of " + kMeshFileName);
  }
  const std::string confidence_path = JoinPath(dir, kConfidenceFileName);
  if (fs::exists(confidence_path, error)) {
    MOCAP_RETURN_IF_ERROR(ReadConfidenceCsv(confidence_path, &result.confidence));
    if (static_cast<int>(result.confidence.size()) != result.num_vertices()) {
      return Status::Error(confidence_path + ": " + std::to_string(result.confidence.size()) +
                           " rows for the " + std::to_string(result.num_vertices()) +
                           " vertices of " + kMeshFileName);
    }
  }
  MOCAP_RETURN_IF_ERROR(result.Validate().WithContext(dir));
  *body = std::move(result);
  return Status::Ok();
}

Status LoadBody(const std::string& spec, const std::string& shape_text, BodyModel* body) {
  if (spec.empty()) return Status::Error("no body given (builtin:default or a body folder)");
  if (spec.rfind("builtin:", 0) == 0) {
    if (spec != kBuiltinDefault) {
      return Status::Error("unknown builtin body '" + spec + "' (known: " + kBuiltinDefault + ")");
    }
    BodyShape shape;
    MOCAP_RETURN_IF_ERROR(BodyShape::Parse(shape_text, &shape));
    return MakeTemplateBody(shape, body).WithContext(kBuiltinDefault);
  }
  if (!shape_text.empty()) {
    return Status::Error(spec + ": a shape ('" + shape_text +
                         "') applies only to builtin:default; a body folder has its own");
  }
  return ReadBodyFolder(spec, body);
}

}  // namespace mocap
