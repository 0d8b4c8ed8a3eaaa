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

namespace {

// The drag of wind_force per vertex: the force f / 3 each vertex gets and ∂f/∂v_r = j (3 × 3;
// ∂(f/3)/∂v_k = −j/9 for every vertex pair). Zero when the triangle is degenerate.
struct Drag {
  Vec3 force = Vec3::Zero();
  Mat3 j = Mat3::Zero();
};
Drag drag(const Vec9& x, const Vec9& v, const Vec3& air, double air_density, double drag_normal,
          double drag_tangential) {
  Drag r;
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
  r.j = q * 2.0 * drag_normal * std::abs(vn) * (n * n.transpose());
  if (lt > 1e-12)
    r.j += q * drag_tangential *
           (lt * (Mat3::Identity() - n * n.transpose()) + vt * vt.transpose() / lt);
  r.force = f / 3.0;
  return r;
}

}  // namespace

WindResult wind_force(const Vec9& x, const Vec9& v, const Vec3& air, double air_density,
                      double drag_normal, double drag_tangential) {
  WindResult r;
  const Drag d = drag(x, v, air, air_density, drag_normal, drag_tangential);
  for (int a = 0; a < 3; ++a) {
    r.force.segment<3>(3 * a) = d.force;
    for (int b = 0; b < 3; ++b) r.dforce_dv.block<3, 3>(3 * a, 3 * b) = -d.j / 9.0;
  }
  return r;
}

TriangleSystem triangle_system(const Vec9& x, const Vec9& v, const TriangleRest& rest,
                               double stretch_k, double shear_k, double stretch_damping,
                               double shear_damping, const AirDrag& air, double h) {
  const double a = rest.area, sa = std::sqrt(a);
  Vec3 wu = Vec3::Zero(), wv = Vec3::Zero(), wdu = Vec3::Zero(), wdv = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    wu += rest.du(i) * seg(x, i);
    wv += rest.dv(i) * seg(x, i);
    wdu += rest.du(i) * seg(v, i);
    wdv += rest.dv(i) * seg(v, i);
  }
  const double lu = wu.norm(), lv = wv.norm();
  const Vec3 nu = lu > 0 ? Vec3(wu / lu) : Vec3::Zero();
  const Vec3 nv = lv > 0 ? Vec3(wv / lv) : Vec3::Zero();
  // Conditions and their rates: C_u, C_v (stretch), C_h (shear).
  const double cu = sa * (lu - 1), cv = sa * (lv - 1), ch = sa * wu.dot(wv);
  const double cu_dot = sa * nu.dot(wdu), cv_dot = sa * nv.dot(wdv);
  const double ch_dot = sa * (wv.dot(wdu) + wu.dot(wdv));
  const double kds = stretch_damping * stretch_k, kdh = shear_damping * shear_k;
  // f_i = d_i F_u + e_i F_v (+ the drag's share).
  const double gs_u = stretch_k * cu + kds * cu_dot, gs_v = stretch_k * cv + kds * cv_dot;
  const double gh = shear_k * ch + kdh * ch_dot;
  const Vec3 fu = -sa * (gs_u * nu + gh * wv), fv = -sa * (gs_v * nv + gh * wu);
  // K's and D's 3 × 3 parts.
  const Mat3 nnu = nu * nu.transpose(), nnv = nv * nv.transpose();
  const Mat3 wwu = wu * wu.transpose(), wwv = wv * wv.transpose(), wvu = wv * wu.transpose();
  Mat3 kuu = stretch_k * a * nnu + shear_k * a * wwv;
  Mat3 kvv = stretch_k * a * nnv + shear_k * a * wwu;
  const Mat3 kuv = shear_k * a * wvu;
  if (cu > 0 && lu > 1e-12) kuu += (stretch_k * cu * sa / lu) * (Mat3::Identity() - nnu);
  if (cv > 0 && lv > 1e-12) kvv += (stretch_k * cv * sa / lv) * (Mat3::Identity() - nnv);
  const double h2 = h * h;
  const Mat3 auu = h2 * kuu + h * (kds * a * nnu + kdh * a * wwv);
  const Mat3 avv = h2 * kvv + h * (kds * a * nnv + kdh * a * wwu);
  const Mat3 auv = h2 * kuv + h * (kdh * a * wvu);
  const Mat3 avu = auv.transpose();
  // K v per vertex: d_i (K_uu ẇ_u + K_uv ẇ_v) + e_i (K_vv ẇ_v + K_uvᵀ ẇ_u).
  const Vec3 kv_u = kuu * wdu + kuv * wdv, kv_v = kvv * wdv + kuv.transpose() * wdu;
  TriangleSystem r;
  Mat3 drag_d = Mat3::Zero();
  Vec3 drag_f = Vec3::Zero();
  if (air.density > 0 && (air.normal > 0 || air.tangential > 0)) {
    const Drag d = drag(x, v, air.velocity, air.density, air.normal, air.tangential);
    drag_f = d.force;        // f / 3 at every vertex
    drag_d = h * d.j / 9.0;  // h (−∂(f/3)/∂v_k) in every block
  }
  for (int i = 0; i < 3; ++i) {
    const double di = rest.du(i), ei = rest.dv(i);
    const Vec3 fi = di * fu + ei * fv + drag_f;
    r.f.segment<3>(3 * i) = fi;
    r.b.segment<3>(3 * i) = h * fi - h2 * (di * kv_u + ei * kv_v);
    for (int j = 0; j < 3; ++j) {
      const double dj = rest.du(j), ej = rest.dv(j);
      r.a.block<3, 3>(3 * i, 3 * j) =
          (di * dj) * auu + (ei * ej) * avv + (di * ej) * auv + (ei * dj) * avu + drag_d;
    }
  }
  return r;
}

}  // namespace clothmix::sim
