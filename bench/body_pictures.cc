// Renders the generated template body (builtin:default) in its rest pose and a few poses into one
// shaded picture for the docs:
//   build/bin/body_pictures [--out docs/images/builtin_default.png] [--shape height=1.8,...]
// It also prints the generation time and the mesh figures quoted in docs/body_template.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <glog/logging.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mocap/body/body_shape.h"
#include "mocap/body/mesh_check.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/render/renderer.h"

namespace {

using mocap::BodyPose;
using mocap::Skeleton;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kPanelWidth = 360;
constexpr int kPanelHeight = 520;

void Set(const Skeleton& skeleton, const std::string& name, double degrees, BodyPose* pose) {
  const int index = skeleton.DofIndex(name);
  CHECK_GE(index, 0) << name;
  (*pose)[index] = degrees * kDeg;
}

struct Panel {
  std::string title;
  double view_yaw_degrees;  // 0 looks at the front; 90 from the subject's left
  bool part_colours;
  std::function<void(const Skeleton&, BodyPose*)> pose;
};

// A camera far away with a long lens: nearly orthographic, so front and side views compare.
mocap::Camera MakeCamera(double yaw_degrees, const Eigen::Vector3d& target) {
  mocap::Camera camera;
  camera.intrinsics.width = kPanelWidth;
  camera.intrinsics.height = kPanelHeight;
  const double distance = 12.0;
  camera.intrinsics.fx = camera.intrinsics.fy = kPanelHeight * distance / 2.3;
  camera.intrinsics.cx = (kPanelWidth - 1) / 2.0;
  camera.intrinsics.cy = (kPanelHeight - 1) / 2.0;
  const double yaw = yaw_degrees * kDeg;
  const Eigen::Vector3d eye =
      target + distance * Eigen::Vector3d(std::sin(yaw), 0.0, std::cos(yaw));
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d rotation;
  rotation << x, y, z;
  camera.world_from_camera.linear() = rotation;
  camera.world_from_camera.translation() = eye;
  return camera;
}

cv::Vec3b PartColour(int part) {
  static const unsigned char kColours[16][3] = {
      // RGB, left and right told apart
      {230, 120, 120}, {240, 200, 90},  {110, 170, 230}, {235, 205, 175},
      {90, 170, 90},   {60, 110, 200},  {210, 90, 170},  {160, 215, 120},
      {120, 160, 245}, {245, 140, 210}, {170, 110, 70},  {240, 170, 60},
      {140, 90, 200},  {120, 80, 50},   {250, 215, 100}, {100, 70, 150}};
  return cv::Vec3b(kColours[part][2], kColours[part][1], kColours[part][0]);  // BGR
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  std::string out_path = "docs/images/builtin_default.png";
  std::string shape_text;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (arg == "--shape" && i + 1 < argc) {
      shape_text = argv[++i];
    } else {
      std::fprintf(stderr, "usage: body_pictures [--out FILE.png] [--shape k=v,...]\n");
      return 2;
    }
  }
  mocap::BodyShape shape;
  mocap::Status status = mocap::BodyShape::Parse(shape_text, &shape);
  if (!status.ok()) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 1;
  }

  mocap::BodyModel body;
  const auto start = std::chrono::steady_clock::now();
  status = mocap::MakeTemplateBody(shape, &body);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!status.ok()) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 1;
  }
  const mocap::MeshTopologyReport report =
      mocap::AnalyseMeshTopology(body.rest_vertices, body.triangles);
  std::printf("shape %s\ngenerated in %.3f s: %s\nwatertight %s\n", shape.ToString().c_str(),
              seconds, report.ToString().c_str(), report.watertight() ? "yes" : "no");

  const Skeleton& sk = body.skeleton;
  const std::vector<Panel> panels = {
      {"rest, front", 0, false, [](const Skeleton&, BodyPose*) {}},
      {"rest, side", 90, false, [](const Skeleton&, BodyPose*) {}},
      {"rest, back", 180, false, [](const Skeleton&, BodyPose*) {}},
      {"part labels", 0, true, [](const Skeleton&, BodyPose*) {}},
      {"arms raised", 0, false,
       [](const Skeleton& s, BodyPose* q) {
         Set(s, "left_shoulder_abduction", 110, q);
         Set(s, "right_shoulder_abduction", 110, q);
       }},
      {"walking step", 90, false,
       [](const Skeleton& s, BodyPose* q) {
         Set(s, "left_shoulder_abduction", -38, q);
         Set(s, "right_shoulder_abduction", -38, q);
         Set(s, "left_shoulder_flexion", -25, q);
         Set(s, "right_shoulder_flexion", 25, q);
         Set(s, "left_elbow_flexion", 20, q);
         Set(s, "right_elbow_flexion", 35, q);
         Set(s, "left_hip_flexion", 28, q);
         Set(s, "left_knee_flexion", 8, q);
         Set(s, "right_hip_flexion", -15, q);
         Set(s, "right_knee_flexion", 35, q);
         Set(s, "right_ankle_flexion", -15, q);
       }},
      {"squat", 70, false,
       [](const Skeleton& s, BodyPose* q) {
         Set(s, "waist_flexion", 25, q);
         Set(s, "left_hip_flexion", 90, q);
         Set(s, "right_hip_flexion", 90, q);
         Set(s, "left_hip_abduction", 10, q);
         Set(s, "right_hip_abduction", 10, q);
         Set(s, "left_knee_flexion", 105, q);
         Set(s, "right_knee_flexion", 105, q);
         Set(s, "left_ankle_flexion", 25, q);
         Set(s, "right_ankle_flexion", 25, q);
         Set(s, "left_shoulder_abduction", -40, q);
         Set(s, "right_shoulder_abduction", -40, q);
         Set(s, "left_shoulder_flexion", 80, q);
         Set(s, "right_shoulder_flexion", 80, q);
       }},
      {"waving", 20, false,
       [](const Skeleton& s, BodyPose* q) {
         Set(s, "left_shoulder_abduction", -38, q);
         Set(s, "right_shoulder_abduction", 50, q);
         Set(s, "right_shoulder_twist", 90, q);
         Set(s, "right_elbow_flexion", 100, q);
         Set(s, "neck_twist", -20, q);
       }},
  };

  const int columns = 4;
  const int rows = static_cast<int>((panels.size() + columns - 1) / columns);
  cv::Mat picture(rows * kPanelHeight, columns * kPanelWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  mocap::Renderer renderer;
  const int mesh_id =
      renderer.AddMesh(body.rest_vertices, body.triangles, mocap::MeshKind::kDynamic, &body.labels);
  mocap::PosedSkeleton posed;
  Eigen::Matrix3Xd vertices, normals;
  mocap::RenderOptions options;
  options.output_depth = false;
  options.output_labels = false;
  mocap::RenderMaps maps;
  for (size_t i = 0; i < panels.size(); ++i) {
    const Panel& panel = panels[i];
    BodyPose pose = sk.RestPose();
    panel.pose(sk, &pose);
    posed.Compute(sk, pose);
    mocap::SkinVertices(body, posed, &vertices);
    // Stand the posed body on the floor.
    const double floor = vertices.row(1).minCoeff();
    vertices.row(1).array() -= floor;
    mocap::ComputeVertexNormals(vertices, body.triangles, &normals);
    renderer.UpdateVertices(mesh_id, vertices);
    renderer.Commit();
    const mocap::Camera camera = MakeCamera(panel.view_yaw_degrees, {0, 1.05, 0});
    renderer.Render(camera, options, &maps);
    const Eigen::Matrix3d camera_from_world = camera.world_from_camera.linear().transpose();
    cv::Mat tile = picture(cv::Rect((i % columns) * kPanelWidth, (i / columns) * kPanelHeight,
                                    kPanelWidth, kPanelHeight));
    for (int y = 0; y < kPanelHeight; ++y) {
      for (int x = 0; x < kPanelWidth; ++x) {
        const int t = maps.triangle(x, y);
        if (t < 0) continue;
        const Eigen::Vector2f uv = maps.barycentric(x, y);
        const Eigen::Vector3i tri = body.triangles.col(t);
        const Eigen::Vector3d n_world =
            ((1.0 - uv.x() - uv.y()) * normals.col(tri[0]) + uv.x() * normals.col(tri[1]) +
             uv.y() * normals.col(tri[2]))
                .normalized();
        // Light from the camera's upper left; the normal in the camera frame faces -z.
        const Eigen::Vector3d n = camera_from_world * n_world;
        const double lambert =
            std::max(0.0, -n.dot(Eigen::Vector3d(0.35, 0.45, 0.82).normalized()));
        const double fill = std::max(0.0, -n.z());
        const double shade = 0.18 + 0.62 * lambert + 0.2 * fill;
        cv::Vec3b base(150, 175, 215);  // BGR skin-ish tone
        if (panel.part_colours) {
          int best = 0;
          const double bary[3] = {1.0 - uv.x() - uv.y(), uv.x(), uv.y()};
          for (int k = 1; k < 3; ++k) {
            if (bary[k] > bary[best]) best = k;
          }
          base = PartColour(body.labels[tri[best]]);
        }
        cv::Vec3b& pixel = tile.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          pixel[c] = static_cast<unsigned char>(std::min(255.0, base[c] * shade));
        }
      }
    }
    // Floor line at y = 0 and the title.
    Eigen::Vector2d floor_pixel;
    camera.intrinsics.Project(camera.camera_from_world() * Eigen::Vector3d(0, 0, 0), &floor_pixel);
    cv::line(tile, cv::Point(10, static_cast<int>(floor_pixel.y() + 2)),
             cv::Point(kPanelWidth - 10, static_cast<int>(floor_pixel.y() + 2)),
             cv::Scalar(160, 160, 160), 1);
    cv::putText(tile, panel.title, cv::Point(12, 26), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  // Write to a temporary file and rename, so no half-written picture is left behind.
  const std::string temp_path = out_path + ".tmp.png";
  if (!cv::imwrite(temp_path, picture) || std::rename(temp_path.c_str(), out_path.c_str()) != 0) {
    std::fprintf(stderr, "%s: cannot write the picture\n", out_path.c_str());
    return 1;
  }
  std::printf("wrote %s\n", out_path.c_str());
  return 0;
}
