#include "mocap/io/rig_io.h"

#include <cmath>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

const char kGoodRig[] = R"(fps: 30
cameras:
  - name: a
    depth: {width: 640, height: 480, fx: 580, fy: 581, cx: 319.5, cy: 239.5,
            distortion: [0.1, -0.2, 0.001, 0.002, 0.05], scale: 0.001}
    color: {registered: true}
    world_from_camera: [[1, 0, 0, 0.5], [0, 1, 0, 1], [0, 0, 1, -2], [0, 0, 0, 1]]
  - name: b
    depth: {width: 320, height: 240, fx: 290, fy: 290, cx: 159.5, cy: 119.5}
    world_from_camera: [0, 0, 1, 0,  0, 1, 0, 0,  -1, 0, 0, 3,  0, 0, 0, 1]
)";

// Replaces the first occurrence of `from` in the good rig.
std::string GoodRigWith(const std::string& from, const std::string& to) {
  std::string yaml = kGoodRig;
  const size_t at = yaml.find(from);
  CHECK_NE(at, std::string::npos) << from;
  return yaml.replace(at, from.size(), to);
}

std::string ErrorOf(const std::string& yaml, const RigReadOptions& options = {}) {
  CameraRig rig;
  const Status status = ParseRigYaml("rig.yaml", yaml, &rig, options);
  return status.ok() ? "ok" : status.message();
}

void ExpectSameRig(const CameraRig& a, const CameraRig& b) {
  EXPECT_EQ(a.fps, b.fps);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const RigCamera& x = a.cameras[i];
    const RigCamera& y = b.cameras[i];
    EXPECT_EQ(x.camera.name, y.camera.name);
    EXPECT_EQ(x.camera.intrinsics.width, y.camera.intrinsics.width);
    EXPECT_EQ(x.camera.intrinsics.fx, y.camera.intrinsics.fx);
    EXPECT_EQ(x.camera.intrinsics.cy, y.camera.intrinsics.cy);
    EXPECT_EQ(x.camera.intrinsics.distortion, y.camera.intrinsics.distortion);
    EXPECT_EQ(x.depth_scale, y.depth_scale);
    EXPECT_EQ(x.has_color, y.has_color);
    EXPECT_EQ(x.color_registered, y.color_registered);
    EXPECT_EQ(x.has_extrinsics, y.has_extrinsics);
    EXPECT_LT((x.camera.world_from_camera.matrix() - y.camera.world_from_camera.matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15);
    if (x.has_color && !x.color_registered) {
      EXPECT_EQ(x.color.width, y.color.width);
      EXPECT_EQ(x.color.fx, y.color.fx);
      EXPECT_LT((x.depth_from_color.matrix() - y.depth_from_color.matrix()).cwiseAbs().maxCoeff(),
                1e-15);
    }
  }
}

TEST(RigIo, ReadsBothMatrixFormsAndDefaults) {
  CameraRig rig;
  ASSERT_TRUE(ParseRigYaml("rig.yaml", kGoodRig, &rig).ok());
  ASSERT_EQ(rig.cameras.size(), 2u);
  const RigCamera& a = rig.cameras[0];
  EXPECT_EQ(a.camera.intrinsics.fy, 581);
  EXPECT_EQ(a.camera.intrinsics.distortion[4], 0.05);
  EXPECT_TRUE(a.has_color);
  EXPECT_TRUE(a.color_registered);
  EXPECT_EQ(a.camera.world_from_camera.translation(), Eigen::Vector3d(0.5, 1, -2));
  const RigCamera& b = rig.cameras[1];
  EXPECT_FALSE(b.has_color);
  EXPECT_EQ(b.depth_scale, 0.001);
  EXPECT_EQ(b.camera.intrinsics.distortion[0], 0.0);
  // Row-major: the flat list's first row is (0 0 1 0).
  EXPECT_EQ(b.camera.world_from_camera.linear()(0, 2), 1.0);
  EXPECT_EQ(b.camera.world_from_camera.linear()(2, 0), -1.0);
  EXPECT_EQ(b.camera.world_from_camera.translation().z(), 3.0);
  EXPECT_EQ(rig.FindCamera("b"), 1);
  EXPECT_EQ(rig.FindCamera("c"), -1);
}

// For calibration a rig may name its cameras only: with default_intrinsics a camera without a
// depth block gets the Kinect v1 intrinsics; without the option it is an error naming the key.
TEST(RigIo, MissingDepthIntrinsicsDefaultToKinectV1OnRequest) {
  const std::string yaml =
      "fps: 30\ncameras:\n  - name: a\n  - name: b\n    depth: {width: 320, height: 240, fx: 290, "
      "fy: 290, cx: 159.5, cy: 119.5}\n";
  CameraRig rig;
  RigReadOptions options;
  options.require_extrinsics = false;
  const Status strict = ParseRigYaml("rig.yaml", yaml, &rig, options);
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.message().find("cameras[0].depth"), std::string::npos) << strict.message();
  options.default_intrinsics = true;
  ASSERT_TRUE(ParseRigYaml("rig.yaml", yaml, &rig, options).ok());
  ASSERT_EQ(rig.cameras.size(), 2u);
  const CameraIntrinsics kinect = CameraIntrinsics::KinectV1();
  EXPECT_EQ(rig.cameras[0].camera.intrinsics.width, kinect.width);
  EXPECT_EQ(rig.cameras[0].camera.intrinsics.fx, kinect.fx);
  EXPECT_EQ(rig.cameras[0].depth_scale, 0.001);
  EXPECT_FALSE(rig.cameras[0].has_extrinsics);
  EXPECT_EQ(rig.cameras[1].camera.intrinsics.width, 320);  // given ones are kept
}

TEST(RigIo, WriteReadRoundTripIsExact) {
  const std::string dir = testing::MakeTempDir("rig_io");
  CameraRig rig = TwoKinectRig();
  rig.fps = 29.97;
  rig.cameras[1].has_color = true;
  rig.cameras[1].color_registered = false;
  rig.cameras[1].color = CameraIntrinsics::KinectV1().Scaled(2.0);
  rig.cameras[1].color.distortion = {0.2, -0.3, 0.0001, -0.0002, 0.1};
  rig.cameras[1].depth_from_color = MakeLookAtCamera({0.025, 0, 0}, {0.03, 0.01, 1});
  rig.cameras[0].depth_scale = 0.0001;
  const std::string path = JoinPath(dir, "rig.yaml");
  ASSERT_TRUE(WriteRig(path, rig).ok());
  CameraRig back;
  ASSERT_TRUE(ReadRig(path, &back).ok());
  ExpectSameRig(rig, back);

  // An uncalibrated camera has no world_from_camera in the file.
  rig.cameras[1].has_extrinsics = false;
  rig.cameras[1].camera.world_from_camera.setIdentity();
  ASSERT_TRUE(WriteRig(path, rig).ok());
  EXPECT_NE(ReadRig(path, &back).message().find("cameras[1].world_from_camera: missing key"),
            std::string::npos);
  RigReadOptions lenient;
  lenient.require_extrinsics = false;
  ASSERT_TRUE(ReadRig(path, &back, lenient).ok());
  ExpectSameRig(rig, back);
}

TEST(RigIo, TwoKinectRigMatchesTheDesign) {
  const CameraRig rig = TwoKinectRig();
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.fps, 30);
  const Eigen::Vector3d centre(0, 1, 0);
  Eigen::Vector3d view_directions[2];
  for (int i = 0; i < 2; ++i) {
    const Camera& camera = rig.cameras[i].camera;
    const Eigen::Vector3d position = camera.world_from_camera.translation();
    EXPECT_NEAR((position - centre).norm(), 2.5, 1e-12);
    EXPECT_NEAR(position.y(), 1.0, 1e-12);
    EXPECT_GT(position.z(), 0);  // in front of the subject, who faces +Z
    // The subject's centre projects to the principal point; a point above it, higher up.
    Eigen::Vector2d pixel, above;
    ASSERT_TRUE(camera.intrinsics.Project(camera.camera_from_world() * centre, &pixel));
    EXPECT_NEAR(pixel.x(), camera.intrinsics.cx, 1e-9);
    EXPECT_NEAR(pixel.y(), camera.intrinsics.cy, 1e-9);
    ASSERT_TRUE(camera.intrinsics.Project(
        camera.camera_from_world() * (centre + Eigen::Vector3d(0, 0.5, 0)), &above));
    EXPECT_LT(above.y(), pixel.y());
    EXPECT_NEAR(above.x(), pixel.x(), 1e-9);
    EXPECT_NEAR(camera.world_from_camera.linear().determinant(), 1.0, 1e-12);
    view_directions[i] = camera.world_from_camera.linear().col(2);
  }
  EXPECT_NEAR(std::acos(view_directions[0].dot(view_directions[1])), M_PI / 2, 1e-12);
  EXPECT_GT(rig.cameras[0].camera.world_from_camera.translation().x(), 0);  // cam0 at +X
  EXPECT_TRUE(ValidateRig(rig, "builtin").ok());
  CameraRig parsed;
  ASSERT_TRUE(ParseRigSpec("builtin:two-kinect", &parsed).ok());
  ExpectSameRig(rig, parsed);
  EXPECT_NE(ParseRigSpec("builtin:three-kinect", &parsed).message().find("unknown rig"),
            std::string::npos);
}

TEST(RigIo, LookAtHandlesAViewAlongUp) {
  const Eigen::Isometry3d down_view = MakeLookAtCamera({0, 3, 0}, {0, 0, 0});
  EXPECT_TRUE(down_view.linear().col(2).isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_NEAR(down_view.linear().determinant(), 1.0, 1e-12);
}

TEST(RigIo, EveryMalformedRigIsAOneLineErrorNamingFileAndKey) {
  EXPECT_EQ(ErrorOf(kGoodRig), "ok");
  EXPECT_EQ(ErrorOf(GoodRigWith("fx: 580, ", "")), "rig.yaml:4: cameras[0].depth.fx: missing key");
  EXPECT_EQ(ErrorOf(GoodRigWith("fy: 581", "fy: abc")),
            "rig.yaml:4: cameras[0].depth.fy: expected a number, found 'abc'");
  EXPECT_EQ(ErrorOf(GoodRigWith("fy: 581", "fy: [1, 2]")),
            "rig.yaml:4: cameras[0].depth.fy: expected a number, found a list");
  EXPECT_EQ(ErrorOf(GoodRigWith("cx: 319.5", "cx: .nan")),
            "rig.yaml:4: cameras[0].depth.cx: not a finite number '.nan'");
  EXPECT_EQ(ErrorOf(GoodRigWith("cy: 239.5", "cy: -.inf")),
            "rig.yaml:4: cameras[0].depth.cy: not a finite number '-.inf'");
  EXPECT_EQ(ErrorOf(GoodRigWith("0.05]", "inf]")),
            "rig.yaml:5: cameras[0].depth.distortion[4]: not a finite number 'inf'");
  EXPECT_EQ(ErrorOf(GoodRigWith("width: 640", "width: 64.5")),
            "rig.yaml:4: cameras[0].depth.width: expected a non-negative integer, found '64.5'");
  EXPECT_EQ(ErrorOf(GoodRigWith("fx: 290", "fx: -290")),
            "rig.yaml:9: cameras[1].depth: bad intrinsics: focal lengths fx=-290, fy=290 must be "
            "finite and positive");
  EXPECT_EQ(ErrorOf(GoodRigWith("[1, 0, 0, 0.5], [0, 1, 0, 1]", "[1, 0, 0, 0.5], [0, 2, 0, 1]")),
            "rig.yaml:7: cameras[0].world_from_camera: not a rigid transform (the rotation must be "
            "orthonormal with determinant +1 and the last row 0 0 0 1)");
  EXPECT_NE(ErrorOf(GoodRigWith("-1, 0, 0, 3", "1, 0, 0, 3")).find("not a rigid"),  // mirror
            std::string::npos);
  EXPECT_EQ(ErrorOf(GoodRigWith("[0, 0, 1, 0,  0, 1, 0, 0,", "[0, 0, 1, 0,")),
            "rig.yaml:10: cameras[1].world_from_camera: expected a 4x4 matrix (4 lists of 4 "
            "numbers, or 16 numbers)");
  EXPECT_EQ(ErrorOf(GoodRigWith("name: b", "name: a")),
            "rig.yaml: cameras[1].name: duplicate camera name 'a'");
  EXPECT_NE(ErrorOf(GoodRigWith("name: b", "name: truth")).find("reserved"), std::string::npos);
  EXPECT_NE(ErrorOf(GoodRigWith("name: b", "name: a/b")).find("not a valid camera name"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(GoodRigWith("fps: 30", "fps: 0")), "rig.yaml:1: fps: must be positive");
  EXPECT_EQ(ErrorOf(GoodRigWith("fps: 30\n", "")), "rig.yaml:1: fps: missing key");
  EXPECT_EQ(ErrorOf(GoodRigWith("registered: true", "registered: maybe")),
            "rig.yaml:6: cameras[0].color.registered: expected true or false, found 'maybe'");
  EXPECT_EQ(ErrorOf(GoodRigWith("{registered: true}", "{width: 640}")),
            "rig.yaml:6: cameras[0].color.height: missing key");
  EXPECT_EQ(ErrorOf(GoodRigWith("scale: 0.001", "scale: 0")),
            "rig.yaml:5: cameras[0].depth.scale: must be positive");
  EXPECT_EQ(ErrorOf("fps: 30\ncameras: []\n"),
            "rig.yaml:2: cameras: expected a non-empty list, found a list");
  EXPECT_EQ(ErrorOf("- 1\n- 2\n"),
            "rig.yaml: expected a map with keys fps and cameras, found a list");
  EXPECT_EQ(ErrorOf("fps: 30\ncameras:\n  - just a string\n"),
            "rig.yaml:3: cameras[0]: expected a map, found 'just a string'");
  const std::string bad_yaml = ErrorOf("fps: [30\ncameras: {\n");
  EXPECT_EQ(bad_yaml.rfind("rig.yaml:", 0), 0u);
  EXPECT_NE(bad_yaml.find("bad YAML"), std::string::npos) << bad_yaml;
  EXPECT_EQ(bad_yaml.find('\n'), std::string::npos);

  CameraRig rig;
  EXPECT_EQ(ReadRig("/nonexistent/rig.yaml", &rig).message(),
            "/nonexistent/rig.yaml: no such file");
}

}  // namespace
}  // namespace mocap
