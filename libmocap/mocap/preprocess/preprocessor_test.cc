#include "mocap/preprocess/preprocessor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/preprocess/background_model.h"
#include "mocap/preprocess/floor_plane.h"
#include "mocap/preprocess/temporal_filter.h"

namespace mocap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// What a pixel sees in the synthetic scene.
enum Hit : uint8_t { kNothing = 0, kFloor, kBackWall, kSideWall, kPerson, kOther, kCube };

struct Cylinder {
  double x = 0.0, z = 0.0, radius = 0.2, height = 1.7;
};

struct Box {
  Eigen::Vector3d min, max;
};

// A room seen by one camera: floor y = 0, walls, a vertical cylinder "person", optionally a
// second cylinder and a small floating cube. Rendered analytically by ray casting.
struct Scene {
  bool walls = true;
  Cylinder person;
  bool has_other = false;
  Cylinder other;
  bool has_cube = false;
  Box cube;
};

Camera TestCamera() {
  Camera camera;
  camera.name = "test";
  camera.intrinsics = CameraIntrinsics::KinectV1().Scaled(0.5);  // 320 x 240, f = 290
  const double tilt = 10.0 * M_PI / 180.0;                       // looking down a little
  Eigen::Matrix3d rotation;
  rotation.col(0) = Eigen::Vector3d(1, 0, 0);
  rotation.col(1) = Eigen::Vector3d(0, -std::cos(tilt), std::sin(tilt));
  rotation.col(2) = Eigen::Vector3d(0, -std::sin(tilt), -std::cos(tilt));
  camera.world_from_camera.linear() = rotation;
  camera.world_from_camera.translation() = Eigen::Vector3d(0.0, 1.0, 2.5);
  return camera;
}

double HitCylinder(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double ox = o.x() - c.x, oz = o.z() - c.z;
  const double a = d.x() * d.x() + d.z() * d.z();
  const double b = 2 * (ox * d.x() + oz * d.z());
  const double k = ox * ox + oz * oz - c.radius * c.radius;
  const double disc = b * b - 4 * a * k;
  if (disc < 0 || a == 0) return kInf;
  const double t = (-b - std::sqrt(disc)) / (2 * a);
  const double y = o.y() + t * d.y();
  return (t > 0 && y >= 0 && y <= c.height) ? t : kInf;
}

double HitBox(const Box& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t0 = 0, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    const double a = (box.min(i) - o(i)) / d(i), b = (box.max(i) - o(i)) / d(i);
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  return t0 <= t1 ? t0 : kInf;
}

// Renders depth (mm, with Kinect-like noise of `noise_scale` times the axial sigma) and the label
// of what each pixel sees.
void Render(const Scene& scene, const Camera& camera, double noise_scale, std::mt19937* rng,
            DepthImage* depth, LabelImage* hits) {
  const CameraIntrinsics& k = camera.intrinsics;
  depth->Resize(k.width, k.height, 0);
  hits->Resize(k.width, k.height, kNothing);
  const Eigen::Vector3d o = camera.world_from_camera.translation();
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      // Camera-z of the ray direction is 1, so the ray parameter is the depth.
      const Eigen::Vector3d d =
          camera.world_from_camera.linear() * k.Unproject(Eigen::Vector2d(x, y), 1.0);
      double best = kInf;
      Hit hit = kNothing;
      auto consider = [&](double t, Hit h) {
        if (t > 0 && t < best) {
          best = t;
          hit = h;
        }
      };
      if (d.y() < 0) consider(-o.y() / d.y(), kFloor);
      if (scene.walls) {
        if (d.z() < 0) consider((-1.5 - o.z()) / d.z(), kBackWall);
        if (d.x() < 0) consider((-2.0 - o.x()) / d.x(), kSideWall);
      }
      consider(HitCylinder(scene.person, o, d), kPerson);
      if (scene.has_other) consider(HitCylinder(scene.other, o, d), kOther);
      if (scene.has_cube) consider(HitBox(scene.cube, o, d), kCube);
      if (hit == kNothing) continue;
      const double z = best + noise_scale * KinectAxialNoiseSigma(best) * normal(*rng);
      const double mm = std::round(1000.0 * z);
      if (mm < 1 || mm > 65535) continue;
      (*depth)(x, y) = static_cast<uint16_t>(mm);
      (*hits)(x, y) = hit;
    }
  }
}

// IoU of the foreground against the pixels that see `label` (with depth).
double IoU(const LabelImage& foreground, const LabelImage& hits, Hit label) {
  int intersection = 0, uni = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    const bool a = foreground.data()[i] != 0;
    const bool b = hits.data()[i] == label;
    intersection += a && b;
    uni += a || b;
  }
  return uni ? static_cast<double>(intersection) / uni : 0.0;
}

int CountForegroundOn(const LabelImage& foreground, const LabelImage& hits, Hit label) {
  int count = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    count += foreground.data()[i] != 0 && hits.data()[i] == label;
  }
  return count;
}

// Learns the background over frames in which the person walks across the room.
FloatImage LearnBackground(const Scene& base, const Camera& camera, std::mt19937* rng) {
  BackgroundModel model;
  Scene scene = base;
  DepthImage depth;
  LabelImage hits;
  for (int k = 0; k < 24; ++k) {
    scene.person.x = -1.2 + 2.4 * k / 23.0;
    Render(scene, camera, 1.0, rng, &depth, &hits);
    EXPECT_TRUE(model.AddFrame(depth).ok());
  }
  FloatImage background;
  model.Build(&background);
  return background;
}

TEST(PreprocessorTest, ForegroundRecoversTheMovingPerson) {
  std::mt19937 rng(7);
  const Camera camera = TestCamera();
  Scene scene;
  const FloatImage background = LearnBackground(scene, camera, &rng);
  Preprocessor preprocessor(camera);  // floor fitted to the background (no extrinsics used)
  ASSERT_TRUE(preprocessor.SetBackground(background).ok());
  ASSERT_TRUE(preprocessor.has_floor_plane());

  PreprocessedFrame frame;
  DepthImage depth;
  LabelImage hits;
  for (int k = 0; k < 8; ++k) {
    scene.person.x = -0.3 + 0.04 * k;
    scene.person.z = 0.1 * std::sin(k);
    Render(scene, camera, 1.0, &rng, &depth, &hits);
    ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
    const double iou = IoU(frame.foreground, hits, kPerson);
    EXPECT_GT(iou, 0.9) << "frame " << k;
    const int person_pixels = CountForegroundOn(hits, hits, kPerson);
    ASSERT_GT(person_pixels, 3000);
    for (Hit h : {kFloor, kBackWall, kSideWall}) {
      EXPECT_LE(CountForegroundOn(frame.foreground, hits, h), person_pixels / 200)
          << "frame " << k << " surface " << static_cast<int>(h);
    }
    EXPECT_EQ(frame.num_kept_components, 1);
    // Points and normals come with the mask.
    EXPECT_EQ(frame.points.size(), frame.point_normals.size());
    EXPECT_GT(frame.points.size(), 0.9 * frame.num_foreground);
  }
}

// With point_stride 2 the points and normals are exactly those of the full computation at
// the pixels whose x and y are even, and nothing else.
TEST(PreprocessorTest, PointStrideKeepsTheFullNormalsOnItsGrid) {
  std::mt19937 rng(17);
  const Camera camera = TestCamera();
  Scene scene;
  scene.walls = false;
  DepthImage depth;
  LabelImage hits;
  Render(scene, camera, 1.0, &rng, &depth, &hits);
  PreprocessOptions options;
  options.temporal_denoise = false;
  Preprocessor full(camera, options);
  PreprocessedFrame all, grid;
  ASSERT_TRUE(full.Process(depth, &all).ok());
  const int width = camera.intrinsics.width;
  // Stride 2 smooths on its own grid; stride 4 (the tracker's) with normal_radius 2 on the grid
  // of 2, where the normals read.
  for (int stride : {2, 4}) {
    SCOPED_TRACE("stride " + std::to_string(stride));
    options.point_stride = stride;
    Preprocessor strided(camera, options);
    ASSERT_TRUE(strided.Process(depth, &grid).ok());
    std::vector<int> expected;
    for (size_t i = 0; i < all.point_pixels.size(); ++i) {
      const int pixel = all.point_pixels[i];
      if ((pixel % width) % stride == 0 && (pixel / width) % stride == 0)
        expected.push_back(static_cast<int>(i));
    }
    ASSERT_GT(expected.size(), 2000u / (stride * stride));
    ASSERT_EQ(grid.point_pixels.size(), expected.size());
    for (size_t k = 0; k < expected.size(); ++k) {
      const int i = expected[k];
      ASSERT_EQ(grid.point_pixels[k], all.point_pixels[i]);
      EXPECT_EQ(grid.points[k], all.points[i]);
      EXPECT_EQ(grid.point_normals[k], all.point_normals[i]);
    }
    EXPECT_TRUE(std::equal(grid.foreground.data(), grid.foreground.data() + grid.foreground.size(),
                           all.foreground.data()));
  }
}

// The corners of a world box in the camera frame.
Eigen::Matrix3Xd CornersInCamera(const Camera& camera, const Eigen::AlignedBox3d& world) {
  Eigen::Matrix3Xd corners(3, 8);
  for (int corner = 0; corner < 8; ++corner) {
    corners.col(corner) = camera.camera_from_world() *
                          world.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner));
  }
  return corners;
}

TEST(PreprocessorTest, PixelBoundsOfPointsCoverWhatTheMarginReaches) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Camera camera = TestCamera();
  for (const bool distorted : {false, true}) {
    SCOPED_TRACE(distorted ? "distorted" : "pinhole");
    if (distorted) camera.intrinsics.distortion = {-0.2, 0.05, 0.001, -0.001, 0.0};
    const CameraIntrinsics& k = camera.intrinsics;
    Eigen::Matrix3Xd points(3, 50);
    for (int i = 0; i < points.cols(); ++i) {
      points.col(i) =
          Eigen::Vector3d(0.3 * unit(rng) - 0.1, 0.5 * unit(rng), 2.3 + 0.3 * unit(rng));
    }
    const double margin = 0.2;
    const Eigen::AlignedBox2i pixels = PixelBoundsOfPoints(k, points, margin);
    ASSERT_FALSE(pixels.isEmpty());
    Eigen::AlignedBox2d seen;
    for (int i = 0; i < 5000; ++i) {
      Eigen::Vector3d d(unit(rng), unit(rng), unit(rng));
      d *= margin * std::pow(std::abs(unit(rng)), 0.2) / d.norm();  // mostly near the margin
      Eigen::Vector2d pixel;
      ASSERT_TRUE(k.Project(points.col(i % points.cols()) + d, &pixel));
      seen.extend(pixel);
      EXPECT_TRUE(pixels.contains(pixel.array().round().cast<int>().matrix()))
          << pixel.transpose() << " not in " << pixels.min().transpose() << " - "
          << pixels.max().transpose();
    }
    // Without a margin: the pixels of the points themselves, the extreme ones included.
    const Eigen::AlignedBox2i own = PixelBoundsOfPoints(k, points, 0.0);
    Eigen::AlignedBox2i expected_own;
    for (int i = 0; i < points.cols(); ++i) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(k.Project(points.col(i), &pixel));
      const Eigen::Vector2i rounded = (pixel.array() + 0.5).floor().cast<int>();
      EXPECT_TRUE(own.contains(rounded)) << rounded.transpose();
      expected_own.extend(rounded);
    }
    if (!distorted) {
      EXPECT_TRUE(own.isApprox(expected_own));
    }
    // Not much larger than what the margin reaches.
    EXPECT_GT(pixels.min().x(), seen.min().x() - 0.1 * k.width);
    EXPECT_LT(pixels.max().y(), seen.max().y() + 0.1 * k.height);
    const Eigen::AlignedBox2i image(Eigen::Vector2i(0, 0),
                                    Eigen::Vector2i(k.width - 1, k.height - 1));
    // Within the margin of the camera plane: the whole image; beside the view or no points:
    // nothing.
    const Eigen::Matrix3Xd near = Eigen::Vector3d(0.0, 0.0, 0.25);
    EXPECT_TRUE(PixelBoundsOfPoints(k, near, margin).isApprox(image));
    const Eigen::Matrix3Xd beside = Eigen::Vector3d(5.0, 0.0, 2.0);
    EXPECT_TRUE(PixelBoundsOfPoints(k, beside, margin).isEmpty());
    EXPECT_TRUE(PixelBoundsOfPoints(k, Eigen::Matrix3Xd(3, 0), margin).isEmpty());
  }
}

// Restricted to the pixels of the person's bounds grown by a margin, the passes give what the
// full pass gives (mask, points, normals; the depth where the region has been all along), over
// frames of temporal filtering; the depth outside is the range-checked measurement, and a later
// larger region restarts the filter there instead of averaging with a stale history.
TEST(PreprocessorTest, RegionOfInterestGivesTheFullPassForAPersonInside) {
  std::mt19937 rng(23);
  const Camera camera = TestCamera();
  Scene scene;
  scene.has_other = true;  // a second figure outside the region
  scene.other = {1.25, -0.5, 0.15, 1.2};
  const FloatImage background = LearnBackground(scene, camera, &rng);
  PreprocessOptions options;
  options.point_stride = 4;
  Preprocessor full(camera, options);
  Preprocessor restricted(camera, options);
  ASSERT_TRUE(full.SetBackground(background).ok());
  ASSERT_TRUE(restricted.SetBackground(background).ok());
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  PreprocessedFrame expected, frame;
  DepthImage depth;
  LabelImage hits;
  Eigen::AlignedBox2i region, always;
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    scene.person.x = -0.3 + 0.04 * k;
    const Cylinder& p = scene.person;
    const double margin = 0.2;
    const Eigen::AlignedBox3d person(Eigen::Vector3d(p.x - p.radius, 0.0, p.z - p.radius),
                                     Eigen::Vector3d(p.x + p.radius, p.height, p.z + p.radius));
    region = PixelBoundsOfPoints(camera.intrinsics, CornersInCamera(camera, person), margin);
    ASSERT_LT(region.sizes().prod(), width * height / 2);
    restricted.SetRegionOfInterest(region);
    // Where the region has been every frame, the filter's history is the full pass's.
    always = k == 0 ? region : always.intersection(region);
    Render(scene, camera, 1.0, &rng, &depth, &hits);
    ASSERT_TRUE(full.Process(depth, &expected).ok());
    ASSERT_TRUE(restricted.Process(depth, &frame).ok());
    ASSERT_GT(IoU(frame.foreground, hits, kPerson), 0.9);
    EXPECT_TRUE(std::equal(frame.foreground.data(),
                           frame.foreground.data() + frame.foreground.size(),
                           expected.foreground.data()));
    EXPECT_EQ(frame.num_valid, expected.num_valid);
    EXPECT_EQ(frame.num_foreground, expected.num_foreground);
    EXPECT_EQ(frame.point_pixels, expected.point_pixels);
    EXPECT_EQ(frame.points, expected.points);
    EXPECT_EQ(frame.point_normals, expected.point_normals);
    int outside_checked = 0;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (always.contains(Eigen::Vector2i(x, y))) {
          ASSERT_EQ(frame.depth(x, y), expected.depth(x, y)) << x << " " << y;
        } else if (!region.contains(Eigen::Vector2i(x, y))) {
          const float z = 0.001f * depth(x, y);
          ASSERT_EQ(frame.depth(x, y), z >= 0.4f && z <= 4.5f ? z : 0.0f) << x << " " << y;
          outside_checked += z > 0.0f;
        }
      }
    }
    EXPECT_GT(outside_checked, width * height / 2);
  }
  // The whole image again: outside the former region the filter starts from this frame's
  // measurement, where the full pass averages with its history.
  restricted.ClearRegionOfInterest();
  Render(scene, camera, 1.0, &rng, &depth, &hits);
  ASSERT_TRUE(full.Process(depth, &expected).ok());
  ASSERT_TRUE(restricted.Process(depth, &frame).ok());
  int averaged = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float z = 0.001f * depth(x, y);
      if (region.contains(Eigen::Vector2i(x, y)) || !(z >= 0.4f && z <= 4.5f)) continue;
      ASSERT_EQ(frame.depth(x, y), z);
      averaged += expected.depth(x, y) != frame.depth(x, y);
    }
  }
  EXPECT_GT(averaged, width * height / 4);
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kOther), 0);
}

TEST(PreprocessorTest, FittedFloorMatchesTheExtrinsics) {
  std::mt19937 rng(8);
  const Camera camera = TestCamera();
  const FloatImage background = LearnBackground(Scene(), camera, &rng);
  Plane fitted;
  int inliers = 0;
  ASSERT_TRUE(
      FitFloorPlane(background, camera.intrinsics, FloorFitOptions(), &fitted, &inliers).ok());
  const Plane truth = FloorPlaneFromExtrinsics(camera.world_from_camera);
  EXPECT_NEAR(truth(3), 1.0, 1e-12);  // the camera is 1 m above the floor
  const double angle =
      std::acos(std::min(1.0, fitted.head<3>().dot(truth.head<3>()))) * 180.0 / M_PI;
  EXPECT_LT(angle, 1.0);
  EXPECT_NEAR(fitted(3), truth(3), 0.01);
  EXPECT_GT(inliers, 100);

  // Only a wall in view: no floor.
  FloatImage wall(camera.intrinsics.width, camera.intrinsics.height, 2.0f);
  EXPECT_FALSE(FitFloorPlane(wall, camera.intrinsics, FloorFitOptions(), &fitted).ok());
}

TEST(PreprocessorTest, FloorRemovalSeparatesThePersonWithoutBackground) {
  std::mt19937 rng(9);
  const Camera camera = TestCamera();
  Scene scene;
  scene.walls = false;  // the far floor is beyond max_depth_m
  DepthImage depth;
  LabelImage hits;
  Render(scene, camera, 1.0, &rng, &depth, &hits);

  for (FloorSource source : {FloorSource::kExtrinsics, FloorSource::kFit}) {
    PreprocessOptions options;
    options.floor = source;
    Preprocessor preprocessor(camera, options);
    PreprocessedFrame frame;
    ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
    EXPECT_TRUE(preprocessor.has_floor_plane());
    EXPECT_GT(IoU(frame.foreground, hits, kPerson), 0.9) << static_cast<int>(source);
    EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kFloor), 0);
  }
  // Without floor removal the floor, joined to the feet, swamps the mask.
  PreprocessOptions options;
  options.floor = FloorSource::kNone;
  Preprocessor preprocessor(camera, options);
  PreprocessedFrame frame;
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  EXPECT_LT(IoU(frame.foreground, hits, kPerson), 0.5);
}

TEST(PreprocessorTest, SmallBlobsAndOtherObjectsAreRemoved) {
  std::mt19937 rng(10);
  const Camera camera = TestCamera();
  Scene scene;
  const FloatImage background = LearnBackground(scene, camera, &rng);
  scene.person.x = 0.0;
  // A small floating cube beside the person and a smaller second "person" far to the side,
  // neither in the background.
  scene.has_cube = true;
  scene.cube = {Eigen::Vector3d(0.45, 1.2, 0.3), Eigen::Vector3d(0.51, 1.26, 0.36)};
  scene.has_other = true;
  scene.other = {1.25, -0.5, 0.15, 1.2};
  DepthImage depth;
  LabelImage hits;
  Render(scene, camera, 1.0, &rng, &depth, &hits);
  ASSERT_GT(CountForegroundOn(hits, hits, kCube), 10);
  ASSERT_GT(CountForegroundOn(hits, hits, kOther), 1000);

  Preprocessor preprocessor(camera);
  ASSERT_TRUE(preprocessor.SetBackground(background).ok());
  PreprocessedFrame frame;
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  EXPECT_GE(frame.num_components, 3);
  EXPECT_GT(IoU(frame.foreground, hits, kPerson), 0.9);
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kCube), 0);
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kOther), 0);

  // With an expected region around the second figure, that one is chosen.
  const Eigen::Vector3d other_centre =
      camera.camera_from_world() * Eigen::Vector3d(1.25, 0.6, -0.5);
  preprocessor.SetExpectedRegion(other_centre, 0.6);
  preprocessor.ResetTemporalFilter();
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  EXPECT_GT(IoU(frame.foreground, hits, kOther), 0.9);
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kPerson), 0);
}

// Without a background a wall is the largest component; the pixels of what moved (a few of the
// person's, as the learned background's foreground gives them) pick the person instead.
TEST(PreprocessorTest, PreferredPixelsPickTheComponentThatHoldsThem) {
  std::mt19937 rng(12);
  const Camera camera = TestCamera();
  Scene scene;
  DepthImage depth;
  LabelImage hits;
  Render(scene, camera, 1.0, &rng, &depth, &hits);
  PreprocessOptions options;
  options.floor = FloorSource::kExtrinsics;
  Preprocessor preprocessor(camera, options);
  PreprocessedFrame frame;
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  ASSERT_EQ(CountForegroundOn(frame.foreground, hits, kPerson), 0);  // the wall won

  // The person's pixels in the top quarter of its rows (the arms and head of a person whose
  // torso the background holds).
  int top = hits.height(), bottom = 0;
  for (int y = 0; y < hits.height(); ++y) {
    for (int x = 0; x < hits.width(); ++x) {
      if (hits(x, y) == kPerson) top = std::min(top, y), bottom = std::max(bottom, y);
    }
  }
  LabelImage moved(hits.width(), hits.height(), 0);
  int num_moved = 0;
  for (int y = top; y <= top + (bottom - top) / 4; ++y) {
    for (int x = 0; x < hits.width(); ++x) {
      if (hits(x, y) == kPerson) moved(x, y) = 1, ++num_moved;
    }
  }
  ASSERT_GT(num_moved, 100);
  preprocessor.SetPreferredPixels(&moved);
  preprocessor.ResetTemporalFilter();
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  EXPECT_GT(IoU(frame.foreground, hits, kPerson), 0.9);
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kBackWall), 0);

  // Fewer preferred pixels than a component needs (25 at 320 x 240): the largest again.
  LabelImage few(hits.width(), hits.height(), 0);
  for (int i = 0, found = 0; i < static_cast<int>(moved.size()) && found < 20; ++i) {
    if (moved.data()[i]) few.data()[i] = 1, ++found;
  }
  preprocessor.SetPreferredPixels(&few);
  preprocessor.ResetTemporalFilter();
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  EXPECT_EQ(CountForegroundOn(frame.foreground, hits, kPerson), 0);
  preprocessor.ClearPreferredPixels();
}

// Angle in degrees between unit vectors.
double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp<double>(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI;
}

double Percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return values[static_cast<size_t>(q * (values.size() - 1))];
}

// Depth (mm) of the plane n . p = offset in the camera frame, and its pixels.
DepthImage PlaneDepth(const CameraIntrinsics& k, const Eigen::Vector3d& n, double offset,
                      double noise_mm, std::mt19937* rng) {
  DepthImage depth(k.width, k.height, 0);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d ray = k.Unproject(Eigen::Vector2d(x, y), 1.0);
      const double z = offset / n.dot(ray);
      if (z <= 0) continue;
      depth(x, y) = static_cast<uint16_t>(std::round(1000.0 * z + noise_mm * normal(*rng)));
    }
  }
  return depth;
}

PreprocessOptions PlainOptions() {
  PreprocessOptions options;
  options.floor = FloorSource::kNone;
  options.temporal_denoise = false;
  return options;
}

TEST(PreprocessorTest, PlaneNormalsAreRightWithinTwoDegrees) {
  std::mt19937 rng(11);
  const Camera camera = TestCamera();
  // A plane 2 m away, turned 30 degrees about y and 20 about x; its normal faces the camera.
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(0.52, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1))
          .normalized();
  const Eigen::Vector3f expected = normal.cast<float>();
  for (double noise_mm : {0.0, 1.0}) {
    const DepthImage depth = PlaneDepth(camera.intrinsics, normal,
                                        normal.dot(Eigen::Vector3d(0, 0, 2.0)), noise_mm, &rng);
    Preprocessor preprocessor(camera, PlainOptions());
    PreprocessedFrame frame;
    ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
    ASSERT_GT(frame.points.size(), 0.9 * depth.size());
    std::vector<double> errors;
    for (const Eigen::Vector3f& n : frame.point_normals) errors.push_back(AngleDeg(n, expected));
    EXPECT_LT(Percentile(errors, 0.5), 1.0) << "noise " << noise_mm;
    EXPECT_LT(Percentile(errors, 0.95), 2.0) << "noise " << noise_mm;
    EXPECT_EQ(frame.num_facing_away, 0);
  }
}

TEST(PreprocessorTest, CylinderNormalsPointOutwards) {
  std::mt19937 rng(12);
  const Camera camera = TestCamera();
  Scene scene;
  scene.walls = false;
  DepthImage depth;
  LabelImage hits;
  Render(scene, camera, 0.0, &rng, &depth, &hits);
  PreprocessOptions options = PlainOptions();
  options.floor = FloorSource::kExtrinsics;
  Preprocessor preprocessor(camera, options);
  PreprocessedFrame frame;
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  const Eigen::Isometry3d world_from_camera = camera.world_from_camera;
  std::vector<double> errors;
  for (size_t i = 0; i < frame.points.size(); ++i) {
    const Eigen::Vector3d p = world_from_camera * frame.points[i].cast<double>();
    const Eigen::Vector3d radial =
        Eigen::Vector3d(p.x() - scene.person.x, 0, p.z() - scene.person.z).normalized();
    const Eigen::Vector3f n =
        (world_from_camera.linear() * frame.point_normals[i].cast<double>()).cast<float>();
    errors.push_back(AngleDeg(n, radial.cast<float>()));
  }
  ASSERT_GT(errors.size(), 2000u);
  EXPECT_LT(Percentile(errors, 0.5), 2.0);
}

TEST(PreprocessorTest, DropsPointsFacingAwayFromTheCamera) {
  // A ring of points with outward normals around a centre 2 m in front of the camera. A point
  // faces the camera (origin O) exactly when (p - C) . (O - C) > r^2 (beyond its tangent points).
  const Eigen::Vector3f centre(0.3f, 0.1f, 2.0f);
  const float radius = 0.25f;
  std::vector<Eigen::Vector3f> points, normals;
  std::vector<int32_t> pixels;
  int expected_kept = 0;
  for (int i = 0; i < 360; ++i) {
    const float a = i * static_cast<float>(M_PI) / 180.0f;
    const Eigen::Vector3f n(std::cos(a), 0.3f * std::sin(2 * a), std::sin(a));
    const Eigen::Vector3f unit = n.normalized();
    const Eigen::Vector3f p = centre + radius * unit;
    points.push_back(p);
    normals.push_back(unit);
    pixels.push_back(i);
    expected_kept += (p - centre).dot(-centre) > radius * radius ? 1 : 0;
  }
  const int dropped = DropFacingAway(90.0, &points, &normals, &pixels);
  EXPECT_EQ(static_cast<int>(points.size()), expected_kept);
  EXPECT_EQ(dropped, 360 - expected_kept);
  EXPECT_GT(dropped, 180);  // seen from outside, less than half the ring faces the camera
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_GE(-normals[i].dot(points[i]), 0.0f);
    // The three arrays stay aligned: the point is the one its pixel index was made with.
    EXPECT_LT((points[i] - (centre + radius * normals[i])).norm(), 1e-5);
    const float a = pixels[i] * static_cast<float>(M_PI) / 180.0f;
    EXPECT_NEAR(
        normals[i].x() * Eigen::Vector3f(std::cos(a), 0.3f * std::sin(2 * a), std::sin(a)).norm(),
        std::cos(a), 1e-5);
  }
}

TEST(PreprocessorTest, NormalAngleLimitDropsGrazingSurfaces) {
  std::mt19937 rng(13);
  const Camera camera = TestCamera();
  const CameraIntrinsics& k = camera.intrinsics;
  PreprocessOptions options = PlainOptions();
  options.max_normal_angle_deg = 60.0;
  // A plane through (0, 0, 2) turned 55 degrees about y: across the image the angle between its
  // normal and the direction to the camera runs from ~26 to ~84 degrees.
  const double a = 55.0 * M_PI / 180.0;
  const Eigen::Vector3d normal(std::sin(a), 0, -std::cos(a));
  const DepthImage depth = PlaneDepth(k, normal, normal.dot(Eigen::Vector3d(0, 0, 2.0)), 0.0, &rng);
  Preprocessor preprocessor(camera, options);
  PreprocessedFrame frame;
  ASSERT_TRUE(preprocessor.Process(depth, &frame).ok());
  ASSERT_GT(frame.num_foreground, 1000);
  std::vector<uint8_t> kept(depth.size(), 0);
  for (int32_t pixel : frame.point_pixels) kept[pixel] = 1;
  int below = 0, above = 0;
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      if (depth(x, y) == 0) continue;
      const Eigen::Vector3d to_camera = -k.Unproject(Eigen::Vector2d(x, y), 1.0).normalized();
      const double angle = std::acos(normal.dot(to_camera)) * 180.0 / M_PI;
      const bool is_kept = kept[y * k.width + x] != 0;
      if (angle < 57.0 && x > 2 && y > 2 && x < k.width - 3 && y < k.height - 3) {
        ++below;
        EXPECT_TRUE(is_kept) << x << "," << y << " at " << angle << " degrees";
      } else if (angle > 63.0) {
        ++above;
        EXPECT_FALSE(is_kept) << x << "," << y << " at " << angle << " degrees";
      }
    }
  }
  EXPECT_GT(below, 5000);
  EXPECT_GT(above, 5000);
  EXPECT_GT(frame.num_facing_away, 5000);
}

TEST(TemporalFilterTest, ReducesNoiseOnAStaticPlane) {
  std::mt19937 rng(14);
  std::normal_distribution<double> noise(0.0, 0.005);
  TemporalFilter filter;
  FloatImage depth(160, 120), filtered;
  double raw_sq = 0, filtered_sq = 0;
  for (int k = 0; k < 12; ++k) {
    for (size_t i = 0; i < depth.size(); ++i) depth.data()[i] = 2.0f + noise(rng);
    filter.Apply(depth, &filtered);
    if (k == 11) {
      for (size_t i = 0; i < depth.size(); ++i) {
        raw_sq += std::pow(depth.data()[i] - 2.0, 2);
        filtered_sq += std::pow(filtered.data()[i] - 2.0, 2);
      }
    }
  }
  const double raw_std = std::sqrt(raw_sq / depth.size());
  const double filtered_std = std::sqrt(filtered_sq / depth.size());
  EXPECT_NEAR(raw_std, 0.005, 0.0003);
  EXPECT_LT(filtered_std, 0.5 * raw_std);  // ~ 1 / sqrt(8) with 8 frames
}

TEST(TemporalFilterTest, KeepsAMovingEdgeSharp) {
  std::mt19937 rng(15);
  const double sigma = 0.003;
  std::normal_distribution<double> noise(0.0, sigma);
  TemporalFilter filter;
  FloatImage depth(160, 120), filtered;
  auto truth = [](int x, int k) { return x < 40 + 5 * k ? 1.5 : 3.0; };
  for (int k = 0; k < 10; ++k) {
    for (int y = 0; y < depth.height(); ++y) {
      for (int x = 0; x < depth.width(); ++x) depth(x, y) = truth(x, k) + noise(rng);
    }
    depth(5, 5) = 0.0f;  // a hole stays a hole
    filter.Apply(depth, &filtered);
    int smeared = 0;
    for (int y = 0; y < depth.height(); ++y) {
      for (int x = 0; x < depth.width(); ++x) {
        if (x == 5 && y == 5) continue;
        smeared += std::abs(filtered(x, y) - truth(x, k)) > 6 * sigma;
      }
    }
    EXPECT_EQ(smeared, 0) << "frame " << k;
    EXPECT_EQ(filtered(5, 5), 0.0f);
  }
  // The far side, static for all ten frames, did get smoother.
  double sq = 0;
  int n = 0;
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 120; x < depth.width(); ++x, ++n) sq += std::pow(filtered(x, y) - 3.0, 2);
  }
  EXPECT_LT(std::sqrt(sq / n), 0.5 * sigma);
}

TEST(BackgroundModelTest, FarthestStableDepth) {
  BackgroundModelOptions options;
  options.min_support = 3;
  BackgroundModel model(options);
  // Pixel 0: 2.0 m in five frames, 3.0 m in three, 4.0 m once (an outlier) -> 3.0.
  // Pixel 1: 3.0 m only twice, otherwise 2.0 -> 2.0. Pixel 2: never measured -> 0.
  // Pixel 3: 1.0 in two frames only (fewer than the support) -> 0.
  const uint16_t p0[] = {2000, 3000, 2000, 4000, 3001, 2000, 2000, 2999, 2000};
  const uint16_t p1[] = {2000, 3000, 2000, 2000, 3000, 2000, 2000, 2000, 2000};
  for (int f = 0; f < 9; ++f) {
    DepthImage depth(4, 1, 0);
    depth(0, 0) = p0[f];
    depth(1, 0) = p1[f];
    depth(3, 0) = f < 2 ? 1000 : 0;
    ASSERT_TRUE(model.AddFrame(depth).ok());
  }
  FloatImage background;
  model.Build(&background);
  EXPECT_NEAR(background(0, 0), 3.0, 0.001);
  EXPECT_NEAR(background(1, 0), 2.0, 0.001);
  EXPECT_EQ(background(2, 0), 0.0f);
  EXPECT_EQ(background(3, 0), 0.0f);
  EXPECT_FALSE(model.AddFrame(DepthImage(3, 1, 0)).ok());
  EXPECT_EQ(model.num_frames(), 9);

  BackgroundModelOptions few;
  few.max_frames = 2;
  BackgroundModel small(few);
  for (int f = 0; f < 4; ++f) ASSERT_TRUE(small.AddFrame(DepthImage(2, 2, 1000 + f)).ok());
  EXPECT_EQ(small.num_frames(), 2);
  small.Build(&background);
  EXPECT_NEAR(background(0, 0), 1.0005, 0.001);  // support capped at 2 frames: their mean
}

TEST(PreprocessorTest, RejectsImagesOfTheWrongSize) {
  const Camera camera = TestCamera();
  Preprocessor preprocessor(camera, PlainOptions());
  PreprocessedFrame frame;
  const Status status = preprocessor.Process(DepthImage(10, 10, 1000), &frame);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("10x10"), std::string::npos) << status.message();
  EXPECT_FALSE(preprocessor.SetBackground(FloatImage(10, 10, 1.0f)).ok());
  PreprocessOptions bad;
  bad.max_depth_m = 0.1;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace mocap
