#pragma once
// Rectangular cloth grids with rest (u,v) coordinates, the meshes of the shipped scenes.
#include "clothmix/mesh/tri_mesh.hpp"

namespace clothmix::mesh {

enum class GridPlane {
  XZ,  ///< horizontal sheet: u along +X, v along +Z, at height origin.y()
  XY,  ///< vertical sheet (a flag): u along +X, v along −Y (row 0 at the top)
};

struct GridOptions {
  int nx = 16;          ///< vertices along u (≥ 2)
  int ny = 16;          ///< vertices along v (≥ 2)
  double width = 2.0;   ///< extent along u, metres
  double height = 2.0;  ///< extent along v, metres
  GridPlane plane = GridPlane::XZ;
  Vec3 origin = Vec3::Zero();       ///< position of vertex 0 (u = v = 0)
  bool alternate_diagonals = true;  ///< flip the split diagonal in a checkerboard (no bias)
};

/// An nx × ny grid: vertex (i, j) (i along u, j along v) has index j * nx + i; uv in metres.
/// Throws UsageError for fewer than 2 vertices along a side or a non-positive size.
TriMesh make_grid(const GridOptions& options);

}  // namespace clothmix::mesh
