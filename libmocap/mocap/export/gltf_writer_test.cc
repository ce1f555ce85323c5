#include "mocap/export/gltf_writer.h"

#include <cstring>

#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "mocap/body/body_io.h"
#include "mocap/body/skinning.h"

namespace mocap {
namespace {

constexpr double kDeg = M_PI / 180.0;

const BodyModel& Body() {
  static const BodyModel body = [] {
    BodyModel b;
    EXPECT_TRUE(LoadBody("builtin:default", "", &b).ok());
    return b;
  }();
  return body;
}

std::vector<BodyPose> Poses(const Skeleton& skeleton) {
  std::vector<BodyPose> poses(3, skeleton.RestPose());
  poses[1][skeleton.DofIndex("left_knee_flexion")] = 60 * kDeg;
  poses[1][skeleton.DofIndex("right_elbow_flexion")] = 80 * kDeg;
  poses[1][skeleton.DofIndex("waist_flexion")] = 20 * kDeg;
  poses[2] = poses[1];
  poses[2].segment<3>(0) += Eigen::Vector3d(0.3, -0.1, 0.5);
  poses[2].segment<3>(3) = Eigen::Vector3d(0.1, 2.5, -0.2);  // turned far round
  poses[2][skeleton.DofIndex("left_shoulder_abduction")] = 50 * kDeg;
  return poses;
}

// Floats of an accessor (tightly packed, as we write them).
template <typename T>
std::vector<T> Read(const tinygltf::Model& model, int accessor_index, int components) {
  const tinygltf::Accessor& accessor = model.accessors[accessor_index];
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  const unsigned char* data =
      model.buffers[view.buffer].data.data() + view.byteOffset + accessor.byteOffset;
  std::vector<T> out(accessor.count * components);
  std::memcpy(out.data(), data, out.size() * sizeof(T));
  return out;
}

TEST(GltfWriter, SkinningTheFileReproducesOurSkinnedBody) {
  const BodyModel& body = Body();
  const std::vector<BodyPose> poses = Poses(body.skeleton);
  const std::vector<double> times = {2.0, 2.0 + 1 / 30.0, 2.0 + 2 / 30.0};
  GltfFiles files;
  ASSERT_TRUE(MakeGltf(body, times, poses, {}, &files).ok());
  EXPECT_EQ(files.main.compare(0, 4, "glTF"), 0);
  EXPECT_TRUE(files.bin.empty());
  EXPECT_EQ(GltfGenerator(files.main), kGltfGenerator);

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  ASSERT_TRUE(loader.LoadBinaryFromMemory(&model, &error, &warning,
                                          reinterpret_cast<const unsigned char*>(files.main.data()),
                                          static_cast<unsigned int>(files.main.size())))
      << error;
  ASSERT_EQ(model.nodes.size(), 17u);
  ASSERT_EQ(model.skins.size(), 1u);
  ASSERT_EQ(model.skins[0].joints.size(), 16u);
  ASSERT_EQ(model.animations.size(), 1u);
  const tinygltf::Animation& animation = model.animations[0];
  ASSERT_EQ(animation.channels.size(), 17u);  // 16 rotations and the root's translation
  const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
  const int nv = body.num_vertices();
  ASSERT_EQ(model.accessors[primitive.attributes.at("POSITION")].count, static_cast<size_t>(nv));
  const std::vector<float> keys = Read<float>(model, animation.samplers[0].input, 1);
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0], 0.0f);  // time from the first frame
  EXPECT_NEAR(keys[2], 2 / 30.0, 1e-6);

  const std::vector<float> positions = Read<float>(model, primitive.attributes.at("POSITION"), 3);
  const std::vector<uint8_t> joints = Read<uint8_t>(model, primitive.attributes.at("JOINTS_0"), 4);
  const std::vector<float> weights = Read<float>(model, primitive.attributes.at("WEIGHTS_0"), 4);
  const std::vector<float> inverse_binds =
      Read<float>(model, model.skins[0].inverseBindMatrices, 16);

  for (int frame = 0; frame < 3; ++frame) {
    // Node local transforms: rest translations, animated rotations and root translation.
    std::vector<Eigen::Affine3d> local(17, Eigen::Affine3d::Identity());
    for (size_t n = 0; n < 16; ++n) {
      const std::vector<double>& t = model.nodes[n].translation;
      local[n].translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    }
    for (const tinygltf::AnimationChannel& channel : animation.channels) {
      const tinygltf::AnimationSampler& sampler = animation.samplers[channel.sampler];
      if (channel.target_path == "rotation") {
        const std::vector<float> q = Read<float>(model, sampler.output, 4);
        const Eigen::Quaterniond r(q[4 * frame + 3], q[4 * frame], q[4 * frame + 1],
                                   q[4 * frame + 2]);
        local[channel.target_node].linear() = r.toRotationMatrix();
      } else {
        ASSERT_EQ(channel.target_path, "translation");
        const std::vector<float> t = Read<float>(model, sampler.output, 3);
        local[channel.target_node].translation() =
            Eigen::Vector3d(t[3 * frame], t[3 * frame + 1], t[3 * frame + 2]);
      }
    }
    std::vector<Eigen::Affine3d> global(16);
    std::function<void(int, const Eigen::Affine3d&)> walk = [&](int n, const Eigen::Affine3d& up) {
      global[n] = up * local[n];
      for (int child : model.nodes[n].children) walk(child, global[n]);
    };
    walk(0, Eigen::Affine3d::Identity());
    PosedSkeleton posed;
    posed.Compute(body.skeleton, poses[frame]);
    double worst = 0;
    for (int v = 0; v < nv; v += 97) {
      Eigen::Vector3d skinned = Eigen::Vector3d::Zero();
      const Eigen::Vector3d rest(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
      for (int k = 0; k < 4; ++k) {
        const int j = joints[4 * v + k];
        Eigen::Matrix4d inverse_bind;
        for (int e = 0; e < 16; ++e) inverse_bind(e % 4, e / 4) = inverse_binds[16 * j + e];
        const Eigen::Matrix4d joint_matrix = global[j].matrix() * inverse_bind;
        skinned += weights[4 * v + k] * (joint_matrix * rest.homogeneous()).head<3>();
      }
      worst = std::max(worst, (skinned - SkinVertex(body, posed, v)).norm());
    }
    EXPECT_LT(worst, 2e-5) << "frame " << frame;  // float storage
  }
}

TEST(GltfWriter, TextFormReferencesItsBinFile) {
  const BodyModel& body = Body();
  GltfExportOptions options;
  options.binary = false;
  options.bin_uri = "walk.bin";
  GltfFiles files;
  ASSERT_TRUE(MakeGltf(body, {0.0, 0.1}, {body.skeleton.RestPose(), body.skeleton.RestPose()},
                       options, &files)
                  .ok());
  const nlohmann::json json = nlohmann::json::parse(files.main);
  EXPECT_EQ(json["asset"]["version"], "2.0");
  EXPECT_EQ(json["asset"]["generator"], kGltfGenerator);
  EXPECT_EQ(json["buffers"][0]["uri"], "walk.bin");
  EXPECT_EQ(json["buffers"][0]["byteLength"].get<size_t>(), files.bin.size());
  EXPECT_EQ(GltfBufferUri(files.main), "walk.bin");
  EXPECT_EQ(GltfGenerator(files.main), kGltfGenerator);
  EXPECT_EQ(GltfGenerator("{\"asset\": {\"generator\": \"Blender\"}}"), "Blender");
  EXPECT_EQ(GltfGenerator("not json"), "");
}

TEST(GltfWriter, BadInputIsAnError) {
  const BodyModel& body = Body();
  GltfFiles files;
  const BodyPose rest = body.skeleton.RestPose();
  EXPECT_FALSE(MakeGltf(body, {0.0, 0.0}, {rest, rest}, {}, &files).ok());
  EXPECT_FALSE(MakeGltf(body, {0.0}, {rest, rest}, {}, &files).ok());
  EXPECT_FALSE(MakeGltf(body, {}, {}, {}, &files).ok());
}

}  // namespace
}  // namespace mocap
