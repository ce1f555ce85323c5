#pragma once

// Where the generated template puts its joints (docs/body_template.md, "Joints"). The template's
// anatomy places its joint centres by textbook proportions; a MakeHuman cmu_mb rig puts them
// elsewhere inside the same surface (the neck joint ~5 cm higher, the hips ~4 cm further back).
// One definition for every body: the template's joints are moved to where such a rig would
// put them for a body of its build, by offsets learned from MakeHuman subjects
// (bench/joint_samples, bench/joint_regressor.py) and shipped in
// data/joints/template_joint_offsets.csv (compiled in).

#include <array>
#include <string>

#include <Eigen/Core>

#include "mocap/body/body_shape.h"
#include "mocap/body/skeleton.h"
#include "mocap/core/status.h"

namespace mocap {

// Per joint, offset / height = intercept + sum_k coefficient_k (s_k - 1) over the nine shape
// fields other than height (BodyShapeFields() order). Left-side joints and the midline ones are
// stored; right-side joints are the mirror images of the left.
class TemplateJointOffsets {
 public:
  // The shipped table.
  static const TemplateJointOffsets& Builtin();

  // Parses the CSV text (`joint,axis,intercept,<nine fields>` rows, '#' comments, a header).
  // Errors name `source` and the line: an unknown joint or field, a row missing or repeated, a
  // number that is not finite.
  static Status Parse(const std::string& text, const std::string& source,
                      TemplateJointOffsets* offsets);

  // The offset in metres of a part's joint centre (PartIndex; the pelvis entry, the root, is
  // unused: the root is midway between the hips) and of the head centre, for `shape`.
  Eigen::Vector3d JointOffset(Part part, const BodyShape& shape) const;
  Eigen::Vector3d HeadCentreOffset(const BodyShape& shape) const;

  // Moves rest joint centres (indexed by PartIndex) and the head centre of a template of
  // `shape` by the offsets; the root is then put midway between the hips.
  void Apply(const BodyShape& shape, std::array<Eigen::Vector3d, kNumParts>* joints,
             Eigen::Vector3d* head_centre) const;

 private:
  // Rows: kNumParts entries by PartIndex (left and midline parts filled), then the head centre.
  // Columns: intercept, then the nine fields.
  using Model = Eigen::Matrix<double, 3, 10>;
  Eigen::Vector3d Evaluate(const Model& model, const BodyShape& shape) const;
  std::array<Model, kNumParts + 1> models_{};
};

}  // namespace mocap
