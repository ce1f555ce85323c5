// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized at -O2 (a false positive
// in its headers, reported where the templates are instantiated, so it cannot be scoped).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "mocap/body/body_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <glog/logging.h>
#include <gtest/gtest.h>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

// A small valid body that does not depend on the template generator: the default skeleton, a
// subdivided octahedron (a closed sphere, 1026 vertices) stretched to a body-sized ellipsoid,
// labels by the nearest joint and four irregular weights per vertex (so that float round trips
// are really exercised).
BodyModel MakeSmallBody() {
  BodyModel body;
  std::vector<Eigen::Vector3d> v = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  std::vector<Eigen::Vector3i> t = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {0, 3, 5}, {3, 1, 5}, {1, 2, 5}};
  for (int level = 0; level < 4; ++level) {
    std::map<std::pair<int, int>, int> midpoints;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return midpoints[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> finer;
    for (const Eigen::Vector3i& f : t) {
      const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      finer.insert(finer.end(), {{f[0], ab, ca}, {ab, f[1], bc}, {ca, bc, f[2]}, {ab, bc, ca}});
    }
    t = finer;
  }
  body.rest_vertices.resize(3, v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    body.rest_vertices.col(i) =
        Eigen::Vector3d(0.3, 0.9, 0.15).cwiseProduct(v[i]) + Eigen::Vector3d(0, 0.9, 0);
  }
  body.triangles.resize(3, t.size());
  for (size_t i = 0; i < t.size(); ++i) body.triangles.col(i) = t[i];
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < body.num_vertices(); ++i) {
    int nearest = 0;
    for (int p = 1; p < kNumParts; ++p) {
      const Eigen::Vector3d x = body.rest_vertices.col(i);
      if ((body.skeleton.rest_joint_centre(PartFromIndex(p)) - x).norm() <
          (body.skeleton.rest_joint_centre(PartFromIndex(nearest)) - x).norm()) {
        nearest = p;
      }
    }
    SkinWeights w;
    double raw[4] = {2.0 + uniform(random), uniform(random), uniform(random), 0.0};
    const double sum = raw[0] + raw[1] + raw[2];
    w.parts = {static_cast<uint8_t>(nearest), static_cast<uint8_t>((nearest + 1) % kNumParts),
               static_cast<uint8_t>((nearest + 5) % kNumParts), 0};
    for (int k = 0; k < 4; ++k) w.weights[k] = static_cast<float>(raw[k] / sum);
    body.weights.push_back(w);
    body.labels.push_back(static_cast<uint8_t>(nearest));
  }
  const Status status = body.Validate();
  CHECK(status.ok()) << status.message();
  return body;
}

const BodyModel& SmallBody() {
  static const BodyModel* body = new BodyModel(MakeSmallBody());
  return *body;
}

std::string Slurp(const std::string& path) {
  std::string text;
  CHECK(ReadFile(path, &text).ok()) << path;
  return text;
}

void Spit(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  CHECK(out.good()) << path;
}

// Replaces the first occurrence of `from` (which must be present).
std::string ReplaceOnce(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  CHECK_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

void ExpectSameBody(const BodyModel& a, const BodyModel& b) {
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    EXPECT_EQ(a.skeleton.rest_joint_centre(part), b.skeleton.rest_joint_centre(part)) << p;
  }
  ASSERT_EQ(a.skeleton.dofs().size(), b.skeleton.dofs().size());
  for (size_t i = 0; i < a.skeleton.dofs().size(); ++i) {
    const Dof& x = a.skeleton.dofs()[i];
    const Dof& y = b.skeleton.dofs()[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.type, y.type) << x.name;
    EXPECT_EQ(x.part, y.part) << x.name;
    EXPECT_EQ(x.axis, y.axis) << x.name;  // bit for bit
    EXPECT_EQ(x.lower, y.lower) << x.name;
    EXPECT_EQ(x.upper, y.upper) << x.name;
  }
  ASSERT_EQ(a.skeleton.sites().size(), b.skeleton.sites().size());
  for (size_t i = 0; i < a.skeleton.sites().size(); ++i) {
    EXPECT_EQ(a.skeleton.sites()[i].name, b.skeleton.sites()[i].name);
    EXPECT_EQ(a.skeleton.sites()[i].part, b.skeleton.sites()[i].part);
    EXPECT_EQ(a.skeleton.sites()[i].rest_position, b.skeleton.sites()[i].rest_position);
  }
  EXPECT_TRUE(a.rest_vertices == b.rest_vertices);
  EXPECT_TRUE(a.triangles == b.triangles);
  ASSERT_EQ(a.weights.size(), b.weights.size());
  for (size_t v = 0; v < a.weights.size(); ++v) {
    ASSERT_EQ(a.weights[v].parts, b.weights[v].parts) << v;
    ASSERT_EQ(a.weights[v].weights, b.weights[v].weights) << v;
  }
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.confidence, b.confidence);  // bit for bit
}

TEST(BodyIoTest, RoundTripIsExact) {
  const std::string dir = testing::MakeTempDir("body_io") + "/body";
  ASSERT_TRUE(WriteBodyFolder(dir, SmallBody()).ok());
  EXPECT_TRUE(fs::is_regular_file(dir + "/skeleton.yaml"));
  EXPECT_TRUE(fs::is_regular_file(dir + "/mesh.ply"));
  EXPECT_TRUE(fs::is_regular_file(dir + "/skinning.csv"));
  BodyModel read;
  const Status status = ReadBodyFolder(dir, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  ExpectSameBody(SmallBody(), read);
}

// The file carries every number: a skeleton that differs from any generated one comes back.
TEST(BodyIoTest, RoundTripKeepsEditedSkeleton) {
  BodyModel body = SmallBody();
  Dof& hinge = body.skeleton.mutable_dof(body.skeleton.DofIndex("left_knee_twist"));
  hinge.lower = -std::numeric_limits<double>::infinity();
  hinge.upper = 0.1 + 0.2;  // not exactly 0.3: needs all 17 digits
  hinge.axis = Eigen::Vector3d(1, 2, 3).normalized();
  body.skeleton.set_rest_joint_centre(Part::kHead, Eigen::Vector3d(1e-300, 1.0 / 3.0, -0.0));
  std::vector<Site> sites = body.skeleton.sites();
  sites.push_back({"nose_tip", Part::kHead, Eigen::Vector3d(0.01, 1.6, 0.1)});
  body.skeleton.set_sites(sites);
  body.weights[0].weights = {0.1f, 0.2f, 0.3f, 0.4f};
  body.weights[0].parts = {3, 2, 1, 0};
  ASSERT_TRUE(body.Validate().ok());

  const std::string dir = testing::MakeTempDir("body_io") + "/edited";
  ASSERT_TRUE(WriteBodyFolder(dir, body).ok());
  BodyModel read;
  const Status status = ReadBodyFolder(dir, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  ExpectSameBody(body, read);
  EXPECT_NE(Slurp(dir + "/skeleton.yaml").find("lower: -.inf"), std::string::npos);
}

// The optional confidence.csv: written only when the body has confidences, read back bit for
// bit, absent = empty; a bad file is an error naming it.
TEST(BodyIoTest, ConfidenceRoundTripAndErrors) {
  const std::string root = testing::MakeTempDir("body_io_confidence");
  ASSERT_TRUE(WriteBodyFolder(root + "/plain", SmallBody()).ok());
  EXPECT_FALSE(fs::exists(root + "/plain/confidence.csv"));
  BodyModel read;
  ASSERT_TRUE(ReadBodyFolder(root + "/plain", &read).ok());
  EXPECT_TRUE(read.confidence.empty());
  EXPECT_EQ(read.VertexConfidence(3), 1.0f);

  BodyModel body = SmallBody();
  std::mt19937 random(3);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (int v = 0; v < body.num_vertices(); ++v) body.confidence.push_back(uniform(random));
  body.confidence[0] = 0.0f;
  body.confidence[1] = 1.0f;
  body.confidence[2] = 0.1f + 0.2f;
  ASSERT_TRUE(body.Validate().ok());
  const std::string dir = root + "/scanned";
  ASSERT_TRUE(WriteBodyFolder(dir, body).ok());
  ASSERT_TRUE(fs::is_regular_file(dir + "/confidence.csv"));
  Status status = ReadBodyFolder(dir, &read);
  ASSERT_TRUE(status.ok()) << status.message();
  ExpectSameBody(body, read);
  // Rewriting a scanned folder with a plain body replaces it (confidence.csv is a body file).
  ASSERT_TRUE(WriteBodyFolder(dir, SmallBody()).ok());
  EXPECT_FALSE(fs::exists(dir + "/confidence.csv"));
  ASSERT_TRUE(WriteBodyFolder(dir, body).ok());

  const std::string good = Slurp(dir + "/confidence.csv");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {ReplaceOnce(good, "\n1,", "\n7,"), "was expected"},
      {ReplaceOnce(good, "\n0,0\n", "\n0,1.5\n"), "outside [0, 1]"},
      {ReplaceOnce(good, "\n0,0\n", "\n0,nan\n"), "confidence.csv"},
      {"vertex,confidence\n0,0.5\n", "rows for the"},
      {"vertex,value\n", "confidence"}};
  for (const auto& [text, expected] : bad) {
    Spit(dir + "/confidence.csv", text);
    status = ReadBodyFolder(dir, &read);
    ASSERT_FALSE(status.ok()) << text.substr(0, 40);
    EXPECT_NE(status.message().find("confidence.csv"), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(expected), std::string::npos) << status.message();
  }

  body.confidence.pop_back();
  EXPECT_FALSE(body.Validate().ok());
  body.confidence.push_back(std::numeric_limits<float>::quiet_NaN());
  status = body.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("confidence"), std::string::npos) << status.message();
  body.confidence.back() = -0.1f;
  EXPECT_FALSE(body.Validate().ok());
}

TEST(BodyIoTest, ReplacesBodyFolderAndLeavesNoTemporaries) {
  const std::string parent = testing::MakeTempDir("body_io");
  const std::string dir = parent + "/body";
  ASSERT_TRUE(WriteBodyFolder(dir, SmallBody()).ok());
  BodyModel moved = SmallBody();
  moved.rest_vertices.row(1).array() += 0.5;
  ASSERT_TRUE(WriteBodyFolder(dir + "/", moved).ok());  // a trailing slash names the same folder
  BodyModel read;
  ASSERT_TRUE(ReadBodyFolder(dir, &read).ok());
  EXPECT_TRUE(read.rest_vertices == moved.rest_vertices);
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(parent)) {
    EXPECT_EQ(entry.path().filename(), "body");
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  // An empty folder is fine too, and missing parents are created.
  fs::create_directory(parent + "/empty");
  EXPECT_TRUE(WriteBodyFolder(parent + "/empty", SmallBody()).ok());
  EXPECT_TRUE(WriteBodyFolder(parent + "/a/b/c", SmallBody()).ok());
  EXPECT_TRUE(fs::is_regular_file(parent + "/a/b/c/mesh.ply"));
}

TEST(BodyIoTest, RefusesToOverwriteOtherFolders) {
  const std::string parent = testing::MakeTempDir("body_io");
  const std::string dir = parent + "/photos";
  fs::create_directory(dir);
  Spit(dir + "/holiday.jpg", "precious");
  Status status = WriteBodyFolder(dir, SmallBody());
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("holiday.jpg"), std::string::npos) << status.message();
  EXPECT_EQ(Slurp(dir + "/holiday.jpg"), "precious");

  // A body folder with a stranger in it is not overwritten either.
  const std::string body_dir = parent + "/body";
  ASSERT_TRUE(WriteBodyFolder(body_dir, SmallBody()).ok());
  Spit(body_dir + "/notes.txt", "mine");
  EXPECT_FALSE(WriteBodyFolder(body_dir, SmallBody()).ok());
  EXPECT_EQ(Slurp(body_dir + "/notes.txt"), "mine");

  Spit(parent + "/file", "x");
  EXPECT_FALSE(WriteBodyFolder(parent + "/file", SmallBody()).ok());
  EXPECT_EQ(Slurp(parent + "/file"), "x");
  // Nothing temporary is left behind by the refusals.
  for (const auto& entry : fs::directory_iterator(parent)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
}

TEST(BodyIoTest, InvalidBodyIsNotWritten) {
  BodyModel body = SmallBody();
  body.labels.pop_back();
  const std::string dir = testing::MakeTempDir("body_io") + "/bad";
  const Status status = WriteBodyFolder(dir, body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("part labels"), std::string::npos) << status.message();
  EXPECT_FALSE(fs::exists(dir));
}

TEST(BodyIoTest, RefusesSiteNamesItCannotWrite) {
  for (const char* name : {"null", "two words", "-x", ""}) {
    BodyModel body = SmallBody();
    std::vector<Site> sites = body.skeleton.sites();
    sites.push_back({name, Part::kHead, Eigen::Vector3d::Zero()});
    body.skeleton.set_sites(sites);
    const std::string dir = testing::MakeTempDir("body_io") + "/body";
    const Status status = WriteBodyFolder(dir, body);
    EXPECT_FALSE(status.ok()) << name;
    EXPECT_NE(status.message().find("site name"), std::string::npos) << status.message();
    EXPECT_FALSE(fs::exists(dir)) << name;
  }
}

// Our mesh.ply is a standard PLY: OpenMesh's reader sees the same vertices in the same order.
TEST(BodyIoTest, MeshReadsInOpenMeshInOrder) {
  const std::string dir = testing::MakeTempDir("body_io") + "/body";
  ASSERT_TRUE(WriteBodyFolder(dir, SmallBody()).ok());
  OpenMesh::TriMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, dir + "/mesh.ply", options));
  const BodyModel& body = SmallBody();
  ASSERT_EQ(static_cast<int>(mesh.n_vertices()), body.num_vertices());
  ASSERT_EQ(static_cast<int>(mesh.n_faces()), body.num_triangles());
  for (int v = 0; v < body.num_vertices(); ++v) {
    const auto p = mesh.point(mesh.vertex_handle(v));
    // OpenMesh's PLY reader goes through float.
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(p[k], body.rest_vertices(k, v), 1e-6) << v;
  }
  for (int f = 0; f < body.num_triangles(); ++f) {
    int k = 0;
    for (auto vh : mesh.fv_range(mesh.face_handle(f))) {
      ASSERT_EQ(vh.idx(), body.triangles(k++, f)) << f;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// PLY reader

const char kAsciiHeader[] =
    "ply\r\n"
    "format ascii 1.0\r\n"
    "comment made by hand\r\n"
    "element vertex 4\r\n"
    "property float x\r\n"
    "property uchar red\r\n"
    "property float y\r\n"
    "property float z\r\n"
    "element face 2\r\n"
    "property list uchar int vertex_indices\r\n"
    "property int flags\r\n"
    "element edge 1\r\n"
    "property int vertex1\r\n"
    "property int vertex2\r\n"
    "end_header\r\n";

TEST(PlyTest, ReadsAsciiWithExtraPropertiesInOrder) {
  const std::string path = testing::MakeTempDir("ply") + "/m.ply";
  Spit(path, std::string(kAsciiHeader) +
                 "0 255 0 0\n1 0 0 0\n0 0 1 0\n0.5 7 0.25 -1e-3\n3 0 1 2 9\n3 3 2 1 9\n0 1\n");
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi f;
  const Status status = ReadPlyMesh(path, &v, &f);
  ASSERT_TRUE(status.ok()) << status.message();
  ASSERT_EQ(v.cols(), 4);
  EXPECT_EQ(v.col(3), Eigen::Vector3d(0.5, 0.25, -1e-3));
  ASSERT_EQ(f.cols(), 2);
  EXPECT_EQ(f.col(1), Eigen::Vector3i(3, 2, 1));
}

TEST(PlyTest, ReadsBigEndian) {
  std::string data =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double "
      "y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  auto put = [&](const void* p, int n) {
    const char* c = static_cast<const char*>(p);
    for (int i = n - 1; i >= 0; --i) data.push_back(c[i]);
  };
  for (double x : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.125}) put(&x, 8);
  data.push_back(3);
  for (uint32_t i : {2u, 1u, 0u}) put(&i, 4);
  const std::string path = testing::MakeTempDir("ply") + "/m.ply";
  Spit(path, data);
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi f;
  const Status status = ReadPlyMesh(path, &v, &f);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(v(2, 2), 0.125);
  EXPECT_EQ(f.col(0), Eigen::Vector3i(2, 1, 0));
}

// Each malformed mesh is an error naming the file, never a crash or a hang.
TEST(PlyTest, RejectsMalformedMeshes) {
  const std::string dir = testing::MakeTempDir("ply");
  const std::string good_path = dir + "/good.ply";
  Eigen::Matrix3Xd v(3, 4);
  v << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3Xi f(3, 4);
  f << 0, 0, 1, 2, 2, 1, 2, 0, 1, 3, 3, 3;
  ASSERT_TRUE(WritePlyMesh(good_path, v, f).ok());
  const std::string good = Slurp(good_path);
  Eigen::Matrix3Xd rv;
  Eigen::Matrix3Xi rf;
  ASSERT_TRUE(ReadPlyMesh(good_path, &rv, &rf).ok());
  EXPECT_TRUE(rv == v);
  EXPECT_TRUE(rf == f);

  const size_t data_start = good.find("end_header\n") + 11;
  const std::string ascii_good = std::string(kAsciiHeader) +
                                 "0 255 0 0\n1 0 0 0\n0 0 1 0\n0.5 7 0.25 -1e-3\n3 0 1 2 9\n"
                                 "3 3 2 1 9\n0 1\n";
  struct Case {
    std::string name;
    std::string text;
    std::string expect;
  };
  std::string bad_index = good;
  bad_index[good.size() - 12] = 9;  // the last triangle's first index
  std::string nan_vertex = good;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(&nan_vertex[data_start + 8], &nan, 8);
  const Case cases[] = {
      {"empty", "", "not a PLY file"},
      {"not_ply", "solid cube\n", "not a PLY file"},
      {"no_end_header", "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"},
      {"truncated_binary", good.substr(0, good.size() - 5), "truncated"},
      {"truncated_in_header_counts", good.substr(0, data_start + 10), "truncated"},
      {"trailing_data", good + "xyz", "after the last element"},
      {"huge_count", ReplaceOnce(good, "element vertex 4", "element vertex 2000000000"),
       "truncated"},
      {"bad_index", bad_index, "vertex index 9"},
      {"nan_vertex", nan_vertex, "non-finite"},
      {"quad", ReplaceOnce(ascii_good, "3 3 2 1 9", "4 3 2 1 0 9"), "4 vertices"},
      {"huge_list", ReplaceOnce(ascii_good, "3 3 2 1 9", "4000000000 3 2 1 9"), "truncated"},
      {"negative_index", ReplaceOnce(ascii_good, "3 3 2 1 9", "3 3 -2 1 9"), "vertex index -2"},
      {"ascii_garbage", ReplaceOnce(ascii_good, "0.5 7", "0.5x 7"), "malformed"},
      {"ascii_short", ascii_good.substr(0, ascii_good.size() - 6), "truncated"},
      {"no_z", ReplaceOnce(ascii_good, "property float z", "property float w"), "x, y or z"},
      {"no_faces", ReplaceOnce(ascii_good, "element face", "element facet"), "no face element"},
      {"bad_format", ReplaceOnce(good, "binary_little_endian", "binary_middle_endian"),
       "unknown encoding"},
      {"bad_type", ReplaceOnce(good, "property double x", "property quad x"), "bad property"},
  };
  for (const Case& c : cases) {
    const std::string path = dir + "/" + c.name + ".ply";
    Spit(path, c.text);
    const Status status = ReadPlyMesh(path, &rv, &rf);
    ASSERT_FALSE(status.ok()) << c.name;
    EXPECT_NE(status.message().find(path), std::string::npos) << c.name << ": " << status.message();
    EXPECT_NE(status.message().find(c.expect), std::string::npos)
        << c.name << ": " << status.message();
  }
  EXPECT_FALSE(ReadPlyMesh(dir + "/missing.ply", &rv, &rf).ok());
}

// Random truncations and byte changes: every read ends, and whatever it accepts is consistent.
TEST(PlyTest, SurvivesRandomCorruption) {
  const std::string dir = testing::MakeTempDir("ply_fuzz");
  const BodyModel& body = SmallBody();
  ASSERT_TRUE(WritePlyMesh(dir + "/binary.ply", body.rest_vertices, body.triangles).ok());
  std::string ascii = std::string(kAsciiHeader) +
                      "0 255 0 0\n1 0 0 0\n0 0 1 0\n0.5 7 0.25 -1e-3\n3 0 1 2 9\n3 3 2 1 9\n0 1\n";
  const std::string originals[] = {Slurp(dir + "/binary.ply"), ascii};
  std::mt19937 random(11);
  int accepted = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string text = originals[trial % 2];
    if (trial % 4 < 2) {
      text.resize(std::uniform_int_distribution<size_t>(0, text.size() - 1)(random));
    } else {
      // Changes concentrated in the header and the first records, where they do most harm.
      const size_t span = std::min<size_t>(text.size(), 600);
      for (int k = 0; k < 3; ++k) {
        text[std::uniform_int_distribution<size_t>(0, span - 1)(random)] =
            static_cast<char>(std::uniform_int_distribution<int>(0, 255)(random));
      }
    }
    const std::string path = dir + "/t.ply";
    Spit(path, text);
    Eigen::Matrix3Xd v;
    Eigen::Matrix3Xi f;
    const Status status = ReadPlyMesh(path, &v, &f);
    if (!status.ok()) {
      EXPECT_EQ(status.message().rfind(path, 0), 0u) << status.message();
      continue;
    }
    ++accepted;
    EXPECT_TRUE(v.allFinite());
    if (f.size() > 0) {
      EXPECT_GE(f.minCoeff(), 0);
      EXPECT_LT(f.maxCoeff(), v.cols());
    }
  }
  EXPECT_LT(accepted, 200);
}

// ---------------------------------------------------------------------------------------------
// Malformed body folders

class BadFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("body_io_bad") + "/body";
    ASSERT_TRUE(WriteBodyFolder(dir_, SmallBody()).ok());
  }

  // Edits one file of the good folder and expects ReadBodyFolder to fail with a message that
  // names that file and contains `expect`.
  void ExpectFailure(const std::string& file, const std::function<std::string(std::string)>& edit,
                     const std::string& expect) {
    const std::string path = dir_ + "/" + file;
    const std::string original = Slurp(path);
    Spit(path, edit(original));
    BodyModel body = SmallBody();
    body.labels.assign(3, 0);  // a marker: a failed read must leave *body alone
    const Status status = ReadBodyFolder(dir_, &body);
    EXPECT_FALSE(status.ok()) << expect;
    EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(expect), std::string::npos) << status.message();
    EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
    EXPECT_EQ(body.labels.size(), 3u);
    Spit(path, original);
  }

  std::function<std::string(std::string)> Replace(const std::string& from, const std::string& to) {
    return [from, to](std::string text) { return ReplaceOnce(std::move(text), from, to); };
  }

  std::string dir_;
};

TEST_F(BadFolderTest, MissingFolderAndFiles) {
  BodyModel body;
  Status status = ReadBodyFolder(dir_ + "_nope", &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find(dir_ + "_nope"), std::string::npos);
  for (const char* file : {"skeleton.yaml", "mesh.ply", "skinning.csv"}) {
    const std::string path = dir_ + "/" + file;
    const std::string original = Slurp(path);
    fs::remove(path);
    status = ReadBodyFolder(dir_, &body);
    EXPECT_FALSE(status.ok()) << file;
    EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
    Spit(path, original);
  }
  EXPECT_TRUE(ReadBodyFolder(dir_, &body).ok());
}

TEST_F(BadFolderTest, SkeletonYaml) {
  const std::string f = "skeleton.yaml";
  ExpectFailure(
      f, [](std::string) { return std::string("parts: [\n  {name: pelvis"); }, "bad YAML");
  ExpectFailure(
      f, [](std::string) { return std::string(""); }, "expected a map");
  ExpectFailure(f, Replace("format: libmocap-body", "format: smpl"), "format is 'smpl'");
  ExpectFailure(f, Replace("version: 1", "version: 2"), "unsupported version 2");
  ExpectFailure(f, Replace("{name: abdomen", "{name: belly"), "unknown part 'belly'");
  ExpectFailure(f, Replace("{name: abdomen", "{name: pelvis"), "appears twice");
  ExpectFailure(f, Replace("parent: pelvis, joint: waist", "parent: chest, joint: waist"),
                "must have parent 'pelvis'");
  ExpectFailure(f, Replace("joint: waist", "joint: hip"), "expected 'waist'");
  ExpectFailure(f, Replace("rest_joint_centre: [", "rest_joint_centre: [.nan, "),
                "list of 3 numbers");
  ExpectFailure(f, Replace("rest_joint_centre: [", "rest_joint_centre: [.nan, 0, 0], x: ["),
                "unknown key 'x'");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t at = text.find("rest_joint_centre: [") + 20;
        const size_t end = text.find(']', at);
        return text.replace(at, end - at, ".nan, 1, 2");
      },
      "not a finite number");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t at = text.find("  - {name: waist_flexion");
        const size_t end = text.find('\n', at);
        return text.erase(at, end - at + 1);
      },
      "35 DoFs");
  ExpectFailure(f, Replace("{name: waist_flexion", "{name: waist_bend"), "fixed layout");
  ExpectFailure(f, Replace("{name: root_tx, type: translation", "{name: root_tx, type: hinge"),
                "must have type translation");
  ExpectFailure(f, Replace("type: hinge, part: abdomen", "type: hinge, part: chest"),
                "must be on part 'abdomen'");
  ExpectFailure(f, Replace("type: hinge, part: abdomen", "type: prismatic, part: abdomen"),
                "unknown type 'prismatic'");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t at = text.find("axis: [", text.find("{name: waist_flexion")) + 7;
        return text.insert(at, "2, 0, 0], was: [");
      },
      "unknown key 'was'");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t start = text.find("axis: [", text.find("{name: waist_flexion")) + 7;
        const size_t end = text.find(']', start);
        return text.replace(start, end - start, "2, 0, 0");
      },
      "not a unit vector");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t start = text.find("lower: ", text.find("{name: waist_flexion")) + 7;
        const size_t end = text.find(',', start);
        return text.replace(start, end - start, "3");
      },
      "above upper limit");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t start = text.find("upper: ", text.find("{name: waist_flexion")) + 7;
        const size_t end = text.find('}', start);
        return text.replace(start, end - start, ".nan");
      },
      "not a finite number");
  ExpectFailure(f, Replace("{name: left_knee, part: left_shank", "{name: left_knee, part: knee"),
                "unknown part 'knee'");
  ExpectFailure(f, Replace("{name: left_knee, part:", "{name: left_knie, part:"),
                "evaluation site 'left_knee' is missing");
  ExpectFailure(f, Replace("{name: left_knee, part:", "{name: left_ankle, part:"), "appears twice");
  ExpectFailure(
      f, [](std::string text) { return text.substr(0, text.find("sites:\n")) + "sites: 3\n"; },
      "'sites' must be a list");
  ExpectFailure(f, Replace("sites:\n", "colour: red\nsites:\n"), "unknown key 'colour'");
}

TEST_F(BadFolderTest, SkinningCsv) {
  const std::string f = "skinning.csv";
  ExpectFailure(f, Replace("weight3\n", "w3\n"), "missing column 'weight3'");
  ExpectFailure(
      f, [](std::string text) { return text.substr(0, text.rfind('\n', text.size() - 2) + 1); },
      "rows for the");
  ExpectFailure(f, Replace("\n1,", "\n2,"), "vertex 2 where 1 was expected");
  ExpectFailure(f, Replace("\n0,", "\n0,spleen,"), "fields");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t line = text.find('\n') + 1;
        const size_t second = text.find(',', line) + 1;
        const size_t third = text.find(',', second);
        return text.replace(second, third - second, "spleen");
      },
      "unknown part 'spleen'");
  ExpectFailure(
      f,
      [](std::string text) {
        // The first row's weight0 becomes NaN.
        const size_t line = text.find('\n') + 1;
        size_t at = line;
        for (int i = 0; i < 3; ++i) at = text.find(',', at) + 1;
        const size_t end = text.find(',', at);
        return text.replace(at, end - at, "nan");
      },
      "weight0");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t line = text.find('\n') + 1;
        size_t at = line;
        for (int i = 0; i < 3; ++i) at = text.find(',', at) + 1;
        const size_t end = text.find(',', at);
        return text.replace(at, end - at, "0.25");
      },
      "sum to");
  ExpectFailure(
      f,
      [](std::string text) {
        const size_t line = text.find('\n') + 1;
        size_t at = line;
        for (int i = 0; i < 3; ++i) at = text.find(',', at) + 1;
        const size_t end = text.find(',', at);
        return text.replace(at, end - at, "1.5");
      },
      "outside [0, 1]");
  ExpectFailure(
      f, [](std::string text) { return text.substr(0, text.find('\n') + 1); }, "no rows");
}

TEST_F(BadFolderTest, MeshPly) {
  ExpectFailure(
      "mesh.ply", [](std::string text) { return text.substr(0, text.size() / 2); }, "truncated");
  // A mesh with one vertex more than the skinning has rows.
  Eigen::Matrix3Xd v = SmallBody().rest_vertices;
  v.conservativeResize(3, v.cols() + 1);
  v.col(v.cols() - 1).setZero();
  ASSERT_TRUE(WritePlyMesh(dir_ + "/mesh.ply", v, SmallBody().triangles).ok());
  BodyModel body;
  const Status status = ReadBodyFolder(dir_, &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(
      status.message().find(dir_ + "/skinning.csv: " + std::to_string(SmallBody().num_vertices()) +
                            " rows for the " + std::to_string(v.cols()) + " vertices of mesh.ply"),
      std::string::npos)
      << status.message();
}

TEST(LoadBodyTest, FoldersAndErrors) {
  const std::string dir = testing::MakeTempDir("load_body") + "/body";
  ASSERT_TRUE(WriteBodyFolder(dir, SmallBody()).ok());
  BodyModel body;
  ASSERT_TRUE(LoadBody(dir, "", &body).ok());
  EXPECT_EQ(body.num_vertices(), SmallBody().num_vertices());

  Status status = LoadBody(dir, "height=1.8", &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("builtin:default"), std::string::npos) << status.message();
  status = LoadBody("builtin:robot", "", &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("builtin:robot"), std::string::npos) << status.message();
  status = LoadBody("builtin:default", "height=9", &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("height"), std::string::npos) << status.message();
  EXPECT_FALSE(LoadBody("", "", &body).ok());
  status = LoadBody(dir + "_missing", "", &body);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find(dir + "_missing"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace mocap
