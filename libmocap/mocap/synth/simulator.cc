#include "mocap/synth/simulator.h"

#include <tbb/global_control.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <glog/logging.h>

#include "mocap/body/body_io.h"
#include "mocap/body/skinning.h"
#include "mocap/core/limits.h"
#include "mocap/core/rotation.h"
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/sequence.h"

namespace mocap {

constexpr const char* kSimulatorWriter = "mocap-synth";

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

bool ParseSensorNoise(const std::string& text, SensorNoise* noise) {
  if (text == "none") {
    *noise = SensorNoise::kNone;
  } else if (text == "kinect-v1") {
    *noise = SensorNoise::kKinectV1;
  } else {
    return false;
  }
  return true;
}

const char* SensorNoiseName(SensorNoise noise) {
  return noise == SensorNoise::kNone ? "none" : "kinect-v1";
}

Status SimulatorOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(kinect.Validate().WithContext("kinect noise options"));
  MOCAP_RETURN_IF_ERROR(scene.Validate());
  if (start < 0) return Status::Error("start frame " + std::to_string(start) + " is negative");
  if (frames < 0) return Status::Error("frame count " + std::to_string(frames) + " is negative");
  if (threads < 0 || threads > kMaxThreads) {
    return Status::Error("thread count " + std::to_string(threads) + " is not in [0, " +
                         std::to_string(kMaxThreads) + "]");
  }
  for (const FrameRange& range : absent) {
    if (range.begin < 0 || range.end <= range.begin) {
      return Status::Error("absent frames " + std::to_string(range.begin) + ":" +
                           std::to_string(range.end) + ": need 0 <= begin < end");
    }
  }
  for (const DarkCamera& camera : dark) {
    if (camera.camera < 0 || camera.frames.begin < 0 || camera.frames.end <= camera.frames.begin) {
      return Status::Error("dark camera " + std::to_string(camera.camera) + " frames " +
                           std::to_string(camera.frames.begin) + ":" +
                           std::to_string(camera.frames.end) +
                           ": need a camera index >= 0 and "
                           "0 <= begin < end");
    }
  }
  if (!shading.light_direction.allFinite() || shading.light_direction.norm() < 1e-9)
    return Status::Error("shading: light_direction must be a finite non-zero vector");
  return Status::Ok();
}

// ------------------------------------------------------------------------------------------------
// FrameSimulator

struct FrameSimulator::Shared {
  BodyModel body;
  CameraRig rig;
  SimulatorOptions options;
  StaticScene scene;
  std::unique_ptr<SceneShader> shader;        // points at body and scene above; Shared never moves
  std::vector<Camera> color_cameras;          // per camera (the depth camera when registered)
  std::vector<RenderMaps> static_maps;        // per camera: the scene alone
  std::vector<RenderMaps> static_color_maps;  // per camera with unregistered colour
  std::vector<ColorImage> static_color;       // per camera with colour: the scene shaded
};

namespace {

// The renderer's output for a render with every map.
RenderOptions FullRenderOptions() {
  RenderOptions o;
  o.output_depth = o.output_labels = o.output_triangles = o.output_normals = true;
  o.threads = 1;
  return o;
}

void RemapMeshIds(int to, RenderMaps* maps) {
  for (size_t i = 0; i < maps->mesh.size(); ++i)
    if (maps->mesh.data()[i] >= 0) maps->mesh.data()[i] = to;
}

template <typename T>
void CopyRect(const Image<T>& from, const CompositeRows& r, Image<T>* to) {
  for (int y = r.begin; y < r.end; ++y)
    std::copy(from.row(y) + r.x_begin, from.row(y) + r.x_end, to->row(y) + r.x_begin);
}

// Z-buffer composition of the body's render over the static scene's: every pixel where the body
// is nearer takes the body's values. The full copy of the scene happens once; afterwards only the
// rectangle the body covered in the previous frame is restored (the maps are large, the body
// small).
void Composite(const RenderMaps& scene, const RenderMaps& body, RenderMaps* out,
               CompositeRows* rect) {
  if (rect->source != &scene || out->depth.width() != scene.depth.width() ||
      out->depth.height() != scene.depth.height()) {
    *out = scene;
    rect->source = &scene;
  } else if (rect->begin < rect->end) {
    CopyRect(scene.depth, *rect, &out->depth);
    CopyRect(scene.depth_mm, *rect, &out->depth_mm);
    CopyRect(scene.silhouette, *rect, &out->silhouette);
    CopyRect(scene.part, *rect, &out->part);
    CopyRect(scene.triangle, *rect, &out->triangle);
    CopyRect(scene.mesh, *rect, &out->mesh);
    CopyRect(scene.barycentric, *rect, &out->barycentric);
    CopyRect(scene.normal, *rect, &out->normal);
  }
  const int w = scene.depth.width(), h = scene.depth.height();
  rect->begin = h;
  rect->end = 0;
  rect->x_begin = w;
  rect->x_end = 0;
  for (int y = 0; y < h; ++y) {
    const int32_t* body_mesh = body.mesh.row(y);
    const float* body_depth = body.depth.row(y);
    const float* scene_depth = scene.depth.row(y);
    for (int x = 0; x < w; ++x) {
      if (body_mesh[x] < 0) continue;
      const float zb = body_depth[x], zs = scene_depth[x];
      if (!(zb > 0) || (zs > 0 && zs <= zb)) continue;
      rect->begin = std::min(rect->begin, y);
      rect->end = y + 1;
      rect->x_begin = std::min(rect->x_begin, x);
      rect->x_end = std::max(rect->x_end, x + 1);
      out->depth(x, y) = zb;
      out->depth_mm(x, y) = body.depth_mm(x, y);
      out->silhouette(x, y) = 1;
      out->part(x, y) = body.part(x, y);
      out->triangle(x, y) = body.triangle(x, y);
      out->mesh(x, y) = kSimBodyMesh;
      out->barycentric(x, y) = body.barycentric(x, y);
      out->normal(x, y) = body.normal(x, y);
    }
  }
}

}  // namespace

Status FrameSimulator::MakeShared(const BodyModel& body, const CameraRig& rig,
                                  const std::vector<Eigen::Vector3d>& subject_positions,
                                  const SimulatorOptions& options,
                                  std::shared_ptr<const Shared>* shared_out) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(body.Validate().WithContext("subject body"));
  MOCAP_RETURN_IF_ERROR(ValidateRig(rig, "rig"));
  auto shared = std::make_shared<Shared>();
  shared->body = body;
  shared->rig = rig;
  shared->options = options;
  shared->options.progress = nullptr;
  MOCAP_RETURN_IF_ERROR(MakeStaticScene(rig, subject_positions, options.scene, &shared->scene));
  shared->shader = std::make_unique<SceneShader>(options.shading, &shared->body, &shared->scene);

  Renderer renderer;
  if (shared->scene.triangles.cols() > 0)
    renderer.AddMesh(shared->scene.vertices, shared->scene.triangles, MeshKind::kStatic);
  renderer.Commit();
  RenderOptions full = FullRenderOptions();
  full.crop_to_bounds = false;
  full.threads = 0 < options.threads ? options.threads : 2;
  const int num_cameras = static_cast<int>(rig.cameras.size());
  shared->color_cameras.resize(num_cameras);
  shared->static_maps.resize(num_cameras);
  shared->static_color_maps.resize(num_cameras);
  shared->static_color.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    const RigCamera& rc = rig.cameras[c];
    renderer.Render(rc.camera, full, &shared->static_maps[c]);
    RemapMeshIds(kSimSceneMesh, &shared->static_maps[c]);
    shared->static_maps[c].Invalidate();  // written to by hand (see RenderMaps)
    Camera color_camera = rc.camera;
    if (rc.has_color && !rc.color_registered) {
      color_camera.name = rc.camera.name + "_color";
      color_camera.intrinsics = rc.color;
      color_camera.world_from_camera = rc.camera.world_from_camera * rc.depth_from_color;
    }
    shared->color_cameras[c] = color_camera;
    if (rc.has_color && options.write_color) {
      const RenderMaps* maps = &shared->static_maps[c];
      if (!rc.color_registered) {
        renderer.Render(color_camera, full, &shared->static_color_maps[c]);
        RemapMeshIds(kSimSceneMesh, &shared->static_color_maps[c]);
        shared->static_color_maps[c].Invalidate();
        maps = &shared->static_color_maps[c];
      }
      shared->shader->Shade(color_camera, *maps, kSimBodyMesh, kSimSceneMesh, Eigen::Matrix3Xd(),
                            &shared->static_color[c]);
    }
  }
  *shared_out = std::move(shared);
  return Status::Ok();
}

FrameSimulator::FrameSimulator(std::shared_ptr<const Shared> shared)
    : shared_(std::move(shared)), noise_(shared_->options.kinect) {
  body_mesh_ = renderer_.AddMesh(shared_->body.rest_vertices, shared_->body.triangles,
                                 MeshKind::kDynamic, &shared_->body.labels);
  renderer_.Commit();
}

FrameSimulator::~FrameSimulator() = default;

const StaticScene& FrameSimulator::scene() const { return shared_->scene; }

void FrameSimulator::Simulate(const BodyPose& pose, int frame, std::vector<SimulatedView>* views) {
  const Shared& s = *shared_;
  const BodyModel& body = s.body;
  const int num_cameras = static_cast<int>(s.rig.cameras.size());
  if (static_cast<int>(views->size()) != num_cameras) views->resize(num_cameras);
  posed_.Compute(body.skeleton, pose);
  SkinVertices(body, posed_, &vertices_);
  ComputeVertexNormals(vertices_, body.triangles, &normals_);
  renderer_.UpdateVertices(body_mesh_, vertices_);
  renderer_.Commit();

  const bool kinect = s.options.noise == SensorNoise::kKinectV1;
  const RenderOptions full = FullRenderOptions();
  for (int c = 0; c < num_cameras; ++c) {
    SimulatedView& view = (*views)[c];
    renderer_.Render(s.rig.cameras[c].camera, full, &body_maps_);
    Composite(s.static_maps[c], body_maps_, &view.maps, &view.composite_rows);
  }
  const bool interference = kinect && s.options.kinect.interference_fraction > 0 && num_cameras > 1;
  for (int c = 0; c < num_cameras; ++c) {
    SimulatedView& view = (*views)[c];
    const Camera& camera = s.rig.cameras[c].camera;
    const CameraIntrinsics& k = camera.intrinsics;
    if (!kinect) {
      ExactDepthMm(view.maps.depth, &view.depth);
      continue;
    }
    ComputeProjectorShadows(k, view.maps.depth, s.options.kinect.baseline, &view.projector_lit);
    if (interference) {
      // other_lit = OR over the other sensors of what they light. Their projectors are taken at
      // their cameras (7.5 cm off), whose depth maps are at hand: a speckle mask needs no more.
      if (view.other_lit.width() != k.width || view.other_lit.height() != k.height)
        view.other_lit.Resize(k.width, k.height);
      view.other_lit.Fill(0);
      for (int j = 0; j < num_cameras; ++j) {
        if (j == c) continue;
        const Camera& other = s.rig.cameras[j].camera;
        ComputeProjectorVisibility(k, view.maps.depth,
                                   other.camera_from_world() * camera.world_from_camera,
                                   other.intrinsics, (*views)[j].maps.depth, false, &scratch_lit_);
        for (size_t i = 0; i < scratch_lit_.size(); ++i)
          view.other_lit.data()[i] |= scratch_lit_.data()[i];
      }
    }
    noise_.Apply(k, view.maps.depth, view.maps.normal, &view.projector_lit,
                 interference ? &view.other_lit : nullptr, NoiseSeed(s.options.seed, c, frame),
                 &view.depth);
  }

  for (int c = 0; c < num_cameras; ++c) {
    SimulatedView& view = (*views)[c];
    const RigCamera& rc = s.rig.cameras[c];
    if (!rc.has_color || !s.options.write_color) {
      view.color = ColorImage();
      continue;
    }
    view.color = s.static_color[c];
    const RenderMaps* maps = &view.maps;
    if (!rc.color_registered) {
      renderer_.Render(s.color_cameras[c], full, &body_maps_);
      Composite(s.static_color_maps[c], body_maps_, &color_maps_, &color_rows_);
      maps = &color_maps_;
    }
    s.shader->Shade(s.color_cameras[c], *maps, kSimBodyMesh, kSimSceneMesh, normals_, &view.color,
                    kSimBodyMesh);
  }
}

// ------------------------------------------------------------------------------------------------
// Motion resampling

BodyPose InterpolateMotion(const Motion& motion, double time) {
  CHECK(!motion.poses.empty());
  const int n = static_cast<int>(motion.poses.size());
  const double s = std::clamp(time * motion.fps, 0.0, static_cast<double>(n - 1));
  const int i = std::min(static_cast<int>(std::floor(s)), n - 1);
  const double a = s - i;
  if (i >= n - 1 || a < 1e-12) return motion.poses[i];
  const BodyPose& p0 = motion.poses[i];
  const BodyPose& p1 = motion.poses[i + 1];
  BodyPose pose = (1 - a) * p0 + a * p1;
  // The root rotation by slerp, expressed as the rotation vector nearest to the linear blend:
  // motions keep the vector continuous (its length may pass pi), and so must the result.
  const Eigen::Quaterniond q0(RotationFromVector(p0.segment<3>(3)));
  const Eigen::Quaterniond q1(RotationFromVector(p1.segment<3>(3)));
  const Eigen::Vector3d v = VectorFromRotation(q0.slerp(a, q1).toRotationMatrix());
  const Eigen::Vector3d blend = pose.segment<3>(3);
  Eigen::Vector3d best = v;
  const double angle = v.norm();
  if (angle > 1e-9) {
    for (int k = -3; k <= 3; ++k) {
      const Eigen::Vector3d candidate = v * (1.0 + 2.0 * kPi * k / angle);
      if ((candidate - blend).norm() < (best - blend).norm()) best = candidate;
    }
  }
  pose.segment<3>(3) = best;
  return pose;
}

int AvailableFrames(const Motion& motion, double fps, int start) {
  const int n = static_cast<int>(motion.poses.size());
  if (start < 0 || start >= n || !(motion.fps > 0) || !(fps > 0)) return 0;
  return static_cast<int>(std::floor((n - 1 - start) * fps / motion.fps + 1e-9)) + 1;
}

// ------------------------------------------------------------------------------------------------
// SimulateSequence

namespace {

Status RunSimulation(const BodyModel& subject, const std::vector<BodyPose>& poses,
                     const CameraRig& rig, const SimulatorOptions& options,
                     const std::string& dir) {
  const int num_frames = static_cast<int>(poses.size());
  for (const SimulatorOptions::DarkCamera& dark : options.dark) {
    if (dark.camera >= static_cast<int>(rig.cameras.size())) {
      return Status::Error("dark camera " + std::to_string(dark.camera) + ": the rig has " +
                           std::to_string(rig.cameras.size()) + " cameras");
    }
  }
  std::vector<Eigen::Vector3d> roots;
  for (const BodyPose& pose : poses) roots.push_back(pose.head<3>());
  std::shared_ptr<const FrameSimulator::Shared> shared;
  MOCAP_RETURN_IF_ERROR(FrameSimulator::MakeShared(subject, rig, roots, options, &shared));

  // Ground truth: the evaluation joints are the subject's sites of the same names.
  const std::vector<std::string>& joint_names = EvaluationJointNames();
  std::vector<int> sites;
  for (const std::string& name : joint_names) {
    const int site = subject.skeleton.SiteIndex(name);
    if (site < 0) return Status::Error("subject body: no site '" + name + "' (evaluation joint)");
    sites.push_back(site);
  }
  JointTrack joints;
  joints.joint_names = joint_names;
  Motion truth_motion;
  truth_motion.fps = rig.fps;
  truth_motion.poses = poses;
  std::vector<int64_t> timestamps(num_frames);
  PosedSkeleton posed;
  for (int k = 0; k < num_frames; ++k) {
    timestamps[k] = static_cast<int64_t>(std::llround(k * 1e6 / rig.fps));
    const double time = timestamps[k] * 1e-6;
    posed.Compute(subject.skeleton, poses[k]);
    std::vector<Eigen::Vector3d> positions;
    for (int site : sites) positions.push_back(posed.SitePosition(subject.skeleton.sites()[site]));
    joints.AddFrame(k, time, std::move(positions));
  }

  SequenceWriter writer;
  SequenceWriterOptions writer_options;
  writer_options.writer = kSimulatorWriter;
  MOCAP_RETURN_IF_ERROR(writer.Open(dir, rig, writer_options));

  // Frames are simulated in parallel in `slots` FrameSimulators and written in order. Tokens
  // finish in order, so frame k and frame k + slots are never alive together: slot = k % slots.
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  const int slots = std::max(2, std::min(threads + 1, 8));
  std::vector<std::unique_ptr<FrameSimulator>> simulators;
  std::vector<std::vector<SimulatedView>> views(slots);
  for (int i = 0; i < slots; ++i) simulators.push_back(std::make_unique<FrameSimulator>(shared));
  const int num_cameras = static_cast<int>(rig.cameras.size());
  Status write_status;
  std::atomic<bool> failed(false);
  int next = 0, written = 0;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_pipeline(
        static_cast<size_t>(slots),
        tbb::make_filter<void, int>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control&
                                                                               control) {
          if (next >= num_frames || failed) {
            control.stop();
            return 0;
          }
          return next++;
        }) & tbb::make_filter<int, int>(tbb::filter_mode::parallel, [&](int frame) {
          if (!failed) {
            BodyPose pose = poses[frame];
            for (const SimulatorOptions::FrameRange& range : options.absent) {
              if (frame >= range.begin && frame < range.end) pose[0] += 1000.0;  // out of view
            }
            simulators[frame % slots]->Simulate(pose, frame, &views[frame % slots]);
            for (const SimulatorOptions::DarkCamera& dark : options.dark) {
              if (frame < dark.frames.begin || frame >= dark.frames.end) continue;
              SimulatedView& view = views[frame % slots][dark.camera];
              view.depth.Fill(0);
              if (!view.color.empty()) view.color.Fill(Rgb8{0, 0, 0});
            }
          }
          return frame;
        }) & tbb::make_filter<int, void>(tbb::filter_mode::serial_in_order, [&](int frame) {
          if (failed) return;
          for (int c = 0; c < num_cameras; ++c) {
            const SimulatedView& view = views[frame % slots][c];
            const Status status = writer.AddFrame(c, frame, timestamps[frame], view.depth,
                                                  view.color.empty() ? nullptr : &view.color);
            if (!status.ok()) {
              write_status = status;
              failed = true;
              return;
            }
          }
          ++written;
          if (options.progress) options.progress(written, num_frames);
        }));
  });
  MOCAP_RETURN_IF_ERROR(write_status);
  writer.SetTruth(joints);
  MOCAP_RETURN_IF_ERROR(writer.Close());
  const std::string truth = JoinPath(dir, "truth");
  MOCAP_RETURN_IF_ERROR(EnsureDirectory(truth));
  MOCAP_RETURN_IF_ERROR(
      WriteMotionCsv(JoinPath(truth, "poses.csv"), subject.skeleton, truth_motion));
  MOCAP_RETURN_IF_ERROR(WriteBodyFolder(JoinPath(truth, "body"), subject));
  for (size_t c = 0; c < rig.cameras.size() && options.camera_joints; ++c) {
    JointTrack seen = joints;
    const Eigen::Isometry3d camera_from_world = rig.cameras[c].camera.camera_from_world();
    for (auto& positions : seen.positions) {
      for (Eigen::Vector3d& p : positions) p = camera_from_world * p;
    }
    MOCAP_RETURN_IF_ERROR(
        WriteJointsCsv(JoinPath(truth, "joints_" + rig.cameras[c].camera.name + ".csv"), seen));
  }
  return Status::Ok();
}

}  // namespace

OutputKind SimulatedSequenceKind() { return SequenceFolderKind(kSimulatorWriter); }

Status SimulateSequence(const BodyModel& subject, const Motion& motion, const CameraRig& rig,
                        const SimulatorOptions& options, const std::string& out_dir) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(ValidateMotion(motion).WithContext("motion"));
  MOCAP_RETURN_IF_ERROR(ValidateRig(rig, "rig"));
  if (out_dir.empty()) return Status::Error("no output folder given");
  const int num_poses = static_cast<int>(motion.poses.size());
  if (options.start >= num_poses)
    return Status::Error("motion: start frame " + std::to_string(options.start) +
                         " is past its last frame " + std::to_string(num_poses - 1));
  const int available = AvailableFrames(motion, rig.fps, options.start);
  const int frames = options.frames > 0 ? options.frames : available;
  if (frames > available) {
    std::ostringstream m;
    m << "motion: " << options.frames << " frames asked for, but it has only " << available
      << " at " << rig.fps << " fps from frame " << options.start << " (" << num_poses
      << " frames at " << motion.fps << " fps)";
    return Status::Error(m.str());
  }
  std::vector<BodyPose> poses(frames);
  const double start_time = options.start / motion.fps;
  for (int k = 0; k < frames; ++k) poses[k] = InterpolateMotion(motion, start_time + k / rig.fps);

  // Written beside out_dir and swapped in whole: an interrupt leaves the old sequence or none,
  // never a part; only a sequence of mocap-synth's is replaced.
  StagedFolder staged;
  MOCAP_RETURN_IF_ERROR(staged.Begin(out_dir, SimulatedSequenceKind()));
  MOCAP_RETURN_IF_ERROR(RunSimulation(subject, poses, rig, options, staged.folder()));
  return staged.Commit();
}

}  // namespace mocap
