#pragma once
// Private: 3×3 block kernels of the solvers (mpcg.cpp) in AVX2 + FMA, bit for bit the values of
// the plain forms they replace: C += A B for one B over many A (the multigrid's Galerkin products,
// as Eigen's `C.noalias() += A * B`), and the half-stored symmetric product y = A x (the CG's and
// the power iteration's).
#include <Eigen/Core>
#include <cstddef>

#include "clothmix/core/types.hpp"

#if defined(EIGEN_VECTORIZE_AVX) && defined(EIGEN_VECTORIZE_FMA)
#include <immintrin.h>
#define CLOTHMIX_BLOCK_PRODUCT_AVX 1
#endif

namespace clothmix::sim::detail {

/// B's values arranged once for `add_to`. With AVX and FMA, Eigen forms each column j of A B as
/// rows 0–1 in one packet, fma(A₂, B₂ⱼ, fma(A₁, B₁ⱼ, A₀ B₀ⱼ)) (A_k: rows 0–1 of A's column k), and
/// row 2 in scalars, (A₂₁ B₁ⱼ + A₂₂ B₂ⱼ) + A₂₀ B₀ⱼ, then adds C. `add_to` forms the same operations
/// with the operands in other lanes: rows 0–1 of columns 0 and 1 in one 4-wide packet, row 2 of
/// the three columns in another, with B's broadcasts made here once instead of for every A. Other
/// instruction sets use Eigen's product itself.
class BlockTimes {
 public:
  explicit BlockTimes(const Mat3& b) {
#ifdef CLOTHMIX_BLOCK_PRODUCT_AVX
    const double* p = b.data();  // column-major: B(k, j) = p[3j + k]
    for (int k = 0; k < 3; ++k) {
      b01_[k] = _mm256_setr_pd(p[k], p[k], p[3 + k], p[3 + k]);  // B(k, 0) ×2, B(k, 1) ×2
      b2_[k] = _mm_set1_pd(p[6 + k]);                            // B(k, 2) ×2
      row_[k] = _mm256_setr_pd(p[k], p[3 + k], p[6 + k], 0.0);   // row k of B
    }
#else
    b_ = b;
#endif
  }

  /// c += a B.
  void add_to(const Mat3& a, Mat3& c) const {
#ifdef CLOTHMIX_BLOCK_PRODUCT_AVX
    const double* ap = a.data();
    double* cp = c.data();
    // Rows 0–1 of A's columns, twice: the lanes of columns 0 and 1 of the product.
    const __m256d a0 = _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(ap));
    const __m256d a1 = _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(ap + 3));
    const __m256d a2 = _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(ap + 6));
    __m256d v = _mm256_mul_pd(a0, b01_[0]);
    v = _mm256_fmadd_pd(a1, b01_[1], v);
    v = _mm256_fmadd_pd(a2, b01_[2], v);
    _mm256_storeu2_m128d(cp + 3, cp, _mm256_add_pd(v, _mm256_loadu2_m128d(cp + 3, cp)));
    __m128d w = _mm_mul_pd(_mm256_castpd256_pd128(a0), b2_[0]);
    w = _mm_fmadd_pd(_mm256_castpd256_pd128(a1), b2_[1], w);
    w = _mm_fmadd_pd(_mm256_castpd256_pd128(a2), b2_[2], w);
    _mm_storeu_pd(cp + 6, _mm_add_pd(w, _mm_loadu_pd(cp + 6)));
    // Row 2 of the three columns (lane 3 unused).
    __m256d r = _mm256_add_pd(_mm256_mul_pd(_mm256_broadcast_sd(ap + 5), row_[1]),
                              _mm256_mul_pd(_mm256_broadcast_sd(ap + 8), row_[2]));
    r = _mm256_add_pd(r, _mm256_mul_pd(_mm256_broadcast_sd(ap + 2), row_[0]));
    const __m128d lo = _mm256_castpd256_pd128(r);
    const __m128d hi = _mm256_extractf128_pd(r, 1);
    _mm_store_sd(cp + 2, _mm_add_sd(lo, _mm_load_sd(cp + 2)));
    _mm_store_sd(cp + 5, _mm_add_sd(_mm_unpackhi_pd(lo, lo), _mm_load_sd(cp + 5)));
    _mm_store_sd(cp + 8, _mm_add_sd(hi, _mm_load_sd(cp + 8)));
#else
    c.noalias() += a * b_;
#endif
  }

 private:
#ifdef CLOTHMIX_BLOCK_PRODUCT_AVX
  __m256d b01_[3];
  __m128d b2_[3];
  __m256d row_[3];
#else
  Mat3 b_;
#endif
};

#ifdef CLOTHMIX_BLOCK_PRODUCT_AVX
/// The three columns of a 3×3 block (9 values, column-major, double or float) as doubles, in
/// lanes 0–2 (lane 3 unspecified); reads the 9 values only.
inline void block_columns(const double* b, __m256d& c0, __m256d& c1, __m256d& c2) {
  c0 = _mm256_loadu_pd(b);
  c1 = _mm256_loadu_pd(b + 3);
  c2 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(b + 6)), _mm_load_sd(b + 8), 1);
}
inline void block_columns(const float* b, __m256d& c0, __m256d& c1, __m256d& c2) {
  c0 = _mm256_cvtps_pd(_mm_loadu_ps(b));
  c1 = _mm256_cvtps_pd(_mm_loadu_ps(b + 3));
  const __m128 lo = _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(b + 6));
  c2 = _mm256_cvtps_pd(_mm_movelh_ps(lo, _mm_load_ss(b + 8)));
}
/// p[0..2] += lanes 0–2 of v.
inline void add3(double* p, __m256d v) {
  _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), _mm256_castpd256_pd128(v)));
  _mm_store_sd(p + 2, _mm_add_sd(_mm_load_sd(p + 2), _mm256_extractf128_pd(v, 1)));
}
#endif

/// y = A x from a half-stored symmetric block matrix: the diagonal blocks `diag(j)` (9 doubles,
/// column-major) and, per block column j, the strictly upper blocks u[ustart[j] .. ustart[j + 1])
/// (9 values each, column-major, double or float) at the scalar rows `rows`. Block A(i, j) gives
/// y_i += A(i, j) x_j and y_j += A(i, j)ᵀ x_i: half of the matrix is read. Every sum in the order
/// of the scalar form (the #else branch): (b₀ x₀ + b₁ x₁) + b₂ x₂, then added to its accumulator;
/// with AVX the three rows of a block's B x_j and of its Bᵀ x_i each in one packet.
template <typename T, typename Diag>
void half_stored_multiply(Index nb, const Diag& diag, const T* u, const int* ustart,
                          const int* rows, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.setZero(3 * nb);
  double* yp = y.data();
  const double* xp = x.data();
#ifdef CLOTHMIX_BLOCK_PRODUCT_AVX
  for (Index j = 0; j < nb; ++j) {
    const __m256d x0 = _mm256_broadcast_sd(xp + 3 * j);
    const __m256d x1 = _mm256_broadcast_sd(xp + 3 * j + 1);
    const __m256d x2 = _mm256_broadcast_sd(xp + 3 * j + 2);
    __m256d m0, m1, m2;
    block_columns(diag(j), m0, m1, m2);
    __m256d a = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(m0, x0), _mm256_mul_pd(m1, x1)),
                              _mm256_mul_pd(m2, x2));
    for (int q = ustart[j]; q < ustart[j + 1]; ++q) {
      __m256d c0, c1, c2;
      block_columns(u + 9 * static_cast<std::size_t>(q), c0, c1, c2);
      // x_i in lanes 0–2 (rows[q] < 3j: lane 3 reads x inside the vector).
      const __m256d xi = _mm256_loadu_pd(xp + rows[q]);
      // Bᵀ x_i: the products of each column with x_i, transposed so that lane c sums column c's.
      const __m256d p0 = _mm256_mul_pd(c0, xi), p1 = _mm256_mul_pd(c1, xi);
      const __m256d p2 = _mm256_mul_pd(c2, xi);
      const __m256d u0 = _mm256_unpacklo_pd(p0, p1), u1 = _mm256_unpackhi_pd(p0, p1);
      const __m256d u2 = _mm256_unpacklo_pd(p2, p2), u3 = _mm256_unpackhi_pd(p2, p2);
      const __m256d t0 = _mm256_permute2f128_pd(u0, u2, 0x20);
      const __m256d t1 = _mm256_permute2f128_pd(u1, u3, 0x20);
      const __m256d t2 = _mm256_permute2f128_pd(u0, u2, 0x31);
      a = _mm256_add_pd(a, _mm256_add_pd(_mm256_add_pd(t0, t1), t2));
      // B x_j into y_i.
      add3(yp + rows[q], _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(c0, x0), _mm256_mul_pd(c1, x1)),
                                       _mm256_mul_pd(c2, x2)));
    }
    add3(yp + 3 * j, a);
  }
#else
  for (Index j = 0; j < nb; ++j) {
    const double x0 = xp[3 * j], x1 = xp[3 * j + 1], x2 = xp[3 * j + 2];
    const double* m = diag(j);
    double a0 = m[0] * x0 + m[3] * x1 + m[6] * x2;
    double a1 = m[1] * x0 + m[4] * x1 + m[7] * x2;
    double a2 = m[2] * x0 + m[5] * x1 + m[8] * x2;
    for (int q = ustart[j]; q < ustart[j + 1]; ++q) {
      const T* b = u + 9 * static_cast<std::size_t>(q);
      const double* xi = xp + rows[q];
      double* yi = yp + rows[q];
      a0 += b[0] * xi[0] + b[1] * xi[1] + b[2] * xi[2];
      a1 += b[3] * xi[0] + b[4] * xi[1] + b[5] * xi[2];
      a2 += b[6] * xi[0] + b[7] * xi[1] + b[8] * xi[2];
      yi[0] += b[0] * x0 + b[3] * x1 + b[6] * x2;
      yi[1] += b[1] * x0 + b[4] * x1 + b[7] * x2;
      yi[2] += b[2] * x0 + b[5] * x1 + b[8] * x2;
    }
    yp[3 * j] += a0;
    yp[3 * j + 1] += a1;
    yp[3 * j + 2] += a2;
  }
#endif
}

}  // namespace clothmix::sim::detail
