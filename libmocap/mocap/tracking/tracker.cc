#include "mocap/tracking/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include <glog/logging.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "mocap/core/parallel.h"
#include "mocap/core/rotation.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/energy/tracking_state.h"
#include "mocap/io/motion_csv.h"

namespace mocap {
namespace {

double MeanRatio(const std::vector<double>& ratios) {
  double sum = 0.0;
  for (double ratio : ratios) sum += ratio;
  return ratios.empty() ? 0.0 : sum / static_cast<double>(ratios.size());
}

// The body's heading (radians about +Y) in a state: where its left (+X at rest) points.
double HeadingOfState(const Eigen::VectorXd& state) {
  const Eigen::Vector3d left = RotationFromVector(state.segment<3>(3)) * Eigen::Vector3d::UnitX();
  return std::atan2(-left.z(), left.x());
}

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// The rig's capture volume is where at least two cameras see (one, with one camera): a person
// wholly outside it (beside or behind a camera, seen at an image border by one camera only) can
// be neither detected nor tracked well. The foreground pixels of a camera whose points lie inside
// the view (image and 0.3 m or more in front) of that many cameras, estimated from the point
// sample; the most over the cameras.
int ForegroundInCaptureVolume(const std::vector<Camera>& cameras,
                              const std::vector<PreprocessedFrame>& observed) {
  const int num_cameras = static_cast<int>(cameras.size());
  const int needed = std::min(2, num_cameras);
  std::vector<Eigen::Isometry3d> camera_from_world;  // inverted once, not per point
  for (const Camera& camera : cameras) camera_from_world.push_back(camera.camera_from_world());
  int most = 0;
  for (int c = 0; c < num_cameras; ++c) {
    const PreprocessedFrame& frame = observed[c];
    if (frame.points.empty()) continue;
    int inside = 0;
    for (const Eigen::Vector3f& point : frame.points) {
      const Eigen::Vector3d world = cameras[c].world_from_camera * point.cast<double>();
      int seen = 1;  // by camera c
      for (int d = 0; d < num_cameras && seen < needed; ++d) {
        if (d == c) continue;
        const Eigen::Vector3d in_d = camera_from_world[d] * world;
        Eigen::Vector2d pixel;
        const CameraIntrinsics& k = cameras[d].intrinsics;
        if (in_d.z() > 0.3 && k.Project(in_d, &pixel) && pixel.x() >= 0 && pixel.y() >= 0 &&
            pixel.x() < k.width && pixel.y() < k.height) {
          ++seen;
        }
      }
      if (seen >= needed) ++inside;
    }
    const double fraction = static_cast<double>(inside) / frame.points.size();
    most = std::max(most, static_cast<int>(std::lround(fraction * frame.num_foreground)));
  }
  return most;
}

}  // namespace

TrackerOptions::TrackerOptions() : terms(DefaultTermConfigs()) {
  // Tuned on synthetic 150-frame swing and turn-360 clips (docs/tracking.md): the paper's
  // previous 12.33 / temporal 11.5 over-smooth fast limbs in our units; 1 / 1 cut the error of
  // two cameras from 13.5 to 2.3 mm (swing) and 7.4 to 3.4 mm (turn-360).
  for (TermConfig& config : terms) {
    if (config.name == "previous" || config.name == "temporal") config.weight = 1.0;
  }
  // The temporal term (q_{i+1} - 2 q_i + q_{i-1} against the predicted q_{i+1}) is left out:
  // over the 7 clips of bench/tracking_results.sh it raised the mean error from 2.9 to 3.7 mm
  // with quadratic prediction (the prediction itself, the frame's starting state, is what
  // helps: 2.9 mm against 3.3 mm with none). `--weights temporal=W` adds it back.
  terms.erase(std::remove_if(terms.begin(), terms.end(),
                             [](const TermConfig& config) { return config.name == "temporal"; }),
              terms.end());
  // A frame's solve stops once a step lowers the energy by less than 0.1 %: on the 7 clips of
  // bench/tracking_results.sh the solver otherwise ran its 10 iterations on nearly every frame
  // for sub-millimetre gains (docs/tracking.md, "Speed").
  solver.cost_tolerance = 1e-3;
  // The extra term on every 4th pixel (the depth term keeps every 2nd): its kd-tree queries were
  // a third of the terms' time, and the 7 clips' mean error did not change (docs/tracking.md).
  term_options.extra.stride = 4;
  // The world floor (y = 0) through the calibrated extrinsics: exact for a calibrated rig, and
  // no RANSAC fit that a large person in view could mislead.
  preprocess.floor = FloorSource::kExtrinsics;
}

Status TrackerOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(term_options.Validate().WithContext("term options"));
  MOCAP_RETURN_IF_ERROR(solver.Validate().WithContext("solver options"));
  MOCAP_RETURN_IF_ERROR(preprocess.Validate().WithContext("preprocess options"));
  MOCAP_RETURN_IF_ERROR(background.Validate().WithContext("background options"));
  MOCAP_RETURN_IF_ERROR(failure.Validate().WithContext("failure options"));
  if (failure_check_stride < 1) return Status::Error("failure_check_stride must be >= 1");
  MOCAP_RETURN_IF_ERROR(limb_check.Validate());
  MOCAP_RETURN_IF_ERROR(limb_search.Validate());
  if (prediction_window < 1) return Status::Error("prediction_window must be at least 1");
  if (prediction_states_per_order < 1) {
    return Status::Error("prediction_states_per_order must be at least 1");
  }
  if (!(expected_region_radius_m > 0.0)) {
    return Status::Error("expected_region_radius_m must be positive");
  }
  if (std::isnan(preprocess_region_margin_m)) {
    return Status::Error("preprocess_region_margin_m must be a number");
  }
  if (threads < 1) return Status::Error("threads must be at least 1");
  if (!(min_detected_ratio >= 0.0 && min_detected_ratio <= 1.0) || redetect_frames < 0) {
    return Status::Error("min_detected_ratio must be in [0, 1] and redetect_frames >= 0");
  }
  if (min_person_pixels < 0 || !(min_detection_ratio >= 0.0 && min_detection_ratio <= 1.0)) {
    return Status::Error("min_person_pixels must be >= 0 and min_detection_ratio in [0, 1]");
  }
  if (!(poor_fit_redetect_below_ratio >= 0.0 && poor_fit_redetect_below_ratio <= 1.0) ||
      poor_fit_redetect_interval < 1) {
    return Status::Error(
        "poor_fit_redetect_below_ratio must be in [0, 1] and poor_fit_redetect_interval >= 1");
  }
  if (!(turn_search_below_ratio >= 0.0 && turn_search_below_ratio <= 1.0) ||
      !(turn_search_margin >= 0.0) || turn_search_retry_frames < 0) {
    return Status::Error(
        "turn_search_below_ratio must be in [0, 1], turn_search_margin and "
        "turn_search_retry_frames >= 0");
  }
  for (double angle : turn_search_angles) {
    if (!std::isfinite(angle)) return Status::Error("turn_search_angles must be finite");
  }
  if (heading_check_frames < 0 || heading_early_frames < 1 || detection_polish_solves < 0 ||
      !(heading_tie_margin >= 0.0 && heading_tie_margin <= 1.0) ||
      !(heading_switch_margin >= 0.0 && heading_switch_margin <= 1.0) ||
      !(heading_clear_margin >= heading_switch_margin && heading_clear_margin <= 1.0)) {
    return Status::Error(
        "heading_check_frames and detection_polish_solves must be >= 0, heading_early_frames "
        ">= 1 and the heading margins "
        "in [0, 1], the clear margin at least the switch margin");
  }
  if (terms.empty()) return Status::Error("no energy terms");
  std::vector<std::unique_ptr<Term>> created;
  return CreateTrackerTerms(*this, 2, &created);
}

Status CreateTrackerTerms(const TrackerOptions& options, int num_cameras,
                          std::vector<std::unique_ptr<Term>>* terms) {
  BuiltinTermOptions term_options = options.term_options;
  const bool predicts = options.temporal != TemporalModel::kNone;
  if (predicts) {
    term_options.temporal.order = TemporalModelOrder(options.temporal);
    term_options.temporal.window = options.prediction_window;
  }
  TermRegistry registry;
  MOCAP_RETURN_IF_ERROR(RegisterBuiltinTerms(term_options, &registry));
  if (options.register_terms) {
    MOCAP_RETURN_IF_ERROR(options.register_terms(&registry).WithContext("user terms"));
  }
  std::vector<std::unique_ptr<Term>> all;
  MOCAP_RETURN_IF_ERROR(registry.CreateAll(options.terms, &all));
  terms->clear();
  for (std::unique_ptr<Term>& term : all) {
    if (term->needs_prediction() && !predicts) continue;
    if (term->min_cameras() > num_cameras) continue;
    terms->push_back(std::move(term));
  }
  return Status::Ok();
}

Status Tracker::Create(const BodyModel& body, std::vector<Camera> cameras, TrackerOptions options,
                       std::unique_ptr<Tracker>* tracker) {
  if (cameras.empty()) return Status::Error("a tracker needs at least one camera");
  std::unique_ptr<Tracker> created(new Tracker(body, std::move(cameras), std::move(options)));
  MOCAP_RETURN_IF_ERROR(created->Init());
  *tracker = std::move(created);
  return Status::Ok();
}

Status Tracker::AddTerm(std::unique_ptr<Term> term) {
  CHECK(term != nullptr);
  if (term->name().empty()) return Status::Error("a term needs a name");
  if (!std::isfinite(term->weight()) || term->weight() < 0.0) {
    return Status::Error("term " + term->name() + ": weight must be finite and >= 0");
  }
  for (const Term* existing : term_pointers_) {
    if (existing->name() == term->name()) {
      return Status::Error("term " + term->name() + " is already in use");
    }
  }
  uses_color_ = uses_color_ || (term->needs_color() && term->weight() > 0.0);
  term_pointers_.push_back(term.get());
  terms_.push_back(std::move(term));
  terms_added_ = true;
  candidate_workspace_.reset();
  return Status::Ok();
}

Tracker::Tracker(const BodyModel& body, std::vector<Camera> cameras, TrackerOptions options)
    : body_(body),
      cameras_(std::move(cameras)),
      options_(std::move(options)),
      detector_(options_.failure) {
  CHECK(!cameras_.empty());
  layout_.num_cameras = num_cameras();
}

struct Tracker::CandidateWorkspace {
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<MeshBodyRenderer> body_renderer;
  std::vector<std::unique_ptr<Term>> terms;
  std::vector<Term*> term_pointers;
  EnergyContext context;
  std::vector<RenderMaps> final_maps;
};

Tracker::~Tracker() = default;

void Tracker::SetDetector(PoseDetector* detector) {
  pose_detector_ = detector;
  // Its buffers now, before a live capture starts, rather than in the first frame's detection;
  // and the candidates' second workspace, with its maps touched.
  if (pose_detector_ != nullptr) {
    pose_detector_->Reserve(cameras_);
    if (ready_ && CanSolveCandidatesInParallel()) {
      const Status made = MakeCandidateWorkspace();
      CHECK(made.ok()) << made.message();  // the same terms Init created
    }
  }
}

Status Tracker::MakeCandidateWorkspace() {
  if (candidate_workspace_) return Status::Ok();
  auto workspace = std::make_unique<CandidateWorkspace>();
  workspace->renderer = std::make_unique<Renderer>();
  const int mesh = workspace->renderer->AddMesh(body_.rest_vertices, body_.triangles,
                                                MeshKind::kDynamic, &body_.labels);
  workspace->renderer->Commit();
  RenderOptions render_options;
  render_options.threads = 1;
  workspace->body_renderer =
      std::make_unique<MeshBodyRenderer>(workspace->renderer.get(), mesh, render_options);
  MOCAP_RETURN_IF_ERROR(CreateTrackerTerms(options_, num_cameras(), &workspace->terms));
  CHECK_EQ(workspace->terms.size(), terms_.size());
  for (const auto& term : workspace->terms) workspace->term_pointers.push_back(term.get());
  workspace->context = context_;
  workspace->final_maps.assign(cameras_.size(), RenderMaps());
  WarmUpMaps(workspace->body_renderer.get(), &workspace->context, &workspace->final_maps);
  candidate_workspace_ = std::move(workspace);
  return Status::Ok();
}

bool Tracker::CanSolveCandidatesInParallel() const {
  // Terms a user added cannot be created again; an extra term that keeps its index between
  // solves would make each solve depend on the one before.
  return options_.threads > 1 && !terms_added_ &&
         options_.term_options.extra.tree_rebuild_distance_m == 0.0;
}

Status Tracker::Init() {
  MOCAP_RETURN_IF_ERROR(options_.Validate());
  site_of_joint_.clear();
  for (const std::string& name : EvaluationJointNames()) {
    const int site = body_.skeleton.SiteIndex(name);
    if (site < 0) return Status::Error("the body has no site for evaluation joint " + name);
    site_of_joint_.push_back(site);
  }

  MOCAP_RETURN_IF_ERROR(CreateTrackerTerms(options_, num_cameras(), &terms_));
  uses_color_ = false;
  term_pointers_.clear();
  for (const auto& term : terms_) {
    uses_color_ = uses_color_ || (term->needs_color() && term->weight() > 0.0);
    term_pointers_.push_back(term.get());
  }
  const int extra_stride = options_.term_options.extra.stride;

  preprocessors_.clear();
  detection_preprocessors_.clear();
  // Detection frames are preprocessed without temporal denoising (there is no history to trust)
  // and with a wider floor margin: without a background, the floor's noisy far pixels rise a
  // few centimetres above y = 0 and would join the feet into one large component.
  PreprocessOptions detection_options = options_.preprocess;
  detection_options.temporal_denoise = false;
  detection_options.floor_margin_m = std::max(detection_options.floor_margin_m, 0.1);
  // The tracked frames need points and normals only where the extra term looks (its stride).
  PreprocessOptions tracking_options = options_.preprocess;
  tracking_options.point_stride = extra_stride > 0 ? extra_stride : options_.solver.render_stride;
  detection_options.point_stride = 1;
  for (const Camera& camera : cameras_) {
    preprocessors_.push_back(std::make_unique<Preprocessor>(camera, tracking_options));
    detection_preprocessors_.push_back(std::make_unique<Preprocessor>(camera, detection_options));
  }
  observations_.assign(cameras_.size(), PreprocessedFrame());
  final_maps_.assign(cameras_.size(), RenderMaps());
  previous_colors_.assign(cameras_.size(), ColorImage());
  have_previous_color_.assign(cameras_.size(), false);

  renderer_ = std::make_unique<Renderer>();
  const int mesh =
      renderer_->AddMesh(body_.rest_vertices, body_.triangles, MeshKind::kDynamic, &body_.labels);
  renderer_->Commit();
  RenderOptions render_options;
  render_options.threads = options_.threads;
  body_renderer_ = std::make_unique<MeshBodyRenderer>(renderer_.get(), mesh, render_options);

  // Rotation blocks of the predicted state: the root and every camera correction's r_c.
  PolynomialPredictorOptions predictor_options;
  predictor_options.order = std::max(0, TemporalModelOrder(options_.temporal));
  predictor_options.window = options_.prediction_window;
  predictor_options.states_per_order = options_.prediction_states_per_order;
  predictor_options.rotation_vector_offsets = {3};
  for (int c = 1; c < num_cameras(); ++c) {
    predictor_options.rotation_vector_offsets.push_back(layout_.CameraOffset(c));
  }
  predictor_ = PolynomialPredictor(predictor_options);

  capture_centre_ = CaptureCentre(cameras_);
  limb_search_.reset();
  if (options_.limb_check.enabled && options_.limb_search.enabled) {
    limb_search_ = std::make_unique<LimbSearch>(body_, options_.limb_search);
  }
  limb_retry_wait_.fill(0);
  poor_fit_wait_ = 0;
  // How far from its root joint a limb reaches: its two long segments and the hand or foot.
  for (int l = 0; l < kNumLimbs; ++l) {
    const std::array<Part, 3> parts = LimbParts(static_cast<Limb>(l));
    const Skeleton& skeleton = body_.skeleton;
    const double segments =
        (skeleton.rest_joint_centre(parts[1]) - skeleton.rest_joint_centre(parts[0])).norm() +
        (skeleton.rest_joint_centre(parts[2]) - skeleton.rest_joint_centre(parts[1])).norm();
    limb_reach_[l] = 1.35 * segments;
  }

  context_ = EnergyContext();
  context_.body = &body_;
  context_.layout = layout_;
  context_.threads = options_.threads;
  context_.cameras.resize(cameras_.size());
  for (size_t c = 0; c < cameras_.size(); ++c) {
    context_.cameras[c].camera = cameras_[c];
    context_.cameras[c].observation = &observations_[c];
  }
  WarmUpMaps(body_renderer_.get(), &context_, &final_maps_);
  ready_ = true;
  initialised_ = false;
  return Status::Ok();
}

void Tracker::WarmUpMaps(MeshBodyRenderer* renderer, EnergyContext* context,
                         std::vector<RenderMaps>* final_maps) const {
  // Renders the body once into every map a frame renders into, at the strides it uses, and
  // leaves the maps empty again with their memory kept: their first touch (tens of megabytes)
  // then happens here, before a live capture starts, and not in the first frame (docs/live.md,
  // "The first frame"). Emptied, they read as never rendered, so no frame sees these renders.
  renderer->UpdateBody(body_.rest_vertices);
  for (int c = 0; c < num_cameras(); ++c) {
    RenderMaps& maps = context->cameras[c].maps;
    renderer->Render(cameras_[c], options_.solver.render_stride, &maps);
    maps.ClearKeepingMemory();
    renderer->Render(cameras_[c], 1, &(*final_maps)[c]);
    (*final_maps)[c].ClearKeepingMemory();
  }
}

Status Tracker::SetBackground(int camera, const FloatImage& background_m) {
  CHECK(ready_) << "Tracker::Init first";
  CHECK(camera >= 0 && camera < num_cameras());
  const CameraIntrinsics& intrinsics = cameras_[camera].intrinsics;
  if (background_m.width() != intrinsics.width || background_m.height() != intrinsics.height) {
    return Status::Error("background of camera " + cameras_[camera].name + " is " +
                         std::to_string(background_m.width()) + "x" +
                         std::to_string(background_m.height()) + ", the camera " +
                         std::to_string(intrinsics.width) + "x" +
                         std::to_string(intrinsics.height));
  }
  backgrounds_.resize(cameras_.size());
  backgrounds_[camera] = background_m;
  backgrounds_pending_ = true;
  return Status::Ok();
}

void Tracker::ApplyBackgrounds() {
  backgrounds_pending_ = false;
  context_.SetState(start_state_);
  body_renderer_->UpdateBody(context_.vertices);
  for (int c = 0; c < num_cameras() && c < static_cast<int>(backgrounds_.size()); ++c) {
    if (backgrounds_[c].empty()) continue;
    FloatImage background = backgrounds_[c];
    body_renderer_->Render(context_.cameras[c].render_camera, 1, &check_maps_);
    const int width = background.width(), height = background.height();
    const int radius = std::max(1, options_.background_clear_dilation_px * width / 640);
    float farthest = 0.0f;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (check_maps_.silhouette(x, y)) farthest = std::max(farthest, check_maps_.depth(x, y));
      }
    }
    if (farthest > 0.0f) {
      const float limit = farthest + static_cast<float>(options_.background_clear_depth_m);
      dilation_.Apply(check_maps_.silhouette, radius, &clear_mask_);
      const LabelImage& mask = clear_mask_;
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          if (mask(x, y) && background(x, y) > 0.0f && background(x, y) < limit) {
            background(x, y) = 0.0f;
          }
        }
      }
    }
    const Status status = preprocessors_[c]->SetBackground(background);
    CHECK(status.ok()) << status.message();  // the size was checked in SetBackground
  }
}

void Tracker::Initialise(const BodyPose& pose) {
  CHECK(ready_) << "Tracker::Init first";
  start_state_ = StateFromBodyPose(layout_, pose);
  predictor_.Reset();
  context_.history.Clear();
  for (auto& preprocessor : preprocessors_) preprocessor->ResetTemporalFilter();
  // Features of the frame before a (re)start would sit on a body at the wrong pose.
  std::fill(have_previous_color_.begin(), have_previous_color_.end(), false);
  if (!backgrounds_.empty()) backgrounds_pending_ = true;
  initialised_ = true;
  rival_ = HeadingRival();
}

void Tracker::Initialise(const BodyPose& pose, const BodyPose& rival) {
  Initialise(pose);
  if (options_.heading_check_frames == 0) return;
  BodyPose clamped = rival;
  body_.skeleton.ClampToLimits(&clamped);
  rival_.active = true;
  rival_.state = StateFromBodyPose(layout_, clamped);
}

Status Tracker::Track(double time, const std::vector<const DepthImage*>& depths,
                      TrackerFrameResult* result) {
  return Track(time, depths, {}, result);
}

Status Tracker::Track(double time, const std::vector<const DepthImage*>& depths,
                      const std::vector<const ColorImage*>& colors, TrackerFrameResult* result) {
  CHECK(ready_) << "Tracker::Init first";
  // This frame's deadline only, whichever way the frame ends.
  const std::chrono::steady_clock::time_point deadline =
      std::exchange(solve_deadline_, std::chrono::steady_clock::time_point::max());
  if (!initialised_ && pose_detector_ == nullptr) {
    return Status::Error("the tracker is not initialised");
  }
  if (static_cast<int>(depths.size()) != num_cameras()) {
    return Status::Error("expected " + std::to_string(num_cameras()) + " depth images, got " +
                         std::to_string(depths.size()));
  }
  if (!colors.empty() && static_cast<int>(colors.size()) != num_cameras()) {
    return Status::Error("expected " + std::to_string(num_cameras()) + " colour images, got " +
                         std::to_string(colors.size()));
  }
  for (int c = 0; c < static_cast<int>(colors.size()); ++c) {
    const CameraIntrinsics& intrinsics = cameras_[c].intrinsics;
    if (colors[c] != nullptr &&
        (colors[c]->width() != intrinsics.width || colors[c]->height() != intrinsics.height)) {
      return Status::Error(
          "camera " + cameras_[c].name + ": colour image is " + std::to_string(colors[c]->width()) +
          "x" + std::to_string(colors[c]->height()) + ", the camera " +
          std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height));
    }
  }
  if (context_.history.size() > 0 && !(time > last_time_)) {
    return Status::Error("frame time " + std::to_string(time) + " s is not after the previous");
  }
  const auto frame_start = std::chrono::steady_clock::now();
  *result = TrackerFrameResult();
  if (pose_detector_ != nullptr && (!initialised_ || reinitialise_)) {
    for (const DepthImage* depth : depths) CHECK(depth != nullptr);
    const Status detected = DetectAndInitialise(time, depths, result);
    // Nobody found (or only a poor fit): nothing trustworthy to report; the next frame tries
    // again. Another error with a tracked state: carry on from the last state.
    if (!detected.ok() && (!initialised_ || detected.code() == StatusCode::kNotFound)) {
      return detected;
    }
  }
  if (backgrounds_pending_) ApplyBackgrounds();

  Eigen::VectorXd start = PredictedState(time);

  // Preprocess every camera, looking for the person near the predicted pelvis, and only at the
  // pixels that can see the predicted body or its margin.
  const auto preprocess_start = std::chrono::steady_clock::now();
  context_.SetState(start);
  const Eigen::Vector3d pelvis = start.head<3>();
  // The cameras are independent (each has its own preprocessor, buffers and output), so with two
  // or more threads they run at once, with the same results as one after the other.
  region_vertices_.resize(num_cameras());
  preprocess_status_.resize(num_cameras());
  ParallelForEach(num_cameras(), options_.threads, [&](int c) {
    CHECK(depths[c] != nullptr);
    const CameraTransform& transform = context_.cameras[c].transform;
    const Eigen::Vector3d in_camera = transform.Apply(pelvis);
    preprocessors_[c]->SetExpectedRegion(in_camera, options_.expected_region_radius_m);
    if (options_.preprocess_region_margin_m >= 0.0) {
      Eigen::Matrix3Xd& vertices = region_vertices_[c];
      vertices.noalias() = transform.rotation * context_.vertices;
      vertices.colwise() += transform.translation;
      const Eigen::AlignedBox2i pixels = PixelBoundsOfPoints(cameras_[c].intrinsics, vertices,
                                                             options_.preprocess_region_margin_m);
      // A body predicted out of view: the whole image rather than nothing.
      if (pixels.isEmpty()) {
        preprocessors_[c]->ClearRegionOfInterest();
      } else {
        preprocessors_[c]->SetRegionOfInterest(pixels);
      }
    }
    preprocess_status_[c] = preprocessors_[c]->Process(*depths[c], &observations_[c]);
  });
  for (int c = 0; c < num_cameras(); ++c) {
    if (!preprocess_status_[c].ok()) {
      return preprocess_status_[c].WithContext("camera " + cameras_[c].name);
    }
  }
  result->times.preprocess = MillisecondsSince(preprocess_start);
  {
    // Nobody in view near the prediction: no joints are invented. The history restarts (a
    // prediction over the gap would run away); with a detector the next frame detects.
    const int min_pixels = MinPersonPixels();
    int most = 0;
    for (const PreprocessedFrame& observed : observations_) {
      most = std::max(most, observed.num_foreground);
    }
    if (most < min_pixels) {
      start_state_ = start;
      predictor_.Reset();
      context_.history.Clear();
      rival_ = HeadingRival();
      if (pose_detector_ != nullptr) reinitialise_ = true;
      redetecting_ = false;
      return Status::NotFound("nobody in view (at most " + std::to_string(most) +
                              " foreground pixels in a camera, " + std::to_string(min_pixels) +
                              " needed)");
    }
  }

  // The heading check's rival, solved on this frame before the tracked body; on a switch the
  // frame goes on from the rival's solution, with the history restarted there.
  if (rival_.active && !result->detected) {
    const auto heading_start = std::chrono::steady_clock::now();
    bool switch_to = false;
    MOCAP_RETURN_IF_ERROR(
        CheckHeadingRival(time, options_.failure_check_stride, result, &switch_to));
    if (switch_to) {
      start = rival_.state;
      rival_ = HeadingRival();
      predictor_.Reset();
      context_.history.Clear();
      result->heading_switched = true;
    }
    context_.SetState(start);
    result->heading_ms = MillisecondsSince(heading_start);
  }
  const Eigen::Vector3d pivot = start.head<3>();

  // The corrections pivot about the body's predicted position (nearly decoupled r_c and t_c).
  context_.SetCorrectionPivot(pivot);
  context_.time = time;
  context_.SetState(context_.state);
  context_.predicted_state = context_.state;
  result->start_state = context_.state;
  for (int c = 0; c < num_cameras(); ++c) {
    CameraData& camera = context_.cameras[c];
    const bool color = uses_color_ && !colors.empty() && colors[c] != nullptr;
    camera.color = color ? colors[c] : nullptr;
    camera.previous_color = color && have_previous_color_[c] ? &previous_colors_[c] : nullptr;
    camera.previous_maps = camera.previous_color != nullptr ? &final_maps_[c] : nullptr;
  }

  SolverOptions solver = options_.solver;
  solver.deadline = deadline;
  MOCAP_RETURN_IF_ERROR(
      SolvePose(solver, term_pointers_, body_renderer_.get(), &context_, &result->solver));
  result->times.render = result->solver.render_ms;
  result->times.terms = result->solver.terms_ms;
  result->times.solve = result->solver.solve_ms + result->solver.skin_ms;

  // Failure check on a render of the final state at the check stride (every pixel when the rgb
  // term will look features up in it next frame). The solver leaves its maps rendered at the
  // final state, so at the solver's stride they serve as they are.
  const auto check_start = std::chrono::steady_clock::now();
  const int check_stride = uses_color_ ? 1 : options_.failure_check_stride;
  MOCAP_RETURN_IF_ERROR(
      CheckFit(check_stride, /*render=*/check_stride != options_.solver.render_stride, result));
  result->times.render += MillisecondsSince(check_start);
  // A body that explains less than half of the views may have turned away from its track.
  if (!result->failure.failed && !options_.turn_search_angles.empty()) {
    const auto turn_start = std::chrono::steady_clock::now();
    MOCAP_RETURN_IF_ERROR(SearchTurns(check_stride, result));
    result->turn_ms = MillisecondsSince(turn_start);
  }
  // A lost limb (its distal parts seen through, or a pose of it that explains the views much
  // better) is searched for alone, the rest of the body held.
  if (!result->failure.failed && limb_search_ != nullptr) {
    solved_state_ = context_.state;  // KeepHistoryForRecoveredLimbs: the search's correction
    const auto search_start = std::chrono::steady_clock::now();
    MOCAP_RETURN_IF_ERROR(RecoverLimbs(check_stride, result));
    result->limb_search_ms = MillisecondsSince(search_start);
  }
  for (int& wait : limb_retry_wait_) wait = std::max(0, wait - 1);
  turn_retry_wait_ = std::max(0, turn_retry_wait_ - 1);

  result->state = context_.state;
  result->camera_corrections.resize(cameras_.size());
  for (int c = 0; c < num_cameras(); ++c) {
    result->camera_corrections[c] =
        CameraCorrection(layout_, context_.state, c, context_.correction_pivot);
  }
  result->joints.clear();
  std::vector<Part> site_parts;
  for (int site : site_of_joint_) {
    result->joints.push_back(context_.posed.SitePosition(body_.skeleton.sites()[site]));
    site_parts.push_back(body_.skeleton.sites()[site].part);
  }
  double frame_ratio = 0.0;
  for (double ratio : result->effective_ratio) frame_ratio += ratio / num_cameras();
  JointConfidence(part_counts_, site_parts, cameras_[0].intrinsics.width, frame_ratio,
                  &result->joint_confidence);

  // The next frame's rgb term tracks features from this colour image on final_maps_.
  for (int c = 0; c < num_cameras(); ++c) {
    const ColorImage* color = context_.cameras[c].color;
    have_previous_color_[c] = color != nullptr;
    if (color != nullptr) previous_colors_[c] = *color;
    context_.cameras[c].color = context_.cameras[c].previous_color = nullptr;
    context_.cameras[c].previous_maps = nullptr;
  }

  // History for the next frame's prediction and the temporal terms. After a failed frame the
  // history restarts from it: extrapolating the velocities of a fit that has gone wrong makes it
  // run away (a quadratic over drifting states accelerates; seen as metres of drift within 30
  // frames on a fast clip), while a restart predicts "stay here" until the fit recovers or the
  // caller re-initialises.
  if (result->failure.failed) {
    predictor_.Reset();
    context_.history.Clear();
  } else if (!result->recovered_limbs.empty()) {
    MOCAP_RETURN_IF_ERROR(KeepHistoryForRecoveredLimbs(result->recovered_limbs));
  }
  if (rival_.active && !result->detected) {
    if (result->failure.failed) {
      rival_ = HeadingRival();  // the re-initialisation decides afresh
    } else {
      rival_.tracked_ratio_sum += MeanRatio(result->effective_ratio);
      ++rival_.tracked_frames;
    }
  }
  // The re-detection window counts from the detection that started the track: restarted by
  // every re-detection, a track whose views never reach min_detected_ratio (a rig or body the
  // detector was not made for) was re-detected on every frame.
  if (result->detected && !redetecting_) frames_since_detection_ = 0;
  ++frames_since_detection_;
  double mean_ratio = 0.0;
  for (double ratio : result->effective_ratio) mean_ratio += ratio / num_cameras();
  redetecting_ = !result->failure.failed && frames_since_detection_ <= options_.redetect_frames &&
                 mean_ratio < options_.min_detected_ratio;
  // A poor fit outside that window asks the detector too, now and then.
  poor_fit_wait_ = std::max(0, poor_fit_wait_ - 1);
  const bool poor_fit = pose_detector_ != nullptr && !result->failure.failed && !redetecting_ &&
                        poor_fit_wait_ == 0 && mean_ratio < options_.poor_fit_redetect_below_ratio;
  if (poor_fit) poor_fit_wait_ = options_.poor_fit_redetect_interval;
  reinitialise_ = pose_detector_ != nullptr && (result->failure.failed || redetecting_ || poor_fit);
  Status added = predictor_.Add(time, context_.state);
  if (!added.ok()) return added.WithContext("prediction");
  context_.history.Push(time, context_.state, options_.prediction_window + 1);
  last_time_ = time;
  result->times.total = MillisecondsSince(frame_start);
  return Status::Ok();
}

Status Tracker::KeepHistoryForRecoveredLimbs(const std::vector<Limb>& limbs) {
  // A recovered limb jumped: its past angles would extrapolate the jump. The rest of the body
  // did not, and its velocity is what carries the next frame's start through fast motion (a
  // history restarted at every recovery predicted "stay here" and lost a dancer's whole body in
  // one 14 cm frame on the robustness bench's cc_005_06 cell). So the past states move with the
  // search's correction of the frame (its solves also nudge the rest of the body: that is a
  // better position, not motion to extrapolate), and take the recovered limbs' angles as they
  // are now: the limbs are predicted to stay, the rest of the body goes on as it moved. (The
  // root's rotation vectors take the correction by addition: it is a small step.)
  const Eigen::VectorXd correction = context_.state - solved_state_;
  for (Eigen::VectorXd& state : context_.history.states) state += correction;
  for (Limb limb : limbs) {
    int first = 0, count = 0;
    LimbDofs(limb, &first, &count);
    for (Eigen::VectorXd& state : context_.history.states) {
      state.segment(first, count) = context_.state.segment(first, count);
    }
  }
  predictor_.Reset();
  for (int k = 0; k < context_.history.size(); ++k) {
    Status added = predictor_.Add(context_.history.times[k], context_.history.states[k]);
    if (!added.ok()) return added.WithContext("prediction");
  }
  return Status::Ok();
}

Status Tracker::CheckFit(int stride, bool render, TrackerFrameResult* result,
                         const SupportMaps* rest) {
  std::vector<RegionCounts> counts(cameras_.size());
  part_counts_.resize(cameras_.size());
  unexplained_ = UnexplainedNearLimbs();
  std::array<Eigen::Vector3d, kNumLimbs> roots;
  for (int l = 0; l < kNumLimbs; ++l) {
    roots[l] = context_.posed.joint_position(LimbParts(static_cast<Limb>(l))[0]);
  }
  result->effective_ratio.clear();
  if (render) body_renderer_->UpdateBody(context_.vertices);
  for (int c = 0; c < num_cameras(); ++c) {
    RenderMaps* maps = &context_.cameras[c].maps;
    if (render) {
      maps = &final_maps_[c];
      body_renderer_->Render(context_.cameras[c].render_camera, stride, maps);
    }
    MOCAP_RETURN_IF_ERROR(CountRegions(observations_[c].foreground, observations_[c].depth,
                                       maps->depth, maps->silhouette,
                                       options_.failure.depth_tolerance_m, &counts[c], stride));
    result->effective_ratio.push_back(counts[c].effective_ratio());
    CountPartEvidence(observations_[c], *maps, options_.failure.depth_tolerance_m, stride,
                      &part_counts_[c], rest != nullptr ? &rest->rest[c] : nullptr);
    if (limb_search_ != nullptr) {
      CountUnexplainedNearLimbs(context_.cameras[c], *maps, options_.failure.depth_tolerance_m,
                                stride, roots, limb_reach_, &unexplained_);
    }
  }
  // A camera that delivered no depth at all this frame (unplugged, dark) says nothing about the
  // fit: the verdict comes from the others (unless none has depth).
  std::vector<RegionCounts> seeing;
  for (int c = 0; c < num_cameras(); ++c) {
    if (observations_[c].num_valid > 0) seeing.push_back(counts[c]);
  }
  result->failure =
      detector_.Decide(seeing.empty() ? counts : seeing, body_.skeleton, context_.pose);
  result->lost_limbs.clear();
  for (Limb limb : LostLimbs(part_counts_, options_.limb_check, cameras_[0].intrinsics.width)) {
    result->lost_limbs.push_back(limb);
  }
  return Status::Ok();
}

double Tracker::LimbFraction(Limb limb, Evidence evidence, bool distal) const {
  const std::array<Part, 3> parts = LimbParts(limb);
  int64_t rendered = 0, counted = 0;
  for (const PartCounts& counts : part_counts_) {
    for (int k = distal ? 1 : 0; k < 3; ++k) {
      const PartEvidence& part = counts[PartIndex(parts[k])];
      rendered += part.rendered;
      counted += evidence == Evidence::kFree        ? part.free
                 : evidence == Evidence::kSupported ? part.supported
                                                    : part.exclusive;
    }
  }
  return rendered > 0 ? static_cast<double>(counted) / static_cast<double>(rendered) : 0.0;
}

void Tracker::RenderRestOfBody(Limb limb, int stride) {
  // The limb's vertices collapsed onto its root joint: its triangles vanish, the rest renders.
  const std::array<Part, 3> parts = LimbParts(limb);
  const Eigen::Vector3d root = context_.posed.joint_position(parts[0]);
  rest_vertices_ = context_.vertices;
  for (int v = 0; v < static_cast<int>(body_.labels.size()); ++v) {
    const int label = body_.labels[v];
    if (label == PartIndex(parts[0]) || label == PartIndex(parts[1]) ||
        label == PartIndex(parts[2])) {
      rest_vertices_.col(v) = root;
    }
  }
  body_renderer_->UpdateBody(rest_vertices_);
  rest_maps_.resize(cameras_.size());
  rest_support_.rest.resize(cameras_.size());
  rest_support_.near_depth.resize(cameras_.size());
  rest_support_.stride = stride;
  const bool coarse =
      options_.limb_search.global.refine_passes > 0 || options_.limb_search.local.refine_passes > 0;
  for (int c = 0; c < num_cameras(); ++c) {
    body_renderer_->Render(context_.cameras[c].render_camera, stride, &rest_maps_[c]);
    RestExplained(observations_[c], rest_maps_[c], options_.failure.depth_tolerance_m, stride,
                  &rest_support_.rest[c]);
    if (!coarse) continue;
    // The coarse score's window: coarse_radius_m at the limb root's depth in this camera.
    const double z = std::max(0.5, context_.cameras[c].transform.Apply(root).z());
    const int radius = static_cast<int>(
        std::lround(options_.limb_search.coarse_radius_m * cameras_[c].intrinsics.fx / z));
    NearUnexplainedDepth(observations_[c], rest_support_.rest[c], stride, radius,
                         &rest_support_.near_depth[c], &near_scratch_);
  }
}

Status Tracker::RecoverLimbs(int stride, TrackerFrameResult* result) {
  const LimbSearchOptions& search = options_.limb_search;
  SolverOptions solver = options_.solver;
  solver.max_iterations = search.iterations;
  solver.coarse_render_stride = 0;  // the search's few iterations stay at the fine stride
  SolverOptions mirror_solver = solver;
  mirror_solver.max_iterations = search.mirror_iterations;
  std::vector<Eigen::VectorXd> candidates;
  const UnexplainedNearLimbs unexplained = unexplained_;
  for (int l = 0; l < kNumLimbs; ++l) {
    const Limb limb = static_cast<Limb>(l);
    int& wait = limb_retry_wait_[l];
    if (wait > 0) continue;
    const bool lost = std::find(result->lost_limbs.begin(), result->lost_limbs.end(), limb) !=
                      result->lost_limbs.end();
    // Weakly held: little of the limb's distal parts is where the person is and some of it is
    // seen through (not merely occluded).
    const bool weak =
        LimbFraction(limb, Evidence::kSupported, /*distal=*/true) < search.weak_support &&
        LimbFraction(limb, Evidence::kFree, /*distal=*/true) > search.weak_free;
    const bool unexplained_nearby = unexplained.area_m2[l] >= search.trigger_unexplained_m2;
    if (!lost && !weak && !unexplained_nearby) continue;
    result->searched_limbs.push_back(limb);
    const Eigen::VectorXd tracked = context_.state;
    // The tracked limb's evidence against the rest of the body without it.
    RenderRestOfBody(limb, stride);
    TrackerFrameResult trial;
    MOCAP_RETURN_IF_ERROR(CheckFit(stride, /*render=*/true, &trial, &rest_support_));
    // The limb's evidence after the last CheckFit (with the rest of the body's support).
    const auto limb_fit = [&]() {
      LimbFit fit;
      fit.distal_free = LimbFraction(limb, Evidence::kFree, /*distal=*/true);
      fit.free = LimbFraction(limb, Evidence::kFree, /*distal=*/false);
      fit.exclusive = LimbFraction(limb, Evidence::kExclusive, /*distal=*/false);
      fit.ratio = MeanRatio(trial.effective_ratio);
      return fit;
    };
    const LimbFit tracked_fit = limb_fit();
    candidates.clear();
    if (search.mirror_candidate) {
      // The partner's pose mirrored: at a start from a detection that lost one arm, the hands
      // held together were found this way and by no grid (docs/tracking.md, "Lost limbs").
      BodyPose mirrored = BodyPoseOfState(tracked);
      MirrorPartnerLimb(body_.skeleton, limb, &mirrored);
      candidates.push_back(tracked);
      candidates.back().head<kNumBodyDofs>() = mirrored;
    }
    if (search.end_flip_candidate) {
      BodyPose flipped = BodyPoseOfState(tracked);
      FlipLimbEnd(body_.skeleton, limb, &flipped);
      candidates.push_back(tracked);
      candidates.back().head<kNumBodyDofs>() = flipped;
    }
    limb_search_->Candidates(context_, rest_support_, limb, tracked, search.local,
                             search.local_candidates, &candidates);
    limb_search_->Candidates(context_, rest_support_, limb, tracked, search.global,
                             search.global_candidates, &candidates);
    // The candidates are solved without the history: its priors would pull the limb back to
    // where it was lost.
    const PoseHistory history = context_.history;
    context_.history.Clear();
    Eigen::VectorXd best_state = tracked;
    double best_ratio = 0.0;
    bool found = false;
    // By index: the mirrored candidate (the first) appends the local grid around its solution.
    for (size_t index = 0; index < candidates.size(); ++index) {
      const Eigen::VectorXd candidate = candidates[index];
      const bool mirrored = search.mirror_candidate && index == 0;
      context_.SetState(candidate);
      context_.predicted_state = candidate;
      SolverSummary summary;
      MOCAP_RETURN_IF_ERROR(SolvePose(mirrored ? mirror_solver : solver, term_pointers_,
                                      body_renderer_.get(), &context_, &summary));
      if (mirrored && search.mirror_local_candidates > 0) {
        const Eigen::VectorXd solved = context_.state;
        limb_search_->Candidates(context_, rest_support_, limb, solved, search.local,
                                 search.mirror_local_candidates, &candidates);
        context_.SetState(solved);
      }
      MOCAP_RETURN_IF_ERROR(CheckFit(stride, /*render=*/true, &trial, &rest_support_));
      if (trial.failure.failed) continue;
      const LimbFit fit = limb_fit();
      // Better (LimbCandidateIsBetter): the limb explains much more of the person that the rest
      // of the body does not and is seen through less, the views explained at least as well; or
      // somewhat better with the views clearly better explained; or no worse with the views
      // explained much better. Of the better ones, the one that explains the views best is kept
      // (the largest gain alone chose wrong arms that the ratio did not favour).
      const bool better =
          LimbCandidateIsBetter(search, options_.limb_check.max_free_fraction, tracked_fit, fit);
      const double ratio = fit.ratio;
      if (better && (!found || ratio > best_ratio)) {
        best_ratio = ratio;
        best_state = context_.state;
        found = true;
      }
    }
    context_.history = history;
    context_.SetState(found ? best_state : tracked);
    if (found) {
      result->recovered_limbs.push_back(limb);
    } else {
      wait = search.retry_frames;
    }
    // The check of the state kept (the candidates' renders replaced the check maps).
    const std::vector<Limb> searched = result->searched_limbs;
    const std::vector<Limb> recovered = result->recovered_limbs;
    MOCAP_RETURN_IF_ERROR(CheckFit(stride, /*render=*/true, result));
    result->searched_limbs = searched;
    result->recovered_limbs = recovered;
  }
  return Status::Ok();
}

Status Tracker::SearchTurns(int stride, TrackerFrameResult* result) {
  if (turn_retry_wait_ > 0 ||
      MeanRatio(result->effective_ratio) >= options_.turn_search_below_ratio) {
    return Status::Ok();
  }
  result->turn_searched = true;
  const Eigen::VectorXd tracked = context_.state;
  const Eigen::Matrix3d root = RotationFromVector(tracked.segment<3>(3));
  double best_ratio = MeanRatio(result->effective_ratio) + options_.turn_search_margin;
  Eigen::VectorXd best_state = tracked;
  bool found = false;
  // Solved without the history, whose priors would pull the body back to the tracked heading.
  const PoseHistory history = context_.history;
  context_.history.Clear();
  TrackerFrameResult trial;
  for (double angle : options_.turn_search_angles) {
    Eigen::VectorXd start = tracked;
    start.segment<3>(3) =
        VectorFromRotation(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()) * root);
    context_.SetState(start);
    context_.predicted_state = start;
    SolverSummary summary;
    MOCAP_RETURN_IF_ERROR(
        SolvePose(options_.solver, term_pointers_, body_renderer_.get(), &context_, &summary));
    MOCAP_RETURN_IF_ERROR(CheckFit(stride, /*render=*/true, &trial));
    const double ratio = MeanRatio(trial.effective_ratio);
    if (!trial.failure.failed && ratio > best_ratio) {
      best_ratio = ratio;
      best_state = context_.state;
      found = true;
    }
  }
  context_.history = history;
  context_.SetState(best_state);
  if (found) {
    // A jump: the prediction restarts here, like after a heading switch.
    predictor_.Reset();
    context_.history.Clear();
    result->heading_switched = true;
  } else {
    turn_retry_wait_ = options_.turn_search_retry_frames;
  }
  // The check of the state kept (the candidates' renders replaced the check maps).
  const bool searched = result->turn_searched;
  const bool switched = result->heading_switched;
  MOCAP_RETURN_IF_ERROR(CheckFit(stride, /*render=*/true, result));
  result->turn_searched = searched;
  result->heading_switched = switched;
  return Status::Ok();
}

Status Tracker::CheckHeadingRival(double time, int stride, TrackerFrameResult* result,
                                  bool* switch_to) {
  *switch_to = false;
  result->heading_checked = true;
  // From the rival's last solution, without the tracked body's history, whose priors would pull
  // it back to the tracked heading. Not extrapolated: its first solves still converge (a jump
  // that a linear prediction carried on and lost the body with, on the robustness bench's
  // cc_005_12 cell).
  Eigen::VectorXd start = rival_.state;
  {
    BodyPose pose = BodyPoseOfState(start);
    body_.skeleton.ClampToLimits(&pose);
    start.head<kNumBodyDofs>() = pose;
  }
  const PoseHistory history = context_.history;
  context_.history.Clear();
  context_.SetCorrectionPivot(start.head<3>());
  context_.time = time;
  context_.SetState(start);
  context_.predicted_state = context_.state;
  SolverSummary summary;
  const Status solved =
      SolvePose(options_.solver, term_pointers_, body_renderer_.get(), &context_, &summary);
  context_.history = history;
  MOCAP_RETURN_IF_ERROR(solved);
  body_renderer_->UpdateBody(context_.vertices);
  rival_maps_.resize(cameras_.size());
  double ratio = 0.0;
  for (int c = 0; c < num_cameras(); ++c) {
    RegionCounts counts;
    body_renderer_->Render(context_.cameras[c].render_camera, stride, &rival_maps_[c]);
    MOCAP_RETURN_IF_ERROR(CountRegions(observations_[c].foreground, observations_[c].depth,
                                       rival_maps_[c].depth, rival_maps_[c].silhouette,
                                       options_.failure.depth_tolerance_m, &counts, stride));
    ratio += counts.effective_ratio() / num_cameras();
  }
  rival_.state = context_.state;
  rival_.ratio_sum += ratio;
  ++rival_.frames;
  // The rival's mean over its frames against the tracked body's over the frames before: decided
  // early when one is clearly better, else after heading_check_frames.
  if (rival_.frames < std::min(options_.heading_early_frames, options_.heading_check_frames) ||
      rival_.tracked_frames == 0) {
    return Status::Ok();
  }
  const double gain =
      rival_.ratio_sum / rival_.frames - rival_.tracked_ratio_sum / rival_.tracked_frames;
  const bool last = rival_.frames >= options_.heading_check_frames;
  if (gain > options_.heading_clear_margin || (last && gain > options_.heading_switch_margin)) {
    *switch_to = true;
  } else if (last || gain < -options_.heading_clear_margin) {
    rival_ = HeadingRival();
  }
  return Status::Ok();
}

int Tracker::MinPersonPixels() const {
  const CameraIntrinsics& k = cameras_[0].intrinsics;
  const double area_scale = static_cast<double>(k.width) * k.height / (640.0 * 480.0);
  return static_cast<int>(std::ceil(options_.min_person_pixels * area_scale));
}

Status Tracker::PreprocessForDetection(const std::vector<const DepthImage*>& depths,
                                       bool learned_background) {
  // The cameras at once with two or more threads, each with its own preprocessor, masked depth
  // and output, as in Track's preprocessing: the same results as one after the other.
  masked_depths_.resize(num_cameras());
  preprocess_status_.resize(num_cameras());
  ParallelForEach(num_cameras(), options_.threads, [&](int c) {
    const bool learned =
        learned_background && c < static_cast<int>(backgrounds_.size()) && !backgrounds_[c].empty();
    const CameraIntrinsics& k = cameras_[c].intrinsics;
    Preprocessor& preprocessor = *detection_preprocessors_[c];
    const Status set =
        preprocessor.SetBackground(learned ? backgrounds_[c] : FloatImage(k.width, k.height, 0.0f));
    CHECK(set.ok()) << set.message();  // the size was checked in SetBackground
    preprocessor.ClearExpectedRegion();
    const DepthImage* depth = depths[c];
    if (!learned_background) {
      DepthImage& masked = masked_depths_[c];
      masked = *depths[c];
      KeepInsideCaptureCylinder(cameras_[c], capture_centre_, options_.detection_region_radius_m,
                                &masked);
      depth = &masked;
      // The person is the component that holds what moved (the foreground with the learned
      // background, DetectAndInitialise), not the largest: for a camera near the person the
      // wall behind lies inside the cylinder too, and outgrows the person.
      const bool has_learned = c < static_cast<int>(backgrounds_.size()) &&
                               !backgrounds_[c].empty() &&
                               c < static_cast<int>(learned_observations_.size());
      if (has_learned) preprocessor.SetPreferredPixels(&learned_observations_[c].foreground);
    }
    preprocess_status_[c] = preprocessor.Process(*depth, &observations_[c]);
    preprocessor.ClearPreferredPixels();
  });
  for (int c = 0; c < num_cameras(); ++c) {
    if (!preprocess_status_[c].ok()) {
      return preprocess_status_[c].WithContext("camera " + cameras_[c].name);
    }
  }
  return Status::Ok();
}

Eigen::VectorXd Tracker::PredictedState(double time) {
  // The polynomial over the previous states, or the previous state itself (order 0 over one
  // state) with kNone.
  Eigen::VectorXd state = start_state_;
  if (predictor_.history_size() > 0) {
    if (options_.temporal == TemporalModel::kNone) {
      state = context_.history.states.back();
    } else {
      predictor_.Predict(time, &state);
    }
  }
  BodyPose pose = BodyPoseOfState(state);
  body_.skeleton.ClampToLimits(&pose);
  state.head<kNumBodyDofs>() = pose;
  return state;
}

Status Tracker::DetectAndInitialise(double time, const std::vector<const DepthImage*>& depths,
                                    TrackerFrameResult* result) {
  const auto start = std::chrono::steady_clock::now();
  // A body tracked the frame before (a re-initialisation, not a start): its prediction competes
  // with the detections. Taken before the detection's preprocessing and solves change the
  // context; the history is kept for the track to go on with.
  const bool track_competes = options_.track_competes_with_detection && initialised_ &&
                              predictor_.history_size() > 0 && context_.history.size() > 0;
  Eigen::VectorXd track_state;
  PoseHistory track_history;
  if (track_competes) {
    track_state = PredictedState(time);
    track_history = context_.history;
  }
  // Candidates from two foregrounds: without any background, the component within
  // detection_region_radius_m of the point the cameras look at (everything off the floor) that
  // holds the most of the second foreground, else the largest; and with the learned backgrounds
  // as they are (the largest component: what moved). The learned background holds the person
  // wherever they stood still through most of the sequence, and the first misses a person away
  // from the centre or next to clutter; each candidate is then scored against the first
  // foreground, which holds all of a person in the middle of the rig, so the scores compare.
  // The one with the learned backgrounds is made first, since it picks the first's component.
  std::vector<BodyPose> candidates;
  Status last_error = Status::Ok();
  if (!backgrounds_.empty()) {
    MOCAP_RETURN_IF_ERROR(PreprocessForDetection(depths, true));
    // Copies, not swaps: the energy terms hold pointers to observations_'s elements.
    learned_observations_ = observations_;
  }
  MOCAP_RETURN_IF_ERROR(PreprocessForDetection(depths, false));
  reference_observations_ = observations_;
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (attempt == 1) {
      if (backgrounds_.empty()) break;
      observations_ = learned_observations_;
    }
    // Nobody in the capture volume: not worth the forest and the candidates' solves (a rejected
    // detection costs ~15 tracked frames; a person walking out of view would pay it every frame).
    const int in_volume = ForegroundInCaptureVolume(cameras_, observations_);
    if (in_volume < MinPersonPixels()) {
      last_error = Status::NotFound("nobody in the capture volume (at most " +
                                    std::to_string(in_volume) + " foreground pixels seen by " +
                                    std::to_string(std::min(2, num_cameras())) + " cameras, " +
                                    std::to_string(MinPersonPixels()) + " needed)");
      continue;
    }
    std::vector<const FloatImage*> observed_depths;
    std::vector<const LabelImage*> foregrounds;
    for (int c = 0; c < num_cameras(); ++c) {
      observed_depths.push_back(&observations_[c].depth);
      foregrounds.push_back(&observations_[c].foreground);
    }
    PoseDetection detection;
    const Status status =
        pose_detector_->Detect(cameras_, observed_depths, foregrounds, &detection);
    if (!status.ok()) {
      last_error = status;
      continue;
    }
    for (int k = 0;
         k < static_cast<int>(detection.candidates.size()) && k < options_.detection_candidates;
         ++k) {
      candidates.push_back(detection.candidates[k]);
    }
  }
  if (candidates.empty()) {
    // Too few labelled points or proposals: nobody (or too little of anybody) in view.
    return Status::NotFound(last_error.ok() ? "the pose detector found nobody"
                                            : last_error.message());
  }

  // Solve from each candidate (no history: the prediction terms are off) against the reference
  // foreground and keep the one that explains the most of every camera's view.
  observations_ = reference_observations_;
  context_.history.Clear();
  // Solves from `state` and scores the solution (the mean effective ratio over the cameras) in
  // the given copy of the solver's state, which the solution is left in (context->state).
  auto solve_and_score_in = [&](EnergyContext* context, const std::vector<Term*>& terms,
                                MeshBodyRenderer* renderer, std::vector<RenderMaps>* maps,
                                const Eigen::VectorXd& state, double* ratio) -> Status {
    context->SetCorrectionPivot(state.head<3>());
    context->SetState(state);
    context->predicted_state = context->state;
    SolverSummary summary;
    MOCAP_RETURN_IF_ERROR(SolvePose(options_.solver, terms, renderer, context, &summary));
    renderer->UpdateBody(context->vertices);
    *ratio = 0.0;
    for (int c = 0; c < num_cameras(); ++c) {
      RegionCounts counts;
      renderer->Render(context->cameras[c].render_camera, 1, &(*maps)[c]);
      MOCAP_RETURN_IF_ERROR(CountRegions(observations_[c].foreground, observations_[c].depth,
                                         (*maps)[c].depth, (*maps)[c].silhouette,
                                         options_.failure.depth_tolerance_m, &counts));
      *ratio += counts.effective_ratio() / num_cameras();
    }
    return Status::Ok();
  };
  auto solve_and_score = [&](const Eigen::VectorXd& state, double* ratio) -> Status {
    return solve_and_score_in(&context_, term_pointers_, body_renderer_.get(), &final_maps_, state,
                              ratio);
  };
  std::vector<std::pair<double, Eigen::VectorXd>> solved;  // (ratio, state) of every candidate
  std::vector<Eigen::VectorXd> starts;
  for (BodyPose pose : candidates) {
    body_.skeleton.ClampToLimits(&pose);
    starts.push_back(StateFromBodyPose(layout_, pose));
  }
  solved.resize(starts.size());
  if (starts.size() > 1 && CanSolveCandidatesInParallel()) {
    // Two at a time: the even candidates in the tracker's own state, the odd ones in a copy of
    // it (the same inputs; every solve sets its own pivot, state and prediction).
    MOCAP_RETURN_IF_ERROR(MakeCandidateWorkspace());
    CandidateWorkspace& workspace = *candidate_workspace_;
    workspace.context = context_;
    workspace.context.threads = 1;
    workspace.final_maps.resize(num_cameras());
    const int main_threads = context_.threads;
    context_.threads = 1;
    std::vector<Status> status(starts.size(), Status::Ok());
    ParallelForEach(2, 2, [&](int half) {
      for (size_t k = half; k < starts.size(); k += 2) {
        double ratio = 0.0;
        status[k] = half == 0 ? solve_and_score(starts[k], &ratio)
                              : solve_and_score_in(&workspace.context, workspace.term_pointers,
                                                   workspace.body_renderer.get(),
                                                   &workspace.final_maps, starts[k], &ratio);
        solved[k] = {ratio, half == 0 ? context_.state : workspace.context.state};
        if (!status[k].ok()) break;
      }
    });
    context_.threads = main_threads;
    for (const Status& s : status) MOCAP_RETURN_IF_ERROR(s);
    if (starts.size() % 2 == 0) {
      // The last candidate was solved in the copy: leave the tracker where one thread would.
      context_ = workspace.context;
      context_.threads = main_threads;
      final_maps_ = workspace.final_maps;
    }
    result->detection_candidates += static_cast<int>(starts.size());
  } else {
    for (size_t k = 0; k < starts.size(); ++k) {
      double ratio = 0.0;
      MOCAP_RETURN_IF_ERROR(solve_and_score(starts[k], &ratio));
      ++result->detection_candidates;
      solved[k] = {ratio, context_.state};
    }
  }
  // The track, solved and scored the same way (without its history, like the candidates), last.
  const size_t track_index = solved.size();
  if (track_competes) {
    double ratio = 0.0;
    MOCAP_RETURN_IF_ERROR(solve_and_score(track_state, &ratio));
    solved.emplace_back(ratio, context_.state);
  }
  // A near tie between headings: the best and the candidates facing more than 90 degrees another
  // way within heading_tie_margin of it are solved further before one is chosen. From a
  // detection one solve is often short of converged, and at such a tie that decides. (Without a
  // tie nothing is polished: polishing every detection changed which cells of the robustness
  // bench lost a limb later, for better and worse, at no gain on the mean.)
  auto facing_away = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return std::abs(std::remainder(HeadingOfState(a) - HeadingOfState(b), 2 * M_PI)) > M_PI / 2;
  };
  auto best_of = [](const std::vector<std::pair<double, Eigen::VectorXd>>& all) {
    size_t best = 0;
    for (size_t k = 1; k < all.size(); ++k) {
      if (all[k].first > all[best].first) best = k;
    }
    return best;
  };
  const size_t first_best = best_of(solved);
  std::vector<size_t> tied;
  for (size_t k = 0; k < solved.size() && options_.heading_check_frames > 0; ++k) {
    if (k != first_best &&
        solved[k].first >= solved[first_best].first - options_.heading_tie_margin &&
        facing_away(solved[k].second, solved[first_best].second)) {
      tied.push_back(k);
    }
  }
  if (!tied.empty()) tied.push_back(first_best);
  for (size_t k : tied) {
    for (int pass = 0; pass < options_.detection_polish_solves; ++pass) {
      MOCAP_RETURN_IF_ERROR(solve_and_score(solved[k].second, &solved[k].first));
      solved[k].second = context_.state;
    }
  }
  size_t chosen = best_of(solved);
  // On a tie the track stays: a re-initialisation that explains no more is no better.
  if (track_competes && solved[track_index].first >= solved[chosen].first) chosen = track_index;
  if (track_competes && chosen == track_index) {
    // No detection explains the views better than the track: it goes on from its prediction,
    // with its history, as if the detector had not run.
    context_.history = track_history;
    result->detection_kept_track = true;
    result->detection_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return Status::Ok();
  }
  if (track_competes) solved.pop_back();  // not a rival heading
  const double best_ratio = solved[chosen].first;
  const Eigen::VectorXd best_state = solved[chosen].second;
  if (best_ratio < options_.min_detection_ratio) {
    return Status::NotFound(
        "the best detection explains " +
        std::to_string(static_cast<int>(std::lround(100 * best_ratio))) + " % of the views (" +
        std::to_string(static_cast<int>(100 * options_.min_detection_ratio)) + " % needed)");
  }
  Initialise(BodyPoseOfState(best_state));
  start_state_ = best_state;  // with the camera corrections the solve found
  // A near tie with a candidate facing another way is decided by the frames that follow.
  rival_ = HeadingRival();
  if (options_.heading_check_frames > 0) {
    double rival_ratio = -1.0;
    for (const auto& [ratio, state] : solved) {
      if (facing_away(state, best_state) && ratio >= best_ratio - options_.heading_tie_margin &&
          ratio > rival_ratio) {
        rival_ratio = ratio;
        rival_.state = state;
      }
    }
    rival_.active = rival_ratio >= 0.0;
  }
  result->detected = true;
  result->detection_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return Status::Ok();
}

void Tracker::RenderOverlay(int camera, ColorImage* image) {
  CHECK(ready_ && camera >= 0 && camera < num_cameras());
  body_renderer_->UpdateBody(context_.vertices);
  body_renderer_->Render(context_.cameras[camera].render_camera, 1, &check_maps_);
  const PreprocessedFrame& observed = observations_[camera];
  const int width = observed.depth.width(), height = observed.depth.height();
  image->Resize(width, height, Rgb8());
  const float tolerance = static_cast<float>(options_.failure.depth_tolerance_m);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float z = observed.depth(x, y);
      // Near is bright: 0.5 m -> 230, 4.5 m -> 30.
      const int grey = z > 0.0f ? std::clamp(static_cast<int>(255.0f - 50.0f * z), 30, 230) : 0;
      const bool seen = observed.foreground(x, y) && z > 0.0f;
      const bool rendered = check_maps_.silhouette(x, y) != 0;
      int r = grey, g = grey, b = grey;
      if (seen && rendered) {
        const bool close = std::abs(check_maps_.depth(x, y) - z) < tolerance;
        r = close ? grey / 3 : 255;
        g = 255;
        b = grey / 3;
      } else if (rendered) {
        r = 255;
        g = b = grey / 3;
      } else if (seen) {
        r = g = grey / 3;
        b = 255;
      }
      Rgb8& pixel = (*image)(x, y);
      pixel.r = static_cast<uint8_t>(r);
      pixel.g = static_cast<uint8_t>(g);
      pixel.b = static_cast<uint8_t>(b);
    }
  }
}

void Tracker::RenderColorOverlay(int camera, const ColorImage& color, ColorImage* image) {
  CHECK(ready_ && camera >= 0 && camera < num_cameras());
  const int width = cameras_[camera].intrinsics.width, height = cameras_[camera].intrinsics.height;
  CHECK(color.width() == width && color.height() == height);
  body_renderer_->UpdateBody(context_.vertices);
  body_renderer_->Render(context_.cameras[camera].render_camera, 1, &check_maps_);
  // One colour per part, spread round the hue circle.
  static const Rgb8 kPartColours[kNumParts] = {
      {230, 25, 75},  {60, 180, 75},   {255, 225, 25}, {0, 130, 200},
      {245, 130, 48}, {145, 30, 180},  {70, 240, 240}, {240, 50, 230},
      {210, 245, 60}, {250, 190, 190}, {0, 128, 128},  {230, 190, 255},
      {170, 110, 40}, {255, 250, 200}, {128, 0, 0},    {170, 255, 195}};
  *image = color;
  auto inside = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < width && y < height && check_maps_.silhouette(x, y) != 0;
  };
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!inside(x, y)) continue;
      Rgb8& pixel = (*image)(x, y);
      if (!inside(x - 1, y) || !inside(x + 1, y) || !inside(x, y - 1) || !inside(x, y + 1)) {
        pixel = Rgb8{255, 255, 255};
        continue;
      }
      const uint8_t part = check_maps_.part(x, y);
      if (part >= kNumParts) continue;
      const Rgb8& tint = kPartColours[part];
      pixel.r = static_cast<uint8_t>((pixel.r + tint.r) / 2);
      pixel.g = static_cast<uint8_t>((pixel.g + tint.g) / 2);
      pixel.b = static_cast<uint8_t>((pixel.b + tint.b) / 2);
    }
  }
}

}  // namespace mocap
