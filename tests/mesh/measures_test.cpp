#include "clothmix/mesh/measures.hpp"

#include <gtest/gtest.h>

#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/topology.hpp"

namespace clothmix::mesh {
namespace {

TEST(Measures, StrainIsZeroAtRestAndMatchesStretch) {
  const TriMesh m = make_grid({.nx = 5, .ny = 5});
  const Topology t = build_topology(m.F, m.vertex_count());
  const Eigen::VectorXd l0 = edge_lengths(m.V, t.edges);
  EXPECT_NEAR(edge_strain(m.V, t.edges, l0).maxCoeff(), 0.0, 1e-15);
  Points stretched = m.V;
  stretched.row(0) *= 1.1;
  const StrainStats s = summarize_strain(edge_strain(stretched, t.edges, l0));
  EXPECT_NEAR(s.max, 0.1, 1e-12);
  EXPECT_GT(s.mean, 0.0);
  EXPECT_LE(s.mean, s.max);
  EXPECT_LE(s.p99, s.max);
}

TEST(Measures, AnimationStrainAndBoundingBox) {
  const TriMesh m = make_grid({.nx = 3, .ny = 3});
  const Topology t = build_topology(m.F, m.vertex_count());
  const Eigen::VectorXd l0 = edge_lengths(m.V, t.edges);
  Frames X(3 * m.vertex_count(), 2);
  X.col(0) = Eigen::Map<const Eigen::VectorXd>(m.V.data(), m.V.size());
  Points scaled = 1.05 * m.V;
  X.col(1) = Eigen::Map<const Eigen::VectorXd>(scaled.data(), scaled.size());
  const StrainStats s = animation_strain(X, t.edges, l0);
  EXPECT_NEAR(s.max, 0.05, 1e-12);
  EXPECT_NEAR(s.mean, 0.025, 1e-12);
  const auto [lo, hi] = bounding_box(X);
  EXPECT_DOUBLE_EQ(lo.x(), 0.0);
  EXPECT_DOUBLE_EQ(hi.x(), 2.1);
  EXPECT_NEAR(rms_vertex_distance(X, X), 0.0, 0.0);
}

}  // namespace
}  // namespace clothmix::mesh
