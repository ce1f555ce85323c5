#include "mocap/synth/simulator.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/core/rotation.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/sequence.h"
#include "mocap/render/renderer.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

// A box figure (one box per part, rigidly skinned) on a skeleton with the proportions of a
// 1.75 m adult: it renders like a body and builds instantly, unlike the template generator.
void AddBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double w1, double w2, Part part,
            BodyModel* body) {
  const Eigen::Vector3d d = (b - a).normalized();
  const Eigen::Vector3d seed =
      std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (seed - seed.dot(d) * d).normalized(), e2 = d.cross(e1);
  const double pad = 0.02;
  const int base = body->num_vertices();
  body->rest_vertices.conservativeResize(3, base + 8);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d end =
        (i & 1) ? Eigen::Vector3d(b + pad * d) : Eigen::Vector3d(a - pad * d);
    body->rest_vertices.col(base + i) = end + ((i & 2) ? w1 : -w1) * e1 + ((i & 4) ? w2 : -w2) * e2;
  }
  static const int kFaces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                                   {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  const Eigen::Vector3d centre = 0.5 * (a + b);
  for (const auto& f : kFaces) {
    for (const auto& t : {Eigen::Vector3i(f[0], f[1], f[2]), Eigen::Vector3i(f[0], f[2], f[3])}) {
      Eigen::Vector3i tri = t.array() + base;
      const Eigen::Vector3d p0 = body->rest_vertices.col(tri[0]),
                            p1 = body->rest_vertices.col(tri[1]),
                            p2 = body->rest_vertices.col(tri[2]);
      if ((p1 - p0).cross(p2 - p0).dot(p0 - centre) < 0) std::swap(tri[1], tri[2]);
      body->triangles.conservativeResize(3, body->triangles.cols() + 1);
      body->triangles.col(body->triangles.cols() - 1) = tri;
    }
  }
  for (int i = 0; i < 8; ++i) {
    SkinWeights w;
    w.parts = {static_cast<uint8_t>(PartIndex(part)), 0, 0, 0};
    body->weights.push_back(w);
    body->labels.push_back(static_cast<uint8_t>(PartIndex(part)));
  }
}

BodyModel MakeBoxBody() {
  std::array<Eigen::Vector3d, kNumParts> j;
  auto set = [&](Part p, double x, double y, double z) {
    j[PartIndex(p)] = Eigen::Vector3d(x, y, z);
  };
  set(Part::kPelvis, 0, 0.92, 0);
  set(Part::kAbdomen, 0, 1.05, 0);
  set(Part::kChest, 0, 1.25, 0);
  set(Part::kHead, 0, 1.48, 0);
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;  // the subject's left is +X
    const int o = side == 0 ? 0 : 3;
    set(PartFromIndex(PartIndex(Part::kLeftUpperArm) + o), 0.20 * sx, 1.44, 0);
    set(PartFromIndex(PartIndex(Part::kLeftForearm) + o), 0.22 * sx, 1.17, 0);
    set(PartFromIndex(PartIndex(Part::kLeftHand) + o), 0.23 * sx, 0.94, 0);
    set(PartFromIndex(PartIndex(Part::kLeftThigh) + o), 0.09 * sx, 0.92, 0);
    set(PartFromIndex(PartIndex(Part::kLeftShank) + o), 0.10 * sx, 0.50, 0);
    set(PartFromIndex(PartIndex(Part::kLeftFoot) + o), 0.10 * sx, 0.08, 0);
  }
  BodyModel body;
  body.skeleton = Skeleton::FromJointCentres(j, Eigen::Vector3d(0, 1.62, 0));
  body.rest_vertices.resize(3, 0);
  body.triangles.resize(3, 0);
  auto at = [&](Part p) { return j[PartIndex(p)]; };
  AddBox({0, 0.86, 0}, at(Part::kAbdomen), 0.15, 0.10, Part::kPelvis, &body);
  AddBox(at(Part::kAbdomen), at(Part::kChest), 0.14, 0.09, Part::kAbdomen, &body);
  AddBox(at(Part::kChest), at(Part::kHead), 0.17, 0.10, Part::kChest, &body);
  AddBox(at(Part::kHead), {0, 1.75, 0}, 0.08, 0.09, Part::kHead, &body);
  for (int o : {0, 3}) {
    auto part = [&](Part p) { return PartFromIndex(PartIndex(p) + o); };
    const Eigen::Vector3d hand_end = at(part(Part::kLeftHand)) + Eigen::Vector3d(0, -0.17, 0);
    AddBox(at(part(Part::kLeftUpperArm)), at(part(Part::kLeftForearm)), 0.045, 0.045,
           part(Part::kLeftUpperArm), &body);
    AddBox(at(part(Part::kLeftForearm)), at(part(Part::kLeftHand)), 0.04, 0.04,
           part(Part::kLeftForearm), &body);
    AddBox(at(part(Part::kLeftHand)), hand_end, 0.025, 0.045, part(Part::kLeftHand), &body);
    AddBox(at(part(Part::kLeftThigh)), at(part(Part::kLeftShank)), 0.07, 0.075,
           part(Part::kLeftThigh), &body);
    AddBox(at(part(Part::kLeftShank)), at(part(Part::kLeftFoot)), 0.05, 0.055,
           part(Part::kLeftShank), &body);
    const Eigen::Vector3d ankle = at(part(Part::kLeftFoot));
    AddBox(Eigen::Vector3d(ankle.x(), 0.04, -0.05), Eigen::Vector3d(ankle.x(), 0.04, 0.17), 0.045,
           0.02, part(Part::kLeftFoot), &body);
  }
  return body;
}

const BodyModel& Subject() {
  static const BodyModel body = [] {
    BodyModel b = MakeBoxBody();
    const Status status = b.Validate();
    CHECK(status.ok()) << status.message();
    return b;
  }();
  return body;
}

// A short motion: turning on the spot while raising the right arm.
Motion TestMotion(int frames, double fps = 30) {
  const Skeleton& s = Subject().skeleton;
  Motion motion;
  motion.fps = fps;
  for (int i = 0; i < frames; ++i) {
    BodyPose pose = s.RestPose();
    pose.segment<3>(3) = Eigen::Vector3d(0, 0.15 * i, 0);
    pose[s.DofIndex("right_shoulder_flexion")] = std::min(0.1 * i, 1.0);
    pose[s.DofIndex("left_elbow_flexion")] = std::min(0.05 * i, 1.0);
    s.ClampToLimits(&pose);
    motion.poses.push_back(pose);
  }
  return motion;
}

SimulatorOptions FastOptions() {
  SimulatorOptions o;
  o.threads = 2;
  return o;
}

// --absent and --dark: a dark camera's frames are empty; while the person is absent every camera
// sees the empty room (only noise differs between two such frames), and the truth keeps the pose.
TEST(SimulatorTest, AbsentPersonAndDarkCamera) {
  const std::string dir = testing::MakeTempDir("synth_absent") + "/seq";
  const Motion motion = TestMotion(6);
  SimulatorOptions options = FastOptions();
  options.noise = SensorNoise::kNone;
  options.absent.push_back({3, 5});
  options.dark.push_back({1, {1, 3}});
  ASSERT_TRUE(SimulateSequence(Subject(), motion, TwoKinectRig(), options, dir).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  DepthImage depth, other;
  for (int frame = 0; frame < 6; ++frame) {
    ASSERT_TRUE(reader.ReadDepth(1, frame, &depth).ok());
    int valid = 0;
    for (size_t i = 0; i < depth.size(); ++i) valid += depth.data()[i] > 0;
    if (frame == 1 || frame == 2) {
      EXPECT_EQ(valid, 0) << frame;
    } else {
      EXPECT_GT(valid, static_cast<int>(depth.size() / 2)) << frame;
    }
  }
  auto differing = [&](int camera, int a, int b) {
    EXPECT_TRUE(reader.ReadDepth(camera, a, &depth).ok());
    EXPECT_TRUE(reader.ReadDepth(camera, b, &other).ok());
    int count = 0;
    for (size_t i = 0; i < depth.size(); ++i) {
      count += std::abs(static_cast<int>(depth.data()[i]) - other.data()[i]) > 50;
    }
    return count;
  };
  EXPECT_EQ(differing(0, 3, 4), 0);  // the empty room twice (no noise)
  EXPECT_GT(differing(0, 0, 3), 1000);  // the body is gone
  JointTrack truth;
  ASSERT_TRUE(reader.ReadTruth(&truth).ok());
  EXPECT_LT(std::abs(truth.positions[3][0].x()), 1.0);  // the truth is the motion's pose

  SimulatorOptions bad = FastOptions();
  bad.dark.push_back({5, {0, 2}});
  const Status status =
      SimulateSequence(Subject(), motion, TwoKinectRig(), bad, dir + "_bad");
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("dark camera 5"), std::string::npos) << status.message();
  bad.dark.clear();
  bad.absent.push_back({4, 2});
  EXPECT_FALSE(SimulateSequence(Subject(), motion, TwoKinectRig(), bad, dir + "_bad").ok());
}

TEST(SimulatorTest, ParsesNoiseNames) {
  SensorNoise noise;
  EXPECT_TRUE(ParseSensorNoise("none", &noise));
  EXPECT_EQ(noise, SensorNoise::kNone);
  EXPECT_TRUE(ParseSensorNoise("kinect-v1", &noise));
  EXPECT_EQ(noise, SensorNoise::kKinectV1);
  EXPECT_FALSE(ParseSensorNoise("kinect-v2", &noise));
  EXPECT_STREQ(SensorNoiseName(SensorNoise::kKinectV1), "kinect-v1");
}

TEST(SimulatorTest, ResamplesMotionToTheRigRate) {
  Motion motion = TestMotion(9, 60);
  EXPECT_EQ(AvailableFrames(motion, 30, 0), 5);
  EXPECT_EQ(AvailableFrames(motion, 30, 2), 4);
  EXPECT_EQ(AvailableFrames(motion, 60, 0), 9);
  EXPECT_EQ(AvailableFrames(motion, 30, 9), 0);
  // Halfway between frames 2 and 3: joints linear, root rotation by slerp (here about one axis,
  // so the angle is the mean).
  const BodyPose mid = InterpolateMotion(motion, 2.5 / 60);
  const int flexion = Subject().skeleton.DofIndex("right_shoulder_flexion");
  EXPECT_NEAR(mid[flexion], 0.5 * (motion.poses[2][flexion] + motion.poses[3][flexion]), 1e-12);
  EXPECT_NEAR(mid[4], 0.15 * 2.5, 1e-9);
  EXPECT_TRUE(InterpolateMotion(motion, 4.0 / 60).isApprox(motion.poses[4]));
  EXPECT_TRUE(InterpolateMotion(motion, 100.0).isApprox(motion.poses.back()));
  // A root turning past pi stays continuous (no jump back to the short way round).
  Motion turn = motion;
  turn.poses[0].segment<3>(3) = Eigen::Vector3d(0, 3.0, 0);
  turn.poses[1].segment<3>(3) = Eigen::Vector3d(0, 3.4, 0);
  EXPECT_NEAR(InterpolateMotion(turn, 0.5 / 60)[4], 3.2, 1e-9);
  EXPECT_NEAR(InterpolateMotion(turn, 0.5 / 60).segment<3>(3).norm(), 3.2, 1e-9);
}

// The heart of the simulator: a sequence written, read back and compared with the truth.
TEST(SimulatorTest, WritesAReadableSequenceWithTruth) {
  const std::string dir = testing::MakeTempDir("synth_seq") + "/seq";
  const Motion motion = TestMotion(5);
  ASSERT_TRUE(SimulateSequence(Subject(), motion, TwoKinectRig(), FastOptions(), dir).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  ASSERT_EQ(reader.num_cameras(), 2);
  JointTrack truth;
  ASSERT_TRUE(reader.has_truth());
  ASSERT_TRUE(reader.ReadTruth(&truth).ok());
  ASSERT_EQ(truth.num_frames(), 5);
  EXPECT_EQ(truth.joint_names, EvaluationJointNames());
  EXPECT_NEAR(truth.times[3], 0.1, 1e-6);
  PoseTrack poses;
  ASSERT_TRUE(ReadPosesCsv(dir + "/truth/poses.csv", &poses).ok());
  ASSERT_EQ(poses.num_frames(), 5);
  EXPECT_EQ(poses.column_names.size(), 36u);
  EXPECT_NEAR(poses.values[4][4], motion.poses[4][4], 1e-9);
  EXPECT_TRUE(fs::exists(dir + "/truth/body/skeleton.yaml"));
  // No temporary folder is left next to the sequence.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);

  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(reader.num_frames(c), 5);
    EXPECT_EQ(reader.frames(c)[1].timestamp_us, 33333);
    const Camera& camera = reader.rig().cameras[c].camera;
    for (int f = 0; f < 5; ++f) {
      DepthImage depth;
      ColorImage color;
      ASSERT_TRUE(reader.ReadDepth(c, f, &depth).ok());
      ASSERT_TRUE(reader.ReadColor(c, f, &color).ok());
      // Every truth joint lies behind the measured body surface at its pixel, and not far:
      // the median valid depth around the pixel is in front of the joint by 0 to 20 cm.
      for (int j = 0; j < truth.num_frames() && j < 15; ++j) {
        const Eigen::Vector3d p = camera.camera_from_world() * truth.positions[f][j];
        Eigen::Vector2d uv;
        ASSERT_TRUE(camera.intrinsics.Project(p, &uv));
        const int u = static_cast<int>(std::lround(uv.x())),
                  v = static_cast<int>(std::lround(uv.y()));
        ASSERT_TRUE(depth.Contains(u, v)) << truth.joint_names[j];
        std::vector<int> values;
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx)
            if (depth.Contains(u + dx, v + dy) && depth(u + dx, v + dy) > 0)
              values.push_back(depth(u + dx, v + dy));
        if (values.size() < 5) continue;  // a hole or a shadow: nothing to compare
        std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
        const double measured = values[values.size() / 2] * 0.001;
        const double in_front = p.z() - measured;
        // 2 cm of slack below zero for noise and quantisation. Wrists and ankles are thin, the
        // torso and hips deep; from frame 2 on the raised arm hides the torso from cam1, so the
        // upper bound holds only in the first two frames.
        EXPECT_GT(in_front, -0.02)
            << "camera " << c << " frame " << f << " " << truth.joint_names[j];
        if (f < 2) {
          EXPECT_LT(in_front, 0.20)
              << "camera " << c << " frame " << f << " " << truth.joint_names[j];
        }
      }
    }
  }
}

TEST(SimulatorTest, TruthJointsProjectInsideTheSilhouette) {
  const Motion motion = TestMotion(5);
  const CameraRig rig = TwoKinectRig();
  std::vector<Eigen::Vector3d> roots;
  for (const BodyPose& p : motion.poses) roots.push_back(p.head<3>());
  std::shared_ptr<const FrameSimulator::Shared> shared;
  ASSERT_TRUE(FrameSimulator::MakeShared(Subject(), rig, roots, FastOptions(), &shared).ok());
  FrameSimulator simulator(shared);
  std::vector<SimulatedView> views;
  PosedSkeleton posed;
  const Skeleton& skeleton = Subject().skeleton;
  for (int f = 0; f < 5; f += 2) {
    simulator.Simulate(motion.poses[f], f, &views);
    posed.Compute(skeleton, motion.poses[f]);
    for (int c = 0; c < 2; ++c) {
      const Camera& camera = rig.cameras[c].camera;
      for (const Site& site : skeleton.sites()) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(
            camera.intrinsics.Project(camera.camera_from_world() * posed.SitePosition(site), &uv));
        const int u = static_cast<int>(std::lround(uv.x())),
                  v = static_cast<int>(std::lround(uv.y()));
        ASSERT_TRUE(views[c].maps.silhouette.Contains(u, v));
        EXPECT_EQ(views[c].maps.silhouette(u, v), 1) << site.name << " camera " << c;
        EXPECT_EQ(views[c].maps.mesh(u, v), kSimBodyMesh);
      }
    }
  }
}

// --noise none writes exactly the rendered depth (body and room), independently rendered here.
TEST(SimulatorTest, NoNoiseDepthEqualsTheRenderedDepth) {
  const std::string dir = testing::MakeTempDir("synth_exact") + "/seq";
  const Motion motion = TestMotion(2);
  SimulatorOptions options = FastOptions();
  options.noise = SensorNoise::kNone;
  const CameraRig rig = TwoKinectRig();
  ASSERT_TRUE(SimulateSequence(Subject(), motion, rig, options, dir).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());

  std::vector<Eigen::Vector3d> roots;
  for (const BodyPose& p : motion.poses) roots.push_back(p.head<3>());
  StaticScene scene;
  ASSERT_TRUE(MakeStaticScene(rig, roots, options.scene, &scene).ok());
  PosedSkeleton posed;
  posed.Compute(Subject().skeleton, motion.poses[1]);
  Eigen::Matrix3Xd vertices;
  SkinVertices(Subject(), posed, &vertices);
  Renderer renderer;
  renderer.AddMesh(vertices, Subject().triangles, MeshKind::kDynamic, &Subject().labels);
  renderer.AddMesh(scene.vertices, scene.triangles, MeshKind::kStatic);
  renderer.Commit();
  for (int c = 0; c < 2; ++c) {
    RenderMaps maps;
    renderer.Render(rig.cameras[c].camera, RenderOptions(), &maps);
    DepthImage depth;
    ASSERT_TRUE(reader.ReadDepth(c, 1, &depth).ok());
    int differ = 0, body = 0, dropped = 0;
    for (int y = 0; y < depth.height(); ++y)
      for (int x = 0; x < depth.width(); ++x) {
        const int expected = static_cast<int>(std::lround(maps.depth(x, y) * 1000));
        differ += std::abs(depth(x, y) - expected) > 1;
        body += maps.silhouette(x, y);
        dropped += maps.depth(x, y) > 0 && depth(x, y) == 0;
      }
    EXPECT_EQ(differ, 0) << "camera " << c;
    EXPECT_GT(body, 5000);
    EXPECT_EQ(dropped, 0) << "no dropouts without noise";
  }
}

TEST(SimulatorTest, KinectNoiseShadowsFallLeftOfTheBody) {
  const Motion motion = TestMotion(1);
  const CameraRig rig = TwoKinectRig();
  std::shared_ptr<const FrameSimulator::Shared> shared;
  ASSERT_TRUE(FrameSimulator::MakeShared(Subject(), rig, {motion.poses[0].head<3>()}, FastOptions(),
                                         &shared)
                  .ok());
  FrameSimulator simulator(shared);
  std::vector<SimulatedView> views;
  simulator.Simulate(motion.poses[0], 0, &views);
  for (int c = 0; c < 2; ++c) {
    const SimulatedView& view = views[c];
    // Shadowed scene pixels within 12 px left or right of the body in the same row.
    int left = 0, right = 0;
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x) {
        if (view.maps.mesh(x, y) != kSimSceneMesh || view.projector_lit(x, y)) continue;
        for (int d = 1; d <= 12; ++d) {
          if (x + d < 640 && view.maps.silhouette(x + d, y)) {
            ++left;
            break;
          }
          if (x - d >= 0 && view.maps.silhouette(x - d, y)) {
            ++right;
            break;
          }
        }
      }
    EXPECT_GT(left, 500) << "camera " << c;
    EXPECT_LT(right, left / 20) << "camera " << c;
    // Shadowed pixels have no depth; the body itself is mostly measured.
    int shadowed_with_depth = 0, body = 0, body_measured = 0;
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x) {
        if (view.maps.depth(x, y) > 0 && !view.projector_lit(x, y) && view.depth(x, y) > 0) {
          // Edge jitter may pull a lit neighbour's depth in; only far from edges must it be 0.
          bool near_lit = false;
          for (int dy = -3; dy <= 3 && !near_lit; ++dy)
            for (int dx = -3; dx <= 3 && !near_lit; ++dx)
              if (x + dx >= 0 && x + dx < 640 && y + dy >= 0 && y + dy < 480)
                near_lit = view.projector_lit(x + dx, y + dy) != 0;
          shadowed_with_depth += !near_lit;
        }
        body += view.maps.silhouette(x, y);
        body_measured += view.maps.silhouette(x, y) && view.depth(x, y) > 0;
      }
    EXPECT_EQ(shadowed_with_depth, 0);
    EXPECT_GT(body_measured, 0.85 * body);
  }
  // Colour: the body is drawn over the cached room. Moved 1 m aside, the pixels it left show the
  // room again (different colours), and pixels that show the room in both frames are identical.
  BodyPose moved = motion.poses[0];
  moved[0] += 1.0;
  std::vector<SimulatedView> moved_views;
  FrameSimulator other(shared);
  other.Simulate(moved, 0, &moved_views);
  for (int c = 0; c < 2; ++c) {
    const SimulatedView& a = views[c];
    const SimulatedView& b = moved_views[c];
    ASSERT_EQ(a.color.width(), 640);
    int uncovered = 0, changed = 0, room = 0, room_same = 0;
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; ++x) {
        const Rgb8 p = a.color(x, y), q = b.color(x, y);
        const bool same = p.r == q.r && p.g == q.g && p.b == q.b;
        if (a.maps.silhouette(x, y) && !b.maps.silhouette(x, y)) {
          ++uncovered;
          changed += !same;
        } else if (!a.maps.silhouette(x, y) && !b.maps.silhouette(x, y)) {
          ++room;
          room_same += same;
        }
      }
    EXPECT_GT(uncovered, 3000);
    EXPECT_GT(changed, 0.9 * uncovered);
    EXPECT_EQ(room_same, room);
  }
}

TEST(SimulatorTest, SameSeedSameFramesOtherSeedOtherNoise) {
  const Motion motion = TestMotion(1);
  const CameraRig rig = TwoKinectRig();
  SimulatorOptions options = FastOptions();
  options.kinect.interference_fraction = 0.03;
  std::shared_ptr<const FrameSimulator::Shared> a, b;
  ASSERT_TRUE(
      FrameSimulator::MakeShared(Subject(), rig, {motion.poses[0].head<3>()}, options, &a).ok());
  options.seed = 99;
  ASSERT_TRUE(
      FrameSimulator::MakeShared(Subject(), rig, {motion.poses[0].head<3>()}, options, &b).ok());
  FrameSimulator s1(a), s2(a), s3(b);
  std::vector<SimulatedView> v1, v2, v3;
  s1.Simulate(motion.poses[0], 3, &v1);
  s2.Simulate(motion.poses[0], 3, &v2);
  s3.Simulate(motion.poses[0], 3, &v3);
  for (int c = 0; c < 2; ++c) {
    EXPECT_TRUE(std::equal(v1[c].depth.data(), v1[c].depth.data() + v1[c].depth.size(),
                           v2[c].depth.data()));
    int differ = 0;
    for (size_t i = 0; i < v1[c].depth.size(); ++i)
      differ += v1[c].depth.data()[i] != v3[c].depth.data()[i];
    EXPECT_GT(differ, 10000);
    // With interference on, part of each camera's view is lit by the other projector.
    int other = 0;
    for (size_t i = 0; i < v1[c].other_lit.size(); ++i) other += v1[c].other_lit.data()[i];
    EXPECT_GT(other, 10000);
  }
}

// Views reused from frame to frame (only the body's old rectangle is restored) equal fresh ones.
TEST(SimulatorTest, ReusedViewsEqualFreshViews) {
  const Motion motion = TestMotion(5);
  const CameraRig rig = TwoKinectRig();
  std::shared_ptr<const FrameSimulator::Shared> shared;
  ASSERT_TRUE(FrameSimulator::MakeShared(Subject(), rig, {motion.poses[0].head<3>()}, FastOptions(),
                                         &shared)
                  .ok());
  FrameSimulator reused(shared), fresh(shared);
  std::vector<SimulatedView> a, b;
  BodyPose moved = motion.poses[4];
  moved[0] += 0.7;  // far from where it was: every old body pixel must be restored
  reused.Simulate(motion.poses[0], 0, &a);
  reused.Simulate(moved, 1, &a);
  fresh.Simulate(moved, 1, &b);
  for (int c = 0; c < 2; ++c) {
    const auto same = [](const auto& x, const auto& y) {
      return x.size() == y.size() && std::equal(x.data(), x.data() + x.size(), y.data());
    };
    EXPECT_TRUE(same(a[c].maps.depth, b[c].maps.depth));
    EXPECT_TRUE(same(a[c].maps.silhouette, b[c].maps.silhouette));
    EXPECT_TRUE(same(a[c].maps.mesh, b[c].maps.mesh));
    EXPECT_TRUE(same(a[c].maps.triangle, b[c].maps.triangle));
    EXPECT_TRUE(same(a[c].depth, b[c].depth));
    int color_differ = 0;
    for (size_t i = 0; i < a[c].color.size(); ++i) {
      const Rgb8 p = a[c].color.data()[i], q = b[c].color.data()[i];
      color_differ += p.r != q.r || p.g != q.g || p.b != q.b;
    }
    EXPECT_EQ(color_differ, 0);
  }
}

// A colour camera with its own intrinsics and pose is rendered from there.
TEST(SimulatorTest, UnregisteredColourIsRenderedFromTheColourCamera) {
  CameraRig rig = TwoKinectRig();
  RigCamera& cam = rig.cameras[0];
  cam.color_registered = false;
  cam.color = CameraIntrinsics::KinectV1().Scaled(0.5);
  cam.depth_from_color = Eigen::Isometry3d(Eigen::Translation3d(-0.025, 0, 0));
  rig.cameras[1].has_color = false;
  const Motion motion = TestMotion(1);
  std::shared_ptr<const FrameSimulator::Shared> shared;
  ASSERT_TRUE(FrameSimulator::MakeShared(Subject(), rig, {motion.poses[0].head<3>()}, FastOptions(),
                                         &shared)
                  .ok());
  FrameSimulator simulator(shared);
  std::vector<SimulatedView> views;
  simulator.Simulate(motion.poses[0], 0, &views);
  ASSERT_EQ(views[0].color.width(), 320);
  ASSERT_EQ(views[0].color.height(), 240);
  EXPECT_TRUE(views[1].color.empty());
  // The pelvis projects into the colour camera where the body's colour (trousers: blue) is.
  const Eigen::Isometry3d world_from_color = cam.camera.world_from_camera * cam.depth_from_color;
  Eigen::Vector2d uv;
  PosedSkeleton posed;
  posed.Compute(Subject().skeleton, motion.poses[0]);
  const Eigen::Vector3d hip =
      posed.SitePosition(Subject().skeleton.sites()[Subject().skeleton.SiteIndex("left_hip")]);
  ASSERT_TRUE(cam.color.Project(world_from_color.inverse() * hip, &uv));
  const Rgb8 c =
      views[0].color(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
  EXPECT_GT(c.b, c.r) << "trousers at the hip";
  // The same frame written: colour images of the colour camera's size.
  const std::string dir = testing::MakeTempDir("synth_color") + "/seq";
  ASSERT_TRUE(SimulateSequence(Subject(), motion, rig, FastOptions(), dir).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());
  ColorImage color;
  ASSERT_TRUE(reader.ReadColor(0, 0, &color).ok());
  EXPECT_EQ(color.width(), 320);
  EXPECT_FALSE(reader.ReadColor(1, 0, &color).ok());
}

TEST(SimulatorTest, BadInputIsAnErrorAndLeavesNothing) {
  const std::string root = testing::MakeTempDir("synth_bad");
  const Motion motion = TestMotion(3);
  SimulatorOptions options = FastOptions();
  options.frames = 10;
  Status status = SimulateSequence(Subject(), motion, TwoKinectRig(), options, root + "/seq");
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("only 3"), std::string::npos) << status.message();
  options = FastOptions();
  options.start = 5;
  EXPECT_FALSE(SimulateSequence(Subject(), motion, TwoKinectRig(), options, root + "/seq").ok());
  // A folder that is not a sequence is never replaced.
  fs::create_directories(root + "/other");
  std::ofstream(root + "/other/notes.txt") << "keep";
  status = SimulateSequence(Subject(), motion, TwoKinectRig(), FastOptions(), root + "/other");
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("refusing to replace"), std::string::npos) << status.message();
  Motion bad = motion;
  bad.poses[1][7] = std::nan("");
  EXPECT_FALSE(SimulateSequence(Subject(), bad, TwoKinectRig(), FastOptions(), root + "/seq").ok());
  int entries = 0;
  for (const auto& e : fs::directory_iterator(root)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1) << "only other/ is there";
  EXPECT_TRUE(fs::exists(root + "/other/notes.txt"));
  // A sequence of mocap-synth's is replaced whole; once a user added a file it is not.
  ASSERT_TRUE(
      SimulateSequence(Subject(), motion, TwoKinectRig(), FastOptions(), root + "/seq").ok());
  options = FastOptions();
  options.frames = 2;
  ASSERT_TRUE(SimulateSequence(Subject(), motion, TwoKinectRig(), options, root + "/seq").ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(root + "/seq").ok());
  EXPECT_EQ(reader.num_frames(0), 2);
  std::ofstream(root + "/seq/README") << "mine";
  EXPECT_FALSE(SimulateSequence(Subject(), motion, TwoKinectRig(), options, root + "/seq").ok());
  EXPECT_TRUE(fs::exists(root + "/seq/README"));
}

}  // namespace
}  // namespace mocap
