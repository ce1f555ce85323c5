#include "mocap/body/template_body.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include <glog/logging.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include "mocap/body/mesh_check.h"
#include "mocap/body/mesh_tools.h"
#include "mocap/body/template_joints.h"
#include "mocap/core/limits.h"

namespace mocap {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kReferenceHeight = 1.75;  // the primitives are laid out for this height
// Marching-tetrahedra spacing for 12000 vertices at the reference height: about 62 000 vertices
// before decimation. Finer grids give the same surface (every vertex is projected onto the
// implicit surface in the end) and cost time.
constexpr double kDefaultGridSpacing = 0.011;
// Weight of the squared edge length (per m^2) in the collapse cost, against the quadric error
// (squared distance per unit area): a little keeps triangles even where the surface is flat.
constexpr double kLengthWeight = 0.01;

// ---------------------------------------------------------------------------------------------
// Signed distance primitives (negative inside). The ellipsoid is the usual first-order
// approximation; the others are exact before flattening.

double SmoothMin(double a, double b, double k) {
  if (k <= 0.0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

double SmoothMax(double a, double b, double k) { return -SmoothMin(-a, -b, k); }

enum class PrimitiveType { kEllipsoid, kRoundCone, kRoundBox };

struct Primitive {
  PrimitiveType type = PrimitiveType::kEllipsoid;
  Vector3d centre = Vector3d::Zero();     // ellipsoid / box centre, start of a round cone
  Matrix3d frame = Matrix3d::Identity();  // columns: local axes; a round cone runs along x
  Vector3d size = Vector3d::Ones();       // ellipsoid radii or box half extents (local axes)
  double length = 0.0;                    // round cone: length along local x
  double r0 = 0.0, r1 = 0.0;              // round cone: radii at the start and the end
  double rounding = 0.0;                  // round box: corner radius added to the extents
  double flatten = 1.0;                   // round cone: cross-section scale along local z
  double blend = 0.0;                     // smooth-union radius with the part's earlier primitives
  bool subtract = false;  // carve this primitive out (smoothly) instead of adding it

  double Evaluate(const Vector3d& p) const {
    Vector3d q = frame.transpose() * (p - centre);
    switch (type) {
      case PrimitiveType::kEllipsoid: {
        const double k0 = q.cwiseQuotient(size).norm();
        const double k1 = q.cwiseQuotient(size.cwiseProduct(size)).norm();
        if (k1 < 1e-12) return -size.minCoeff();
        return k0 * (k0 - 1.0) / k1;
      }
      case PrimitiveType::kRoundCone: {
        q.z() /= flatten;
        const double b = (r0 - r1) / length;
        const double a = std::sqrt(1.0 - b * b);
        const double radial = std::hypot(q.y(), q.z());
        const double along = q.x();
        const double k = -b * radial + a * along;
        double d;
        if (k < 0.0) {
          d = std::hypot(radial, along) - r0;
        } else if (k > a * length) {
          d = std::hypot(radial, along - length) - r1;
        } else {
          d = a * radial + b * along - r0;
        }
        // Flattening stretches space by 1/flatten; scaling back keeps the value a lower bound.
        return d * flatten;
      }
      case PrimitiveType::kRoundBox: {
        const Vector3d excess = q.cwiseAbs() - size;
        return excess.cwiseMax(0.0).norm() + std::min(excess.maxCoeff(), 0.0) - rounding;
      }
    }
    return 0.0;
  }

  // An axis-aligned box containing the primitive.
  Eigen::AlignedBox3d Bounds() const {
    Eigen::AlignedBox3d box;
    switch (type) {
      case PrimitiveType::kEllipsoid: {
        const Vector3d extent = frame.cwiseAbs() * size;
        box.extend(centre - extent);
        box.extend(centre + extent);
        break;
      }
      case PrimitiveType::kRoundCone: {
        const double r = std::max(r0, r1);
        const Vector3d end = centre + length * frame.col(0);
        box.extend(centre - Vector3d::Constant(r));
        box.extend(centre + Vector3d::Constant(r));
        box.extend(end - Vector3d::Constant(r));
        box.extend(end + Vector3d::Constant(r));
        break;
      }
      case PrimitiveType::kRoundBox: {
        const Vector3d extent = frame.cwiseAbs() * (size + Vector3d::Constant(rounding));
        box.extend(centre - extent);
        box.extend(centre + extent);
        break;
      }
    }
    return box;
  }

  void Scale(double s) {
    centre *= s;
    size *= s;
    length *= s;
    r0 *= s;
    r1 *= s;
    rounding *= s;
    blend *= s;
  }

  // Reflection across x = 0 (the subject's left to right). A reflected frame is left-handed,
  // which the evaluation does not mind.
  void Mirror() {
    centre.x() = -centre.x();
    frame.row(0) = -frame.row(0);
  }
};

// An orthonormal frame whose first column is `along` and whose second is as close to `hint` as
// possible.
Matrix3d FrameAlong(const Vector3d& along, const Vector3d& hint) {
  Matrix3d frame;
  const Vector3d x = along.normalized();
  Vector3d y = hint - x * x.dot(hint);
  if (y.norm() < 1e-9) y = x.unitOrthogonal();
  y.normalize();
  frame.col(0) = x;
  frame.col(1) = y;
  frame.col(2) = x.cross(y);
  return frame;
}

Primitive Ellipsoid(const Vector3d& centre, const Vector3d& radii, double blend = 0.0) {
  Primitive p;
  p.type = PrimitiveType::kEllipsoid;
  p.centre = centre;
  p.size = radii;
  p.blend = blend;
  return p;
}

// Radii along `along`, along the direction nearest `hint`, and along their cross product.
Primitive OrientedEllipsoid(const Vector3d& centre, const Vector3d& along, const Vector3d& hint,
                            const Vector3d& radii, double blend = 0.0) {
  Primitive p = Ellipsoid(centre, radii, blend);
  p.frame = FrameAlong(along, hint);
  return p;
}

// A tapered capsule from a (radius ra) to b (radius rb); with flatten < 1 its cross-section is
// scaled by flatten along the direction nearest `flat_hint` (perpendicular to the axis).
Primitive RoundCone(const Vector3d& a, const Vector3d& b, double ra, double rb, double blend = 0.0,
                    double flatten = 1.0, const Vector3d& flat_hint = Vector3d::UnitY()) {
  Primitive p;
  p.type = PrimitiveType::kRoundCone;
  p.centre = a;
  p.length = (b - a).norm();
  CHECK_GT(p.length, std::abs(ra - rb));
  // Local z is the flattened direction, so local y is the one perpendicular to the hint.
  const Matrix3d f = FrameAlong(b - a, flat_hint);
  p.frame.col(0) = f.col(0);
  p.frame.col(1) = f.col(2);
  p.frame.col(2) = f.col(1);
  p.r0 = ra;
  p.r1 = rb;
  p.flatten = flatten;
  p.blend = blend;
  return p;
}

// A box with rounded edges: half extents along (along, hint', cross) plus the rounding radius.
Primitive RoundBox(const Vector3d& centre, const Vector3d& along, const Vector3d& hint,
                   const Vector3d& half_extents, double rounding, double blend = 0.0) {
  Primitive p;
  p.type = PrimitiveType::kRoundBox;
  p.centre = centre;
  p.frame = FrameAlong(along, hint);
  p.size = half_extents;
  p.rounding = rounding;
  p.blend = blend;
  return p;
}

// One rigid part's shape: the smooth union of its primitives (minus the carved ones).
struct PartShape {
  std::vector<Primitive> primitives;
  bool floor_cut = false;   // feet: intersect with y >= 0 so the soles are flat on the floor
  double join_blend = 0.0;  // smooth-union radius with the parts before it (tree order)
  Eigen::AlignedBox3d bounds;

  double Evaluate(const Vector3d& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (const Primitive& primitive : primitives) {
      const double e = primitive.Evaluate(p);
      if (primitive.subtract) {
        d = SmoothMax(d, -e, primitive.blend);
      } else {
        d = std::isinf(d) ? e : SmoothMin(d, e, primitive.blend);
      }
    }
    if (floor_cut) d = std::max(d, -p.y());
    return d;
  }

  void ComputeBounds() {
    bounds.setEmpty();
    double grow = join_blend;
    for (const Primitive& primitive : primitives) {
      if (!primitive.subtract) bounds.extend(primitive.Bounds());
      grow = std::max(grow, primitive.blend);
    }
    // A smooth union adds at most blend / 4 of material outside its operands.
    bounds.min() -= Vector3d::Constant(grow);
    bounds.max() += Vector3d::Constant(grow);
  }
};

double BoxDistance(const Eigen::AlignedBox3d& box, const Vector3d& p) {
  return (box.min() - p).cwiseMax(p - box.max()).cwiseMax(0.0).norm();
}

// The parts whose joint planes the labels follow (BodySdf::rig_joints).
constexpr Part kPlaneParts[] = {Part::kLeftForearm, Part::kLeftHand,     Part::kLeftShank,
                                Part::kLeftFoot,    Part::kRightForearm, Part::kRightHand,
                                Part::kRightShank,  Part::kRightFoot};

// The whole body: parts united in tree order, each with its own blend radius.
class BodySdf {
 public:
  std::array<PartShape, kNumParts> parts;
  double cull_margin = 0.06;       // parts farther than this (box distance) are not evaluated
  double waist_height = 0.0;       // of the waist joint: the pelvis / abdomen label boundary
  double upper_back_height = 0.0;  // of the upper-back joint: the abdomen / chest boundary
  double hip_height = 0.0;         // of the hip joints: thigh labels end above it
  // With the rig's joints (TemplateBodyOptions::rig_joints), which move the elbows, wrists, knees
  // and ankles off the seams of the limb primitives: per child part, the plane through its joint
  // normal to the parent's bone; its label is held back on the parent's side, the parent's
  // beyond it, so that the blend is at the joint again. The thighs also blend wider (below).
  bool rig_joints = false;
  std::array<Vector3d, kNumParts> plane_points{};
  std::array<Vector3d, kNumParts> plane_normals{};  // unit, from the parent's side to the child's

  double Evaluate(const Vector3d& p) const {
    double d = PartValue(0, p);
    for (int i = 1; i < kNumParts; ++i) d = SmoothMin(d, PartValue(i, p), parts[i].join_blend);
    return d;
  }

  // Exact part values near the part; a lower bound (the distance to its box) far from it, which
  // changes nothing near the surface because the margin exceeds every blend radius.
  double PartValue(int part, const Vector3d& p) const {
    const double box = BoxDistance(parts[part].bounds, p);
    return box > cull_margin ? box : parts[part].Evaluate(p);
  }

  // What the part labels and skinning weights are made from: each limb's and the head's own
  // field; for the three torso parts the field of the whole torso plus the height outside the
  // part's slab between the spine joints, so that the torso is cut at the joints and blends
  // across them over twice the weight band.
  void LabelDistances(const Vector3d& p, std::array<double, kNumParts>* d) const {
    for (int i = 0; i < kNumParts; ++i) (*d)[i] = PartValue(i, p);
    const int pelvis = PartIndex(Part::kPelvis), abdomen = PartIndex(Part::kAbdomen),
              chest = PartIndex(Part::kChest);
    double torso = SmoothMin((*d)[pelvis], (*d)[abdomen], parts[abdomen].join_blend);
    torso = SmoothMin(torso, (*d)[chest], parts[chest].join_blend);
    const double y = p.y();
    (*d)[pelvis] = torso + 0.5 * std::max(0.0, y - waist_height);
    (*d)[abdomen] =
        torso + 0.5 * (std::max(0.0, waist_height - y) + std::max(0.0, y - upper_back_height));
    (*d)[chest] = torso + 0.5 * std::max(0.0, upper_back_height - y);
    // The side of the hip above the hip joints moves with the pelvis, not with the thigh.
    for (const Part thigh : {Part::kLeftThigh, Part::kRightThigh}) {
      (*d)[PartIndex(thigh)] += 0.5 * std::max(0.0, y - hip_height);
    }
    if (rig_joints) {
      for (const Part child : kPlaneParts) {
        const int c = PartIndex(child);
        Part parent = child;
        ParentPart(child, &parent);
        const double along = (p - plane_points[c]).dot(plane_normals[c]);
        (*d)[c] += 0.5 * std::max(0.0, -along);
        (*d)[PartIndex(parent)] += 0.5 * std::max(0.0, along);
      }
    }
  }

  Vector3d Gradient(const Vector3d& p, double step) const {
    Vector3d g;
    for (int a = 0; a < 3; ++a) {
      Vector3d e = Vector3d::Zero();
      e[a] = step;
      g[a] = (Evaluate(p + e) - Evaluate(p - e)) / (2.0 * step);
    }
    return g;
  }

  Eigen::AlignedBox3d Bounds() const {
    Eigen::AlignedBox3d box;
    for (const PartShape& part : parts) box.extend(part.bounds);
    return box;
  }
};

// ---------------------------------------------------------------------------------------------
// The anatomy: primitives and joint centres for a shape, laid out for a 1.75 m adult and scaled.

struct Anatomy {
  BodySdf sdf;
  std::array<Vector3d, kNumParts> joints;
  Vector3d head_centre;
};

// The right-side counterpart of a left limb part; midline parts map to themselves.
Part Mirrored(Part part) {
  const int i = PartIndex(part);
  if (i >= PartIndex(Part::kLeftUpperArm) && i <= PartIndex(Part::kLeftHand)) {
    return PartFromIndex(i + 3);
  }
  if (i >= PartIndex(Part::kLeftThigh) && i <= PartIndex(Part::kLeftFoot)) {
    return PartFromIndex(i + 3);
  }
  return part;
}

// The joints (reference units; the field is scaled by `s`) moved by the template joint offsets.
// A joint the offset would take near or out of the surface (the wrist of the thinnest arms) goes
// only as far as keeps at least half its depth.
void MoveJointsToRigPlaces(const BodyShape& shape, double s, const BodySdf& sdf,
                           std::array<Vector3d, kNumParts>* joints, Vector3d* head_centre) {
  BodyShape reference = shape;
  reference.height = kReferenceHeight;
  std::array<Vector3d, kNumParts> moved = *joints;
  Vector3d moved_head = *head_centre;
  TemplateJointOffsets::Builtin().Apply(reference, &moved, &moved_head);
  auto keep_depth = [&](const Vector3d& from, const Vector3d& to) {
    const double depth = sdf.Evaluate(s * from);  // negative inside
    double t = 1.0;
    for (int it = 0; it < 20 && sdf.Evaluate(s * (from + t * (to - from))) > 0.5 * depth; ++it) {
      t *= 0.7;
    }
    return Vector3d(from + t * (to - from));
  };
  for (int p = 0; p < kNumParts; ++p) {
    if (PartFromIndex(p) != Part::kPelvis) moved[p] = keep_depth((*joints)[p], moved[p]);
  }
  // The root midway between the hips, as TemplateJointOffsets::Apply puts it.
  moved[PartIndex(Part::kPelvis)] =
      0.5 * (moved[PartIndex(Part::kLeftThigh)] + moved[PartIndex(Part::kRightThigh)]);
  *head_centre = keep_depth(*head_centre, moved_head);
  *joints = moved;
}

Anatomy BuildAnatomy(const BodyShape& shape, bool rig_joints) {
  Anatomy anatomy;
  auto& parts = anatomy.sdf.parts;
  auto& joints = anatomy.joints;
  auto add = [&parts](Part part, const Primitive& primitive) {
    parts[PartIndex(part)].primitives.push_back(primitive);
  };
  // A left-side primitive of a midline part together with its mirror image.
  auto add_pair = [&parts](Part part, const Primitive& primitive) {
    parts[PartIndex(part)].primitives.push_back(primitive);
    Primitive mirrored = primitive;
    mirrored.Mirror();
    parts[PartIndex(part)].primitives.push_back(mirrored);
  };
  const Vector3d ex = Vector3d::UnitX(), ey = Vector3d::UnitY(), ez = Vector3d::UnitZ();
  const double sw = shape.shoulder_width, hw = shape.hip_width, al = shape.arm_length,
               ll = shape.leg_length, tg = shape.torso_girth, ag = shape.arm_girth,
               lg = shape.leg_girth, hs = shape.head_size, belly = shape.belly;

  // Legs set the height of everything above them.
  const double y_ankle = 0.078;
  const double y_knee = y_ankle + 0.425 * ll;
  const double y_hip = y_knee + 0.405 * ll;
  const double dy = y_hip - 0.908;
  auto up = [dy](double x, double y, double z) { return Vector3d(x, y + dy, z); };

  // ---- Torso.
  // Pelvis with the buttocks.
  add(Part::kPelvis, Ellipsoid(up(0, 0.935, -0.012), {0.158 * hw * tg, 0.115, 0.100 * tg}));
  add_pair(Part::kPelvis, Ellipsoid(up(0.068 * hw, 0.872, -0.052 * tg),
                                    {0.082 * hw * (0.6 + 0.4 * tg), 0.095, 0.072 * tg}, 0.04));
  // Abdomen with the belly.
  add(Part::kAbdomen, Ellipsoid(up(0, 1.09, -0.012), {0.140 * tg, 0.14, 0.094 * tg}));
  add(Part::kAbdomen, Ellipsoid(up(0, 1.035, 0.012 * tg),
                                {0.110 * tg * (0.8 + 0.2 * belly), 0.095 * (0.85 + 0.15 * belly),
                                 0.072 * tg * belly},
                                0.05 * belly));
  // Chest: rib cage, pectorals, shoulder blades and the trapezius slope to the shoulders.
  const double chest_rx = 0.160 * tg * (0.7 + 0.3 * sw);
  add(Part::kChest, Ellipsoid(up(0, 1.285, -0.015), {chest_rx, 0.185, 0.108 * tg}));
  add_pair(Part::kChest,
           Ellipsoid(up(0.072 * (0.5 + 0.5 * sw), 1.312, 0.052 * tg),
                     {0.090 * (0.5 + 0.5 * tg), 0.060 * (0.5 + 0.5 * tg), 0.040 * tg}, 0.04));
  add_pair(Part::kChest, Ellipsoid(up(0.072 * sw, 1.335, -0.062 * tg),
                                   {0.080 * (0.5 + 0.5 * tg), 0.100, 0.058 * tg}, 0.05));
  add_pair(Part::kChest,
           RoundCone(up(0, 1.44, -0.040), up(0.155 * sw, 1.405, -0.025), 0.058, 0.044, 0.04));

  // ---- Head and neck, scaled about the base of the neck.
  const Vector3d neck_base = up(0, 1.43, -0.035);
  auto head_point = [&](double x, double y, double z) {
    return Vector3d(neck_base + hs * (up(x, y, z) - neck_base));
  };
  add(Part::kHead,
      RoundCone(head_point(0, 1.42, -0.035), head_point(0, 1.575, -0.015), 0.060 * hs, 0.050 * hs));
  add(Part::kHead,
      Ellipsoid(head_point(0, 1.660, -0.010), hs * Vector3d(0.077, 0.090, 0.097), 0.04 * hs));
  add(Part::kHead,
      Ellipsoid(head_point(0, 1.590, 0.020), hs * Vector3d(0.061, 0.068, 0.068), 0.03 * hs));
  add(Part::kHead,
      Ellipsoid(head_point(0, 1.667, 0.066), hs * Vector3d(0.058, 0.014, 0.021), 0.025 * hs));
  add(Part::kHead,
      Ellipsoid(head_point(0, 1.535, 0.062), hs * Vector3d(0.028, 0.018, 0.020), 0.03 * hs));
  add(Part::kHead, RoundCone(head_point(0, 1.640, 0.086), head_point(0, 1.606, 0.104), 0.007 * hs,
                             0.0105 * hs, 0.012 * hs));
  {
    Primitive ear =
        Ellipsoid(head_point(0.074, 1.630, -0.012), hs * Vector3d(0.012, 0.028, 0.018), 0.01 * hs);
    add(Part::kHead, ear);
    ear.Mirror();
    add(Part::kHead, ear);
    Primitive eye =
        Ellipsoid(head_point(0.033, 1.645, 0.094), hs * Vector3d(0.019, 0.013, 0.017), 0.010 * hs);
    eye.subtract = true;
    add(Part::kHead, eye);
    eye.Mirror();
    add(Part::kHead, eye);
  }

  // ---- Arms (left side; the right is the mirror image), A-pose 45 degrees below horizontal.
  const double arm_angle = 45.0 * kPi / 180.0;
  const Vector3d along(std::cos(arm_angle), -std::sin(arm_angle), 0);  // shoulder to hand
  const Vector3d up_out(std::sin(arm_angle), std::cos(arm_angle), 0);  // back of the hand
  const Vector3d shoulder = up(0.172 * sw + 0.04 * (tg - 1.0), 1.395, -0.015);
  const Vector3d elbow = shoulder + 0.295 * al * along;
  const Vector3d wrist = elbow + 0.255 * al * along;
  // Upper arm: the bone, the deltoid capping the shoulder joint, the biceps.
  add(Part::kLeftUpperArm, RoundCone(shoulder, elbow, 0.050 * ag, 0.038 * ag));
  add(Part::kLeftUpperArm, OrientedEllipsoid(shoulder + 0.03 * along + 0.01 * up_out, along, up_out,
                                             {0.085, 0.054 * ag, 0.060 * ag}, 0.03));
  add(Part::kLeftUpperArm,
      OrientedEllipsoid(shoulder + 0.5 * 0.295 * al * along + 0.010 * ez, along, up_out,
                        {0.085 * al, 0.039 * ag, 0.042 * ag}, 0.03));
  // Forearm: flatter at the wrist (wide towards the thumb, +Z), with the muscle belly.
  add(Part::kLeftForearm, RoundCone(elbow, wrist, 0.039 * ag, 0.027 * ag, 0.0, 0.72, up_out));
  add(Part::kLeftForearm, OrientedEllipsoid(elbow + 0.3 * 0.255 * al * along + 0.004 * ez, along,
                                            up_out, {0.10 * al, 0.038 * ag, 0.045 * ag}, 0.03));
  // Hand, palm facing down and in: a mitten with curled fingers and a thumb towards +Z.
  const Vector3d finger_dir = (along - 0.25 * up_out).normalized();
  add(Part::kLeftHand, RoundBox(wrist + 0.050 * al * along, along, up_out,
                                al * Vector3d(0.036, 0.004, 0.031), 0.014 * al));
  add(Part::kLeftHand,
      RoundBox(wrist + 0.095 * al * along + 0.045 * al * finger_dir - 0.004 * al * up_out,
               finger_dir, up_out, al * Vector3d(0.034, 0.0005, 0.028), 0.011 * al, 0.015 * al));
  add(Part::kLeftHand, RoundCone(wrist + al * (0.025 * along + 0.026 * ez - 0.005 * up_out),
                                 wrist + al * (0.082 * along + 0.050 * ez - 0.018 * up_out),
                                 0.0135 * al, 0.0095 * al, 0.012 * al));

  // ---- Legs. The thighs start lateral to the hip joints so that a gap stays between them.
  const Vector3d hip(0.085 * hw, y_hip, 0.005);
  const double thigh_x = std::max(0.097 * hw, 0.018 + 0.082 * lg);
  const Vector3d knee(thigh_x + 0.012, y_knee, 0.0);
  const Vector3d ankle(knee.x() + 0.008, y_ankle, -0.020);
  const Vector3d thigh_top(thigh_x, y_hip + 0.01, 0.0);
  const Vector3d thigh_end(knee.x(), y_knee + 0.03, 0.005);
  const Vector3d thigh_dir = thigh_end - thigh_top;
  add(Part::kLeftThigh, RoundCone(thigh_top, thigh_end, 0.089 * lg, 0.054 * lg));
  add(Part::kLeftThigh,
      OrientedEllipsoid(thigh_top + 0.45 * thigh_dir + Vector3d(0.012, 0, 0.022 * lg), thigh_dir,
                        ex, {0.17 * ll, 0.062 * lg, 0.060 * lg}, 0.04));
  add(Part::kLeftThigh,
      Ellipsoid(knee + Vector3d(0, 0.012, 0.042 * lg), {0.028, 0.033, 0.020}, 0.02));
  const Vector3d shank_end(ankle.x(), y_ankle + 0.035, -0.018);
  const Vector3d shank_dir = shank_end - knee;
  add(Part::kLeftShank, RoundCone(knee, shank_end, 0.050 * lg, 0.031 * lg));
  add(Part::kLeftShank,
      OrientedEllipsoid(knee + 0.27 * shank_dir + Vector3d(0.003, 0, -0.028 * lg), shank_dir, ex,
                        {0.115 * ll, 0.050 * lg, 0.048 * lg}, 0.04));
  // Foot: ankle, heel, the flattened sole to the ball, the instep and the toes.
  const double fx = ankle.x();
  add(Part::kLeftFoot,
      RoundCone(Vector3d(fx, y_ankle + 0.02, -0.020), Vector3d(fx, 0.037, -0.038), 0.033, 0.037));
  add(Part::kLeftFoot, RoundCone(Vector3d(fx, 0.040, -0.036), Vector3d(fx + 0.012, 0.027, 0.130),
                                 0.042, 0.047, 0.02, 0.58, ey));
  add(Part::kLeftFoot, RoundCone(Vector3d(fx, y_ankle - 0.005, -0.005),
                                 Vector3d(fx + 0.010, 0.035, 0.100), 0.036, 0.026, 0.025));
  add(Part::kLeftFoot, Ellipsoid(Vector3d(fx + 0.014, 0.023, 0.158), {0.046, 0.024, 0.040}, 0.02));

  joints[PartIndex(Part::kPelvis)] = Vector3d(0, y_hip, 0.005);
  joints[PartIndex(Part::kAbdomen)] = up(0, 1.02, -0.035);
  joints[PartIndex(Part::kChest)] = up(0, 1.20, -0.045);
  joints[PartIndex(Part::kHead)] = neck_base + hs * Vector3d(0, 0.012, 0);
  anatomy.head_centre = head_point(0, 1.64, 0.0);
  const std::pair<Part, Vector3d> left_joints[] = {
      {Part::kLeftUpperArm, shoulder}, {Part::kLeftForearm, elbow}, {Part::kLeftHand, wrist},
      {Part::kLeftThigh, hip},         {Part::kLeftShank, knee},    {Part::kLeftFoot, ankle}};
  for (const auto& [part, centre] : left_joints) {
    joints[PartIndex(part)] = centre;
    joints[PartIndex(Mirrored(part))] = Vector3d(-centre.x(), centre.y(), centre.z());
  }
  // Limb primitives were added to the left parts only: the right parts are their mirror images.
  for (const Part left : {Part::kLeftUpperArm, Part::kLeftForearm, Part::kLeftHand,
                          Part::kLeftThigh, Part::kLeftShank, Part::kLeftFoot}) {
    PartShape& right = parts[PartIndex(Mirrored(left))];
    right.primitives = parts[PartIndex(left)].primitives;
    for (Primitive& primitive : right.primitives) primitive.Mirror();
  }

  // Blend radii where each part meets the body built before it.
  const std::pair<Part, double> join_blends[] = {
      {Part::kAbdomen, 0.05},      {Part::kChest, 0.05},       {Part::kHead, 0.035},
      {Part::kLeftUpperArm, 0.03}, {Part::kLeftForearm, 0.02}, {Part::kLeftHand, 0.015},
      {Part::kLeftThigh, 0.03},    {Part::kLeftShank, 0.025},  {Part::kLeftFoot, 0.02}};
  for (const auto& [part, blend] : join_blends) {
    parts[PartIndex(part)].join_blend = blend;
    parts[PartIndex(Mirrored(part))].join_blend = blend;
  }
  parts[PartIndex(Part::kLeftFoot)].floor_cut = true;
  parts[PartIndex(Part::kRightFoot)].floor_cut = true;

  // Scale to the requested height (exact after meshing, see MakeTemplateBody).
  const double s = shape.height / kReferenceHeight;
  for (PartShape& part : parts) {
    for (Primitive& primitive : part.primitives) primitive.Scale(s);
    part.join_blend *= s;
    part.ComputeBounds();
  }
  anatomy.sdf.cull_margin *= s;
  // The joints where a rig would put them (in the reference body's units here: the offsets for
  // the reference height), before the torso's label heights are taken from them.
  if (rig_joints) MoveJointsToRigPlaces(shape, s, anatomy.sdf, &joints, &anatomy.head_centre);
  anatomy.sdf.waist_height = s * joints[PartIndex(Part::kAbdomen)].y();
  anatomy.sdf.upper_back_height = s * joints[PartIndex(Part::kChest)].y();
  anatomy.sdf.hip_height = s * joints[PartIndex(Part::kLeftThigh)].y();
  anatomy.sdf.rig_joints = rig_joints;
  for (const Part child : kPlaneParts) {
    Part parent = child;
    ParentPart(child, &parent);
    const int c = PartIndex(child);
    anatomy.sdf.plane_points[c] = s * joints[c];
    anatomy.sdf.plane_normals[c] = (joints[c] - joints[PartIndex(parent)]).normalized();
  }
  for (Vector3d& joint : joints) joint *= s;
  anatomy.head_centre *= s;
  return anatomy;
}

// ---------------------------------------------------------------------------------------------
// Tangential relaxation with projection back onto the implicit surface.

void ProjectToSurface(const BodySdf& sdf, double step, int iterations, Vector3d* p) {
  for (int it = 0; it < iterations; ++it) {
    const double d = sdf.Evaluate(*p);
    const Vector3d g = sdf.Gradient(*p, step);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-12) return;
    Vector3d move = d * g / g2;
    // Never jump further than a few grid steps (a kink in the field would throw it far).
    const double limit = 20.0 * step;
    if (move.norm() > limit) move *= limit / move.norm();
    *p -= move;
  }
}

// The vertices sharing an edge with each vertex.
std::vector<std::vector<int>> VertexNeighbours(const Eigen::Matrix3Xi& triangles, int n) {
  std::vector<std::vector<int>> neighbours(n);
  for (int t = 0; t < triangles.cols(); ++t) {
    for (int k = 0; k < 3; ++k) {
      neighbours[triangles(k, t)].push_back(triangles((k + 1) % 3, t));
      neighbours[triangles(k, t)].push_back(triangles((k + 2) % 3, t));
    }
  }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return neighbours;
}

void Relax(const BodySdf& sdf, int iterations, double gradient_step,
           const std::vector<std::vector<int>>& neighbours, const Eigen::Matrix3Xi& triangles,
           Eigen::Matrix3Xd* vertices) {
  const int n = static_cast<int>(vertices->cols());
  Eigen::Matrix3Xd normals(3, n);
  Eigen::Matrix3Xd next(3, n);
  for (int it = 0; it < iterations; ++it) {
    normals.setZero();
    for (int t = 0; t < triangles.cols(); ++t) {
      const Vector3d a = vertices->col(triangles(0, t));
      const Vector3d b = vertices->col(triangles(1, t));
      const Vector3d c = vertices->col(triangles(2, t));
      const Vector3d area_normal = (b - a).cross(c - a);
      for (int k = 0; k < 3; ++k) normals.col(triangles(k, t)) += area_normal;
    }
    tbb::parallel_for(0, n, [&](int v) {
      const Vector3d p = vertices->col(v);
      Vector3d centroid = Vector3d::Zero();
      for (const int w : neighbours[v]) centroid += vertices->col(w);
      centroid /= static_cast<double>(std::max<size_t>(neighbours[v].size(), 1));
      const Vector3d normal = normals.col(v).normalized();
      Vector3d delta = centroid - p;
      delta -= normal * normal.dot(delta);
      Vector3d q = p + 0.5 * delta;
      ProjectToSurface(sdf, gradient_step, 2, &q);
      next.col(v) = q;
    });
    vertices->swap(next);
  }
}

// ---------------------------------------------------------------------------------------------
// Part labels and skinning weights from the per-part distance fields.

void ComputeWeights(const BodySdf& sdf, const Eigen::Matrix3Xd& vertices,
                    const std::vector<std::vector<int>>& neighbours, double band,
                    int smoothing_iterations, std::vector<SkinWeights>* weights,
                    std::vector<uint8_t>* labels) {
  const int n = static_cast<int>(vertices.cols());
  using PartWeights = Eigen::Matrix<double, kNumParts, 1>;
  std::vector<PartWeights> w(n), next(n);
  tbb::parallel_for(0, n, [&](int v) {
    std::array<double, kNumParts> d;
    sdf.LabelDistances(vertices.col(v), &d);
    const double nearest = *std::min_element(d.begin(), d.end());
    // Weight falls smoothly from 1 for the nearest part to 0 for parts a band farther away, so
    // two parts share a vertex half and half where their fields are equal: at the joint. The
    // rig's hip joints sit 2.6 cm further back than the anatomy's, which squeezed the groin to
    // 0.02 of its length at 60 degrees of hip flexion; the thighs blend over three bands (0.13).
    for (int i = 0; i < kNumParts; ++i) {
      const bool thigh = i == PartIndex(Part::kLeftThigh) || i == PartIndex(Part::kRightThigh);
      const double t = (d[i] - nearest) / (thigh && sdf.rig_joints ? 3.0 * band : band);
      w[v][i] = t >= 1.0 ? 0.0 : (1.0 - t) * (1.0 - t) * (1.0 + 2.0 * t);
    }
    w[v] /= w[v].sum();
  });
  // Where two parts meet in a crease (the gluteal fold, the back of the knee) their fields
  // cross steeply and the blend would be a seam: diffusing the weights over the surface widens
  // it to a few centimetres. The surface does not bridge the gaps, so nothing leaks across them.
  for (int it = 0; it < smoothing_iterations; ++it) {
    tbb::parallel_for(0, n, [&](int v) {
      PartWeights mean = PartWeights::Zero();
      for (const int u : neighbours[v]) mean += w[u];
      next[v] = 0.5 * w[v] + 0.5 * mean / static_cast<double>(neighbours[v].size());
    });
    w.swap(next);
  }
  weights->assign(n, SkinWeights());
  labels->assign(n, 0);
  for (int v = 0; v < n; ++v) {
    // The four largest (ties to the lower part index), renormalised; the label is the largest.
    std::array<int, kNumParts> order;
    for (int i = 0; i < kNumParts; ++i) order[i] = i;
    std::partial_sort(order.begin(), order.begin() + 4, order.end(),
                      [&](int a, int b) { return w[v][a] != w[v][b] ? w[v][a] > w[v][b] : a < b; });
    // Weights below kMinSkinWeight of the largest are dropped: the diffusion leaves traces of
    // every part within a few rings, which move nothing visibly (< 2 % of a part's motion) but
    // make each surface point depend on up to 4 parts and every Jacobian that much denser.
    constexpr double kMinSkinWeight = 0.02;
    const double floor = kMinSkinWeight * w[v][order[0]];
    for (int k = 1; k < 4; ++k) {
      if (w[v][order[k]] < floor) w[v][order[k]] = 0.0;
    }
    double total = 0.0;
    for (int k = 0; k < 4; ++k) total += w[v][order[k]];
    SkinWeights& sw = (*weights)[v];
    for (int k = 0; k < 4; ++k) {
      const double weight = w[v][order[k]];
      sw.parts[k] = static_cast<uint8_t>(weight > 0.0 ? order[k] : order[0]);
      sw.weights[k] = static_cast<float>(weight / total);
    }
    (*labels)[v] = static_cast<uint8_t>(order[0]);
  }
}

}  // namespace

Status TemplateBodyOptions::Validate() const {
  if (target_vertices < 1000 || target_vertices > 100000) {
    return Status::Error("template body: target_vertices=" + std::to_string(target_vertices) +
                         " is out of range [1000, 100000]");
  }
  if (!std::isfinite(grid_spacing) || grid_spacing < 0.0 || grid_spacing > 0.05) {
    return Status::Error("template body: grid_spacing must be in [0, 0.05] m");
  }
  if (!std::isfinite(weight_band) || weight_band <= 0.0 || weight_band > 0.2) {
    return Status::Error("template body: weight_band must be in (0, 0.2] m");
  }
  if (relax_iterations < 0 || relax_iterations > 100) {
    return Status::Error("template body: relax_iterations must be in [0, 100]");
  }
  if (weight_smoothing_iterations < 0 || weight_smoothing_iterations > 1000) {
    return Status::Error("template body: weight_smoothing_iterations must be in [0, 1000]");
  }
  if (num_threads < 0 || num_threads > kMaxThreads) {
    return Status::Error("template body: num_threads must be in [0, " +
                         std::to_string(kMaxThreads) + "]");
  }
  return Status::Ok();
}

Status MakeTemplateBody(const BodyShape& shape, const TemplateBodyOptions& options,
                        BodyModel* body) {
  CHECK(body != nullptr);
  MOCAP_RETURN_IF_ERROR(shape.Validate());
  MOCAP_RETURN_IF_ERROR(options.Validate());
  const auto start = std::chrono::steady_clock::now();
  auto seconds_since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };

  const Anatomy anatomy = BuildAnatomy(shape, options.rig_joints);
  const double s = shape.height / kReferenceHeight;
  // Marching tetrahedra gives about 5x the target at this spacing, enough for quadric
  // decimation to place the vertices where the curvature is; the projection onto the implicit
  // surface afterwards recovers what the coarse grid misses.
  const double spacing =
      s * (options.grid_spacing > 0.0
               ? options.grid_spacing
               : kDefaultGridSpacing * std::sqrt(12000.0 / options.target_vertices));

  RawMesh raw;
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
  std::vector<SkinWeights> weights;
  std::vector<uint8_t> labels;
  double t_mesh = 0, t_decimate = 0;
  int64_t samples = 0;
  tbb::task_arena arena(options.num_threads > 0 ? options.num_threads : tbb::task_arena::automatic);
  arena.execute([&] {
    samples = MarchingTetrahedra([&](const Vector3d& p) { return anatomy.sdf.Evaluate(p); },
                                 anatomy.sdf.Bounds(), spacing, &raw);
    t_mesh = seconds_since(start);
    DecimateMesh(raw, options.target_vertices, kLengthWeight, &vertices, &triangles);
    t_decimate = seconds_since(start);
    const std::vector<std::vector<int>> neighbours =
        VertexNeighbours(triangles, static_cast<int>(vertices.cols()));
    Relax(anatomy.sdf, options.relax_iterations, 0.1 * spacing, neighbours, triangles, &vertices);
    ComputeWeights(anatomy.sdf, vertices, neighbours, options.weight_band * s,
                   options.weight_smoothing_iterations, &weights, &labels);
  });

  // Make the height exact: the feet stand on y = 0 and the head reaches shape.height.
  const double bottom = vertices.row(1).minCoeff();
  const double top = vertices.row(1).maxCoeff();
  const double scale = shape.height / (top - bottom);
  auto normalise = [&](const Vector3d& p) {
    return Vector3d(scale * p.x(), scale * (p.y() - bottom), scale * p.z());
  };
  for (int v = 0; v < vertices.cols(); ++v) vertices.col(v) = normalise(vertices.col(v));
  std::array<Vector3d, kNumParts> joints;
  for (int p = 0; p < kNumParts; ++p) joints[p] = normalise(anatomy.joints[p]);

  const MeshTopologyReport report = AnalyseMeshTopology(vertices, triangles);
  if (!report.watertight() || report.euler_characteristic != 2) {
    return Status::Error("template body: the generated mesh is not a closed sphere (" +
                         report.ToString() + ")");
  }

  body->skeleton = Skeleton::FromJointCentres(joints, normalise(anatomy.head_centre));
  body->rest_vertices = std::move(vertices);
  body->triangles = std::move(triangles);
  body->weights = std::move(weights);
  body->labels = std::move(labels);
  VLOG(1) << "template body: " << samples << " samples, " << raw.vertices.size()
          << " marching-tetrahedra vertices in " << t_mesh << " s, decimated to "
          << body->num_vertices() << " by " << t_decimate << " s, done in " << seconds_since(start)
          << " s; " << report.ToString();
  return body->Validate();
}

Status MakeTemplateBody(const BodyShape& shape, BodyModel* body) {
  return MakeTemplateBody(shape, TemplateBodyOptions(), body);
}

}  // namespace mocap
