#include "mocap/export/gltf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "mocap/body/skeleton.h"

namespace mocap {
namespace {

constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

// Appends typed data to the one buffer as its own 4-byte aligned buffer view.
class BufferBuilder {
 public:
  explicit BufferBuilder(tinygltf::Model* model) : model_(model) { model_->buffers.emplace_back(); }

  template <typename T>
  int View(const std::vector<T>& values, int target) {
    std::vector<unsigned char>& data = model_->buffers[0].data;
    while (data.size() % 4 != 0) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = values.size() * sizeof(T);
    if (target != 0) view.target = target;
    const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
    data.insert(data.end(), bytes, bytes + view.byteLength);
    model_->bufferViews.push_back(view);
    return static_cast<int>(model_->bufferViews.size()) - 1;
  }

  // An accessor over a fresh view; `components` per element; min / max over elements when asked.
  template <typename T>
  int Accessor(const std::vector<T>& values, int component_type, int type, int components,
               int target, bool bounds) {
    tinygltf::Accessor accessor;
    accessor.bufferView = View(values, target);
    accessor.byteOffset = 0;
    accessor.componentType = component_type;
    accessor.type = type;
    accessor.count = values.size() / components;
    if (bounds) {
      accessor.minValues.assign(components, std::numeric_limits<double>::infinity());
      accessor.maxValues.assign(components, -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < values.size(); ++i) {
        const int c = static_cast<int>(i % components);
        accessor.minValues[c] = std::min(accessor.minValues[c], static_cast<double>(values[i]));
        accessor.maxValues[c] = std::max(accessor.maxValues[c], static_cast<double>(values[i]));
      }
    }
    model_->accessors.push_back(accessor);
    return static_cast<int>(model_->accessors.size()) - 1;
  }

 private:
  tinygltf::Model* model_;
};

std::vector<float> VertexNormals(const BodyModel& body) {
  std::vector<Eigen::Vector3d> sums(body.num_vertices(), Eigen::Vector3d::Zero());
  for (int t = 0; t < body.num_triangles(); ++t) {
    const Eigen::Vector3i& tri = body.triangles.col(t);
    const Eigen::Vector3d a = body.rest_vertices.col(tri[0]), b = body.rest_vertices.col(tri[1]),
                          c = body.rest_vertices.col(tri[2]);
    const Eigen::Vector3d n = (b - a).cross(c - a);  // area weighted
    for (int k = 0; k < 3; ++k) sums[tri[k]] += n;
  }
  std::vector<float> normals;
  normals.reserve(3 * sums.size());
  for (const Eigen::Vector3d& s : sums) {
    Eigen::Vector3f n = Eigen::Vector3f::UnitY();
    if (s.norm() > 0) n = s.normalized().cast<float>();
    n.normalize();  // in float, so the validator's unit-length check holds
    normals.insert(normals.end(), {n.x(), n.y(), n.z()});
  }
  return normals;
}

nlohmann::json ParseJsonOrNull(const std::string& text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

// The JSON chunk of a .glb, or the whole text of a .gltf.
std::string JsonOf(const std::string& bytes) {
  if (bytes.size() >= 20 && bytes.compare(0, 4, "glTF") == 0) {
    uint32_t length = 0, type = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    std::memcpy(&type, bytes.data() + 16, 4);
    if (type != 0x4E4F534A || 20 + static_cast<size_t>(length) > bytes.size()) return "";
    return bytes.substr(20, length);
  }
  return bytes;
}

}  // namespace

Status MakeGltf(const BodyModel& body, const std::vector<double>& times,
                const std::vector<BodyPose>& poses, const GltfExportOptions& options,
                GltfFiles* files) {
  MOCAP_RETURN_IF_ERROR(body.Validate());
  if (times.size() != poses.size() || poses.empty()) {
    return Status::Error("glTF: one time per pose and at least one pose expected");
  }
  for (size_t i = 1; i < times.size(); ++i) {
    if (!(static_cast<float>(times[i]) > static_cast<float>(times[i - 1]))) {
      return Status::Error("glTF: animation times must increase");
    }
  }
  const Skeleton& skeleton = body.skeleton;
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = kGltfGenerator;
  BufferBuilder buffer(&model);

  // Mesh: rest positions, normals, joints and weights (≤ 4 per vertex), triangles.
  const int nv = body.num_vertices();
  std::vector<float> positions, weights;
  std::vector<uint8_t> joints;
  positions.reserve(3 * nv);
  for (int v = 0; v < nv; ++v) {
    const Eigen::Vector3f p = body.rest_vertices.col(v).cast<float>();
    positions.insert(positions.end(), {p.x(), p.y(), p.z()});
    const SkinWeights& w = body.weights[v];
    float sum = 0;
    for (int k = 0; k < 4; ++k) sum += std::max(0.0f, w.weights[k]);
    float slots[4];
    int last = 0;
    for (int k = 0; k < 4; ++k) {
      slots[k] = sum > 0 ? std::max(0.0f, w.weights[k]) / sum : (k == 0 ? 1.0f : 0.0f);
      if (slots[k] > 0) last = k;
    }
    // The largest used slot takes the float rounding, so each vertex sums to 1 in float.
    float others = 0;
    for (int k = 0; k < 4; ++k) others += k == last ? 0.0f : slots[k];
    slots[last] = 1.0f - others;
    for (int k = 0; k < 4; ++k) {
      weights.push_back(slots[k]);
      joints.push_back(slots[k] > 0 ? w.parts[k] : 0);  // unused slots name joint 0
    }
  }
  std::vector<uint32_t> indices;
  indices.reserve(3 * body.num_triangles());
  for (int t = 0; t < body.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(body.triangles(k, t)));
  }
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = buffer.Accessor(positions, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                     TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, true);
  primitive.attributes["NORMAL"] =
      buffer.Accessor(VertexNormals(body), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3,
                      kArrayBuffer, false);
  primitive.attributes["JOINTS_0"] = buffer.Accessor(joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                     TINYGLTF_TYPE_VEC4, 4, kArrayBuffer, false);
  primitive.attributes["WEIGHTS_0"] = buffer.Accessor(weights, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                      TINYGLTF_TYPE_VEC4, 4, kArrayBuffer, false);
  primitive.indices = buffer.Accessor(indices, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                      TINYGLTF_TYPE_SCALAR, 1, kElementArrayBuffer, false);
  primitive.material = 0;
  tinygltf::Material material;
  material.name = "skin";
  material.pbrMetallicRoughness.baseColorFactor = {0.80, 0.62, 0.52, 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.8;
  model.materials.push_back(material);
  tinygltf::Mesh mesh;
  mesh.name = options.name;
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);

  // Skeleton: node p is part p, at its rest joint centre relative to its parent's.
  for (int p = 0; p < kNumParts; ++p) {
    tinygltf::Node node;
    node.name = PartName(PartFromIndex(p));
    Part parent;
    Eigen::Vector3d offset = skeleton.rest_joint_centre(PartFromIndex(p));
    if (ParentPart(PartFromIndex(p), &parent)) offset -= skeleton.rest_joint_centre(parent);
    node.translation = {offset.x(), offset.y(), offset.z()};
    model.nodes.push_back(node);
  }
  for (int p = 1; p < kNumParts; ++p) {
    Part parent;
    ParentPart(PartFromIndex(p), &parent);
    model.nodes[PartIndex(parent)].children.push_back(p);
  }
  // Inverse bind matrices: the rest pose has identity orientations, so T(-rest joint centre).
  std::vector<float> inverse_binds;
  for (int p = 0; p < kNumParts; ++p) {
    const Eigen::Vector3f c = skeleton.rest_joint_centre(PartFromIndex(p)).cast<float>();
    const float m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -c.x(), -c.y(), -c.z(), 1};
    inverse_binds.insert(inverse_binds.end(), m, m + 16);
  }
  tinygltf::Skin skin;
  skin.name = options.name;
  skin.inverseBindMatrices = buffer.Accessor(inverse_binds, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                             TINYGLTF_TYPE_MAT4, 16, 0, false);
  for (int p = 0; p < kNumParts; ++p) skin.joints.push_back(p);
  skin.skeleton = 0;
  model.skins.push_back(skin);
  tinygltf::Node mesh_node;  // at the scene root, untransformed, as skinned meshes should be
  mesh_node.name = options.name;
  mesh_node.mesh = 0;
  mesh_node.skin = 0;
  model.nodes.push_back(mesh_node);

  // Animation: per part its rotation relative to its parent; the root also its translation
  // (the world position of the root joint).
  const double t0 = times.front();
  std::vector<float> keys;
  for (double t : times) keys.push_back(static_cast<float>(t - t0));
  std::vector<std::vector<float>> rotations(kNumParts);
  std::vector<float> translations;
  PosedSkeleton posed;
  std::vector<Eigen::Quaternionf> previous(kNumParts, Eigen::Quaternionf::Identity());
  for (size_t f = 0; f < poses.size(); ++f) {
    if (!poses[f].allFinite())
      return Status::Error("glTF: pose " + std::to_string(f) + " is not finite");
    posed.Compute(skeleton, poses[f]);
    for (int p = 0; p < kNumParts; ++p) {
      Eigen::Matrix3d local = posed.world_from_rest(PartFromIndex(p)).linear();
      Part parent;
      if (ParentPart(PartFromIndex(p), &parent)) {
        local = posed.world_from_rest(parent).linear().transpose() * local;
      }
      Eigen::Quaternionf q(Eigen::Quaterniond(local).normalized().cast<float>());
      if (f > 0 && q.dot(previous[p]) < 0) q.coeffs() = -q.coeffs();  // interpolate the short way
      q.normalize();
      previous[p] = q;
      rotations[p].insert(rotations[p].end(), {q.x(), q.y(), q.z(), q.w()});
    }
    const Eigen::Vector3f root = posed.joint_position(Part::kPelvis).cast<float>();
    translations.insert(translations.end(), {root.x(), root.y(), root.z()});
  }
  tinygltf::Animation animation;
  animation.name = options.name;
  const int input =
      buffer.Accessor(keys, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, 1, 0, true);
  auto add_channel = [&](int node, const char* path, int output) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = path;
    animation.channels.push_back(channel);
  };
  add_channel(0, "translation",
              buffer.Accessor(translations, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, 0,
                              false));
  for (int p = 0; p < kNumParts; ++p) {
    add_channel(p, "rotation",
                buffer.Accessor(rotations[p], TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, 4,
                                0, false));
  }
  model.animations.push_back(animation);

  tinygltf::Scene scene;
  scene.name = options.name;
  scene.nodes = {0, kNumParts};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  if (!writer.WriteGltfSceneToStream(&model, stream, /*prettyPrint=*/!options.binary,
                                     /*writeBinary=*/options.binary)) {
    return Status::Error("glTF: tinygltf could not serialise the model");
  }
  GltfFiles out;
  if (options.binary) {
    out.main = stream.str();
  } else {
    // tinygltf embeds buffers in a .gltf stream as a data URI; point it at the .bin instead.
    nlohmann::ordered_json json = nlohmann::ordered_json::parse(stream.str(), nullptr, false);
    if (json.is_discarded() || !json.contains("buffers")) {
      return Status::Error("glTF: tinygltf wrote unreadable JSON");
    }
    json["buffers"][0]["uri"] = options.bin_uri;
    out.main = json.dump(2) + "\n";
    const std::vector<unsigned char>& data = model.buffers[0].data;
    out.bin.assign(data.begin(), data.end());
  }
  *files = std::move(out);
  return Status::Ok();
}

std::string GltfGenerator(const std::string& bytes) {
  const nlohmann::json json = ParseJsonOrNull(JsonOf(bytes));
  if (!json.is_object() || !json.contains("asset") || !json["asset"].is_object()) return "";
  const nlohmann::json& asset = json["asset"];
  return asset.contains("generator") && asset["generator"].is_string()
             ? asset["generator"].get<std::string>()
             : "";
}

std::string GltfBufferUri(const std::string& bytes) {
  const nlohmann::json json = ParseJsonOrNull(JsonOf(bytes));
  if (!json.is_object() || !json.contains("buffers") || !json["buffers"].is_array() ||
      json["buffers"].empty() || !json["buffers"][0].is_object()) {
    return "";
  }
  const nlohmann::json& buffer = json["buffers"][0];
  return buffer.contains("uri") && buffer["uri"].is_string() ? buffer["uri"].get<std::string>()
                                                             : "";
}

}  // namespace mocap
