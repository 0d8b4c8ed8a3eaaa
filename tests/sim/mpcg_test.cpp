// The filtered PCG: matches Eigen's ConjugateGradient without constraints, keeps constrained
// components exactly at their prescribed values, and matches a direct solve of the reduced system.
#include "clothmix/sim/mpcg.hpp"

#include <gtest/gtest.h>

#include <functional>

#include <Eigen/Eigenvalues>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>

#include "clothmix/core/rng.hpp"

namespace clothmix::sim {
namespace {

// Adds a spring's 3×3 stiffness kb between vertices a and b: +kb on both diagonal blocks, −kb off
// the diagonal.
void add_spring_blocks(std::vector<Eigen::Triplet<double>>& trip, int a, int b, const Mat3& kb) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      trip.emplace_back(3 * a + r, 3 * a + c, kb(r, c));
      trip.emplace_back(3 * b + r, 3 * b + c, kb(r, c));
      trip.emplace_back(3 * a + r, 3 * b + c, -kb(r, c));
      trip.emplace_back(3 * b + r, 3 * a + c, -kb(r, c));
    }
}

// A random SPD block-sparse matrix: a mass-like diagonal plus spring-like 3×3 couplings on a chain
// with a few long-range links (3N × 3N, full symmetric storage).
Eigen::SparseMatrix<double> random_spd(int n, Rng& rng) {
  std::vector<Eigen::Triplet<double>> trip;
  const auto add_spring = [&](int a, int b, double k) {
    Vec3 d(rng.normal(), rng.normal(), rng.normal());
    d.normalize();
    const Mat3 kb = k * (d * d.transpose() + 0.1 * Mat3::Identity());
    add_spring_blocks(trip, a, b, kb);
  };
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) trip.emplace_back(3 * i + r, 3 * i + r, 1.0 + rng.uniform());
  for (int i = 0; i + 1 < n; ++i) add_spring(i, i + 1, 50 * (1 + rng.uniform()));
  for (int i = 0; i + 7 < n; i += 5) add_spring(i, i + 7, 20 * (1 + rng.uniform()));
  Eigen::SparseMatrix<double> A(3 * n, 3 * n);
  A.setFromTriplets(trip.begin(), trip.end());
  return A;
}

Eigen::VectorXd random_vector(Index n, Rng& rng) {
  Eigen::VectorXd v(n);
  for (Index i = 0; i < n; ++i) v(i) = rng.normal();
  return v;
}

TEST(FilteredPcg, MatchesEigenConjugateGradientWithoutConstraints) {
  Rng rng(21);
  const int n = 40;
  const auto A = random_spd(n, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  const auto ours = filtered_pcg(A, b, Filter{}, PcgOptions{1e-10, 1000});
  EXPECT_TRUE(ours.report.converged);
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-12);
  cg.compute(A);
  const Eigen::VectorXd ref = cg.solve(b);
  EXPECT_LT((ours.x - ref).norm() / ref.norm(), 1e-8);
  EXPECT_LT((A * ours.x - b).norm() / b.norm(), 1e-8);
}

// n vertices, vertex 3 pinned (all components prescribed), vertices 10 and 20 in ground contact
// (y only); expect_prescribed checks a solution keeps those values exactly.
Filter pin_and_ground_contacts(int n) {
  Filter f;
  f.s.assign(static_cast<std::size_t>(n), Mat3::Identity());
  f.z = Eigen::VectorXd::Zero(3 * n);
  f.s[3].setZero();
  f.z.segment<3>(9) = Vec3(0.25, -1.5, 3.0);
  for (int v : {10, 20}) {
    f.s[static_cast<std::size_t>(v)](1, 1) = 0;
    f.z(3 * v + 1) = 0.125 * v;
  }
  return f;
}

void expect_prescribed(const Eigen::VectorXd& x) {
  EXPECT_EQ(x(9), 0.25);
  EXPECT_EQ(x(10), -1.5);
  EXPECT_EQ(x(11), 3.0);
  EXPECT_EQ(x(31), 1.25);
  EXPECT_EQ(x(61), 2.5);
}

TEST(FilteredPcg, ConstrainedComponentsStayExactlyAtPrescribedValues) {
  Rng rng(22);
  const int n = 30;
  const auto A = random_spd(n, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  const Filter f = pin_and_ground_contacts(n);
  const Eigen::VectorXd guess = random_vector(3 * n, rng);
  const auto r = filtered_pcg(A, b, f, PcgOptions{1e-10, 1000}, &guess);
  EXPECT_TRUE(r.report.converged);
  expect_prescribed(r.x);

  // Direct solve of the reduced system over the free components.
  std::vector<int> free_idx;
  for (int i = 0; i < 3 * n; ++i) {
    const bool fixed = (i >= 9 && i < 12) || i == 31 || i == 61;
    if (!fixed) free_idx.push_back(i);
  }
  const Index m = static_cast<Index>(free_idx.size());
  Eigen::MatrixXd Ad = Eigen::MatrixXd(A);
  Eigen::MatrixXd Aff(m, m);
  Eigen::VectorXd rhs(m);
  for (Index a = 0; a < m; ++a) {
    rhs(a) = b(free_idx[a]) - Ad.row(free_idx[a]).dot(f.z);
    for (Index c = 0; c < m; ++c) Aff(a, c) = Ad(free_idx[a], free_idx[c]);
  }
  const Eigen::VectorXd xf = Aff.llt().solve(rhs);
  for (Index a = 0; a < m; ++a) EXPECT_NEAR(r.x(free_idx[a]), xf(a), 1e-7 * (1 + xf.norm()));
}

TEST(FilteredPcg, ObliqueContactKeepsTheNormalComponent) {
  Rng rng(23);
  const int n = 20;
  const auto A = random_spd(n, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  Filter f;
  f.s.assign(n, Mat3::Identity());
  f.z = Eigen::VectorXd::Zero(3 * n);
  const Vec3 nrm = Vec3(1, 2, 2) / 3.0;
  f.s[5] = Mat3::Identity() - nrm * nrm.transpose();
  f.z.segment<3>(15) = 0.7 * nrm;
  const auto r = filtered_pcg(A, b, f, PcgOptions{1e-10, 1000});
  EXPECT_NEAR(r.x.segment<3>(15).dot(nrm), 0.7, 1e-12);
}

TEST(FilteredPcg, ReportsNonConvergenceWithinTheIterationCap) {
  Rng rng(24);
  const auto A = random_spd(50, rng);
  const Eigen::VectorXd b = random_vector(150, rng);
  const auto r = filtered_pcg(A, b, Filter{}, PcgOptions{1e-14, 2});
  EXPECT_FALSE(r.report.converged);
  EXPECT_EQ(r.report.iterations, 2);
}

// A stiff membrane-like grid: springs along rows, columns and diagonals of a g × g grid of vertices
// plus a small mass term (3N × 3N, full 3×3 blocks), conditioned like a cloth system.
Eigen::SparseMatrix<double> grid_system(int g, Rng& rng) {
  std::vector<Eigen::Triplet<double>> trip;
  const int n = g * g;
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) trip.emplace_back(3 * i + r, 3 * i + r, 1e-3 * (1 + rng.uniform()));
  const auto spring = [&](int a, int b, const Vec3& d, double k) {
    const Mat3 kb = k * (d * d.transpose() + 0.01 * Mat3::Identity());
    add_spring_blocks(trip, a, b, kb);
  };
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j) {
      const int v = i * g + j;
      if (j + 1 < g) spring(v, v + 1, Vec3(1, 0, 0), 10 * (1 + rng.uniform()));
      if (i + 1 < g) spring(v, v + g, Vec3(0, 1, 0), 10 * (1 + rng.uniform()));
      if (i + 1 < g && j + 1 < g) spring(v, v + g + 1, Vec3(1, 1, 0).normalized(), 5);
    }
  Eigen::SparseMatrix<double> A(3 * n, 3 * n);
  A.setFromTriplets(trip.begin(), trip.end());
  return A;
}

TEST(BlockMultigrid, CycleIsSymmetricPositiveDefiniteAndCutsIterations) {
  Rng rng(31);
  const auto A = grid_system(24, rng);
  MultigridOptions mo;
  mo.coarse_vertices = 40;  // force three or more levels at this small size
  BlockMultigrid mg(mo);
  mg.analyze(A);
  ASSERT_TRUE(mg.compute(A));
  EXPECT_GE(mg.levels(), 3);
  const Eigen::VectorXd x = random_vector(A.rows(), rng), y = random_vector(A.rows(), rng);
  Eigen::VectorXd mx, my;
  mg.apply(x, mx);
  mg.apply(y, my);
  EXPECT_NEAR(y.dot(mx), x.dot(my), 1e-9 * (std::abs(y.dot(mx)) + 1));
  EXPECT_GT(x.dot(mx), 0);
  EXPECT_GT(y.dot(my), 0);

  const Eigen::VectorXd b = random_vector(A.rows(), rng);
  const PcgOptions po{1e-8, 5000};
  const auto jac = filtered_pcg(A, b, Filter{}, po);
  const Preconditioner pre = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) { mg.apply(r, z); };
  const auto mgr = filtered_pcg(A, b, Filter{}, po, nullptr, pre);
  ASSERT_TRUE(jac.report.converged);
  ASSERT_TRUE(mgr.report.converged);
  EXPECT_LT(4 * mgr.report.iterations, jac.report.iterations);
  EXPECT_LT((mgr.x - jac.x).norm() / jac.x.norm(), 1e-5);
  EXPECT_LT((A * mgr.x - b).norm() / b.norm(), 1e-6);
}

// The hierarchy's patterns (aggregates, prolongator, Galerkin products, coarse ordering) are built
// once by analyze(); compute() on new values of the same pattern must give exactly the cycle a
// fresh build gives, the same bits when repeated, and a changed pattern must be re-analysed.
TEST(BlockMultigrid, RefactorReusesTheAnalysisAndMatchesAFreshBuild) {
  Rng rng_a(41), rng_b(42), rng_v(43);
  const auto A1 = grid_system(20, rng_a);
  const auto A2 = grid_system(20, rng_b);  // same pattern, other values
  ASSERT_EQ(A1.nonZeros(), A2.nonZeros());
  ASSERT_GT((Eigen::MatrixXd(A1) - Eigen::MatrixXd(A2)).norm(), 1e-3);
  MultigridOptions mo;
  mo.coarse_vertices = 30;  // three levels or more
  const Eigen::VectorXd r = random_vector(A1.rows(), rng_v);

  BlockMultigrid reused(mo);
  reused.analyze(A1);
  ASSERT_TRUE(reused.compute(A1));
  EXPECT_GE(reused.levels(), 3);
  Eigen::VectorXd z1, z2, z1_again, fresh_z2;
  reused.apply(r, z1);
  ASSERT_TRUE(reused.compute(A2));
  reused.apply(r, z2);
  BlockMultigrid fresh(mo);
  fresh.analyze(A2);
  ASSERT_TRUE(fresh.compute(A2));
  fresh.apply(r, fresh_z2);
  EXPECT_EQ(z2, fresh_z2);  // bit for bit: the analysis depends on the pattern only
  EXPECT_GT((z1 - z2).norm(), 1e-6 * z1.norm());  // the values did change the cycle
  ASSERT_TRUE(reused.compute(A1));
  reused.apply(r, z1_again);
  EXPECT_EQ(z1, z1_again);

  // A matrix with another pattern is analysed again on compute().
  Rng rng_c(44);
  const auto A3 = grid_system(14, rng_c);
  ASSERT_TRUE(reused.compute(A3));
  const Eigen::VectorXd r3 = random_vector(A3.rows(), rng_v);
  Eigen::VectorXd z3, fresh_z3;
  reused.apply(r3, z3);
  BlockMultigrid fresh3(mo);
  ASSERT_TRUE(fresh3.compute(A3));
  fresh3.apply(r3, fresh_z3);
  EXPECT_EQ(z3, fresh_z3);
  // The cycle still preconditions: CG converges in far fewer iterations than block-Jacobi's.
  const PcgOptions po{1e-8, 5000};
  const Preconditioner pre = [&](const Eigen::VectorXd& x, Eigen::VectorXd& y) {
    reused.apply(x, y);
  };
  const auto mgr = filtered_pcg(A3, r3, Filter{}, po, nullptr, pre);
  const auto jac = filtered_pcg(A3, r3, Filter{}, po);
  ASSERT_TRUE(mgr.report.converged);
  ASSERT_TRUE(jac.report.converged);
  EXPECT_LT(3 * mgr.report.iterations, jac.report.iterations);
}

// The Gauss–Seidel smoother (forward before, backward after the coarse correction) keeps the
// cycle symmetric positive definite, in double and with float32 level blocks, and CG preconditioned
// by it reaches the direct solution in fewer iterations than with the damped block-Jacobi smoother.
TEST(BlockMultigrid, GaussSeidelSmootherIsSpdAndBeatsJacobiSmoothing) {
  Rng rng(51);
  const auto A = grid_system(28, rng);
  const Eigen::VectorXd x = random_vector(A.rows(), rng), y = random_vector(A.rows(), rng);
  const Eigen::VectorXd b = random_vector(A.rows(), rng);
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> direct(A);
  ASSERT_EQ(direct.info(), Eigen::Success);
  const Eigen::VectorXd exact = direct.solve(b);
  const PcgOptions po{1e-8, 5000};
  int iterations[3] = {0, 0, 0};
  const MultigridOptions::Smoother kinds[3] = {MultigridOptions::Smoother::Jacobi,
                                               MultigridOptions::Smoother::GaussSeidel,
                                               MultigridOptions::Smoother::GaussSeidel};
  for (int v = 0; v < 3; ++v) {
    MultigridOptions mo;
    mo.coarse_vertices = 40;
    mo.smoother = kinds[v];
    mo.single_precision = v == 2;
    BlockMultigrid mg(mo);
    ASSERT_TRUE(mg.compute(A));
    ASSERT_GE(mg.levels(), 3);
    Eigen::VectorXd mx, my, mx_again;
    mg.apply(x, mx);
    mg.apply(y, my);
    mg.apply(x, mx_again);
    EXPECT_EQ(mx, mx_again);  // a fixed operator, deterministic
    EXPECT_NEAR(y.dot(mx), x.dot(my), 1e-9 * (std::abs(y.dot(mx)) + 1)) << v;
    EXPECT_GT(x.dot(mx), 0) << v;
    EXPECT_GT(y.dot(my), 0) << v;
    const Preconditioner pre = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
      mg.apply(r, z);
    };
    const auto res = filtered_pcg(A, b, Filter{}, po, nullptr, pre);
    ASSERT_TRUE(res.report.converged) << v;
    EXPECT_LT((res.x - exact).norm() / exact.norm(), 1e-6) << v;
    iterations[v] = res.report.iterations;
  }
  EXPECT_LT(iterations[1], iterations[0]);
  // Rounding the level blocks to float changes the preconditioner only slightly.
  EXPECT_LE(iterations[2], iterations[1] + 2);
}

// With two sweeps each way the Gauss–Seidel cycle is still symmetric and a stronger
// preconditioner than with one.
TEST(BlockMultigrid, MoreGaussSeidelSweepsStaySymmetricAndCutIterations) {
  Rng rng(52);
  const auto A = grid_system(24, rng);
  const Eigen::VectorXd x = random_vector(A.rows(), rng), y = random_vector(A.rows(), rng);
  const Eigen::VectorXd b = random_vector(A.rows(), rng);
  const PcgOptions po{1e-8, 5000};
  int iterations[2] = {0, 0};
  for (int steps = 1; steps <= 2; ++steps) {
    MultigridOptions mo;
    mo.coarse_vertices = 40;
    mo.smoothing_steps = steps;
    BlockMultigrid mg(mo);
    ASSERT_TRUE(mg.compute(A));
    Eigen::VectorXd mx, my;
    mg.apply(x, mx);
    mg.apply(y, my);
    EXPECT_NEAR(y.dot(mx), x.dot(my), 1e-9 * (std::abs(y.dot(mx)) + 1)) << steps;
    const Preconditioner pre = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
      mg.apply(r, z);
    };
    const auto res = filtered_pcg(A, b, Filter{}, po, nullptr, pre);
    ASSERT_TRUE(res.report.converged);
    EXPECT_LT((A * res.x - b).norm() / b.norm(), 1e-6);
    iterations[steps - 1] = res.report.iterations;
  }
  EXPECT_LT(iterations[1], iterations[0]);
}

// A g × g grid's filter with its first row of vertices pinned, each with a prescribed velocity
// change.
Filter first_row_pinned(int g) {
  Filter f;
  f.s.assign(static_cast<std::size_t>(g * g), Mat3::Identity());
  f.z = Eigen::VectorXd::Zero(3 * g * g);
  for (int v = 0; v < g; ++v) {
    f.s[static_cast<std::size_t>(v)].setZero();
    f.z.segment<3>(3 * v) = Vec3(0.5, -0.25, 0.125 * v);
  }
  return f;
}

// A given preconditioner switches the CG's products to the half-stored (packed upper triangle)
// SpMV; with the same block-Jacobi operator the solve must match the CSC-product one to rounding,
// keep the constraints exact, and repeat its bits.
TEST(FilteredPcg, HalfStoredProductMatchesTheFullProduct) {
  Rng rng(53);
  const int g = 18;
  const auto A = grid_system(g, rng);
  const Eigen::VectorXd b = random_vector(A.rows(), rng);
  const Filter f = first_row_pinned(g);
  const PcgOptions po{1e-9, 5000};
  const auto full = filtered_pcg(A, b, f, po);  // no preconditioner given: CSC product
  const Preconditioner jacobi = block_jacobi(A);
  const auto half = filtered_pcg(A, b, f, po, nullptr, jacobi);
  const auto again = filtered_pcg(A, b, f, po, nullptr, jacobi);
  ASSERT_TRUE(full.report.converged);
  ASSERT_TRUE(half.report.converged);
  EXPECT_NEAR(half.report.iterations, full.report.iterations, 2);
  EXPECT_LT((half.x - full.x).norm() / full.x.norm(), 1e-7);
  EXPECT_EQ(half.x, again.x);
  for (int v = 0; v < g; ++v) EXPECT_EQ(half.x.segment<3>(3 * v), f.z.segment<3>(3 * v));
  EXPECT_LT((A * half.x - b).segment(3 * g, A.rows() - 3 * g).norm() / b.norm(), 1e-6);
}

TEST(BlockMultigrid, FilteredSolveKeepsConstraintsExact) {
  Rng rng(32);
  const int g = 16, n = g * g;
  const auto A = grid_system(g, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  Filter f = first_row_pinned(g);
  f.s[100] = Mat3::Identity();
  f.s[100](1, 1) = 0;
  f.z(301) = 0.75;
  // The preconditioner is built for the filtered matrix S A S + (I − S), as the simulator does.
  Eigen::SparseMatrix<double> At = A;
  for (Index col = 0; col < At.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(At, col); it; ++it) {
      const Index vi = it.row() / 3, vj = col / 3;
      const Mat3& si = f.s[static_cast<std::size_t>(vi)];
      const Mat3& sj = f.s[static_cast<std::size_t>(vj)];
      const bool fixed_r = si(it.row() % 3, it.row() % 3) == 0;
      const bool fixed_c = sj(col % 3, col % 3) == 0;
      if (fixed_r || fixed_c) it.valueRef() = (it.row() == col) ? 1.0 : 0.0;
    }
  BlockMultigrid mg;
  mg.analyze(At);
  ASSERT_TRUE(mg.compute(At));
  const Preconditioner pre = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) { mg.apply(r, z); };
  const auto r = filtered_pcg(A, b, f, PcgOptions{1e-10, 2000}, nullptr, pre);
  const auto ref = filtered_pcg(A, b, f, PcgOptions{1e-10, 20000});
  ASSERT_TRUE(r.report.converged);
  for (int v = 0; v < g; ++v) {
    EXPECT_EQ(r.x(3 * v), 0.5);
    EXPECT_EQ(r.x(3 * v + 1), -0.25);
    EXPECT_EQ(r.x(3 * v + 2), 0.125 * v);
  }
  EXPECT_EQ(r.x(301), 0.75);
  EXPECT_LT((r.x - ref.x).norm() / ref.x.norm(), 1e-6);
}

TEST(SgsPcg, ConstrainedSolveMatchesTheDirectReducedSolve) {
  Rng rng(41);
  const int n = 30;
  const auto A = random_spd(n, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  Filter f = pin_and_ground_contacts(n);
  const Vec3 nrm = Vec3(1, 2, 2) / 3.0;  // an oblique contact
  f.s[5] = Mat3::Identity() - nrm * nrm.transpose();
  f.z.segment<3>(15) = 0.7 * nrm;
  const Eigen::VectorXd guess = random_vector(3 * n, rng);
  SgsPcg sgs;
  const auto r = sgs.solve(A, b, f, PcgOptions{1e-12, 1000}, &guess);
  ASSERT_TRUE(r.report.converged);
  expect_prescribed(r.x);
  EXPECT_NEAR(r.x.segment<3>(15).dot(nrm), 0.7, 1e-12);
  // Direct solve on the free subspace: Δv = z + N y with N a basis of range(S).
  std::vector<Eigen::Vector3d> cols;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  Index m = 0;
  for (int v = 0; v < n; ++v) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(f.s[static_cast<std::size_t>(v)]);
    for (int k = 0; k < 3; ++k)
      if (es.eigenvalues()(k) > 0.5) N.block<3, 1>(3 * v, m++) = es.eigenvectors().col(k);
  }
  N.conservativeResize(Eigen::NoChange, m);
  const Eigen::MatrixXd Ad = Eigen::MatrixXd(A);
  const Eigen::VectorXd y = (N.transpose() * Ad * N).llt().solve(N.transpose() * (b - Ad * f.z));
  const Eigen::VectorXd ref = f.z + N * y;
  EXPECT_LT((r.x - ref).norm() / ref.norm(), 1e-9);
  // The buffers are reused: a second solve gives the same bits.
  const auto again = sgs.solve(A, b, f, PcgOptions{1e-12, 1000}, &guess);
  EXPECT_EQ(again.report.iterations, r.report.iterations);
  EXPECT_TRUE(again.x == r.x);
}

TEST(SgsPcg, NeedsFewerIterationsThanBlockJacobiOnAClothLikeGrid) {
  Rng rng(42);
  const int g = 24, n = g * g;
  const auto A = grid_system(g, rng);
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  const Filter f = first_row_pinned(g);
  const auto jac = filtered_pcg(A, b, f, PcgOptions{1e-8, 5000});
  SgsPcg sgs;
  const auto r = sgs.solve(A, b, f, PcgOptions{1e-8, 5000});
  ASSERT_TRUE(jac.report.converged);
  ASSERT_TRUE(r.report.converged);
  EXPECT_LT(r.report.iterations, 0.7 * jac.report.iterations)
      << r.report.iterations << " vs " << jac.report.iterations;
  EXPECT_LT((r.x - jac.x).norm() / jac.x.norm(), 1e-6);
  for (int v = 0; v < g; ++v) EXPECT_EQ(r.x(3 * v + 2), 0.125 * v);
}

// The absolute test stops a solve whose right-hand side is already within it (round-off) before
// any iteration, for the plain and the SGS CG; a floor far below the relative target changes
// nothing.
TEST(FilteredPcg, AbsoluteToleranceStopsOnARoundOffRightHandSide) {
  Rng rng(3);
  const int g = 12, n = g * g;
  const auto A = grid_system(g, rng);
  const Filter f = first_row_pinned(g);
  Filter free;  // no constraints: the pinned row's prescribed values are not round-off
  const Eigen::VectorXd b = random_vector(3 * n, rng);
  const Eigen::VectorXd tiny = 1e-13 * b;
  SgsPcg sgs;
  const auto plain = [&](const Eigen::VectorXd& rhs, const Filter& flt, PcgOptions o) {
    return filtered_pcg(A, rhs, flt, o);
  };
  const auto sgs_solve = [&](const Eigen::VectorXd& rhs, const Filter& flt, PcgOptions o) {
    return sgs.solve(A, rhs, flt, o);
  };
  for (const auto& solve :
       {std::function<PcgResult(const Eigen::VectorXd&, const Filter&, PcgOptions)>(plain),
        std::function<PcgResult(const Eigen::VectorXd&, const Filter&, PcgOptions)>(sgs_solve)}) {
    PcgOptions rel{1e-3, 1000};
    PcgOptions floor = rel;
    floor.absolute = 1e-18;
    EXPECT_GT(solve(tiny, free, rel).report.iterations, 2);  // the relative test chases it
    const auto stopped = solve(tiny, free, floor);
    EXPECT_EQ(stopped.report.iterations, 0);
    EXPECT_TRUE(stopped.report.converged);
    // b of order one: a floor of 1e-18 is far below tolerance² · δ0, the same solve bit for bit.
    const auto a = solve(b, f, rel), c = solve(b, f, floor);
    EXPECT_EQ(a.report.iterations, c.report.iterations);
    EXPECT_TRUE(a.x == c.x);
    // A floor above δ0: no iteration, and the pinned row is still exact.
    PcgOptions high = rel;
    high.absolute = 1e30;
    const auto e = solve(b, f, high);
    EXPECT_EQ(e.report.iterations, 0);
    EXPECT_TRUE(e.report.converged);
    for (int v = 0; v < g; ++v) EXPECT_EQ(e.x(3 * v + 2), 0.125 * v);
  }
}

}  // namespace
}  // namespace clothmix::sim
