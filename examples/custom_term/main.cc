// A term of one's own in the tracker (docs/energy.md, "Terms of your own"): a marker prior that
// pulls one joint of the body towards a marker position per frame (e.g. from an optical marker or
// another tracker). It is registered with the tracker's term registry, checked against central
// differences with CheckTermJacobian, and the sequence is tracked without and with it.
//
//   custom_term SEQ MARKERS.csv JOINT [OFFSET_M]
// MARKERS.csv has the form of joints.csv (frame,time,joint,x,y,z); JOINT's rows are the markers,
// moved by OFFSET_M along world x (a marker on the skin beside the joint centre).
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "mocap/body/body_io.h"
#include "mocap/energy/term.h"
#include "mocap/energy/term_check.h"
#include "mocap/io/motion_csv.h"
#include "mocap/sensor/frame_source.h"
#include "mocap/tracking/sequence_tracker.h"

namespace {

using mocap::EnergyContext;
using mocap::NormalEquations;

// r = (joint(q) - marker(t)) / sigma, three residuals, at the marker of the frame nearest in time.
class MarkerTerm : public mocap::Term {
 public:
  MarkerTerm(double weight, const mocap::JointTrack* markers, int marker_joint, int site,
             double sigma_m)
      : Term("marker", weight),
        markers_(markers),
        marker_joint_(marker_joint),
        site_(site),
        sigma_(sigma_m) {}

  mocap::Status BeginFrame(const EnergyContext& context) override {
    active_ = false;
    for (int k = 0; k < markers_->num_frames(); ++k) {
      if (std::abs(markers_->times[k] - context.time) < 0.5 / 30) {
        marker_ = markers_->positions[k][marker_joint_];
        active_ = true;
      }
    }
    return mocap::Status::Ok();
  }

  void Accumulate(const EnergyContext& context, NormalEquations* system) override {
    if (!active_) return;
    const mocap::Site& site = context.body->skeleton.sites()[site_];
    const Eigen::Vector3d joint = context.posed.SitePosition(site);
    mocap::PointJacobian jacobian;
    context.posed.Jacobian(site.part, joint, &jacobian);
    const std::vector<int>& dofs = context.posed.DofsMoving(site.part);
    row_.resize(dofs.size());  // allocates on the first call only
    for (int axis = 0; axis < 3; ++axis) {
      for (size_t k = 0; k < dofs.size(); ++k) row_[k] = jacobian(axis, dofs[k]) / sigma_;
      system->AddResidual((joint(axis) - marker_(axis)) / sigma_, weight(), dofs.data(),
                          row_.data(), static_cast<int>(dofs.size()));
    }
  }

 private:
  const mocap::JointTrack* markers_;
  int marker_joint_, site_;
  double sigma_;
  bool active_ = false;
  std::vector<double> row_;
  Eigen::Vector3d marker_ = Eigen::Vector3d::Zero();
};

// Mean distance (mm) of the tracked joint from its markers.
double MeanDistanceMm(const mocap::JointTrack& tracked, int joint, const mocap::JointTrack& markers,
                      int marker_joint) {
  double sum = 0.0;
  int count = 0;
  for (int k = 0; k < tracked.num_frames(); ++k) {
    const int row = markers.FindFrame(tracked.frames[k]);
    if (row < 0) continue;
    sum += (tracked.positions[k][joint] - markers.positions[row][marker_joint]).norm();
    ++count;
  }
  return count > 0 ? 1000.0 * sum / count : NAN;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::cerr << "usage: custom_term SEQ MARKERS.csv JOINT [OFFSET_M]\n";
    return 2;
  }
  const double offset_m = argc == 5 ? std::atof(argv[4]) : 0.0;
  const std::string joint_name = argv[3];
  mocap::JointTrack markers;
  mocap::BodyModel body;
  mocap::Status status = mocap::ReadJointsCsv(argv[2], &markers);
  if (status.ok()) status = mocap::LoadBody("builtin:default", "", &body);
  const int marker_joint = markers.JointIndex(joint_name);
  const int site = body.skeleton.SiteIndex(joint_name);
  const int joint = mocap::EvaluationJointIndex(joint_name);
  if (status.ok() && (marker_joint < 0 || site < 0 || joint < 0)) {
    status = mocap::Status::Error(joint_name + ": not a joint of the markers and the body");
  }
  if (!status.ok()) {
    std::cerr << "custom_term: " << status.message() << "\n";
    return 1;
  }
  for (auto& frame : markers.positions) frame[marker_joint].x() += offset_m;

  // The term's Jacobian against central differences at a pose off the rest pose.
  MarkerTerm check_term(1.0, &markers, marker_joint, site, 0.01);
  EnergyContext context;
  context.body = &body;
  context.layout.num_cameras = 1;
  context.cameras.resize(1);
  context.time = markers.times[0];
  Eigen::VectorXd state = Eigen::VectorXd::Zero(context.layout.size());
  state.head<mocap::kNumBodyDofs>() = body.skeleton.RestPose();
  state[1] = 1.0;
  state.segment<3>(6) = Eigen::Vector3d(0.1, -0.2, 0.15);
  context.SetState(state);
  status = check_term.BeginFrame(context);
  mocap::TermCheckReport report;
  if (status.ok()) status = mocap::CheckTermJacobian(&check_term, &context, {}, &report);
  if (!status.ok()) {
    std::cerr << "custom_term: " << status.message() << "\n";
    return 1;
  }
  std::cout << "marker term Jacobian: " << report.ToString() << "\n";

  double distance_mm[2] = {0.0, 0.0};
  for (int with_term = 0; with_term < 2; ++with_term) {
    mocap::SequenceFrameSource source;
    status = source.Open(argv[1]);
    mocap::SequenceTrackerOptions options;
    if (with_term) {
      options.tracker.register_terms = [&](mocap::TermRegistry* registry) {
        return registry->Register("marker", [&](const mocap::TermConfig& config) {
          return std::make_unique<MarkerTerm>(config.weight, &markers, marker_joint, site, 0.01);
        });
      };
      options.tracker.terms.push_back({"marker", 1.0});
    }
    mocap::SequenceTrackingResult result;
    if (status.ok()) status = mocap::TrackSequence(&source, body, options, nullptr, &result);
    if (!status.ok()) {
      std::cerr << "custom_term: " << status.message() << "\n";
      return 1;
    }
    distance_mm[with_term] = MeanDistanceMm(result.joints, joint, markers, marker_joint);
  }
  std::cout << joint_name << " to its markers: " << distance_mm[0] << " mm without the term, "
            << distance_mm[1] << " mm with it\n";
  return 0;
}
