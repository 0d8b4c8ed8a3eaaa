// Self-collision: the point–triangle and segment–segment distances, one vertex crossing a
// triangle, one edge crossing another, the repulsion springs against finite differences, a sheet
// that falls edge first onto the ground and folds onto itself (layers stay apart with the pass on
// and pass through each other with it off), and two narrow strips crossing at right angles (one
// falls through the other without edge–edge pairs).
#include "clothmix/sim/self_collision.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::sim {
namespace {

// The two-triangle set-up of the single-pair tests: triangle 0 (vertices 0–2) is the obstacle in
// y = 0 with normal +y, triangle 1 (vertices 3–5, at the given points) is not incident to it.
struct TwoTriangles {
  Triangles F = (Triangles(3, 2) << 0, 3, 1, 4, 2, 5).finished();
  Points x0;
  TwoTriangles(const Vec3& p3, const Vec3& p4, const Vec3& p5) : x0(3, 6) {
    x0 << Vec3(-1, 0, 1), Vec3(1, 0, 1), Vec3(0, 0, -1), p3, p4, p5;
  }
};

TEST(SelfCollision, PointTriangleDistanceInEveryRegion) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3 w;
  EXPECT_DOUBLE_EQ(point_triangle_distance(Vec3(0.25, 0.25, 0.3), a, b, c, &w), 0.3);
  EXPECT_NEAR((w - Vec3(0.5, 0.25, 0.25)).norm(), 0, 1e-12);
  EXPECT_DOUBLE_EQ(point_triangle_distance(Vec3(-1, -1, 0), a, b, c, &w), std::sqrt(2.0));
  EXPECT_EQ(w, Vec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(point_triangle_distance(Vec3(0.5, -2, 0), a, b, c, &w), 2.0);
  EXPECT_NEAR((w - Vec3(0.5, 0.5, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(point_triangle_distance(Vec3(1, 1, 0), a, b, c, &w), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR((w - Vec3(0, 0.5, 0.5)).norm(), 0, 1e-12);
}

// Two triangles: a free vertex (its own triangle far away, so it is not incident) above a
// triangle, ending the step below it.
TEST(SelfCollision, VertexThatCrossedATriangleGoesBackToItsSide) {
  // The vertex 3 with two far vertices.
  const TwoTriangles tt(Vec3(0, 0.02, 0), Vec3(5, 5, 5), Vec3(6, 5, 5));
  const Triangles& F = tt.F;
  const Points& x0 = tt.x0;
  Points x1 = x0, v1 = Points::Zero(3, 6);
  x1.col(3) = Vec3(0.01, -0.03, 0);  // moved 5 cm down and through
  v1.col(3) = Vec3(2.0, -1.2, 0);
  Eigen::VectorXd inv = Eigen::VectorXd::Ones(6);
  inv.head(3).setZero();  // the obstacle does not move
  const double thick = 0.005;
  const SelfCollider sc(F, inv, thick, /*friction=*/0.5, /*sweeps=*/4);
  const auto st = sc.resolve(x0, x1, v1, 1.0 / 24);
  EXPECT_EQ(st.pairs, 1);
  EXPECT_NEAR(x1(1, 3), thick, 1e-12);  // back on top, at the thickness
  EXPECT_NEAR(x1(0, 3), 0.01, 1e-12);   // only along the normal
  EXPECT_EQ(v1(1, 3), 0.0);             // inelastic: no approaching normal velocity
  EXPECT_GT(v1(0, 3), 0.0);             // friction slows the sliding ...
  EXPECT_LT(v1(0, 3), 2.0);             // ... without stopping it (μ Δv_n < |v_t|)
  EXPECT_EQ(x1.leftCols(3), x0.leftCols(3));
  // The same vertex well above the triangle at the end is left alone.
  Points x2 = x0, v2 = Points::Zero(3, 6);
  x2.col(3) = Vec3(0, 0.01, 0);
  EXPECT_EQ(sc.resolve(x0, x2, v2, 1.0 / 24).pairs, 0);
  EXPECT_EQ(x2(1, 3), 0.01);
  EXPECT_NEAR(min_self_distance(x2, F, 0.05), 0.01, 1e-12);
  EXPECT_EQ(min_self_distance(x2, F, 0.005), std::numeric_limits<double>::infinity());
}

// A 1 m sheet held vertically, its lower edge 2 cm above the ground, slightly tilted: it falls
// edge first and piles up in folds.
Scene folding_sheet(bool self_collision) {
  Scene s;
  s.name = "fold";
  mesh::GridOptions g;
  g.nx = g.ny = 12;
  g.width = g.height = 1.0;
  g.plane = mesh::GridPlane::XY;
  g.origin = Vec3(-0.5, 1.02, 0);  // the top edge
  s.mesh = mesh::make_grid(g);
  // Tilt the sheet by 8° about its lower edge so it folds to one side.
  const Mat3 rot = Eigen::AngleAxisd(0.14, Vec3::UnitX()).toRotationMatrix();
  const Vec3 pivot(0, 0.02, 0);
  for (Index i = 0; i < s.mesh.vertex_count(); ++i)
    s.mesh.V.col(i) = pivot + rot * (s.mesh.V.col(i) - pivot);
  s.material.bend_stiffness = 1e-4;
  s.colliders.push_back(Collider{});
  s.frames = 40;
  s.solver.self_collision = self_collision;
  s.solver.cg_tolerance = 1e-5;  // the fold itself should not depend on the solver's accuracy
  return s;
}

// Vertex–triangle pairs the pass corrected over the run.
long corrected_pairs(const SimResult& r) {
  long pairs = 0;
  for (const auto& f : r.frames) pairs += f.self_collision_pairs;
  return pairs;
}

double min_self_distance_over(const Scene& s, const SimResult& r, double radius) {
  double mn = std::numeric_limits<double>::infinity();
  for (Index f = 0; f < r.motion.X.cols(); ++f) {
    const Points x = frame_points(r.motion.X, f);
    mn = std::min(mn, min_self_distance(x, s.mesh.F, radius));
  }
  return mn;
}

// A vertex that passes the triangle's plane beyond its edges (as a neighbour rotating about a
// crease does) and ends just under the face did not go through the cloth: it is kept at the
// thickness on the side where it is now, not thrown back over the triangle.
TEST(SelfCollision, VertexPassingThePlaneBesideTheFaceKeepsItsSide) {
  // Vertex 3 above the plane, beyond the edge z = 1.
  const TwoTriangles tt(Vec3(0, 0.02, 3), Vec3(5, 5, 5), Vec3(6, 5, 5));
  const Triangles& F = tt.F;
  const Points& x0 = tt.x0;
  Points x1 = x0, v1 = Points::Zero(3, 6);
  x1.col(3) = Vec3(0, -0.002, 0.9);  // crossed y = 0 at z ≈ 1.09, now 2 mm under the face
  Eigen::VectorXd inv = Eigen::VectorXd::Ones(6);
  inv.head(3).setZero();
  const double thick = 0.005;
  // Vertex–triangle pairs only: the vertex's own edges to its two far vertices (at y = 5) end the
  // step through the face (edge 3–4 meets y = 0 at z = 0.90) having passed the face's edge z = 1
  // 1 mm from it, which the edge–edge pairs would undo.
  const SelfCollider sc(F, inv, thick, /*friction=*/0.0, /*sweeps=*/4, /*edge_edge=*/false);
  const auto st = sc.resolve(x0, x1, v1, 1.0 / 24);
  EXPECT_EQ(st.pairs, 1);
  EXPECT_NEAR(x1(1, 3), -thick, 1e-12);  // pushed down to the thickness, not up over the face
  EXPECT_NEAR(st.max_correction, thick - 0.002, 1e-12);
}

// A pinned triangle and a small free one standing on it, its lowest vertex 1 mm above the face:
// the pass lifts that vertex 4 mm (under the 1 cm rejection) and so compresses its 1 cm edges by
// 40 %, after the system's strain check. The step is rejected for that strain, and only for it.
// A pinned obstacle triangle in y = 0 (normal +y) under a free triangle p, q, r, with
// self-collision on.
Scene over_a_pinned_face(const std::string& name, const Vec3& p, const Vec3& q, const Vec3& r) {
  Scene s;
  s.name = name;
  s.mesh.V.resize(3, 6);
  s.mesh.V.col(0) = Vec3(-1, 0, 1);
  s.mesh.V.col(1) = Vec3(1, 0, 1);
  s.mesh.V.col(2) = Vec3(0, 0, -1);
  s.mesh.V.col(3) = p;
  s.mesh.V.col(4) = q;
  s.mesh.V.col(5) = r;
  s.mesh.F.resize(3, 2);
  s.mesh.F.col(0) << 0, 1, 2;
  s.mesh.F.col(1) << 3, 4, 5;
  s.pins.push_back(PinSet{{0, 1, 2}, {}});
  s.solver.self_collision = true;
  return s;
}

Scene vertex_on_a_face(double max_strain) {
  // Its lowest vertex 1 mm above the face.
  Scene s = over_a_pinned_face("lift", Vec3(0, 0.001, 0), Vec3(0, 0.011, 0), Vec3(0.01, 0.011, 0));
  s.frames = 2;
  s.solver.self_strain_check = true;
  // The pass's check alone: with the repulsion in the solve the vertex is lifted by the solve
  // (to 10 mm, its edges compressed as well) and the pass has nothing to correct.
  s.solver.self_repulsion = false;
  // Nor the strain limiting after the pass (`self_strain_rounds`), which would bring the edges
  // back within the bound (`StrainLimitingAfterThePassKeepsTheLiftAndTheBound`).
  s.solver.self_strain_rounds = 0;
  s.material.max_strain = max_strain;
  return s;
}

TEST(SelfCollision, StepIsRejectedWhenThePassLeavesAnEdgeOverTheStrainBound) {
  ClothSimulator sim(vertex_on_a_face(0.10));
  const auto r = sim.step_once(1e-3);
  EXPECT_FALSE(r.acceptable);
  EXPECT_NE(r.problem.find("after self-collision"), std::string::npos) << r.problem;
  EXPECT_NEAR(sim.positions()(1, 3), 0.005, 1e-4);  // the pass did lift it (state is taken)
  // With a bound above the 40 % the pass leaves, the same step is fine.
  ClothSimulator loose(vertex_on_a_face(0.5));
  const auto r2 = loose.step_once(1e-3);
  EXPECT_TRUE(r2.acceptable) << r2.problem;
  // The check is an option: without it the same step is kept.
  Scene unchecked = vertex_on_a_face(0.10);
  unchecked.solver.self_strain_check = false;
  ClothSimulator off(unchecked);
  EXPECT_TRUE(off.step_once(1e-3).acceptable);
}

// The same lift with the strain limiting after the pass (`solver.self_strain_rounds`, default 2)
// and the check off (the default): the pass lifts the vertex 4 mm and compresses its 1 cm edges
// by 40 %; the limiter after it (band 8 %, the lifted vertex weighted like a held contact) brings
// the triangle back within the 10 % bound by lifting its other two vertices, and the pass run
// again between the two limiter calls keeps the lifted vertex near the thickness. Measured (with
// the pair projected between the limiter's sweeps): 8.26 %, the vertex at 5.00 mm, the others at
// 14.2 and 11.8 mm (from 11); edge-only limiter calls: 8.4 %, 4.87 mm; alone 40.1 %, 5.00 mm.
TEST(SelfCollision, StrainLimitingAfterThePassKeepsTheLiftAndTheBound) {
  Scene s = vertex_on_a_face(0.10);
  s.solver.self_strain_check = false;
  s.solver.self_strain_rounds = 2;
  ClothSimulator sim(s);
  const double thick = s.solver.self_thickness;
  const auto r = sim.step_once(1e-3);
  EXPECT_TRUE(r.acceptable) << r.problem;
  EXPECT_LE(sim.current_stats().max_strain, 0.10);
  EXPECT_GT(sim.positions()(1, 3), 0.8 * thick);  // still lifted off the face
  EXPECT_LT(sim.positions()(1, 3), 2 * thick);
  for (int i = 4; i < 6; ++i) EXPECT_GT(sim.positions()(1, i), 0.011);  // the others lifted too
  EXPECT_EQ(sim.positions().leftCols(3), s.mesh.V.leftCols(3));         // the face is pinned
  // Without it (the pass alone) the same step leaves the edges 40 % short.
  s.solver.self_strain_rounds = 0;
  ClothSimulator alone(s);
  EXPECT_TRUE(alone.step_once(1e-3).acceptable);
  EXPECT_GT(alone.current_stats().max_strain, 0.3);
  EXPECT_NEAR(alone.positions()(1, 3), thick, 1e-4);
}

// Limiter and pass at odds: the lifted vertex's two neighbours are pinned 10 mm above it (and 3 mm
// aside), so every edge correction moves the vertex itself, mostly down. The pass lifts it 4 mm
// (its edges 35 % short); an edge-only limiter lengthens them by moving it back down along them,
// the pass between two limiter calls lifts it again, and the last limiter call leaves it near
// half the thickness. With the pair projected between the limiter's sweeps (`limit_after_self`)
// the two constraints meet: the vertex slides aside, ends at the thickness with its edges within
// the bound. Measured: the vertex at 5.00 mm, 8.50 % strain; with edge-only limiter calls (the
// limiter before this coupling) 3.16 mm, 8.0 %.
Scene pinned_neighbours_above() {
  Scene s = over_a_pinned_face("fight", Vec3(0, 0.001, 0), Vec3(0.003, 0.011, -0.001),
                               Vec3(0.003, 0.011, 0.001));
  s.pins.front().vertices = {0, 1, 2, 4, 5};
  s.frames = 2;
  s.solver.self_repulsion = false;  // the pass alone lifts the vertex (as `vertex_on_a_face`)
  s.solver.self_strain_check = false;
  s.material.max_strain = 0.10;
  return s;
}

TEST(SelfCollision, LimiterAfterThePassKeepsTheSeparationAndTheBoundTogether) {
  const Scene s = pinned_neighbours_above();
  const double thick = s.solver.self_thickness;
  ClothSimulator sim(s);
  const auto r = sim.step_once(1e-3);
  EXPECT_TRUE(r.acceptable) << r.problem;
  const double lift = sim.positions()(1, 3);
  const double strain = sim.current_stats().max_strain;
  EXPECT_LE(strain, s.material.max_strain);
  EXPECT_GE(lift, 0.95 * thick);
  EXPECT_GE(sim.current_stats().min_self_distance, 0.95 * thick);
  EXPECT_EQ(sim.positions().leftCols(3), s.mesh.V.leftCols(3));
}

// Candidate pairs handed back by one resolve() and passed to the next give the same result as
// finding them again.
TEST(SelfCollision, ResolveReusesItsCandidatePairs) {
  const TwoTriangles tt(Vec3(0, 0.02, 0), Vec3(0.02, 0.03, 0), Vec3(0, 0.03, 0.02));
  const Triangles& F = tt.F;
  const Points& x0 = tt.x0;
  Points x1 = x0, v1 = Points::Zero(3, 6);
  x1.col(3) = Vec3(0.001, -0.002, 0);
  v1.col(3) = Vec3(0.1, -0.5, 0);
  Eigen::VectorXd inv = Eigen::VectorXd::Ones(6);
  inv.head(3).setZero();
  const SelfCollider sc(F, inv, 0.005, 0.3, 4);
  SelfPairs cand;
  Points xa = x1, va = v1;
  const auto first = sc.resolve(x0, xa, va, 1.0 / 24, {}, &cand);
  EXPECT_EQ(first.pairs, 1);
  ASSERT_FALSE(cand.empty());
  // The limiter moves the vertex back under the face: the second pass, on the same candidates,
  // lifts it again exactly as a fresh one does.
  xa(1, 3) = -0.001;
  Points xb = xa, vb = va;
  const auto reused = sc.resolve(x0, xa, va, 1.0 / 24, {}, &cand);
  const auto fresh = sc.resolve(x0, xb, vb, 1.0 / 24);
  EXPECT_EQ(reused.pairs, 1);
  EXPECT_EQ(fresh.pairs, 1);
  EXPECT_EQ(xa, xb);
  EXPECT_EQ(va, vb);
  EXPECT_NEAR(xa(1, 3), 0.005, 1e-12);
}

TEST(SelfCollision, FoldingSheetKeepsItsLayersApart) {
  const Scene on = folding_sheet(true);
  const double thick = on.solver.self_thickness;
  const SimResult r_on = simulate(on);
  ASSERT_EQ(r_on.motion.X.cols(), on.frames);
  // It did fold: the pass corrected pairs, and the sheet ends low and compact.
  EXPECT_GT(corrected_pairs(r_on), 0);
  EXPECT_GE(min_self_distance_over(on, r_on, 4 * thick), 0.5 * thick);
  EXPECT_GE(r_on.frames.back().min_self_distance, 0.5 * thick);
  for (const auto& f : r_on.frames) EXPECT_GE(f.min_collider_distance, -1e-9);
  // Without the pass the layers pass through each other: the same measure fails.
  const Scene off = folding_sheet(false);
  const SimResult r_off = simulate(off);
  EXPECT_LT(min_self_distance_over(off, r_off, 4 * thick), 0.5 * thick);
  // Deterministic with the pass on.
  EXPECT_EQ(simulate(on).motion.X, r_on.motion.X);
}

// The repulsion spring of the implicit solve: its force is minus the gradient of its energy, its
// stiffness the Jacobian's positive-definite part (exact as the distance reaches the radius, where
// the left-out curvature term k (radius − d) ∇²d vanishes), its dashpot acts on an approach only.
TEST(SelfCollision, RepulsionForceAndJacobianMatchFiniteDifferences) {
  const double radius = 0.01, k = 3.0, c = 0.2;
  // p above the face of a tilted triangle (face region), then beside an edge (edge region).
  Vec12 x;
  x << 0.11, 0.21, 0.007, 0.0, 0.0, 0.001, 0.3, 0.02, -0.002, 0.05, 0.35, 0.003;
  Vec12 xe = x;
  xe.segment<3>(0) = Vec3(0.15, 0.005, 0.004);
  {
    Vec3 be;
    point_triangle_distance(xe.segment<3>(0), x.segment<3>(3), x.segment<3>(6), x.segment<3>(9),
                            &be);
    ASSERT_EQ(be(2), 0.0);  // closest point on the edge ab
  }
  for (const Vec12& x0 : {x, xe}) {
    // A velocity that approaches (p towards the closest point, plus some tangential drift).
    Vec3 bq;
    const Vec3 p0 = x0.segment<3>(0);
    const double d0 =
        point_triangle_distance(p0, x0.segment<3>(3), x0.segment<3>(6), x0.segment<3>(9), &bq);
    const Vec3 q0 = bq(0) * x0.segment<3>(3) + bq(1) * x0.segment<3>(6) + bq(2) * x0.segment<3>(9);
    Vec12 v = 0.01 * Vec12::LinSpaced(-0.3, 0.4);
    v.segment<3>(0) -= 0.5 * (p0 - q0) / d0;
    const Repulsion r = repulsion(x0, v, radius, k, c);
    ASSERT_GT(r.energy, 0);
    // Force = −∇E (central differences of the energy).
    const double eps = 1e-7;
    for (int j = 0; j < 12; ++j) {
      Vec12 xp = x0, xm = x0;
      xp(j) += eps;
      xm(j) -= eps;
      const double g =
          (repulsion(xp, v, radius, k, 0).energy - repulsion(xm, v, radius, k, 0).energy) /
          (2 * eps);
      const Vec12 spring = repulsion(x0, v, radius, k, 0).force;
      EXPECT_NEAR(spring(j), -g, 1e-7 * spring.norm()) << j;
    }
    // Symmetric positive semi-definite stiffness and damping.
    for (const Mat12& m : {r.stiffness, r.damping}) {
      EXPECT_NEAR((m - m.transpose()).norm(), 0, 1e-12);
      Eigen::SelfAdjointEigenSolver<Mat12> es(m);
      EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12 * std::max(1.0, m.norm()));
    }
    // Damping: −∂f/∂v by differences (the force is linear in v while it approaches).
    EXPECT_GT(r.damping.norm(), 0);
    for (int j = 0; j < 12; ++j) {
      Vec12 vp = v, vm = v;
      vp(j) += 1e-6;
      vm(j) -= 1e-6;
      const Vec12 col =
          (repulsion(x0, vp, radius, k, c).force - repulsion(x0, vm, radius, k, c).force) / 2e-6;
      EXPECT_NEAR((col + r.damping.col(j)).norm(), 0, 1e-6 * r.damping.norm()) << j;
    }
    // Separating: no dashpot.
    EXPECT_EQ(repulsion(x0, -v, radius, k, c).damping.norm(), 0.0);
  }
  // Stiffness = −∂f/∂x by differences, at a distance just under the radius (the push is 1e-6 of
  // it, so the curvature term is negligible) — the face region, moving p along the normal only
  // changes the push, not the direction.
  Vec12 xr = x;
  const Vec3 a = x.segment<3>(3), b = x.segment<3>(6), cc = x.segment<3>(9);
  const Vec3 n = (b - a).cross(cc - a).normalized();
  Vec3 bary;
  const double d = point_triangle_distance(x.segment<3>(0), a, b, cc, &bary);
  xr.segment<3>(0) += (radius * (1 - 1e-6) - d) * n;
  const Repulsion r = repulsion(xr, Vec12::Zero(), radius, k, 0);
  ASSERT_GT(r.energy, 0);
  Mat12 J;
  for (int j = 0; j < 12; ++j) {
    Vec12 xp = xr, xm = xr;
    xp(j) += 1e-9;
    xm(j) -= 1e-9;
    J.col(j) = (repulsion(xp, Vec12::Zero(), radius, k, 0).force -
                repulsion(xm, Vec12::Zero(), radius, k, 0).force) /
               2e-9;
  }
  EXPECT_NEAR((J + r.stiffness).norm(), 0, 1e-4 * r.stiffness.norm());
  // Out of range: no force; only while it approaches, the stiffness (the step's own motion into
  // the band is resisted in the solve).
  Vec12 far = x;
  far(2) += 0.05;
  Vec12 down = Vec12::Zero();
  down(2) = -1;
  EXPECT_EQ(repulsion(far, down, radius, k, c).energy, 0.0);
  EXPECT_EQ(repulsion(far, down, radius, k, c).force, Vec12::Zero());
  EXPECT_EQ(repulsion(far, down, radius, k, c).damping, Mat12::Zero());
  EXPECT_GT(repulsion(far, down, radius, k, c).stiffness.norm(), 0);
  EXPECT_EQ(repulsion(far, -down, radius, k, c).stiffness, Mat12::Zero());
}

// Segment–segment closest points: crossing, skew with an end closest, parallel (overlapping and
// not), and a degenerate segment.
TEST(SelfCollision, SegmentSegmentDistanceInEveryCase) {
  double s, t;
  // Crossing at right angles, 0.3 apart, at s = 0.25, t = 0.75.
  EXPECT_NEAR(segment_segment_distance(Vec3(-1, 0, 0), Vec3(3, 0, 0), Vec3(0, 0.3, -3),
                                       Vec3(0, 0.3, 1), &s, &t),
              0.3, 1e-15);
  EXPECT_NEAR(s, 0.25, 1e-15);
  EXPECT_NEAR(t, 0.75, 1e-15);
  EXPECT_TRUE(interior_edge_contact(s, t));
  // Skew, the closest point of the second at its end q0.
  EXPECT_NEAR(segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 0.2, 0.1),
                                       Vec3(0.5, 1, 2), &s, &t),
              std::sqrt(0.05), 1e-15);
  EXPECT_NEAR(s, 0.5, 1e-15);
  EXPECT_EQ(t, 0.0);
  EXPECT_FALSE(interior_edge_contact(s, t));
  // Parallel and overlapping: a closest pair at 0.1 (not unique), with an end of one edge.
  const double dp = segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 0.1, 0),
                                             Vec3(2, 0.1, 0), &s, &t);
  EXPECT_NEAR(dp, 0.1, 1e-15);
  EXPECT_TRUE(s == 0 || s == 1 || t == 0 || t == 1);
  // Parallel, end to end: the two near ends.
  EXPECT_NEAR(
      segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0), Vec3(2, 0, 0), &s, &t),
      1.0, 1e-15);
  EXPECT_EQ(s, 1.0);
  EXPECT_EQ(t, 1.0);
  // Almost parallel (1e-9 rad) and overlapping: a distance the parallel case agrees with.
  EXPECT_NEAR(segment_segment_distance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.2, 0.1, 0),
                                       Vec3(0.8, 0.1 + 6e-10, 0)),
              0.1, 1e-9);
  // A point against a segment.
  EXPECT_NEAR(segment_segment_distance(Vec3(0.5, 2, 0), Vec3(0.5, 2, 0), Vec3(0, 0, 0),
                                       Vec3(1, 0, 0), &s, &t),
              2.0, 1e-15);
  EXPECT_EQ(s, 0.0);
  EXPECT_NEAR(t, 0.5, 1e-15);
}

// The edge–edge repulsion spring: force = −∇E, stiffness = the Jacobian's positive-definite part
// (exact as the distance reaches the radius), dashpot = −∂f/∂v on an approach only, all within a
// relative 1e-5 of central differences; zero when the closest points are at an end.
TEST(SelfCollision, EdgeRepulsionForceAndJacobianMatchFiniteDifferences) {
  const double radius = 0.01, k = 3.0, c = 0.2;
  // Two skew edges at an angle (neither parallel nor perpendicular), 6 mm apart, their closest
  // points inside both.
  Vec12 x;
  x << -0.04, 0.001, 0.003, 0.05, -0.002, 0.001,  // a0, a1
      0.012, 0.011, -0.05, -0.006, 0.003, 0.045;  // b0, b1
  double s0, t0;
  const double d0 = segment_segment_distance(x.segment<3>(0), x.segment<3>(3), x.segment<3>(6),
                                             x.segment<3>(9), &s0, &t0);
  ASSERT_TRUE(interior_edge_contact(s0, t0));
  ASSERT_GT(d0, 0.3 * radius);
  ASSERT_LT(d0, 0.9 * radius);
  const Vec3 n0 = ((1 - s0) * x.segment<3>(0) + s0 * x.segment<3>(3) - (1 - t0) * x.segment<3>(6) -
                   t0 * x.segment<3>(9)) /
                  d0;
  // Approaching: edge a towards edge b along n, plus a drift.
  Vec12 v = 0.01 * Vec12::LinSpaced(-0.3, 0.4);
  v.segment<3>(0) -= 0.5 * n0;
  v.segment<3>(3) -= 0.5 * n0;
  const Repulsion r = edge_repulsion(x, v, radius, k, c);
  ASSERT_GT(r.energy, 0);
  const Vec12 spring = edge_repulsion(x, v, radius, k, 0).force;
  Vec12 g;
  for (int j = 0; j < 12; ++j) {
    Vec12 xp = x, xm = x;
    xp(j) += 1e-7;
    xm(j) -= 1e-7;
    g(j) =
        (edge_repulsion(xp, v, radius, k, 0).energy - edge_repulsion(xm, v, radius, k, 0).energy) /
        2e-7;
  }
  EXPECT_LT((spring + g).norm(), 1e-5 * spring.norm());
  // The two edges' forces are equal and opposite, and the pair's momentum is kept.
  EXPECT_LT(
      (spring.segment<3>(0) + spring.segment<3>(3) + spring.segment<3>(6) + spring.segment<3>(9))
          .norm(),
      1e-12 * spring.norm());
  for (const Mat12& m : {r.stiffness, r.damping}) {
    EXPECT_NEAR((m - m.transpose()).norm(), 0, 1e-12 * m.norm());
    Eigen::SelfAdjointEigenSolver<Mat12> es(m);
    EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12 * std::max(1.0, m.norm()));
  }
  // Damping by differences in v.
  ASSERT_GT(r.damping.norm(), 0);
  Mat12 Dv;
  for (int j = 0; j < 12; ++j) {
    Vec12 vp = v, vm = v;
    vp(j) += 1e-6;
    vm(j) -= 1e-6;
    Dv.col(j) =
        (edge_repulsion(x, vp, radius, k, c).force - edge_repulsion(x, vm, radius, k, c).force) /
        2e-6;
  }
  EXPECT_LT((Dv + r.damping).norm(), 1e-5 * r.damping.norm());
  EXPECT_EQ(edge_repulsion(x, -v, radius, k, c).damping.norm(), 0.0);  // separating
  // Stiffness by differences, edge a moved along n to just under the radius.
  Vec12 xr = x;
  for (int a = 0; a < 2; ++a) xr.segment<3>(3 * a) += (radius * (1 - 1e-7) - d0) * n0;
  const Repulsion rr = edge_repulsion(xr, Vec12::Zero(), radius, k, 0);
  ASSERT_GT(rr.energy, 0);
  Mat12 J;
  for (int j = 0; j < 12; ++j) {
    Vec12 xp = xr, xm = xr;
    xp(j) += 1e-9;
    xm(j) -= 1e-9;
    J.col(j) = (edge_repulsion(xp, Vec12::Zero(), radius, k, 0).force -
                edge_repulsion(xm, Vec12::Zero(), radius, k, 0).force) /
               2e-9;
  }
  EXPECT_LT((J + rr.stiffness).norm(), 1e-5 * rr.stiffness.norm());
  // Out of range: no force, the stiffness only while approaching.
  Vec12 far = x;
  for (int a = 0; a < 2; ++a) far.segment<3>(3 * a) += 0.05 * n0;
  EXPECT_EQ(edge_repulsion(far, v, radius, k, c).energy, 0.0);
  EXPECT_EQ(edge_repulsion(far, v, radius, k, c).force, Vec12::Zero());
  EXPECT_GT(edge_repulsion(far, v, radius, k, c).stiffness.norm(), 0);
  EXPECT_EQ(edge_repulsion(far, -v, radius, k, c).stiffness, Mat12::Zero());
  // Closest point at an end of edge b (a vertex contact): nothing.
  Vec12 xe = x;
  xe.segment<3>(6) = (1 - s0) * x.segment<3>(0) + s0 * x.segment<3>(3) - 0.004 * n0;
  xe.segment<3>(9) = xe.segment<3>(6) - 0.02 * n0 + Vec3(0.001, 0.002, 0.0);
  double se, te;
  segment_segment_distance(xe.segment<3>(0), xe.segment<3>(3), xe.segment<3>(6), xe.segment<3>(9),
                           &se, &te);
  ASSERT_FALSE(interior_edge_contact(se, te));
  EXPECT_EQ(edge_repulsion(xe, v, radius, k, c).stiffness, Mat12::Zero());
}

// Two triangles whose edges cross like a cross, no vertex near the other triangle: triangle 0
// (vertices 0–2, pinned) hangs in z = 0 under its top edge along x at y = 0, triangle 1 (3–5)
// stands in x = 0 on its bottom edge along z at height y.
struct CrossedEdges {
  Triangles F = (Triangles(3, 2) << 0, 3, 1, 4, 2, 5).finished();
  Points x0;
  explicit CrossedEdges(double y) : x0(3, 6) {
    x0 << Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, y, -1), Vec3(0, y, 1),
        Vec3(0, y + 1, 0);
  }
};

TEST(SelfCollision, EdgesThatCrossedGoBackToTheirSide) {
  const CrossedEdges ce(0.002);
  const double thick = 0.005;
  Eigen::VectorXd inv = Eigen::VectorXd::Ones(6);
  inv.head(3).setZero();
  // No vertex–triangle pair is close: the vertices are 1 m from the other triangle.
  EXPECT_EQ(min_self_distance(ce.x0, ce.F, 0.1), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(min_edge_edge_distance(ce.x0, ce.F, 0.1), 0.002, 1e-15);
  // Triangle 1 moves 5 mm down in the step: its bottom edge goes through the top edge of 0.
  Points x1 = ce.x0, v1 = Points::Zero(3, 6);
  for (int i = 3; i < 6; ++i) {
    x1(1, i) -= 0.005;
    x1(0, i) += 0.001;  // and 1 mm along x
    v1.col(i) = Vec3(2.0, -0.12, 0);
  }
  const SelfCollider sc(ce.F, inv, thick, /*friction=*/0.5, /*sweeps=*/4);
  Points xa = x1, va = v1;
  SelfPairs cand;
  const auto st = sc.resolve(ce.x0, xa, va, 1.0 / 24, {}, &cand);
  EXPECT_TRUE(cand.vertex_triangle.empty());
  EXPECT_FALSE(cand.edge_edge.empty());
  EXPECT_EQ(st.pairs, 1);
  EXPECT_EQ(st.edge_pairs, 1);
  // Back above, at the thickness: the edge's two vertices (weights 1/2 each at the crossing) are
  // lifted to y = thickness; only along the normal (y).
  EXPECT_NEAR(xa(1, 3), thick, 1e-12);
  EXPECT_NEAR(xa(1, 4), thick, 1e-12);
  EXPECT_NEAR(xa(0, 3), 0.001, 1e-12);
  EXPECT_EQ(xa.leftCols(3), ce.x0.leftCols(3));
  EXPECT_NEAR(min_edge_edge_distance(xa, ce.F, 0.1), thick, 1e-12);
  // Inelastic: no approaching normal velocity at the contact; friction slows the slide.
  EXPECT_NEAR(0.5 * (va(1, 3) + va(1, 4)), 0.0, 1e-12);
  EXPECT_GT(va(0, 3), 0.0);
  EXPECT_LT(va(0, 3), 2.0);
  // The position-only projection (the limiter's coupling) does the same, velocities untouched.
  Points xp = x1, vp = v1;
  const auto sp = sc.project(ce.x0, xp, vp, {}, cand, 4);
  EXPECT_EQ(sp.edge_pairs, 1);
  EXPECT_NEAR(xp(1, 3), thick, 1e-12);
  EXPECT_EQ(vp, v1);
  // Without edge–edge pairs the crossing stays.
  const SelfCollider vt_only(ce.F, inv, thick, 0.5, 4, /*edge_edge=*/false);
  Points xb = x1, vb = v1;
  EXPECT_EQ(vt_only.resolve(ce.x0, xb, vb, 1.0 / 24).pairs, 0);
  EXPECT_EQ(xb, x1);
  // Edges that end close without having crossed are pushed apart on the side they are on: the
  // upper edge lowered to 1 mm above goes back up by 4 mm.
  Points xc = ce.x0, vc = Points::Zero(3, 6);
  for (int i = 3; i < 6; ++i) xc(1, i) = 0.001 + (i == 5 ? 1.0 : 0.0);
  sc.resolve(ce.x0, xc, vc, 1.0 / 24);
  EXPECT_NEAR(xc(1, 3), thick, 1e-12);
}

// The edge–edge pairs of the repulsion: the crossing pair within the radius, in order, none with a
// common vertex; approaching pairs beyond the radius too; none when the closest points are at an
// end.
TEST(SelfCollision, EdgeProximityPairsFindCrossingEdges) {
  const CrossedEdges ce(0.006);
  const auto topo = mesh::build_topology(ce.F, 6);
  const auto pairs = edge_proximity_pairs(ce.x0, Points::Zero(3, 6), 1.0 / 24, topo.edges, 0.01);
  ASSERT_EQ(pairs.size(), 1u);
  const auto& p = pairs.front();
  EXPECT_LT(p.edge_a, p.edge_b);
  const int a0 = topo.edges(0, p.edge_a), a1 = topo.edges(1, p.edge_a);
  const int b0 = topo.edges(0, p.edge_b), b1 = topo.edges(1, p.edge_b);
  EXPECT_EQ(std::min({a0, a1, b0, b1}) < 3, std::max({a0, a1, b0, b1}) >= 3);
  EXPECT_NEAR(p.s, 0.5, 1e-12);
  EXPECT_NEAR(p.t, 0.5, 1e-12);
  // 3 cm apart, out of the radius; found only when approaching faster than 2 cm per step.
  const CrossedEdges far(0.03);
  Points v = Points::Zero(3, 6);
  EXPECT_TRUE(edge_proximity_pairs(far.x0, v, 1.0 / 24, topo.edges, 0.01).empty());
  for (int i = 3; i < 6; ++i) v(1, i) = -0.6;  // 2.5 cm per step
  EXPECT_EQ(edge_proximity_pairs(far.x0, v, 1.0 / 24, topo.edges, 0.01).size(), 1u);
  // The upper triangle moved 1.5 m along z: its edge's end is the closest point.
  CrossedEdges end(0.006);
  for (int i = 3; i < 6; ++i) end.x0(2, i) += 1.5;
  EXPECT_TRUE(edge_proximity_pairs(end.x0, Points::Zero(3, 6), 1.0 / 24, topo.edges, 0.01).empty());
}

// Two 10 × 10 sheets (1 cm edges) 8 mm apart, the upper one turned by 30° so that their edges
// cross, positions jittered by 2 mm, and velocities: `common` plus a random part of `spread` per
// component (seeded).
struct TwoSheets {
  Points x, v;
  Triangles F;
  Eigen::Matrix2Xi E;
  TwoSheets(const Vec3& common, double spread, std::uint64_t seed) {
    mesh::GridOptions g;
    g.nx = g.ny = 10;
    g.width = g.height = 0.09;
    g.origin = Vec3(-0.045, 0, -0.045);
    const mesh::TriMesh a = mesh::make_grid(g), b = mesh::make_grid(g);
    const Index na = a.vertex_count();
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.52, Vec3::UnitY()).toRotationMatrix();
    x.resize(3, 2 * na);
    x << a.V, (turn * b.V).colwise() + Vec3(0, 0.008, 0);
    F.resize(3, 2 * a.F.cols());
    F << a.F, (b.F.array() + static_cast<int>(na)).matrix();
    Rng rng(seed);
    v.resize(3, x.cols());
    for (Index i = 0; i < x.cols(); ++i) {
      for (int k = 0; k < 3; ++k) {
        x(k, i) += rng.uniform(-0.002, 0.002);
        v(k, i) = common(k) + rng.uniform(-spread, spread);
      }
    }
    E = mesh::build_topology(F, x.cols()).edges;
  }
};

TEST(SelfCollision, SegmentThroughTriangleInEveryCase) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(segment_through_triangle(Vec3(0.2, 0.2, 1), Vec3(0.3, 0.2, -1), a, b, c));
  EXPECT_TRUE(segment_through_triangle(Vec3(0.3, 0.2, -1), Vec3(0.2, 0.2, 1), a, b, c));
  EXPECT_TRUE(segment_through_triangle(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, -1), b, a, c));
  // Through the edge a–b (the boundary counts).
  EXPECT_TRUE(segment_through_triangle(Vec3(0.5, 0, 1), Vec3(0.5, 0, -1), a, b, c));
  // Beside the triangle, beyond each edge.
  EXPECT_FALSE(segment_through_triangle(Vec3(0.6, 0.6, 1), Vec3(0.6, 0.6, -1), a, b, c));
  EXPECT_FALSE(segment_through_triangle(Vec3(-0.1, 0.5, 1), Vec3(-0.1, 0.5, -1), a, b, c));
  EXPECT_FALSE(segment_through_triangle(Vec3(0.5, -0.1, 1), Vec3(0.5, -0.1, -1), a, b, c));
  // Both ends on one side, an end in the plane, the segment in the plane, a degenerate triangle.
  EXPECT_FALSE(segment_through_triangle(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, 0.1), a, b, c));
  EXPECT_FALSE(segment_through_triangle(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, 0), a, b, c));
  EXPECT_FALSE(segment_through_triangle(Vec3(-1, 0.2, 0), Vec3(1, 0.2, 0), a, b, c));
  EXPECT_FALSE(segment_through_triangle(Vec3(0.2, 0, 1), Vec3(0.2, 0, -1), a, b, 2 * b));
}

// Two sheets cutting through each other (the upper one of TwoSheets tilted down through the
// lower): the hashed search finds exactly the crossings of the definition, every edge against
// every triangle without a common vertex; a step from positions without crossings puts them all
// there, a step that starts with them none.
TEST(SelfCollision, EdgeTriangleCrossingsMatchTheirDefinitionPairByPair) {
  const TwoSheets apart(Vec3::Zero(), 0.0, 7);
  const Index na = apart.x.cols() / 2;
  Points cut = apart.x;
  for (Index i = na; i < cut.cols(); ++i) cut(1, i) += 0.3 * cut(0, i);
  const auto brute = [&](const Points& x) {
    std::vector<std::pair<int, int>> out;
    for (Index e = 0; e < apart.E.cols(); ++e)
      for (Index t = 0; t < apart.F.cols(); ++t) {
        const int i = apart.E(0, e), j = apart.E(1, e);
        bool common = false;
        for (int k = 0; k < 3; ++k) common = common || apart.F(k, t) == i || apart.F(k, t) == j;
        if (!common && segment_through_triangle(x.col(i), x.col(j), x.col(apart.F(0, t)),
                                                x.col(apart.F(1, t)), x.col(apart.F(2, t))))
          out.emplace_back(static_cast<int>(e), static_cast<int>(t));
      }
    return out;
  };
  const auto listed = [](const std::vector<EdgeTriangleCrossing>& c) {
    std::vector<std::pair<int, int>> out;
    for (const auto& k : c) out.emplace_back(k.edge, k.triangle);
    return out;
  };
  EXPECT_TRUE(brute(apart.x).empty());
  EXPECT_TRUE(edge_triangle_crossings(apart.x, apart.F, apart.E).empty());
  const auto expected = brute(cut);
  ASSERT_GE(expected.size(), 20u);  // the cut runs across the whole sheet
  EXPECT_EQ(listed(edge_triangle_crossings(cut, apart.F, apart.E)), expected);
  EXPECT_EQ(listed(new_crossings(apart.x, cut, apart.F, apart.E)), expected);
  EXPECT_TRUE(new_crossings(cut, cut, apart.F, apart.E).empty());
}

// The documented definition, pair by pair over all pairs: swept boxes (x → x + h v, inflated by
// radius / 2) overlapping, then closer than radius or approaching to within it in the step.
struct SweptBox {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool overlaps(const SweptBox& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
};
SweptBox swept_box(const Points& x, const Points& x1, std::initializer_list<int> ids, double r) {
  SweptBox b;
  for (int i : ids) {
    b.add(x.col(i));
    b.add(x1.col(i));
  }
  b.lo.array() -= r;
  b.hi.array() += r;
  return b;
}

// Two lists of repulsion pairs are the same pairs, in the same order, field by field.
void expect_same_pairs(const std::vector<ProximityPair>& got,
                       const std::vector<ProximityPair>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].vertex, want[k].vertex);
    EXPECT_EQ(got[k].triangle, want[k].triangle);
    EXPECT_EQ(got[k].bary, want[k].bary);
  }
}
void expect_same_pairs(const std::vector<EdgeProximityPair>& got,
                       const std::vector<EdgeProximityPair>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].edge_a, want[k].edge_a);
    EXPECT_EQ(got[k].edge_b, want[k].edge_b);
    EXPECT_EQ(got[k].s, want[k].s);
    EXPECT_EQ(got[k].t, want[k].t);
  }
}

TEST(SelfCollision, ProximityPairsMatchTheirDefinitionPairByPair) {
  const double h = 1.0 / 24, radius = 0.01;
  // Moving as one (the candidates' boxes leave the common motion out) and moving apart; then
  // moving apart with the second sheet 30 km away, which leaves the hash's dense block too large
  // (its sparse form, `CellHash`).
  for (const auto& [common, spread, far] :
       {std::tuple{Vec3(0.3, -1.0, 0.2), 0.15, 0.0}, std::tuple{Vec3::Zero().eval(), 0.3, 0.0},
        std::tuple{Vec3::Zero().eval(), 0.3, 3e4}}) {
    TwoSheets ts(common, spread, 7);
    ts.x.rightCols(ts.x.cols() / 2).row(0).array() += far;
    const Points x1 = ts.x + h * ts.v;
    const auto kept = [&](double d, const Vec3& n, const Vec3& vrel) {
      return !(d >= radius && d - h * (-vrel.dot(n)) >= radius);
    };
    std::vector<ProximityPair> vt;
    int approaching = 0;  // kept pairs beyond the radius
    for (int i = 0; i < ts.x.cols(); ++i) {
      const SweptBox bi = swept_box(ts.x, x1, {i}, 0.5 * radius);
      for (int t = 0; t < ts.F.cols(); ++t) {
        const int k0 = ts.F(0, t), k1 = ts.F(1, t), k2 = ts.F(2, t);
        if (i == k0 || i == k1 || i == k2) continue;
        if (!bi.overlaps(swept_box(ts.x, x1, {k0, k1, k2}, 0.5 * radius))) continue;
        Vec3 w;
        const double d =
            point_triangle_distance(ts.x.col(i), ts.x.col(k0), ts.x.col(k1), ts.x.col(k2), &w);
        if (!(d > 0)) continue;
        const Vec3 n =
            (ts.x.col(i) - (w(0) * ts.x.col(k0) + w(1) * ts.x.col(k1) + w(2) * ts.x.col(k2))) / d;
        const Vec3 vrel =
            ts.v.col(i) - (w(0) * ts.v.col(k0) + w(1) * ts.v.col(k1) + w(2) * ts.v.col(k2));
        if (!kept(d, n, vrel)) continue;
        vt.push_back({i, t, w});
        approaching += d >= radius;
      }
    }
    std::vector<EdgeProximityPair> ee;
    int ee_approaching = 0;
    for (int e = 0; e < ts.E.cols(); ++e)
      for (int f = e + 1; f < ts.E.cols(); ++f) {
        const int a0 = ts.E(0, e), a1 = ts.E(1, e), b0 = ts.E(0, f), b1 = ts.E(1, f);
        if (a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1) continue;
        if (!swept_box(ts.x, x1, {a0, a1}, 0.5 * radius)
                 .overlaps(swept_box(ts.x, x1, {b0, b1}, 0.5 * radius)))
          continue;
        double s, t;
        const double d = segment_segment_distance(ts.x.col(a0), ts.x.col(a1), ts.x.col(b0),
                                                  ts.x.col(b1), &s, &t);
        if (!(d > 0) || !interior_edge_contact(s, t)) continue;
        const Vec3 n = ((1 - s) * ts.x.col(a0) + s * ts.x.col(a1) - (1 - t) * ts.x.col(b0) -
                        t * ts.x.col(b1)) /
                       d;
        const Vec3 vrel =
            (1 - s) * ts.v.col(a0) + s * ts.v.col(a1) - (1 - t) * ts.v.col(b0) - t * ts.v.col(b1);
        if (!kept(d, n, vrel)) continue;
        ee.push_back({e, f, s, t});
        ee_approaching += d >= radius;
      }
    // The set-up has pairs of both kinds found only by their approach.
    EXPECT_GT(approaching, 10);
    EXPECT_GT(ee_approaching, 10);
    const SelfProximity both = self_proximity(ts.x, ts.v, h, ts.F, ts.E, radius);
    const std::vector<ProximityPair> vt_alone = proximity_pairs(ts.x, ts.v, h, ts.F, radius);
    const std::vector<EdgeProximityPair> ee_alone =
        edge_proximity_pairs(ts.x, ts.v, h, ts.E, radius);
    for (const auto* got : {&both.vertex_triangle, &vt_alone}) expect_same_pairs(*got, vt);
    for (const auto* got : {&both.edge_edge, &ee_alone}) expect_same_pairs(*got, ee);
  }
}

// A retry's repulsion pairs (same x and v, half the step, then a quarter) filtered from the held
// ones are those a new search finds, in the same order; a longer step or other velocities search
// again.
TEST(SelfCollision, ProximityCacheAnswersARetryAsANewSearch) {
  const double h = 1.0 / 24, radius = 0.01;
  const auto expect_same = [](const SelfProximity& got, const SelfProximity& want) {
    expect_same_pairs(got.vertex_triangle, want.vertex_triangle);
    expect_same_pairs(got.edge_edge, want.edge_edge);
  };
  for (const auto& [common, spread] :
       {std::pair{Vec3(0.3, -1.0, 0.2), 0.15}, std::pair{Vec3::Zero().eval(), 0.3}}) {
    const TwoSheets ts(common, spread, 11);
    SelfProximityCache cache;
    expect_same(cache.find(ts.x, ts.v, h, ts.F, ts.E, radius),
                self_proximity(ts.x, ts.v, h, ts.F, ts.E, radius));
    EXPECT_EQ(cache.reused(), 0);
    int reused = 0;
    for (const double hr : {0.5 * h, 0.25 * h, 0.25 * h}) {
      const SelfProximity full = self_proximity(ts.x, ts.v, h, ts.F, ts.E, radius);
      const SelfProximity want = self_proximity(ts.x, ts.v, hr, ts.F, ts.E, radius);
      // The shorter step has fewer pairs of both kinds: the held ones must be filtered.
      EXPECT_LT(want.vertex_triangle.size(), full.vertex_triangle.size());
      EXPECT_LT(want.edge_edge.size(), full.edge_edge.size());
      expect_same(cache.find(ts.x, ts.v, hr, ts.F, ts.E, radius), want);
      EXPECT_EQ(cache.reused(), ++reused);
    }
    // The held step again: its pairs as they are. Longer, or other velocities: a new search.
    expect_same(cache.find(ts.x, ts.v, h, ts.F, ts.E, radius),
                self_proximity(ts.x, ts.v, h, ts.F, ts.E, radius));
    EXPECT_EQ(cache.reused(), ++reused);
    expect_same(cache.find(ts.x, ts.v, 2 * h, ts.F, ts.E, radius),
                self_proximity(ts.x, ts.v, 2 * h, ts.F, ts.E, radius));
    const Points v2 = 0.5 * ts.v;
    expect_same(cache.find(ts.x, v2, 0.5 * h, ts.F, ts.E, radius),
                self_proximity(ts.x, v2, 0.5 * h, ts.F, ts.E, radius));
    EXPECT_EQ(cache.reused(), reused);
  }
}

// A pass that ended with nothing to correct hands back its end positions with its pairs
// (`SelfPairs::clean`); the next pass over them (the limiter having moved some vertices) looks
// first only at the pairs with a moved vertex, with the result of one that looks at all.
// Two sheets whose step brings them through each other, and a pass over them (unit masses, 3 mm).
struct CrossingSheets {
  double h = 1.0 / 24;
  TwoSheets ts{Vec3(0.0, -0.3, 0.0), 0.15, 3};
  SelfCollider sc{ts.F, Eigen::VectorXd::Ones(ts.x.cols()), 0.003, 0.3, 100};
};

TEST(SelfCollision, ResolveAfterAConvergedPassLooksOnlyAtMovedPairs) {
  const CrossingSheets cs;
  const double h = cs.h;
  const TwoSheets& ts = cs.ts;
  const SelfCollider& sc = cs.sc;
  Points xa = ts.x + h * ts.v, va = ts.v;
  SelfPairs cand;
  const SelfCollisionStats first = sc.resolve(ts.x, xa, va, h, {}, &cand);
  ASSERT_GT(first.corrections, 0);
  ASSERT_LT(first.sweeps, 100);
  EXPECT_TRUE(cand.clean == xa);
  // Some vertices of the upper sheet pulled 4 mm down, as the limiter might.
  for (Index i = ts.x.cols() / 2; i < ts.x.cols(); i += 7) xa(1, i) -= 0.004;
  Points xb = xa, vb = va;
  SelfPairs all = cand;
  all.clean.resize(3, 0);
  const SelfCollisionStats again = sc.resolve(ts.x, xa, va, h, {}, &cand);
  const SelfCollisionStats look_all = sc.resolve(ts.x, xb, vb, h, {}, &all);
  EXPECT_GT(again.corrections, 0);
  EXPECT_EQ(again.corrections, look_all.corrections);
  EXPECT_EQ(again.pairs, look_all.pairs);
  EXPECT_EQ(again.sweeps, look_all.sweeps);
  EXPECT_TRUE(xa == xb);
  EXPECT_TRUE(va == vb);
  // One sweep that still corrected something: no clean positions.
  const SelfCollider one(ts.F, Eigen::VectorXd::Ones(ts.x.cols()), 0.003, 0.3, 1);
  Points xc = ts.x + h * ts.v, vc = ts.v;
  SelfPairs c1;
  ASSERT_GT(one.resolve(ts.x, xc, vc, h, {}, &c1).corrections, 0);
  EXPECT_EQ(c1.clean.cols(), 0);
}

// A pass told to stop above a push (`stop_above`, the simulator's bound when the step would be
// redone for it) ends after the sweep in which a correction went beyond it, not converged; one
// whose bound its corrections stay within runs as without one.
TEST(SelfCollision, ResolveStopsAfterTheSweepWithAPushAboveItsBound) {
  const CrossingSheets cs;
  // One pass from the sheets' start with the given bound: end positions, velocities, candidates.
  struct Pass {
    Points x, v;
    SelfPairs cand;
    SelfCollisionStats st;
  };
  const auto pass = [&](double stop_above) {
    Pass p{cs.ts.x + cs.h * cs.ts.v, cs.ts.v, {}, {}};
    p.st = cs.sc.resolve(cs.ts.x, p.x, p.v, cs.h, {}, &p.cand, stop_above);
    return p;
  };
  const Pass a = pass(std::numeric_limits<double>::infinity());
  const SelfCollisionStats& full = a.st;
  ASSERT_GT(full.sweeps, 2);
  ASSERT_GT(full.max_correction, 0);
  EXPECT_FALSE(full.stopped);
  // A bound the corrections stay within: the same pass, bit for bit.
  const Pass b = pass(full.max_correction);
  const SelfCollisionStats& within = b.st;
  EXPECT_FALSE(within.stopped);
  EXPECT_EQ(within.sweeps, full.sweeps);
  EXPECT_EQ(within.corrections, full.corrections);
  EXPECT_TRUE(b.x == a.x);
  EXPECT_TRUE(b.v == a.v);
  EXPECT_TRUE(b.cand.clean == a.x);
  // Half the largest push: stopped after the sweep that went beyond it, no clean positions.
  const Pass c = pass(0.5 * full.max_correction);
  const SelfCollisionStats& stopped = c.st;
  const SelfPairs& cc = c.cand;
  EXPECT_TRUE(stopped.stopped);
  EXPECT_LT(stopped.sweeps, full.sweeps);
  EXPECT_GE(stopped.sweeps, 1);
  EXPECT_GT(stopped.max_correction, 0.5 * full.max_correction);
  EXPECT_EQ(cc.clean.cols(), 0);
  EXPECT_FALSE(cc.empty());
}

// The coupled limiter's projections share a memo (`ProjectionMemo`): one sweep per call, the
// "limiter" moving some vertices between calls; each call looks only at the pairs with a vertex
// moved since their last look, and every call ends where calls that look at all pairs end.
TEST(SelfCollision, ProjectionWithAMemoMatchesOneThatLooksAtEveryPair) {
  const CrossingSheets cs;
  const TwoSheets& ts = cs.ts;
  const SelfCollider& sc = cs.sc;
  Points x1 = ts.x + cs.h * ts.v, v1 = ts.v;
  SelfPairs cand;
  ASSERT_GT(sc.resolve(ts.x, x1, v1, cs.h, {}, &cand).corrections, 0);
  Points xa = ts.x + cs.h * ts.v, xb = xa;
  Points va = ts.v, vb = va;
  ProjectionMemo memo;
  int corrected = 0;
  for (int call = 0; call < 12; ++call) {
    std::vector<int> ma, mb;
    const SelfCollisionStats a = sc.project(ts.x, xa, va, {}, cand, 1, &ma, &memo);
    const SelfCollisionStats b = sc.project(ts.x, xb, vb, {}, cand, 1, &mb);
    corrected += a.corrections;
    EXPECT_EQ(a.corrections, b.corrections) << call;
    EXPECT_EQ(a.max_correction, b.max_correction) << call;
    EXPECT_EQ(ma, mb) << call;
    ASSERT_TRUE(xa == xb) << call;
    // The limiter's part: a few vertices of the upper sheet pulled down by 1 mm, different ones
    // on each call, and one put back exactly where it was (not a move).
    for (Index i = ts.x.cols() / 2 + call; i < ts.x.cols(); i += 11) {
      xa(1, i) -= 0.001;
      xb(1, i) -= 0.001;
    }
    const Index back = ts.x.cols() / 2 + 3;
    xa(0, back) += 0.002;
    xa(0, back) -= 0.002;
    xb(0, back) = xa(0, back);
  }
  EXPECT_GT(corrected, 0);
}

// The pass's candidates (`SelfCollider::resolve`): of the pairs whose swept boxes (x0 → x1,
// inflated by the thickness) overlap, the pass keeps every one whose simplices' boxes come within
// two thicknesses of each other at a common moment of the step (sampled), and leaves out part of
// the rest when the sheets move as one; the pass's result on them is the one on all swept-box
// pairs, bit for bit.
TEST(SelfCollision, PassCandidatesLeaveOutOnlyTheCommonMotion) {
  const double h = 1.0 / 24, thick = 0.005;
  for (const auto& [common, spread] :
       {std::pair{Vec3(3.0, -0.5, 1.0), 0.15}, std::pair{Vec3(0.0, 0.2, -2.5), 0.3}}) {
    const TwoSheets ts(common, spread, 5);
    const Points x0 = ts.x;
    const Points x1 = x0 + h * ts.v;
    const SelfCollider sc(ts.F, Eigen::VectorXd::Ones(x0.cols()), thick, 0.3, 8);
    const auto at = [&](double tau, std::initializer_list<int> ids) {
      SweptBox b;
      for (int i : ids) b.add(x0.col(i) + tau * (x1.col(i) - x0.col(i)));
      b.lo.array() -= thick;
      b.hi.array() += thick;
      return b;
    };
    const auto near_at_a_moment = [&](std::initializer_list<int> a, std::initializer_list<int> b) {
      for (int k = 0; k <= 20; ++k)
        if (at(k / 20.0, a).overlaps(at(k / 20.0, b))) return true;
      return false;
    };
    SelfPairs swept;  // the swept-box pairs, in the pass's order
    for (int i = 0; i < x0.cols(); ++i)
      for (int t = 0; t < ts.F.cols(); ++t) {
        const int k0 = ts.F(0, t), k1 = ts.F(1, t), k2 = ts.F(2, t);
        if (i == k0 || i == k1 || i == k2) continue;
        if (swept_box(x0, x1, {i}, thick).overlaps(swept_box(x0, x1, {k0, k1, k2}, thick)))
          swept.vertex_triangle.emplace_back(i, t);
      }
    const Eigen::Matrix2Xi& E = sc.edges();
    for (int e = 0; e < E.cols(); ++e)
      for (int f = e + 1; f < E.cols(); ++f) {
        const int a0 = E(0, e), a1 = E(1, e), b0 = E(0, f), b1 = E(1, f);
        if (a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1) continue;
        if (swept_box(x0, x1, {a0, a1}, thick).overlaps(swept_box(x0, x1, {b0, b1}, thick)))
          swept.edge_edge.emplace_back(e, f);
      }
    Points xa = x1, va = ts.v, xb = x1, vb = ts.v;
    SelfPairs got;
    const SelfCollisionStats sa = sc.resolve(x0, xa, va, h, {}, &got);
    SelfPairs all = swept;
    const SelfCollisionStats sb = sc.resolve(x0, xb, vb, h, {}, &all);
    EXPECT_GT(sa.corrections, 0);
    EXPECT_EQ(sa.corrections, sb.corrections);
    EXPECT_EQ(sa.pairs, sb.pairs);
    EXPECT_TRUE(xa == xb);
    EXPECT_TRUE(va == vb);
    // A subset of the swept-box pairs, in their order, with every pair near at a moment.
    for (const auto& [g, w] : {std::pair{&got.vertex_triangle, &swept.vertex_triangle},
                               std::pair{&got.edge_edge, &swept.edge_edge}}) {
      EXPECT_TRUE(std::is_sorted(g->begin(), g->end()));
      EXPECT_TRUE(std::includes(w->begin(), w->end(), g->begin(), g->end()));
      // Many swept-box pairs are brought together only by the common motion (these sheets are
      // small beside the step's motion and the face region's reach: a tenth to a half of them).
      EXPECT_LT(10 * g->size(), 9 * w->size());
    }
    int near = 0;
    for (const auto& [i, t] : swept.vertex_triangle) {
      if (!near_at_a_moment({i}, {ts.F(0, t), ts.F(1, t), ts.F(2, t)})) continue;
      ++near;
      EXPECT_TRUE(std::binary_search(got.vertex_triangle.begin(), got.vertex_triangle.end(),
                                     std::pair{i, t}));
    }
    for (const auto& [e, f] : swept.edge_edge) {
      if (!near_at_a_moment({E(0, e), E(1, e)}, {E(0, f), E(1, f)})) continue;
      ++near;
      EXPECT_TRUE(std::binary_search(got.edge_edge.begin(), got.edge_edge.end(), std::pair{e, f}));
    }
    EXPECT_GT(near, 100);
  }
}

// Two narrow strips crossing at right angles, one quad wide: strip A (8 × 2 vertices, 1.2 m along
// x, 5 cm wide) pinned at its four end vertices 0.5 m above the ground, strip B (2 × 8, along z)
// 10 cm above it, falling onto it. Their vertices are 17 cm apart along the strips, so none lies
// over the other strip (the nearest is 6 cm beside it): only their edges meet. With edge–edge
// proximity B comes to rest across A; with vertex–triangle pairs only it falls through.
Scene crossing_strips(bool edge_edge) {
  Scene s;
  s.name = "strips";
  mesh::GridOptions ga;
  ga.nx = 8;
  ga.ny = 2;
  ga.width = 1.2;
  ga.height = 0.05;
  ga.origin = Vec3(-0.6, 0.5, -0.025);
  mesh::GridOptions gb = ga;
  gb.nx = 2;
  gb.ny = 8;
  gb.width = 0.05;
  gb.height = 1.2;
  gb.origin = Vec3(-0.025, 0.6, -0.6);
  const mesh::TriMesh a = mesh::make_grid(ga), b = mesh::make_grid(gb);
  const Index na = a.vertex_count();
  s.mesh.V.resize(3, na + b.vertex_count());
  s.mesh.V << a.V, b.V;
  s.mesh.uv.resize(2, na + b.vertex_count());
  s.mesh.uv << a.uv, b.uv;
  s.mesh.F.resize(3, a.F.cols() + b.F.cols());
  s.mesh.F << a.F, (b.F.array() + static_cast<int>(na)).matrix();
  s.pins.push_back(PinSet{{0, 7, 8, 15}, {}});
  s.colliders.push_back(Collider{});
  s.frames = 36;
  s.solver.self_collision = true;
  s.solver.self_edge_edge = edge_edge;
  return s;
}

// The smallest edge–edge distance between the strips over the run, and whether B's middle ends
// above A's middle.
TEST(SelfCollision, CrossingStripsDoNotPassThroughEachOther) {
  const Scene on = crossing_strips(true);
  const double thick = on.solver.self_thickness;
  const SimResult r = simulate(on);
  ASSERT_EQ(r.motion.X.cols(), on.frames);
  double closest = std::numeric_limits<double>::infinity(), closest_vt = closest;
  for (Index f = 0; f < r.motion.X.cols(); ++f) {
    const Points x = frame_points(r.motion.X, f);
    closest = std::min(closest, min_edge_edge_distance(x, on.mesh.F, 4 * thick));
    // The landing (B meets A at frame 5) is edge against edge: no vertex within 4 · thickness of
    // a triangle (later B slides along A and its vertices come within 9 mm of A's).
    if (f <= 12) closest_vt = std::min(closest_vt, min_self_distance(x, on.mesh.F, 4 * thick));
  }
  EXPECT_GE(closest, 0.9 * thick);
  EXPECT_EQ(closest_vt, std::numeric_limits<double>::infinity());
  // B rests across A: at the end, the closest points of B's long edge x = −2.5 cm over A's middle
  // (vertices 6 and 8 of B, z = ±8.6 cm) and A's long edge z = −2.5 cm (vertices 3 and 4, x =
  // ±8.6 cm) have B's above A's, and B is off the ground.
  const int nb = 16;  // B's first vertex
  const auto b_over_a = [&](const SimResult& res) {
    const Points x = frame_points(res.motion.X, res.motion.X.cols() - 1);
    double sa, tb;
    segment_segment_distance(x.col(3), x.col(4), x.col(nb + 6), x.col(nb + 8), &sa, &tb);
    const Vec3 pa = (1 - sa) * x.col(3) + sa * x.col(4);
    const Vec3 pb = (1 - tb) * x.col(nb + 6) + tb * x.col(nb + 8);
    return std::pair<double, double>(pb(1) - pa(1), pb(1));
  };
  EXPECT_GT(b_over_a(r).first, 0.5 * thick);
  EXPECT_GT(b_over_a(r).second, 0.3);
  // Without edge–edge pairs B falls through A (within one step, frames 4–5) onto the ground.
  const SimResult off = simulate(crossing_strips(false));
  ASSERT_EQ(off.motion.X.cols(), on.frames);
  EXPECT_LT(b_over_a(off).first, 0.0);
  EXPECT_LT(b_over_a(off).second, 0.05);
  // Deterministic.
  EXPECT_EQ(simulate(on).motion.X, r.motion.X);
}

// Without edge–edge pairs strip B falls through strip A, nothing in the pass stopping it. Flat, B
// goes from above A to below it within one step, which no check of where a step ends can see;
// turned 60° about A's axis it lies through A at the end of the steps of its passage. The crossing
// check (`solver.self_crossing_check`) redoes those in halves down to the floor, where they are
// kept and their crossings counted (`crossings_left`, in the sidecar too). With the check off
// neither happens.
TEST(SelfCollision, StepThroughTheClothIsHalvedThenCountedAtTheFloor) {
  Scene s = crossing_strips(false);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(std::numbers::pi / 3, Vec3::UnitX()).matrix();
  for (Index i = 16; i < s.mesh.V.cols(); ++i)
    s.mesh.V.col(i) = turn * (s.mesh.V.col(i) - Vec3(0, 0.6, 0)) + Vec3(0, 0.6, 0);
  ASSERT_TRUE(s.solver.self_crossing_check);  // the default
  const SimResult r = simulate(s);
  int retries = 0, left = 0;
  for (const auto& f : r.frames) {
    retries += f.retry_causes.crossing;
    left += f.crossings_left;
  }
  EXPECT_GE(retries, s.solver.max_halvings);
  EXPECT_GT(left, 0);
  const auto j = nlohmann::json::parse(sidecar_json(s, r));
  EXPECT_EQ(j["summary"]["crossings_left"], left);
  EXPECT_EQ(j["summary"]["retry_causes"]["crossing"], retries);
  s.solver.self_crossing_check = false;
  const SimResult off = simulate(s);
  for (const auto& f : off.frames) {
    EXPECT_EQ(f.retry_causes.crossing, 0);
    EXPECT_EQ(f.crossings_left, 0);
  }
  const Eigen::Matrix2Xi edges = mesh::build_topology(s.mesh.F, s.mesh.vertex_count()).edges;
  const Index last = r.motion.X.cols() - 1;
  EXPECT_EQ(edge_triangle_crossings(frame_points(r.motion.X, last), s.mesh.F, edges).empty(),
            edge_triangle_crossings(frame_points(off.motion.X, last), s.mesh.F, edges).empty());
}

// A small free triangle 9 mm above a pinned one, falling at 0.5 m/s (21 mm per step at 24 steps
// per second: through the lower face within one step): the repulsion in the solve stops it above
// the self-collision thickness, so the pass after the solve never corrects a pair; without the
// repulsion the pass has to.
Scene falling_onto_a_face(bool repulsion) {
  Scene s = over_a_pinned_face("approach", Vec3(0, 0.009, 0.05), Vec3(0.05, 0.009, -0.03),
                               Vec3(-0.05, 0.009, -0.03));
  s.initial_velocity = Points::Zero(3, 6);
  for (int i = 3; i < 6; ++i) s.initial_velocity.col(i) = Vec3(0, -0.5, 0);
  s.frames = 24;
  s.solver.self_repulsion = repulsion;
  return s;
}

TEST(SelfCollision, ApproachingVertexIsStoppedByTheSolve) {
  const Scene on = falling_onto_a_face(true);
  const double thick = on.solver.self_thickness;
  const SimResult r = simulate(on);
  ASSERT_EQ(r.motion.X.cols(), on.frames);
  EXPECT_EQ(corrected_pairs(r), 0);  // the pass had nothing to correct
  int retries = 0;
  for (const auto& f : r.frames) retries += f.retries;
  EXPECT_EQ(retries, 0);
  double lowest = 1;
  for (Index f = 0; f < r.motion.X.cols(); ++f)
    for (int i = 3; i < 6; ++i) lowest = std::min(lowest, r.motion.X(3 * i + 1, f));
  EXPECT_GT(lowest, thick);
  // At rest on the springs at the end, between the thickness and the spring's radius.
  const Points last = frame_points(r.motion.X, r.motion.X.cols() - 1);
  for (int i = 3; i < 6; ++i) {
    EXPECT_GT(last(1, i), thick);
    EXPECT_LT(last(1, i), 2 * thick);
  }
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-6);
  // Without the repulsion the same fall is caught by the pass.
  const SimResult r_off = simulate(falling_onto_a_face(false));
  EXPECT_GT(corrected_pairs(r_off), 0);
}

// drape_self in small: the shipped scene (a 1.6 m cotton sheet held vertically and tilted 8°,
// dropped edge first onto a 0.3 m sphere on the ground; it folds over the sphere and piles onto
// itself) at n × n, loaded from scenes/drape_self.toml so the test and the bench run the same
// scene.
Scene small_drape_self(int n, int frames) {
  SceneOverrides o;
  o.resolution = n;
  o.frames = frames;
  return load_scene(std::string(CLOTHMIX_SOURCE_DIR) + "/scenes/drape_self.toml", o);
}

double max_edge_strain(const Scene& s, const SimResult& r) {
  const auto topo = mesh::build_topology(s.mesh.F, s.mesh.vertex_count());
  Eigen::VectorXd l0(topo.edges.cols());
  for (Index e = 0; e < topo.edges.cols(); ++e)
    l0(e) = (s.mesh.uv.col(topo.edges(0, e)) - s.mesh.uv.col(topo.edges(1, e))).norm();
  return mesh::animation_strain(r.motion.X, topo.edges, l0).max;
}

// Issue 3's bound (max edge strain < 10 %) for a scene that folds onto itself, with the layers
// kept apart, with the default settings: repulsion in the solve, the limiter rounds after the pass
// and the strain check after them (`solver.self_strain_check`, here never rejecting). 40 × 40: at
// 24 × 24 and 32 × 32 the sheet does not fold onto itself within 48 frames (no pair corrected; the
// maxima there come from the impact on the sphere), at 40 × 40 the pass corrects pairs from frame 7
// on. Measured 9.84 % (also 9.84 % with the check off; 13.4 % with neither the repulsion nor the
// check), docs/simulation.md "Self-collision".
TEST(SelfCollision, DrapeOntoItselfKeepsEdgeStrainBelowTenPercent) {
  const Scene s = small_drape_self(40, 48);
  ASSERT_TRUE(s.solver.self_repulsion && s.solver.self_strain_check);  // the defaults
  const SimResult r = simulate(s);
  ASSERT_EQ(r.motion.X.cols(), s.frames);
  EXPECT_GT(corrected_pairs(r), 0);  // it did fold onto itself
  const double thick = s.solver.self_thickness;
  EXPECT_GE(min_self_distance_over(s, r, 4 * thick), 0.5 * thick);
  EXPECT_LT(max_edge_strain(s, r), 0.10);
}

// A flat sheet of (n − 1)² squares of side `edge` in y = 0 (uv as laid out).
mesh::TriMesh flat_sheet(int n, double edge) {
  mesh::GridOptions g;
  g.nx = g.ny = n;
  g.width = g.height = edge * (n - 1);
  return mesh::make_grid(g);
}

// On a fine sheet a vertex is closer to triangles of its second ring than the searches' radii
// (edges 12.5 mm: 8.8 mm, inside the repulsion's 1 cm). The rest layout tells those neighbours
// from contacts: with it, the flat sheet has no pair; folded over, the pairs are exactly those of
// the search without it whose rest distance is at least the radius; a second piece over the first
// keeps its pairs even where the two have the same (u, v).
TEST(SelfCollision, RestLayoutTellsNeighboursFromContacts) {
  const double edge = 0.0125, radius = 0.01, h = 1.0 / 24;
  const mesh::TriMesh m = flat_sheet(9, edge);
  const RestLayout rest = RestLayout::of(m);
  const Points v0 = Points::Zero(3, m.vertex_count());
  const auto topo = mesh::build_topology(m.F, m.vertex_count());
  // Flat, at rest: neighbours only.
  EXPECT_FALSE(proximity_pairs(m.V, v0, h, m.F, radius).empty());
  EXPECT_NEAR(min_self_distance(m.V, m.F, radius), edge / std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(proximity_pairs(m.V, v0, h, m.F, radius, &rest).empty());
  EXPECT_TRUE(edge_proximity_pairs(m.V, v0, h, topo.edges, radius, &rest).empty());
  EXPECT_EQ(min_self_distance(m.V, m.F, radius, &rest), std::numeric_limits<double>::infinity());

  // Folded in two about u = 0.05 (column 4), the upper half 6 mm over the lower one.
  Points x = m.V;
  const double fold = 4 * edge, lift = 0.006;
  for (Index i = 0; i < x.cols(); ++i)
    if (m.uv(0, i) > fold + 1e-9) x.col(i) = Vec3(2 * fold - m.uv(0, i), lift, m.uv(1, i));
  const std::vector<ProximityPair> all = proximity_pairs(x, v0, h, m.F, radius);
  const std::vector<ProximityPair> kept = proximity_pairs(x, v0, h, m.F, radius, &rest);
  std::vector<ProximityPair> want;
  for (const ProximityPair& p : all) {
    const double d0 =
        point_triangle_distance(m.V.col(p.vertex), m.V.col(m.F(0, p.triangle)),
                                m.V.col(m.F(1, p.triangle)), m.V.col(m.F(2, p.triangle)));
    if (d0 >= radius) want.push_back(p);
  }
  EXPECT_GT(want.size(), 50u);         // the layers over each other
  EXPECT_LT(want.size(), all.size());  // and neighbours left out
  expect_same_pairs(kept, want);
  const auto all_ee = edge_proximity_pairs(x, v0, h, topo.edges, radius);
  std::vector<EdgeProximityPair> want_ee;
  for (const EdgeProximityPair& p : all_ee)
    if (segment_segment_distance(m.V.col(topo.edges(0, p.edge_a)), m.V.col(topo.edges(1, p.edge_a)),
                                 m.V.col(topo.edges(0, p.edge_b)),
                                 m.V.col(topo.edges(1, p.edge_b))) >= radius)
      want_ee.push_back(p);
  EXPECT_FALSE(want_ee.empty());
  expect_same_pairs(edge_proximity_pairs(x, v0, h, topo.edges, radius, &rest), want_ee);
  // The smallest distance over the pairs apart at rest (by brute force): the layers near the fold.
  double closest = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < x.cols(); ++i)
    for (Index t = 0; t < m.F.cols(); ++t) {
      const int k0 = m.F(0, t), k1 = m.F(1, t), k2 = m.F(2, t);
      if (k0 == i || k1 == i || k2 == i ||
          point_triangle_distance(m.V.col(i), m.V.col(k0), m.V.col(k1), m.V.col(k2)) < radius)
        continue;
      const double d = point_triangle_distance(x.col(i), x.col(k0), x.col(k1), x.col(k2));
      if (d < radius) closest = std::min(closest, d);
    }
  EXPECT_LE(closest, lift);
  EXPECT_EQ(min_self_distance(x, m.F, radius, &rest), closest);

  // Two pieces with the same (u, v), the second 6 mm over the first: contacts all the same.
  mesh::TriMesh two;
  const Index n = m.vertex_count();
  two.V.resize(3, 2 * n);
  two.V << m.V, m.V.colwise() + Vec3(0, lift, 0);
  two.uv.resize(2, 2 * n);
  two.uv << m.uv, m.uv;
  two.F.resize(3, 2 * m.F.cols());
  two.F << m.F, m.F.array() + static_cast<int>(n);
  const RestLayout rest2 = RestLayout::of(two);
  const Points v2 = Points::Zero(3, 2 * n);
  const auto across = proximity_pairs(two.V, v2, h, two.F, radius, &rest2);
  EXPECT_TRUE(std::any_of(across.begin(), across.end(), [&](const ProximityPair& p) {
    return (p.vertex < n) != (two.F(0, p.triangle) < n);
  }));
  EXPECT_TRUE(std::all_of(across.begin(), across.end(), [&](const ProximityPair& p) {
    return (p.vertex < n) != (two.F(0, p.triangle) < n);  // and no neighbours within a piece
  }));
  EXPECT_NEAR(min_self_distance(two.V, two.F, radius, &rest2), lift, 1e-12);
}

// Edges 4 mm, thickness 5 mm: a vertex is 2.8 mm from triangles of its second ring. Without the
// rest layout the pass takes them for layers and throws the flat sheet out of its plane; with it
// there is nothing to correct.
TEST(SelfCollision, PassLeavesRestNeighboursAlone) {
  const mesh::TriMesh m = flat_sheet(8, 0.004);
  const Eigen::VectorXd inv = Eigen::VectorXd::Ones(m.vertex_count());
  SelfCollider sc(m.F, inv, /*thickness=*/0.005, /*friction=*/0.3, /*sweeps=*/4);
  Points x1 = m.V, v1 = Points::Zero(3, m.vertex_count());
  SelfPairs all;  // without the layout the candidates are the neighbours
  EXPECT_GT(sc.resolve(m.V, x1, v1, 1.0 / 24, {}, &all).pairs, 0);
  ASSERT_FALSE(all.empty());
  EXPECT_GT((x1 - m.V).cwiseAbs().maxCoeff(), 1e-3);
  sc.set_rest_layout(RestLayout::of(m));
  x1 = m.V;
  v1.setZero();
  SelfPairs own;  // with it they are left out of the candidates
  const SelfCollisionStats st = sc.resolve(m.V, x1, v1, 1.0 / 24, {}, &own);
  EXPECT_EQ(st.pairs, 0);
  EXPECT_LT(own.vertex_triangle.size(), all.vertex_triangle.size());
  for (const auto& [i, t] : own.vertex_triangle)
    EXPECT_FALSE(
        sc.rest_layout().vertex_triangle_touching(i, m.F(0, t), m.F(1, t), m.F(2, t), 0.005));
  EXPECT_EQ(x1, m.V);
  // Pairs given to the pass are tested one by one: none of them is corrected.
  Points xp = m.V, vp = v1;
  EXPECT_EQ(sc.project(m.V, xp, vp, {}, all, 4).pairs, 0);
  EXPECT_EQ(xp, m.V);
}

// The neighbour lists of a rest layout hold exactly the pairs for which the layout's tests hold
// (by brute force over every pair), on a sheet whose rest pose is not flat (no (u, v): the layout
// is its vertices) and in two pieces; they are found once per (test, radius, simplices).
TEST(SelfCollision, RestNeighbourListsAreTheTestsPairs) {
  mesh::TriMesh one = flat_sheet(10, 0.004);
  for (Index i = 0; i < one.vertex_count(); ++i)
    one.V(1, i) = 0.003 * std::sin(700 * one.V(0, i)) * std::cos(500 * one.V(2, i));
  mesh::TriMesh m;
  const Index n = one.vertex_count();
  m.V.resize(3, 2 * n);
  m.V << one.V, one.V.colwise() + Vec3(0.01, 0.004, 0);  // a second piece 4 mm over the first
  m.F.resize(3, 2 * one.F.cols());
  m.F << one.F, one.F.array() + static_cast<int>(n);
  const RestLayout rest = RestLayout::of(m);
  const Eigen::Matrix2Xi E = mesh::build_topology(m.F, m.vertex_count()).edges;
  const auto listed = [](const RestLayout::Neighbours& nb, Index k) {
    return std::vector<int>(nb.ids.begin() + nb.start[static_cast<std::size_t>(k)],
                            nb.ids.begin() + nb.start[static_cast<std::size_t>(k) + 1]);
  };
  for (const double radius : {0.005, 0.01}) {
    for (const auto test : {RestLayout::Test::near, RestLayout::Test::touching}) {
      const auto nb = rest.vertex_triangle_neighbours(test, radius, m.F);
      ASSERT_TRUE(nb);
      ASSERT_EQ(nb->start.size(), static_cast<std::size_t>(m.vertex_count()) + 1);
      EXPECT_EQ(rest.vertex_triangle_neighbours(test, radius, m.F), nb);  // kept
      std::size_t across = 0;
      for (Index i = 0; i < m.vertex_count(); ++i) {
        std::vector<int> want;
        for (Index t = 0; t < m.F.cols(); ++t) {
          const int k0 = m.F(0, t), k1 = m.F(1, t), k2 = m.F(2, t);
          if (k0 == i || k1 == i || k2 == i) continue;
          const bool holds =
              test == RestLayout::Test::near
                  ? rest.vertex_triangle_near(static_cast<int>(i), k0, k1, k2, radius)
                  : rest.vertex_triangle_touching(static_cast<int>(i), k0, k1, k2, radius);
          if (holds) want.push_back(static_cast<int>(t));
          if ((i < n) != (k0 < n) &&
              point_triangle_distance(m.V.col(i), m.V.col(k0), m.V.col(k1), m.V.col(k2)) < radius)
            ++across;
        }
        EXPECT_EQ(listed(*nb, i), want) << "vertex " << i;
      }
      EXPECT_GT(nb->ids.size(), static_cast<std::size_t>(m.vertex_count()));
      EXPECT_GT(across, 0u);  // the pieces are that close, and are no neighbours
    }
    const auto ee = rest.edge_neighbours(radius, E);
    ASSERT_TRUE(ee);
    EXPECT_EQ(rest.edge_neighbours(radius, E), ee);
    for (Index e = 0; e < E.cols(); ++e) {
      std::vector<int> want;
      for (Index f = e + 1; f < E.cols(); ++f) {
        const bool common =
            E(0, e) == E(0, f) || E(0, e) == E(1, f) || E(1, e) == E(0, f) || E(1, e) == E(1, f);
        if (!common && rest.edges_near(E(0, e), E(1, e), E(0, f), E(1, f), radius))
          want.push_back(static_cast<int>(f));
      }
      EXPECT_EQ(listed(*ee, e), want) << "edge " << e;
    }
  }
  // Other simplices, other lists; no layout, no lists.
  const Triangles first = m.F.leftCols(one.F.cols());
  const auto part = rest.vertex_triangle_neighbours(RestLayout::Test::near, 0.01, first);
  ASSERT_TRUE(part);
  for (Index i = n; i < m.vertex_count(); ++i) EXPECT_TRUE(listed(*part, i).empty());
  EXPECT_FALSE(RestLayout().vertex_triangle_neighbours(RestLayout::Test::near, 0.01, m.F));
  EXPECT_FALSE(RestLayout().edge_neighbours(0.01, E));
}

// The same fine sheet (25 × 25 squares of 4 mm) falling 1 cm flat onto the ground with
// self-collision on: it lands and lies flat, no pair is corrected and the frames report no
// self-contact.
TEST(SelfCollision, FineSheetOnTheGroundHasNoSelfContact) {
  Scene s;
  s.name = "fine";
  s.mesh = flat_sheet(26, 0.004);
  for (Index i = 0; i < s.mesh.vertex_count(); ++i) s.mesh.V(1, i) = 0.01;
  s.colliders.push_back(Collider{});
  s.frames = 12;
  s.solver.self_collision = true;
  s.solver.self_thickness = 0.005;
  const SimResult r = simulate(s);
  ASSERT_EQ(r.motion.X.cols(), s.frames);
  EXPECT_EQ(corrected_pairs(r), 0);
  for (const auto& f : r.frames)
    EXPECT_EQ(f.min_self_distance, std::numeric_limits<double>::infinity());
  const Points last = frame_points(r.motion.X, s.frames - 1);
  EXPECT_LT(last.row(1).maxCoeff() - last.row(1).minCoeff(), 1e-3);  // flat
  EXPECT_LT(max_edge_strain(s, r), 0.01);
}

}  // namespace
}  // namespace clothmix::sim
