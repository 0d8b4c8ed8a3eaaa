#pragma once
// A triangle mesh as plain Eigen arrays (no halfedge class): positions, triangles and, when the
// mesh has a rest parameterisation (a grid, or an OBJ with texture coordinates), per-vertex (u,v)
// rest coordinates in metres used by the Baraff–Witkin stretch/shear conditions.
#include <string>

#include "clothmix/core/types.hpp"

namespace clothmix::mesh {

struct TriMesh {
  Points V;             ///< 3 × N vertex positions, metres, Y-up
  Triangles F;          ///< 3 × T vertex indices, counter-clockwise from the front
  Eigen::Matrix2Xd uv;  ///< 2 × N rest (u,v) in metres, or 2 × 0 when the mesh has none

  Index vertex_count() const { return V.cols(); }
  Index triangle_count() const { return F.cols(); }
  bool has_uv() const { return uv.cols() == V.cols() && uv.cols() > 0; }
};

/// Checks index ranges, degenerate (repeated-index) triangles, finite coordinates and the uv
/// shape; throws InputError naming `source` (a file name, or a description) and the first bad
/// triangle or vertex.
void validate(const TriMesh& mesh, const std::string& source = {});

}  // namespace clothmix::mesh
