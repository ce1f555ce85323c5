#include "mocap/body/skinning.h"

#include <random>

#include <gtest/gtest.h>

#include "mocap/body/body_model.h"

namespace mocap {
namespace {

// A small skinned body on the default skeleton: per part three rigid vertices half-way along it,
// one vertex at its joint blended with the parent, and one blended over three parts (part,
// parent, grandparent) where there is a grandparent. Blends are where a wrong LBS Jacobian
// (taken at the blended point instead of each part's own point) shows.
BodyModel MakeBody() {
  BodyModel body;
  const Skeleton& s = body.skeleton;
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::vector<int>> triangles;
  auto add = [&](const Eigen::Vector3d& x, Part label, std::array<uint8_t, 4> parts,
                 std::array<float, 4> weights) {
    positions.push_back(x);
    SkinWeights w;
    w.parts = parts;
    w.weights = weights;
    body.weights.push_back(w);
    body.labels.push_back(static_cast<uint8_t>(PartIndex(label)));
    return static_cast<int>(positions.size()) - 1;
  };
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    const Eigen::Vector3d c = s.rest_joint_centre(part);
    Eigen::Vector3d tip = c + Eigen::Vector3d(0, -0.1, 0.05);
    for (int q = 0; q < kNumParts; ++q) {
      Part parent;
      if (ParentPart(PartFromIndex(q), &parent) && parent == part) {
        tip = s.rest_joint_centre(PartFromIndex(q));
        break;
      }
    }
    if (part == Part::kHead) tip = s.sites()[s.SiteIndex("head")].rest_position;
    const Eigen::Vector3d mid = 0.5 * (c + tip);
    const uint8_t self = static_cast<uint8_t>(p);
    const int a = add(mid + Eigen::Vector3d(0.04, 0, 0), part, {self, 0, 0, 0}, {1, 0, 0, 0});
    const int b = add(mid + Eigen::Vector3d(-0.02, 0, 0.03), part, {self, 0, 0, 0}, {1, 0, 0, 0});
    const int d = add(mid + Eigen::Vector3d(-0.02, 0.01, -0.03), part, {self, 3, 0, 0},
                      {1, 0, 0, 0});  // unused slot pointing elsewhere with weight 0
    triangles.push_back({a, b, d});
    Part parent;
    if (!ParentPart(part, &parent)) continue;
    const uint8_t up = static_cast<uint8_t>(PartIndex(parent));
    const int j =
        add(c + Eigen::Vector3d(0.03, 0.01, 0.02), part, {self, up, 0, 0}, {0.6f, 0.4f, 0, 0});
    triangles.push_back({j, a, b});
    Part grandparent;
    if (!ParentPart(parent, &grandparent)) continue;
    add(c + Eigen::Vector3d(-0.03, 0.02, 0.01), parent,
        {self, up, static_cast<uint8_t>(PartIndex(grandparent)), 0}, {0.5f, 0.3f, 0.2f, 0});
  }
  body.rest_vertices.resize(3, positions.size());
  for (size_t v = 0; v < positions.size(); ++v) body.rest_vertices.col(v) = positions[v];
  body.triangles.resize(3, triangles.size());
  for (size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) body.triangles(k, f) = triangles[f][k];
  return body;
}

BodyPose RandomPose(const Skeleton& skeleton, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  BodyPose pose = skeleton.RestPose();
  for (int i = 0; i < 3; ++i) pose[i] += unit(*rng) - 0.5;
  for (int i = 3; i < 6; ++i) pose[i] = 2.0 * (unit(*rng) - 0.5);
  for (int i = kNumRootDofs; i < kNumBodyDofs; ++i) {
    const Dof& dof = skeleton.dof(i);
    pose[i] = dof.lower + unit(*rng) * (dof.upper - dof.lower);
  }
  return pose;
}

// The skeleton posed at RandomPose.
PosedSkeleton RandomlyPosed(const Skeleton& skeleton, std::mt19937* rng) {
  PosedSkeleton posed;
  posed.Compute(skeleton, RandomPose(skeleton, rng));
  return posed;
}

TEST(BodyModel, ValidateAcceptsGoodAndCatchesBad) {
  const BodyModel good = MakeBody();
  ASSERT_TRUE(good.Validate().ok()) << good.Validate().message();
  auto expect_error = [](const BodyModel& body, const std::string& fragment) {
    const Status status = body.Validate();
    ASSERT_FALSE(status.ok()) << fragment;
    EXPECT_NE(status.message().find(fragment), std::string::npos) << status.message();
  };
  {
    BodyModel b = good;
    b.weights.pop_back();
    expect_error(b, "skinning weights for");
  }
  {
    BodyModel b = good;
    b.labels.push_back(0);
    expect_error(b, "part labels for");
  }
  {
    BodyModel b = good;
    b.triangles(1, 2) = b.num_vertices();
    expect_error(b, "triangle 2 has vertex index");
  }
  {
    BodyModel b = good;
    b.triangles(0, 0) = -1;
    expect_error(b, "triangle 0 has vertex index -1");
  }
  {
    BodyModel b = good;
    b.labels[5] = 16;
    expect_error(b, "vertex 5 has part label 16");
  }
  {
    BodyModel b = good;
    b.weights[3].parts[1] = 16;
    expect_error(b, "vertex 3 has a skinning weight on part 16");
  }
  {
    BodyModel b = good;
    b.weights[17].weights = {0.2f, 0, 0, 0};
    expect_error(b, "vertex 17 has skinning weights summing to 0.2");
  }
  {
    BodyModel b = good;
    b.weights[4].weights = {1.5f, -0.5f, 0, 0};
    expect_error(b, "vertex 4 has skinning weight -0.5");
  }
  {
    BodyModel b = good;
    b.weights[4].weights[0] = std::nanf("");
    expect_error(b, "vertex 4 has skinning weight");
  }
  {
    BodyModel b = good;
    b.rest_vertices(2, 9) = std::numeric_limits<double>::infinity();
    expect_error(b, "vertex 9 has a non-finite position");
  }
  {
    BodyModel b = good;
    b.skeleton.mutable_dof(20).axis *= 2.0;
    expect_error(b, "skeleton: ");
  }
  expect_error(BodyModel(), "no vertices");
  {
    // Within the 1e-3 tolerance is fine.
    BodyModel b = good;
    b.weights[0].weights = {0.9995f, 0, 0, 0};
    EXPECT_TRUE(b.Validate().ok());
  }
}

TEST(Skinning, RestPoseLeavesVerticesUnchanged) {
  BodyModel body = MakeBody();
  // Weights off by the tolerance Validate allows still reproduce the rest mesh.
  body.weights[0].weights = {0.9995f, 0, 0, 0};
  ASSERT_TRUE(body.Validate().ok());
  PosedSkeleton posed;
  posed.Compute(body.skeleton, body.skeleton.RestPose());
  Eigen::Matrix3Xd vertices;
  SkinVertices(body, posed, &vertices);
  ASSERT_EQ(vertices.cols(), body.num_vertices());
  EXPECT_LT((vertices - body.rest_vertices).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Skinning, BlendsPartTransforms) {
  const BodyModel body = MakeBody();
  std::mt19937 rng(3);
  const PosedSkeleton posed = RandomlyPosed(body.skeleton, &rng);
  Eigen::Matrix3Xd vertices(3, body.num_vertices());
  const double* data = vertices.data();
  SkinVertices(body, posed, &vertices);
  EXPECT_EQ(vertices.data(), data);  // no reallocation when the size is right
  for (int v = 0; v < body.num_vertices(); ++v) {
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      expected += body.weights[v].weights[k] *
                  (posed.world_from_rest(PartFromIndex(body.weights[v].parts[k])) *
                   Eigen::Vector3d(body.rest_vertices.col(v)));
      sum += body.weights[v].weights[k];
    }
    expected /= sum;
    EXPECT_LT((vertices.col(v) - expected).norm(), 1e-12) << v;
    EXPECT_LT((SkinVertex(body, posed, v) - expected).norm(), 1e-12) << v;
  }
  // A rigidly attached vertex keeps its distance to its part's joint.
  const Part part = PartFromIndex(body.weights[0].parts[0]);
  EXPECT_NEAR((vertices.col(0) - posed.joint_position(part)).norm(),
              (body.rest_vertices.col(0) - body.skeleton.rest_joint_centre(part)).norm(), 1e-12);
}

TEST(Skinning, VertexJacobiansMatchCentralDifferences) {
  const BodyModel body = MakeBody();
  std::mt19937 rng(4);
  PosedSkeleton posed, probe;
  Eigen::Matrix3Xd plus, minus, vertices;
  PointJacobian analytic, other;
  int blended_checked = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const BodyPose pose = RandomPose(body.skeleton, &rng);
    posed.Compute(body.skeleton, pose);
    SkinVertices(body, posed, &vertices);
    // Numeric Jacobians of all vertices at once: one pair of skinnings per DoF.
    std::vector<PointJacobian> numeric(body.num_vertices());
    const double h = 1e-6;
    for (int i = 0; i < kNumBodyDofs; ++i) {
      BodyPose a = pose, b = pose;
      a[i] += h;
      b[i] -= h;
      probe.Compute(body.skeleton, a);
      SkinVertices(body, probe, &plus);
      probe.Compute(body.skeleton, b);
      SkinVertices(body, probe, &minus);
      for (int v = 0; v < body.num_vertices(); ++v)
        numeric[v].col(i) = (plus.col(v) - minus.col(v)) / (2 * h);
    }
    for (int v = 0; v < body.num_vertices(); ++v) {
      SkinnedVertexJacobian(body, posed, v, &analytic);
      const double scale = std::max(1.0, numeric[v].cwiseAbs().maxCoeff());
      EXPECT_LT((analytic - numeric[v]).cwiseAbs().maxCoeff(), 1e-6 * scale)
          << "vertex " << v << "\nanalytic\n"
          << analytic << "\nnumeric\n"
          << numeric[v];
      SkinnedVertexJacobian(body, posed, v, vertices.col(v), &other);
      EXPECT_EQ(analytic, other);
      if (body.weights[v].weights[1] > 0) ++blended_checked;
    }
  }
  EXPECT_GT(blended_checked, 50);
}

TEST(Skinning, NormalsAreAreaWeightedAndUnit) {
  Eigen::Matrix3Xd v(3, 6);
  v.col(0) << 0, 0, 0;
  v.col(1) << 2, 0, 0;
  v.col(2) << 0, 2, 0;
  v.col(3) << 0, 0, 1;
  v.col(4) << 1, 0, 0;
  v.col(5) << 5, 5, 5;  // in no triangle
  Eigen::Matrix3Xi f(3, 2);
  f.col(0) << 0, 1, 2;  // area 2, normal +Z
  f.col(1) << 0, 3, 4;  // area 0.5, normal +Y
  Eigen::Matrix3Xd n;
  ComputeVertexNormals(v, f, &n);
  ASSERT_EQ(n.cols(), 6);
  EXPECT_LT((n.col(0) - Eigen::Vector3d(0, 1, 4).normalized()).norm(), 1e-12);
  EXPECT_LT((n.col(1) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_LT((n.col(3) - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_EQ(n.col(5), Eigen::Vector3d::Zero());

  // A closed octahedron, counter-clockwise from outside: the normals point outward along the
  // vertex directions by symmetry.
  Eigen::Matrix3Xd o(3, 6);
  o << 1, -1, 0, 0, 0, 0,  //
      0, 0, 1, -1, 0, 0,   //
      0, 0, 0, 0, 1, -1;
  Eigen::Matrix3Xi t(3, 8);
  int k = 0;
  for (int x : {0, 1})
    for (int y : {2, 3})
      for (int z : {4, 5}) {
        // Orient each face so that (b - a) x (c - a) points away from the origin.
        const Eigen::Vector3d a = o.col(x), b = o.col(y), c = o.col(z);
        if ((b - a).cross(c - a).dot(a + b + c) > 0)
          t.col(k++) << x, y, z;
        else
          t.col(k++) << x, z, y;
      }
  ComputeVertexNormals(o, t, &n);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(n.col(i).norm(), 1.0, 1e-12);
    EXPECT_LT((n.col(i) - o.col(i)).norm(), 1e-12) << i;
  }
}

TEST(Skinning, MeshNormalsOfSkinnedBodyAreUnit) {
  const BodyModel body = MakeBody();
  std::mt19937 rng(5);
  const PosedSkeleton posed = RandomlyPosed(body.skeleton, &rng);
  Eigen::Matrix3Xd vertices, normals;
  SkinVertices(body, posed, &vertices);
  ComputeVertexNormals(vertices, body.triangles, &normals);
  for (int v = 0; v < body.num_vertices(); ++v) {
    const double norm = normals.col(v).norm();
    EXPECT_TRUE(std::abs(norm - 1.0) < 1e-9 || norm == 0.0) << v;
  }
}

// The parallel skinning and normals give the serial results bit for bit, on a mesh with shared,
// repeated (degenerate triangles) and unused vertices.
TEST(Skinning, ThreadsGiveTheSameVerticesAndNormalsBitForBit) {
  const BodyModel body = MakeBody();
  std::mt19937 rng(11);
  const PosedSkeleton posed = RandomlyPosed(body.skeleton, &rng);
  Eigen::Matrix3Xd serial, parallel;
  SkinVertices(body, posed, &serial);
  for (int threads : {2, 4}) {
    SkinVertices(body, posed, &parallel, threads);
    EXPECT_EQ(serial, parallel) << threads << " threads";
  }

  const int num_vertices = 5000, num_triangles = 9000;
  Eigen::Matrix3Xd vertices = Eigen::Matrix3Xd::Random(3, num_vertices);
  std::uniform_int_distribution<int> vertex(0, num_vertices - 2);  // the last one unused
  Eigen::Matrix3Xi triangles(3, num_triangles);
  for (int f = 0; f < num_triangles; ++f) {
    for (int k = 0; k < 3; ++k) triangles(k, f) = vertex(rng);
    if (f % 50 == 0) triangles(2, f) = triangles(0, f);  // a vertex twice
  }
  Eigen::Matrix3Xd normals, parallel_normals, scratch;
  ComputeVertexNormals(vertices, triangles, &normals);
  VertexTriangles vertex_triangles;
  vertex_triangles.Build(triangles, num_vertices);
  EXPECT_TRUE(vertex_triangles.Matches(triangles, num_vertices));
  for (int threads : {1, 2, 4}) {
    ComputeVertexNormals(vertices, triangles, vertex_triangles, threads, &scratch,
                         &parallel_normals);
    EXPECT_EQ(normals, parallel_normals) << threads << " threads";
  }
  EXPECT_EQ(parallel_normals.col(num_vertices - 1), Eigen::Vector3d::Zero());
  Eigen::Matrix3Xi other = triangles;
  other(1, 7) = (other(1, 7) + 1) % (num_vertices - 1);
  EXPECT_FALSE(vertex_triangles.Matches(other, num_vertices));
}

}  // namespace
}  // namespace mocap
