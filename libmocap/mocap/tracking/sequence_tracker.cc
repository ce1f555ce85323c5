#include "mocap/tracking/sequence_tracker.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include <glog/logging.h>

#include "mocap/detection/pose_detector.h"
#include "mocap/detection/shipped_forest.h"
#include "mocap/energy/tracking_state.h"
#include "mocap/preprocess/background_model.h"
#include "mocap/sensor/live_source.h"

namespace mocap {
namespace {

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = fraction * (values.size() - 1);
  const size_t low = static_cast<size_t>(std::floor(position));
  const size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (position - low) * (values[high] - values[low]);
}

double Mean(const std::vector<double>& values) {
  return values.empty() ? 0.0 : std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

// The truth initialisation's poses: the body's 36 DoF columns of a poses CSV.
struct TruthPoses {
  PoseTrack track;
  std::vector<int> column;  // per body DoF, its column in track

  Status Read(const std::string& path, const Skeleton& skeleton) {
    MOCAP_RETURN_IF_ERROR(ReadPosesCsv(path, &track));
    column.assign(kNumBodyDofs, -1);
    for (int k = 0; k < kNumBodyDofs; ++k) {
      const std::string& name = skeleton.dof(k).name;
      for (size_t j = 0; j < track.column_names.size(); ++j) {
        if (track.column_names[j] == name) column[k] = static_cast<int>(j);
      }
      if (column[k] < 0) return Status::Error(path + ": no column " + name);
    }
    return Status::Ok();
  }

  Status PoseOf(int frame, const std::string& path, BodyPose* pose) const {
    for (int r = 0; r < track.num_frames(); ++r) {
      if (track.frames[r] != frame) continue;
      for (int k = 0; k < kNumBodyDofs; ++k) (*pose)[k] = track.values[r][column[k]];
      return Status::Ok();
    }
    return Status::Error(path + ": no pose for frame " + std::to_string(frame));
  }
};

// Per-frame figures gathered for the summary.
struct RunStatistics {
  std::vector<std::vector<double>> ratios;  // per camera
  std::vector<double> total_ms, preprocess_ms, render_ms, terms_ms, solve_ms, iterations;
  std::vector<double> latency_ms;  // live frames: capture to joints
  std::vector<std::pair<std::string, double>> term_ms_sum;

  void Add(const TrackerFrameResult& result) {
    for (size_t k = 0; k < ratios.size(); ++k) ratios[k].push_back(result.effective_ratio[k]);
    total_ms.push_back(result.times.total);
    preprocess_ms.push_back(result.times.preprocess);
    render_ms.push_back(result.times.render);
    terms_ms.push_back(result.times.terms);
    solve_ms.push_back(result.times.solve);
    iterations.push_back(result.solver.iterations);
    for (const TermSummary& term : result.solver.terms) {
      auto found = std::find_if(term_ms_sum.begin(), term_ms_sum.end(),
                                [&](const auto& entry) { return entry.first == term.name; });
      if (found == term_ms_sum.end()) {
        term_ms_sum.emplace_back(term.name, term.time_ms);
      } else {
        found->second += term.time_ms;
      }
    }
  }

  void Fill(TrackingSummary* summary) const {
    std::vector<double> ratio_means;
    for (const std::vector<double>& camera : ratios) ratio_means.push_back(Mean(camera));
    summary->effective_ratio = ratio_means;
    summary->ms_per_frame = TrackingSummary::Timing{Mean(total_ms), Percentile(total_ms, 0.5),
                                                    Percentile(total_ms, 0.95)};
    summary->stage_ms = {{"preprocess", Mean(preprocess_ms)},
                         {"render", Mean(render_ms)},
                         {"terms", Mean(terms_ms)},
                         {"solve", Mean(solve_ms)}};
    summary->term_ms.clear();
    for (const auto& [name, sum] : term_ms_sum) {
      summary->term_ms.emplace_back(name, total_ms.empty() ? 0.0 : sum / total_ms.size());
    }
    summary->solver_iterations = Mean(iterations);
  }
};

}  // namespace

const char* InitModeName(InitMode mode) {
  switch (mode) {
    case InitMode::kAuto:
      return "auto";
    case InitMode::kTruth:
      return "truth";
    case InitMode::kPose:
      return "pose";
  }
  return "auto";
}

bool InitModeFromName(const std::string& name, InitMode* mode) {
  for (InitMode candidate : {InitMode::kAuto, InitMode::kTruth, InitMode::kPose}) {
    if (name == InitModeName(candidate)) {
      *mode = candidate;
      return true;
    }
  }
  return false;
}

Status SequenceTrackerOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(tracker.Validate());
  if (!(live_deadline_intervals >= 0.0) || !std::isfinite(live_deadline_intervals)) {
    return Status::Error("the live deadline must be a finite number of frame intervals >= 0");
  }
  for (size_t k = 0; k < cameras.size(); ++k) {
    if (cameras[k] < 0) return Status::Error("camera indices must be >= 0");
    if (std::find(cameras.begin(), cameras.begin() + k, cameras[k]) != cameras.begin() + k) {
      return Status::Error("camera " + std::to_string(cameras[k]) + " is listed twice");
    }
  }
  if (init == InitMode::kTruth && truth_poses_path.empty()) {
    return Status::Error("initialisation from the truth needs a poses file");
  }
  if (init == InitMode::kPose && !initial_pose.allFinite()) {
    return Status::Error("the initial pose is not finite");
  }
  return Status::Ok();
}

bool TrackingUsesColor(const TrackerOptions& options) {
  std::vector<std::unique_ptr<Term>> terms;
  if (!CreateTrackerTerms(options, /*num_cameras=*/2, &terms).ok()) return false;
  for (const auto& term : terms) {
    if (term->needs_color() && term->weight() > 0.0) return true;
  }
  return false;
}

Status LearnBackgrounds(FrameSource* source, const std::vector<int>& cameras,
                        const BackgroundModelOptions& options,
                        std::vector<FloatImage>* backgrounds) {
  backgrounds->clear();
  const int num_cameras = static_cast<int>(source->rig().cameras.size());
  for (int camera : cameras) {
    if (camera < 0 || camera >= num_cameras) {
      return Status::Error("no camera " + std::to_string(camera) + " in the source");
    }
    BackgroundModel model(options);
    MOCAP_RETURN_IF_ERROR(
        source->SampleDepthFrames(camera, options.max_frames,
                                  [&](const DepthImage& depth) { return model.AddFrame(depth); }));
    if (model.num_frames() == 0) {
      return Status::NotFound("camera " + source->rig().cameras[camera].camera.name +
                              " has no frames");
    }
    backgrounds->emplace_back();
    model.Build(&backgrounds->back());
  }
  return Status::Ok();
}

Status TrackSequence(FrameSource* source, const BodyModel& body,
                     const SequenceTrackerOptions& options, const SequenceFrameCallback& callback,
                     SequenceTrackingResult* result, PoseDetector* detector) {
  CHECK(source != nullptr && result != nullptr);
  MOCAP_RETURN_IF_ERROR(options.Validate());
  const CameraRig& rig = options.rig ? *options.rig : source->rig();
  if (rig.cameras.size() != source->rig().cameras.size()) {
    return Status::Error("the rig to track with has " + std::to_string(rig.cameras.size()) +
                         " cameras, the source " + std::to_string(source->rig().cameras.size()));
  }
  std::vector<int> selected = options.cameras;
  if (selected.empty()) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) selected.push_back(static_cast<int>(c));
  }
  for (int c : selected) {
    if (c >= static_cast<int>(rig.cameras.size())) {
      return Status::Error("the source has " + std::to_string(rig.cameras.size()) +
                           " cameras, no camera " + std::to_string(c));
    }
  }
  if (source->num_frames() == 0) return Status::NotFound("the source has no frames");

  // The slow steps come after everything that can be checked quickly.
  std::unique_ptr<PartForest> forest;
  std::unique_ptr<PoseDetector> own_detector;
  if (options.init == InitMode::kAuto && detector == nullptr) {
    const std::string path =
        options.detector_path.empty() ? FindShippedForest() : options.detector_path;
    if (path.empty()) {
      return Status::NotFound(
          "automatic initialisation: no detector forest found (looked for "
          "$MOCAP_DETECTOR and the installed " +
          std::string(kShippedForestFileName) + "); give one or initialise from a pose");
    }
    forest = std::make_unique<PartForest>();
    MOCAP_RETURN_IF_ERROR(forest->Read(path));
    own_detector = std::make_unique<PoseDetector>(forest.get(), &body);
    detector = own_detector.get();
  }
  TruthPoses truth;
  if (options.init == InitMode::kTruth) {
    MOCAP_RETURN_IF_ERROR(truth.Read(options.truth_poses_path, body.skeleton));
  }

  std::vector<Camera> cameras;
  for (int c : selected) cameras.push_back(rig.cameras[c].camera);
  std::unique_ptr<Tracker> tracker;
  MOCAP_RETURN_IF_ERROR(Tracker::Create(body, cameras, options.tracker, &tracker));
  if (options.init == InitMode::kAuto) tracker->SetDetector(detector);

  if (!options.backgrounds.empty() || options.learn_backgrounds) {
    std::vector<FloatImage> backgrounds = options.backgrounds;
    const Status learned =
        !backgrounds.empty()
            ? (backgrounds.size() == selected.size()
                   ? Status::Ok()
                   : Status::Error(std::to_string(backgrounds.size()) + " backgrounds for " +
                                   std::to_string(selected.size()) + " cameras"))
            : LearnBackgrounds(source, selected, options.tracker.background, &backgrounds);
    if (learned.code() == StatusCode::kNotFound) {
      LOG(WARNING) << "tracking without learned backgrounds: " << learned.message();
    } else {
      MOCAP_RETURN_IF_ERROR(learned);
      for (size_t k = 0; k < selected.size(); ++k) {
        MOCAP_RETURN_IF_ERROR(tracker->SetBackground(static_cast<int>(k), backgrounds[k])
                                  .WithContext("camera " + rig.cameras[selected[k]].camera.name));
      }
    }
  }

  SequenceTrackingResult out;
  out.joints.joint_names = EvaluationJointNames();
  for (int k = 0; k < kNumBodyDofs; ++k) {
    out.poses.column_names.push_back(body.skeleton.dof(k).name);
  }
  static const char* const kCorrectionNames[] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  for (size_t k = 1; k < selected.size(); ++k) {
    for (const char* name : kCorrectionNames) {
      out.poses.column_names.push_back(rig.cameras[selected[k]].camera.name + "_" + name);
    }
  }
  out.motion.fps = rig.fps;
  TrackingSummary& summary = out.summary;
  summary.writer = options.writer;
  summary.body = options.body_name;
  summary.init = InitModeName(options.init);
  summary.temporal = TemporalModelName(options.tracker.temporal);
  summary.threads = options.tracker.threads;
  summary.sequence = source->identity();
  summary.reinit_frames = std::vector<int>();
  for (int c : selected) summary.cameras.push_back(rig.cameras[c].camera.name);
  RunStatistics statistics;
  statistics.ratios.resize(selected.size());

  const bool read_color = tracker->uses_color();
  MultiFrame frame;
  TrackerFrameResult frame_result;
  std::vector<const DepthImage*> depths(selected.size());
  std::vector<const ColorImage*> colors(read_color ? selected.size() : 0);
  int live_frames = 0, dropped_frames = 0, cut_frames = 0;
  // Live: the capture interval, from the capture times of the frames delivered (the first frame
  // assumes the rig's rate), for the solve's deadline.
  int64_t last_capture_us = 0;
  double interval_us = 1e6 / rig.fps;
  SequenceFrameReport report;
  report.frame = &frame;
  report.tracker = tracker.get();
  report.frames_total = source->num_frames();
  for (int done = 0;;) {
    bool finished = false;
    MOCAP_RETURN_IF_ERROR(source->Next(&frame, &finished));
    if (finished) break;
    report.result = nullptr;
    report.skip_reason.clear();
    report.latency_ms = -1.0;
    // A live source's frames that arrived while the tracker was busy with an earlier one.
    for (int index : frame.dropped_before) {
      summary.skipped_frames.push_back({index, kDroppedFrameReason});
    }
    dropped_frames += static_cast<int>(frame.dropped_before.size());
    done += 1 + static_cast<int>(frame.dropped_before.size());
    report.frames_done = done;
    if (frame.capture_time_us > 0) ++live_frames;
    for (size_t k = 0; k < selected.size() && report.skip_reason.empty(); ++k) {
      const CameraFrame& camera_frame = frame.cameras[selected[k]];
      if (!camera_frame.present) {
        report.skip_reason =
            "camera " + rig.cameras[selected[k]].camera.name + " has no frame at this time";
      }
      depths[k] = &camera_frame.depth;
      if (read_color) {
        const bool usable = camera_frame.has_color && rig.cameras[selected[k]].color_registered;
        colors[k] = usable ? &camera_frame.color : nullptr;
      }
    }
    const double time = static_cast<double>(frame.timestamp_us) * 1e-6;
    if (report.skip_reason.empty() && !tracker->initialised() && options.init != InitMode::kAuto) {
      BodyPose pose = options.initial_pose;
      if (options.init == InitMode::kTruth) {
        MOCAP_RETURN_IF_ERROR(truth.PoseOf(frame.index, options.truth_poses_path, &pose));
      }
      tracker->Initialise(pose);
    }
    if (frame.capture_time_us > 0) {
      if (last_capture_us > 0 && frame.capture_time_us > last_capture_us) {
        interval_us = static_cast<double>(frame.capture_time_us - last_capture_us) /
                      (1.0 + static_cast<double>(frame.dropped_before.size()));
      }
      last_capture_us = frame.capture_time_us;
      if (options.live_deadline_intervals > 0.0) {
        const int64_t deadline_us =
            frame.capture_time_us +
            static_cast<int64_t>(std::llround(options.live_deadline_intervals * interval_us));
        tracker->SetSolveDeadline(
            std::chrono::steady_clock::time_point(std::chrono::microseconds(deadline_us)));
      }
    }
    if (report.skip_reason.empty()) {
      const bool had_state = tracker->initialised();
      const Status tracked = tracker->Track(time, depths, colors, &frame_result);
      if (!tracked.ok() && tracked.code() == StatusCode::kNotFound) {
        report.skip_reason = "nobody found: " + tracked.message();
      } else if (!tracked.ok()) {
        return tracked.WithContext("frame " + std::to_string(frame.index));
      } else {
        report.result = &frame_result;
        if (frame.capture_time_us > 0) {
          cut_frames += frame_result.solver.termination == SolverTermination::kDeadline;
          report.latency_ms =
              1e-3 * static_cast<double>(SteadyMicroseconds() - frame.capture_time_us);
          statistics.latency_ms.push_back(report.latency_ms);
        }
        out.joints.AddFrame(frame.index, time, frame_result.joints);
        out.joints.confidence.push_back(frame_result.joint_confidence);
        out.poses.AddFrame(frame.index, time, frame_result.state);
        out.motion.poses.push_back(BodyPoseOfState(frame_result.state));
        if (frame_result.failure.failed) summary.failed_frames.push_back(frame.index);
        if (!frame_result.lost_limbs.empty()) summary.lost_limb_frames.push_back(frame.index);
        if (!frame_result.recovered_limbs.empty()) {
          summary.limb_recovery_frames.push_back(frame.index);
        }
        if (frame_result.heading_switched) summary.heading_switch_frames.push_back(frame.index);
        if (frame_result.detection_kept_track) summary.kept_track_frames.push_back(frame.index);
        if (frame_result.detected && had_state) summary.reinit_frames->push_back(frame.index);
        statistics.Add(frame_result);
      }
    }
    if (!report.skip_reason.empty()) {
      summary.skipped_frames.push_back({frame.index, report.skip_reason});
    }
    if (callback) MOCAP_RETURN_IF_ERROR(callback(report));
  }
  if (out.joints.num_frames() == 0) {
    return Status::NotFound(summary.skipped_frames.empty()
                                ? "the source delivered no frames"
                                : "no frame could be tracked (frame " +
                                      std::to_string(summary.skipped_frames.front().frame) + ": " +
                                      summary.skipped_frames.front().reason + ")");
  }
  summary.frames = out.joints.num_frames();
  statistics.Fill(&summary);
  if (live_frames > 0) {
    const std::vector<double>& latency = statistics.latency_ms;
    summary.live = TrackingSummary::Live{
        live_frames + dropped_frames, dropped_frames,
        TrackingSummary::Timing{Mean(latency), Percentile(latency, 0.5), Percentile(latency, 0.95)},
        cut_frames};
  }
  // Peak resident memory of the whole process (Linux reports ru_maxrss in KiB).
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  summary.peak_memory_mb = usage.ru_maxrss / 1024.0;
  *result = std::move(out);
  return Status::Ok();
}

ResultFolder MakeResultFolder(const Skeleton& skeleton, const SequenceTrackingResult& result) {
  ResultFolder folder;
  folder.joints = result.joints;
  folder.poses = result.poses;
  folder.summary = result.summary;
  BvhSkeleton bvh;
  BvhMotion bvh_motion;
  MakeMotionBvh(skeleton, result.motion, MotionBvhOptions(), &bvh, &bvh_motion);
  folder.motion_bvh = FormatBvh(bvh, bvh_motion);
  return folder;
}

}  // namespace mocap
