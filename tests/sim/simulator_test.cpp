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

// A sheet lying on the ground: its filtered matrix hardly changes from step to step, so the
// multigrid is kept although its solves take more than 2 iterations (the rule before rebuilt it
// after every such solve: one build per step here); the pinned sheet in gusts above, whose matrix
// moves by far more than 1 % a step, still gets one build per step.
TEST(ClothSystem, MultigridIsKeptWhileTheSheetRestsOnTheGround) {
  Scene s = small_sheet(24, 0.0);  // 576 vertices: a two-level multigrid
  s.colliders.push_back(Collider{});
  s.solver.preconditioner = PreconditionerType::Multigrid;
  for (Index i = 0; i < s.mesh.vertex_count(); ++i) s.mesh.V(1, i) = s.solver.thickness;
  detail::ClothSystem sys(s);
  Points x = sys.pinned_start_positions(), v = Points::Zero(3, x.cols());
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
                  f.retry_causes.self_collision,
              0);
  }
  EXPECT_GT(retries, 0);
  EXPECT_GT(r.frames.back().steps, 1);
  const auto j = nlohmann::json::parse(sidecar_json(s, r));
  EXPECT_EQ(j["summary"]["retries"], retries);
  EXPECT_EQ(j["summary"]["retry_causes"], nlohmann::json({{"strain", retries}}));
  EXPECT_EQ(j["frames"][0]["retry_causes"], nlohmann::json::object());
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
