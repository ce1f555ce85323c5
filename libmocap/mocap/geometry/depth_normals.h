#pragma once

// The normal of a depth surface at a pixel from its four neighbours (the one rule behind the
// preprocessor's per-point normals and DepthCloud's): central differences over +-r pixels in x
// and y, one-sided where a neighbour is unusable (off the image, another surface, not
// foreground), none when a direction has no usable neighbour at all.

#include <Eigen/Core>

namespace mocap {

// `usable(u, v)`: whether the neighbour pixel lies on the surface of (x, y); `point(u, v)`: the
// camera-frame point of a pixel (raw or smoothed). *normal gets the unit normal tangent_v x
// tangent_u (image x right, y down: it faces the camera for a surface the camera sees). False
// when a direction has no usable neighbour or the tangents are (nearly) parallel.
template <typename Scalar, typename Usable, typename PointAt>
bool NormalFromNeighbours(int x, int y, int r, const Usable& usable, const PointAt& point,
                          Eigen::Matrix<Scalar, 3, 1>* normal) {
  const bool right = usable(x + r, y), left = usable(x - r, y);
  const bool down = usable(x, y + r), up = usable(x, y - r);
  if (!(right || left) || !(down || up)) return false;
  const Eigen::Matrix<Scalar, 3, 1> centre = point(x, y);
  const Eigen::Matrix<Scalar, 3, 1> tangent_u =
      (right ? point(x + r, y) : centre) - (left ? point(x - r, y) : centre);
  const Eigen::Matrix<Scalar, 3, 1> tangent_v =
      (down ? point(x, y + r) : centre) - (up ? point(x, y - r) : centre);
  *normal = tangent_v.cross(tangent_u);
  const Scalar norm = normal->norm();
  if (!(norm > Scalar(1e-12))) return false;
  *normal /= norm;
  return true;
}

}  // namespace mocap
