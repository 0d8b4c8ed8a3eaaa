#include "clothmix/sim/energies.hpp"

#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "clothmix/core/error.hpp"

namespace clothmix::sim {

TriangleRest triangle_rest(const Eigen::Vector2d& uv0, const Eigen::Vector2d& uv1,
                           const Eigen::Vector2d& uv2) {
  const double du1 = uv1.x() - uv0.x(), dv1 = uv1.y() - uv0.y();
  const double du2 = uv2.x() - uv0.x(), dv2 = uv2.y() - uv0.y();
  const double det = du1 * dv2 - du2 * dv1;
  if (!(std::abs(det) > 1e-14)) throw InternalError("degenerate rest triangle");
  TriangleRest r;
  // [w_u w_v] = [Δx1 Δx2] D⁻¹ with D = [Δu1 Δu2; Δv1 Δv2].
  r.du(1) = dv2 / det;
  r.du(2) = -dv1 / det;
  r.du(0) = -(r.du(1) + r.du(2));
  r.dv(1) = -du2 / det;
  r.dv(2) = du1 / det;
  r.dv(0) = -(r.dv(1) + r.dv(2));
  r.area = 0.5 * std::abs(det);
  return r;
}

namespace {

inline Vec3 seg(const Vec9& x, int i) { return x.segment<3>(3 * i); }

template <int M, int D>
ElementResult<D> from_conditions(const Conditions<M, D>& cond, double k) {
  ElementResult<D> r;
  r.energy = 0.5 * k * cond.c.squaredNorm();
  r.gradient = k * cond.dc.transpose() * cond.c;
  // lazyProduct: Eigen would send the 9×2 · 2×9 product to its blocked GEMM (packing and all).
  r.hessian = k * cond.dc.transpose().lazyProduct(cond.dc);
  return r;
}

}  // namespace

Conditions<2, 9> stretch_conditions(const Vec9& x, const TriangleRest& rest, double bu, double bv) {
  const double sa = std::sqrt(rest.area);
  Vec3 wu = Vec3::Zero(), wv = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    wu += rest.du(i) * seg(x, i);
    wv += rest.dv(i) * seg(x, i);
  }
  const double lu = wu.norm(), lv = wv.norm();
  Conditions<2, 9> c;
  c.c << sa * (lu - bu), sa * (lv - bv);
  const Vec3 nu = lu > 0 ? Vec3(wu / lu) : Vec3::Zero();
  const Vec3 nv = lv > 0 ? Vec3(wv / lv) : Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    c.dc.block<1, 3>(0, 3 * i) = sa * rest.du(i) * nu.transpose();
    c.dc.block<1, 3>(1, 3 * i) = sa * rest.dv(i) * nv.transpose();
  }
  return c;
}

ElementResult<9> stretch_energy(const Vec9& x, const TriangleRest& rest, double k, HessianMode mode,
                                double bu, double bv) {
  const auto cond = stretch_conditions(x, rest, bu, bv);
  auto r = from_conditions(cond, k);
  if (mode == HessianMode::None) return r;
  // C_c ∂²C_c/∂x_i∂x_j = C_c √a d_i d_j (I − ŵŵᵀ) / ‖w‖, PSD iff C_c ≥ 0.
  const double sa = std::sqrt(rest.area);
  for (int dir = 0; dir < 2; ++dir) {
    const double cval = cond.c(dir);
    if (mode == HessianMode::Definite && cval <= 0) continue;
    const Eigen::Vector3d& d = dir == 0 ? rest.du : rest.dv;
    Vec3 w = Vec3::Zero();
    for (int i = 0; i < 3; ++i) w += d(i) * seg(x, i);
    const double l = w.norm();
    if (!(l > 1e-12)) continue;
    const Vec3 n = w / l;
    const Mat3 p = (Mat3::Identity() - n * n.transpose()) * (k * cval * sa / l);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.hessian.block<3, 3>(3 * i, 3 * j) += d(i) * d(j) * p;
  }
  return r;
}

Conditions<1, 9> shear_conditions(const Vec9& x, const TriangleRest& rest) {
  const double sa = std::sqrt(rest.area);
  Vec3 wu = Vec3::Zero(), wv = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    wu += rest.du(i) * seg(x, i);
    wv += rest.dv(i) * seg(x, i);
  }
  Conditions<1, 9> c;
  c.c(0) = sa * wu.dot(wv);
  for (int i = 0; i < 3; ++i)
    c.dc.block<1, 3>(0, 3 * i) = sa * (rest.du(i) * wv + rest.dv(i) * wu).transpose();
  return c;
}

ElementResult<9> shear_energy(const Vec9& x, const TriangleRest& rest, double k, HessianMode mode) {
  const auto cond = shear_conditions(x, rest);
  auto r = from_conditions(cond, k);
  if (mode != HessianMode::Exact) return r;
  // C ∂²C/∂x_i∂x_j = C √a (du_i dv_j + dv_i du_j) I (indefinite: dropped in Definite mode).
  const double s = k * cond.c(0) * std::sqrt(rest.area);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.hessian.block<3, 3>(3 * i, 3 * j) +=
          s * (rest.du(i) * rest.dv(j) + rest.dv(i) * rest.du(j)) * Mat3::Identity();
  return r;
}

namespace {

// θ = atan2((n0 × n1)·ê, n0·n1) with n0 = e × (x2 − x0), n1 = (x3 − x0) × e, e = x1 − x0.
template <class T>
T dihedral_t(const Eigen::Matrix<T, 12, 1>& x) {
  using V3 = Eigen::Matrix<T, 3, 1>;
  const V3 x0 = x.template segment<3>(0), x1 = x.template segment<3>(3);
  const V3 x2 = x.template segment<3>(6), x3 = x.template segment<3>(9);
  const V3 e = x1 - x0;
  const V3 n0 = e.cross(x2 - x0), n1 = (x3 - x0).cross(e);
  using std::atan2;
  using std::sqrt;
  const T el = sqrt(e.squaredNorm());
  return atan2(n0.cross(n1).dot(e) / el, n0.dot(n1));
}

// ∂θ/∂x (Bridson et al. 2003 in the sign convention of dihedral_t): with heights h_k = |n_k|/|e|,
// unit normals N_k and edge parameters t_k of the projections of x2, x3 onto the edge,
//   g2 = −N0/h0, g3 = −N1/h1, g0 = (1−t2) N0/h0 + (1−t3) N1/h1, g1 = t2 N0/h0 + t3 N1/h1.
template <class T>
Eigen::Matrix<T, 12, 1> dihedral_gradient_t(const Eigen::Matrix<T, 12, 1>& x) {
  using V3 = Eigen::Matrix<T, 3, 1>;
  const V3 x0 = x.template segment<3>(0), x1 = x.template segment<3>(3);
  const V3 x2 = x.template segment<3>(6), x3 = x.template segment<3>(9);
  const V3 e = x1 - x0;
  const V3 n0 = e.cross(x2 - x0), n1 = (x3 - x0).cross(e);
  const T e2 = e.squaredNorm();
  using std::sqrt;
  const T el = sqrt(e2);
  // N/h = n/|n| · |e|/|n| = n |e| / |n|².
  const V3 a0 = n0 * (el / n0.squaredNorm());
  const V3 a1 = n1 * (el / n1.squaredNorm());
  const T t2 = (x2 - x0).dot(e) / e2, t3 = (x3 - x0).dot(e) / e2;
  Eigen::Matrix<T, 12, 1> g;
  g.template segment<3>(0) = (T(1) - t2) * a0 + (T(1) - t3) * a1;
  g.template segment<3>(3) = t2 * a0 + t3 * a1;
  g.template segment<3>(6) = -a0;
  g.template segment<3>(9) = -a1;
  return g;
}

}  // namespace

double dihedral_angle(const Vec12& x) { return dihedral_t<double>(x); }

Conditions<1, 12> bend_conditions(const Vec12& x, const EdgeRest& rest) {
  const double sw = std::sqrt(rest.weight);
  Conditions<1, 12> c;
  c.c(0) = sw * (dihedral_angle(x) - rest.rest_angle);
  c.dc = sw * dihedral_gradient_t<double>(x).transpose();
  return c;
}

ElementResult<12> bend_energy(const Vec12& x, const EdgeRest& rest, double k, HessianMode mode) {
  const auto cond = bend_conditions(x, rest);
  auto r = from_conditions(cond, k);
  if (mode != HessianMode::Exact) return r;
  // The exact Hessian adds k w (θ − θ0) ∂²θ/∂x², ∂²θ/∂x² by forward differentiation of the
  // closed-form gradient (indefinite: dropped in Definite mode).
  using AD = Eigen::AutoDiffScalar<Vec12>;
  Eigen::Matrix<AD, 12, 1> xa;
  for (int i = 0; i < 12; ++i) xa(i) = AD(x(i), 12, i);
  const auto ga = dihedral_gradient_t<AD>(xa);
  Mat12 h;
  for (int i = 0; i < 12; ++i) h.row(i) = ga(i).derivatives().transpose();
  h = 0.5 * (h + h.transpose());
  r.hessian += k * rest.weight * (dihedral_angle(x) - rest.rest_angle) * h;
  return r;
}

WindResult wind_force(const Vec9& x, const Vec9& v, const Vec3& air, double air_density,
                      double drag_normal, double drag_tangential) {
  WindResult r;
  const Vec3 x0 = x.segment<3>(0), x1 = x.segment<3>(3), x2 = x.segment<3>(6);
  const Vec3 cr = (x1 - x0).cross(x2 - x0);
  const double twice_area = cr.norm();
  if (!(twice_area > 1e-14)) return r;
  const Vec3 n = cr / twice_area;
  const double area = 0.5 * twice_area;
  const Vec3 vr = air - (v.segment<3>(0) + v.segment<3>(3) + v.segment<3>(6)) / 3.0;
  const double vn = vr.dot(n);
  const Vec3 vt = vr - vn * n;
  const double lt = vt.norm();
  const double q = 0.5 * air_density * area;
  const Vec3 f = q * (drag_normal * vn * std::abs(vn) * n + drag_tangential * lt * vt);
  // ∂f/∂v_r = q (2 C_n |v_n| n nᵀ + C_t (|v_t| P + v_t v_tᵀ / |v_t|)), P = I − n nᵀ.
  Mat3 j = q * 2.0 * drag_normal * std::abs(vn) * (n * n.transpose());
  if (lt > 1e-12)
    j += q * drag_tangential *
         (lt * (Mat3::Identity() - n * n.transpose()) + vt * vt.transpose() / lt);
  for (int a = 0; a < 3; ++a) {
    r.force.segment<3>(3 * a) = f / 3.0;
    for (int b = 0; b < 3; ++b) r.dforce_dv.block<3, 3>(3 * a, 3 * b) = -j / 9.0;
  }
  return r;
}

}  // namespace clothmix::sim
