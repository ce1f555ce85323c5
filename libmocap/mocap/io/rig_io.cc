#include "mocap/io/rig_io.h"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>

#include <glog/logging.h>
#include <yaml-cpp/yaml.h>

#include "mocap/core/rotation.h"
#include "mocap/core/text.h"
#include "mocap/io/csv.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace {

// Hand-written rigs round their rotations to a few decimals; accept those and re-orthonormalise.
constexpr double kRigidTolerance = 1e-4;

// Errors carry the file, the line of the offending node and the key path.
class Parser {
 public:
  Parser(std::string file, RigReadOptions options) : file_(std::move(file)), options_(options) {}

  Status Error(const YAML::Node& node, const std::string& key, const std::string& message) const {
    std::string where = file_;
    if (node.IsDefined() && !node.Mark().is_null()) {
      where += ":" + std::to_string(node.Mark().line + 1);
    }
    return Status::Error(where + ": " + key + ": " + message);
  }

  static std::string Describe(const YAML::Node& node) {
    if (!node.IsDefined() || node.IsNull()) return "nothing";
    if (node.IsSequence()) return "a list";
    if (node.IsMap()) return "a map";
    return Excerpt(node.Scalar());
  }

  // The child `key` of the map `parent` (whose path is `path`); an error when missing.
  Status Child(const YAML::Node& parent, const std::string& path, const std::string& key,
               YAML::Node* child) const {
    const YAML::Node node = parent[key];
    if (!node.IsDefined() || node.IsNull()) return Error(parent, Join(path, key), "missing key");
    *child = node;
    return Status::Ok();
  }

  Status Map(const YAML::Node& node, const std::string& path) const {
    if (!node.IsMap()) return Error(node, path, "expected a map, found " + Describe(node));
    return Status::Ok();
  }

  Status Number(const YAML::Node& node, const std::string& path, double* value) const {
    if (!node.IsScalar()) return Error(node, path, "expected a number, found " + Describe(node));
    std::string text = node.Scalar();
    if (!text.empty() && text.front() == '+') text.erase(0, 1);
    // YAML spells non-finite numbers .nan / .inf; from_chars takes nan / inf.
    std::string lower;
    for (char c : text) lower.push_back(static_cast<char>(std::tolower(c)));
    if (lower == ".nan" || lower == ".inf" || lower == "-.inf" || lower == "nan" ||
        lower == "inf" || lower == "-inf" || lower == "infinity" || lower == "-infinity") {
      return Error(node, path, "not a finite number " + Excerpt(node.Scalar()));
    }
    double parsed = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
    if (error == std::errc::result_out_of_range) {
      return Error(node, path, "not a finite number " + Excerpt(node.Scalar()));
    }
    if (error != std::errc() || end != text.data() + text.size() || text.empty()) {
      return Error(node, path, "expected a number, found " + Describe(node));
    }
    if (!std::isfinite(parsed)) {
      return Error(node, path, "not a finite number " + Excerpt(node.Scalar()));
    }
    *value = parsed;
    return Status::Ok();
  }

  Status NumberKey(const YAML::Node& parent, const std::string& path, const std::string& key,
                   double* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(Child(parent, path, key, &node));
    return Number(node, Join(path, key), value);
  }

  Status IntKey(const YAML::Node& parent, const std::string& path, const std::string& key,
                int* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(Child(parent, path, key, &node));
    int64_t parsed = 0;
    if (!node.IsScalar() || !ParseInt64(node.Scalar(), &parsed) || parsed < 0 || parsed > 1000000) {
      return Error(node, Join(path, key),
                   "expected a non-negative integer, found " + Describe(node));
    }
    *value = static_cast<int>(parsed);
    return Status::Ok();
  }

  Status BoolKey(const YAML::Node& parent, const std::string& path, const std::string& key,
                 bool* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(Child(parent, path, key, &node));
    if (node.IsScalar()) {
      const std::string& s = node.Scalar();
      if (s == "true" || s == "True" || s == "TRUE") {
        *value = true;
        return Status::Ok();
      }
      if (s == "false" || s == "False" || s == "FALSE") {
        *value = false;
        return Status::Ok();
      }
    }
    return Error(node, Join(path, key), "expected true or false, found " + Describe(node));
  }

  Status StringKey(const YAML::Node& parent, const std::string& path, const std::string& key,
                   std::string* value) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(Child(parent, path, key, &node));
    if (!node.IsScalar())
      return Error(node, Join(path, key), "expected a string, found " + Describe(node));
    *value = node.Scalar();
    return Status::Ok();
  }

  // A 4x4 row-major rigid transform: 4 lists of 4 numbers, or 16 numbers.
  Status TransformKey(const YAML::Node& parent, const std::string& path, const std::string& key,
                      Eigen::Isometry3d* transform) const {
    YAML::Node node;
    MOCAP_RETURN_IF_ERROR(Child(parent, path, key, &node));
    const std::string full = Join(path, key);
    double values[16];
    const auto shape_error = [&] {
      return Error(node, full, "expected a 4x4 matrix (4 lists of 4 numbers, or 16 numbers)");
    };
    if (!node.IsSequence()) return shape_error();
    if (node.size() == 16) {
      for (int i = 0; i < 16; ++i) {
        MOCAP_RETURN_IF_ERROR(Number(node[i], full + "[" + std::to_string(i) + "]", &values[i]));
      }
    } else if (node.size() == 4) {
      for (int r = 0; r < 4; ++r) {
        const YAML::Node row = node[r];
        if (!row.IsSequence() || row.size() != 4) return shape_error();
        for (int c = 0; c < 4; ++c) {
          MOCAP_RETURN_IF_ERROR(
              Number(row[c], full + "[" + std::to_string(r) + "][" + std::to_string(c) + "]",
                     &values[4 * r + c]));
        }
      }
    } else {
      return shape_error();
    }
    Eigen::Matrix4d matrix;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) matrix(r, c) = values[4 * r + c];
    if (!IsRigidTransform(matrix, kRigidTolerance)) {
      return Error(node, full,
                   "not a rigid transform (the rotation must be orthonormal with determinant +1 "
                   "and the last row 0 0 0 1)");
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix.topLeftCorner<3, 3>(),
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    transform->setIdentity();
    transform->linear() = svd.matrixU() * svd.matrixV().transpose();
    transform->translation() = matrix.topRightCorner<3, 1>();
    return Status::Ok();
  }

  // width, height, fx, fy, cx, cy and an optional distortion list of 5 numbers.
  Status IntrinsicsIn(const YAML::Node& map, const std::string& path,
                      CameraIntrinsics* intrinsics) const {
    MOCAP_RETURN_IF_ERROR(IntKey(map, path, "width", &intrinsics->width));
    MOCAP_RETURN_IF_ERROR(IntKey(map, path, "height", &intrinsics->height));
    MOCAP_RETURN_IF_ERROR(NumberKey(map, path, "fx", &intrinsics->fx));
    MOCAP_RETURN_IF_ERROR(NumberKey(map, path, "fy", &intrinsics->fy));
    MOCAP_RETURN_IF_ERROR(NumberKey(map, path, "cx", &intrinsics->cx));
    MOCAP_RETURN_IF_ERROR(NumberKey(map, path, "cy", &intrinsics->cy));
    intrinsics->distortion = {0, 0, 0, 0, 0};
    const YAML::Node distortion = map["distortion"];
    if (distortion.IsDefined() && !distortion.IsNull()) {
      const std::string full = Join(path, "distortion");
      if (!distortion.IsSequence() || distortion.size() != 5) {
        return Error(distortion, full,
                     "expected 5 numbers [k1, k2, p1, p2, k3], found " + Describe(distortion) +
                         (distortion.IsSequence() ? " of " + std::to_string(distortion.size())
                                                  : std::string()));
      }
      for (int i = 0; i < 5; ++i) {
        MOCAP_RETURN_IF_ERROR(Number(distortion[i], full + "[" + std::to_string(i) + "]",
                                     &intrinsics->distortion[i]));
      }
    }
    if (const Status status = intrinsics->Validate(); !status.ok()) {
      return Error(map, path, "bad intrinsics: " + status.message());
    }
    return Status::Ok();
  }

  void WarnUnknownKeys(const YAML::Node& map, const std::string& path,
                       const std::set<std::string>& known) const {
    for (const auto& entry : map) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      if (!known.count(key)) {
        LOG(WARNING) << file_ << ": " << Join(path, NameOrExcerpt(key)) << ": unknown key (ignored)";
      }
    }
  }

  Status Camera(const YAML::Node& node, const std::string& path, RigCamera* camera) const {
    MOCAP_RETURN_IF_ERROR(Map(node, path));
    WarnUnknownKeys(node, path, {"name", "depth", "color", "world_from_camera"});
    MOCAP_RETURN_IF_ERROR(StringKey(node, path, "name", &camera->camera.name));

    const std::string depth_path = Join(path, "depth");
    if (options_.default_intrinsics && (!node["depth"].IsDefined() || node["depth"].IsNull())) {
      LOG(WARNING) << file_ << ": " << depth_path
                   << ": missing; the Kinect v1 intrinsics are assumed";
      camera->camera.intrinsics = CameraIntrinsics::KinectV1();
      camera->depth_scale = 0.001;
      return CameraRest(node, path, camera);
    }
    YAML::Node depth;
    MOCAP_RETURN_IF_ERROR(Child(node, path, "depth", &depth));
    MOCAP_RETURN_IF_ERROR(Map(depth, depth_path));
    WarnUnknownKeys(depth, depth_path,
                    {"width", "height", "fx", "fy", "cx", "cy", "distortion", "scale"});
    MOCAP_RETURN_IF_ERROR(IntrinsicsIn(depth, depth_path, &camera->camera.intrinsics));
    camera->depth_scale = 0.001;
    if (depth["scale"].IsDefined() && !depth["scale"].IsNull()) {
      MOCAP_RETURN_IF_ERROR(NumberKey(depth, depth_path, "scale", &camera->depth_scale));
      if (!(camera->depth_scale > 0)) {
        return Error(depth["scale"], Join(depth_path, "scale"), "must be positive");
      }
    }
    return CameraRest(node, path, camera);
  }

  // The colour block and the extrinsics of a camera whose depth intrinsics are set.
  Status CameraRest(const YAML::Node& node, const std::string& path, RigCamera* camera) const {
    const YAML::Node color = node["color"];
    camera->has_color = color.IsDefined() && !color.IsNull();
    camera->color_registered = true;
    camera->color = camera->camera.intrinsics;
    camera->depth_from_color = Eigen::Isometry3d::Identity();
    if (camera->has_color) {
      const std::string color_path = Join(path, "color");
      MOCAP_RETURN_IF_ERROR(Map(color, color_path));
      WarnUnknownKeys(color, color_path,
                      {"registered", "width", "height", "fx", "fy", "cx", "cy", "distortion",
                       "depth_from_color"});
      const bool has_registered = color["registered"].IsDefined();
      if (has_registered) {
        MOCAP_RETURN_IF_ERROR(BoolKey(color, color_path, "registered", &camera->color_registered));
      } else {
        camera->color_registered = false;  // intrinsics given instead
      }
      if (!camera->color_registered) {
        MOCAP_RETURN_IF_ERROR(IntrinsicsIn(color, color_path, &camera->color));
        MOCAP_RETURN_IF_ERROR(
            TransformKey(color, color_path, "depth_from_color", &camera->depth_from_color));
      }
    }

    camera->has_extrinsics = true;
    camera->camera.world_from_camera = Eigen::Isometry3d::Identity();
    if (node["world_from_camera"].IsDefined() && !node["world_from_camera"].IsNull()) {
      MOCAP_RETURN_IF_ERROR(
          TransformKey(node, path, "world_from_camera", &camera->camera.world_from_camera));
    } else if (options_.require_extrinsics) {
      return Error(node, Join(path, "world_from_camera"),
                   "missing key (the rig is not calibrated; run mocap-calibrate)");
    } else {
      camera->has_extrinsics = false;
    }
    return Status::Ok();
  }

  Status Rig(const YAML::Node& root, CameraRig* rig) const {
    if (!root.IsMap()) {
      return Status::Error(file_ + ": expected a map with keys fps and cameras, found " +
                           Describe(root));
    }
    WarnUnknownKeys(root, "", {"fps", "cameras"});
    MOCAP_RETURN_IF_ERROR(NumberKey(root, "", "fps", &rig->fps));
    if (!(rig->fps > 0)) return Error(root["fps"], "fps", "must be positive");
    YAML::Node cameras;
    MOCAP_RETURN_IF_ERROR(Child(root, "", "cameras", &cameras));
    if (!cameras.IsSequence() || cameras.size() == 0) {
      return Error(cameras, "cameras", "expected a non-empty list, found " + Describe(cameras));
    }
    rig->cameras.assign(cameras.size(), RigCamera());
    for (size_t i = 0; i < cameras.size(); ++i) {
      const std::string path = "cameras[" + std::to_string(i) + "]";
      MOCAP_RETURN_IF_ERROR(Camera(cameras[i], path, &rig->cameras[i]));
    }
    return ValidateRig(*rig, file_);
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string file_;
  RigReadOptions options_;
};

bool IsFolderSafeName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

void WriteMatrix(std::ostringstream& out, const std::string& indent, const Eigen::Isometry3d& t) {
  double values[16];
  RowMajorFromIsometry(t, values);
  for (int r = 0; r < 4; ++r) {
    out << indent << "- [";
    for (int c = 0; c < 4; ++c) out << (c ? ", " : "") << FormatDouble(values[4 * r + c]);
    out << "]\n";
  }
}

void WriteIntrinsics(std::ostringstream& out, const std::string& indent,
                     const CameraIntrinsics& k) {
  out << indent << "width: " << k.width << "\n";
  out << indent << "height: " << k.height << "\n";
  out << indent << "fx: " << FormatDouble(k.fx) << "\n";
  out << indent << "fy: " << FormatDouble(k.fy) << "\n";
  out << indent << "cx: " << FormatDouble(k.cx) << "\n";
  out << indent << "cy: " << FormatDouble(k.cy) << "\n";
  out << indent << "distortion: [";
  for (int i = 0; i < 5; ++i) out << (i ? ", " : "") << FormatDouble(k.distortion[i]);
  out << "]\n";
}

}  // namespace

int CameraRig::FindCamera(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].camera.name == name) return static_cast<int>(i);
  return -1;
}

Status ParseRigYaml(const std::string& name, const std::string& yaml, CameraRig* rig,
                    const RigReadOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    return Status::Error(name + ":" + std::to_string(e.mark.line + 1) +
                         ": bad YAML: " + Excerpt(e.msg, 120));
  }
  try {
    CameraRig parsed;
    MOCAP_RETURN_IF_ERROR(Parser(name, options).Rig(root, &parsed));
    *rig = std::move(parsed);
  } catch (const YAML::Exception& e) {
    // The parser checks node types before use; this is a last line of defence.
    return Status::Error(name + ": bad rig: " + Excerpt(e.msg, 120));
  }
  return Status::Ok();
}

Status ReadRig(const std::string& path, CameraRig* rig, const RigReadOptions& options) {
  std::string yaml;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &yaml));
  return ParseRigYaml(path, yaml, rig, options);
}

Status ValidateRig(const CameraRig& rig, const std::string& context) {
  const auto error = [&](const std::string& message) {
    return Status::Error(context + ": " + message);
  };
  if (!(std::isfinite(rig.fps) && rig.fps > 0)) return error("fps must be positive");
  if (rig.cameras.empty()) return error("cameras: the rig has no cameras");
  std::set<std::string> names;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const RigCamera& camera = rig.cameras[i];
    const std::string key = "cameras[" + std::to_string(i) + "]";
    const std::string& name = camera.camera.name;
    if (!IsFolderSafeName(name)) {
      return error(key + ".name: " + Excerpt(name) +
                   " is not a valid camera name (letters, digits, '_', '-', '.'; it names a "
                   "folder)");
    }
    if (name == "truth") return error(key + ".name: 'truth' is reserved for the ground truth");
    if (!names.insert(name).second)
      return error(key + ".name: duplicate camera name " + Excerpt(name));
    if (const Status status = camera.camera.intrinsics.Validate(); !status.ok()) {
      return error(key + ".depth: bad intrinsics: " + status.message());
    }
    if (!(std::isfinite(camera.depth_scale) && camera.depth_scale > 0)) {
      return error(key + ".depth.scale: must be positive");
    }
    if (camera.has_color && !camera.color_registered) {
      if (const Status status = camera.color.Validate(); !status.ok()) {
        return error(key + ".color: bad intrinsics: " + status.message());
      }
      if (!IsRigidTransform(camera.depth_from_color.matrix(), kRigidTolerance)) {
        return error(key + ".color.depth_from_color: not a rigid transform");
      }
    }
    if (!IsRigidTransform(camera.camera.world_from_camera.matrix(), kRigidTolerance)) {
      return error(key + ".world_from_camera: not a rigid transform");
    }
  }
  return Status::Ok();
}

std::string RigToYaml(const CameraRig& rig) {
  std::ostringstream out;
  out << "# libmocap camera rig (docs/sequence_format.md); matrices are row-major, a_from_b\n";
  out << "fps: " << FormatDouble(rig.fps) << "\n";
  out << "cameras:\n";
  for (const RigCamera& camera : rig.cameras) {
    out << "  - name: " << camera.camera.name << "\n";
    out << "    depth:\n";
    WriteIntrinsics(out, "      ", camera.camera.intrinsics);
    out << "      scale: " << FormatDouble(camera.depth_scale) << "\n";
    if (camera.has_color) {
      out << "    color:\n";
      if (camera.color_registered) {
        out << "      registered: true\n";
      } else {
        out << "      registered: false\n";
        WriteIntrinsics(out, "      ", camera.color);
        out << "      depth_from_color:\n";
        WriteMatrix(out, "        ", camera.depth_from_color);
      }
    }
    if (camera.has_extrinsics) {
      out << "    world_from_camera:\n";
      WriteMatrix(out, "      ", camera.camera.world_from_camera);
    }
  }
  return out.str();
}

std::string RigFileMarker(const std::string& writer) {
  return "# libmocap camera rig, written by " + writer;
}

OutputKind RigFileKind(const std::string& writer) {
  return FileKindByPrefix("rig file written by " + writer, RigFileMarker(writer) + " (");
}

Status WriteRig(const std::string& path, const CameraRig& rig, const std::string& writer) {
  MOCAP_RETURN_IF_ERROR(ValidateRig(rig, path));
  return WriteFileAtomically(
      path, RigFileMarker(writer) + " (docs/sequence_format.md)\n" + RigToYaml(rig));
}

Status ReplaceRigFile(const std::string& path, const CameraRig& rig, const std::string& writer) {
  MOCAP_RETURN_IF_ERROR(ValidateRig(rig, path));
  return ReplaceFileAtomically(
      path, RigFileKind(writer),
      RigFileMarker(writer) + " (docs/sequence_format.md)\n" + RigToYaml(rig));
}

Eigen::Isometry3d MakeLookAtCamera(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up) {
  Eigen::Vector3d forward = target - position;
  CHECK(forward.norm() > 1e-12) << "MakeLookAtCamera: position and target coincide";
  forward.normalize();
  Eigen::Vector3d right = forward.cross(up);
  if (right.norm() < 1e-9) right = forward.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-9) right = forward.cross(Eigen::Vector3d::UnitX());
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);  // OpenCV y: z cross x
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = right;
  world_from_camera.linear().col(1) = down;
  world_from_camera.linear().col(2) = forward;
  world_from_camera.translation() = position;
  return world_from_camera;
}

CameraRig TwoKinectRig() {
  CameraRig rig;
  rig.fps = 30;
  const Eigen::Vector3d centre(0, 1.0, 0);
  const double distance = 2.5;
  const double angles[2] = {M_PI / 4, -M_PI / 4};  // about +Y, from the facing direction +Z
  for (int i = 0; i < 2; ++i) {
    RigCamera camera;
    camera.camera.name = "cam" + std::to_string(i);
    camera.camera.intrinsics = CameraIntrinsics::KinectV1();
    camera.has_color = true;
    camera.color_registered = true;
    camera.color = camera.camera.intrinsics;
    const Eigen::Vector3d position =
        centre + distance * Eigen::Vector3d(std::sin(angles[i]), 0, std::cos(angles[i]));
    camera.camera.world_from_camera = MakeLookAtCamera(position, centre);
    camera.has_extrinsics = true;
    rig.cameras.push_back(camera);
  }
  return rig;
}

Status ParseRigSpec(const std::string& spec, CameraRig* rig, const RigReadOptions& options) {
  const std::string builtin = "builtin:";
  if (spec.compare(0, builtin.size(), builtin) == 0) {
    if (spec == "builtin:two-kinect") {
      *rig = TwoKinectRig();
      return Status::Ok();
    }
    return Status::Error("unknown rig '" + spec + "' (known: builtin:two-kinect, or a rig.yaml)");
  }
  return ReadRig(spec, rig, options);
}

}  // namespace mocap
