// Procedural designer motions: the pinned edge stays, displacement grows away from it.
#include "clothmix/synth/generate.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "clothmix/core/error.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"

namespace clothmix::synth {
namespace {

mesh::TriMesh flag() {
  return mesh::make_grid({.nx = 9,
                          .ny = 5,
                          .width = 2.0,
                          .height = 1.0,
                          .plane = mesh::GridPlane::XY,
                          .origin = Vec3(0, 2, 0)});
}

double max_displacement(const mesh::Motion& m, Index vertex) {
  double best = 0;
  for (Index f = 0; f < m.X.cols(); ++f)
    best = std::max(best, (frame_points(m.X, f).col(vertex) - m.mesh.V.col(vertex)).norm());
  return best;
}

TEST(Generate, PinnedEdgeStaysAndDisplacementGrows) {
  const mesh::TriMesh rest = flag();
  for (GeneratorKind kind : {GeneratorKind::Wave, GeneratorKind::Sway, GeneratorKind::Twist}) {
    const mesh::Motion m = generate(rest, {.kind = kind, .amplitude = 0.3, .frames = 48});
    ASSERT_EQ(m.X.rows(), 3 * rest.vertex_count());
    ASSERT_EQ(m.X.cols(), 48);
    for (int row = 0; row < 5; ++row) {
      const Index pinned = row * 9;  // x = 0
      EXPECT_LE(max_displacement(m, pinned), 1e-12) << to_string(kind);
      double previous = 0;
      for (int col = 1; col < 9; ++col) {
        const double disp = max_displacement(m, row * 9 + col);
        if (kind != GeneratorKind::Twist || row != 2) {  // the twist axis row stays put
          EXPECT_GT(disp, previous) << to_string(kind) << " vertex " << row * 9 + col;
        }
        previous = disp;
      }
    }
  }
}

TEST(Generate, WaveAmplitudeAndDirection) {
  const mesh::Motion m = generate(
      flag(),
      {.kind = GeneratorKind::Wave, .amplitude = 0.2, .period = 1.0, .frames = 24, .fps = 24});
  // y never moves, x only draws in (the bending wave keeps arc length); the free edge reaches
  // about the amplitude (a little less: the lateral offset is ∫ sin θ, not u).
  double peak = 0;
  for (Index f = 0; f < 24; ++f) {
    const auto p = frame_points(m.X, f);
    EXPECT_LE((p.row(1) - m.mesh.V.row(1)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LE((p.row(0) - m.mesh.V.row(0)).maxCoeff(), 1e-12);
    peak = std::max(peak, std::abs(p(2, 8)));
  }
  EXPECT_GT(peak, 0.85 * 0.2);
  EXPECT_LE(peak, 0.2 + 1e-9);
}

TEST(Generate, WaveIsIsometric) {
  // A fine flag: edges are short chords of the bent lines, so the strain is tiny; the former
  // displacement-only wave stretched the same cloth by ~10 %.
  const mesh::TriMesh rest = mesh::make_grid({.nx = 41,
                                              .ny = 5,
                                              .width = 2.0,
                                              .height = 1.0,
                                              .plane = mesh::GridPlane::XY,
                                              .origin = Vec3(0, 2, 0)});
  const mesh::Motion m = generate(
      rest, {.kind = GeneratorKind::Wave, .amplitude = 0.15, .period = 1.25, .frames = 30});
  const mesh::Topology topo = mesh::build_topology(rest.F, rest.vertex_count());
  const Eigen::VectorXd l0 = mesh::edge_lengths(rest.V, topo.edges);
  EXPECT_LE(mesh::animation_strain(m.X, topo.edges, l0).max, 2e-3);
  // The along-line distance of the free edge from the pinned edge, measured on the curve, is L.
  for (Index f = 0; f < m.X.cols(); ++f) {
    const auto p = frame_points(m.X, f);
    double arc = 0;
    for (int col = 1; col < 41; ++col) arc += (p.col(col) - p.col(col - 1)).norm();
    EXPECT_NEAR(arc, 2.0, 2e-3) << "frame " << f;
  }
}

TEST(Generate, TwistAmplitudeIsBounded) {
  EXPECT_THROW(generate(flag(), {.kind = GeneratorKind::Twist, .amplitude = 4.0}), UsageError);
}

TEST(Generate, SwayIsRigid) {
  const mesh::TriMesh rest = flag();
  const mesh::Motion m = generate(rest, {.kind = GeneratorKind::Sway, .amplitude = 0.5});
  const mesh::Topology topo = mesh::build_topology(rest.F, rest.vertex_count());
  const Eigen::VectorXd l0 = mesh::edge_lengths(rest.V, topo.edges);
  EXPECT_LE(mesh::animation_strain(m.X, topo.edges, l0).max, 1e-12);
}

TEST(Generate, RampStartsAtRest) {
  const mesh::TriMesh rest = flag();
  const mesh::Motion m = generate(rest, {.kind = GeneratorKind::Wave, .ramp = 0.5});
  EXPECT_LE((frame_points(m.X, 0) - rest.V).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Generate, RejectsBadOptions) {
  const mesh::TriMesh rest = flag();
  EXPECT_THROW(generate(rest, {.period = 0}), UsageError);
  EXPECT_THROW(generate(rest, {.frames = 0}), UsageError);
  EXPECT_THROW(generate(rest, {.direction = Axis::X, .along = Axis::X}), UsageError);
  EXPECT_THROW(parse_generator_kind("spin"), UsageError);
}

}  // namespace
}  // namespace clothmix::synth
