#include "mocap/shape/scan_cloud.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>
#include <Eigen/Eigenvalues>
#include "mocap/body/skinning.h"
#include "mocap/io/sequence.h"
#include "mocap/preprocess/temporal_filter.h"

namespace mocap {

void ScanCloud::Clear() {
  points.resize(3, 0);
  normals.resize(3, 0);
  camera.clear();
  depth_sigma.clear();
  cos_incidence.clear();
  camera_centres.clear();
}

void ScanCloud::Append(const ScanCloud& other, int i) {
  const int n = size();
  points.conservativeResize(3, n + 1);
  normals.conservativeResize(3, n + 1);
  points.col(n) = other.points.col(i);
  normals.col(n) = other.normals.col(i);
  camera.push_back(other.camera[i]);
  depth_sigma.push_back(other.depth_sigma[i]);
  cos_incidence.push_back(other.cos_incidence[i]);
}

ScanCloudOptions::ScanCloudOptions() {
  preprocess.temporal_denoise = false;
  preprocess.floor = FloorSource::kExtrinsics;
  // Points seen at more than 75 degrees of incidence are noisy (DESIGN.md §8).
  preprocess.max_normal_angle_deg = 75.0;
}

Status ScanCloudOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(preprocess.Validate());
  if (!(capture_radius_m > 0)) return Status::Error("capture_radius_m must be positive");
  if (!(outlier_m > 0)) return Status::Error("outlier_m must be positive");
  if (!(min_valid_fraction > 0 && min_valid_fraction <= 1)) {
    return Status::Error("min_valid_fraction must be in (0, 1]");
  }
  if (stride < 1) return Status::Error("stride must be at least 1");
  return Status::Ok();
}

void AverageDepths(const std::vector<DepthImage>& frames, const ScanCloudOptions& options,
                   DepthImage* average) {
  CHECK(!frames.empty());
  const int w = frames[0].width(), h = frames[0].height();
  average->Resize(w, h, 0);
  const int n = static_cast<int>(frames.size());
  const int min_valid = std::max(1, static_cast<int>(std::ceil(options.min_valid_fraction * n)));
  std::vector<uint16_t> values;
  values.reserve(n);
  for (size_t i = 0; i < average->size(); ++i) {
    values.clear();
    for (const DepthImage& frame : frames) {
      if (frame.data()[i] != 0) values.push_back(frame.data()[i]);
    }
    if (static_cast<int>(values.size()) < min_valid) {
      average->data()[i] = 0;
      continue;
    }
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    const double median = values[values.size() / 2];
    const double tolerance =
        1000.0 * std::max(options.outlier_m, 3.0 * KinectAxialNoiseSigma(0.001 * median));
    double sum = 0;
    int count = 0;
    for (uint16_t v : values) {
      if (std::abs(v - median) <= tolerance) {
        sum += v;
        ++count;
      }
    }
    average->data()[i] = static_cast<uint16_t>(std::lround(sum / count));
  }
}

Status FuseAveragedDepths(const std::vector<Camera>& cameras,
                          const std::vector<DepthImage>& averaged, const ScanCloudOptions& options,
                          ScanCloud* cloud) {
  MOCAP_RETURN_IF_ERROR(options.Validate().WithContext("scan cloud options"));
  CHECK_EQ(cameras.size(), averaged.size());
  const Eigen::Vector3d centre = CaptureCentre(cameras);
  cloud->Clear();
  for (const Camera& camera : cameras) {
    cloud->camera_centres.push_back(camera.world_from_camera.translation());
  }
  PreprocessedFrame frame;
  for (size_t c = 0; c < cameras.size(); ++c) {
    DepthImage depth = averaged[c];
    if (depth.width() != cameras[c].intrinsics.width ||
        depth.height() != cameras[c].intrinsics.height) {
      return Status::Error("camera " + cameras[c].name +
                           ": depth image size differs from the rig's");
    }
    KeepInsideCaptureCylinder(cameras[c], centre, options.capture_radius_m, &depth);
    Preprocessor preprocessor(cameras[c], options.preprocess);
    MOCAP_RETURN_IF_ERROR(
        preprocessor.Process(depth, &frame).WithContext("camera " + cameras[c].name));
    if (frame.points.empty()) {
      return Status::Error("camera " + cameras[c].name + " sees nobody in the still frames");
    }
    const Eigen::Isometry3d& world_from_camera = cameras[c].world_from_camera;
    const int start = cloud->size();
    const int count = (static_cast<int>(frame.points.size()) + options.stride - 1) / options.stride;
    cloud->points.conservativeResize(3, start + count);
    cloud->normals.conservativeResize(3, start + count);
    int k = start;
    for (size_t i = 0; i < frame.points.size(); i += options.stride, ++k) {
      const Eigen::Vector3d p = frame.points[i].cast<double>();
      Eigen::Vector3d n = frame.point_normals[i].cast<double>();
      if (n.dot(-p) < 0) n = -n;
      cloud->points.col(k) = world_from_camera * p;
      cloud->normals.col(k) = world_from_camera.linear() * n;
      cloud->camera.push_back(static_cast<int>(c));
      cloud->depth_sigma.push_back(static_cast<float>(KinectAxialNoiseSigma(p.z())));
      cloud->cos_incidence.push_back(static_cast<float>(std::max(0.0, n.dot(-p.normalized()))));
    }
    CHECK_EQ(k, start + count);
  }
  return Status::Ok();
}

Status FuseStillFrames(const SequenceReader& reader, const std::vector<int>& frame_indices,
                       const ScanCloudOptions& options, ScanCloud* cloud) {
  if (frame_indices.empty()) return Status::Error(reader.dir() + ": no still frames to fuse");
  std::vector<Camera> cameras;
  std::vector<DepthImage> averaged(reader.num_cameras());
  std::vector<DepthImage> frames(frame_indices.size());
  for (int c = 0; c < reader.num_cameras(); ++c) {
    cameras.push_back(reader.rig().cameras[c].camera);
    for (size_t f = 0; f < frame_indices.size(); ++f) {
      MOCAP_RETURN_IF_ERROR(reader.ReadDepth(c, frame_indices[f], &frames[f]));
    }
    AverageDepths(frames, options, &averaged[c]);
  }
  return FuseAveragedDepths(cameras, averaged, options, cloud).WithContext(reader.dir());
}

ScanCloud RestSurfaceCloud(const BodyModel& body) {
  Eigen::Matrix3Xd normals;
  ComputeVertexNormals(body.rest_vertices, body.triangles, &normals);
  ScanCloud cloud;
  cloud.camera_centres = {Eigen::Vector3d(0, 1.0, 2.5), Eigen::Vector3d(0, 1.0, -2.5)};
  cloud.points = body.rest_vertices;
  cloud.normals = normals.colwise().normalized();
  for (int v = 0; v < body.num_vertices(); ++v) {
    cloud.camera.push_back(normals(2, v) >= 0.0 ? 0 : 1);
    cloud.depth_sigma.push_back(0.002f);
    cloud.cos_incidence.push_back(1.0f);
  }
  return cloud;
}

}  // namespace mocap
