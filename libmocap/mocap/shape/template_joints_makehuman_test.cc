// The template's joint definition (body/template_joints.h) against MakeHuman subjects the offsets
// were not learned from: the template fitted to the subject's whole rest surface puts its joints
// nearer the subject's own cmu_mb rig with the offsets than with the anatomy's joints. Skips
// without ../shared/data.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "mocap/body/makehuman_import.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/shape/scan_cloud.h"
#include "mocap/shape/shape_fit.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// Mean distance over the 15 evaluation joints between a template's rest joints and the
// subject's, the subject's carried into the template's rest frame by the fitted pose (each joint
// with the part it turns with).
double MeanJointError(const BodyModel& fitted, const BodyModel& judged, const BodyPose& pose,
                      const BodyModel& subject) {
  PosedSkeleton posed;
  posed.Compute(fitted.skeleton, pose);
  double total = 0.0;
  int count = 0;
  for (const Site& site : subject.skeleton.sites()) {
    const int index = judged.skeleton.SiteIndex(site.name);
    if (index < 0) continue;
    Part carrier = site.part;
    if (site.name != "head") {
      // A joint site sits on its child part's joint: it turns with the parent.
      if (!ParentPart(site.part, &carrier)) carrier = Part::kPelvis;
    }
    const Eigen::Vector3d truth =
        posed.world_from_rest(carrier).inverse() *
        subject.skeleton.sites()[subject.skeleton.SiteIndex(site.name)].rest_position;
    total += (truth - judged.skeleton.sites()[index].rest_position).norm();
    ++count;
  }
  EXPECT_EQ(count, 15);
  return total / count;
}

TEST(TemplateJointsMakeHuman, JointsLandNearerAnUnseenSubjectsRig) {
  const std::string data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  // A mixture of two targets with weights and a height no training subject has.
  MakeHumanImportOptions import;
  import.targets = {{data + "/makehuman/targets/caucasian-female-old.target", 0.55},
                    { data + "/makehuman/targets/universal-male-old-averagemuscle-maxweight.target",
                      0.4 }};
  import.height = 1.72;
  BodyModel subject;
  Status status = ImportMakeHuman(data + "/makehuman", import, &subject);
  ASSERT_TRUE(status.ok()) << status.message();

  ShapeFitOptions options;
  ShapeFitSummary fit;
  BodyShape start;
  start.height = import.height;
  status = FitShapeAndPose(RestSurfaceCloud(subject), start, options, &fit);
  ASSERT_TRUE(status.ok()) << status.message();
  BodyModel fitted;
  status = MakeShapeTemplate(fit.shape, options.coarse_vertices, 0, &fitted);
  ASSERT_TRUE(status.ok()) << status.message();
  TemplateBodyOptions anatomy_options;
  anatomy_options.rig_joints = false;
  anatomy_options.target_vertices = fitted.num_vertices();
  BodyModel anatomy;
  status = MakeTemplateBody(fit.shape, anatomy_options, &anatomy);
  ASSERT_TRUE(status.ok()) << status.message();

  const double with_offsets = MeanJointError(fitted, fitted, fit.pose, subject);
  const double without = MeanJointError(fitted, anatomy, fit.pose, subject);
  std::printf("fit rms %.1f mm; joints %.1f mm with the offsets, %.1f mm with the anatomy's\n",
              1000 * fit.rms_m, 1000 * with_offsets, 1000 * without);
  EXPECT_LT(with_offsets, 0.75 * without);
  EXPECT_LT(with_offsets, 0.02);
}

}  // namespace
}  // namespace mocap
