#include "mocap/shape/rest_pose.h"

#include <glog/logging.h>
#include <Eigen/LU>

#include "mocap/geometry/point_index.h"

namespace mocap {

VertexSkinMap BlendedSkinMap(const BodyModel& body, const PosedSkeleton& posed, int vertex) {
  const SkinWeights& w = body.weights[vertex];
  VertexSkinMap map{Eigen::Matrix3d::Zero(), Eigen::Vector3d::Zero()};
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    if (w.weights[k] <= 0.0f) continue;
    const Eigen::Isometry3d& t = posed.world_from_rest(PartFromIndex(w.parts[k]));
    map.linear += w.weights[k] * t.linear();
    map.translation += w.weights[k] * t.translation();
    sum += w.weights[k];
  }
  map.linear /= sum;
  map.translation /= sum;
  return map;
}

void InverseSkinVertices(const BodyModel& body, const PosedSkeleton& posed,
                         const Eigen::Matrix3Xd& vertices, Eigen::Matrix3Xd* rest) {
  CHECK_EQ(vertices.cols(), body.num_vertices());
  rest->resize(3, vertices.cols());
  for (int v = 0; v < body.num_vertices(); ++v) {
    const VertexSkinMap map = BlendedSkinMap(body, posed, v);
    rest->col(v) = map.linear.partialPivLu().solve(vertices.col(v) - map.translation);
  }
}

Skeleton MoveJointsWithSurface(const BodyModel& body, const Eigen::Matrix3Xd& new_rest,
                               double band_weight, int neighbours) {
  const Eigen::Matrix3Xd& old_rest = body.rest_vertices;
  const Skeleton& skeleton = body.skeleton;
  CHECK_EQ(old_rest.cols(), new_rest.cols());
  PointIndex index;
  index.Build(old_rest);
  std::vector<int> nearest;
  std::vector<float> d2;
  auto moved_by_neighbours = [&](const Eigen::Vector3d& point) {
    index.Nearest(point, neighbours, &nearest, &d2);
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    for (int v : nearest) shift += new_rest.col(v) - old_rest.col(v);
    return Eigen::Vector3d(point + shift / static_cast<double>(nearest.size()));
  };
  auto weight_on = [&](int v, int part) {
    double w = 0;
    for (int k = 0; k < 4; ++k) {
      if (body.weights[v].parts[k] == part) w += body.weights[v].weights[k];
    }
    return w;
  };
  std::array<Eigen::Vector3d, kNumParts> joints;
  for (int p = 0; p < kNumParts; ++p) {
    const Part part = PartFromIndex(p);
    const Eigen::Vector3d& centre = skeleton.rest_joint_centre(part);
    Part parent;
    joints[p] = moved_by_neighbours(centre);
    if (!ParentPart(part, &parent)) continue;
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    int count = 0;
    for (int v = 0; v < body.num_vertices(); ++v) {
      if (weight_on(v, p) >= band_weight && weight_on(v, PartIndex(parent)) >= band_weight) {
        shift += new_rest.col(v) - old_rest.col(v);
        ++count;
      }
    }
    if (count >= 8) joints[p] = centre + shift / count;
  }
  const int head = skeleton.SiteIndex("head");
  const Eigen::Vector3d head_centre =
      head >= 0 ? skeleton.sites()[head].rest_position
                : skeleton.rest_joint_centre(Part::kHead) + Eigen::Vector3d(0, 0.1, 0);
  return Skeleton::FromJointCentres(joints, moved_by_neighbours(head_centre));
}

}  // namespace mocap
