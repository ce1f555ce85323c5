#pragma once

#include <string>
#include <vector>

#include "mocap/core/status.h"

namespace mocap {

// The few numbers that shape the generated template body `builtin:default` (DESIGN.md §4).
// The scales are unitless and relative to the default proportions (1.0); after the body has been
// built with them it is scaled uniformly so that it is exactly `height` tall, so a longer
// leg_length makes the legs a larger share of the same height. The ranges are those Validate()
// accepts.
struct BodyShape {
  // Standing height, floor to the top of the head, in metres (1.2 to 2.2).
  double height = 1.75;
  // Distance between the shoulder joints (0.75 to 1.3).
  double shoulder_width = 1.0;
  // Width of the pelvis and the distance between the hip joints (0.75 to 1.35).
  double hip_width = 1.0;
  // Length of the upper arm, forearm and hand (0.8 to 1.2).
  double arm_length = 1.0;
  // Length of the thigh and shank (0.8 to 1.2).
  double leg_length = 1.0;
  // Cross-section of chest, waist and pelvis (0.75 to 1.4).
  double torso_girth = 1.0;
  // Size of the belly bulge in front of the abdomen (0.5 to 2.0; 0.5 is flat).
  double belly = 1.0;
  // Cross-section of the arms (0.7 to 1.4).
  double arm_girth = 1.0;
  // Cross-section of the legs (0.7 to 1.4).
  double leg_girth = 1.0;
  // Size of the head and neck (0.8 to 1.2).
  double head_size = 1.0;

  // Parses "height=1.8,hip_width=1.1": comma-separated key=value pairs applied to the defaults (an
  // empty text gives the defaults). An unknown or repeated key, a value that is not a finite
  // number, or a value out of range gives an error naming the key; *shape is then left unchanged.
  static Status Parse(const std::string& text, BodyShape* shape);

  // Every field as "height=1.75,shoulder_width=1,...", which Parse() reads back exactly.
  std::string ToString() const;

  // Every field finite and within its range; the message names the first field that is not.
  Status Validate() const;
};

// One field of BodyShape: its name (as Parse reads it), the member and its valid range. The one
// table behind Parse, ToString and Validate, for callers that search over the shape
// (docs/shape.md).
struct BodyShapeField {
  const char* name;
  double BodyShape::*member;
  double lower;
  double upper;
};
// All ten, in declaration order.
const std::vector<BodyShapeField>& BodyShapeFields();
// The field of that name, or nullptr.
const BodyShapeField* FindBodyShapeField(const std::string& name);

}  // namespace mocap
