#include "mocap/body/makehuman_import.h"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <string>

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
}

}  // namespace
}  // namespace mocap
