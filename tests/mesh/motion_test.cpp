#include "clothmix/mesh/motion.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"

namespace clothmix::mesh {
namespace {

Frames random_frames(Index rows, Index cols, std::uint64_t seed) {
  Rng rng(seed);
  Frames X(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) X(i, j) = rng.normal();
  return X;
}

TEST(Motion, VelocityRoundTripAndZeroFirstColumn) {
  const Frames X = random_frames(12, 9, 5);
  const Frames V = to_velocities(X);
  EXPECT_EQ(V.col(0).norm(), 0.0);
  EXPECT_TRUE(V.col(3).isApprox(X.col(3) - X.col(2)));
  const Frames back = from_velocities(V, X.col(0));
  EXPECT_LT((back - X).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Motion, ValidateRejectsVertexCountMismatchAndNaN) {
  Motion m;
  m.mesh = make_grid({.nx = 2, .ny = 2});
  m.X = random_frames(12, 3, 1);
  EXPECT_NO_THROW(validate(m, "m.pc2"));
  m.X = random_frames(9, 3, 1);
  EXPECT_THROW(validate(m, "m.pc2"), InputError);
  m.X = random_frames(12, 3, 1);
  m.X(4, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    validate(m, "m.pc2");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().frame.value(), 2);
  }
}

}  // namespace
}  // namespace clothmix::mesh
