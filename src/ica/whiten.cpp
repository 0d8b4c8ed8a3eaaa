// Row centring and PCA whitening by three routes (docs/ica.md): the N × N Gram matrix, randomized
// subspace iteration, or a dense thin SVD. The data are only ever read in row blocks that are cast
// to double and centred, so no m × m or m × N intermediate is formed (except by the dense route).
#include "clothmix/ica/whiten.hpp"

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"

namespace clothmix::ica {

namespace {

constexpr Index kBlockRows = 256;

/// out += X Ω for a column-major nr × n matrix X (column j at x + j ld) and the sparse sign Ω of
/// sketch_first, row strip by row strip (kStrip rows: the strip of out, kStrip × l, stays in L1
/// and each column of X is read once). With `mean` set, also the row means of X into it and
/// returns ‖X − mean 1ᵀ‖_F² (a second sweep over the strip, still in cache); otherwise returns 0.
/// Per-row accumulators only, so the sums are the same whatever the vector width.
double sparse_sketch(const double* x, Index ld, Index nr, Index n, const Eigen::ArrayXXi& col,
                     const Eigen::ArrayXXd& sgn, Eigen::MatrixXd& out, Eigen::VectorXd* mean) {
  constexpr Index kStrip = 32;
  const Index zeta = col.rows();
  double ss = 0;
  double sum[kStrip], sq[kStrip];
  for (Index i0 = 0; i0 < nr; i0 += kStrip) {
    const Index ni = std::min(kStrip, nr - i0);
    for (Index i = 0; i < ni; ++i) sum[i] = 0;
    for (Index j = 0; j < n; ++j) {
      const double* xp = x + i0 + j * ld;
      if (mean)
        for (Index i = 0; i < ni; ++i) sum[i] += xp[i];
      for (Index k = 0; k < zeta; ++k) {
        double* op = out.data() + i0 + Index(col(k, j)) * out.outerStride();
        if (sgn(k, j) > 0)
          for (Index i = 0; i < ni; ++i) op[i] += xp[i];
        else
          for (Index i = 0; i < ni; ++i) op[i] -= xp[i];
      }
    }
    if (!mean) continue;
    for (Index i = 0; i < ni; ++i) {
      sum[i] /= double(n);
      sq[i] = 0;
    }
    for (Index j = 0; j < n; ++j) {
      const double* xp = x + i0 + j * ld;
      for (Index i = 0; i < ni; ++i) {
        const double d = xp[i] - sum[i];
        sq[i] += d * d;
      }
    }
    for (Index i = 0; i < ni; ++i) {
      (*mean)(i0 + i) = sum[i];
      ss += sq[i];
    }
  }
  return ss;
}

/// Reads x in row blocks, cast to double and centred by `mean`.
template <typename Scalar>
class CentredBlocks {
 public:
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  CentredBlocks(const Eigen::Ref<const Mat>& x, Eigen::VectorXd& mean) : x_(x), mean_(mean) {}
  Index rows() const { return x_.rows(); }
  bool all_finite() const { return x_.allFinite(); }
  Index cols() const { return x_.cols(); }
  Index blocks() const { return (x_.rows() + kBlockRows - 1) / kBlockRows; }
  Index block_start(Index b) const { return b * kBlockRows; }
  Index block_rows(Index b) const { return std::min(kBlockRows, x_.rows() - b * kBlockRows); }
  /// Fills `buf` (rows × N) with the centred double rows of block b.
  void fill(Index b, Eigen::MatrixXd& buf) const {
    const Index r0 = block_start(b), nr = block_rows(b);
    buf = x_.middleRows(r0, nr).template cast<double>();
    buf.colwise() -= mean_.segment(r0, nr);
  }
  /// First pass: computes block b's row means (into the mean) and adds ‖Xc_b‖_F² to `ss`, then
  /// fills `buf` as fill() does. Every row's mean depends on its own block only, so the first
  /// pass of every route computes the means and no separate pass over x is needed.
  void fill_first(Index b, Eigen::MatrixXd& buf, double& ss) const {
    const Index r0 = block_start(b), nr = block_rows(b);
    buf = x_.middleRows(r0, nr).template cast<double>();
    mean_.segment(r0, nr) = buf.rowwise().sum() / double(x_.cols());
    buf.colwise() -= mean_.segment(r0, nr);
    ss += buf.squaredNorm();
  }
  /// First pass of the randomized route: the block's means and ‖Xc_b‖_F² (as fill_first), then
  /// out = Xc_b Ω for the sparse sign test matrix Ω (N × l; row j, frame j, has ζ entries ±1 at
  /// columns col(k, j) with signs sgn(k, j), k < ζ). Double storage reads x directly (the
  /// centring is the rank-1 term μ_b (1ᵀΩ), `omega_sum`); float storage fills `buf` first.
  void sketch_first(Index b, const Eigen::ArrayXXi& col, const Eigen::ArrayXXd& sgn,
                    const Eigen::RowVectorXd& omega_sum, Eigen::MatrixXd& out, Eigen::MatrixXd& buf,
                    double& ss) const {
    const Index r0 = block_start(b), nr = block_rows(b);
    out.setZero(nr, omega_sum.size());
    if constexpr (std::is_same_v<Scalar, double>) {
      Eigen::VectorXd mu(nr);
      ss += sparse_sketch(x_.data() + r0, x_.outerStride(), nr, x_.cols(), col, sgn, out, &mu);
      mean_.segment(r0, nr) = mu;
      out.noalias() -= mu * omega_sum;
    } else {
      (void)omega_sum;
      fill_first(b, buf, ss);
      sparse_sketch(buf.data(), buf.outerStride(), nr, buf.cols(), col, sgn, out, nullptr);
    }
  }
  /// out = Xc_b q (block b's rows × l). Double storage multiplies x directly and centres by a
  /// rank-1 correction (no copy of the block); float storage fills `buf` (kept for
  /// add_transposed_times).
  void times(Index b, const Eigen::MatrixXd& q, Eigen::MatrixXd& out, Eigen::MatrixXd& buf) const {
    const Index r0 = block_start(b), nr = block_rows(b);
    if constexpr (std::is_same_v<Scalar, double>) {
      out.noalias() = x_.middleRows(r0, nr) * q;
      out.noalias() -= mean_.segment(r0, nr) * q.colwise().sum();
    } else {
      fill(b, buf);
      out.noalias() = buf * q;
    }
  }
  /// acc += Xc_bᵀ y, except that for double storage the centring term μ_bᵀ y is added to `corr`
  /// (1 × l) instead; the caller subtracts it from every row of acc after the last block.
  void add_transposed_times(Index b, const Eigen::MatrixXd& y, const Eigen::MatrixXd& buf,
                            Eigen::MatrixXd& acc, Eigen::RowVectorXd& corr) const {
    const Index r0 = block_start(b), nr = block_rows(b);
    if constexpr (std::is_same_v<Scalar, double>) {
      acc.noalias() += x_.middleRows(r0, nr).transpose() * y;
      corr.noalias() += mean_.segment(r0, nr).transpose() * y;
    } else {
      acc.noalias() += buf.transpose() * y;
    }
  }

 private:
  const Eigen::Ref<const Mat>& x_;
  Eigen::VectorXd& mean_;
};

class Progress {
 public:
  Progress(const ProgressCallback& cb, Index total_passes_blocks)
      : cb_(cb), total_(std::max<Index>(1, total_passes_blocks)) {}
  void step(const std::string& what) {
    ++done_;
    if (cb_ && (done_ % 8 == 0 || done_ == total_))
      report_progress(cb_, {"whiten", std::min(1.0, double(done_) / double(total_)), what});
  }

 private:
  const ProgressCallback& cb_;
  Index total_;
  Index done_ = 0;
};

/// After the first pass (which computed the means and ‖Xc‖_F²): NaN or Inf anywhere in x makes
/// a row sum non-finite, so the full check of x only runs when a sum is not finite (it then tells
/// bad input from values too large to square in double).
template <typename Scalar>
void check_finite(const CentredBlocks<Scalar>& xc, const Eigen::VectorXd& mean, double ss) {
  if (mean.allFinite() && std::isfinite(ss)) return;
  if (!xc.all_finite())
    throw UsageError("ica: the input contains NaN or Inf (expected finite values)");
  throw UsageError(
      "ica: the input's sum of squares overflows double (expected values well below 1e150; "
      "rescale the data)");
}

int count_rank(const Eigen::VectorXd& sigma, double tol) {
  if (sigma.size() == 0 || !(sigma(0) > 0)) return 0;
  int r = 0;
  while (r < sigma.size() && sigma(r) > tol * sigma(0)) ++r;
  return r;
}

int count_components(const Eigen::VectorXd& sigma, int rank, double total_ss,
                     const WhitenOptions& o, Index m, Index n, int& wanted);

/// a from the options: explicit count (checked against the rank) or the smallest count whose
/// squared singular values reach `variance` of total_ss (capped at the rank and at
/// max_components); sets w.variance_components.
int choose_components(const Eigen::VectorXd& sigma, const WhitenOptions& o, Index m, Index n,
                      Whitening& w) {
  const int a = count_components(sigma, w.rank, w.total_ss, o, m, n, w.variance_components);
  return o.components == 0 && o.max_components > 0 ? std::min(a, o.max_components) : a;
}

int count_components(const Eigen::VectorXd& sigma, int rank, double total_ss,
                     const WhitenOptions& o, Index m, Index n, int& wanted) {
  if (o.components > 0) {
    if (o.components > rank)
      throw UsageError(fmt::format(
          "ica: {} components requested but the centred {} × {} data have numerical rank {} "
          "(expected at most {} components)",
          o.components, m, n, rank, rank));
    wanted = o.components;
    return o.components;
  }
  double acc = 0;
  for (int i = 0; i < rank; ++i) {
    acc += sigma(i) * sigma(i);
    if (acc >= o.variance * total_ss) return wanted = i + 1;
  }
  // Not reached: the whole rank, or (a truncated randomized basis) more than was computed.
  wanted = rank < std::min(m, n - 1) && rank == sigma.size() ? -1 : rank;
  return rank;
}

void validate(Index m, Index n, const WhitenOptions& o) {
  if (m < 2)
    throw UsageError(fmt::format(
        "ica: the input has {} row(s) (expected at least 2 rows = observed signals)", m));
  if (n < 2)
    throw UsageError(fmt::format(
        "ica: the input has {} column(s) (expected at least 2 columns = samples/frames)", n));
  if (o.max_components < 0)
    throw UsageError(
        fmt::format("ica: max_components = {} (expected ≥ 0; 0 = no cap)", o.max_components));
  if (o.components < 0)
    throw UsageError(
        fmt::format("ica: components = {} (expected ≥ 0; 0 = by variance)", o.components));
  if (o.components == 0 && !(o.variance > 0 && o.variance <= 1))
    throw UsageError(fmt::format("ica: variance = {} (expected a fraction in (0, 1])", o.variance));
  if (o.oversampling < 0)
    throw UsageError(fmt::format("ica: oversampling = {} (expected ≥ 0)", o.oversampling));
  if (o.power_iterations < 1)
    throw UsageError(fmt::format("ica: power_iterations = {} (expected ≥ 1)", o.power_iterations));
}

/// Orthonormal basis (thin Q) of the columns of y (rows × l, rows ≥ l).
Eigen::MatrixXd orthonormalize(const Eigen::MatrixXd& y) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
  return qr.householderQ() * Eigen::MatrixXd::Identity(y.rows(), y.cols());
}

template <typename Scalar>
void whiten_gram(const CentredBlocks<Scalar>& xc, const WhitenOptions& o, Whitening& w) {
  const Index m = xc.rows(), n = xc.cols();
  Progress progress(o.progress, 2 * xc.blocks());
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd buf;
  double ss = 0;
  for (Index b = 0; b < xc.blocks(); ++b) {
    xc.fill_first(b, buf, ss);  // the row means come from this pass
    g.selfadjointView<Eigen::Lower>().rankUpdate(buf.transpose());
    progress.step("Gram matrix");
  }
  check_finite(xc, w.mean, ss);
  w.total_ss = g.diagonal().sum();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(g);
  if (es.info() != Eigen::Success) throw InternalError("ica: Gram eigen-decomposition failed");
  Eigen::VectorXd sigma(n);
  for (Index i = 0; i < n; ++i) sigma(i) = std::sqrt(std::max(0.0, es.eigenvalues()(n - 1 - i)));
  w.rank = std::min<int>(count_rank(sigma, o.rank_tolerance), int(std::min(m, n - 1)));
  const int a = choose_components(sigma, o, m, n, w);
  Eigen::MatrixXd v(n, a);
  for (int i = 0; i < a; ++i) v.col(i) = es.eigenvectors().col(n - 1 - i);
  w.singular = sigma.head(a);
  // U = Xc V Σ⁻¹, one more pass.
  w.basis.resize(m, a);
  const Eigen::VectorXd inv = w.singular.cwiseInverse();
  for (Index b = 0; b < xc.blocks(); ++b) {
    xc.fill(b, buf);
    w.basis.middleRows(xc.block_start(b), xc.block_rows(b)).noalias() = buf * v;
    progress.step("left singular vectors");
  }
  w.basis = w.basis * inv.asDiagonal();
  w.z = std::sqrt(double(n)) * v.transpose();
  w.route = "gram";
}

template <typename Scalar>
void whiten_randomized(const CentredBlocks<Scalar>& xc, const WhitenOptions& o, Whitening& w) {
  const Index m = xc.rows(), n = xc.cols();
  const Index limit = std::min(m, n);
  // The basis: the count (or the cap of a count by variance) plus oversampling, else 64 to start.
  const int known = o.components > 0 ? o.components : o.max_components;
  Index l = known > 0 ? std::min<Index>(known + o.oversampling, limit) : std::min<Index>(64, limit);
  Rng rng = Rng(o.seed).split(0x5EED);
  Eigen::MatrixXd buf, y(m, 0);
  for (;;) {
    // Sparse sign test matrix Ω (N × l): each frame (row) has ζ = min(8, l) entries ±1 in
    // distinct columns (Martinsson & Tropp 2020, §9.2; Tropp et al. 2019). Xc Ω then costs ζ, not
    // l, multiply-adds per entry of x and is done in the pass that computes the means; the power
    // iteration that follows makes the basis as good as a Gaussian one's.
    const Index zeta = std::min<Index>(8, l);
    Eigen::ArrayXXi col(zeta, n);
    Eigen::ArrayXXd sgn(zeta, n);
    Eigen::RowVectorXd omega_sum = Eigen::RowVectorXd::Zero(l);
    std::vector<int> perm(static_cast<std::size_t>(l));
    for (Index j = 0; j < n; ++j) {
      for (Index c = 0; c < l; ++c) perm[std::size_t(c)] = int(c);
      for (Index k = 0; k < zeta; ++k) {  // partial Fisher–Yates: ζ distinct columns
        const Index pick = k + Index(rng.below(std::uint64_t(l - k)));
        std::swap(perm[std::size_t(k)], perm[std::size_t(pick)]);
        col(k, j) = perm[std::size_t(k)];
        sgn(k, j) = (rng.next_u64() >> 63) ? 1.0 : -1.0;
        omega_sum(col(k, j)) += sgn(k, j);
      }
    }
    Eigen::MatrixXd q;
    Progress progress(o.progress, (o.power_iterations + 1) * xc.blocks());
    // q fused passes of Z = Xcᵀ (Xc Q), each orthonormalised (subspace iteration on Xcᵀ Xc); the
    // first with Q = Ω, sparse, in the pass that also computes the row means and ‖Xc‖_F².
    for (int it = 0; it < o.power_iterations; ++it) {
      Eigen::MatrixXd zacc = Eigen::MatrixXd::Zero(n, l);
      Eigen::RowVectorXd corr = Eigen::RowVectorXd::Zero(l);
      Eigen::MatrixXd yb;
      double ss = 0;
      for (Index b = 0; b < xc.blocks(); ++b) {
        if (it == 0)
          xc.sketch_first(b, col, sgn, omega_sum, yb, buf, ss);
        else
          xc.times(b, q, yb, buf);
        xc.add_transposed_times(b, yb, buf, zacc, corr);
        progress.step(
            fmt::format("randomized SVD, power iteration {}/{}", it + 1, o.power_iterations));
      }
      if (it == 0) {
        check_finite(xc, w.mean, ss);
        w.total_ss = ss;
      }
      zacc.rowwise() -= corr;
      q = orthonormalize(zacc);
    }
    // Y = Xc Q; Xc ≈ Y Qᵀ.
    y.resize(m, l);
    Eigen::MatrixXd yb;
    for (Index b = 0; b < xc.blocks(); ++b) {
      xc.times(b, q, yb, buf);
      y.middleRows(xc.block_start(b), xc.block_rows(b)) = yb;
      progress.step("randomized SVD, projection");
    }
    // Thin SVD of Y by QR: Y = Qy R, R = Ur S Wrᵀ → Xc ≈ (Qy Ur) S (Q Wr)ᵀ.
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
    const Eigen::MatrixXd r = qr.matrixQR().topRows(l).triangularView<Eigen::Upper>();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd sigma = svd.singularValues();
    w.rank = std::min<int>(count_rank(sigma, o.rank_tolerance), int(std::min(m, n - 1)));
    // By variance: grow the basis until the target is reached or the basis is complete.
    if (o.components == 0 && o.max_components == 0 && l < limit && w.rank == l) {
      const double got = sigma.squaredNorm();
      if (got < o.variance * w.total_ss) {
        l = std::min<Index>(2 * l, limit);
        continue;
      }
    }
    const int a = choose_components(sigma, o, m, n, w);
    w.singular = sigma.head(a);
    const Eigen::MatrixXd qy = qr.householderQ() * Eigen::MatrixXd::Identity(m, l);
    w.basis.noalias() = qy * svd.matrixU().leftCols(a);
    const Eigen::MatrixXd v = q * svd.matrixV().leftCols(a);
    w.z = std::sqrt(double(n)) * v.transpose();
    w.route = "randomized";
    return;
  }
}

template <typename Scalar>
void whiten_dense(const CentredBlocks<Scalar>& xc, const WhitenOptions& o, Whitening& w) {
  const Index m = xc.rows(), n = xc.cols();
  Eigen::MatrixXd c(m, n), buf;
  double ss = 0;
  for (Index b = 0; b < xc.blocks(); ++b) {
    xc.fill_first(b, buf, ss);
    c.middleRows(xc.block_start(b), xc.block_rows(b)) = buf;
  }
  check_finite(xc, w.mean, ss);
  w.total_ss = c.squaredNorm();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(c, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sigma = svd.singularValues();
  w.rank = std::min<int>(count_rank(sigma, o.rank_tolerance), int(std::min(m, n - 1)));
  const int a = choose_components(sigma, o, m, n, w);
  w.singular = sigma.head(a);
  w.basis = svd.matrixU().leftCols(a);
  w.z = std::sqrt(double(n)) * svd.matrixV().leftCols(a).transpose();
  w.route = "dense";
  report_progress(o.progress, {"whiten", 1.0, "dense SVD"});
}

template <typename Scalar>
Whitening whiten_impl(const Eigen::Ref<const Eigen::Matrix<Scalar, -1, -1>>& x,
                      const WhitenOptions& o) {
  validate(x.rows(), x.cols(), o);
  Whitening w;
  w.mean = Eigen::VectorXd::Zero(x.rows());  // filled by the first pass of the route
  CentredBlocks<Scalar> xc(x, w.mean);
  WhitenRoute route = o.route;
  if (route == WhitenRoute::Auto)
    route = choose_route(x.rows(), x.cols(), o.components > 0 ? o.components : o.max_components,
                         o.oversampling, o.power_iterations);
  switch (route) {
    case WhitenRoute::Gram:
      whiten_gram(xc, o, w);
      break;
    case WhitenRoute::Randomized:
      whiten_randomized(xc, o, w);
      break;
    default:
      whiten_dense(xc, o, w);
      break;
  }
  w.explained = w.total_ss > 0 ? w.singular.squaredNorm() / w.total_ss : 0.0;
  return w;
}

}  // namespace

WhitenRoute choose_route(Index m, Index n, int components, int oversampling, int power_iterations) {
  const double dm = double(m), dn = double(n);
  if (dm * dn <= 2.0e5 || std::min(m, n) <= 64) return WhitenRoute::Dense;
  if (m < n) return components > 0 ? WhitenRoute::Randomized : WhitenRoute::Dense;
  // Flop estimates: Gram = m n² (syrk) + ~9 n³ (eigenvectors); randomized = (2q + 1) passes of
  // 2 m n l.
  const double gram = dm * dn * dn + 9.0 * dn * dn * dn;
  if (components > 0) {
    const double l = double(components + oversampling);
    const double rand = (2.0 * power_iterations + 1.0) * 2.0 * dm * dn * l;
    if (l < 0.5 * dn && rand < gram) return WhitenRoute::Randomized;
    return WhitenRoute::Gram;
  }
  return n > 4000 ? WhitenRoute::Randomized : WhitenRoute::Gram;
}

Whitening whiten(const Eigen::Ref<const Eigen::MatrixXd>& x, const WhitenOptions& options) {
  return whiten_impl<double>(x, options);
}

Whitening whiten(const Eigen::Ref<const Eigen::MatrixXf>& x, const WhitenOptions& options) {
  return whiten_impl<float>(x, options);
}

}  // namespace clothmix::ica
