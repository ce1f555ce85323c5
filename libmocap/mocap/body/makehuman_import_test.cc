#include "mocap/body/makehuman_import.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "mocap/body/body_io.h"
#include "mocap/body/mesh_check.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// A unit octahedron, counter-clockwise seen from outside.
void Octahedron(Eigen::Matrix3Xd* vertices, Eigen::Matrix3Xi* triangles) {
  vertices->resize(3, 6);
  *vertices << 1, -1, 0, 0, 0, 0,  //
      0, 0, 1, -1, 0, 0,           //
      0, 0, 0, 0, 1, -1;
  triangles->resize(3, 8);
  *triangles << 0, 2, 1, 3, 2, 0, 3, 1,  //
      2, 1, 3, 0, 0, 3, 1, 2,            //
      4, 4, 4, 4, 5, 5, 5, 5;
}

Eigen::Matrix3Xi DropColumns(const Eigen::Matrix3Xi& m, int first, int count) {
  Eigen::Matrix3Xi out(3, m.cols() - count);
  int c = 0;
  for (int i = 0; i < m.cols(); ++i) {
    if (i < first || i >= first + count) out.col(c++) = m.col(i);
  }
  return out;
}

TEST(FillBoundaryLoopsTest, ClosesHolesWithOutwardFans) {
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi t;
  Octahedron(&v, &t);
  ASSERT_TRUE(AnalyseMeshTopology(v, t).watertight());
  Eigen::Matrix3Xi closed = t;
  EXPECT_EQ(FillBoundaryLoops(&closed), 0);
  EXPECT_TRUE(closed == t);

  // One triangle missing: a 3-loop; two sharing an edge: a 4-loop; two touching at one vertex:
  // two 3-loops through that vertex.
  struct Case {
    int first, count, loops, added;
    bool same_shape;  // the fans restore the removed triangles
  };
  for (const Case& c : {Case{0, 1, 1, 1, true}, Case{0, 2, 1, 2, false}, Case{3, 2, 2, 2, true}}) {
    Eigen::Matrix3Xi holed = DropColumns(t, c.first, c.count);
    ASSERT_GT(AnalyseMeshTopology(v, holed).boundary_edges, 0);
    int added = -1;
    EXPECT_EQ(FillBoundaryLoops(&holed, &added), c.loops) << c.first;
    EXPECT_EQ(added, c.added);
    const MeshTopologyReport report = AnalyseMeshTopology(v, holed);
    EXPECT_TRUE(report.watertight()) << report.ToString();
    if (c.same_shape) {
      EXPECT_NEAR(report.volume, 4.0 / 3.0, 1e-12);
    }
  }
}

TEST(MeanValueCoordinatesTest, ReproduceLinearFunctions) {
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi t;
  Octahedron(&v, &t);
  // The centre of the symmetric octahedron: equal weights.
  const Eigen::VectorXd centre = MeanValueCoordinates(v, t, Eigen::Vector3d::Zero());
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(centre[i], 1.0 / 6.0, 1e-12) << i;
  // Off centre: the weights sum to 1 and give the point back, so an affine map of the mesh
  // (scale, then translation) moves the point by the same map.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.3, -0.2, 0.1), Eigen::Vector3d(-0.05, 0.4, -0.45)}) {
    const Eigen::VectorXd w = MeanValueCoordinates(v, t, p);
    EXPECT_NEAR(w.sum(), 1.0, 1e-12);
    EXPECT_LT((v * w - p).norm(), 1e-12) << p.transpose();
    Eigen::Matrix3Xd moved = 1.7 * v;
    moved.colwise() += Eigen::Vector3d(0.5, -2, 3);
    EXPECT_LT((moved * w - (1.7 * p + Eigen::Vector3d(0.5, -2, 3))).norm(), 1e-12);
  }
  // On a vertex and on a face.
  const Eigen::VectorXd at_vertex = MeanValueCoordinates(v, t, v.col(2));
  EXPECT_EQ(at_vertex[2], 1.0);
  const Eigen::Vector3d on_face = (v.col(0) + v.col(2) + v.col(4)) / 3.0;
  EXPECT_LT((v * MeanValueCoordinates(v, t, on_face) - on_face).norm(), 1e-9);
}

TEST(CmuMbBonePartTest, SidesAndUnknowns) {
  Part part;
  ASSERT_TRUE(CmuMbBonePart("LeftForeArm", &part));
  EXPECT_EQ(part, Part::kLeftForearm);
  ASSERT_TRUE(CmuMbBonePart("RThumb", &part));
  EXPECT_EQ(part, Part::kRightHand);
  ASSERT_TRUE(CmuMbBonePart("LeftShoulder", &part));
  EXPECT_EQ(part, Part::kChest);
  EXPECT_FALSE(CmuMbBonePart("Tail", &part));
}

// Ray parity along +X (a slightly tilted ray, so it misses edges and vertices).
bool Inside(const BodyModel& body, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 1e-3, 2e-3).normalized();
  int crossings = 0;
  for (int f = 0; f < body.num_triangles(); ++f) {
    const Eigen::Vector3d a = body.rest_vertices.col(body.triangles(0, f));
    const Eigen::Vector3d e1 = body.rest_vertices.col(body.triangles(1, f)) - a;
    const Eigen::Vector3d e2 = body.rest_vertices.col(body.triangles(2, f)) - a;
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-15) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double w = dir.dot(q) / det;
    if (w < 0 || u + w > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

int NearestVertex(const BodyModel& body, const Eigen::Vector3d& p) {
  int best = 0;
  (body.rest_vertices.colwise() - p).colwise().squaredNorm().minCoeff(&best);
  return best;
}

class MakeHumanImportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string data = testing::SharedDataDir();
    if (data.empty()) return;
    body_ = new BodyModel;
    summary_ = new MakeHumanImportSummary;
    status_ = new Status(ImportMakeHuman(data + "/makehuman", body_, summary_));
  }
  void SetUp() override {
    if (body_ == nullptr) GTEST_SKIP() << "../shared/data is absent";
    ASSERT_TRUE(status_->ok()) << status_->message();
  }
  static BodyModel* body_;
  static MakeHumanImportSummary* summary_;
  static Status* status_;
};
BodyModel* MakeHumanImportTest::body_ = nullptr;
MakeHumanImportSummary* MakeHumanImportTest::summary_ = nullptr;
Status* MakeHumanImportTest::status_ = nullptr;

TEST_F(MakeHumanImportTest, MeshIsTheClosedHm08Body) {
  const BodyModel& body = *body_;
  EXPECT_EQ(body.num_vertices(), 13380);
  // hm08's body is closed already: 13378 quads, nothing to fill.
  EXPECT_EQ(summary_->body_quads, 13378);
  EXPECT_EQ(summary_->holes_filled, 0);
  EXPECT_EQ(summary_->dropped_faces, 0);
  EXPECT_EQ(body.num_triangles(), 2 * 13378);
  const MeshTopologyReport topology = AnalyseMeshTopology(body.rest_vertices, body.triangles);
  EXPECT_TRUE(topology.watertight()) << topology.ToString();
  EXPECT_EQ(topology.euler_characteristic, 2);
  // A 1.67 m adult: about 55 litres.
  EXPECT_GT(topology.volume, 0.045);
  EXPECT_LT(topology.volume, 0.075);
  EXPECT_GT(summary_->height, 1.6);
  EXPECT_LT(summary_->height, 1.8);
  EXPECT_DOUBLE_EQ(body.rest_vertices.row(1).minCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(body.rest_vertices.row(1).maxCoeff(), summary_->height);
  // Symmetric about x = 0, facing +Z: the toes reach far in front of the ankles, the heels only
  // a little behind.
  EXPECT_NEAR(body.rest_vertices.row(0).maxCoeff(), -body.rest_vertices.row(0).minCoeff(), 1e-9);
  for (Part foot : {Part::kLeftFoot, Part::kRightFoot}) {
    const double ankle_z = body.skeleton.rest_joint_centre(foot).z();
    double front = -1e9, back = 1e9;
    for (int v = 0; v < body.num_vertices(); ++v) {
      if (body.labels[v] != PartIndex(foot)) continue;
      front = std::max(front, body.rest_vertices(2, v) - ankle_z);
      back = std::min(back, body.rest_vertices(2, v) - ankle_z);
    }
    EXPECT_GT(front, 0.12) << PartName(foot);
    EXPECT_GT(back, -0.08) << PartName(foot);
  }
  EXPECT_TRUE(body.Validate().ok());
}

TEST_F(MakeHumanImportTest, PartsAndWeights) {
  const BodyModel& body = *body_;
  std::array<int, kNumParts> count{};
  std::array<double, kNumParts> mean_x{};
  for (int v = 0; v < body.num_vertices(); ++v) {
    ++count[body.labels[v]];
    mean_x[body.labels[v]] += body.rest_vertices(0, v);
    // The label is the heaviest weight.
    EXPECT_EQ(body.labels[v], body.weights[v].parts[0]);
    EXPECT_GE(body.weights[v].weights[0], body.weights[v].weights[1]);
  }
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    EXPECT_GT(count[p], 50) << PartName(part);
    mean_x[p] /= count[p];
    const std::string name = PartName(part);
    if (name.rfind("left_", 0) == 0) {
      EXPECT_GT(mean_x[p], 0.05) << name;
    }
    if (name.rfind("right_", 0) == 0) {
      EXPECT_LT(mean_x[p], -0.05) << name;
    }
  }
}

TEST_F(MakeHumanImportTest, JointsSitInsideTheRightRegions) {
  const BodyModel& body = *body_;
  const Skeleton& s = body.skeleton;
  ASSERT_TRUE(s.Validate().ok());
  // The inside test itself: above the head, between the knees and beside the hips are outside.
  EXPECT_FALSE(Inside(body, Eigen::Vector3d(0, 2.0, 0)));
  EXPECT_FALSE(Inside(body, Eigen::Vector3d(0, 0.5, 0)));
  EXPECT_FALSE(Inside(body, Eigen::Vector3d(0.3, 0.9, 0)));
  EXPECT_TRUE(Inside(body, Eigen::Vector3d(0, 1.2, 0)));
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    const Eigen::Vector3d& j = s.rest_joint_centre(part);
    EXPECT_TRUE(Inside(body, j)) << JointName(part) << " " << j.transpose();
    // The nearest surface belongs to the part or to its parent.
    const Part near = PartFromIndex(body.labels[NearestVertex(body, j)]);
    Part parent = Part::kPelvis;
    ParentPart(part, &parent);
    EXPECT_TRUE(near == part || near == parent)
        << JointName(part) << " is nearest to " << PartName(near);
    const std::string name = JointName(part);
    if (name.rfind("left_", 0) == 0) {
      EXPECT_GT(j.x(), 0.05) << name;
    }
    if (name.rfind("right_", 0) == 0) {
      EXPECT_LT(j.x(), -0.05) << name;
    }
  }
  const int head_site = s.SiteIndex("head");
  ASSERT_GE(head_site, 0);
  const Eigen::Vector3d head = s.sites()[head_site].rest_position;
  EXPECT_TRUE(Inside(body, head));
  // Top to bottom along the body.
  const double heights[] = {head.y(),
                            s.rest_joint_centre(Part::kHead).y(),
                            s.rest_joint_centre(Part::kChest).y(),
                            s.rest_joint_centre(Part::kAbdomen).y(),
                            s.rest_joint_centre(Part::kPelvis).y(),
                            s.rest_joint_centre(Part::kLeftShank).y(),
                            s.rest_joint_centre(Part::kLeftFoot).y(),
                            0.0};
  for (int i = 0; i + 1 < 8; ++i) EXPECT_GT(heights[i], heights[i + 1]) << i;
  EXPECT_GT(s.rest_joint_centre(Part::kLeftUpperArm).y(),
            s.rest_joint_centre(Part::kLeftForearm).y());
  EXPECT_GT(s.rest_joint_centre(Part::kLeftForearm).y(), s.rest_joint_centre(Part::kLeftHand).y());
  EXPECT_EQ(s.rest_joint_centre(Part::kPelvis).x(), 0.0);
  EXPECT_EQ(s.rest_joint_centre(Part::kPelvis).z(), 0.0);
  EXPECT_EQ(s.sites().size(), 15u);
}

TEST_F(MakeHumanImportTest, WritesAndReadsBackAsAFolder) {
  const std::string dir = testing::MakeTempDir("makehuman") + "/hm08";
  ASSERT_TRUE(WriteBodyFolder(dir, *body_).ok());
  BodyModel read;
  const Status status = ReadBodyFolder(dir, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_TRUE(read.rest_vertices == body_->rest_vertices);
  EXPECT_TRUE(read.triangles == body_->triangles);
  EXPECT_EQ(read.labels, body_->labels);
  for (int p = 0; p < kNumParts; ++p) {
    EXPECT_EQ(read.skeleton.rest_joint_centre(PartFromIndex(p)),
              body_->skeleton.rest_joint_centre(PartFromIndex(p)));
  }
}

// Morph targets on the shared data's hm08 (docs/body_model.md, "MakeHuman import").
class MakeHumanMorphTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::SharedDataDir().empty()) GTEST_SKIP() << "../shared/data is absent";
    dir_ = testing::SharedDataDir() + "/makehuman";
    ASSERT_TRUE(ImportMakeHuman(dir_, &base_, &base_summary_).ok());
  }
  std::string TargetPath(const std::string& name) const {
    return dir_ + "/targets/" + name + ".target";
  }
  // Imports with the targets {name, weight} and the height; fails the test on error.
  void Import(const std::vector<std::pair<std::string, double>>& targets, double height,
              BodyModel* body, MakeHumanImportSummary* summary = nullptr) const {
    MakeHumanImportOptions options;
    for (const auto& [name, weight] : targets)
      options.targets.push_back({TargetPath(name), weight});
    options.height = height;
    const Status status = ImportMakeHuman(dir_, options, body, summary);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  std::vector<std::pair<int, Eigen::Vector3d>> Offsets(const std::string& name) const {
    std::vector<std::pair<int, Eigen::Vector3d>> offsets;
    EXPECT_TRUE(ReadMakeHumanTarget(TargetPath(name), base_summary_.obj_vertices, &offsets).ok());
    return offsets;
  }
  // Vertex v's move from the base body relative to vertex r's: the import's translation (feet on
  // the floor, root over the origin) cancels.
  Eigen::Vector3d RelativeMove(const BodyModel& body, int v, int r) const {
    return (body.rest_vertices.col(v) - base_.rest_vertices.col(v)) -
           (body.rest_vertices.col(r) - base_.rest_vertices.col(r));
  }
  // Joint centres relative to the root (linear in the targets' offsets).
  static Eigen::Vector3d FromRoot(const BodyModel& body, Part part) {
    return body.skeleton.rest_joint_centre(part) - body.skeleton.rest_joint_centre(Part::kPelvis);
  }
  // A body vertex that `offsets` leaves alone.
  int Unmoved(const std::vector<std::pair<int, Eigen::Vector3d>>& offsets) const {
    std::vector<char> listed(base_.num_vertices(), 0);
    for (const auto& [v, d] : offsets) {
      if (v < base_.num_vertices()) listed[v] = 1;
    }
    return static_cast<int>(std::find(listed.begin(), listed.end(), 0) - listed.begin());
  }

  std::string dir_;
  BodyModel base_;
  MakeHumanImportSummary base_summary_;
};

constexpr char kHeavyMan[] = "universal-male-old-averagemuscle-maxweight";
constexpr char kHeavyWoman[] = "universal-female-young-minmuscle-maxweight";
constexpr char kAfricanMan[] = "african-male-young";

TEST_F(MakeHumanMorphTest, TargetMovesVerticesByWeightTimesOffset) {
  const auto offsets = Offsets(kHeavyMan);
  const int reference = Unmoved(offsets);
  ASSERT_LT(reference, base_.num_vertices());
  // The body vertex the target moves most, and the number it moves at all.
  int most = -1, moved = 0;
  for (int i = 0; i < static_cast<int>(offsets.size()); ++i) {
    const auto& [v, d] = offsets[i];
    if (v >= base_.num_vertices() || d.isZero()) continue;
    ++moved;
    if (most < 0 || d.norm() > offsets[most].second.norm()) most = i;
  }
  ASSERT_GE(most, 0);
  const auto& [vertex, offset] = offsets[most];
  for (double weight : {1.0, 0.5, 0.25}) {
    BodyModel body;
    MakeHumanImportSummary summary;
    Import({{kHeavyMan, weight}}, 0.0, &body, &summary);
    // Decimetres in the file, metres in the body.
    EXPECT_LT((RelativeMove(body, vertex, reference) - 0.1 * weight * offset).norm(), 1e-12)
        << weight;
    EXPECT_EQ(summary.vertices_moved, moved);
    ASSERT_EQ(summary.targets.size(), 1u);
    EXPECT_EQ(summary.targets[0].vertices, static_cast<int>(offsets.size()));
    EXPECT_EQ(summary.targets[0].weight, weight);
    EXPECT_FALSE(summary.targets[0].moves_rig);
    EXPECT_EQ(summary.joints_carried, 15);
    EXPECT_EQ(summary.scale, 1.0);
    EXPECT_TRUE(body.Validate().ok());
  }
}

TEST_F(MakeHumanMorphTest, TwoTargetsAdd) {
  const double wa = 0.5, wb = 0.7;
  BodyModel a, b, both;
  MakeHumanImportSummary summary;
  Import({{kHeavyMan, wa}}, 0.0, &a);
  Import({{kAfricanMan, wb}}, 0.0, &b);
  Import({{kHeavyMan, wa}, {kAfricanMan, wb}}, 0.0, &both, &summary);
  ASSERT_EQ(summary.targets.size(), 2u);
  EXPECT_FALSE(summary.targets[0].moves_rig);  // weight and muscle: the joints follow the body
  EXPECT_TRUE(summary.targets[1].moves_rig);   // ethnic and age: MakeHuman moves the joint cubes
  // Each body vertex's move relative to vertex 0's (both targets move every vertex in common).
  std::vector<Eigen::Vector3d> da(base_.num_vertices(), Eigen::Vector3d::Zero()), db = da;
  for (const auto& [v, d] : Offsets(kHeavyMan)) {
    if (v < base_.num_vertices()) da[v] = d;
  }
  for (const auto& [v, d] : Offsets(kAfricanMan)) {
    if (v < base_.num_vertices()) db[v] = d;
  }
  int checked = 0;
  for (int v = 1; v < base_.num_vertices(); ++v) {
    if (da[v].isZero() || db[v].isZero()) continue;
    const Eigen::Vector3d expected = 0.1 * (wa * (da[v] - da[0]) + wb * (db[v] - db[0]));
    EXPECT_LT((RelativeMove(both, v, 0) - expected).norm(), 1e-12) << v;
    EXPECT_LT((RelativeMove(both, v, 0) - (RelativeMove(a, v, 0) + RelativeMove(b, v, 0))).norm(),
              1e-12);
    if (++checked == 200) break;
  }
  EXPECT_EQ(checked, 200);
  // The joints add too: the rig's cube motion and the carried motion are both linear.
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    const Eigen::Vector3d sum = FromRoot(a, part) + FromRoot(b, part) - FromRoot(base_, part);
    EXPECT_LT((FromRoot(both, part) - sum).norm(), 1e-12) << JointName(part);
  }
}

TEST_F(MakeHumanMorphTest, HeightScalesAboutTheFloor) {
  BodyModel morphed, scaled;
  MakeHumanImportSummary morphed_summary, summary;
  Import({{kHeavyMan, 1.0}}, 0.0, &morphed, &morphed_summary);
  Import({{kHeavyMan, 1.0}}, 1.85, &scaled, &summary);
  EXPECT_EQ(summary.morphed_height, morphed_summary.height);
  EXPECT_NEAR(summary.scale, 1.85 / morphed_summary.height, 1e-15);
  EXPECT_NEAR(summary.height, 1.85, 1e-3);
  EXPECT_NEAR(scaled.rest_vertices.row(1).maxCoeff(), 1.85, 1e-3);
  EXPECT_NEAR(scaled.rest_vertices.row(1).minCoeff(), 0.0, 1e-12);  // the feet stay on the floor
  EXPECT_EQ(scaled.skeleton.rest_joint_centre(Part::kPelvis).x(), 0.0);
  EXPECT_EQ(scaled.skeleton.rest_joint_centre(Part::kPelvis).z(), 0.0);
  EXPECT_LT((scaled.rest_vertices - summary.scale * morphed.rest_vertices).cwiseAbs().maxCoeff(),
            1e-12);
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    EXPECT_LT((scaled.skeleton.rest_joint_centre(part) -
               summary.scale * morphed.skeleton.rest_joint_centre(part))
                  .norm(),
              1e-12)
        << JointName(part);
  }
  // Bone lengths scale with it: knee to ankle, shoulder to shoulder.
  auto distance = [](const BodyModel& body, Part a, Part b) {
    return (body.skeleton.rest_joint_centre(a) - body.skeleton.rest_joint_centre(b)).norm();
  };
  EXPECT_NEAR(distance(scaled, Part::kLeftShank, Part::kLeftFoot),
              summary.scale * distance(morphed, Part::kLeftShank, Part::kLeftFoot), 1e-12);
  EXPECT_NEAR(distance(scaled, Part::kLeftUpperArm, Part::kRightUpperArm),
              summary.scale * distance(morphed, Part::kLeftUpperArm, Part::kRightUpperArm), 1e-12);
  // Also without targets, and a small person.
  BodyModel small;
  Import({}, 1.2, &small, &summary);
  EXPECT_NEAR(small.rest_vertices.row(1).maxCoeff(), 1.2, 1e-3);
  EXPECT_NEAR(small.rest_vertices.row(1).minCoeff(), 0.0, 1e-12);
}

// Extent of the body in a horizontal slab |y - centre| < 5 cm: the largest |x| and largest z.
void SlabExtent(const BodyModel& body, double centre, double* half_width, double* front) {
  *half_width = 0;
  *front = -1e9;
  for (int v = 0; v < body.num_vertices(); ++v) {
    const Eigen::Vector3d p = body.rest_vertices.col(v);
    if (std::abs(p.y() - centre) > 0.05 || std::abs(p.x()) > 0.25) continue;  // not the arms
    *half_width = std::max(*half_width, std::abs(p.x()));
    *front = std::max(*front, p.z());
  }
}

TEST_F(MakeHumanMorphTest, HeavyTargetsWidenTheBodyAndCarryTheJoints) {
  const Skeleton& s0 = base_.skeleton;
  // The old heavy man is a mild change (+7 % volume), the young heavy woman a large one (+71 %).
  struct Case {
    const char* name;
    double volume, hips, belly;  // least growth: volume ratio, hip half-width and belly (m)
  };
  for (const Case& c : {Case{kHeavyMan, 1.05, 0.01, 0.003}, Case{kHeavyWoman, 1.5, 0.03, 0.05}}) {
    const char* name = c.name;
    BodyModel heavy;
    MakeHumanImportSummary summary;
    Import({{name, 1.0}}, 0.0, &heavy, &summary);
    const Skeleton& s = heavy.skeleton;
    EXPECT_GT(AnalyseMeshTopology(heavy.rest_vertices, heavy.triangles).volume,
              c.volume * AnalyseMeshTopology(base_.rest_vertices, base_.triangles).volume)
        << name;
    EXPECT_NEAR(summary.height, base_summary_.height, 1e-9);  // weight targets keep the height
    // Wider hips, a belly further in front of the waist joint (each at its joint's height).
    double hips0, hips, front0, front, w, belly0, belly;
    SlabExtent(base_, s0.rest_joint_centre(Part::kPelvis).y(), &hips0, &front0);
    SlabExtent(heavy, s.rest_joint_centre(Part::kPelvis).y(), &hips, &front);
    EXPECT_GT(hips, hips0 + c.hips) << name;
    SlabExtent(base_, s0.rest_joint_centre(Part::kAbdomen).y(), &w, &belly0);
    SlabExtent(heavy, s.rest_joint_centre(Part::kAbdomen).y(), &w, &belly);
    EXPECT_GT(belly - s.rest_joint_centre(Part::kAbdomen).z(),
              belly0 - s0.rest_joint_centre(Part::kAbdomen).z() + c.belly)
        << name;
    // The hip joints move apart with the widened pelvis, the elbows out with the wider torso.
    EXPECT_GT(s.rest_joint_centre(Part::kLeftThigh).x(),
              s0.rest_joint_centre(Part::kLeftThigh).x() + 0.004)
        << name;
    EXPECT_LT(s.rest_joint_centre(Part::kRightThigh).x(),
              s0.rest_joint_centre(Part::kRightThigh).x() - 0.004)
        << name;
    EXPECT_GT(s.rest_joint_centre(Part::kLeftForearm).x(),
              s0.rest_joint_centre(Part::kLeftForearm).x() + 0.001)
        << name;
    EXPECT_EQ(summary.joints_carried, 15);
    // And every joint stays inside its part as on the base body.
    for (int p = 0; p < kNumParts; ++p) {
      const Part part = PartFromIndex(p);
      EXPECT_TRUE(Inside(heavy, s.rest_joint_centre(part))) << name << " " << JointName(part);
      const Part near =
          PartFromIndex(heavy.labels[NearestVertex(heavy, s.rest_joint_centre(part))]);
      Part parent = Part::kPelvis;
      ParentPart(part, &parent);
      EXPECT_TRUE(near == part || near == parent)
          << name << " " << JointName(part) << " is nearest to " << PartName(near);
    }
  }
}

// Every shipped target, in full and at half weight, gives a valid body with its joints inside
// the mesh.
TEST_F(MakeHumanMorphTest, EveryTargetGivesAValidBody) {
  for (const char* name : {"african-male-young", "asian-female-young", "caucasian-female-old",
                           "caucasian-male-old", "universal-female-young-maxmuscle-averageweight",
                           kHeavyWoman, kHeavyMan, "universal-male-young-minmuscle-minweight"}) {
    for (double weight : {1.0, 0.5}) {
      BodyModel body;
      MakeHumanImportSummary summary;
      Import({{name, weight}}, 0.0, &body, &summary);
      EXPECT_TRUE(body.Validate().ok()) << name << " " << weight;
      EXPECT_TRUE(AnalyseMeshTopology(body.rest_vertices, body.triangles).watertight());
      EXPECT_GT(summary.height, 1.3) << name << " " << weight;
      EXPECT_LT(summary.height, 2.1) << name << " " << weight;
      for (int p = 0; p < kNumParts; ++p) {
        const Part part = PartFromIndex(p);
        EXPECT_TRUE(Inside(body, body.skeleton.rest_joint_centre(part)))
            << name << " " << weight << " " << JointName(part);
      }
      if (std::string(name).rfind("universal", 0) == 0) {
        EXPECT_EQ(summary.joints_carried, 15) << name;
      } else {
        EXPECT_EQ(summary.joints_carried, 0) << name;
      }
    }
  }
}

// Target files: comments and blank lines skipped; every bad line named by file and line.
TEST(ReadMakeHumanTargetTest, ReadsOffsetsAndNamesBadLines) {
  const std::string dir = testing::MakeTempDir("makehuman_target");
  const std::string path = dir + "/t.target";
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  std::vector<std::pair<int, Eigen::Vector3d>> offsets;
  write("# a comment\n\n3 .5 -1 0\r\n  # indented comment\n0 0 0 2e-1\n");
  ASSERT_TRUE(ReadMakeHumanTarget(path, 4, &offsets).ok());
  ASSERT_EQ(offsets.size(), 2u);
  EXPECT_EQ(offsets[0].first, 3);
  EXPECT_EQ(offsets[0].second, Eigen::Vector3d(0.5, -1, 0));
  EXPECT_EQ(offsets[1].first, 0);
  EXPECT_EQ(offsets[1].second, Eigen::Vector3d(0, 0, 0.2));
  struct Case {
    std::string text, what;
  };
  for (const Case& c : {Case{"# x\n1 0 0\n", "t.target:2: expected 'index dx dy dz'"},
                        Case{"1 0 0 0 0\n", "t.target:1: expected 'index dx dy dz'"},
                        Case{"0 0 0 0\n1 0 nan 0\n", "t.target:2: bad offset 'nan'"},
                        Case{"1 0 0 x\n", "t.target:1: bad offset 'x'"},
                        Case{"1 0 0 inf\n", "t.target:1: bad offset 'inf'"},
                        Case{"one 0 0 0\n", "t.target:1: bad vertex index 'one'"},
                        Case{"-1 0 0 0\n", "t.target:1: bad vertex index '-1'"},
                        Case{"0 0 0 0\n\n4 0 0 1\n",
                             "t.target:3: vertex index 4 beyond the 4 "
                             "vertices of base.obj"},
                        Case{"2 0 0 0\n2 1 0 0\n", "t.target:2: vertex 2 listed twice"},
                        Case{"# only comments\n", "t.target: no vertex offsets"}}) {
    write(c.text);
    const Status status = ReadMakeHumanTarget(path, 4, &offsets);
    ASSERT_FALSE(status.ok()) << c.text;
    EXPECT_NE(status.message().find(dir + "/" + c.what), std::string::npos) << status.message();
    EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
  }
  const Status missing = ReadMakeHumanTarget(dir + "/none.target", 4, &offsets);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find(dir + "/none.target"), std::string::npos) << missing.message();
}

TEST(MakeHumanImportOptionsTest, WeightAndHeightRanges) {
  MakeHumanImportOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.targets = {{"a.target", 1.0}, {"b.target", 0.0}, {"c.target", 0.5}};
  EXPECT_TRUE(options.Validate().ok()) << options.Validate().message();
  for (double bad : {1.5, -1.0, -0.01, std::nan("")}) {
    options.targets[1].weight = bad;
    const Status status = options.Validate();
    EXPECT_FALSE(status.ok()) << bad;
    EXPECT_NE(status.message().find("b.target"), std::string::npos) << status.message();
  }
  options.targets.clear();
  for (double height : {1.0, 1.85, 2.5}) {
    options.height = height;
    EXPECT_TRUE(options.Validate().ok()) << height;
  }
  for (double height : {0.99, 2.6, -1.7, std::nan("")}) {
    options.height = height;
    const Status status = options.Validate();
    EXPECT_FALSE(status.ok()) << height;
    EXPECT_NE(status.message().find("height"), std::string::npos) << status.message();
  }
}

// Bad input folders give one-line errors naming the file (small synthetic files, no shared data).
TEST(MakeHumanImportErrorsTest, NamesTheFile) {
  const std::string dir = testing::MakeTempDir("makehuman_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
  };
  BodyModel body;
  auto expect = [&](const std::string& file, const std::string& what) {
    const Status status = ImportMakeHuman(dir, &body);
    ASSERT_FALSE(status.ok()) << what;
    EXPECT_NE(status.message().find(dir + "/" + file), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(what), std::string::npos) << status.message();
    EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
  };
  expect("base.obj", "no such file");
  write("base.obj", "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 x\n");
  expect("base.obj", "base.obj:6: bad vertex");
  write("base.obj",
        "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nv 5 5 5\n"
        "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 1 4 6\nf 4 2 6\nf 2 3 6\nf 1 2 9\n");
  expect("base.obj", "face vertex 9 out of range");
  write("base.obj",
        "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nv 5 5 5\n"
        "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 1 4 6\nf 4 2 6\nf 2 3 6\n");
  expect("basemesh_vertex_groups.json", "no such file");
  write("basemesh_vertex_groups.json", "{\"body\": [[0, 5]], \"joint-x\": [[6, 6]]");
  expect("basemesh_vertex_groups.json", "bad JSON");
  write("basemesh_vertex_groups.json", "{\"body\": [[0, 9]]}");
  std::filesystem::create_directory(dir + "/rigs");
  write("rigs/rig.cmu_mb.json", "{}");
  write("rigs/weights.cmu_mb.json", "{\"weights\": {\"Spleen\": [[0, 1.0]]}}");
  expect("basemesh_vertex_groups.json", "outside the 7 vertices");
  write("basemesh_vertex_groups.json", "{\"body\": [[0, 5]], \"joint-x\": [[6, 6]]}");
  expect("rigs/weights.cmu_mb.json", "unknown cmu_mb bone 'Spleen'");
  write("rigs/weights.cmu_mb.json", "{\"weights\": {\"Hips\": [[70, 1.0]]}}");
  expect("rigs/weights.cmu_mb.json", "vertex 70 outside base.obj");
  write("rigs/weights.cmu_mb.json", "{\"weights\": {\"Hips\": [[0, 1.0]]}}");
  expect("rigs/weights.cmu_mb.json", "body vertex 1 has no skinning weight");
  write("rigs/weights.cmu_mb.json",
        "{\"weights\": {\"Hips\": [[0, 1], [1, 1], [2, 1], [3, 1], [4, 1], [5, 1]]}}");
  expect("rigs/rig.cmu_mb.json", "no bone 'LowerBack'");
  // A target indexing past base.obj's 7 vertices: named by file and line, before anything else.
  write("t.target", "# moves\n6 0 0 1\n7 0 0 1\n");
  MakeHumanImportOptions options;
  options.targets.push_back({dir + "/t.target", 0.5});
  const Status status = ImportMakeHuman(dir, options, &body);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(dir + "/t.target:3: vertex index 7 beyond the 7 vertices"),
            std::string::npos)
      << status.message();
  options.targets[0] = {dir + "/missing.target", 1.0};
  const Status missing = ImportMakeHuman(dir, options, &body);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find(dir + "/missing.target: no such file"), std::string::npos)
      << missing.message();
  options.targets[0] = {dir + "/t.target", 3.0};
  const Status weight = ImportMakeHuman(dir, options, &body);
  ASSERT_FALSE(weight.ok());
  EXPECT_NE(weight.message().find("weight 3 is not in [0, 1]"), std::string::npos)
      << weight.message();
}

}  // namespace
}  // namespace mocap
