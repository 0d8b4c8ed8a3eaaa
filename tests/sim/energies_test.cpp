// Finite-difference checks of every Baraff–Witkin kernel (energy → gradient → Hessian), zero force
// at rest and under rigid motion, symmetric and (definite mode) PSD Hessians.
#include "clothmix/sim/energies.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "clothmix/core/rng.hpp"

namespace clothmix::sim {
namespace {

template <int D>
Eigen::Matrix<double, D, 1> random_vec(Rng& rng, double scale) {
  Eigen::Matrix<double, D, 1> v;
  for (int i = 0; i < D; ++i) v(i) = scale * rng.normal();
  return v;
}

// A rest triangle with random shape in the (u,v) plane and a perturbed 3D configuration.
struct TriCase {
  TriangleRest rest;
  Vec9 x;
};
TriCase random_triangle(Rng& rng) {
  Eigen::Vector2d uv0(0, 0), uv1(0.1 + 0.05 * rng.uniform(), 0.02 * rng.normal()),
      uv2(0.02 * rng.normal(), 0.1 + 0.05 * rng.uniform());
  TriCase c;
  c.rest = triangle_rest(uv0, uv1, uv2);
  c.x << uv0.x(), 0, uv0.y(), uv1.x(), 0, uv1.y(), uv2.x(), 0, uv2.y();
  c.x += random_vec<9>(rng, 0.02);
  return c;
}

Vec12 random_hinge(Rng& rng) {
  Vec12 x;
  x << 0, 0, 0, 0.1, 0, 0, 0.05, 0.09, 0, 0.04, -0.1, 0;
  return x + random_vec<12>(rng, 0.015);
}

// Relative error of a central-difference derivative: ‖fd − exact‖ / max(‖exact‖, floor).
double rel(const Eigen::MatrixXd& fd, const Eigen::MatrixXd& exact, double floor = 1e-8) {
  return (fd - exact).norm() / std::max(exact.norm(), floor);
}

template <int D, class F>
Eigen::Matrix<double, D, 1> fd_gradient(const F& energy, const Eigen::Matrix<double, D, 1>& x,
                                        double eps) {
  Eigen::Matrix<double, D, 1> g;
  for (int i = 0; i < D; ++i) {
    auto xp = x, xm = x;
    xp(i) += eps;
    xm(i) -= eps;
    g(i) = (energy(xp) - energy(xm)) / (2 * eps);
  }
  return g;
}

template <int D, class G>
Eigen::Matrix<double, D, D> fd_jacobian(const G& grad, const Eigen::Matrix<double, D, 1>& x,
                                        double eps) {
  Eigen::Matrix<double, D, D> h;
  for (int i = 0; i < D; ++i) {
    auto xp = x, xm = x;
    xp(i) += eps;
    xm(i) -= eps;
    h.col(i) = (grad(xp) - grad(xm)) / (2 * eps);
  }
  return h;
}

constexpr double kTol = 1e-5;

TEST(StretchEnergy, GradientAndHessianMatchFiniteDifferences) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const auto c = random_triangle(rng);
    const double k = 1000;
    const auto e = [&](const Vec9& x) {
      return stretch_energy(x, c.rest, k, HessianMode::None).energy;
    };
    const auto g = [&](const Vec9& x) {
      return Vec9(stretch_energy(x, c.rest, k, HessianMode::None).gradient);
    };
    const auto r = stretch_energy(c.x, c.rest, k, HessianMode::Exact);
    EXPECT_LT(rel(fd_gradient<9>(e, c.x, 1e-6), r.gradient), kTol) << trial;
    EXPECT_LT(rel(fd_jacobian<9>(g, c.x, 1e-6), r.hessian), kTol) << trial;
  }
}

TEST(ShearEnergy, GradientAndHessianMatchFiniteDifferences) {
  Rng rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const auto c = random_triangle(rng);
    const double k = 300;
    const auto e = [&](const Vec9& x) {
      return shear_energy(x, c.rest, k, HessianMode::None).energy;
    };
    const auto g = [&](const Vec9& x) {
      return Vec9(shear_energy(x, c.rest, k, HessianMode::None).gradient);
    };
    const auto r = shear_energy(c.x, c.rest, k, HessianMode::Exact);
    EXPECT_LT(rel(fd_gradient<9>(e, c.x, 1e-6), r.gradient), kTol) << trial;
    EXPECT_LT(rel(fd_jacobian<9>(g, c.x, 1e-6), r.hessian), kTol) << trial;
  }
}

TEST(BendEnergy, GradientAndHessianMatchFiniteDifferences) {
  Rng rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec12 x = random_hinge(rng);
    const EdgeRest rest{2.5, 0.1 * rng.normal()};
    const double k = 1e-3;
    const auto e = [&](const Vec12& y) {
      return bend_energy(y, rest, k, HessianMode::None).energy;
    };
    const auto g = [&](const Vec12& y) {
      return Vec12(bend_energy(y, rest, k, HessianMode::None).gradient);
    };
    const auto r = bend_energy(x, rest, k, HessianMode::Exact);
    EXPECT_LT(rel(fd_gradient<12>(e, x, 1e-6), r.gradient), kTol) << trial;
    EXPECT_LT(rel(fd_jacobian<12>(g, x, 1e-6), r.hessian), kTol) << trial;
  }
}

TEST(BendEnergy, DihedralAngleIsSignedAndZeroWhenFlat) {
  Vec12 x;
  x << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0;
  EXPECT_NEAR(dihedral_angle(x), 0.0, 1e-15);
  Vec12 up = x, down = x;
  up(11) = 0.3;
  down(11) = -0.3;
  EXPECT_GT(std::abs(dihedral_angle(up)), 0.1);
  EXPECT_NEAR(dihedral_angle(up), -dihedral_angle(down), 1e-14);
  // A 90° fold: the second triangle turned up out of the plane.
  Vec12 fold = x;
  fold.segment<3>(9) = Vec3(0.5, 0, 1);
  EXPECT_NEAR(std::abs(dihedral_angle(fold)), M_PI / 2, 1e-12);
}

TEST(ConditionDamping, VelocityJacobianMatchesFiniteDifferences) {
  Rng rng(14);
  for (int trial = 0; trial < 10; ++trial) {
    const auto c = random_triangle(rng);
    const Vec9 v = random_vec<9>(rng, 1.0);
    const double kd = 5;
    const auto force = [&](const Vec9& vv) {
      return Vec9(condition_damping(stretch_conditions(c.x, c.rest), vv, kd).force +
                  condition_damping(shear_conditions(c.x, c.rest), vv, kd).force);
    };
    const Mat9 jac = condition_damping(stretch_conditions(c.x, c.rest), v, kd).dforce_dv +
                     condition_damping(shear_conditions(c.x, c.rest), v, kd).dforce_dv;
    EXPECT_LT(rel(fd_jacobian<9>(force, v, 1e-6), jac), kTol);
    EXPECT_LT((jac - jac.transpose()).norm(), 1e-12 * jac.norm());
    // Damping dissipates: v·d ≤ 0.
    EXPECT_LE(v.dot(force(v)), 1e-14);
    // Bend damping through the same kernel.
    const Vec12 xh = random_hinge(rng);
    const Vec12 vh = random_vec<12>(rng, 1.0);
    const auto bc = bend_conditions(xh, EdgeRest{2.0, 0.0});
    const auto bforce = [&](const Vec12& vv) { return Vec12(condition_damping(bc, vv, kd).force); };
    EXPECT_LT(rel(fd_jacobian<12>(bforce, vh, 1e-6), condition_damping(bc, vh, kd).dforce_dv),
              kTol);
  }
}

TEST(ConditionDamping, ForceMatchesConditionRate) {
  // d = −k_d ∂C/∂xᵀ Ċ with Ċ the finite-difference time derivative of C along v.
  Rng rng(15);
  const auto c = random_triangle(rng);
  const Vec9 v = random_vec<9>(rng, 1.0);
  const double kd = 3, dt = 1e-6;
  const auto cp = stretch_conditions(c.x + dt * v, c.rest),
             cm = stretch_conditions(c.x - dt * v, c.rest);
  const Eigen::Vector2d cdot = (cp.c - cm.c) / (2 * dt);
  const auto cond = stretch_conditions(c.x, c.rest);
  const Vec9 expected = -kd * cond.dc.transpose() * cdot;
  EXPECT_LT(rel(condition_damping(cond, v, kd).force, expected), kTol);
}

TEST(WindForce, VelocityJacobianMatchesFiniteDifferences) {
  Rng rng(16);
  for (int trial = 0; trial < 10; ++trial) {
    const auto c = random_triangle(rng);
    const Vec9 v = random_vec<9>(rng, 2.0);
    const Vec3 air(5 + rng.normal(), rng.normal(), 2 * rng.normal());
    const auto force = [&](const Vec9& vv) {
      return Vec9(wind_force(c.x, vv, air, 1.2, 1.0, 0.05).force);
    };
    const auto r = wind_force(c.x, v, air, 1.2, 1.0, 0.05);
    EXPECT_LT(rel(fd_jacobian<9>(force, v, 1e-6), r.dforce_dv), kTol) << trial;
    // ∂f/∂v is symmetric negative semidefinite.
    EXPECT_LT((r.dforce_dv - r.dforce_dv.transpose()).norm(), 1e-12);
    Eigen::SelfAdjointEigenSolver<Mat9> es(r.dforce_dv);
    EXPECT_LE(es.eigenvalues().maxCoeff(), 1e-12);
  }
}

TEST(WindForce, PushesAlongTheNormalComponentOfTheRelativeWind) {
  Vec9 x;
  x << 0, 0, 0, 1, 0, 0, 0, 1, 0;  // normal +Z, area 0.5
  const auto r = wind_force(x, Vec9::Zero(), Vec3(0, 0, 2), 1.2, 1.0, 0.0);
  const Vec3 total = r.force.segment<3>(0) + r.force.segment<3>(3) + r.force.segment<3>(6);
  EXPECT_NEAR(total.z(), 0.5 * 1.2 * 0.5 * 4.0, 1e-12);  // ½ ρ A C_n v²
  EXPECT_NEAR(total.x(), 0.0, 1e-15);
  // Moving with the air: no force.
  Vec9 v;
  v << 0, 0, 2, 0, 0, 2, 0, 0, 2;
  EXPECT_LT(wind_force(x, v, Vec3(0, 0, 2), 1.2, 1.0, 0.05).force.norm(), 1e-14);
}

TEST(Energies, ZeroForceAtRestAndUnderRigidMotion) {
  Rng rng(17);
  const Mat3 rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 shift(0.3, -1.2, 2.0);
  for (int trial = 0; trial < 5; ++trial) {
    auto c = random_triangle(rng);
    // Rest configuration: the uv triangle itself, then rigidly moved.
    Vec9 rest;
    for (int i = 0; i < 3; ++i) rest.segment<3>(3 * i) = c.x.segment<3>(3 * i);
    Eigen::Vector2d uv[3] = {{0, 0}, {0.12, 0.01}, {-0.01, 0.11}};
    c.rest = triangle_rest(uv[0], uv[1], uv[2]);
    for (int i = 0; i < 3; ++i) rest.segment<3>(3 * i) = Vec3(uv[i].x(), 0, uv[i].y());
    Vec9 moved;
    for (int i = 0; i < 3; ++i) moved.segment<3>(3 * i) = rot * rest.segment<3>(3 * i) + shift;
    for (const Vec9& x : {rest, moved}) {
      EXPECT_LT(stretch_energy(x, c.rest, 1e4, HessianMode::None).gradient.norm(), 1e-9);
      EXPECT_LT(shear_energy(x, c.rest, 1e4, HessianMode::None).gradient.norm(), 1e-9);
    }
    Vec12 h = random_hinge(rng);
    const EdgeRest er{2.0, dihedral_angle(h)};
    Vec12 hm;
    for (int i = 0; i < 4; ++i) hm.segment<3>(3 * i) = rot * h.segment<3>(3 * i) + shift;
    EXPECT_LT(bend_energy(h, er, 1e-2, HessianMode::None).gradient.norm(), 1e-12);
    EXPECT_LT(bend_energy(hm, er, 1e-2, HessianMode::None).gradient.norm(), 1e-11);
  }
}

TEST(Energies, GradientsAreTranslationInvariant) {
  // Σ_i ∂E/∂x_i = 0: internal forces have no net force.
  Rng rng(18);
  const auto c = random_triangle(rng);
  const Vec9 g = stretch_energy(c.x, c.rest, 10, HessianMode::None).gradient +
                 shear_energy(c.x, c.rest, 10, HessianMode::None).gradient;
  EXPECT_LT((g.segment<3>(0) + g.segment<3>(3) + g.segment<3>(6)).norm(), 1e-12 * (1 + g.norm()));
  const Vec12 h = random_hinge(rng);
  const Vec12 gb = bend_energy(h, EdgeRest{2, 0}, 1, HessianMode::None).gradient;
  EXPECT_LT((gb.segment<3>(0) + gb.segment<3>(3) + gb.segment<3>(6) + gb.segment<3>(9)).norm(),
            1e-12 * (1 + gb.norm()));
}

TEST(Energies, DefiniteHessiansAreSymmetricPositiveSemidefinite) {
  Rng rng(19);
  for (int trial = 0; trial < 20; ++trial) {
    const auto c = random_triangle(rng);
    for (const auto& H : {stretch_energy(c.x, c.rest, 1e3, HessianMode::Definite).hessian,
                          shear_energy(c.x, c.rest, 1e3, HessianMode::Definite).hessian}) {
      EXPECT_LT((H - H.transpose()).norm(), 1e-10 * (1 + H.norm()));
      Eigen::SelfAdjointEigenSolver<Mat9> es(H);
      EXPECT_GE(es.eigenvalues().minCoeff(), -1e-9 * (1 + H.norm()));
    }
    const Vec12 h = random_hinge(rng);
    const Mat12 H = bend_energy(h, EdgeRest{2, 0.3}, 1, HessianMode::Definite).hessian;
    Eigen::SelfAdjointEigenSolver<Mat12> es(H);
    EXPECT_GE(es.eigenvalues().minCoeff(), -1e-9 * (1 + H.norm()));
    // The exact Hessians are symmetric too.
    const Mat12 He = bend_energy(h, EdgeRest{2, 0.3}, 1, HessianMode::Exact).hessian;
    EXPECT_LT((He - He.transpose()).norm(), 1e-10 * (1 + He.norm()));
  }
}

TEST(TriangleRest, StretchConditionIsZeroAtRestAndMeasuresStrain) {
  const TriangleRest r = triangle_rest({0, 0}, {0.2, 0}, {0, 0.1});
  EXPECT_NEAR(r.area, 0.01, 1e-15);
  Vec9 x;
  x << 0, 0, 0, 0.2, 0, 0, 0, 0, 0.1;
  EXPECT_LT(stretch_conditions(x, r).c.norm(), 1e-15);
  // 10 % stretch along u: C_u = √a · 0.1.
  x(3) = 0.22;
  EXPECT_NEAR(stretch_conditions(x, r).c(0), 0.1 * std::sqrt(0.01), 1e-14);
  EXPECT_NEAR(stretch_conditions(x, r).c(1), 0.0, 1e-15);
}

// The per-kernel sum that triangle_system stands for: h² K + h D and h f − h² K v from
// stretch_energy, shear_energy (Definite), their condition_damping and wind_force.
TriangleSystem kernel_sum(const Vec9& x, const Vec9& v, const TriangleRest& rest, double ks,
                          double kh, double cs, double chd, const AirDrag& air, double h) {
  const auto st = stretch_energy(x, rest, ks, HessianMode::Definite);
  const auto sh = shear_energy(x, rest, kh, HessianMode::Definite);
  const Mat9 K = st.hessian + sh.hessian;
  Vec9 f = -st.gradient - sh.gradient;
  Mat9 D = Mat9::Zero();
  const auto ds = condition_damping(stretch_conditions(x, rest), v, cs * ks);
  const auto dh = condition_damping(shear_conditions(x, rest), v, chd * kh);
  f += ds.force + dh.force;
  D -= ds.dforce_dv + dh.dforce_dv;
  if (air.density > 0) {
    const auto w = wind_force(x, v, air.velocity, air.density, air.normal, air.tangential);
    f += w.force;
    D -= w.dforce_dv;
  }
  TriangleSystem r;
  r.a = h * h * K + h * D;
  r.b = h * f - h * h * K * v;
  r.f = f;
  return r;
}

TEST(TriangleSystem, EqualsTheSumOfItsKernels) {
  Rng rng(41);
  int compressed = 0, stretched = 0;
  for (int trial = 0; trial < 400; ++trial) {
    auto c = random_triangle(rng);
    // Stretched, compressed (C < 0: no second-order stretch term) and sheared configurations.
    const double scale = 0.7 + 0.6 * rng.uniform();
    c.x *= scale;
    (scale < 1 ? compressed : stretched) += 1;
    const Vec9 v = random_vec<9>(rng, 0.5);
    AirDrag air;
    if (trial % 2 == 0) air = {Vec3(3 * rng.normal(), rng.normal(), rng.normal()), 1.2, 1.0, 0.05};
    const double ks = 500 + 2000 * rng.uniform(), kh = 100 + 500 * rng.uniform();
    const double cs = trial % 5 == 0 ? 0.0 : 0.002, chd = trial % 7 == 0 ? 0.0 : 0.004;
    const double h = 1.0 / 24 / (1 + trial % 4);
    const auto got = triangle_system(c.x, v, c.rest, ks, kh, cs, chd, air, h);
    const auto want = kernel_sum(c.x, v, c.rest, ks, kh, cs, chd, air, h);
    EXPECT_LT((got.a - want.a).norm(), 1e-12 * want.a.norm()) << "trial " << trial;
    EXPECT_LT((got.b - want.b).norm(), 1e-12 * want.b.norm()) << "trial " << trial;
    EXPECT_LT((got.f - want.f).norm(), 1e-12 * want.f.norm()) << "trial " << trial;
    EXPECT_LT((got.a - got.a.transpose()).norm(), 1e-14 * got.a.norm());
  }
  EXPECT_GT(compressed, 100);
  EXPECT_GT(stretched, 100);
}

TEST(TriangleSystem, AtRestOnlyTheDampingAndTheDragAct) {
  const TriangleRest r = triangle_rest({0, 0}, {0.2, 0}, {0, 0.1});
  Vec9 x;
  x << 0, 0, 0, 0.2, 0, 0, 0, 0, 0.1;
  const auto still = triangle_system(x, Vec9::Zero(), r, 1e3, 1e2, 0.002, 0.002, AirDrag{}, 0.04);
  EXPECT_LT(still.f.norm(), 1e-12);  // round-off of k √a (‖w‖ − 1)
  EXPECT_LT(still.b.norm(), 1e-12);
  EXPECT_GT(still.a.norm(), 0);  // the stiffness is there, only nothing drives it
}

}  // namespace
}  // namespace clothmix::sim
