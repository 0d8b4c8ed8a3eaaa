#include "clothmix/mesh/tri_mesh.hpp"

#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::mesh {

void validate(const TriMesh& mesh, const std::string& source) {
  const Index n = mesh.vertex_count();
  if (n == 0) throw InputError({.file = source}, "mesh has no vertices", "at least 3 vertices");
  for (Index i = 0; i < n; ++i) {
    if (!mesh.V.col(i).allFinite()) {
      throw InputError({.file = source}, "vertex " + std::to_string(i) + " is not finite",
                       "finite coordinates");
    }
  }
  for (Index t = 0; t < mesh.triangle_count(); ++t) {
    const auto f = mesh.F.col(t);
    for (int k = 0; k < 3; ++k) {
      if (f(k) < 0 || f(k) >= n) {
        throw InputError(
            {.file = source},
            "triangle " + std::to_string(t) + " has vertex index " + std::to_string(f(k)),
            "indices in [0, " + std::to_string(n) + ")");
      }
    }
    if (f(0) == f(1) || f(1) == f(2) || f(0) == f(2)) {
      throw InputError({.file = source},
                       "triangle " + std::to_string(t) + " repeats a vertex index",
                       "three distinct vertices");
    }
  }
  if (mesh.uv.cols() != 0 && mesh.uv.cols() != n) {
    throw InputError({.file = source},
                     "mesh has " + std::to_string(mesh.uv.cols()) + " uv coordinates",
                     "one per vertex (" + std::to_string(n) + ") or none");
  }
  if (mesh.uv.cols() != 0 && !mesh.uv.allFinite()) {
    throw InputError({.file = source}, "uv coordinates are not finite", "finite uv");
  }
}

}  // namespace clothmix::mesh
