#include "mocap/energy/builtin_terms.h"

#include <memory>

namespace mocap {

Status BuiltinTermOptions::Validate() const {
  MOCAP_RETURN_IF_ERROR(depth.Validate());
  MOCAP_RETURN_IF_ERROR(extra.Validate());
  MOCAP_RETURN_IF_ERROR(temporal.Validate());
  MOCAP_RETURN_IF_ERROR(camera_prior.Validate());
  MOCAP_RETURN_IF_ERROR(rgb.Validate());
  return silhouette.Validate();
}

Status RegisterBuiltinTerms(const BuiltinTermOptions& options, TermRegistry* registry) {
  MOCAP_RETURN_IF_ERROR(options.Validate());
  MOCAP_RETURN_IF_ERROR(registry->Register("depth", [options](const TermConfig& config) {
    return std::make_unique<DepthTerm>(options.depth, config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("extra", [options](const TermConfig& config) {
    return std::make_unique<ExtraTerm>(options.extra, config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("previous", [](const TermConfig& config) {
    return std::make_unique<PreviousTerm>(config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("temporal", [options](const TermConfig& config) {
    return std::make_unique<TemporalTerm>(options.temporal, config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("camera_prior", [options](const TermConfig& config) {
    return std::make_unique<CameraPriorTerm>(options.camera_prior, config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("rgb", [options](const TermConfig& config) {
    return std::make_unique<RgbTerm>(options.rgb, config.weight, config.name);
  }));
  MOCAP_RETURN_IF_ERROR(registry->Register("silhouette", [options](const TermConfig& config) {
    return std::make_unique<SilhouetteTerm>(options.silhouette, config.weight, config.name);
  }));
  return Status::Ok();
}

std::vector<TermConfig> DefaultTermConfigs() {
  return {{"depth", 1.0}, {"extra", 0.08}, {"previous", 12.33}, {"temporal", 11.5},
          {"camera_prior", 1.0}};
}

}  // namespace mocap
