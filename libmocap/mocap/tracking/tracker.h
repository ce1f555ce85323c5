#pragma once

// The per-frame tracker (DESIGN.md §1.3-1.4, docs/tracking.md): preprocess every camera ->
// predict the state (PolynomialPredictor) -> SolvePose from the prediction -> failure check
// (effective ratio per camera of the final render against the observed foreground).

#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/energy/builtin_terms.h"
#include "mocap/energy/polynomial_predictor.h"
#include "mocap/energy/solver.h"
#include "mocap/energy/term.h"
#include "mocap/geometry/morphology.h"
#include "mocap/preprocess/background_model.h"
#include "mocap/preprocess/capture_cylinder.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/tracking/failure_detector.h"
#include "mocap/tracking/limb_check.h"

namespace mocap {

class PoseDetector;

struct TrackerOptions {
  TrackerOptions();

  // The energy terms and their weights: DefaultTermConfigs (the paper's) with previous lowered
  // to 1 and the temporal term left out (tuned, docs/tracking.md; a "temporal" entry added back
  // gets the polynomial's order). Terms that need the prediction are dropped when `temporal` is
  // kNone, terms that act between cameras with one camera (Term::needs_prediction, min_cameras).
  std::vector<TermConfig> terms;
  // Options of the built-in terms; temporal.order is set from `temporal`.
  BuiltinTermOptions term_options;
  // A user's own terms (docs/energy.md, "Terms of your own"): called with the registry of the
  // built-in terms before `terms` is created, to Register() factories (which capture the terms'
  // options) whose names `terms` then lists with their weights. Tracker::AddTerm adds a term
  // object to one tracker instead.
  std::function<Status(TermRegistry* registry)> register_terms;
  // The per-frame solve (its render_stride is the render stride of the data terms).
  SolverOptions solver;
  // Per-camera preprocessing; the floor comes from the calibrated extrinsics (y = 0).
  PreprocessOptions preprocess;
  // Background learning (LearnBackgrounds): frames sampled evenly over the sequence.
  BackgroundModelOptions background;
  // Prediction of the frame's starting state: a least-squares polynomial over the last 5 states;
  // kNone starts from the previous state and drops the temporal term. Linear by default (the
  // paper's quadratic extrapolates a still limb's jitter 2-4-fold and carried arms off on the
  // robustness bench: 42.0 -> 29.2 mm mean there, 2.9 -> 3.5 mm on the gentle clips;
  // docs/tracking.md "Prediction").
  TemporalModel temporal = TemporalModel::kLinear;
  int prediction_window = 5;
  // PolynomialPredictorOptions::states_per_order of the prediction.
  int prediction_states_per_order = 1;
  // Failure detection (effective ratio below 15 % in any camera, joint limits).
  FailureDetectorOptions failure;
  // Lost limbs (docs/tracking.md, "Lost limbs"): each limb's distal parts checked against the
  // free space the cameras see through, and a lost limb searched for alone.
  LimbCheckOptions limb_check;
  LimbSearchOptions limb_search;
  // Pixel stride of the failure check's render of the final state (its counts are scaled by
  // stride^2). 1 when the rgb term is on: its next frame needs every pixel of that render.
  int failure_check_stride = 2;
  // The learned background is the person wherever the person stood in (nearly) every sampled
  // frame. At (re)initialisation the background is therefore cleared inside the initial pose's
  // rendered silhouette dilated by this many pixels (at 640 wide; scaled with the width) where it
  // is nearer than the farthest rendered body depth plus background_clear_depth_m.
  int background_clear_dilation_px = 12;
  double background_clear_depth_m = 0.3;
  // Radius around the predicted pelvis in which the person's foreground component is looked for.
  double expected_region_radius_m = 1.2;
  // While tracking, preprocessing looks only at the pixels that can see a point within this
  // distance of the predicted body (Preprocessor::SetRegionOfInterest; docs/tracking.md,
  // "Speed"): outside them nothing is the person. It covers the prediction's error and the
  // secondary components next to the body. Negative: the whole image. Detection always
  // preprocesses the whole image.
  double preprocess_region_margin_m = 0.3;
  // After a detection, while the tracked frames' mean effective ratio over the cameras stays
  // below this, the detector runs again on the next frame, for at most redetect_frames frames
  // counted from that detection (the re-detections do not restart the count): a poor first
  // detection (wrong heading, limbs swapped) is replaced as soon as a better one comes, rather
  // than tracked until it fails outright.
  double min_detected_ratio = 0.5;
  int redetect_frames = 10;
  // A tracked frame, not failed, whose views stay below poor_fit_redetect_below_ratio after its
  // searches (the mean effective ratio over the cameras; a good fit reaches 0.75-0.9) asks the
  // detector on the next frame, the track competing (it stays unless a detection explains
  // more): a body that slid off the person keeps well above the failure detector's 15 %. Such
  // detections come at most once in poor_fit_redetect_interval frames (docs/tracking.md, "A
  // poor fit asks the detector"). A ratio of 0 turns it off.
  double poor_fit_redetect_below_ratio = 0.5;
  int poor_fit_redetect_interval = 10;
  // A re-initialisation of a body that was tracked the frame before also solves the track's own
  // prediction, scored like the detector's candidates: a detection replaces the track only when
  // it explains more of the views (docs/tracking.md, "The track as a candidate").
  bool track_competes_with_detection = true;
  // Detection: the best detection_candidates fits of each of the two foregrounds tried are
  // solved; the background-free foreground keeps only what stands within this horizontal
  // radius of the point the cameras look at.
  int detection_candidates = 2;
  double detection_region_radius_m = 1.2;
  // Nobody in view is an answer (docs/tracking.md, "Nobody in view"): a frame in which no camera
  // has min_person_pixels foreground pixels near the prediction (at 640 x 480; scaled with the
  // image area) is not solved, no detection is tried while fewer than min_person_pixels
  // foreground pixels of any camera lie in the capture volume (seen by two cameras, or the one),
  // and a detection whose best candidate explains less than
  // min_detection_ratio of the views (mean effective ratio; the failure detector's 0.15: a fit
  // it would flag at once) is rejected. Track() then returns NotFound and invents no joints;
  // the next frame starts from the detector again. (0.3 rejected 21 frames of a large subject
  // seen by a near, low camera whose fits of 0.20-0.29 the tracker went on to recover from.)
  int min_person_pixels = 400;
  double min_detection_ratio = 0.15;
  // At a heading tie (below), the best candidate and its rivals are solved this many times more
  // (from their solutions) before the best is chosen; not with heading_check_frames = 0.
  int detection_polish_solves = 2;
  // Heading check (docs/tracking.md, "Heading"): seen in depth alone, a body facing away fits
  // a person nearly as well as the true one. When the detection's best candidate beats one that
  // faces more than 90 degrees another way by less than heading_tie_margin of mean effective
  // ratio, that rival is solved alongside the tracked body (from its own last solution, without
  // the tracked history) for up to heading_check_frames frames. The tracker switches to it when
  // its mean effective ratio over them is higher by heading_switch_margin, or, from
  // heading_early_frames frames on, by heading_clear_margin (and drops it as soon as it is lower
  // by that much). 0 frames turns the check and the polish (detection_polish_solves) off.
  int heading_check_frames = 10;
  int heading_early_frames = 3;
  double heading_tie_margin = 0.03;
  double heading_switch_margin = 0.01;
  double heading_clear_margin = 0.05;
  // The body turned (docs/tracking.md, "Turns"): when the fit explains less than
  // turn_search_below_ratio of the views (mean effective ratio over the cameras; a good fit
  // reaches 0.75-0.9), the tracked state turned about the vertical through its pelvis by each of
  // turn_search_angles (radians) is solved without the history, and the best replaces the
  // tracked state when its ratio is higher by turn_search_margin. A body lost in a fast turn
  // lags it by a quarter turn or so while each camera stays well above the failure detector's
  // 15 %. After a search that found nothing the next waits turn_search_retry_frames. An empty
  // list turns it off.
  double turn_search_below_ratio = 0.5;
  std::vector<double> turn_search_angles = {M_PI / 4, -M_PI / 4, M_PI / 2, -M_PI / 2, M_PI};
  double turn_search_margin = 0.05;
  int turn_search_retry_frames = 5;
  // Threads of the body renders (over image rows) and of the depth and extra terms'
  // normal equations (fixed chunks summed in order: results do not depend on scheduling);
  // 1 = single-threaded.
  int threads = 1;

  // The options and the term list (known names, weights >= 0); the message names the problem.
  Status Validate() const;
};

// Milliseconds of one frame per stage.
struct StageTimes {
  double preprocess = 0.0;  // denoise, foreground, points, normals of every camera
  double render = 0.0;      // the solver's renders plus the failure check's full render
  double terms = 0.0;       // associations and normal equations of every term
  double solve = 0.0;       // damping, LDLT and skinning
  double total = 0.0;       // the whole frame
};

struct TrackerFrameResult {
  Eigen::VectorXd state;  // the tracked state (36 body DoFs + 6 per extra camera)
  // The state the frame's solve started from: the prediction over the history (or the last
  // state, or the detection's solution on a frame that re-initialised).
  Eigen::VectorXd start_state;
  // World positions of the 15 evaluation joints (EvaluationJointNames order), and how sure the
  // fit is of each (JointConfidence, in [0, 1]).
  std::vector<Eigen::Vector3d> joints;
  std::vector<double> joint_confidence;
  FailureReport failure;  // per-camera region counts and the verdict
  // Limbs whose distal parts the cameras see through at the final state (LostLimbs), and those
  // the limb search moved this frame (before the final check).
  std::vector<Limb> lost_limbs;
  std::vector<Limb> searched_limbs;
  std::vector<Limb> recovered_limbs;
  double limb_search_ms = 0.0;
  // Per camera the correction C_c of how it sees the body at the solution (tracking_state.h;
  // identity for camera 0): the camera's calibration error as this frame's fit measured it.
  std::vector<Eigen::Isometry3d> camera_corrections;
  std::vector<double> effective_ratio;  // per camera
  SolverSummary solver;
  StageTimes times;
  // The frame started from the pose detector (automatic initialisation or re-initialisation
  // after a failed frame), with this many candidate poses tried.
  bool detected = false;
  int detection_candidates = 0;
  // The detector ran but the track's own prediction explained the views better than every
  // detection (TrackerOptions::track_competes_with_detection): the frame went on tracking.
  bool detection_kept_track = false;
  double detection_ms = 0.0;  // detection and the candidates' solves
  // The heading check (TrackerOptions::heading_check_frames): a rival heading was solved this
  // frame (taking heading_ms), and the tracker switched to it at this frame.
  bool heading_checked = false;
  bool heading_switched = false;
  double heading_ms = 0.0;
  // The turn search (TrackerOptions::turn_search_angles) ran this frame, taking turn_ms; when it
  // replaced the tracked state by a turned one, heading_switched is set too.
  bool turn_searched = false;
  double turn_ms = 0.0;
};

// The terms `options` configures for a tracker of `num_cameras` cameras (built-in and
// registered ones, minus those the configuration leaves out; see TrackerOptions::terms).
// Errors: invalid term options, unknown names, bad weights.
Status CreateTrackerTerms(const TrackerOptions& options, int num_cameras,
                          std::vector<std::unique_ptr<Term>>* terms);

class Tracker {
 public:
  // A tracker of `body` (which must outlive it) seen by `cameras`, in order (camera 0 fixes the
  // world; the others get a 6-DoF correction). Errors: no cameras, invalid options, unknown term
  // names, a body without the 15 evaluation sites.
  static Status Create(const BodyModel& body, std::vector<Camera> cameras, TrackerOptions options,
                       std::unique_ptr<Tracker>* tracker);
  ~Tracker();

  // Adds a term of the caller's own (with its own options) to those of the options, e.g. a
  // floor-contact or marker prior (examples/custom_term). Before the first frame. Errors: an
  // empty or taken name, a negative or non-finite weight.
  Status AddTerm(std::unique_ptr<Term> term);
  // The terms in use, in order (e.g. to read their summaries or change a weight).
  const std::vector<Term*>& terms() const { return term_pointers_; }

  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  const StateLayout& layout() const { return layout_; }
  const TrackerOptions& options() const { return options_; }

  // The learned background of camera c (metres, 0 = unknown): errors for a wrong size. Used from
  // the next Initialise() on (which clears it where the initial body is).
  Status SetBackground(int camera, const FloatImage& background_m);

  // Starts (or restarts) tracking from `pose`: the next frame's solve starts there, the history
  // is cleared.
  void Initialise(const BodyPose& pose);
  // The same, with `rival` (e.g. the same person facing another way: a detector's runner-up)
  // solved alongside over the next frames and switched to when it explains the views better
  // (the heading check, TrackerOptions::heading_check_frames; with 0 frames it is ignored).
  void Initialise(const BodyPose& pose, const BodyPose& rival);

  // With a detector (not owned; it must outlive the tracker and use the same body), Track()
  // initialises itself on its first frame and re-initialises on the frame after a failed one
  // (docs/tracking.md): the detector's candidate poses are each solved against the frame and the
  // one with the highest mean effective ratio over the cameras is kept. nullptr turns it off.
  void SetDetector(PoseDetector* detector);
  bool initialised() const { return initialised_; }

  // Tracks one frame: one depth image per camera (uint16 mm, the camera's size) at `time`
  // seconds (increasing). Errors: not initialised (and no detector), wrong sizes, a solver error,
  // and NotFound for a frame in which nobody can be tracked: nobody in view, or a detection
  // (first frame, or after a failed one) that finds nobody or only a poor fit. The caller skips
  // such a frame and goes on with the next.
  Status Track(double time, const std::vector<const DepthImage*>& depths,
               TrackerFrameResult* result);
  // As above, with the cameras' colour images for the "rgb" term (one per camera, nullptr for a
  // camera without colour; an empty list = none). Features are tracked from the previous frame's
  // colour image on the body as the previous frame's final render saw it, so the term acts from
  // the second frame after an Initialise(). Errors as above, and a colour image whose size is
  // not the camera's.
  Status Track(double time, const std::vector<const DepthImage*>& depths,
               const std::vector<const ColorImage*>& colors, TrackerFrameResult* result);
  // The next Track()'s pose solve stops rather than end after `deadline` (SolverOptions::deadline;
  // the detection's, the searches' and the heading rival's solves are not cut). For live frames
  // (SequenceTrackerOptions::live_deadline_intervals); one frame only.
  void SetSolveDeadline(std::chrono::steady_clock::time_point deadline) {
    solve_deadline_ = deadline;
  }

  // Whether a configured term uses colour images (an "rgb" term with a weight above 0): callers
  // need not read colour otherwise.
  bool uses_color() const { return uses_color_; }

  // After Track(): a picture of camera c's fit at the tracked state: the observed depth in grey,
  // tinted by region (DESIGN.md §1.4): 1 green, 2 yellow, 3 (rendered only) red, 4 (observed
  // only) blue.
  void RenderOverlay(int camera, ColorImage* image);
  // The same over camera c's colour image (registered to depth, the camera's size; CHECKed): the
  // model's parts tinted in, its outline drawn white, like the paper's Fig. 1d.
  void RenderColorOverlay(int camera, const ColorImage& color, ColorImage* image);

 private:
  Tracker(const BodyModel& body, std::vector<Camera> cameras, TrackerOptions options);
  Status Init();

  const BodyModel& body_;
  std::vector<Camera> cameras_;
  TrackerOptions options_;
  StateLayout layout_;
  bool ready_ = false;
  bool initialised_ = false;
  void ApplyBackgrounds();

  // The failure check of the current state at `stride`: region counts, part evidence, the
  // verdict and the lost limbs into *result (rendering into final_maps_ when `render`, else
  // reading the solver's maps).
  // With `rest`, the part evidence counts exclusive support against that rest-of-body mask.
  Status CheckFit(int stride, bool render, TrackerFrameResult* result,
                  const SupportMaps* rest = nullptr);
  // After a limb search replaced limbs' angles: the history keeps the rest of the body's motion.
  Status KeepHistoryForRecoveredLimbs(const std::vector<Limb>& limbs);
  // Renders the body without `limb` into rest_maps_ and its masks into rest_support_.
  void RenderRestOfBody(Limb limb, int stride);
  // Searches each lost limb of *result (LimbSearch) and keeps a better pose; rechecks.
  Status RecoverLimbs(int stride, TrackerFrameResult* result);
  // The turn search: replaces the state by a turned one that explains the views clearly better.
  Status SearchTurns(int stride, TrackerFrameResult* result);
  // The seen-through (free), supported or exclusively supported share of a limb's pixels (only
  // its distal parts' when `distal`) in the last CheckFit.
  enum class Evidence { kFree, kSupported, kExclusive };
  double LimbFraction(Limb limb, Evidence evidence, bool distal) const;

  // Runs the detector on the frame and Initialise()s from its best candidate, unless the track's
  // prediction for `time` (when there is a track) explains the views better.
  Status DetectAndInitialise(double time, const std::vector<const DepthImage*>& depths,
                             TrackerFrameResult* result);
  // The state the frame at `time` starts from: the prediction over the history, or the last
  // state (TemporalModel::kNone), or start_state_ without a history; within the joint limits.
  Eigen::VectorXd PredictedState(double time);
  // Preprocesses every camera for detection: with the learned backgrounds (no search region),
  // or with none and the search region around capture_centre_.
  // min_person_pixels for this resolution (it is given at 640 x 480).
  int MinPersonPixels() const;
  Status PreprocessForDetection(const std::vector<const DepthImage*>& depths,
                                bool learned_background);
  // With two or more threads the detection's candidates are solved two at a time: the second of
  // each pair in this copy of the solver's state (its own renderer, terms, context and maps).
  // Each solve depends only on its candidate, so the results are those of one thread.
  struct CandidateWorkspace;
  std::unique_ptr<CandidateWorkspace> candidate_workspace_;
  Status MakeCandidateWorkspace();  // once; SetDetector makes it before a capture starts
  void WarmUpMaps(MeshBodyRenderer* renderer, EnergyContext* context,
                  std::vector<RenderMaps>* final_maps) const;
  bool terms_added_ = false;  // AddTerm was used: such terms cannot be copied
  std::chrono::steady_clock::time_point solve_deadline_ =
      std::chrono::steady_clock::time_point::max();  // SetSolveDeadline
  Eigen::VectorXd solved_state_;                     // the frame's solution before the limb search
  bool CanSolveCandidatesInParallel() const;
  std::vector<PreprocessedFrame> reference_observations_;
  // The detection's foreground with the learned backgrounds (what moved; it picks the person's
  // component of the background-free foreground).
  std::vector<PreprocessedFrame> learned_observations_;
  std::vector<std::unique_ptr<Preprocessor>> detection_preprocessors_;
  std::vector<DepthImage> masked_depths_;  // per camera, PreprocessForDetection's
  PoseDetector* pose_detector_ = nullptr;
  Eigen::Vector3d capture_centre_ = Eigen::Vector3d::Zero();  // where the cameras look
  bool reinitialise_ = false;  // the last frame failed (or fitted poorly after a detection)
  // reinitialise_ was set by a poor fit after a detection, not by a failure or a start: such a
  // re-detection does not restart frames_since_detection_.
  bool redetecting_ = false;
  int frames_since_detection_ = 1 << 30;

  std::vector<FloatImage> backgrounds_;  // as set; empty = none
  SquareDilation dilation_;              // of the initial silhouette, clearing the background
  LabelImage clear_mask_;
  bool backgrounds_pending_ = false;
  Eigen::VectorXd start_state_;  // after Initialise: the first frame's starting state
  std::vector<int> site_of_joint_;

  std::vector<std::unique_ptr<Preprocessor>> preprocessors_;
  std::vector<PreprocessedFrame> observations_;
  std::vector<std::unique_ptr<Term>> terms_;
  std::vector<Term*> term_pointers_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<MeshBodyRenderer> body_renderer_;
  RenderMaps check_maps_;  // full-resolution render for the overlay
  // Per camera: the full-resolution render of the last frame's final state (the failure check's,
  // and the rgb term's previous maps) and that frame's colour image.
  std::vector<RenderMaps> final_maps_;
  std::vector<ColorImage> previous_colors_;
  std::vector<bool> have_previous_color_;
  bool uses_color_ = false;
  std::unique_ptr<LimbSearch> limb_search_;
  FloatImage near_scratch_;  // NearUnexplainedDepth's row pass
  std::vector<PartCounts> part_counts_;
  UnexplainedNearLimbs unexplained_;
  std::array<double, kNumLimbs> limb_reach_{};
  Eigen::Matrix3Xd rest_vertices_;
  // Per camera: the predicted body in its frame (the region) and its preprocessing's status.
  std::vector<Eigen::Matrix3Xd> region_vertices_;
  std::vector<Status> preprocess_status_;
  std::vector<RenderMaps> rest_maps_;
  SupportMaps rest_support_;
  std::array<int, kNumLimbs> limb_retry_wait_{};
  int turn_retry_wait_ = 0;
  int poor_fit_wait_ = 0;
  // The heading check's rival hypothesis: its last solved state and the effective ratios summed
  // over the frames it was solved, the tracked body's beside.
  struct HeadingRival {
    bool active = false;
    Eigen::VectorXd state;
    int frames = 0;
    double ratio_sum = 0.0;
    int tracked_frames = 0;
    double tracked_ratio_sum = 0.0;
  };
  HeadingRival rival_;
  std::vector<RenderMaps> rival_maps_;
  // Solves the rival on this frame's observations; true when the tracker should switch to it
  // (its solved state is then in rival_.state).
  Status CheckHeadingRival(double time, int stride, TrackerFrameResult* result, bool* switch_to);
  PolynomialPredictor predictor_;
  FailureDetector detector_;
  EnergyContext context_;
  double last_time_ = 0.0;
};

}  // namespace mocap
