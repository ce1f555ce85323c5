#include "mocap/synth/kinect_noise.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Ideal maps of a fronto-parallel plane at depth z filling the whole image.
void FrontoPlane(const CameraIntrinsics& k, double z, FloatImage* depth, NormalImage* normals) {
  depth->Resize(k.width, k.height, static_cast<float>(z));
  normals->Resize(k.width, k.height, Eigen::Vector3f(0, 0, -1));
}

// Only the effect under test: everything else switched off.
KinectNoiseOptions Quiet() {
  KinectNoiseOptions o;
  o.axial_noise_scale = 0;
  o.disparity_subpixels = 0;
  o.edge_jitter_px = 0;
  o.hole_fraction = 0;
  o.projector_shadows = false;
  o.grazing_start_deg = o.grazing_end_deg = 90;
  return o;
}

struct Stats {
  double mean = 0, stddev = 0;
  int valid = 0;
};

// Statistics (metres) of the valid pixels in the central 200 x 200 window, where the incidence
// angle of a fronto-parallel plane stays below 12 deg.
Stats CentralStats(const DepthImage& d) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int y = 140; y < 340; ++y)
    for (int x = 220; x < 420; ++x) {
      if (d(x, y) == 0) continue;
      const double z = d(x, y) * 0.001;
      sum += z;
      sum2 += z * z;
      ++n;
    }
  Stats s;
  s.valid = n;
  s.mean = sum / n;
  s.stddev = std::sqrt(std::max(0.0, sum2 / n - s.mean * s.mean));
  return s;
}

TEST(KinectNoiseTest, OptionsValidate) {
  EXPECT_TRUE(KinectNoiseOptions().Validate().ok()) << KinectNoiseOptions().Validate().message();
  KinectNoiseOptions o;
  o.min_depth = 5;
  const Status status = o.Validate();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("depth range"), std::string::npos) << status.message();
  o = KinectNoiseOptions();
  o.hole_fraction = -0.1;
  EXPECT_FALSE(o.Validate().ok());
  o = KinectNoiseOptions();
  o.grazing_start_deg = 85;
  o.grazing_end_deg = 80;
  EXPECT_FALSE(o.Validate().ok());
}

TEST(KinectNoiseTest, AxialSigmaFollowsNguyen) {
  const KinectNoiseOptions o;
  EXPECT_NEAR(KinectAxialSigma(o, 1.0, 0.0), 0.0012 + 0.0019 * 0.36, 1e-12);
  EXPECT_NEAR(KinectAxialSigma(o, 3.0, 0.0), 0.0012 + 0.0019 * 6.76, 1e-12);
  // Nearly flat up to 60 deg, then growing fast.
  const double s0 = KinectAxialSigma(o, 1.0, 0.0);
  EXPECT_LT(KinectAxialSigma(o, 1.0, 45 * kPi / 180) - s0, 0.00011);
  EXPECT_NEAR(KinectAxialSigma(o, 1.0, 75 * kPi / 180) - s0, 0.0025, 1e-6);
  EXPECT_GT(KinectAxialSigma(o, 1.0, 80 * kPi / 180), 2 * KinectAxialSigma(o, 1.0, 70 * kPi / 180));
}

TEST(KinectNoiseTest, QuantisationStepIsZSquaredOverEightFB) {
  KinectNoiseOptions o;
  const double f = 580;
  for (double z0 : {1.0, 2.0}) {
    std::set<long> levels;  // distinct quantised depths in micrometres
    for (double z = z0 - 0.05; z <= z0 + 0.05; z += 0.0001)
      levels.insert(std::lround(QuantizeDepthByDisparity(o, f, z) * 1e6));
    std::vector<double> values;
    for (long v : levels) values.push_back(v * 1e-6);
    // The step between the two levels around z0.
    double step = 0;
    for (size_t i = 0; i + 1 < values.size(); ++i)
      if (values[i] <= z0 && values[i + 1] > z0) step = values[i + 1] - values[i];
    const double design = z0 == 1.0 ? 0.0028 : 0.011;  // DESIGN.md §8
    EXPECT_NEAR(step, design, 0.0002 * z0 * z0) << "at " << z0 << " m";
    EXPECT_NEAR(step, DisparityDepthStep(o, f, z0), 0.02 * step);
  }
  // Through the full model, without noise: the output is the quantised depth in mm.
  o = Quiet();
  o.disparity_subpixels = 8;
  KinectNoise noise(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  DepthImage out;
  FrontoPlane(k, 2.003, &depth, &normals);
  noise.Apply(k, depth, normals, nullptr, nullptr, 1, &out);
  const double expected_mm = std::round(QuantizeDepthByDisparity(o, k.fx, 2.003) * 1000);
  EXPECT_NE(expected_mm, 2003);
  EXPECT_EQ(out(10, 10), expected_mm);
  EXPECT_EQ(out(600, 400), expected_mm);
}

// Noise on a fronto-parallel plane against the model. The measurement is quantised after the
// noise; with sigma_z > step / 2 at these depths (0.66, 0.53, 0.54 steps at 1, 2, 3 m), the
// quantisation error is almost exactly uniform and independent of the noise (Sheppard's
// correction; the Gaussian's characteristic function at 2 pi / step is below 0.005), so the
// expected variance is sigma_z^2 + step^2 / 12 (+ 1 mm^2 / 12 for the millimetre rounding).
TEST(KinectNoiseTest, PlaneNoiseMatchesModelWithQuantisation) {
  KinectNoiseOptions o;
  o.hole_fraction = 0;
  KinectNoise noise(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  DepthImage out;
  for (double z : {1.0, 2.0, 3.0}) {
    FrontoPlane(k, z, &depth, &normals);
    noise.Apply(k, depth, normals, nullptr, nullptr, NoiseSeed(7, 0, static_cast<int>(z)), &out);
    const Stats s = CentralStats(out);
    const double sigma = KinectAxialSigma(o, z, 0.0);
    const double step = DisparityDepthStep(o, k.fx, z);
    const double expected = std::sqrt(sigma * sigma + step * step / 12 + 1e-6 / 12);
    EXPECT_EQ(s.valid, 200 * 200);
    EXPECT_NEAR(s.stddev, expected, 0.1 * expected) << "at " << z << " m";
    EXPECT_GT(s.stddev, sigma) << "quantisation adds variance";
    EXPECT_NEAR(s.mean, z, 0.1 * sigma) << "noise is unbiased";
  }
}

// Without quantisation the measured deviation is the model's sigma_z itself (tighter bound).
TEST(KinectNoiseTest, PlaneNoiseMatchesModelWithoutQuantisation) {
  KinectNoiseOptions o;
  o.hole_fraction = 0;
  o.disparity_subpixels = 0;
  KinectNoise noise(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  DepthImage out;
  for (double z : {1.0, 2.0, 3.0}) {
    FrontoPlane(k, z, &depth, &normals);
    noise.Apply(k, depth, normals, nullptr, nullptr, NoiseSeed(8, 0, static_cast<int>(z)), &out);
    const Stats s = CentralStats(out);
    const double sigma = KinectAxialSigma(o, z, 0.0);
    const double expected = std::sqrt(sigma * sigma + 1e-6 / 12);
    EXPECT_NEAR(s.stddev, expected, 0.05 * expected) << "at " << z << " m";
  }
}

// Normals at a fixed incidence angle to every pixel's viewing ray.
void PlaneAtIncidence(const CameraIntrinsics& k, double angle, FloatImage* depth,
                      NormalImage* normals) {
  depth->Resize(k.width, k.height, 2.0f);
  normals->Resize(k.width, k.height, Eigen::Vector3f::Zero());
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d r = k.Unproject(Eigen::Vector2d(x, y), 1).normalized();
      const Eigen::Vector3d e = r.cross(Eigen::Vector3d::UnitY()).normalized();
      (*normals)(x, y) = (-(std::cos(angle) * r + std::sin(angle) * e)).cast<float>();
    }
}

double ValidFraction(const DepthImage& d) {
  int n = 0;
  for (size_t i = 0; i < d.size(); ++i) n += d.data()[i] != 0;
  return static_cast<double>(n) / d.size();
}

TEST(KinectNoiseTest, GrazingAnglesDropOut) {
  KinectNoiseOptions o = Quiet();
  o.grazing_start_deg = 70;
  o.grazing_end_deg = 80;
  KinectNoise noise(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  DepthImage out;
  const std::vector<std::pair<double, double>> cases = {{60, 1.0}, {69, 1.0}, {75, 0.5},
                                                        {78, 0.2}, {81, 0.0}, {85, 0.0}};
  for (auto [degrees, kept] : cases) {
    PlaneAtIncidence(k, degrees * kPi / 180, &depth, &normals);
    noise.Apply(k, depth, normals, nullptr, nullptr, 3, &out);
    EXPECT_NEAR(ValidFraction(out), kept, 0.01) << degrees << " deg";
  }
}

TEST(KinectNoiseTest, RangeIsCut) {
  KinectNoise noise(Quiet());
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  DepthImage out;
  for (auto [z, kept] : std::vector<std::pair<double, bool>>{
           {0.45, false}, {0.55, true}, {4.3, true}, {4.8, false}, {10.0, false}}) {
    FrontoPlane(k, z, &depth, &normals);
    noise.Apply(k, depth, normals, nullptr, nullptr, 1, &out);
    EXPECT_EQ(ValidFraction(out), kept ? 1.0 : 0.0) << z << " m";
  }
}

TEST(KinectNoiseTest, SameSeedReproducesOtherSeedDiffers) {
  KinectNoiseOptions o;
  o.interference_fraction = 0.03;
  KinectNoise a(o), b(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  FrontoPlane(k, 2.0, &depth, &normals);
  // A step so the edge jitter draws too.
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < 200; ++x) depth(x, y) = 1.2f;
  LabelImage other(k.width, k.height, 1);
  DepthImage d1, d2, d3;
  a.Apply(k, depth, normals, nullptr, &other, NoiseSeed(1, 0, 5), &d1);
  b.Apply(k, depth, normals, nullptr, &other, NoiseSeed(1, 0, 5), &d2);
  EXPECT_TRUE(std::equal(d1.data(), d1.data() + d1.size(), d2.data()));
  a.Apply(k, depth, normals, nullptr, &other, NoiseSeed(1, 0, 6), &d3);
  int differ = 0;
  for (size_t i = 0; i < d1.size(); ++i) differ += d1.data()[i] != d3.data()[i];
  EXPECT_GT(differ, static_cast<int>(d1.size() / 4));
  EXPECT_NE(NoiseSeed(1, 0, 5), NoiseSeed(1, 1, 5));
  EXPECT_NE(NoiseSeed(1, 0, 5), NoiseSeed(2, 0, 5));
}

// A bar 20 cm wide at 1 m in front of a wall at 2 m; infinite in y.
float BarScene(double x_offset, const CameraIntrinsics& k, int x, int y) {
  (void)y;
  const double rx = (x - k.cx) / k.fx;  // ray x per unit depth
  const double bar_x = rx * 1.0 + x_offset;
  return std::abs(bar_x) <= 0.1 ? 1.0f : 2.0f;
}

TEST(KinectNoiseTest, ProjectorShadowFallsLeftOfOccluder) {
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  KinectNoiseOptions o = Quiet();
  o.projector_shadows = true;
  const Camera camera{"cam", k, Eigen::Isometry3d::Identity()};
  const Camera projector = ProjectorCamera(camera, o);
  EXPECT_NEAR(projector.world_from_camera.translation().x(), 0.075, 1e-12);
  FloatImage cam_depth(k.width, k.height), proj_depth(k.width, k.height);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      cam_depth(x, y) = BarScene(0.0, k, x, y);
      // In the projector frame the scene is shifted by -baseline along x.
      proj_depth(x, y) = BarScene(o.baseline, k, x, y);
    }
  LabelImage lit;
  ComputeProjectorVisibility(k, cam_depth, projector.camera_from_world() * camera.world_from_camera,
                             k, proj_depth, true, &lit);
  // Wall points with x in [-0.275, -0.2) m at 2 m are hidden from the projector: pixels
  // u = cx + f x / 2 in [239.75, 261.5).
  for (int y : {0, 240, 479}) {
    int first = -1, count = 0;
    for (int x = 0; x < k.width; ++x)
      if (!lit(x, y)) {
        if (first < 0) first = x;
        ++count;
      }
    EXPECT_NEAR(first, 240, 1) << "row " << y;
    EXPECT_NEAR(count, 22, 1) << "row " << y;
    EXPECT_EQ(lit(300, y), 1) << "the bar itself is lit";
  }
  // The row scan from the camera's depth alone finds the same shadow, to the pixel.
  LabelImage scanned;
  ComputeProjectorShadows(k, cam_depth, o.baseline, &scanned);
  int disagree = 0;
  for (size_t i = 0; i < lit.size(); ++i) disagree += lit.data()[i] != scanned.data()[i];
  EXPECT_LE(disagree, 480) << "at most one boundary pixel per row";
  for (int y : {0, 240, 479}) {
    int count = 0;
    for (int x = 0; x < k.width; ++x) count += scanned(x, y) == 0;
    EXPECT_NEAR(count, 21.75, 1) << "row " << y;  // u in [239.75, 261.5)
    EXPECT_EQ(scanned(245, y), 0);
    EXPECT_EQ(scanned(235, y), 1);
    EXPECT_EQ(scanned(300, y), 1);
  }
  // The sensor model drops exactly the shadowed pixels.
  NormalImage normals(k.width, k.height, Eigen::Vector3f(0, 0, -1));
  DepthImage out;
  KinectNoise noise(o);
  noise.Apply(k, cam_depth, normals, &lit, nullptr, 1, &out);
  for (int x = 0; x < k.width; ++x) EXPECT_EQ(out(x, 100) == 0, lit(x, 100) == 0) << x;

  // A plain tilted wall is never shadowed by itself.
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const double rx = (x - k.cx) / k.fx;
      cam_depth(x, y) = static_cast<float>(2.0 / (1.0 + 1.5 * rx));  // z = 2 - 1.5 x
      const double rpx = rx;  // the same plane seen from x = +b: z = 2 - 1.5 (x_p + b)
      proj_depth(x, y) = static_cast<float>((2.0 - 1.5 * o.baseline) / (1.0 + 1.5 * rpx));
    }
  ComputeProjectorVisibility(k, cam_depth, projector.camera_from_world() * camera.world_from_camera,
                             k, proj_depth, true, &lit);
  ComputeProjectorShadows(k, cam_depth, o.baseline, &scanned);
  int unlit = 0, unlit_scanned = 0;
  for (size_t i = 0; i < lit.size(); ++i) {
    unlit += lit.data()[i] == 0;
    unlit_scanned += scanned.data()[i] == 0;
  }
  EXPECT_EQ(unlit, 0);
  EXPECT_EQ(unlit_scanned, 0);
}

TEST(KinectNoiseTest, EdgeJitterDisplacesEdgesBySubPixelGaussian) {
  KinectNoiseOptions o = Quiet();
  o.edge_jitter_px = 0.8;
  o.edge_band_px = 2;
  KinectNoise noise(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  FrontoPlane(k, 2.0, &depth, &normals);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < 320; ++x) depth(x, y) = 1.0f;
  DepthImage out;
  noise.Apply(k, depth, normals, nullptr, nullptr, 11, &out);
  auto far_share = [&](int x) {
    int n = 0;
    for (int y = 0; y < k.height; ++y) n += out(x, y) == 2000;
    return static_cast<double>(n) / k.height;
  };
  // Pixel 319 reads the far side when its offset rounds to >= +1: P(N(0, 0.8) > 0.5) = 0.266;
  // pixel 318 needs >= +2: P(N > 1.875 sigma) = 0.030. Outside the band nothing changes.
  EXPECT_NEAR(far_share(319), 0.266, 0.06);
  EXPECT_NEAR(far_share(318), 0.030, 0.025);
  EXPECT_NEAR(far_share(320), 1 - 0.266, 0.06);
  EXPECT_EQ(far_share(316), 0.0);
  EXPECT_EQ(far_share(323), 1.0);
  for (int x = 0; x < k.width; ++x) EXPECT_TRUE(out(x, 5) == 1000 || out(x, 5) == 2000);
}

TEST(KinectNoiseTest, HolesAndInterferenceDropTheirShare) {
  KinectNoiseOptions o = Quiet();
  o.hole_fraction = 0.02;
  KinectNoise holes(o);
  const CameraIntrinsics k = CameraIntrinsics::KinectV1();
  FloatImage depth;
  NormalImage normals;
  FrontoPlane(k, 2.0, &depth, &normals);
  DepthImage out;
  holes.Apply(k, depth, normals, nullptr, nullptr, 5, &out);
  EXPECT_NEAR(1 - ValidFraction(out), 0.02, 0.005);

  o = Quiet();
  o.interference_fraction = 0.05;
  KinectNoise interference(o);
  LabelImage other(k.width, k.height, 0);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < 320; ++x) other(x, y) = 1;
  interference.Apply(k, depth, normals, nullptr, &other, 5, &out);
  int lost_left = 0, lost_right = 0;
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x)
      if (out(x, y) == 0) (x < 320 ? lost_left : lost_right)++;
  EXPECT_NEAR(lost_left / (320.0 * 480.0), 0.05, 0.012);
  EXPECT_EQ(lost_right, 0);
  // No other projector given: no interference.
  interference.Apply(k, depth, normals, nullptr, nullptr, 5, &out);
  EXPECT_EQ(ValidFraction(out), 1.0);
}

TEST(KinectNoiseTest, ExactDepthRoundsToMillimetres) {
  FloatImage depth(3, 1);
  depth(0, 0) = 1.2344f;
  depth(1, 0) = 0;
  depth(2, 0) = 70.0f;
  DepthImage mm;
  ExactDepthMm(depth, &mm);
  EXPECT_EQ(mm(0, 0), 1234);
  EXPECT_EQ(mm(1, 0), 0);
  EXPECT_EQ(mm(2, 0), 0);
}

}  // namespace
}  // namespace mocap
