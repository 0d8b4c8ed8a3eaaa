#include "clothmix/mesh/motion.hpp"

#include <cmath>
#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::mesh {

void validate(const Motion& motion, const std::string& source) {
  const Index n = motion.mesh.vertex_count();
  if (motion.X.rows() != 3 * n) {
    throw InputError({.file = source},
                     "animation has " + std::to_string(motion.X.rows() / 3) + " vertices",
                     std::to_string(n) + " vertices, as its mesh");
  }
  if (motion.X.cols() == 0)
    throw InputError({.file = source}, "animation has no frames", "≥ 1 frame");
  if (!(motion.fps > 0) || !std::isfinite(motion.fps)) {
    throw InputError({.file = source}, "frame rate " + std::to_string(motion.fps),
                     "a positive frame rate");
  }
  for (Index j = 0; j < motion.X.cols(); ++j) {
    if (!motion.X.col(j).allFinite()) {
      throw InputError({.file = source, .frame = j}, "non-finite coordinate", "finite positions");
    }
  }
}

Frames to_velocities(const Eigen::Ref<const Frames>& X) {
  Frames V(X.rows(), X.cols());
  if (X.cols() == 0) return V;
  V.col(0).setZero();
  if (X.cols() > 1)
    V.rightCols(X.cols() - 1) = X.rightCols(X.cols() - 1) - X.leftCols(X.cols() - 1);
  return V;
}

Frames from_velocities(const Eigen::Ref<const Frames>& V,
                       const Eigen::Ref<const Eigen::VectorXd>& p0) {
  Frames X(V.rows(), V.cols());
  if (V.cols() == 0) return X;
  X.col(0) = p0;
  for (Index j = 1; j < V.cols(); ++j) X.col(j) = X.col(j - 1) + V.col(j);
  return X;
}

}  // namespace clothmix::mesh
