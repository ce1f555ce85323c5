#include "mocap/calibration/icp.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "mocap/core/camera.h"
#include "mocap/core/rotation.h"
#include "mocap/io/rig_io.h"

namespace mocap {
namespace {

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return VectorFromRotation(a.transpose() * b).norm() * 180.0 / M_PI;
}

struct Cloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

// Uniform samples on a rectangle corner + s u + t v, s, t in [0, 1].
void SampleRectangle(const Eigen::Vector3d& corner, const Eigen::Vector3d& u,
                     const Eigen::Vector3d& v, double density, std::mt19937* rng, Cloud* cloud) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = static_cast<int>(density * u.cross(v).norm());
  const Eigen::Vector3d normal = u.cross(v).normalized();
  for (int i = 0; i < n; ++i) {
    cloud->points.push_back(corner + unit(*rng) * u + unit(*rng) * v);
    cloud->normals.push_back(normal);
  }
}

void SampleBox(const Eigen::Vector3d& centre, const Eigen::Vector3d& size, double density,
               std::mt19937* rng, Cloud* cloud) {
  const Eigen::Vector3d h = size / 2;
  const Eigen::Vector3d x(size.x(), 0, 0), y(0, size.y(), 0), z(0, 0, size.z());
  const Eigen::Vector3d lo = centre - h, hi = centre + h;
  SampleRectangle(lo, y, x, density, rng, cloud);    // -z face (normal -z)
  SampleRectangle(hi, -x, -y, density, rng, cloud);  // +z
  SampleRectangle(lo, z, y, density, rng, cloud);    // -x
  SampleRectangle(hi, -y, -z, density, rng, cloud);  // +x
  SampleRectangle(lo, x, z, density, rng, cloud);    // -y
  SampleRectangle(hi, -z, -x, density, rng, cloud);  // +y
}

// A vertical cylinder (no caps) standing on the floor.
void SampleCylinder(const Eigen::Vector3d& base, double radius, double height, double density,
                    std::mt19937* rng, Cloud* cloud) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = static_cast<int>(density * 2 * M_PI * radius * height);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * unit(*rng);
    const Eigen::Vector3d d(std::cos(a), 0.0, std::sin(a));
    cloud->points.push_back(base + radius * d + Eigen::Vector3d(0, height * unit(*rng), 0));
    cloud->normals.push_back(d);
  }
}

void SampleSphere(const Eigen::Vector3d& centre, double radius, double density, std::mt19937* rng,
                  Cloud* cloud) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int n = static_cast<int>(density * 4 * M_PI * radius * radius);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(gauss(*rng), gauss(*rng), gauss(*rng)).normalized();
    cloud->points.push_back(centre + radius * d);
    cloud->normals.push_back(d);
  }
}

// A room corner (floor, back and side wall) with a person-sized box and a head-sized sphere at
// `person`, sampled afresh with the given seed.
Cloud SampleScene(const Eigen::Vector3d& person, uint32_t seed) {
  std::mt19937 rng(seed);
  Cloud cloud;
  const double density = 1500.0;  // points per square metre
  SampleRectangle(Eigen::Vector3d(-2, 0, 2.5), Eigen::Vector3d(4, 0, 0), Eigen::Vector3d(0, 0, -4),
                  density, &rng, &cloud);  // floor, normal +y
  SampleRectangle(Eigen::Vector3d(-2, 0, -1.5), Eigen::Vector3d(4, 0, 0),
                  Eigen::Vector3d(0, 2.5, 0), density, &rng, &cloud);  // back wall, normal +z
  // Furniture: a pillar and a cabinet turned 30 degrees, both seen by both cameras, so that the
  // overlap pins the transform along the walls too.
  SampleCylinder(Eigen::Vector3d(0.9, 0, -0.9), 0.25, 2.0, density, &rng, &cloud);
  {
    Cloud cabinet;
    SampleBox(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.8, 1.2, 0.4), density, &rng, &cabinet);
    const Eigen::AngleAxisd turn(M_PI / 6, Eigen::Vector3d::UnitY());
    for (size_t i = 0; i < cabinet.points.size(); ++i) {
      cloud.points.push_back(turn * cabinet.points[i] + Eigen::Vector3d(-1.0, 0.6, -1.0));
      cloud.normals.push_back(turn * cabinet.normals[i]);
    }
  }
  SampleBox(person + Eigen::Vector3d(0, 1.0, 0), Eigen::Vector3d(0.4, 0.6, 0.25), 4 * density, &rng,
            &cloud);
  SampleBox(person + Eigen::Vector3d(0.1, 0.35, 0), Eigen::Vector3d(0.14, 0.7, 0.14), 4 * density,
            &rng, &cloud);  // a leg
  SampleSphere(person + Eigen::Vector3d(0, 1.55, 0), 0.11, 4 * density, &rng, &cloud);
  return cloud;
}

// What a camera sees of the scene, in its own frame: in its image and facing it (no occlusion),
// optionally only points with world x below `max_world_x`, with 1.5 mm noise on the points.
void View(const Cloud& scene, const Camera& camera, double max_world_x, uint32_t seed,
          Eigen::Matrix3Xd* points, Eigen::Matrix3Xd* normals) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0015);
  const Eigen::Isometry3d camera_from_world = camera.camera_from_world();
  const Eigen::Vector3d centre = camera.world_from_camera.translation();
  std::vector<int> kept;
  for (size_t i = 0; i < scene.points.size(); ++i) {
    const Eigen::Vector3d& p = scene.points[i];
    Eigen::Vector2d pixel;
    if (p.x() > max_world_x || scene.normals[i].dot(centre - p) <= 0.0) continue;
    if (!camera.intrinsics.Project(camera_from_world * p, &pixel)) continue;
    if (pixel.x() < 0 || pixel.y() < 0 || pixel.x() > camera.intrinsics.width - 1 ||
        pixel.y() > camera.intrinsics.height - 1) {
      continue;
    }
    kept.push_back(static_cast<int>(i));
  }
  points->resize(3, kept.size());
  normals->resize(3, kept.size());
  for (size_t k = 0; k < kept.size(); ++k) {
    points->col(k) = camera_from_world * scene.points[kept[k]] +
                     Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    normals->col(k) = camera_from_world.linear() * scene.normals[kept[k]];
  }
}

struct TwoCameras {
  Camera a, b;
  Eigen::Isometry3d b_from_a;
};

TwoCameras MakeCameras() {
  TwoCameras cams;
  const CameraRig rig = TwoKinectRig();
  cams.a.intrinsics = CameraIntrinsics::KinectV1();
  cams.b.intrinsics = CameraIntrinsics::KinectV1();
  cams.a.world_from_camera =
      MakeLookAtCamera(Eigen::Vector3d(1.768, 1.0, 1.768), Eigen::Vector3d(0, 1.0, 0));
  cams.b.world_from_camera =
      MakeLookAtCamera(Eigen::Vector3d(-1.768, 1.0, 1.768), Eigen::Vector3d(0, 1.0, 0));
  cams.b_from_a = cams.b.camera_from_world() * cams.a.world_from_camera;
  return cams;
}

Eigen::Isometry3d Perturb(const Eigen::Isometry3d& truth, double degrees, double metres) {
  Eigen::Isometry3d off = Eigen::Isometry3d::Identity();
  off.linear() =
      RotationFromVector(Eigen::Vector3d(1, -2, 1.5).normalized() * degrees * M_PI / 180);
  off.translation() = Eigen::Vector3d(-1, 1, 2).normalized() * metres;
  return off * truth;
}

IcpFrame MakeFrame(const TwoCameras& cams, const Eigen::Vector3d& person, double max_target_x,
                   uint32_t seed) {
  IcpFrame frame;
  // The two cameras sample the surfaces independently: no point is seen twice exactly.
  View(SampleScene(person, seed), cams.a, 1e9, seed + 1, &frame.source_points,
       &frame.source_normals);
  View(SampleScene(person, seed + 2), cams.b, max_target_x, seed + 3, &frame.target_points,
       &frame.target_normals);
  return frame;
}

TEST(AlignPointToPlane, ConvergesFromThreeDegreesAndFiveCentimetres) {
  const TwoCameras cams = MakeCameras();
  const std::vector<IcpFrame> frames = {MakeFrame(cams, Eigen::Vector3d(0, 0, 0), 1e9, 10)};
  Eigen::Isometry3d estimate = Perturb(cams.b_from_a, 3.0, 0.05);
  IcpOptions options;
  options.trim_fraction = 1.0;
  options.max_distance_m = 0.1;
  IcpSummary summary;
  const Status status = AlignPointToPlane(frames, options, &estimate, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  const double angle = AngleDeg(estimate.linear(), cams.b_from_a.linear());
  const double offset = (estimate.translation() - cams.b_from_a.translation()).norm();
  std::printf("one frame: %.4f deg, %.2f mm; %s\n", angle, 1000 * offset,
              summary.BriefReport().c_str());
  EXPECT_LT(angle, 0.2);
  EXPECT_LT(offset, 0.003);
  EXPECT_TRUE(summary.converged);
  EXPECT_LT(summary.rmse_after_m, summary.rmse_before_m);
  EXPECT_LT(summary.rmse_after_m, 0.003);  // the 1.5 mm sensor noise, about
}

TEST(AlignPointToPlane, TrimmedToleratesFortyPercentNonOverlapOverSeveralFrames) {
  const TwoCameras cams = MakeCameras();
  // The target camera sees nothing beyond world x = cut, chosen so that 40 % of the source points
  // have no counterpart; the person stands elsewhere in each frame.
  std::vector<IcpFrame> full = {MakeFrame(cams, Eigen::Vector3d(0, 0, 0), 1e9, 20),
                                MakeFrame(cams, Eigen::Vector3d(-0.5, 0, 0.4), 1e9, 30)};
  std::vector<double> xs;
  for (const IcpFrame& frame : full) {
    for (int i = 0; i < frame.source_points.cols(); ++i) {
      xs.push_back((cams.a.world_from_camera * frame.source_points.col(i).eval()).x());
    }
  }
  std::nth_element(xs.begin(), xs.begin() + xs.size() * 6 / 10, xs.end());
  const double cut = xs[xs.size() * 6 / 10];
  const std::vector<IcpFrame> frames = {MakeFrame(cams, Eigen::Vector3d(0, 0, 0), cut, 20),
                                        MakeFrame(cams, Eigen::Vector3d(-0.5, 0, 0.4), cut, 30)};
  // The share of source points that truly have a counterpart: correspondences within 3 cm at the
  // true transform (one step from there moves it by nothing); 3 cm is twice the sample spacing.
  IcpOptions probe;
  probe.max_iterations = 1;
  probe.max_distance_m = 0.03;
  probe.trim_fraction = 1.0;
  Eigen::Isometry3d at_truth = cams.b_from_a;
  IcpSummary overlap;
  ASSERT_TRUE(AlignPointToPlane(frames, probe, &at_truth, &overlap).ok());
  std::printf("true overlap: %.1f %% of the source points\n", 100 * overlap.inlier_fraction);
  EXPECT_LT(overlap.inlier_fraction, 0.6);

  IcpOptions options;
  options.trim_fraction = 0.8 * overlap.inlier_fraction;
  options.max_distance_m = 0.15;  // generous: the trimming and the normal test keep overhang out
  Eigen::Isometry3d trimmed = Perturb(cams.b_from_a, 3.0, 0.05);
  IcpSummary summary;
  Status status = AlignPointToPlane(frames, options, &trimmed, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  const double angle = AngleDeg(trimmed.linear(), cams.b_from_a.linear());
  const double offset = (trimmed.translation() - cams.b_from_a.translation()).norm();
  std::printf("40%% cut, trimmed to %.0f%%: %.4f deg, %.2f mm; %s\n", 100 * options.trim_fraction,
              angle, 1000 * offset, summary.BriefReport().c_str());
  EXPECT_LT(angle, 0.2);
  EXPECT_LT(offset, 0.003);
  EXPECT_NEAR(summary.inlier_fraction, options.trim_fraction, 0.001);
  EXPECT_TRUE(summary.converged);

  // For the doc: no trimming, and neither trimming nor the normal test.
  options.trim_fraction = 1.0;
  Eigen::Isometry3d untrimmed = Perturb(cams.b_from_a, 3.0, 0.05);
  ASSERT_TRUE(AlignPointToPlane(frames, options, &untrimmed, &summary).ok());
  std::printf("40%% cut, untrimmed: %.4f deg, %.2f mm; %s\n",
              AngleDeg(untrimmed.linear(), cams.b_from_a.linear()),
              1000 * (untrimmed.translation() - cams.b_from_a.translation()).norm(),
              summary.BriefReport().c_str());
  options.max_normal_angle_deg = 180.0;
  Eigen::Isometry3d plain = Perturb(cams.b_from_a, 3.0, 0.05);
  ASSERT_TRUE(AlignPointToPlane(frames, options, &plain, &summary).ok());
  std::printf("40%% cut, untrimmed, no normal test: %.4f deg, %.2f mm; %s\n",
              AngleDeg(plain.linear(), cams.b_from_a.linear()),
              1000 * (plain.translation() - cams.b_from_a.translation()).norm(),
              summary.BriefReport().c_str());
}

TEST(AlignPointToPlane, RefusesAPlaneAloneAndBadInput) {
  std::mt19937 rng(5);
  Cloud plane;
  SampleRectangle(Eigen::Vector3d(-1, -1, 2), Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(0, 2, 0),
                  2000, &rng, &plane);
  IcpFrame frame;
  frame.source_points.resize(3, plane.points.size());
  frame.target_points.resize(3, plane.points.size());
  frame.target_normals.resize(3, plane.points.size());
  for (size_t i = 0; i < plane.points.size(); ++i) {
    frame.source_points.col(i) = plane.points[i];
    frame.target_points.col(i) = plane.points[i];
    frame.target_normals.col(i) = plane.normals[i];
  }
  Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
  estimate.translation() = Eigen::Vector3d(0.01, 0, 0);
  const Eigen::Isometry3d start = estimate;
  Status status = AlignPointToPlane({frame}, {}, &estimate, nullptr);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("constrain"), std::string::npos) << status.message();
  EXPECT_TRUE(estimate.isApprox(start));

  IcpFrame bad = frame;
  bad.target_normals.conservativeResize(3, 10);
  EXPECT_FALSE(AlignPointToPlane({bad}, {}, &estimate, nullptr).ok());
  bad = frame;
  bad.source_points(0, 3) = std::nan("");
  status = AlignPointToPlane({bad}, {}, &estimate, nullptr);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("finite"), std::string::npos);
  // Far apart: no correspondences.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0, 0, 5);
  status = AlignPointToPlane({frame}, {}, &far, nullptr);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("correspondences"), std::string::npos);
  IcpOptions options;
  options.trim_fraction = 0.0;
  EXPECT_FALSE(AlignPointToPlane({frame}, options, &estimate, nullptr).ok());
}

}  // namespace
}  // namespace mocap
