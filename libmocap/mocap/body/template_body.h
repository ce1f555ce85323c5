#pragma once

#include "mocap/body/body_model.h"
#include "mocap/body/body_shape.h"
#include "mocap/core/status.h"

namespace mocap {

struct TemplateBodyOptions {
  // Vertices of the finished mesh (the decimation target; the result is within a few vertices).
  int target_vertices = 12000;
  // Spacing of the marching-tetrahedra grid in metres for a 1.75 m body (scaled with the height);
  // 0 picks it from target_vertices so that decimation starts from about 5x as many vertices.
  double grid_spacing = 0.0;
  // Width in metres (for 1.75 m) of the band over which skinning weights blend across a joint.
  double weight_band = 0.03;
  // Rounds of diffusing the weights over the mesh (each averages a vertex with its neighbours),
  // which widens blends that would otherwise be steep where two parts meet in a crease.
  int weight_smoothing_iterations = 25;
  // Rounds of tangential relaxation (followed by projection back onto the implicit surface)
  // after decimation; they even out the triangles without changing the shape.
  int relax_iterations = 4;
  // Worker threads for the implicit-surface sampling; 0 uses TBB's default.
  int num_threads = 0;
  // Joint centres where a MakeHuman cmu_mb rig would put them in a body of this build
  // (template_joints.h, docs/body_template.md "Joints"); false: where the anatomy's proportions
  // put them (the definition before the offsets, kept for comparisons). The part labels and
  // skinning blends of the torso and hips follow the joints either way.
  bool rig_joints = true;

  // target_vertices in [1000, 100000], the other fields finite and non-negative.
  Status Validate() const;
};

// Builds the generated human template `builtin:default` (DESIGN.md §4) for a shape: a smooth,
// closed, consistently oriented triangle mesh (counter-clockwise seen from outside) in an A-pose,
// in the skeleton frame (+Y up, feet on y = 0, facing +Z, the subject's left is +X, metres),
// exactly shape.height tall, with its skeleton, four-part skinning weights and part labels.
// The surface is the zero set of a smooth union of anatomically placed primitives, extracted by
// marching tetrahedra and decimated with quadrics (docs/body_template.md). Fails only for an
// invalid shape or options.
Status MakeTemplateBody(const BodyShape& shape, const TemplateBodyOptions& options,
                        BodyModel* body);
Status MakeTemplateBody(const BodyShape& shape, BodyModel* body);

}  // namespace mocap
