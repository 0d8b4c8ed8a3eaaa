#pragma once
// Connectivity the simulator and the measures need: unique edges, interior edges with their two
// triangles and the vertices opposite the edge (the bending "springs" of METHOD.md §2), and the
// boundary.
#include <vector>

#include "clothmix/core/types.hpp"

namespace clothmix::mesh {

/// An edge shared by exactly two triangles.
///   o0 — opposite vertex in triangle t0, o1 — opposite vertex in triangle t1.
/// The edge (v0, v1) is oriented as it appears (counter-clockwise) in t0.
struct InteriorEdge {
  int v0 = 0, v1 = 0;
  int t0 = 0, t1 = 0;
  int o0 = 0, o1 = 0;
};

struct Topology {
  Eigen::Matrix2Xi edges;              ///< 2 × E unique edges, each with edges(0) < edges(1)
  std::vector<InteriorEdge> interior;  ///< edges with two triangles
  std::vector<int> boundary_edges;     ///< indices into `edges` of edges with one triangle
  std::vector<bool> boundary_vertex;   ///< per vertex: lies on a boundary edge
};

/// Builds the topology of F over `vertex_count` vertices. Throws InputError for an edge shared by
/// more than two triangles (non-manifold), naming the edge.
Topology build_topology(const Triangles& F, Index vertex_count);

}  // namespace clothmix::mesh
