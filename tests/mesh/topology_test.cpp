#include "clothmix/mesh/topology.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/mesh/grid.hpp"

namespace clothmix::mesh {
namespace {

TEST(Topology, TwoTrianglesShareOneInteriorEdge) {
  Triangles F(3, 2);
  F.col(0) << 0, 1, 2;
  F.col(1) << 2, 1, 3;
  const Topology t = build_topology(F, 4);
  EXPECT_EQ(t.edges.cols(), 5);
  ASSERT_EQ(t.interior.size(), 1u);
  const InteriorEdge& e = t.interior[0];
  EXPECT_EQ(e.v0, 1);
  EXPECT_EQ(e.v1, 2);
  EXPECT_EQ(e.o0, 0);
  EXPECT_EQ(e.o1, 3);
  EXPECT_EQ(t.boundary_edges.size(), 4u);
  for (bool b : t.boundary_vertex) EXPECT_TRUE(b);
}

TEST(Topology, GridCountsMatchEuler) {
  for (int n : {2, 3, 5, 8}) {
    const TriMesh m = make_grid({.nx = n, .ny = n + 1});
    const Topology t = build_topology(m.F, m.vertex_count());
    const Index V = m.vertex_count(), F = m.triangle_count(), E = t.edges.cols();
    EXPECT_EQ(V - E + F, 1) << "disc has Euler characteristic 1";
    EXPECT_EQ(static_cast<Index>(t.boundary_edges.size()), 2 * (n - 1) + 2 * n);
    EXPECT_EQ(static_cast<Index>(t.interior.size()) + static_cast<Index>(t.boundary_edges.size()),
              E);
    for (Index e = 0; e < E; ++e) EXPECT_LT(t.edges(0, e), t.edges(1, e));
  }
}

TEST(Topology, InteriorEdgeOppositesAreNotOnTheEdge) {
  const TriMesh m = make_grid({.nx = 4, .ny = 4});
  const Topology t = build_topology(m.F, m.vertex_count());
  for (const auto& e : t.interior) {
    EXPECT_NE(e.o0, e.v0);
    EXPECT_NE(e.o0, e.v1);
    EXPECT_NE(e.o1, e.v0);
    EXPECT_NE(e.o1, e.v1);
    EXPECT_NE(e.o0, e.o1);
    EXPECT_NE(e.t0, e.t1);
  }
}

TEST(Topology, RejectsNonManifoldEdge) {
  Triangles F(3, 3);
  F.col(0) << 0, 1, 2;
  F.col(1) << 1, 0, 3;
  F.col(2) << 0, 1, 4;
  EXPECT_THROW(build_topology(F, 5), InputError);
}

}  // namespace
}  // namespace clothmix::mesh
