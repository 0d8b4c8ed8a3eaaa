#pragma once
// Pure per-element kernels of the Baraff–Witkin model (Baraff & Witkin 1998, "Large steps in cloth
// simulation", §4; METHOD.md §2 eq. (1)). Each condition C(x) gives the energy E = ½ k C·C, the
// gradient ∂E/∂x = k Σ_c C_c ∂C_c/∂x (the force is its negative) and the Hessian
// ∂²E/∂x² = k Σ_c (∂C_c/∂x ∂C_c/∂xᵀ + C_c ∂²C_c/∂x²). The simulator only assembles and solves.
//
// Definiteness fix (docs/simulation.md): with `HessianMode::Definite` the term C_c ∂²C_c/∂x² is
// kept only where it is positive semidefinite — for stretch when the triangle is stretched along
// that direction (C_c > 0, since ‖w‖ is convex), never for shear and bend — so every block the
// solver sees is symmetric positive semidefinite and the system matrix stays SPD.
#include <Eigen/Core>

#include "clothmix/core/types.hpp"

namespace clothmix::sim {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

enum class HessianMode {
  None,      ///< energy and gradient only
  Exact,     ///< the true Hessian (for finite-difference tests)
  Definite,  ///< the definiteness-fixed Hessian the solver uses
};

/// Rest data of one triangle in the rest (u,v) parameterisation.
/// w_u = Σ_i du_i x_i and w_v = Σ_i dv_i x_i are the deformation gradient's columns, where
/// [w_u w_v] = [x1 − x0, x2 − x0] [Δu1 Δu2; Δv1 Δv2]⁻¹.
struct TriangleRest {
  Eigen::Vector3d du = Eigen::Vector3d::Zero();  ///< ∂w_u/∂x_i coefficients (sum to 0)
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();  ///< ∂w_v/∂x_i coefficients (sum to 0)
  double area = 0;                               ///< rest area a, m²
};

/// Rest data from the three rest (u,v) coordinates (metres). Throws InternalError when degenerate.
TriangleRest triangle_rest(const Eigen::Vector2d& uv0, const Eigen::Vector2d& uv1,
                           const Eigen::Vector2d& uv2);

/// One kernel result over 3 vertices (9 coordinates) or 4 (12 coordinates).
template <int D>
struct ElementResult {
  double energy = 0;
  Eigen::Matrix<double, D, 1> gradient = Eigen::Matrix<double, D, 1>::Zero();
  Eigen::Matrix<double, D, D> hessian = Eigen::Matrix<double, D, D>::Zero();
};

/// Conditions and their Jacobians for damping: C (m values) and ∂C/∂x (m × D).
template <int M, int D>
struct Conditions {
  Eigen::Matrix<double, M, 1> c = Eigen::Matrix<double, M, 1>::Zero();
  Eigen::Matrix<double, M, D> dc = Eigen::Matrix<double, M, D>::Zero();
};

/// Stretch (BW eq. 10, scaled for resolution independence):
///   C = √a (‖w_u‖ − b_u, ‖w_v‖ − b_v), E = ½ k C·C = ½ k a ((‖w_u‖ − b_u)² + (‖w_v‖ − b_v)²).
/// x = (x0, x1, x2) stacked (9), k in N/m, b_u = b_v = 1 at rest.
Conditions<2, 9> stretch_conditions(const Vec9& x, const TriangleRest& rest, double bu = 1,
                                    double bv = 1);
ElementResult<9> stretch_energy(const Vec9& x, const TriangleRest& rest, double k, HessianMode mode,
                                double bu = 1, double bv = 1);

/// Shear (BW eq. 11, scaled): C = √a w_u·w_v, E = ½ k a (w_u·w_v)².
Conditions<1, 9> shear_conditions(const Vec9& x, const TriangleRest& rest);
ElementResult<9> shear_energy(const Vec9& x, const TriangleRest& rest, double k, HessianMode mode);

/// Rest data of one bending edge (an interior edge shared by two triangles).
struct EdgeRest {
  double weight = 0;      ///< 3|e|² / (A0 + A1) at rest (makes k a per-length stiffness)
  double rest_angle = 0;  ///< θ0, radians
};

/// Bend (BW §4.3): the signed dihedral angle θ between the triangles (x0, x1, x2) and
/// (x1, x0, x3) across the edge x0–x1 (x2, x3 the opposite vertices), θ = 0 when flat,
///   C = √w (θ − θ0), E = ½ k w (θ − θ0)², k in N·m.
/// x = (x0, x1, x2, x3) stacked (12).
double dihedral_angle(const Vec12& x);
Conditions<1, 12> bend_conditions(const Vec12& x, const EdgeRest& rest);
ElementResult<12> bend_energy(const Vec12& x, const EdgeRest& rest, double k, HessianMode mode);

/// Condition damping (BW §4.5): d = −k_d Σ_c ∂C_c/∂x (∂C_c/∂x · v), with the velocity Jacobian
/// ∂d/∂v = −k_d ∂C/∂xᵀ ∂C/∂x (symmetric negative semidefinite). ∂d/∂x is dropped, as in BW.
template <int M, int D>
struct DampingResult {
  Eigen::Matrix<double, D, 1> force = Eigen::Matrix<double, D, 1>::Zero();
  Eigen::Matrix<double, D, D> dforce_dv = Eigen::Matrix<double, D, D>::Zero();
};
template <int M, int D>
DampingResult<M, D> condition_damping(const Conditions<M, D>& cond,
                                      const Eigen::Matrix<double, D, 1>& v, double kd) {
  DampingResult<M, D> r;
  const Eigen::Matrix<double, M, 1> cdot = cond.dc * v;
  r.force = -kd * cond.dc.transpose() * cdot;
  r.dforce_dv = -kd * cond.dc.transpose().lazyProduct(cond.dc);  // not Eigen's blocked GEMM
  return r;
}

/// Aerodynamic force on one triangle (x0, x1, x2) moving with vertex velocities v (9) in air
/// moving at `air` (m/s): with v_r = air − (v0+v1+v2)/3, n the unit normal, A the current area,
///   f = ½ ρ A (C_n (v_r·n)|v_r·n| n + C_t |v_t| v_t),  v_t = v_r − (v_r·n) n,
/// shared equally by the three vertices. Returns the 9 force components and ∂f/∂v (9 × 9,
/// symmetric negative semidefinite); the dependence on x through n and A is left out of the solve.
struct WindResult {
  Vec9 force = Vec9::Zero();
  Mat9 dforce_dv = Mat9::Zero();
};
WindResult wind_force(const Vec9& x, const Vec9& v, const Vec3& air, double air_density,
                      double drag_normal, double drag_tangential);

/// Air drag on a triangle (`wind_force`'s parameters): off when `density` is 0.
struct AirDrag {
  Vec3 velocity = Vec3::Zero();  ///< the air's velocity at the triangle, m/s
  double density = 0;            ///< kg/m³
  double normal = 0;             ///< C_n
  double tangential = 0;         ///< C_t
};

/// The membrane and air drag of one triangle in the linearised backward-Euler system
/// (M − h ∂f/∂v − h² ∂f/∂x) Δv = h (f + h ∂f/∂x v), in one pass: `a` = h² K + h D (9 × 9) and
/// `b` = h f − h² K v (9), `f` (9) the force, for
///   K = the Definite Hessians of `stretch_energy` (b_u = b_v = 1) and `shear_energy` with
///       stiffnesses k_s and k_h (N/m),
///   D = −∂f/∂v of their `condition_damping` with k_d = c_s k_s and c_h k_h (c in s), and of
///       `wind_force` (when `air.density` > 0),
/// the same terms as those kernels summed, formed from their structure instead of 9 × 9 products:
/// with d_i = ∂w_u/∂x_i, e_i = ∂w_v/∂x_i (`TriangleRest::du`, `dv`) every 3 × 3 block is
///   K_ij = d_i d_j K_uu + e_i e_j K_vv + d_i e_j K_uv + e_i d_j K_uvᵀ,
///   K_uu = k_s a n_u n_uᵀ + [C_u > 0] k_s C_u √a / ‖w_u‖ (I − n_u n_uᵀ) + k_h a w_v w_vᵀ,
///   K_vv = k_s a n_v n_vᵀ + [C_v > 0] k_s C_v √a / ‖w_v‖ (I − n_v n_vᵀ) + k_h a w_u w_uᵀ,
///   K_uv = k_h a w_v w_uᵀ (n = w / ‖w‖, C_u = √a (‖w_u‖ − 1), a the rest area),
/// D likewise with c_s k_s a n nᵀ and c_h k_h a w wᵀ, plus the drag's ∂f/∂v (the same block for
/// every pair). Equal to the kernels' sums up to rounding (tests/sim/energies_test.cpp).
struct TriangleSystem {
  Mat9 a = Mat9::Zero();
  Vec9 b = Vec9::Zero();
  Vec9 f = Vec9::Zero();
};
TriangleSystem triangle_system(const Vec9& x, const Vec9& v, const TriangleRest& rest,
                               double stretch_k, double shear_k, double stretch_damping,
                               double shear_damping, const AirDrag& air, double h);

}  // namespace clothmix::sim
