#include "mocap/synth/part_training_data.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <system_error>

#include "mocap/body/builtin_motions.h"
#include "mocap/body/retarget.h"
#include "mocap/body/skinning.h"
#include "mocap/body/template_body.h"
#include "mocap/io/rig_io.h"
#include "mocap/render/renderer.h"

namespace mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Our own uniform draws: std's distributions are not the same on every standard library, and a
// seed must give the same images everywhere.
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * ((rng() >> 11) * (1.0 / 9007199254740992.0));
}
int UniformInt(std::mt19937_64& rng, int n) {
  return std::min(n - 1, static_cast<int>(Uniform(rng, 0, n)));
}

// The ranges of BodyShape::Validate (docs/body_template.md).
struct ShapeRange {
  double BodyShape::*member;
  double lower, upper;
};
constexpr ShapeRange kShapeRanges[] = {
    {&BodyShape::height, 1.2, 2.2},      {&BodyShape::shoulder_width, 0.75, 1.3},
    {&BodyShape::hip_width, 0.75, 1.35}, {&BodyShape::arm_length, 0.8, 1.2},
    {&BodyShape::leg_length, 0.8, 1.2},  {&BodyShape::torso_girth, 0.75, 1.4},
    {&BodyShape::belly, 0.5, 2.0},       {&BodyShape::arm_girth, 0.7, 1.4},
    {&BodyShape::leg_girth, 0.7, 1.4},   {&BodyShape::head_size, 0.8, 1.2},
};

}  // namespace

Status PartTrainingDataOptions::Validate() const {
  auto bad = [](const std::string& what) {
    return Status::Error("PartTrainingDataOptions: " + what);
  };
  if (num_shapes < 1 || num_shapes > 1000) return bad("num_shapes must be in 1..1000");
  if (!(shape_spread >= 0 && shape_spread <= 1)) return bad("shape_spread must be in [0, 1]");
  if (!(min_distance > 0.3 && min_distance <= max_distance && max_distance < 20))
    return bad("need 0.3 < min_distance <= max_distance < 20");
  if (!(min_camera_height >= 0 && min_camera_height <= max_camera_height && max_camera_height < 10))
    return bad("need 0 <= min_camera_height <= max_camera_height < 10");
  if (!(aim_jitter >= 0 && aim_jitter < 2)) return bad("aim_jitter must be in [0, 2)");
  if (const Status status = intrinsics.Validate(); !status.ok()) {
    return bad("intrinsics: " + status.message());
  }
  if (kinect_noise) {
    if (const Status status = kinect.Validate(); !status.ok()) {
      return bad("kinect: " + status.message());
    }
  }
  if (!motion_dir.empty() && !std::filesystem::is_directory(motion_dir))
    return Status::Error(motion_dir + ": no such folder");
  return Status::Ok();
}

struct PartTrainingData::Impl {
  PartTrainingDataOptions options;
  std::vector<BodyShape> shapes;
  std::vector<BodyModel> bodies;
  std::vector<std::unique_ptr<Renderer>> renderers;  // one per body (its mesh alone)
  std::vector<std::string> motion_names;
  std::vector<Motion> motions;  // on body 0's skeleton; joint angles fit every body
  PosedSkeleton posed;
  Eigen::Matrix3Xd vertices;
  RenderMaps maps;
  LabelImage lit;
  DepthImage depth_mm;
  std::unique_ptr<KinectNoise> noise;
};

PartTrainingData::PartTrainingData() : impl_(new Impl) {}
PartTrainingData::~PartTrainingData() = default;

int PartTrainingData::num_shapes() const { return static_cast<int>(impl_->shapes.size()); }
const BodyShape& PartTrainingData::shape(int i) const { return impl_->shapes[i]; }
const std::vector<std::string>& PartTrainingData::motion_names() const {
  return impl_->motion_names;
}
const PartTrainingDataOptions& PartTrainingData::options() const { return impl_->options; }

Status PartTrainingData::LoadMotions() {
  Impl& m = *impl_;
  const PartTrainingDataOptions& options = m.options;
  std::vector<std::string> specs = options.motions;
  if (specs.empty())
    for (const std::string& name : BuiltinMotionNames()) specs.push_back("builtin:" + name);
  if (!options.motion_dir.empty()) {
    std::vector<std::string> clips;
    std::error_code error;
    for (std::filesystem::directory_iterator it(options.motion_dir, error), end;
         !error && it != end; it.increment(error))
      if (it->path().extension() == ".bvh") clips.push_back(it->path().string());
    if (error) return Status::Error(options.motion_dir + ": " + error.message());
    std::sort(clips.begin(), clips.end());  // directory order is not reproducible
    specs.insert(specs.end(), clips.begin(), clips.end());
  }
  LoadMotionOptions load;
  load.retarget.fps = 10;  // neighbouring frames at 30 Hz add little variety, and cost retargeting
  for (const std::string& spec : specs) {
    Motion motion;
    MOCAP_RETURN_IF_ERROR(LoadMotion(spec, m.bodies[0].skeleton, load, &motion));
    MOCAP_RETURN_IF_ERROR(ValidateMotion(motion).WithContext(spec));
    m.motion_names.push_back(spec);
    m.motions.push_back(std::move(motion));
  }
  return Status::Ok();
}

Status PartTrainingData::Create(const PartTrainingDataOptions& options,
                                std::unique_ptr<PartTrainingData>* data) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<PartTrainingData> d(new PartTrainingData);
  Impl& m = *d->impl_;
  m.options = options;
  std::mt19937_64 rng(SplitMix64(options.seed ^ 0x5a4e5ULL));
  TemplateBodyOptions body_options;
  body_options.target_vertices = options.body_vertices;
  for (int s = 0; s < options.num_shapes; ++s) {
    BodyShape shape;
    BodyModel body;
    // A small, thin shape can break up into pieces at a coarse mesh resolution: such a draw is
    // replaced by another (deterministically), the default body never is.
    Status built;
    for (int attempt = 0; attempt < 20; ++attempt) {
      shape = BodyShape();
      if (s > 0) {
        for (const ShapeRange& r : kShapeRanges) {
          const double def = shape.*(r.member);
          shape.*(r.member) = Uniform(rng, def + options.shape_spread * (r.lower - def),
                                      def + options.shape_spread * (r.upper - def));
        }
      }
      built = MakeTemplateBody(shape, body_options, &body);
      if (built.ok() || s == 0) break;
    }
    MOCAP_RETURN_IF_ERROR(built);
    auto renderer = std::make_unique<Renderer>();
    renderer->AddMesh(body.rest_vertices, body.triangles, MeshKind::kDynamic, &body.labels);
    renderer->Commit();
    m.shapes.push_back(shape);
    m.bodies.push_back(std::move(body));
    m.renderers.push_back(std::move(renderer));
    // The motions right after body 0 (they are loaded on its skeleton): a bad one fails early.
    if (s == 0) MOCAP_RETURN_IF_ERROR(d->LoadMotions());
  }

  if (options.kinect_noise) m.noise = std::make_unique<KinectNoise>(options.kinect);
  *data = std::move(d);
  return Status::Ok();
}

void PartTrainingData::Generate(uint64_t index, FloatImage* depth, LabelImage* labels,
                                PartTrainingSampleInfo* info) {
  Impl& m = *impl_;
  const PartTrainingDataOptions& o = m.options;
  std::mt19937_64 rng(SplitMix64(o.seed ^ SplitMix64(index + 0x1000)));
  PartTrainingSampleInfo sample;
  sample.shape = UniformInt(rng, static_cast<int>(m.bodies.size()));
  // Motion first, then frame: long clips must not crowd out the short ones.
  sample.motion = UniformInt(rng, static_cast<int>(m.motions.size()));
  const Motion& motion = m.motions[sample.motion];
  sample.frame = UniformInt(rng, motion.num_frames());
  const BodyModel& body = m.bodies[sample.shape];
  BodyPose pose = motion.poses[sample.frame];
  body.skeleton.ClampToLimits(&pose);  // the motions were fitted to body 0's limits
  m.posed.Compute(body.skeleton, pose);
  SkinVertices(body, m.posed, &m.vertices);
  Renderer& renderer = *m.renderers[sample.shape];
  renderer.UpdateVertices(0, m.vertices);
  renderer.Commit();

  const Eigen::Vector3d pelvis = m.posed.joint_position(Part::kPelvis);
  const double azimuth = Uniform(rng, 0, 2 * kPi);
  const double distance = Uniform(rng, o.min_distance, o.max_distance);
  const double height = Uniform(rng, o.min_camera_height, o.max_camera_height);
  const Eigen::Vector3d eye(pelvis.x() + distance * std::sin(azimuth), height,
                            pelvis.z() + distance * std::cos(azimuth));
  const Eigen::Vector3d aim =
      pelvis +
      Eigen::Vector3d(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1)) * o.aim_jitter;
  sample.camera.name = "training";
  sample.camera.intrinsics = o.intrinsics;
  sample.camera.world_from_camera = MakeLookAtCamera(eye, aim);

  RenderOptions render;
  render.output_triangles = false;
  render.output_normals = o.kinect_noise;
  render.dynamic_only = true;
  renderer.Render(sample.camera, render, &m.maps);
  const CameraIntrinsics& k = o.intrinsics;
  depth->Resize(k.width, k.height);
  labels->Resize(k.width, k.height);
  if (o.kinect_noise) {
    ComputeProjectorShadows(k, m.maps.depth, o.kinect.baseline, &m.lit);
    m.noise->Apply(
        k, m.maps.depth, m.maps.normal, &m.lit, nullptr,
        NoiseSeed(o.seed, static_cast<int>(index >> 31), static_cast<int>(index & 0x7fffffff)),
        &m.depth_mm);
    for (size_t i = 0; i < depth->size(); ++i) {
      const uint16_t mm = m.depth_mm.data()[i];
      depth->data()[i] = static_cast<float>(mm) * 0.001f;
      // Edge jitter moves depth across the silhouette: keep the label only where both agree.
      labels->data()[i] = mm != 0 ? m.maps.part.data()[i] : kNoPart;
    }
  } else {
    for (size_t i = 0; i < depth->size(); ++i) {
      const float d = m.maps.depth.data()[i];
      depth->data()[i] = d;
      labels->data()[i] = d > 0 ? m.maps.part.data()[i] : kNoPart;
    }
  }
  if (info != nullptr) *info = sample;
}

}  // namespace mocap
