// Collider friction (regularised Coulomb in the solve; docs/simulation.md, "Contacts and
// friction"): what a sheet lying on the ground does under loads below and above μ F_n, a rigid
// slide's stopping distance, and the relaxation of a sheet that lies stretched on the ground.
#include <gtest/gtest.h>

#include <cmath>

#include "clothmix/mesh/grid.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::sim {
namespace {

// A 1 m, n×n cotton sheet lying on the ground at the contact thickness, its positions spread by
// `stretch` about its centre (its rest lengths unchanged), friction μ = 0.5.
Scene sheet_on_ground(int n, double stretch = 0) {
  Scene s;
  s.name = "sheet";
  mesh::GridOptions g;
  g.nx = g.ny = n;
  g.width = g.height = 1.0;
  g.origin = Vec3(-0.5, s.solver.thickness, -0.5);
  s.mesh = mesh::make_grid(g);
  s.mesh.V.row(0) *= 1 + stretch;
  s.mesh.V.row(2) *= 1 + stretch;
  Collider ground;
  ground.friction = 0.5;
  s.colliders.push_back(ground);
  return s;
}

Vec3 centroid(const SimResult& r, Index frame) {
  const Index n = r.motion.X.rows() / 3;
  const Eigen::Map<const Points> x(r.motion.X.col(frame).data(), 3, n);
  return x.rowwise().mean();
}

double max_edge_strain(const Scene& s, const SimResult& r, Index frame) {
  const Index n = s.mesh.vertex_count();
  const Eigen::Map<const Points> x(r.motion.X.col(frame).data(), 3, n);
  double mx = 0;
  for (Index t = 0; t < s.mesh.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = s.mesh.F(k, t), b = s.mesh.F((k + 1) % 3, t);
      const double l0 = (s.mesh.uv.col(a) - s.mesh.uv.col(b)).norm();
      mx = std::max(mx, std::abs((x.col(a) - x.col(b)).norm() / l0 - 1));
    }
  return mx;
}

// Gravity tilted by `degrees` from the ground's normal: the ground is a slope of that angle.
Vec3 slope_gravity(double degrees) {
  const double a = degrees * M_PI / 180;
  return 9.81 * Vec3(std::sin(a), -std::cos(a), 0);
}

// The sheet's elastic forces are orders of magnitude above what friction holds (cotton's stretch
// stiffness against μ ρ g), so a sheet put down 0.6 % stretched — inside the strain limiter's band,
// which does not act — contracts to its rest size where it lies. Sticking contacts (all three
// components prescribed while a per-vertex test held) kept the 0.6 % for good. Measured: largest
// strain 1e-15 after two seconds, centroid moved 0.02 mm.
TEST(Friction, StretchedSheetOnTheGroundRelaxesWhereItLies) {
  Scene s = sheet_on_ground(12, 0.006);
  s.frames = 49;
  const SimResult r = simulate(s);
  EXPECT_NEAR(max_edge_strain(s, r, 0), 0.006, 1e-9);
  EXPECT_LT(max_edge_strain(s, r, 48), 0.0005);
  EXPECT_LT((centroid(r, 48) - centroid(r, 0)).norm(), 1e-3);
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-8);
}

// The 8×8 sheet on the ground sliding along x at 1 m/s, for a second at four steps a frame.
Scene sliding_sheet() {
  Scene s = sheet_on_ground(8);
  s.steps_per_frame = 4;
  s.frames = 25;
  s.initial_velocity = Points::Zero(3, s.mesh.vertex_count());
  s.initial_velocity.row(0).setOnes();
  return s;
}

// The 8×8 sheet on a slope of `degrees`, for two seconds.
Scene sheet_on_slope(double degrees) {
  Scene s = sheet_on_ground(8);
  s.gravity = slope_gravity(degrees);
  s.frames = 49;
  return s;
}

// A sheet sliding at 1 m/s stops after about v² / (2 μ g) = 10.2 cm, as a block would (measured
// 9.6 cm: backward Euler's h v / 2 short).
TEST(Friction, SlidingSheetStopsAfterCoulombsDistance) {
  const SimResult r = simulate(sliding_sheet());
  const double expected = 1.0 / (2 * 0.5 * 9.81);
  const Vec3 moved = centroid(r, 24) - centroid(r, 0);
  EXPECT_NEAR(moved.x(), expected, 0.1 * expected);
  EXPECT_NEAR(moved.z(), 0.0, 1e-4);
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-8);
}

// On a 15° slope (tan 15° = 0.27 < μ) friction holds the sheet: it creeps at most at
// `solver.static_friction_speed` (1 mm/s): measured 0.8 mm over the last 1.5 s.
TEST(Friction, SheetHoldsOnASlopeBelowTheFrictionAngle) {
  const Scene s = sheet_on_slope(15);
  const SimResult r = simulate(s);
  const double moved = (centroid(r, 48) - centroid(r, 12)).norm();
  EXPECT_LT(moved, s.solver.static_friction_speed * 36 / s.fps);
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-6);
}

// On a 40° slope (tan 40° = 0.84 > μ) it slides down with g (sin θ − μ cos θ) = 2.55 m/s²
// (measured 1.256 m in the first second against 1.274 m).
TEST(Friction, SheetSlidesDownASlopeAboveTheFrictionAngle) {
  Scene s = sheet_on_ground(8);
  s.gravity = slope_gravity(40);
  s.steps_per_frame = 4;
  s.frames = 25;
  const SimResult r = simulate(s);
  const double a = 9.81 * (std::sin(40 * M_PI / 180) - 0.5 * std::cos(40 * M_PI / 180));
  const Vec3 moved = centroid(r, 24) - centroid(r, 0);
  EXPECT_NEAR(moved.x(), 0.5 * a * 1.0, 0.05 * 0.5 * a);
  EXPECT_NEAR(moved.z(), 0.0, 1e-4);
}

// With self-collision on and `solver.self_solve_friction`, collider friction is in the solve too,
// except for the contacts the self-collision pass moved lately: a lone sheet, which the pass
// never touches, slides to a stop and holds on a slope as without self-collision, the same bits.
// With the Coulomb clamp after the solve for every contact (false, as before) it moves otherwise
// (by 0.01 % of the 9.6 cm slide; on the slope it holds still where friction in the solve lets
// it creep 1 mm at `static_friction_speed`).
TEST(Friction, SelfCollidingSheetHasFrictionInTheSolve) {
  for (const Scene& base : {sliding_sheet(), sheet_on_slope(15)}) {
    const SimResult plain = simulate(base);
    Scene s = base;
    s.solver.self_collision = true;
    s.solver.self_solve_friction = true;
    const SimResult solved = simulate(s);
    EXPECT_EQ(solved.motion.X, plain.motion.X);
    s.solver.self_solve_friction = false;
    EXPECT_NE(simulate(s).motion.X, plain.motion.X);
  }
}

}  // namespace
}  // namespace clothmix::sim
