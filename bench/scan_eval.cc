// Measures a scanned body (mocap-scan) against the synthetic subject's truth, and draws the
// pictures of docs/shape.md:
//   build/bin/scan_eval --seq SEQ --body BODY_DIR --pose POSE.csv [--cloud CLOUD.ply]
//                       [--pictures DIR --name NAME]
// SEQ/truth/body is the true body and SEQ/truth/poses.csv its pose; POSE.csv (mocap-scan --pose)
// holds the scanned body's fitted pose at one frame. At that frame both are posed in the world and
// compared: the distance from every truth vertex a camera saw (visible in the camera's render,
// facing it within 75 degrees, above the floor cut) to the scanned surface (exact
// point-to-triangle), and the 15 evaluation joints (SEQ/truth/joints.csv against the scanned body's
// sites). Prints one line of key=value figures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mocap/body/body_io.h"
#include "mocap/body/mesh_check.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/geometry/point_index.h"
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/rig_io.h"
#include "mocap/io/sequence.h"
#include "mocap/render/renderer.h"

namespace {

using mocap::BodyModel;
using mocap::BodyPose;
using mocap::Status;

int Fail(const Status& status) {
  std::fprintf(stderr, "scan_eval: %s\n", status.message().c_str());
  return 1;
}

// Distance from p to a mesh: the triangles around its 12 nearest vertices.
class MeshDistance {
 public:
  MeshDistance(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles)
      : vertices_(vertices), triangles_(triangles), faces_(vertices.cols()) {
    for (int f = 0; f < triangles.cols(); ++f) {
      for (int k = 0; k < 3; ++k) faces_[triangles(k, f)].push_back(f);
    }
    index_.Build(vertices);
  }
  double operator()(const Eigen::Vector3d& p) const {
    index_.Nearest(p, 12, &nearest_, &d2_);
    double best = std::sqrt(d2_[0]);
    for (int v : nearest_) {
      for (int f : faces_[v]) {
        const Eigen::Vector3d q = mocap::ClosestPointOnTriangle(p, vertices_.col(triangles_(0, f)),
                                                                vertices_.col(triangles_(1, f)),
                                                                vertices_.col(triangles_(2, f)));
        best = std::min(best, (p - q).norm());
      }
    }
    return best;
  }

 private:
  const Eigen::Matrix3Xd& vertices_;
  const Eigen::Matrix3Xi& triangles_;
  std::vector<std::vector<int>> faces_;
  mocap::PointIndex index_;
  mutable std::vector<int> nearest_;
  mutable std::vector<float> d2_;
};

Status PoseFromCsv(const std::string& path, const mocap::Skeleton& skeleton, int row,
                   BodyPose* pose, int* frame) {
  mocap::PoseTrack track;
  MOCAP_RETURN_IF_ERROR(mocap::ReadPosesCsv(path, &track));
  if (row < 0) row = track.num_frames() / 2;
  if (row >= track.num_frames()) return Status::Error(path + ": no row " + std::to_string(row));
  *pose = skeleton.RestPose();
  for (size_t c = 0; c < track.column_names.size(); ++c) {
    const int dof = skeleton.DofIndex(track.column_names[c]);
    if (dof >= 0) (*pose)[dof] = track.values[row][c];
  }
  *frame = track.frames[row];
  return Status::Ok();
}

// A far camera with a long lens looking at the body from its front (yaw 0) or a side.
mocap::Camera ViewCamera(double yaw, const Eigen::Vector3d& target, int width, int height) {
  mocap::Camera camera;
  camera.intrinsics.width = width;
  camera.intrinsics.height = height;
  const double distance = 12.0;
  camera.intrinsics.fx = camera.intrinsics.fy = height * distance / 2.2;
  camera.intrinsics.cx = (width - 1) / 2.0;
  camera.intrinsics.cy = (height - 1) / 2.0;
  const Eigen::Vector3d eye = target + distance * Eigen::Vector3d(std::sin(yaw), 0, std::cos(yaw));
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  camera.world_from_camera.linear() << x, y, z;
  camera.world_from_camera.translation() = eye;
  return camera;
}

// Shaded render of a mesh (grey, or tinted) into a tile; returns the depth map for overlays.
void DrawMesh(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
              const mocap::Camera& camera, const cv::Vec3b& colour, cv::Mat* tile,
              mocap::FloatImage* depth) {
  mocap::Renderer renderer;
  renderer.AddMesh(vertices, triangles, mocap::MeshKind::kDynamic);
  renderer.Commit();
  mocap::RenderOptions options;
  options.output_labels = false;
  mocap::RenderMaps maps;
  renderer.Render(camera, options, &maps);
  Eigen::Matrix3Xd normals;
  mocap::ComputeVertexNormals(vertices, triangles, &normals);
  const Eigen::Matrix3d camera_from_world = camera.world_from_camera.linear().transpose();
  for (int y = 0; y < tile->rows; ++y) {
    for (int x = 0; x < tile->cols; ++x) {
      const int t = maps.triangle(x, y);
      if (t < 0) continue;
      const Eigen::Vector2f uv = maps.barycentric(x, y);
      const Eigen::Vector3d n = (1 - uv.x() - uv.y()) * normals.col(triangles(0, t)) +
                                uv.x() * normals.col(triangles(1, t)) +
                                uv.y() * normals.col(triangles(2, t));
      const double shade = 0.35 + 0.65 * std::max(0.0, -(camera_from_world * n.normalized()).z());
      for (int k = 0; k < 3; ++k) {
        tile->at<cv::Vec3b>(y, x)[k] =
            static_cast<unsigned char>(std::min(255.0, shade * colour[k]));
      }
    }
  }
  *depth = maps.depth;
}

// Cloud points as 1-pixel splats, nearest wins; where `depth` is given only points not behind
// the mesh by more than 1 cm.
void DrawCloud(const Eigen::Matrix3Xd& points, const mocap::Camera& camera,
               const mocap::FloatImage* depth, cv::Mat* tile) {
  const Eigen::Isometry3d camera_from_world = camera.camera_from_world();
  for (int i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = camera_from_world * points.col(i);
    Eigen::Vector2d pixel;
    if (!camera.intrinsics.Project(p, &pixel)) continue;
    const int x = static_cast<int>(std::lround(pixel.x())),
              y = static_cast<int>(std::lround(pixel.y()));
    if (x < 0 || y < 0 || x >= tile->cols || y >= tile->rows) continue;
    if (depth != nullptr && (*depth)(x, y) > 0 && p.z() > (*depth)(x, y) + 0.01) continue;
    tile->at<cv::Vec3b>(y, x) = cv::Vec3b(40, 110, 230);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string seq, body_dir, pose_path, cloud_path, pictures, name = "scan";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i];
    const std::string value = argv[i + 1];
    if (arg == "--seq")
      seq = value;
    else if (arg == "--body")
      body_dir = value;
    else if (arg == "--pose")
      pose_path = value;
    else if (arg == "--cloud")
      cloud_path = value;
    else if (arg == "--pictures")
      pictures = value;
    else if (arg == "--name")
      name = value;
    else {
      std::fprintf(stderr, "scan_eval: unknown option %s\n", arg.c_str());
      return 2;
    }
  }
  if (seq.empty() || body_dir.empty() || pose_path.empty()) {
    std::fprintf(stderr,
                 "usage: scan_eval --seq SEQ --body BODY --pose POSE.csv [--cloud C.ply] "
                 "[--pictures DIR --name NAME]\n");
    return 2;
  }
  BodyModel truth, scanned;
  Status status = mocap::ReadBodyFolder(mocap::JoinPath(seq, "truth/body"), &truth);
  if (!status.ok()) return Fail(status);
  status = mocap::ReadBodyFolder(body_dir, &scanned);
  if (!status.ok()) return Fail(status);
  BodyPose scanned_pose;
  int frame = 0;
  status = PoseFromCsv(pose_path, scanned.skeleton, 0, &scanned_pose, &frame);
  if (!status.ok()) return Fail(status);
  mocap::PoseTrack truth_poses;
  status = mocap::ReadPosesCsv(mocap::JoinPath(seq, "truth/poses.csv"), &truth_poses);
  if (!status.ok()) return Fail(status);
  int truth_row = -1;
  for (int r = 0; r < truth_poses.num_frames(); ++r) {
    if (truth_poses.frames[r] == frame) truth_row = r;
  }
  if (truth_row < 0) return Fail(Status::Error("no truth pose at frame " + std::to_string(frame)));
  BodyPose truth_pose;
  int ignored;
  status = PoseFromCsv(mocap::JoinPath(seq, "truth/poses.csv"), truth.skeleton, truth_row,
                       &truth_pose, &ignored);
  if (!status.ok()) return Fail(status);

  mocap::PosedSkeleton truth_posed, scanned_posed;
  truth_posed.Compute(truth.skeleton, truth_pose);
  scanned_posed.Compute(scanned.skeleton, scanned_pose);
  Eigen::Matrix3Xd truth_vertices, truth_normals, scanned_vertices;
  mocap::SkinVertices(truth, truth_posed, &truth_vertices);
  mocap::ComputeVertexNormals(truth_vertices, truth.triangles, &truth_normals);
  mocap::SkinVertices(scanned, scanned_posed, &scanned_vertices);

  // Truth vertices seen by a camera.
  mocap::SequenceReader reader;
  status = reader.Open(seq);
  if (!status.ok()) return Fail(status);
  std::vector<bool> seen(truth.num_vertices(), false);
  {
    mocap::Renderer renderer;
    renderer.AddMesh(truth_vertices, truth.triangles, mocap::MeshKind::kDynamic);
    renderer.Commit();
    mocap::RenderOptions options;
    options.output_labels = false;
    options.output_triangles = false;
    mocap::RenderMaps maps;
    for (const mocap::RigCamera& rc : reader.rig().cameras) {
      renderer.Render(rc.camera, options, &maps);
      const Eigen::Isometry3d camera_from_world = rc.camera.camera_from_world();
      for (int v = 0; v < truth.num_vertices(); ++v) {
        const Eigen::Vector3d p = camera_from_world * truth_vertices.col(v);
        const Eigen::Vector3d n = camera_from_world.linear() * truth_normals.col(v);
        Eigen::Vector2d pixel;
        if (!rc.camera.intrinsics.Project(p, &pixel)) continue;
        const int x = static_cast<int>(std::lround(pixel.x()));
        const int y = static_cast<int>(std::lround(pixel.y()));
        if (!maps.depth.Contains(x, y) || maps.depth(x, y) <= 0) continue;
        if (p.z() > maps.depth(x, y) + 0.01) continue;
        if (n.dot(-p.normalized()) < std::cos(75.0 * M_PI / 180.0)) continue;
        if (truth_vertices(1, v) < 0.05) continue;  // the floor cut of the foreground
        seen[v] = true;
      }
    }
  }
  const MeshDistance distance(scanned_vertices, scanned.triangles);
  std::vector<double> seen_distances, all_distances;
  for (int v = 0; v < truth.num_vertices(); ++v) {
    const double d = distance(truth_vertices.col(v));
    all_distances.push_back(d);
    if (seen[v]) seen_distances.push_back(d);
  }
  auto mean = [](const std::vector<double>& x) {
    double s = 0;
    for (double v : x) s += v;
    return x.empty() ? 0.0 : s / x.size();
  };
  auto percentile = [](std::vector<double> x, double q) {
    if (x.empty()) return 0.0;
    std::sort(x.begin(), x.end());
    return x[static_cast<size_t>(q * (x.size() - 1))];
  };

  mocap::JointTrack truth_joints;
  status = reader.ReadTruth(&truth_joints);
  if (!status.ok()) return Fail(status);
  const int joint_row = truth_joints.FindFrame(frame);
  if (joint_row < 0)
    return Fail(Status::Error("no truth joints at frame " + std::to_string(frame)));
  double joint_sum = 0, joint_max = 0;
  std::string worst, per_joint, per_joint_offset;
  int joints = 0;
  for (size_t j = 0; j < truth_joints.joint_names.size(); ++j) {
    const int site = scanned.skeleton.SiteIndex(truth_joints.joint_names[j]);
    if (site < 0) continue;
    const Eigen::Vector3d offset = scanned_posed.SitePosition(scanned.skeleton.sites()[site]) -
                                   truth_joints.positions[joint_row][j];
    const double e = offset.norm();
    char text[96];
    std::snprintf(text, sizeof(text), " %s=%.0f,%.0f,%.0f", truth_joints.joint_names[j].c_str(),
                  1000 * offset.x(), 1000 * offset.y(), 1000 * offset.z());
    per_joint_offset += text;
    joint_sum += e;
    ++joints;
    per_joint += " " + truth_joints.joint_names[j] + "=" +
                 std::to_string(static_cast<int>(std::lround(1000 * e)));
    if (e > joint_max) {
      joint_max = e;
      worst = truth_joints.joint_names[j];
    }
  }
  std::printf(
      "frame=%d seen_vertices=%.1f%% surface_seen_mean_mm=%.2f surface_seen_p95_mm=%.2f "
      "surface_all_mean_mm=%.2f joints=%d joint_mean_mm=%.2f joint_max_mm=%.2f worst=%s\n",
      frame, 100.0 * seen_distances.size() / truth.num_vertices(), 1000 * mean(seen_distances),
      1000 * percentile(seen_distances, 0.95), 1000 * mean(all_distances), joints,
      1000 * joint_sum / std::max(joints, 1), 1000 * joint_max, worst.c_str());
  std::printf("per_joint_mm:%s\n", per_joint.c_str());
  // Scanned minus truth in the world frame (x, y up, z), to tell a systematic placement (the same
  // direction on every subject) from a fit that missed.
  std::printf("per_joint_offset_mm:%s\n", per_joint_offset.c_str());

  if (!pictures.empty()) {
    // Four panels, front and side: template, cloud, fitted body, fitted body with the cloud.
    constexpr int kW = 300, kH = 460;
    Eigen::Matrix3Xd cloud;
    if (!cloud_path.empty()) {
      Eigen::Matrix3Xi none;
      status = mocap::ReadPlyMesh(cloud_path, &cloud, &none);
      if (!status.ok()) return Fail(status);
    }
    BodyModel base;
    status = mocap::MakeTemplateBody(mocap::BodyShape(), &base);
    if (!status.ok()) return Fail(status);
    mocap::PosedSkeleton base_posed;
    BodyPose base_pose = base.skeleton.RestPose();
    base_pose.head<6>() = truth_pose.head<6>();  // stood where the subject stood
    base_posed.Compute(base.skeleton, base_pose);
    Eigen::Matrix3Xd base_vertices;
    mocap::SkinVertices(base, base_posed, &base_vertices);
    const Eigen::Vector3d target(truth_pose[0], 0.95, truth_pose[2]);
    const double yaw = truth_pose[4];
    cv::Mat picture(2 * kH, 4 * kW, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int row = 0; row < 2; ++row) {
      const mocap::Camera camera = ViewCamera(yaw + (row == 0 ? 0.0 : M_PI / 2), target, kW, kH);
      mocap::FloatImage depth;
      for (int panel = 0; panel < 4; ++panel) {
        cv::Mat tile = picture(cv::Rect(panel * kW, row * kH, kW, kH));
        if (panel == 0) {
          DrawMesh(base_vertices, base.triangles, camera, cv::Vec3b(200, 200, 200), &tile, &depth);
        } else if (panel == 1) {
          DrawCloud(cloud, camera, nullptr, &tile);
        } else {
          DrawMesh(scanned_vertices, scanned.triangles, camera, cv::Vec3b(170, 215, 235), &tile,
                   &depth);
          if (panel == 3) DrawCloud(cloud, camera, &depth, &tile);
        }
      }
    }
    const char* titles[4] = {"template", "fused cloud", "fitted body", "overlaid"};
    for (int panel = 0; panel < 4; ++panel) {
      cv::putText(picture, titles[panel], cv::Point(panel * kW + 10, 24), cv::FONT_HERSHEY_SIMPLEX,
                  0.6, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
    }
    const std::string path = mocap::JoinPath(pictures, "shape_" + name + ".png");
    if (!cv::imwrite(path, picture)) return Fail(Status::Error(path + ": cannot write"));
    std::printf("wrote %s\n", path.c_str());
  }
  return 0;
}
