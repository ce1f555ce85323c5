#include "mocap/io/ply.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// A tetrahedron with coordinates that float cannot hold: the round trip must keep every bit.
void Tetrahedron(Eigen::Matrix3Xd* v, Eigen::Matrix3Xi* f) {
  v->resize(3, 4);
  *v << 0.1, 1.0 / 3.0, -2.5e-7, 0.0,  //
      0.2, 0.7, 1e300, -1.0,           //
      -0.3, 2.0 / 7.0, 0.0, 5.5;
  f->resize(3, 4);
  *f << 0, 0, 0, 1,  //
      1, 2, 3, 3,    //
      2, 3, 1, 2;
}

TEST(PlyTest, MeshRoundTripsBitForBit) {
  const std::string path = testing::MakeTempDir("ply_round_trip") + "/mesh.ply";
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi f;
  Tetrahedron(&v, &f);
  ASSERT_TRUE(WritePlyMesh(path, v, f).ok());
  Eigen::Matrix3Xd rv;
  Eigen::Matrix3Xi rf;
  const Status status = ReadPlyMesh(path, &rv, &rf);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(rv, v);
  EXPECT_EQ(rf, f);
}

TEST(PlyTest, PointCloudRoundTrips) {
  const std::string path = testing::MakeTempDir("ply_cloud") + "/cloud.ply";
  const Eigen::Matrix3Xd points = Eigen::Matrix3Xd::Random(3, 50);
  ASSERT_TRUE(WritePlyMesh(path, points, Eigen::Matrix3Xi(3, 0)).ok());
  Eigen::Matrix3Xd rv;
  Eigen::Matrix3Xi rf;
  ASSERT_TRUE(ReadPlyMesh(path, &rv, &rf).ok());
  EXPECT_EQ(rv, points);
  EXPECT_EQ(rf.cols(), 0);
}

TEST(PlyTest, KindAcceptsOursOnly) {
  const std::string dir = testing::MakeTempDir("ply_kind");
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi f;
  Tetrahedron(&v, &f);
  ASSERT_TRUE(WritePlyMesh(dir + "/ours.ply", v, f).ok());
  std::ofstream(dir + "/theirs.ply") << "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n";
  EXPECT_TRUE(PlyFileKind().is_ours(dir + "/ours.ply").ok());
  EXPECT_FALSE(PlyFileKind().is_ours(dir + "/theirs.ply").ok());
}

TEST(PlyTest, WriterRefusesIndexOutOfRange) {
  const std::string path = testing::MakeTempDir("ply_bad_index") + "/mesh.ply";
  Eigen::Matrix3Xd v;
  Eigen::Matrix3Xi f;
  Tetrahedron(&v, &f);
  f(1, 2) = 4;
  const Status status = WritePlyMesh(path, v, f);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("vertex index 4"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace mocap
