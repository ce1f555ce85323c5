#include "mocap/body/template_joints.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "mocap/body/mesh_check.h"
#include "mocap/body/template_body.h"

namespace mocap {
namespace {

double WindingNumber(const BodyModel& body, const Eigen::Vector3d& p) {
  return mocap::WindingNumber(body.rest_vertices, body.triangles, p);
}

// A complete table: every stored joint with all three axes, the given intercepts.
std::string Table(double intercept) {
  std::string text = "# test\njoint,axis,intercept";
  for (int k = 1; k < 10; ++k) text += std::string(",") + BodyShapeFields()[k].name;
  text += "\n";
  for (const char* joint : {"waist", "upper_back", "neck", "left_shoulder", "left_elbow",
                            "left_wrist", "left_hip", "left_knee", "left_ankle", "head_centre"}) {
    for (const char* axis : {"x", "y", "z"}) {
      text += std::string(joint) + "," + axis + "," + std::to_string(intercept) +
              ",0,0,0,0,0,0,0,0,0.5\n";
    }
  }
  return text;
}

TEST(TemplateJointOffsets, TheShippedTableParsesAndMovesJointsByCentimetres) {
  const TemplateJointOffsets& offsets = TemplateJointOffsets::Builtin();
  BodyShape shape;
  double largest = 0.0;
  for (int p = 1; p < kNumParts; ++p) {
    const Eigen::Vector3d d = offsets.JointOffset(PartFromIndex(p), shape);
    ASSERT_TRUE(d.allFinite()) << JointName(PartFromIndex(p));
    largest = std::max(largest, d.norm());
  }
  // A joint placed by another convention moves by centimetres, never by a limb's width.
  EXPECT_GT(largest, 0.01);
  EXPECT_LT(largest, 0.1);
  // The neck joint: MakeHuman's rig puts it higher up the neck than the anatomy's base.
  EXPECT_GT(offsets.JointOffset(Part::kHead, shape).y(), 0.01);
}

TEST(TemplateJointOffsets, RightJointsMirrorTheLeftAndScaleWithHeight) {
  const TemplateJointOffsets& offsets = TemplateJointOffsets::Builtin();
  BodyShape shape;
  shape.hip_width = 1.2;
  shape.arm_length = 0.9;
  const std::pair<Part, Part> pairs[] = {{Part::kLeftUpperArm, Part::kRightUpperArm},
                                         {Part::kLeftHand, Part::kRightHand},
                                         {Part::kLeftThigh, Part::kRightThigh},
                                         {Part::kLeftFoot, Part::kRightFoot}};
  for (const auto& [left, right] : pairs) {
    const Eigen::Vector3d l = offsets.JointOffset(left, shape);
    const Eigen::Vector3d r = offsets.JointOffset(right, shape);
    EXPECT_NEAR(l.x(), -r.x(), 1e-15);
    EXPECT_NEAR(l.y(), r.y(), 1e-15);
    EXPECT_NEAR(l.z(), r.z(), 1e-15);
  }
  EXPECT_EQ(offsets.JointOffset(Part::kChest, shape).x(), 0.0);  // midline joints stay on it
  BodyShape tall = shape;
  tall.height = 2 * shape.height;
  EXPECT_TRUE(offsets.JointOffset(Part::kLeftShank, tall)
                  .isApprox(2 * offsets.JointOffset(Part::kLeftShank, shape), 1e-12));
}

TEST(TemplateJointOffsets, ParseEvaluatesTheLinearModel) {
  TemplateJointOffsets offsets;
  ASSERT_TRUE(TemplateJointOffsets::Parse(Table(0.01), "t.csv", &offsets).ok());
  BodyShape shape;
  shape.height = 2.0;
  shape.head_size = 1.2;  // coefficient 0.5: 0.01 + 0.5 * 0.2 = 0.11 per metre of height
  EXPECT_NEAR(offsets.JointOffset(Part::kLeftShank, shape).y(), 0.22, 1e-12);
  EXPECT_NEAR(offsets.JointOffset(Part::kRightShank, shape).x(), -0.22, 1e-12);
  EXPECT_NEAR(offsets.HeadCentreOffset(shape).z(), 0.22, 1e-12);

  std::array<Eigen::Vector3d, kNumParts> joints;
  for (auto& j : joints) j = Eigen::Vector3d(0, 1, 0);
  joints[PartIndex(Part::kLeftThigh)] = Eigen::Vector3d(0.1, 0.9, 0);
  joints[PartIndex(Part::kRightThigh)] = Eigen::Vector3d(-0.1, 0.9, 0);
  Eigen::Vector3d head(0, 1.6, 0);
  offsets.Apply(shape, &joints, &head);
  EXPECT_TRUE(joints[PartIndex(Part::kLeftThigh)].isApprox(Eigen::Vector3d(0.32, 1.12, 0.22)));
  EXPECT_TRUE(joints[PartIndex(Part::kPelvis)].isApprox(Eigen::Vector3d(0, 1.12, 0.22)));
  EXPECT_TRUE(head.isApprox(Eigen::Vector3d(0.22, 1.82, 0.22)));
}

TEST(TemplateJointOffsets, ParseNamesTheLineOfABadRow) {
  TemplateJointOffsets offsets;
  const std::string good = Table(0.0);
  struct Case {
    std::string text;
    std::string message;
  };
  const Case cases[] = {
      {good + "elbow,x,0,0,0,0,0,0,0,0,0,0\n", "t.csv:33: unknown joint elbow"},
      {good + "neck,y,0,0,0,0,0,0,0,0,0,0\n", "t.csv:33: neck y is listed twice"},
      {good + "neck,w,0,0,0,0,0,0,0,0,0,0\n", "t.csv:33: axis must be x, y or z, not w"},
      {good.substr(0, good.rfind("head_centre")), "t.csv: no row for head_centre z"},
      {"joint,axis,intercept\n", "t.csv:1: the header must be"},
      {"", "t.csv: no header"},
  };
  for (const Case& c : cases) {
    const Status status = TemplateJointOffsets::Parse(c.text, "t.csv", &offsets);
    ASSERT_FALSE(status.ok()) << c.message;
    EXPECT_NE(status.message().find(c.message), std::string::npos) << status.message();
  }
  std::string nan = good;
  nan.replace(nan.find("head_centre,z,0.000000"), 22, "head_centre,z,nan");
  const Status status = TemplateJointOffsets::Parse(nan, "t.csv", &offsets);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("t.csv:32: 'nan' is not a finite number"), std::string::npos)
      << status.message();
}

// The offsets move the skeleton, never the surface; every joint stays inside it, also at the
// extremes of the shape space.
TEST(TemplateJointOffsets, TemplateJointsMoveInsideAnUnchangedSurface) {
  BodyShape small, large;
  ASSERT_TRUE(BodyShape::Parse("height=1.4,shoulder_width=0.75,hip_width=0.75,arm_length=0.8,"
                               "leg_length=0.8,torso_girth=0.75,belly=0.5,arm_girth=0.7,"
                               "leg_girth=0.7,head_size=1.2",
                               &small)
                  .ok());
  ASSERT_TRUE(BodyShape::Parse("height=2.0,shoulder_width=1.3,hip_width=1.35,arm_length=1.2,"
                               "leg_length=1.2,torso_girth=1.4,belly=2.0,arm_girth=1.4,"
                               "leg_girth=1.4,head_size=0.8",
                               &large)
                  .ok());
  for (const BodyShape& shape : {BodyShape(), small, large}) {
    TemplateBodyOptions options;
    options.target_vertices = 6000;
    BodyModel rig, anatomy;
    const Status built = MakeTemplateBody(shape, options, &rig);
    ASSERT_TRUE(built.ok()) << built.message();
    options.rig_joints = false;
    ASSERT_TRUE(MakeTemplateBody(shape, options, &anatomy).ok());
    ASSERT_EQ(rig.num_vertices(), anatomy.num_vertices());
    EXPECT_EQ((rig.rest_vertices - anatomy.rest_vertices).cwiseAbs().maxCoeff(), 0.0);
    double moved = 0.0;
    for (int p = 0; p < kNumParts; ++p) {
      const Part part = PartFromIndex(p);
      const Eigen::Vector3d j = rig.skeleton.rest_joint_centre(part);
      EXPECT_GT(WindingNumber(rig, j), 0.5) << shape.ToString() << " " << JointName(part);
      moved = std::max(moved, (j - anatomy.skeleton.rest_joint_centre(part)).norm());
    }
    for (const Site& site : rig.skeleton.sites()) {
      EXPECT_GT(WindingNumber(rig, site.rest_position), 0.5) << shape.ToString() << site.name;
    }
    EXPECT_GT(moved, 0.01) << shape.ToString();
    const Eigen::Vector3d mid = 0.5 * (rig.skeleton.rest_joint_centre(Part::kLeftThigh) +
                                       rig.skeleton.rest_joint_centre(Part::kRightThigh));
    EXPECT_TRUE(rig.skeleton.rest_joint_centre(Part::kPelvis).isApprox(mid, 1e-12));
  }
}

}  // namespace
}  // namespace mocap
