#pragma once

// Lost limbs (docs/tracking.md, "Lost limbs"): the whole-body effective ratio stays high while one
// forearm hangs in the air beside the person, so every part is also checked on its own, against
// free-space evidence (Ganapathi et al., ECCV 2012): where a camera sees through the place a part
// is rendered at (the observed surface lies farther away), the part is not there. A lost arm or
// leg is then searched for alone, the rest of the body held (LimbSearch), instead of restarting
// the whole body.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"
#include "mocap/energy/term.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/render/renderer.h"

namespace mocap {

// Pixels of one rendered part in one camera (scaled by stride^2, like RegionCounts).
struct PartEvidence {
  int64_t rendered = 0;
  int64_t supported = 0;  // the observed person within the tolerance of the rendered depth
  // Supported pixels the rest of the body would not explain without the part's limb (with a
  // rest mask; else = supported): what a limb lying on the torso takes from the torso is no
  // evidence for the limb.
  int64_t exclusive = 0;
  int64_t free = 0;  // the observed surface farther than rendered + tolerance: seen through
  // Observed nearer than rendered (an occluder) and no observed depth are neither: unobserved.
};
using PartCounts = std::array<PartEvidence, kNumParts>;

// Counts every rendered pixel of the maps (rendered at `stride`) by its part label. `rest`
// (optional, the camera's size): non-zero where the rest of the body explains the pixel (see
// RestExplained); a supported pixel there is not exclusive.
void CountPartEvidence(const PreprocessedFrame& observation, const RenderMaps& maps,
                       double depth_tolerance_m, int stride, PartCounts* counts,
                       const LabelImage* rest = nullptr);

// Where a render of the body without one limb (its vertices collapsed onto the limb's root
// joint) explains the observed person: the rest-of-body mask of CountPartEvidence and of the limb
// score.
void RestExplained(const PreprocessedFrame& observation, const RenderMaps& rest_maps,
                   double depth_tolerance_m, int stride, LabelImage* rest);

enum class Limb { kLeftArm, kRightArm, kLeftLeg, kRightLeg };
constexpr int kNumLimbs = 4;
const char* LimbName(Limb limb);  // "left_arm", ...
// The parts of a limb from its root (upper arm / thigh) out, and its DoF indices (contiguous:
// shoulder or hip, elbow or knee, wrist or ankle).
std::array<Part, 3> LimbParts(Limb limb);
void LimbDofs(Limb limb, int* first, int* count);
// The other side's limb of the same kind (left arm <-> right arm, left leg <-> right leg).
Limb PartnerLimb(Limb limb);
// Sets `limb`'s DoFs in *pose to its partner's, mirrored across the body's sagittal plane:
// flexions and abductions as they are (skeleton.h mirrors their axes, so a positive value swings
// either limb forward or outward), twists negated; then clamps them to the limb's limits. A lost
// limb often mirrors its partner: hands held together, both arms up, legs side by side.
void MirrorPartnerLimb(const Skeleton& skeleton, Limb limb, BodyPose* pose);
// Turns `limb`'s end (hand or foot) over about its middle segment: the middle joint's twist and
// the end joint's flexion negated, then clamped to the limits. Seen edge-on, a hand fits the
// observed forearm as well with the forearm twisted either way and the wrist bent to match, and
// the solver stays with the wrong one (the fingers pointing up, seen through, where the observed
// hand lies flat).
void FlipLimbEnd(const Skeleton& skeleton, Limb limb, BodyPose* pose);

struct LimbCheckOptions {
  bool enabled = true;
  // A limb is lost when its two distal parts (forearm and hand, shank and foot), summed over
  // the cameras, are rendered on at least min_rendered_pixels (at 640 x 480) and more than
  // max_free_fraction of them are seen through.
  double max_free_fraction = 0.5;
  int64_t min_rendered_pixels = 200;

  Status Validate() const;
};

// The limbs lost by the rule above, from every camera's counts.
std::vector<Limb> LostLimbs(const std::vector<PartCounts>& cameras, const LimbCheckOptions& options,
                            int image_width);

// How sure the fit is of each evaluation joint, in [0, 1] (joints.csv's confidence column,
// docs/tracking.md "Joint confidence"): per part, over the cameras, its supported pixels less
// those seen through, over its rendered pixels, with a prior of 0.5 worth `prior_pixels` (at
// 640 x 480) so that a part no camera sees is neither sure nor lost; a joint takes the lower of
// its site's part and that part's parent (the two parts the joint connects); all of a frame's
// joints are scaled by how well the whole fit explains the views, min(1, frame_ratio /
// good_ratio) with frame_ratio the mean effective ratio over the cameras (a good fit under
// Kinect v1 noise reaches about 0.9, docs/results.md). `site_parts[j]` is joint j's site part.
void JointConfidence(const std::vector<PartCounts>& cameras, const std::vector<Part>& site_parts,
                     int image_width, double frame_ratio, std::vector<double>* confidence,
                     double prior_pixels = 400.0, double good_ratio = 0.9);

// Area (m^2, at the observed depth) of the observed person the model does not explain (no
// rendered pixel, or the observed surface nearer than rendered by more than the tolerance)
// within reach of each limb's root joint: where a lost arm or leg may be. Pixels next to the
// rendered silhouette (within 2 px at 640 wide) are left out: the outline's noise.
struct UnexplainedNearLimbs {
  std::array<double, kNumLimbs> area_m2{};
};
void CountUnexplainedNearLimbs(const CameraData& camera, const RenderMaps& maps,
                               double depth_tolerance_m, int stride,
                               const std::array<Eigen::Vector3d, kNumLimbs>& roots,
                               const std::array<double, kNumLimbs>& reach_m,
                               UnexplainedNearLimbs* out);

// A grid of poses of one limb: per grid DoF (the root joint's flexion, abduction and twist, the
// middle joint's flexion; the limb's other DoFs keep their values) `samples` values spread over
// +-half_width around the current value (radians, clamped to the limits), or over the DoF's whole
// range where half_width is 0.
struct LimbGrid {
  std::array<int, 4> samples = {1, 1, 1, 1};
  std::array<double, 4> half_width = {0.0, 0.0, 0.0, 0.0};
  // Then, refine_passes times, around each of the refine_seeds best distinct poses so far, three
  // samples per DoF at half the previous spacing. With refinement the grid and every pass but
  // the last are scored coarsely (LimbSearch::Score), the last finely.
  int refine_passes = 0;
  int refine_seeds = 4;
};

struct LimbSearchOptions {
  bool enabled = true;
  // The search's grids: around the tracked pose (a forearm folded the wrong way, an arm a
  // little off) and over the limits (a limb lost entirely); each is scored in about a
  // millisecond.
  LimbGrid local = {{5, 3, 3, 5}, {0.8, 0.4, 0.6, 0.0}};
  // Coarse-to-fine refinement of the global grid (refine_passes 2) finds an arm the grid's
  // cells miss (tracker_test FindsALostArmAlone) but was not better on the hard clips we measured
  // (docs/tracking.md, "Lost limbs"), so it is off by default.
  LimbGrid global = {{6, 4, 3, 4}, {0.0, 0.0, 0.0, 0.0}, 0, 4};
  // A limb is searched for when it is lost (LostLimbs), weakly held (below), or when this much
  // of the observed person within its reach is unexplained (CountUnexplainedNearLimbs; about a
  // hand's area).
  double trigger_unexplained_m2 = 0.012;
  // Model points per part for the score.
  int points_per_part = 60;
  // Of the best-scored poses this many (distinct) of the local grid and of the global grid are
  // solved with the full energy, and the best kept when better than the tracked state.
  int local_candidates = 2;
  int global_candidates = 1;
  // The partner limb's pose mirrored (MirrorPartnerLimb) is solved as one more candidate, with
  // mirror_iterations solver iterations (it starts from the partner's pose, which can be far
  // from this limb's), and the mirror_local_candidates best poses of the local grid around its
  // solution are solved too.
  bool mirror_candidate = true;
  int mirror_iterations = 12;
  int mirror_local_candidates = 1;
  // The tracked limb with its end turned over (FlipLimbEnd) is solved as one more candidate. Off:
  // on the robustness bench it found the hands of the true bodies (lost-limb frames 2.9 -> 2.0 %)
  // but not of the scanned ones, and it took a wrong hand on a gentle clip (swing, --init auto:
  // 2.5 -> 6.1 mm); docs/tracking.md, "A hand turned over".
  bool end_flip_candidate = false;
  // A limb is also searched for when it is weakly held: less than weak_support of its distal
  // parts' pixels supported and more than weak_free seen through.
  double weak_support = 0.4;
  double weak_free = 0.2;
  // A solved candidate replaces the tracked limb when its distal parts are not lost and the
  // limb's gain (its exclusively supported share up plus its free share down, all its parts) is
  // at least min_gain with the mean effective ratio at most max_ratio_loss lower, or at least
  // min_gain_with_ratio with the ratio up by min_ratio_gain, or at least 0 (the limb's own
  // evidence no worse) with the ratio up by large_ratio_gain (LimbCandidateIsBetter). Of those,
  // the one that explains the views best (the highest mean effective ratio) is kept.
  // max_ratio_loss was 0.01 while the largest gain was kept; with the ratio choosing, 0. The
  // last rule takes a limb that moves to explain a tenth more of the views, which the limb's own
  // shares undersell when the partner limb is lost on the same observed hands (the robustness
  // bench's figures in docs/tracking.md, "Lost limbs"); infinity turns it off.
  double min_gain = 0.25;
  double max_ratio_loss = 0.0;
  double min_gain_with_ratio = 0.1;
  double min_ratio_gain = 0.02;
  double large_ratio_gain = 0.1;
  // Solver iterations per candidate.
  int iterations = 6;
  // The coarse score's window (metres at the observed depth, about a limb's miss at the global
  // grid's spacing) and depth tolerance.
  double coarse_radius_m = 0.15;
  double coarse_tolerance_m = 0.2;
  // After a search found nothing better, the limb is searched again only this many frames later.
  int retry_frames = 5;

  Status Validate() const;
};

// A limb's evidence at one state, for LimbCandidateIsBetter: the mean effective ratio over the
// cameras, and the limb's exclusive and free shares (all its parts) and free share of its distal
// parts (LimbEvidence).
struct LimbFit {
  double ratio = 0.0;
  double exclusive = 0.0;
  double free = 0.0;
  double distal_free = 0.0;
};

// Whether a solved candidate for a limb is better than the tracked limb, by the rules of
// LimbSearchOptions (min_gain ... large_ratio_gain); a candidate whose distal parts are seen
// through on max_free_fraction or more (LimbCheckOptions) is never better.
bool LimbCandidateIsBetter(const LimbSearchOptions& options, double max_free_fraction,
                           const LimbFit& tracked, const LimbFit& candidate);

// Per camera where the rest of the body explains the observed person (RestExplained), at the
// check's stride; and, for the coarse search, the depth of the observed person the rest does not
// explain spread over a window around it (NearUnexplainedDepth).
struct SupportMaps {
  std::vector<LabelImage> rest;
  std::vector<FloatImage> near_depth;
  int stride = 1;
};

// For every pixel (at `stride`), the largest observed depth of the person not explained by the
// rest of the body (`rest`) within `radius` pixels (a square window), 0 where there is none. A
// limb pose that misses the observed limb by a few centimetres still lands near it here.
void NearUnexplainedDepth(const PreprocessedFrame& observation, const LabelImage& rest, int stride,
                          int radius, FloatImage* near_depth, FloatImage* scratch);

// Scores poses of one limb against the observations without rendering: points of the limb's
// parts (rigidly posed) projected into every camera count +1 where the observed person is at
// their depth and the rest of the body does not explain it (SupportMaps), and -1 where the
// camera sees through them. So a forearm folded over the chest earns nothing for the chest, and
// the observed hand it should be holding earns a pose that reaches it.
class LimbSearch {
 public:
  LimbSearch(const BodyModel& body, LimbSearchOptions options);

  const LimbSearchOptions& options() const { return options_; }

  // The score of `state` for `limb` with the context's cameras and observations. Coarse: a
  // point earns where the person the rest does not explain is near its pixel (the near_depth
  // of SupportMaps) within coarse_tolerance_m in depth, and loses only where it is seen through
  // far from it; so the score rises smoothly as a pose nears the limb.
  double Score(const EnergyContext& context, const SupportMaps& support, Limb limb,
               const Eigen::VectorXd& state, bool coarse = false);
  // Appends the best-scored poses of `grid` from `state` (the rest of the state kept) to
  // *candidates, best first, at most `count` of them, each at least 0.3 rad from every pose
  // already there in some grid DoF; *best_score (optional) gets the best grid score.
  void Candidates(const EnergyContext& context, const SupportMaps& support, Limb limb,
                  const Eigen::VectorXd& state, const LimbGrid& grid, int count,
                  std::vector<Eigen::VectorXd>* candidates, double* best_score = nullptr);
  // The most a pose of `limb` can score: its points times the cameras.
  double MaxScore(Limb limb, int num_cameras) const;

 private:
  const BodyModel& body_;
  LimbSearchOptions options_;
  std::array<std::vector<Eigen::Vector3d>, kNumParts> points_;  // rest positions per part
  PosedSkeleton posed_;
  std::vector<std::pair<double, int>> ranked_;
  std::vector<Eigen::VectorXd> grid_;
};

}  // namespace mocap
