#pragma once

#include <string>

#include <Eigen/Core>

namespace mocap {

// Topology and size of a triangle mesh, for checking generated and loaded bodies.
struct MeshTopologyReport {
  int num_vertices = 0;
  int num_triangles = 0;
  int boundary_edges = 0;         // edges used by exactly one triangle
  int non_manifold_edges = 0;     // edges used by three or more triangles
  int non_manifold_vertices = 0;  // vertices whose triangles form more than one fan
  int inconsistent_edges = 0;     // two triangles traverse the edge in the same direction
  int degenerate_triangles = 0;   // a repeated or out-of-range vertex index
  int unused_vertices = 0;        // vertices no triangle uses
  int components = 0;             // connected components over the triangles
  int euler_characteristic = 0;   // V - E + F over the used vertices; 2 for a closed sphere
  double volume = 0.0;            // signed, m^3: positive for outward (CCW from outside) triangles
  double area = 0.0;              // m^2

  // Closed, manifold, consistently oriented, one component, outward (positive volume).
  bool watertight() const {
    return num_triangles > 0 && boundary_edges == 0 && non_manifold_edges == 0 &&
           non_manifold_vertices == 0 && inconsistent_edges == 0 && degenerate_triangles == 0 &&
           components == 1 && volume > 0.0;
  }
  // One line: "V=12000 F=23996 boundary=0 ... volume=0.0712 area=1.83".
  std::string ToString() const;
};

// Analyses the mesh; triangles with indices out of range are counted as degenerate and ignored.
MeshTopologyReport AnalyseMeshTopology(const Eigen::Matrix3Xd& vertices,
                                       const Eigen::Matrix3Xi& triangles);

// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection 5.1.5): for
// surface-distance measurements of meshes (tests, bench/scan_eval).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Generalised winding number of p (Jacobson et al. 2013; solid angles by Van Oosterom and
// Strackee): 1 inside a closed, outward-oriented mesh, 0 outside. For inside tests of joints.
double WindingNumber(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                     const Eigen::Vector3d& p);

}  // namespace mocap
