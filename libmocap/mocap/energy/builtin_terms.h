#pragma once

// The built-in energy terms and their registration (docs/energy.md). The silhouette (coherent
// point drift) and RGB (KLT features) terms of the paper register the same way when they come.

#include <vector>

#include "mocap/core/status.h"
#include "mocap/energy/depth_term.h"
#include "mocap/energy/extra_term.h"
#include "mocap/energy/prior_terms.h"
#include "mocap/energy/rgb_term.h"
#include "mocap/energy/silhouette_term.h"
#include "mocap/energy/term.h"

namespace mocap {

// Options of every built-in term; TrackerOptions holds one of these next to its TermConfig list.
struct BuiltinTermOptions {
  DepthTermOptions depth;
  ExtraTermOptions extra;
  TemporalTermOptions temporal;
  CameraPriorTermOptions camera_prior;
  RgbTermOptions rgb;
  SilhouetteTermOptions silhouette;

  Status Validate() const;
};

// Registers "depth", "extra", "previous", "temporal", "camera_prior", "rgb" and "silhouette"
// with these options.
// Errors: invalid options, a name already taken.
Status RegisterBuiltinTerms(const BuiltinTermOptions& options, TermRegistry* registry);

// The paper's term weights (Sensors 2015, 15(9) 24297) read in our units (docs/energy.md):
// depth 1, extra 0.08, previous 12.33, temporal 11.5, and the camera prior at 1. "silhouette"
// (paper 100) and "rgb" (paper 0.05) are registered but not in the defaults.
std::vector<TermConfig> DefaultTermConfigs();

}  // namespace mocap
