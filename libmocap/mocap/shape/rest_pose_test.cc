#include "mocap/shape/rest_pose.h"

#include <gtest/gtest.h>

#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"

namespace mocap {
namespace {

const BodyModel& Template() {
  static const BodyModel* body = [] {
    auto* model = new BodyModel;
    TemplateBodyOptions options;
    options.target_vertices = 5000;
    EXPECT_TRUE(MakeTemplateBody(BodyShape(), options, model).ok());
    return model;
  }();
  return *body;
}

// Skinning then inverse skinning gives the rest mesh back, for a pose that bends every joint.
TEST(RestPoseTest, InverseSkinningRoundTripIsExact) {
  const BodyModel& body = Template();
  BodyPose pose = body.skeleton.RestPose();
  pose.head<3>() += Eigen::Vector3d(0.3, 0.05, -0.2);
  pose.segment<3>(3) = Eigen::Vector3d(0.1, 2.0, -0.05);
  for (int i = kNumRootDofs; i < kNumBodyDofs; ++i) {
    const Dof& dof = body.skeleton.dof(i);
    pose[i] = 0.6 * std::max(dof.lower, -1.0) + 0.4 * std::min(dof.upper, 1.0);
  }
  ASSERT_TRUE(body.skeleton.WithinLimits(pose));
  PosedSkeleton posed;
  posed.Compute(body.skeleton, pose);
  Eigen::Matrix3Xd vertices, rest;
  SkinVertices(body, posed, &vertices);
  InverseSkinVertices(body, posed, vertices, &rest);
  EXPECT_LT((rest - body.rest_vertices).cwiseAbs().maxCoeff(), 1e-9);
  // A displaced posed vertex comes back displaced by the inverse of its blended rotation.
  vertices.col(100) += Eigen::Vector3d(0.01, 0, 0);
  InverseSkinVertices(body, posed, vertices, &rest);
  EXPECT_NEAR((rest.col(100) - body.rest_vertices.col(100)).norm(), 0.01, 2e-3);
}

// Joints follow the surface: a uniformly translated and a stretched leg carry their joints.
TEST(RestPoseTest, JointsMoveWithTheSurface) {
  const BodyModel& body = Template();
  Eigen::Matrix3Xd moved = body.rest_vertices;
  moved.colwise() += Eigen::Vector3d(0.02, -0.01, 0.03);
  Skeleton skeleton = MoveJointsWithSurface(body, moved);
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    EXPECT_LT((skeleton.rest_joint_centre(part) - body.skeleton.rest_joint_centre(part) -
               Eigen::Vector3d(0.02, -0.01, 0.03))
                  .norm(),
              1e-9)
        << PartName(part);
  }
  EXPECT_TRUE(skeleton.Validate().ok());
  EXPECT_GE(skeleton.SiteIndex("head"), 0);

  // The left shank (below the knee) moved down by 3 cm: the ankle follows fully, the knee (at
  // the boundary) partly, the hip not at all.
  moved = body.rest_vertices;
  const double knee_y = body.skeleton.rest_joint_centre(Part::kLeftShank).y();
  for (int v = 0; v < body.num_vertices(); ++v) {
    const Part part = PartFromIndex(body.labels[v]);
    if ((part == Part::kLeftShank || part == Part::kLeftFoot) &&
        body.rest_vertices(1, v) < knee_y) {
      moved(1, v) -= 0.03;
    }
  }
  skeleton = MoveJointsWithSurface(body, moved);
  const auto shift = [&](Part part) {
    return skeleton.rest_joint_centre(part).y() - body.skeleton.rest_joint_centre(part).y();
  };
  EXPECT_NEAR(shift(Part::kLeftFoot), -0.03, 1e-9);
  EXPECT_LT(shift(Part::kLeftShank), -0.005);
  EXPECT_GT(shift(Part::kLeftShank), -0.025);
  EXPECT_NEAR(shift(Part::kLeftThigh), 0.0, 1e-9);
  EXPECT_NEAR(shift(Part::kRightFoot), 0.0, 1e-9);
}

}  // namespace
}  // namespace mocap
