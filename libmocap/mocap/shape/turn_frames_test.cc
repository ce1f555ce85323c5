// AddTurnFrames on a simulated scan-pose (noise-free depth, the built-in two-Kinect rig): the
// subject holds the A-pose for 2 s, then turns. Registered with the true body, the turning
// frames' points land on the true surface in the still pose, and they fill in surface the still
// frames' cameras could not see.

#include "mocap/shape/turn_frames.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"
#include "mocap/geometry/point_index.h"
#include "mocap/shape/scan_cloud.h"
#include "mocap/synth/simulator.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

TEST(TurnFramesTest, TurningPointsLandOnTheStillSurfaceAndFillItIn) {
  TemplateBodyOptions body_options;
  body_options.target_vertices = 6000;
  BodyModel body;
  ASSERT_TRUE(MakeTemplateBody(BodyShape(), body_options, &body).ok());
  Motion motion;
  ASSERT_TRUE(MakeBuiltinMotion("scan-pose", body.skeleton, &motion).ok());
  SimulatorOptions simulator;
  simulator.frames = 180;  // 2 s still, then 4 s of the turn
  simulator.noise = SensorNoise::kNone;
  simulator.write_color = false;
  const std::string dir = testing::MakeTempDir("turn_frames") + "/seq";
  ASSERT_TRUE(SimulateSequence(body, motion, TwoKinectRig(), simulator, dir).ok());
  SequenceReader reader;
  ASSERT_TRUE(reader.Open(dir).ok());

  std::vector<int> still_frames, turning;
  for (int f = 0; f < 60; ++f) still_frames.push_back(f);
  for (int f = 63; f < 180; f += 3) turning.push_back(f);
  ScanCloud cloud;
  const ScanCloudOptions cloud_options;
  ASSERT_TRUE(FuseStillFrames(reader, still_frames, cloud_options, &cloud).ok());
  const int still_points = cloud.size();
  const int still_cameras = static_cast<int>(cloud.camera_centres.size());
  const BodyPose& still_pose = motion.poses[30];

  TurnFrameSummary summary;
  const Status status = AddTurnFrames(reader, turning, cloud_options, body, still_pose,
                                      TurnFrameOptions(), &cloud, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(summary.frames_tried, static_cast<int>(turning.size()));
  EXPECT_EQ(summary.frames_used.size(), turning.size());
  ASSERT_EQ(cloud.size(), still_points + summary.points_added);
  ASSERT_GT(summary.points_added, 8000);
  EXPECT_EQ(cloud.camera_centres.size(), still_cameras + 2 * turning.size());

  // Distance of each added point to the true surface in the still pose (point to the tangent
  // plane of its nearest vertex), and whether the still cameras could have seen it.
  PosedSkeleton posed;
  posed.Compute(body.skeleton, still_pose);
  Eigen::Matrix3Xd vertices, normals;
  SkinVertices(body, posed, &vertices);
  ComputeVertexNormals(vertices, body.triangles, &normals);
  PointIndex index;
  index.Build(vertices);
  std::vector<int> nearest;
  std::vector<float> distance_sq;
  const Eigen::Matrix3Xd added = cloud.points.rightCols(summary.points_added);
  index.NearestOfAll(added, &nearest, &distance_sq);
  std::vector<double> distances;
  int unseen_by_still = 0;
  for (int k = 0; k < added.cols(); ++k) {
    const int v = nearest[k];
    distances.push_back(std::abs(normals.col(v).dot(added.col(k) - vertices.col(v))));
    bool facing_still_camera = false;
    for (int c = 0; c < still_cameras; ++c) {
      const Eigen::Vector3d to_camera = (cloud.camera_centres[c] - vertices.col(v)).normalized();
      facing_still_camera = facing_still_camera || normals.col(v).dot(to_camera) > 0.26;
    }
    if (!facing_still_camera) ++unseen_by_still;
  }
  std::sort(distances.begin(), distances.end());
  // Measured: median 0.37 mm, 90th percentile 0.97 mm.
  EXPECT_LT(distances[distances.size() / 2], 0.0015);
  EXPECT_LT(distances[distances.size() * 9 / 10], 0.004);
  // The turn shows the subject's sides and back: the added points lie where the still cameras
  // saw the surface at more than 75 degrees or not at all (measured: all but 0.4 %).
  EXPECT_GT(unseen_by_still, static_cast<int>(added.cols()) * 9 / 10);
}

}  // namespace
}  // namespace mocap
