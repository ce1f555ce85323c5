#include "mocap/body/template_body.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <tuple>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/body/mesh_check.h"
#include "mocap/body/skinning.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WindingNumber(const BodyModel& body, const Eigen::Vector3d& p) {
  return mocap::WindingNumber(body.rest_vertices, body.triangles, p);
}

// Distance from points to a mesh, through a uniform grid of triangle bounding boxes.
class SurfaceDistance {
 public:
  SurfaceDistance(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles, double cell)
      : vertices_(vertices), triangles_(triangles), cell_(cell) {
    for (int t = 0; t < triangles.cols(); ++t) {
      Eigen::AlignedBox3d box;
      for (int k = 0; k < 3; ++k) box.extend(vertices.col(triangles(k, t)));
      const Eigen::Vector3i lo = Cell(box.min()), hi = Cell(box.max());
      for (int x = lo.x(); x <= hi.x(); ++x) {
        for (int y = lo.y(); y <= hi.y(); ++y) {
          for (int z = lo.z(); z <= hi.z(); ++z) grid_[Key({x, y, z})].push_back(t);
        }
      }
    }
  }

  // The distance when it is below one cell, else the cell size.
  double Distance(const Eigen::Vector3d& p) const {
    double best = cell_;
    const Eigen::Vector3i c = Cell(p);
    for (int x = -1; x <= 1; ++x) {
      for (int y = -1; y <= 1; ++y) {
        for (int z = -1; z <= 1; ++z) {
          const auto found = grid_.find(Key(c + Eigen::Vector3i(x, y, z)));
          if (found == grid_.end()) continue;
          for (const int t : found->second) {
            const Eigen::Vector3d q = ClosestPointOnTriangle(p, vertices_.col(triangles_(0, t)),
                                                             vertices_.col(triangles_(1, t)),
                                                             vertices_.col(triangles_(2, t)));
            best = std::min(best, (q - p).norm());
          }
        }
      }
    }
    return best;
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    return (p / cell_).array().floor().cast<int>();
  }
  static int64_t Key(const Eigen::Vector3i& c) {
    return ((static_cast<int64_t>(c.x()) + 4096) << 26) |
           ((static_cast<int64_t>(c.y()) + 4096) << 13) | (static_cast<int64_t>(c.z()) + 4096);
  }

  const Eigen::Matrix3Xd& vertices_;
  const Eigen::Matrix3Xi& triangles_;
  double cell_;
  std::unordered_map<int64_t, std::vector<int>> grid_;
};

bool IsLeft(Part part) {
  const int p = PartIndex(part);
  return (p >= PartIndex(Part::kLeftUpperArm) && p <= PartIndex(Part::kLeftHand)) ||
         (p >= PartIndex(Part::kLeftThigh) && p <= PartIndex(Part::kLeftFoot));
}

Part MirrorPart(Part part) {
  const int p = PartIndex(part);
  if (IsLeft(part)) return PartFromIndex(p + 3);
  if (p >= PartIndex(Part::kRightUpperArm) && p <= PartIndex(Part::kRightHand)) {
    return PartFromIndex(p - 3);
  }
  if (p >= PartIndex(Part::kRightThigh)) return PartFromIndex(p - 3);
  return part;
}

std::vector<int> VerticesOf(const BodyModel& body, std::initializer_list<Part> parts) {
  std::vector<int> result;
  for (int v = 0; v < body.num_vertices(); ++v) {
    for (const Part part : parts) {
      if (body.labels[v] == PartIndex(part)) result.push_back(v);
    }
  }
  return result;
}

double MinDistance(const BodyModel& body, const std::vector<int>& a, const std::vector<int>& b) {
  double best = std::numeric_limits<double>::infinity();
  for (const int i : a) {
    for (const int j : b) {
      best = std::min(best, (body.rest_vertices.col(i) - body.rest_vertices.col(j)).norm());
    }
  }
  return best;
}

// Width across x of the non-arm surface in a horizontal slab.
double TorsoWidthAt(const BodyModel& body, double y, double half_height) {
  double lo = 0, hi = 0;
  for (int v = 0; v < body.num_vertices(); ++v) {
    const Part part = PartFromIndex(body.labels[v]);
    const int p = PartIndex(part);
    if (p >= PartIndex(Part::kLeftUpperArm) && p <= PartIndex(Part::kRightHand)) continue;
    const Eigen::Vector3d x = body.rest_vertices.col(v);
    if (std::abs(x.y() - y) > half_height) continue;
    lo = std::min(lo, x.x());
    hi = std::max(hi, x.x());
  }
  return hi - lo;
}

double Height(const BodyModel& body) {
  return body.rest_vertices.row(1).maxCoeff() - body.rest_vertices.row(1).minCoeff();
}

class DefaultBody : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    body_ = new BodyModel;
    const Status status = MakeTemplateBody(BodyShape(), body_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() {
    delete body_;
    body_ = nullptr;
  }
  static const BodyModel& body() { return *body_; }

 private:
  static BodyModel* body_;
};
BodyModel* DefaultBody::body_ = nullptr;

TEST_F(DefaultBody, IsAWatertightMeshOfTheRightSize) {
  const MeshTopologyReport report = AnalyseMeshTopology(body().rest_vertices, body().triangles);
  EXPECT_TRUE(report.watertight()) << report.ToString();
  EXPECT_EQ(report.euler_characteristic, 2) << report.ToString();  // a sphere: no handles
  EXPECT_GE(body().num_vertices(), 10000);
  EXPECT_LE(body().num_vertices(), 14000);
  EXPECT_EQ(report.unused_vertices, 0);
}

TEST_F(DefaultBody, TrianglesAreWellShapedAndNothingFolds) {
  const Eigen::Matrix3Xd& v = body().rest_vertices;
  const Eigen::Matrix3Xi& f = body().triangles;
  std::vector<double> quality(f.cols());
  std::vector<Eigen::Vector3d> normal(f.cols());
  std::unordered_map<int64_t, int> first_face;
  double min_dot = 1.0;
  for (int t = 0; t < f.cols(); ++t) {
    const Eigen::Vector3d a = v.col(f(0, t)), b = v.col(f(1, t)), c = v.col(f(2, t));
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    normal[t] = cross.normalized();
    // 1 for an equilateral triangle, 0 for a degenerate one.
    quality[t] = 2.0 * std::sqrt(3.0) * cross.norm() /
                 ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
    for (int k = 0; k < 3; ++k) {
      const int64_t i = f(k, t), j = f((k + 1) % 3, t);
      const int64_t key = std::min(i, j) * body().num_vertices() + std::max(i, j);
      const auto found = first_face.find(key);
      if (found == first_face.end()) {
        first_face.emplace(key, t);
      } else {
        min_dot = std::min(min_dot, normal[t].dot(normal[found->second]));
      }
    }
  }
  std::sort(quality.begin(), quality.end());
  EXPECT_GT(quality[quality.size() / 2], 0.7);
  EXPECT_GT(quality[quality.size() / 100], 0.25);
  // Neighbouring triangles never fold over each other (the sharpest crease is the sole's rim).
  EXPECT_GT(min_dot, -0.5);
}

TEST_F(DefaultBody, HasAPlausibleVolumeAndTheExactHeightStandingOnTheFloor) {
  const MeshTopologyReport report = AnalyseMeshTopology(body().rest_vertices, body().triangles);
  // A 1.75 m adult of 60 to 90 kg at about 1000 kg/m^3.
  EXPECT_GT(report.volume, 0.06);
  EXPECT_LT(report.volume, 0.09);
  EXPECT_NEAR(Height(body()), 1.75, 0.01);
  EXPECT_NEAR(body().rest_vertices.row(1).minCoeff(), 0.0, 1e-9);
  for (int v = 0; v < body().num_vertices(); ++v) {
    const double y = body().rest_vertices(1, v);
    const Part part = PartFromIndex(body().labels[v]);
    if (y < 0.01) {
      EXPECT_TRUE(part == Part::kLeftFoot || part == Part::kRightFoot) << PartName(part);
    }
    if (y > 1.70) {
      EXPECT_EQ(part, Part::kHead);
    }
  }
}

TEST_F(DefaultBody, FacesPlusZWithItsLeftOnPlusX) {
  for (int v = 0; v < body().num_vertices(); ++v) {
    const Part part = PartFromIndex(body().labels[v]);
    if (IsLeft(part)) {
      EXPECT_GT(body().rest_vertices(0, v), 0.0) << PartName(part);
    }
    if (IsLeft(MirrorPart(part)) && part != MirrorPart(part)) {
      EXPECT_LT(body().rest_vertices(0, v), 0.0) << PartName(part);
    }
  }
  const Skeleton& s = body().skeleton;
  double toe_z = -1;
  for (const int v : VerticesOf(body(), {Part::kLeftFoot})) {
    toe_z = std::max(toe_z, body().rest_vertices(2, v));
  }
  EXPECT_GT(toe_z, s.rest_joint_centre(Part::kLeftFoot).z() + 0.15);  // feet point forward
  double nose_z = -1;
  for (const int v : VerticesOf(body(), {Part::kHead})) {
    nose_z = std::max(nose_z, body().rest_vertices(2, v));
  }
  EXPECT_GT(nose_z, 0.08);
  // A-pose: arms 40 to 50 degrees below the horizontal.
  const Eigen::Vector3d arm =
      s.rest_joint_centre(Part::kLeftHand) - s.rest_joint_centre(Part::kLeftUpperArm);
  const double angle = std::atan2(-arm.y(), arm.x()) * 180.0 / kPi;
  EXPECT_GT(angle, 40.0);
  EXPECT_LT(angle, 50.0);
}

TEST_F(DefaultBody, WeightsAndLabelsAgree) {
  ASSERT_TRUE(body().Validate().ok()) << body().Validate().message();
  std::vector<int> count(kNumParts, 0);
  std::vector<int> blended_with_parent(kNumParts, 0);
  for (int v = 0; v < body().num_vertices(); ++v) {
    const SkinWeights& w = body().weights[v];
    std::array<double, kNumParts> per_part{};
    for (int k = 0; k < 4; ++k) per_part[w.parts[k]] += w.weights[k];
    const int best =
        static_cast<int>(std::max_element(per_part.begin(), per_part.end()) - per_part.begin());
    EXPECT_EQ(body().labels[v], best) << "vertex " << v;
    ++count[body().labels[v]];
    // No part appears twice with weight.
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        if (w.weights[a] > 0 && w.weights[b] > 0) {
          EXPECT_NE(w.parts[a], w.parts[b]);
        }
      }
    }
    Part parent;
    const Part label = PartFromIndex(body().labels[v]);
    if (ParentPart(label, &parent) && per_part[PartIndex(parent)] > 0.1) {
      ++blended_with_parent[PartIndex(label)];
    }
  }
  for (int p = 0; p < kNumParts; ++p) {
    EXPECT_GE(count[p], 50) << PartName(PartFromIndex(p));
    // Every joint blends its two parts over a band of vertices.
    if (p != PartIndex(Part::kPelvis)) {
      EXPECT_GE(blended_with_parent[p], 10) << p;
    }
  }
}

TEST_F(DefaultBody, WeightsChangeSmoothlyAlongEdges) {
  double worst = 0.0;
  for (int t = 0; t < body().num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = body().triangles(k, t), b = body().triangles((k + 1) % 3, t);
      std::array<double, kNumParts> wa{}, wb{};
      for (int j = 0; j < 4; ++j) {
        wa[body().weights[a].parts[j]] += body().weights[a].weights[j];
        wb[body().weights[b].parts[j]] += body().weights[b].weights[j];
      }
      double l1 = 0.0;
      for (int p = 0; p < kNumParts; ++p) l1 += std::abs(wa[p] - wb[p]);
      worst = std::max(worst, l1);
    }
  }
  // A hard seam (labels switching with no blend) would give 2.
  EXPECT_LT(worst, 0.7);
}

TEST_F(DefaultBody, JointCentresLieInsideTheSurface) {
  const Skeleton& s = body().skeleton;
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    EXPECT_GT(WindingNumber(body(), s.rest_joint_centre(part)), 0.5) << JointName(part);
  }
  for (const Site& site : s.sites()) {
    EXPECT_GT(WindingNumber(body(), site.rest_position), 0.5) << site.name;
  }
  EXPECT_LT(WindingNumber(body(), Eigen::Vector3d(0, 1.0, 0.5)), 0.5);  // in front: outside
  EXPECT_LT(WindingNumber(body(), Eigen::Vector3d(0, 0.5, 0.0)), 0.5);  // between the knees
}

TEST_F(DefaultBody, IsLeftRightSymmetric) {
  const SurfaceDistance distance(body().rest_vertices, body().triangles, 0.02);
  double worst = 0.0;
  int labels_agree = 0;
  for (int v = 0; v < body().num_vertices(); ++v) {
    const Eigen::Vector3d mirrored(-body().rest_vertices(0, v), body().rest_vertices(1, v),
                                   body().rest_vertices(2, v));
    worst = std::max(worst, distance.Distance(mirrored));
    // The nearest vertex to the mirror image carries the mirrored label.
    int nearest = 0;
    double best = 1e9;
    for (int w = 0; w < body().num_vertices(); ++w) {
      const double d = (body().rest_vertices.col(w) - mirrored).squaredNorm();
      if (d < best) {
        best = d;
        nearest = w;
      }
    }
    labels_agree +=
        body().labels[nearest] == PartIndex(MirrorPart(PartFromIndex(body().labels[v])));
  }
  EXPECT_LT(worst, 0.004);
  EXPECT_GT(labels_agree, 0.97 * body().num_vertices());
}

TEST_F(DefaultBody, ArmsAndLegsStandClearOfTheBody) {
  const Skeleton& s = body().skeleton;
  const std::vector<int> torso = VerticesOf(body(), {Part::kPelvis, Part::kAbdomen, Part::kChest});
  const std::vector<int> legs = VerticesOf(
      body(), {Part::kLeftThigh, Part::kLeftShank, Part::kRightThigh, Part::kRightShank});
  // The lower half of the upper arm, the forearm and the hand do not touch the torso or legs.
  std::vector<int> free_arm = VerticesOf(body(), {Part::kLeftForearm, Part::kLeftHand});
  const Eigen::Vector3d shoulder = s.rest_joint_centre(Part::kLeftUpperArm);
  const Eigen::Vector3d elbow = s.rest_joint_centre(Part::kLeftForearm);
  for (const int v : VerticesOf(body(), {Part::kLeftUpperArm})) {
    const double along = (body().rest_vertices.col(v) - shoulder).dot(elbow - shoulder) /
                         (elbow - shoulder).squaredNorm();
    if (along > 0.5) free_arm.push_back(v);
  }
  EXPECT_GT(MinDistance(body(), free_arm, torso), 0.015);
  EXPECT_GT(MinDistance(body(), free_arm, legs), 0.015);
  // Below the crotch the legs are apart.
  const double hip_y = s.rest_joint_centre(Part::kLeftThigh).y();
  std::vector<int> left, right;
  for (int v = 0; v < body().num_vertices(); ++v) {
    if (body().rest_vertices(1, v) > hip_y - 0.15) continue;
    if (body().rest_vertices(0, v) > 0) left.push_back(v);
    if (body().rest_vertices(0, v) < 0) right.push_back(v);
  }
  EXPECT_GT(MinDistance(body(), left, right), 0.015);
}

// Longest and shortest edge, relative to its rest length, after skinning to a pose.
std::pair<double, double> EdgeStretch(const BodyModel& body, const BodyPose& pose,
                                      double* volume_ratio) {
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices;
  SkinVertices(body, posed, &vertices);
  EXPECT_TRUE(vertices.allFinite());
  double longest = 0.0, shortest = 1e9;
  for (int t = 0; t < body.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = body.triangles(k, t), b = body.triangles((k + 1) % 3, t);
      const double rest = (body.rest_vertices.col(a) - body.rest_vertices.col(b)).norm();
      const double now = (vertices.col(a) - vertices.col(b)).norm();
      longest = std::max(longest, now / rest);
      shortest = std::min(shortest, now / rest);
    }
  }
  *volume_ratio = AnalyseMeshTopology(vertices, body.triangles).volume /
                  AnalyseMeshTopology(body.rest_vertices, body.triangles).volume;
  return {longest, shortest};
}

BodyPose PoseWith(const Skeleton& skeleton, std::initializer_list<const char*> dofs,
                  double degrees) {
  BodyPose pose = skeleton.RestPose();
  for (const char* name : dofs) {
    const int index = skeleton.DofIndex(name);
    EXPECT_GE(index, 0) << name;
    if (index >= 0) pose[index] = degrees * kPi / 180.0;
  }
  return pose;
}

TEST_F(DefaultBody, BendsAtElbowsAndKneesWithoutTearing) {
  const Skeleton& s = body().skeleton;
  double volume_ratio = 0.0;
  // Elbows and knees at 90 degrees: the blends spread the bend over a few centimetres.
  auto [longest, shortest] = EdgeStretch(body(),
                                         PoseWith(s,
                                                  {"left_elbow_flexion", "right_elbow_flexion",
                                                   "left_knee_flexion", "right_knee_flexion"},
                                                  90),
                                         &volume_ratio);
  EXPECT_LT(longest, 2.5);
  EXPECT_GT(shortest, 0.05);  // the inside of the fold is squeezed, but does not collapse
  EXPECT_NEAR(volume_ratio, 1.0, 0.03);
  // Hips and shoulders at 60 degrees stretch more (the buttock stays with the pelvis).
  std::tie(longest, shortest) =
      EdgeStretch(body(),
                  PoseWith(s,
                           {"left_hip_flexion", "right_hip_flexion", "left_shoulder_flexion",
                            "right_shoulder_abduction"},
                           60),
                  &volume_ratio);
  EXPECT_LT(longest, 3.5);
  EXPECT_GT(shortest, 0.1);
  EXPECT_NEAR(volume_ratio, 1.0, 0.05);
}

TEST_F(DefaultBody, ShapeParametersChangeWhatTheyShould) {
  const BodyModel& base = body();
  BodyModel tall, wide;
  TemplateBodyOptions options;
  options.target_vertices = 6000;  // quicker; the measures below do not depend on it
  BodyShape tall_shape;
  ASSERT_TRUE(BodyShape::Parse("height=1.95,leg_length=1.15", &tall_shape).ok());
  ASSERT_TRUE(MakeTemplateBody(tall_shape, options, &tall).ok());
  BodyShape wide_shape;
  ASSERT_TRUE(BodyShape::Parse("hip_width=1.25,belly=1.8,head_size=1.15", &wide_shape).ok());
  ASSERT_TRUE(MakeTemplateBody(wide_shape, options, &wide).ok());

  auto volume = [](const BodyModel& b) {
    return AnalyseMeshTopology(b.rest_vertices, b.triangles).volume;
  };
  auto hip_height = [](const BodyModel& b) {
    return b.skeleton.rest_joint_centre(Part::kLeftThigh).y() / Height(b);
  };
  auto max_coordinate = [](const BodyModel& b, Part part, int axis) {
    double best = -1e9;
    for (const int v : VerticesOf(b, {part})) best = std::max(best, b.rest_vertices(axis, v));
    return best;
  };
  auto head_height = [](const BodyModel& b) {
    double lo = 1e9;
    for (const int v : VerticesOf(b, {Part::kHead})) lo = std::min(lo, b.rest_vertices(1, v));
    return Height(b) - lo;
  };

  EXPECT_NEAR(Height(tall), 1.95, 0.01);
  EXPECT_GT(volume(tall), 1.1 * volume(base));
  EXPECT_GT(hip_height(tall), hip_height(base) + 0.02);  // longer legs, same person

  EXPECT_NEAR(Height(wide), 1.75, 0.01);
  const double base_hips =
      TorsoWidthAt(base, base.skeleton.rest_joint_centre(Part::kPelvis).y(), 0.03);
  const double wide_hips =
      TorsoWidthAt(wide, wide.skeleton.rest_joint_centre(Part::kPelvis).y(), 0.03);
  EXPECT_GT(wide_hips, 1.08 * base_hips);
  EXPECT_GT(max_coordinate(wide, Part::kAbdomen, 2),
            max_coordinate(base, Part::kAbdomen, 2) + 0.03);
  EXPECT_GT(head_height(wide), 1.05 * head_height(base));
  const double base_shoulders = (base.skeleton.rest_joint_centre(Part::kLeftUpperArm) -
                                 base.skeleton.rest_joint_centre(Part::kRightUpperArm))
                                    .norm();
  const double wide_shoulders = (wide.skeleton.rest_joint_centre(Part::kLeftUpperArm) -
                                 wide.skeleton.rest_joint_centre(Part::kRightUpperArm))
                                    .norm();
  EXPECT_NEAR(wide_shoulders, base_shoulders, 0.03);  // not asked to change
}

TEST(TemplateBody, ExtremeShapesStayClosedAndApart) {
  for (const char* text :
       {"height=1.2,shoulder_width=0.75,hip_width=0.75,arm_length=0.8,leg_length=0.8,"
        "torso_girth=0.75,belly=0.5,arm_girth=0.7,leg_girth=0.7,head_size=0.8",
        "height=2.2,shoulder_width=1.3,hip_width=1.35,arm_length=1.2,leg_length=1.2,"
        "torso_girth=1.4,belly=2,arm_girth=1.4,leg_girth=1.4,head_size=1.2",
        "shoulder_width=0.75,hip_width=0.75,torso_girth=1.4,belly=2,arm_girth=1.4,leg_girth=1.4"}) {
    BodyShape shape;
    ASSERT_TRUE(BodyShape::Parse(text, &shape).ok()) << text;
    BodyModel body;
    TemplateBodyOptions options;
    options.target_vertices = 6000;  // quicker; the same surface, coarser
    const Status status = MakeTemplateBody(shape, options, &body);
    ASSERT_TRUE(status.ok()) << text << ": " << status.message();
    const MeshTopologyReport report = AnalyseMeshTopology(body.rest_vertices, body.triangles);
    EXPECT_TRUE(report.watertight()) << text << ": " << report.ToString();
    EXPECT_NEAR(Height(body), shape.height, 0.01) << text;
    const std::vector<int> hands = VerticesOf(body, {Part::kLeftHand, Part::kLeftForearm});
    const std::vector<int> rest =
        VerticesOf(body, {Part::kPelvis, Part::kAbdomen, Part::kChest, Part::kLeftThigh});
    EXPECT_GT(MinDistance(body, hands, rest), 0.01) << text;
  }
}

TEST(TemplateBody, RejectsBadInput) {
  BodyModel body;
  BodyShape shape;
  shape.arm_girth = 5.0;
  Status status = MakeTemplateBody(shape, &body);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("arm_girth"), std::string::npos);
  TemplateBodyOptions options;
  options.target_vertices = 10;
  status = MakeTemplateBody(BodyShape(), options, &body);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("target_vertices"), std::string::npos);
  options = TemplateBodyOptions();
  options.weight_band = std::nan("");
  EXPECT_FALSE(MakeTemplateBody(BodyShape(), options, &body).ok());
}

TEST(TemplateBody, TargetVertexCountIsMet) {
  TemplateBodyOptions options;
  options.target_vertices = 5000;
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), options, &body).ok());
  EXPECT_NEAR(body.num_vertices(), 5000, 50);
  EXPECT_TRUE(AnalyseMeshTopology(body.rest_vertices, body.triangles).watertight());
}

}  // namespace
}  // namespace mocap
