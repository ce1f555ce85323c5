#pragma once

// Part-centre proposals from labelled depth images (DESIGN.md §1.5; docs/detection.md, "Part
// proposals and skeleton fit"): the labelled pixels of every camera are back-projected into the
// world, pushed into the body along their camera's ray by a per-part depth offset, fused over the
// cameras and reduced to one point per part by weighted mean shift (Shotton et al. 2011, §4).
//
// What a proposal predicts: the CENTRE of its part, i.e. the area-weighted centroid of the part's
// rest surface (RestPartCentres) carried by the part's rigid motion. Our parts are bone segments
// (upper arm, forearm, ...), so the densest surface region of a part lies around the middle of the
// bone, not at a joint; a part's own joint centre (shoulder for the upper arm) sits at its end and
// could only be reached from the mode by an offset that depends on the limb's unknown direction.
// The skeleton fit (pose_initialiser.h) matches the posed part centres to these proposals and the
// 15 evaluation joints then follow from the fitted pose.

#include <array>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mocap/body/body_model.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/camera.h"
#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/detection/part_forest.h"

namespace mocap {

// A point per part (index PartIndex): rest centres (rest coordinates of the part) or world ones.
using PartCentres = std::array<Eigen::Vector3d, kNumParts>;

// Area-weighted centroid of the rest surface of every part (each vertex weighs a third of the area
// of its triangles, counted for its label); a part without vertices gets its joint centre.
PartCentres RestPartCentres(const BodyModel& body);
// The rest centres placed at a pose: world_from_rest(part) * rest_centres[part].
PartCentres PosedPartCentres(const Skeleton& skeleton, const PartCentres& rest_centres,
                             const BodyPose& pose);

// One camera's labelled depth. Non-owning: the pointees must outlive the call.
struct LabelledView {
  const Camera* camera = nullptr;
  const FloatImage* depth = nullptr;   // metres along the optical axis, 0 = none
  const LabelImage* labels = nullptr;  // PartIndex per pixel, kNoPart elsewhere (classifier output)
  // Optional per-pixel distributions (PartClassifier::ClassifyPixels), read at labelled pixels
  // only; a point then weighs its part's probability (see soft_assignment). Null: every labelled
  // pixel is a point of its label's part with confidence 1.
  const PartProbabilityImage* probabilities = nullptr;
};

struct JointProposalOptions {
  // Use only pixels whose x and y are multiples of the stride (the classifier's stride).
  int stride = 2;
  // Gaussian kernel bandwidth (standard deviation, metres) of the mean shift, per part. Long parts
  // get wide kernels: along a limb the density is nearly flat, and a narrow kernel's mode can
  // settle anywhere along the bone instead of at its middle.
  std::array<double, kNumParts> bandwidth = DefaultBandwidths();
  // How far (metres) each point is pushed into the body along its camera's ray before the mean
  // shift, so that the surface seen by every camera moves towards the part's centre. Defaults
  // learned by LearnDepthOffsets on noise-free renders of the default body (docs/detection.md).
  std::array<double, kNumParts> depth_offset = DefaultDepthOffsets();
  // Mean-shift starts per part: the weighted centroid plus num_seeds - 1 points of the part spread
  // over its list; the converged mode with the highest kernel density wins.
  int num_seeds = 6;
  int max_iterations = 30;
  double convergence = 1e-4;  // metres of mode movement
  // A part with fewer points than this gets confidence 0.
  int min_points = 15;
  // Points whose surface normal (from the neighbouring depths, normal_step pixels away) makes
  // a cosine below this with the ray back to the camera are dropped: grazing or back-facing
  // surfaces, whose depth is the least reliable and whose pixels smear across silhouettes.
  double min_normal_cos = 0.2;
  int normal_step = 2;
  // A neighbour whose depth differs by more than this (metres) is another surface: the normal then
  // uses the other side; with neither side usable along x or y the point is dropped.
  double max_depth_jump = 0.06;
  // With probabilities: a pixel is a point of every part whose probability is at least
  // min_probability, weighted by it (soft_assignment, Shotton et al.), or only of its label's part
  // when its probability is at least min_probability (soft_assignment false).
  bool soft_assignment = true;
  double min_probability = 0.15;
  // Besides the densest mode, keep up to kMaxAlternativeModes other modes of a part (at least
  // 2 bandwidths from every kept mode) whose density is at least this share of the densest: when
  // one camera confuses left and right, a part's points form two clusters and the skeleton fit
  // picks the one its kinematics can reach. 0 = keep every distinct mode, 1 = none.
  double alternative_min_ratio = 0.25;
  // Each part's points are thinned to at most this many (evenly over the list) for the mean
  // shift, which bounds its cost for near, large parts.
  int max_points_per_part = 1500;

  static std::array<double, kNumParts> UniformTable(double value);
  static std::array<double, kNumParts> DefaultBandwidths();
  static std::array<double, kNumParts> DefaultDepthOffsets();
  Status Validate() const;
};

constexpr int kMaxAlternativeModes = 2;

struct JointProposal {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, metres (the pushed-in mode)
  // Kernel-weighted share of the part's point weight at the mode: sum w K(p - mode) / sum w with
  // K(0) = 1, in [0, 1]; 0 when the part has fewer than min_points points.
  double confidence = 0.0;
  int num_points = 0;  // points of the part (all cameras, after the normal test)
  // Weaker distinct modes (see JointProposalOptions::alternative_min_ratio), densest first, with
  // their confidences on the same scale.
  int num_alternatives = 0;
  std::array<Eigen::Vector3d, kMaxAlternativeModes> alternatives;
  std::array<double, kMaxAlternativeModes> alternative_confidence{};
};

struct JointProposals {
  std::array<JointProposal, kNumParts> parts;
  int num_points = 0;  // all points used, over the parts

  const JointProposal& operator[](Part part) const { return parts[PartIndex(part)]; }
};

// Keeps the point buffers between frames (one object per thread).
class JointProposer {
 public:
  // Fails (naming the view) for a null pointer, sizes that differ from the camera's image, an
  // invalid camera or invalid options. Views without labelled pixels are fine.
  Status Propose(const std::vector<LabelledView>& views, const JointProposalOptions& options,
                 JointProposals* proposals);

  // A part's world points from the last Propose, already pushed by its depth offset (for tests
  // and LearnDepthOffsets).
  struct Point {
    Eigen::Vector3f position;
    Eigen::Vector3f ray;  // unit direction from the camera through the point (world)
    float weight;
  };
  const std::vector<Point>& points(Part part) const { return points_[PartIndex(part)]; }

 private:
  Status Gather(const std::vector<LabelledView>& views, const JointProposalOptions& options);
  std::array<std::vector<Point>, kNumParts> points_;
  // Per view: the camera ray (z = 1) of every pixel, rebuilt when the intrinsics change
  // (undistortion is iterative, and every labelled pixel needs five rays).
  std::vector<CameraIntrinsics> ray_intrinsics_;
  std::vector<Image<Eigen::Vector3f>> rays_;
  std::vector<Point> thinned_;
  std::vector<std::pair<float, Eigen::Vector3f>> modes_;  // (density, mode) per seed
};

// JointProposer::Propose with buffers of its own.
Status ProposeJoints(const std::vector<LabelledView>& views, const JointProposalOptions& options,
                     JointProposals* proposals);

// One frame for learning the depth offsets: views labelled with the TRUE parts and the true world
// part centres (PosedPartCentres at the true pose).
struct DepthOffsetSample {
  std::vector<LabelledView> views;
  PartCentres true_centres;
};

// Learns JointProposalOptions::depth_offset: per part, first the weighted mean over all frames and
// points (unpushed, weighted as in Propose) of (true centre - point) . ray, the offset along the
// ray that best moves the seen surface onto the centre; then three rounds that run Propose with
// the offsets and add the mean remaining error of the modes along the part's mean ray. `options`
// gives stride, bandwidths, normal test and weighting (its depth_offset is ignored). Parts never
// seen keep options.depth_offset.
Status LearnDepthOffsets(const std::vector<DepthOffsetSample>& samples,
                         const JointProposalOptions& options,
                         std::array<double, kNumParts>* offsets);

}  // namespace mocap
