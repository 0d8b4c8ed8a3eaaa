// Self-collision: the point–triangle distance, one vertex crossing a triangle, and a sheet that
// falls edge first onto the ground and folds onto itself (layers stay apart with the pass on and
// pass through each other with it off).
#include "clothmix/sim/self_collision.hpp"

#include <gtest/gtest.h>

#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::sim {
namespace {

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
  Triangles F(3, 2);
  F.col(0) << 0, 1, 2;  // the obstacle, in y = 0, normal +y
  F.col(1) << 3, 4, 5;  // the vertex 3 with two far vertices
  Points x0(3, 6);
  x0.col(0) = Vec3(-1, 0, 1);
  x0.col(1) = Vec3(1, 0, 1);
  x0.col(2) = Vec3(0, 0, -1);
  x0.col(3) = Vec3(0, 0.02, 0);
  x0.col(4) = Vec3(5, 5, 5);
  x0.col(5) = Vec3(6, 5, 5);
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
  Triangles F(3, 2);
  F.col(0) << 0, 1, 2;  // the obstacle, in y = 0, normal +y
  F.col(1) << 3, 4, 5;
  Points x0(3, 6);
  x0.col(0) = Vec3(-1, 0, 1);
  x0.col(1) = Vec3(1, 0, 1);
  x0.col(2) = Vec3(0, 0, -1);
  x0.col(3) = Vec3(0, 0.02, 3);  // above the plane, beyond the edge z = 1
  x0.col(4) = Vec3(5, 5, 5);
  x0.col(5) = Vec3(6, 5, 5);
  Points x1 = x0, v1 = Points::Zero(3, 6);
  x1.col(3) = Vec3(0, -0.002, 0.9);  // crossed y = 0 at z ≈ 1.09, now 2 mm under the face
  Eigen::VectorXd inv = Eigen::VectorXd::Ones(6);
  inv.head(3).setZero();
  const double thick = 0.005;
  const SelfCollider sc(F, inv, thick, /*friction=*/0.0, /*sweeps=*/4);
  const auto st = sc.resolve(x0, x1, v1, 1.0 / 24);
  EXPECT_EQ(st.pairs, 1);
  EXPECT_NEAR(x1(1, 3), -thick, 1e-12);  // pushed down to the thickness, not up over the face
  EXPECT_NEAR(st.max_correction, thick - 0.002, 1e-12);
}

// A pinned triangle and a small free one standing on it, its lowest vertex 1 mm above the face:
// the pass lifts that vertex 4 mm (under the 1 cm rejection) and so compresses its 1 cm edges by
// 40 %, after the system's strain check. The step is rejected for that strain, and only for it.
Scene vertex_on_a_face(double max_strain) {
  Scene s;
  s.name = "lift";
  s.mesh.V.resize(3, 6);
  s.mesh.V.col(0) = Vec3(-1, 0, 1);  // the obstacle, in y = 0, normal +y, pinned
  s.mesh.V.col(1) = Vec3(1, 0, 1);
  s.mesh.V.col(2) = Vec3(0, 0, -1);
  s.mesh.V.col(3) = Vec3(0, 0.001, 0);  // 1 mm above the face
  s.mesh.V.col(4) = Vec3(0, 0.011, 0);
  s.mesh.V.col(5) = Vec3(0.01, 0.011, 0);
  s.mesh.F.resize(3, 2);
  s.mesh.F.col(0) << 0, 1, 2;
  s.mesh.F.col(1) << 3, 4, 5;
  s.pins.push_back(PinSet{{0, 1, 2}, {}});
  s.frames = 2;
  s.solver.self_collision = true;
  s.solver.self_strain_check = true;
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

TEST(SelfCollision, FoldingSheetKeepsItsLayersApart) {
  const Scene on = folding_sheet(true);
  const double thick = on.solver.self_thickness;
  const SimResult r_on = simulate(on);
  ASSERT_EQ(r_on.motion.X.cols(), on.frames);
  // It did fold: the pass corrected pairs, and the sheet ends low and compact.
  long pairs = 0;
  for (const auto& f : r_on.frames) pairs += f.self_collision_pairs;
  EXPECT_GT(pairs, 0);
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
// kept apart. 40 × 40: at 24 × 24 and 32 × 32 the sheet does not fold onto itself within 48 frames
// (no pair corrected; the maxima there come from the impact on the sphere), at 40 × 40 the pass
// corrects pairs from frame 7 on. The bound needs `solver.self_strain_check` (off by default, as
// it can halve every step in a tight pile): without it this fails (max 13.4 %: the pass
// re-stretches edges the limiter brought back into the band; 32.6 % before the SGS
// preconditioner), docs/simulation.md "Edge strain with self-collision".
TEST(SelfCollision, DrapeOntoItselfKeepsEdgeStrainBelowTenPercent) {
  Scene s = small_drape_self(40, 48);
  s.solver.self_strain_check = true;
  const SimResult r = simulate(s);
  ASSERT_EQ(r.motion.X.cols(), s.frames);
  long pairs = 0;
  for (const auto& f : r.frames) pairs += f.self_collision_pairs;
  EXPECT_GT(pairs, 0);  // it did fold onto itself
  const double thick = s.solver.self_thickness;
  EXPECT_GE(min_self_distance_over(s, r, 4 * thick), 0.5 * thick);
  EXPECT_LT(max_edge_strain(s, r), 0.10);
}

}  // namespace
}  // namespace clothmix::sim
