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

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"

namespace clothmix::ica {

namespace {

constexpr Index kBlockRows = 256;

/// Reads x in row blocks, cast to double and centred by `mean`.
template <typename Scalar>
class CentredBlocks {
 public:
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  CentredBlocks(const Eigen::Ref<const Mat>& x, const Eigen::VectorXd& mean) : x_(x), mean_(mean) {}
  Index rows() const { return x_.rows(); }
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
  const Eigen::VectorXd& mean_;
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

/// Row means of x, and ‖x − mean 1ᵀ‖_F² into `ss` (from the block while it is in cache).
template <typename Scalar>
Eigen::VectorXd row_means(const Eigen::Ref<const Eigen::Matrix<Scalar, -1, -1>>& x, double& ss) {
  Eigen::VectorXd mean(x.rows());
  Eigen::MatrixXd buf;
  ss = 0;
  for (Index r0 = 0; r0 < x.rows(); r0 += kBlockRows) {
    const Index nr = std::min(kBlockRows, x.rows() - r0);
    buf = x.middleRows(r0, nr).template cast<double>();
    mean.segment(r0, nr) = buf.rowwise().sum() / double(x.cols());
    ss += (buf.colwise() - mean.segment(r0, nr)).squaredNorm();
  }
  return mean;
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

void validate(Index m, Index n, bool finite, const WhitenOptions& o) {
  if (m < 2)
    throw UsageError(fmt::format(
        "ica: the input has {} row(s) (expected at least 2 rows = observed signals)", m));
  if (n < 2)
    throw UsageError(fmt::format(
        "ica: the input has {} column(s) (expected at least 2 columns = samples/frames)", n));
  if (!finite) throw UsageError("ica: the input contains NaN or Inf (expected finite values)");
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
  for (Index b = 0; b < xc.blocks(); ++b) {
    xc.fill(b, buf);
    g.selfadjointView<Eigen::Lower>().rankUpdate(buf.transpose());
    progress.step("Gram matrix");
  }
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
    Eigen::MatrixXd omega(n, l);
    for (Index j = 0; j < l; ++j)
      for (Index i = 0; i < n; ++i) omega(i, j) = rng.normal();
    Eigen::MatrixXd q = orthonormalize(omega);
    Progress progress(o.progress, (o.power_iterations + 1) * xc.blocks());
    // q fused passes of Z = Xcᵀ (Xc Q), each orthonormalised (subspace iteration on Xcᵀ Xc).
    for (int it = 0; it < o.power_iterations; ++it) {
      Eigen::MatrixXd zacc = Eigen::MatrixXd::Zero(n, l);
      Eigen::RowVectorXd corr = Eigen::RowVectorXd::Zero(l);
      Eigen::MatrixXd yb;
      for (Index b = 0; b < xc.blocks(); ++b) {
        xc.times(b, q, yb, buf);
        xc.add_transposed_times(b, yb, buf, zacc, corr);
        progress.step(
            fmt::format("randomized SVD, power iteration {}/{}", it + 1, o.power_iterations));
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
  for (Index b = 0; b < xc.blocks(); ++b) {
    xc.fill(b, buf);
    c.middleRows(xc.block_start(b), xc.block_rows(b)) = buf;
  }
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
  validate(x.rows(), x.cols(), x.allFinite(), o);
  Whitening w;
  double centred_ss = 0;
  w.mean = row_means<Scalar>(x, centred_ss);
  w.total_ss = centred_ss;  // the Gram and dense routes recompute it from their own sums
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
