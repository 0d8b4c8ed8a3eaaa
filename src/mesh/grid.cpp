#include "clothmix/mesh/grid.hpp"

#include "clothmix/core/error.hpp"

namespace clothmix::mesh {

TriMesh make_grid(const GridOptions& o) {
  if (o.nx < 2 || o.ny < 2) throw UsageError("a grid needs at least 2 × 2 vertices");
  if (!(o.width > 0) || !(o.height > 0)) throw UsageError("a grid needs a positive size");
  TriMesh m;
  const Index n = static_cast<Index>(o.nx) * o.ny;
  m.V.resize(3, n);
  m.uv.resize(2, n);
  for (int j = 0; j < o.ny; ++j) {
    for (int i = 0; i < o.nx; ++i) {
      const Index idx = static_cast<Index>(j) * o.nx + i;
      const double u = o.width * i / (o.nx - 1);
      const double v = o.height * j / (o.ny - 1);
      m.uv.col(idx) << u, v;
      if (o.plane == GridPlane::XZ) {
        m.V.col(idx) = o.origin + Vec3(u, 0, v);
      } else {
        m.V.col(idx) = o.origin + Vec3(u, -v, 0);
      }
    }
  }
  m.F.resize(3, 2 * static_cast<Index>(o.nx - 1) * (o.ny - 1));
  Index t = 0;
  for (int j = 0; j + 1 < o.ny; ++j) {
    for (int i = 0; i + 1 < o.nx; ++i) {
      const int a = j * o.nx + i;
      const int b = a + 1;
      const int c = a + o.nx;
      const int d = c + 1;
      const bool flip = o.alternate_diagonals && ((i + j) % 2 == 1);
      // (a, c, b) has its normal along u × v mapped to space: +Y for XZ (X × Z reversed by the
      // order), +Z for XY; the flipped split keeps the same orientation.
      if (!flip) {
        m.F.col(t++) << a, c, b;
        m.F.col(t++) << b, c, d;
      } else {
        m.F.col(t++) << a, c, d;
        m.F.col(t++) << a, d, b;
      }
    }
  }
  return m;
}

}  // namespace clothmix::mesh
