// The assembled system and the simulator on small scenes: symmetric system, zero force at rest and
// under rigid motion, pins exact, contact, determinism, divergence handling.
#include "clothmix/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "sim/detail/system.hpp"

namespace clothmix::sim {
namespace {

Scene small_sheet(int n = 6, double height = 1.0) {
  Scene s;
  s.name = "sheet";
  mesh::GridOptions g;
  g.nx = g.ny = n;
  g.width = g.height = 1.0;
  g.origin = Vec3(-0.5, height, -0.5);
  s.mesh = mesh::make_grid(g);
  s.frames = 12;
  return s;
}

TEST(ClothSystem, SystemMatrixIsSymmetricAndPositiveDefinite) {
  Scene s = small_sheet(5);
  s.wind.velocity = Vec3(3, 0, 1);
  s.wind.gust_amplitude = 0.5;
  detail::ClothSystem sys(s);
  Rng rng(31);
  Points x = s.mesh.V, v = Points::Zero(3, x.cols());
  for (Index i = 0; i < x.cols(); ++i) {
    x.col(i) += 0.03 * Vec3(rng.normal(), rng.normal(), rng.normal());
    v.col(i) = Vec3(rng.normal(), rng.normal(), rng.normal());
  }
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b;
  sys.assemble(x, v, 0.3, 1.0 / 24, A, b);
  const Eigen::MatrixXd D(A);
  EXPECT_LT((D - D.transpose()).norm(), 1e-12 * D.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(ClothSystem, NoInternalForceAtRestOrUnderRigidMotion) {
  Scene s = small_sheet(5);
  s.gravity.setZero();
  s.wind.air_density = 0;
  detail::ClothSystem sys(s);
  const Points v = Points::Zero(3, s.mesh.vertex_count());
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b, f;
  sys.assemble(s.mesh.V, v, 0, 0.01, A, b, &f);
  EXPECT_LT(f.norm(), 1e-9);
  const Mat3 rot = Eigen::AngleAxisd(1.1, Vec3(0.3, 1, -0.2).normalized()).toRotationMatrix();
  const Points moved = (rot * s.mesh.V).colwise() + Vec3(2, -1, 0.5);
  sys.assemble(moved, v, 0, 0.01, A, b, &f);
  EXPECT_LT(f.norm(), 1e-9);
  // A rigid translation velocity is not damped.
  const Points vt = Vec3(1, 2, 3).replicate(1, s.mesh.vertex_count());
  sys.assemble(moved, vt, 0, 0.01, A, b, &f);
  EXPECT_LT(f.norm(), 1e-9);
}

// A sheet that landed 10 % shorter than it is (a tilted sheet stuck where each row touched down),
// every vertex held by static friction: with `limiter_held_weight` 0 the strain limiter can move
// none of them and the edges stay 10 % short; with the default the held contacts yield and the
// limiter brings every edge back into the band. Weight 1 is exactly an unheld vertex.
TEST(ClothSystem, StrainLimiterMovesHeldContactsWithTheirWeight) {
  Scene s = small_sheet(6);
  Points squeezed = s.mesh.V;
  squeezed.row(0) *= 0.9;
  const std::vector<char> all_held(static_cast<std::size_t>(squeezed.cols()), 1);
  const double limit = s.material.strain_limit;
  const auto limited = [&](double weight, const std::vector<char>* held) {
    Scene t = s;
    t.solver.limiter_held_weight = weight;
    detail::ClothSystem sys(t);
    Points x = squeezed;
    sys.limit_strain(x, limit, t.solver.strain_limit_sweeps, held);
    return std::pair{x, sys.max_strain(x)};
  };
  EXPECT_NEAR(limited(0.0, &all_held).second, 0.1, 1e-9);
  const auto [x_default, strain_default] = limited(Scene{}.solver.limiter_held_weight, &all_held);
  EXPECT_LT(strain_default, (1 + 0.25) * limit + 1e-12);
  EXPECT_GT((x_default - squeezed).norm(), 0.0);
  const auto [x_one, strain_one] = limited(1.0, &all_held);
  const auto [x_free, strain_free] = limited(1.0, nullptr);
  EXPECT_EQ(x_one, x_free);
  EXPECT_EQ(strain_one, strain_free);
}

// Over-relaxed projections (solver.strain_limit_relaxation): a free 33×33 sheet squeezed 10 %
// along x (a sheet landed shorter than it is) and crumpled by a millimetre: the fine sweeps with
// plain projections move the length error about an edge a sweep and are still over 1.25 % after
// the default 192 sweeps (1.26 %); over-relaxed they reach a quarter of the limit within 128
// (0.83 %: converged). An edge at a held contact is projected plainly, so a sheet whose every
// vertex is held is limited bit for bit as without relaxation.
TEST(ClothSystem, OverRelaxedLimiterConvergesInFewerSweeps) {
  Scene s = small_sheet(33);
  Points squeezed = s.mesh.V;
  squeezed.row(0) *= 0.9;
  for (Index i = 0; i < squeezed.cols(); ++i) {
    const double k = static_cast<double>(i);
    squeezed.col(i) +=
        0.0012 * Vec3(std::sin(1.7 * k), std::sin(2.3 * k + 1), std::sin(0.9 * k + 2));
  }
  const double limit = s.material.strain_limit;
  const auto limited = [&](double omega, int sweeps, const std::vector<char>* held) {
    Scene t = s;
    t.solver.strain_limit_relaxation = omega;
    t.solver.strain_limit_levels = 0;  // fine sweeps only
    detail::ClothSystem sys(t);
    Points x = squeezed;
    sys.limit_strain(x, limit, sweeps, held);
    return std::pair{x, sys.max_strain(x)};
  };
  ASSERT_GT(detail::ClothSystem(s).max_strain(squeezed), 0.09);
  const double band = (1 + 0.25) * limit + 1e-12;
  EXPECT_GT(limited(1.0, 192, nullptr).second, band);
  EXPECT_LT(limited(1.9, 128, nullptr).second, band);
  const std::vector<char> all_held(static_cast<std::size_t>(squeezed.cols()), 1);
  EXPECT_EQ(limited(1.9, 192, &all_held).first, limited(1.0, 192, &all_held).first);
}

// A 4 m strip of 256 edges pinned at its right end and stretched 4 % along its length: the
// Gauss–Seidel sweeps move the length error about one edge per sweep against the edge order, so
// 192 of them leave the far end out of the band; the coarse levels (the default) shorten the
// strip's lines as a whole and bring every edge back within a quarter of the limit.
TEST(ClothSystem, StrainLimiterCoarseLevelsShortenALongStrip) {
  Scene s;
  s.name = "strip";
  mesh::GridOptions g;
  g.nx = 257;
  g.ny = 3;
  g.width = 4.0;
  g.height = 2.0 * g.width / (g.nx - 1);
  s.mesh = mesh::make_grid(g);
  PinSet pin;
  for (int j = 0; j < g.ny; ++j) pin.vertices.push_back(j * g.nx + g.nx - 1);
  s.pins.push_back(pin);
  Points stretched = s.mesh.V;
  stretched.row(0) = (stretched.row(0).array() - g.width) * 1.04 + g.width;
  const double limit = s.material.strain_limit;
  const auto limited = [&](int levels) {
    Scene t = s;
    t.solver.strain_limit_levels = levels;
    detail::ClothSystem sys(t);
    Points x = stretched;
    sys.limit_strain(x, limit, t.solver.strain_limit_sweeps);
    for (int v : pin.vertices) EXPECT_EQ(x.col(v), stretched.col(v));
    return sys.max_strain(x);
  };
  EXPECT_GT(limited(0), 2 * limit);
  EXPECT_LT(limited(Scene{}.solver.strain_limit_levels), (1 + 0.25) * limit + 1e-12);
}

// The 8×8 vertices at the top of the 64×64 flag's pole as its solve left them at t = 4.79 s
// (`clothmix_sim_bench --frames 120 --res 64 --scenes flag --pin-ramp 0`: the first step retried
// for strain), m from the top pinned vertex, row after row from the top, the pole's column first.
// The wind's load left the top hem's first edge 12.1 % long. The patch's other sides are pinned
// where they were, as the sheet beyond them held them. The limiter's sweeps with equal weights
// settle with the hem's first edges over 10 % (the step was retried for that at every step size
// down to h/8); with the vertices next to the pins heavier (`limiter_pin_ramp`, the default)
// they reach well below it.
TEST(ClothSystem, StrainLimiterWeighsTheVerticesNearThePinsHeavier) {
  constexpr int kSide = 8;
  const double solved[kSide * kSide][3] = {
      0.0000000,  0.0000000,  0.0000000,  0.0345116,  -0.0053270, 0.0069197,  0.0643169,
      -0.0172611, 0.0189769,  0.0927925,  -0.0289624, 0.0312712,  0.1198568,  -0.0425913,
      0.0436822,  0.1463472,  -0.0564685, 0.0562893,  0.1729698,  -0.0700494, 0.0685085,
      0.1992645,  -0.0839460, 0.0807356,  0.0000000,  -0.0190476, 0.0000000,  0.0324117,
      -0.0239143, 0.0022795,  0.0639833,  -0.0323168, 0.0070651,  0.0933036,  -0.0424267,
      0.0175260,  0.1221340,  -0.0531442, 0.0279182,  0.1487945,  -0.0666386, 0.0402725,
      0.1752835,  -0.0800713, 0.0524875,  0.2010538,  -0.0944973, 0.0649748,  0.0000000,
      -0.0380952, 0.0000000,  0.0292651,  -0.0415095, 0.0097398,  0.0590287,  -0.0499269,
      0.0131882,  0.0888485,  -0.0606663, 0.0136236,  0.1179606,  -0.0707046, 0.0216714,
      0.1472083,  -0.0814681, 0.0283332,  0.1742450,  -0.0941066, 0.0396339,  0.2017105,
      -0.1064449, 0.0500964,  0.0000000,  -0.0571429, 0.0000000,  0.0307559,  -0.0576995,
      -0.0008249, 0.0533439,  -0.0674642, 0.0185116,  0.0830409,  -0.0775528, 0.0205910,
      0.1109242,  -0.0824078, 0.0350267,  0.1398390,  -0.0948684, 0.0397877,  0.1668642,
      -0.1116839, 0.0387460,  0.1955651,  -0.1238599, 0.0453734,  0.0000000,  -0.0761905,
      0.0000000,  0.0302062,  -0.0755239, -0.0087269, 0.0569478,  -0.0821943, 0.0066921,
      0.0766417,  -0.0938072, 0.0282837,  0.1062334,  -0.1008818, 0.0365755,  0.1329274,
      -0.1071729, 0.0526744,  0.1607334,  -0.1227632, 0.0530753,  0.1875504,  -0.1398831,
      0.0519022,  0.0000000,  -0.0952381, 0.0000000,  0.0288246,  -0.0944521, -0.0128580,
      0.0587620,  -0.0984586, -0.0034402, 0.0814217,  -0.1079656, 0.0164442,  0.1009410,
      -0.1190720, 0.0385832,  0.1292787,  -0.1258549, 0.0508154,  0.1549844,  -0.1332741,
      0.0679725,  0.1820270,  -0.1500620, 0.0671071,  0.0000000,  -0.1142857, 0.0000000,
      0.0273371,  -0.1134786, -0.0160794, 0.0582740,  -0.1165430, -0.0099333, 0.0852701,
      -0.1230587, 0.0053265,  0.1028692,  -0.1352502, 0.0287395,  0.1251333,  -0.1443931,
      0.0492934,  0.1519877,  -0.1517949, 0.0642691,  0.1766651,  -0.1600746, 0.0824818,
      0.0000000,  -0.1333333, 0.0000000,  0.0260133,  -0.1326119, -0.0181731, 0.0575614,
      -0.1347091, -0.0160352, 0.0864350,  -0.1397752, -0.0039856, 0.1071036,  -0.1501396,
      0.0176505,  0.1255411,  -0.1614470, 0.0408193,  0.1487802,  -0.1702126, 0.0605119,
      0.1739123,  -0.1784503, 0.0779571};
  Scene s;
  s.name = "pole";
  mesh::GridOptions g;
  g.nx = g.ny = kSide;
  g.width = (kSide - 1) * 2.0 / 63;
  g.height = (kSide - 1) * 1.2 / 63;
  g.plane = mesh::GridPlane::XY;
  g.origin = Vec3::Zero();
  s.mesh = mesh::make_grid(g);
  ASSERT_NEAR((s.mesh.V.col(kSide) - Vec3(0, -1.2 / 63, 0)).norm(), 0.0, 1e-12);
  PinSet pin;
  Points x(3, kSide * kSide);
  for (int r = 0; r < kSide; ++r)
    for (int c = 0; c < kSide; ++c) {
      const int i = r * kSide + c;
      x.col(i) = Vec3(solved[i][0], solved[i][1], solved[i][2]);
      if (c == 0 || c == kSide - 1 || r == kSide - 1) pin.vertices.push_back(i);
    }
  s.pins.push_back(pin);
  const auto limited = [&](int ramp) {
    Scene t = s;
    t.solver.limiter_pin_ramp = ramp;
    detail::ClothSystem sys(t);
    Points y = x;
    sys.limit_strain(y, t.material.strain_limit, t.solver.strain_limit_sweeps);
    for (int v : pin.vertices) EXPECT_EQ(y.col(v), x.col(v));
    return sys.max_strain(y);
  };
  EXPECT_GT(detail::ClothSystem(s).max_strain(x), 0.12);
  EXPECT_GT(limited(0), s.material.max_strain);
  EXPECT_LT(limited(Scene{}.solver.limiter_pin_ramp), 0.9 * s.material.max_strain);
}

TEST(ClothSimulator, AnimatedPinsFollowTheirPathExactly) {
  Scene s = small_sheet(6, 2.0);
  PinSet p;
  p.vertices = {0, 5};
  p.path.keys = {{0.0, Vec3::Zero()}, {0.5, Vec3(0.3, 0.2, 0)}};
  p.path.amplitude = Vec3(0, 0, 0.1);
  p.path.frequency = 1.0;
  s.pins.push_back(p);
  ClothSimulator sim(s);
  for (int f = 1; f <= 8; ++f) {
    sim.step();
    for (int vi : p.vertices) {
      const Vec3 expected = s.mesh.V.col(vi) + p.path.offset(sim.time());
      EXPECT_EQ(sim.positions().col(vi), expected) << "frame " << f;
    }
  }
}

TEST(ClothSimulator, ClothAtRestOnTheGroundStaysAbove) {
  Scene s = small_sheet(6, 0.002);
  s.colliders.push_back(Collider{});
  s.frames = 24;
  const SimResult r = simulate(s);
  for (Index f = 0; f < r.motion.X.cols(); ++f)
    for (Index i = 0; i < s.mesh.vertex_count(); ++i)
      EXPECT_GE(r.motion.X(3 * i + 1, f), 0.0) << "frame " << f << " vertex " << i;
  // And it stays at rest: a vertex left exactly at the contact thickness stays in contact (it used
  // to fall free for a step and be pushed back, keeping about 2e-4 J after one second).
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-8);
  EXPECT_NEAR(r.frames.back().min_collider_distance, s.solver.thickness, 1e-6);
}

// The step forms the constraint impulse A Δv − b only on the contacts' rows; each contact's
// normal force must be the full product's row, bit for bit (a tilted, stretched sheet landing on
// the ground with wind, so the rows mix every kind of block).
TEST(ClothSystem, ContactForceIsTheFullProductsRow) {
  Scene s = small_sheet(7, 0.004);
  s.colliders.push_back(Collider{});
  s.wind.velocity = Vec3(3, 0, 1);
  detail::ClothSystem sys(s);
  Rng rng(5);
  Points x = s.mesh.V, v = Points::Zero(3, x.cols());
  for (Index i = 0; i < x.cols(); ++i) {
    x.col(i) += Vec3(0.02 * rng.normal(), 0.01 * x(0, i) + 0.002 * rng.uniform(), 0.0);
    x(0, i) *= 1.05;
    v.col(i) = Vec3(0.3 * rng.normal(), -1.0 + 0.2 * rng.normal(), 0.3 * rng.normal());
  }
  const double h = 1.0 / 48;
  const auto out = sys.step(x, v, 0.1, h);
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b;
  sys.assemble(x, v, 0.1, h, A, b);
  const Eigen::VectorXd full = A * out.dv - b;
  int contacts = 0, pressing = 0;
  for (Index i = 0; i < x.cols(); ++i) {
    if (out.normal_force(i) == 0) continue;
    ++contacts;
    if (out.normal_force(i) > 0) ++pressing;
    EXPECT_EQ(out.normal_force(i), full(3 * i + 1) / h) << "vertex " << i;  // ground: n = +y
  }
  EXPECT_GT(contacts, 10);
  EXPECT_GT(pressing, 0);
}

TEST(ClothSimulator, SameSceneGivesTheSameBits) {
  Scene s = small_sheet(6, 1.0);
  s.wind.velocity = Vec3(4, 0, 1);
  s.wind.gust_amplitude = 0.5;
  s.wind.turbulence = 0.3;
  s.pins.push_back(PinSet{{0, 1, 2, 3, 4, 5}, {}});
  s.frames = 10;
  const SimResult a = simulate(s), b = simulate(s);
  EXPECT_EQ(a.motion.X, b.motion.X);
  s.wind.seed = 2;
  const SimResult c = simulate(s);
  EXPECT_NE(a.motion.X, c.motion.X);
}

TEST(ClothSimulator, EveryPreconditionerGivesTheSameMotionAndRepeatableBits) {
  Scene s = small_sheet(18, 1.0);  // 324 vertices: a two-level multigrid
  s.wind.velocity = Vec3(4, 0, 1);
  s.pins.push_back(PinSet{{0, 1, 2, 3, 4, 5, 6, 7}, {}});
  s.frames = 4;
  s.solver.cg_tolerance = 1e-9;
  s.solver.cg_max_iterations = 5000;
  // Plain limiter projections: over-relaxed, the limiter turns the solves' 1e-9 differences into
  // 1.2e-5 m (which edges end a sweep just outside the band), and this test is of the solves.
  s.solver.strain_limit_relaxation = 1.0;
  s.solver.preconditioner = PreconditionerType::BlockJacobi;
  const SimResult ref = simulate(s);
  for (const auto kind : {PreconditionerType::Multigrid, PreconditionerType::Cholesky,
                          PreconditionerType::IncompleteCholesky}) {
    s.solver.preconditioner = kind;
    const SimResult a = simulate(s), b = simulate(s);
    EXPECT_EQ(a.motion.X, b.motion.X);
    EXPECT_LT((a.motion.X - ref.motion.X).cwiseAbs().maxCoeff(), 1e-5);
  }
}

// The multigrid hierarchy is rebuilt for every step's matrix (a stale one cost the 128×128 flag
// 5–8× the CG iterations), whatever refactor_interval / refactor_iterations say: the motion is
// the same bits with a rebuild forced on every step and with the refresh rules that would keep a
// hierarchy for up to 8 steps.
TEST(ClothSimulator, MultigridIsRebuiltOnEveryStep) {
  Scene s = small_sheet(24, 1.0);  // 576 vertices: a two-level multigrid
  s.wind.velocity = Vec3(6, 0, 1.5);
  s.wind.gust_amplitude = 0.5;
  s.wind.turbulence = 0.35;
  for (int i = 0; i < 24; ++i) s.pins.push_back(PinSet{{i}, {}});
  s.frames = 6;
  s.solver.preconditioner = PreconditionerType::Multigrid;
  s.solver.refactor_interval = 0;  // every step
  const SimResult every = simulate(s);
  s.solver.refactor_interval = 8;
  s.solver.refactor_iterations = 100000;
  const SimResult kept = simulate(s);
  EXPECT_EQ(every.motion.X, kept.motion.X);
  int its = 0;
  for (std::size_t f = 1; f < kept.frames.size(); ++f) its += kept.frames[f].cg_iterations;
  EXPECT_GT(its, 0);
}

// The exceptions: while a solve with the hierarchy takes at most two CG iterations under the
// same filters (a sheet falling freely, its warm-started CG converging in 1–5), it is kept (and
// while its matrix stays put, next test); a sheet blown by gusts and pinned needs more and gets a
// new one on every step.
TEST(ClothSystem, MultigridIsKeptWhileItsSolvesTakeOneOrTwoIterations) {
  Scene s = small_sheet(24, 2.0);  // falling freely in still air
  s.solver.preconditioner = PreconditionerType::Multigrid;
  {
    detail::ClothSystem sys(s);
    Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
    Eigen::VectorXd accel;
    int expected = 0, last = 0;
    for (int k = 0; k < 8; ++k) {
      const double h = 1.0 / 24;
      const Eigen::VectorXd guess = accel.size() ? Eigen::VectorXd(accel * h) : Eigen::VectorXd();
      auto r = sys.step(x, v, h * k, h, nullptr, accel.size() ? &guess : nullptr);
      ASSERT_TRUE(r.acceptable()) << r.problem;
      if (k == 0 || last > 2) ++expected;  // built on the first step and after a solve over 2
      EXPECT_EQ(sys.preconditioner_builds(), expected) << "step " << k;
      last = r.cg_iterations;
      accel = r.dv / h;
      x = r.x;
      v = r.v;
    }
    EXPECT_LT(expected, 8);  // kept at least once
  }
  s.wind.velocity = Vec3(6, 0, 1.5);
  s.wind.gust_amplitude = 0.5;
  s.wind.turbulence = 0.35;
  for (int i = 0; i < 24; ++i) s.pins.push_back(PinSet{{i}, {}});
  detail::ClothSystem sys(s);
  Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
  for (int k = 0; k < 6; ++k) {
    auto r = sys.step(x, v, k / 24.0, 1.0 / 24);
    ASSERT_TRUE(r.acceptable()) << r.problem;
    EXPECT_GT(r.cg_iterations, 2);
    x = r.x;
    v = r.v;
  }
  EXPECT_EQ(sys.preconditioner_builds(), 6);
}

// A sheet lying on the ground, stretched 0.4 % in its plane, relaxes where it lies: its filtered
// matrix hardly changes from step to step, so the multigrid is kept although its solves take 3–9
// iterations (the rule before rebuilt it after every such solve: one build per step here); the
// pinned sheet in gusts above, whose matrix moves by far more than 1 % a step, still gets one build
// per step. (Unstretched, the sheet lies still and its solves stop at once: the next test.)
TEST(ClothSystem, MultigridIsKeptWhileTheSheetRestsOnTheGround) {
  Scene s = small_sheet(24, 0.0);  // 576 vertices: a two-level multigrid
  s.colliders.push_back(Collider{});
  s.solver.preconditioner = PreconditionerType::Multigrid;
  for (Index i = 0; i < s.mesh.vertex_count(); ++i) s.mesh.V(1, i) = s.solver.thickness;
  detail::ClothSystem sys(s);
  Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
  x.row(0) *= 1.004;
  x.row(2) *= 1.004;
  Eigen::VectorXd accel, normal_force;
  const double h = 1.0 / 24;
  int kept_after_slow = 0, last = 0, builds = 0;
  for (int k = 0; k < 16; ++k) {
    const Eigen::VectorXd guess = accel.size() ? Eigen::VectorXd(accel * h) : Eigen::VectorXd();
    auto r = sys.step(x, v, h * k, h, normal_force.size() ? &normal_force : nullptr,
                      accel.size() ? &guess : nullptr);
    ASSERT_TRUE(r.acceptable()) << r.problem;
    EXPECT_LE(r.cg_iterations, 10) << "step " << k;  // the kept hierarchy still preconditions
    if (k > 0 && last > 2 && sys.preconditioner_builds() == builds) ++kept_after_slow;
    builds = sys.preconditioner_builds();
    last = r.cg_iterations;
    accel = r.dv / h;
    normal_force = r.normal_force;
    x = r.x;
    v = r.v;
  }
  EXPECT_GE(kept_after_slow, 8);  // kept after solves of 3+ iterations
  EXPECT_LE(builds, 4);
  EXPECT_LT(sys.kinetic_energy(v), 1e-6);  // and the sheet did rest
}

// The system step's `clamped` mask (self-collision runs, `solver.self_solve_friction`): no vertex
// clamped is the step without self-collision (friction in the solve), every vertex clamped is the
// self-collision step of before (the Coulomb clamp after the solve for every contact), bit for
// bit; half clamped is neither. A sheet sliding over the ground at 1 m/s, lying on it since the
// first step, so its contacts press and have friction from the second on.
TEST(ClothSystem, ClampedContactsKeepTheCoulombClampTheOthersFrictionInTheSolve) {
  Scene plain = small_sheet(8, 0.0);
  plain.colliders.push_back(Collider{});
  plain.colliders.back().friction = 0.5;
  for (Index i = 0; i < plain.mesh.vertex_count(); ++i) plain.mesh.V(1, i) = plain.solver.thickness;
  Scene self = plain;
  self.solver.self_collision = true;
  self.solver.self_repulsion = false;  // no pair is close: only the friction differs
  const detail::ClothSystem sys_plain(plain), sys_self(self);
  const auto n = static_cast<std::size_t>(plain.mesh.vertex_count());
  const std::vector<char> none(n, 0), all(n, 1);
  std::vector<char> half(n, 0);
  for (std::size_t i = 0; i < n; i += 2) half[i] = 1;
  const auto run = [&](const detail::ClothSystem& sys, const std::vector<char>* mask) {
    Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
    v.row(0).setOnes();
    Eigen::VectorXd normal_force;
    const double h = 1.0 / 96;
    for (int k = 0; k < 6; ++k) {
      auto r =
          sys.step(x, v, h * k, h, normal_force.size() ? &normal_force : nullptr, nullptr, mask);
      EXPECT_TRUE(r.acceptable()) << r.problem;
      normal_force = r.normal_force;
      x = r.x;
      v = r.v;
    }
    return v;
  };
  const Points solved = run(sys_plain, nullptr), clamp = run(sys_self, nullptr);
  EXPECT_EQ(run(sys_self, &none), solved);
  EXPECT_EQ(run(sys_self, &all), clamp);
  EXPECT_NE(solved, clamp);
  const Points mixed = run(sys_self, &half);
  EXPECT_NE(mixed, solved);
  EXPECT_NE(mixed, clamp);
}

// A sheet lying still on the ground: the right-hand side of its solve is round-off, and the CG
// stops at once on the absolute test (`PcgOptions::absolute`) instead of running 3–5 iterations
// to shrink the round-off by the relative tolerance; the sheet stays where it lies.
TEST(ClothSystem, SheetLyingStillTakesNoCgIterations) {
  for (const auto kind :
       {PreconditionerType::SymmetricGaussSeidel, PreconditionerType::Multigrid}) {
    Scene s = small_sheet(24, 0.0);
    s.colliders.push_back(Collider{});
    s.solver.preconditioner = kind;
    for (Index i = 0; i < s.mesh.vertex_count(); ++i) s.mesh.V(1, i) = s.solver.thickness;
    detail::ClothSystem sys(s);
    const Points x0 = sys.pinned_start_positions();
    Points x = x0, v = Points::Zero(3, x.cols());
    Eigen::VectorXd normal_force;
    const double h = 1.0 / 24;
    int iterations = 0;
    for (int k = 0; k < 24; ++k) {
      auto r = sys.step(x, v, h * k, h, normal_force.size() ? &normal_force : nullptr);
      ASSERT_TRUE(r.acceptable()) << r.problem;
      iterations += r.cg_iterations;
      normal_force = r.normal_force;
      x = r.x;
      v = r.v;
    }
    EXPECT_EQ(iterations, 0) << static_cast<int>(kind);
    EXPECT_LT((x - x0).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(sys.kinetic_energy(v), 1e-12);
  }
}

// solver.late_contacts: a sheet 1 cm above the thickness over the ground, at rest, has no contact
// at the start of the step (none is within the thickness, none moves towards it), and gravity
// carries it g h² ≈ 1.7 cm down in a step of 1/24 s, into the ground. Made contacts after the
// first solve, its vertices land at the thickness; without, the push-out after the step leaves
// them on the ground's surface, inside the thickness.
TEST(ClothSystem, LateContactsLandVerticesTheSolveCarriedIntoTheGround) {
  for (const bool late : {true, false}) {
    Scene s = small_sheet(6, 0.0);
    s.colliders.push_back(Collider{});
    s.solver.late_contacts = late;
    const double thick = s.solver.thickness;
    for (Index i = 0; i < s.mesh.vertex_count(); ++i) s.mesh.V(1, i) = thick + 0.01;
    detail::ClothSystem sys(s);
    const Points x = sys.pinned_start_positions();
    const Points v = Points::Zero(3, x.cols());
    const auto r = sys.step(x, v, 0.0, 1.0 / 24, nullptr);
    ASSERT_TRUE(r.acceptable()) << r.problem;
    EXPECT_EQ(r.late_contacts, late ? x.cols() : 0);
    EXPECT_EQ(r.landing, late);
    for (Index i = 0; i < x.cols(); ++i) {
      EXPECT_NEAR(r.x(1, i), late ? thick : 0.0, 1e-9) << i;
      EXPECT_NEAR(r.v(1, i), 0.0, 1e-9) << i;  // the velocity into the ground spent either way
    }
  }
}

TEST(ClothSimulator, DivergenceReportsTheFrameAndCanKeepPartialFrames) {
  Scene s = small_sheet(5, 1.0);
  s.solver.max_speed = 0.5;  // free fall exceeds this after a few frames
  s.solver.max_halvings = 2;
  s.frames = 40;
  try {
    simulate(s);
    FAIL() << "expected SimulationDiverged";
  } catch (const SimulationDiverged& e) {
    EXPECT_GT(e.frame(), 1);
    EXPECT_NE(e.cause().find("speed"), std::string::npos) << e.cause();
  }
  SimulateOptions o;
  o.keep_partial = true;
  const SimResult r = simulate(s, o);
  EXPECT_TRUE(r.diverged);
  EXPECT_EQ(r.motion.X.cols(), r.diverged_frame);
  EXPECT_EQ(static_cast<Index>(r.frames.size()), r.motion.X.cols());
}

TEST(ClothSimulator, StepIsHalvedWhenStrainExceedsTheLimit) {
  Scene s = small_sheet(5, 1.0);
  s.pins.push_back(PinSet{{0, 4}, {}});
  s.material.strain_limit = 0;
  s.material.max_strain = 1e-4;
  s.solver.max_halvings = 2;
  s.frames = 4;
  const SimResult r = simulate(s);  // at the floor the step is accepted
  int retries = 0;
  for (const auto& f : r.frames) {
    retries += f.retries;
    // Every retry is counted under its cause, and here the cause is the strain.
    EXPECT_EQ(f.retry_causes.strain, f.retries);
    EXPECT_EQ(f.retry_causes.cg + f.retry_causes.collider + f.retry_causes.unstable +
                  f.retry_causes.self_collision + f.retry_causes.crossing,
              0);
  }
  EXPECT_GT(retries, 0);
  EXPECT_GT(r.frames.back().steps, 1);
  const auto j = nlohmann::json::parse(sidecar_json(s, r));
  EXPECT_EQ(j["summary"]["retries"], retries);
  EXPECT_EQ(j["summary"]["retry_causes"], nlohmann::json({{"strain", retries}}));
  EXPECT_EQ(j["frames"][0]["retry_causes"], nlohmann::json::object());
}

// solver.carry_substeps: every whole or half step of this pinned sheet is over its strain bound,
// so each is redone down to the floor (quarter steps), where it is kept. Without the key every
// frame tries its whole step first (three retries a frame); with it, the frame after one that
// redid steps starts at the quarter steps it took (no retry), and the one after that, a level up,
// tries half steps again (two retries).
TEST(ClothSimulator, SubStepsAreCarriedToTheNextFrame) {
  for (const bool carry : {false, true}) {
    Scene s = small_sheet(5, 1.0);
    s.pins.push_back(PinSet{{0, 4}, {}});
    s.material.strain_limit = 0;
    s.material.max_strain = 1e-4;
    s.solver.max_halvings = 2;
    s.solver.carry_substeps = carry;
    s.frames = 6;
    const SimResult r = simulate(s);
    for (std::size_t f = 1; f < r.frames.size(); ++f) {
      SCOPED_TRACE(testing::Message() << "carry " << carry << ", frame " << f);
      EXPECT_EQ(r.frames[f].steps, 4);
      const int expected = !carry || f == 1 ? 3 : (f % 2 == 0 ? 0 : 2);
      EXPECT_EQ(r.frames[f].retries, expected);
      EXPECT_EQ(r.frames[f].retry_causes.strain, r.frames[f].retries);
    }
    const auto j = nlohmann::json::parse(sidecar_json(s, r));
    EXPECT_EQ(j["solver"]["carry_substeps"], carry);
  }
}

TEST(ClothSimulator, ProgressCallbackCanCancel) {
  Scene s = small_sheet(4, 1.0);
  int calls = 0;
  SimulateOptions o;
  o.progress = [&](const ProgressEvent& e) {
    EXPECT_EQ(e.stage, "simulate");
    return ++calls < 3;
  };
  EXPECT_THROW(simulate(s, o), Cancelled);
  EXPECT_EQ(calls, 3);
}

TEST(Sidecar, RecordsParametersAndPerFrameStatistics) {
  Scene s = small_sheet(4, 0.5);
  s.colliders.push_back(Collider{});
  s.frames = 3;
  const SimResult r = simulate(s);
  const std::string j = sidecar_json(s, r, "out.pc2");
  for (const char* key : {"\"material\"", "\"stretch_stiffness_N_m\"", "\"frames\"",
                          "\"cg_iterations\"", "\"max_strain\"", "\"min_collider_distance\"",
                          "\"kinetic_energy\"", "\"seconds_per_frame\"", "\"out.pc2\""})
    EXPECT_NE(j.find(key), std::string::npos) << key;
  EXPECT_EQ(j.find("\"min_self_distance\""), std::string::npos);
  s.solver.self_collision = true;
  const std::string js = sidecar_json(s, simulate(s));
  for (const char* key :
       {"\"self_collision_pairs\"", "\"min_self_distance\"", "\"self_thickness\""})
    EXPECT_NE(js.find(key), std::string::npos) << key;
  // The late contacts (solver.late_contacts) per frame and in all: a sheet at rest 1 cm above the
  // thickness has every vertex made one in its first step.
  Scene low = small_sheet(4, 0.0);
  low.colliders.push_back(Collider{});
  for (Index i = 0; i < low.mesh.vertex_count(); ++i)
    low.mesh.V(1, i) = low.solver.thickness + 0.01;
  low.frames = 3;
  const SimResult rl = simulate(low);
  const auto jl = nlohmann::json::parse(sidecar_json(low, rl));
  EXPECT_EQ(jl["solver"]["late_contacts"], true);
  EXPECT_EQ(jl["frames"][1]["late_contacts"], 16);
  long total = 0;
  for (const auto& f : jl["frames"]) total += f["late_contacts"].get<long>();
  EXPECT_EQ(jl["summary"]["late_contacts"], total);
}

// A sheet resting on a sphere keeps its contacts from step to step once it has settled. A contact
// the solve found pulling is let go; caught again the next step by the 1 % band above the
// thickness after lifting by a few micrometres (a compressed sheet on a curved collider), its
// target — the thickness — pulled it back down, it pulled and was let go again: in and out of
// contact on every other step (the 128×128 drape at rest: 111–144 vertices a step). This 32×32
// sheet changed 103 contacts over the 24 steps checked (up to 6 a step) before, 8 now.
TEST(ClothSystem, SheetRestingOnASphereKeepsItsContacts) {
  Scene s;
  mesh::GridOptions g;
  g.nx = g.ny = 32;
  g.width = g.height = 1.2;
  g.origin = Vec3(-0.6, 1.01, -0.6);
  s.mesh = mesh::make_grid(g);
  Collider sphere;
  sphere.type = ColliderType::Sphere;
  sphere.center = Vec3(0, 0.5, 0);
  sphere.radius = 0.5;
  sphere.friction = 0.4;
  s.colliders.push_back(sphere);
  detail::ClothSystem sys(s);
  Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
  Eigen::VectorXd accel, normal_force;
  const double h = 1.0 / 24;
  constexpr int kSettle = 72, kSteps = 96;  // 3 s to settle, then 1 s checked
  std::vector<int> before, now;
  int changes = 0, contacts = 0;
  for (int k = 0; k < kSteps; ++k) {
    sys.constraints(x, v, h * k, h, normal_force.size() ? &normal_force : nullptr, &now);
    if (k >= kSettle) {
      for (std::size_t i = 0; i < now.size(); ++i) {
        changes += (now[i] >= 0) != (before[i] >= 0) ? 1 : 0;
        contacts += now[i] >= 0 ? 1 : 0;
      }
    }
    before = now;
    const Eigen::VectorXd guess = accel.size() ? Eigen::VectorXd(accel * h) : Eigen::VectorXd();
    auto r = sys.step(x, v, h * k, h, normal_force.size() ? &normal_force : nullptr,
                      accel.size() ? &guess : nullptr);
    ASSERT_TRUE(r.acceptable()) << "step " << k << ": " << r.problem;
    accel = r.dv / h;
    normal_force = r.normal_force;
    x = r.x;
    v = r.v;
  }
  EXPECT_GT(contacts, 24 * 40);  // it does rest on the sphere
  EXPECT_LE(changes, 24) << "contacts entered or left over " << kSteps - kSettle << " steps";
  EXPECT_GE(sys.min_collider_distance(x), 0.95 * s.solver.thickness);
  EXPECT_LE(sys.max_strain(x), s.material.max_strain);
}

}  // namespace
}  // namespace clothmix::sim
