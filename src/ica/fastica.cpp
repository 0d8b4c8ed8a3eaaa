// FastICA (Hyvärinen 1999) on whitened data, restarts, and the assembly of A, W, s in the
// original coordinates with a fixed order and sign (METHOD.md §3, eq. 3; docs/ica.md).
#include "clothmix/ica/fastica.hpp"

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <type_traits>

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
#include "clothmix/ica/metrics.hpp"

namespace clothmix::ica {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The contrast G, its derivative g and g' for one nonlinearity.
struct Contrast {
  Nonlinearity fun;
  double alpha;

  double big_g(double u) const {
    switch (fun) {
      case Nonlinearity::LogCosh: {
        const double t = std::abs(alpha * u);  // log cosh t = t + log1p(e^{−2t}) − log 2
        return (t + std::log1p(std::exp(-2.0 * t)) - std::log(2.0)) / alpha;
      }
      case Nonlinearity::Exp:
        return -std::exp(-0.5 * u * u);
      case Nonlinearity::Cube:
        return 0.25 * u * u * u * u;
    }
    return 0;
  }

  /// (1/n) Σ_k G(y_k), vectorised (y: Eigen::ArrayXd, or ArrayXf for the refinement's grid).
  /// For logcosh, Σ log(1 + e^{−2|αy|}) is taken as the log of products of 64 factors (each in
  /// (1, 2], so a product is ≤ 2^64, within float range too): one log per 64 samples.
  template <typename Arr>
  double mean_big_g(const Arr& y) const {
    using S = typename Arr::Scalar;
    using A = Eigen::Array<S, Eigen::Dynamic, 1>;
    const Index n = y.size();
    if (n == 0) return 0;
    switch (fun) {
      case Nonlinearity::LogCosh: {
        const A t = (S(alpha) * y).abs();
        const A e = S(1) + (S(-2) * t).exp();
        constexpr Index kChunk = 64;
        const Index full = n / kChunk * kChunk;
        double lsum = 0;
        if (full > 0)
          lsum = double(Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic>>(
                            e.data(), kChunk, full / kChunk)
                            .colwise()
                            .prod()
                            .log()
                            .sum());
        for (Index k = full; k < n; ++k) lsum += std::log(double(e(k)));
        return ((double(t.sum()) + lsum) / double(n) - std::log(2.0)) / alpha;
      }
      case Nonlinearity::Exp:
        return -double((S(-0.5) * y.square()).exp().sum()) / double(n);
      case Nonlinearity::Cube:
        return 0.25 * double(y.square().square().sum()) / double(n);
    }
    return 0;
  }

  /// g(U) into gu and the row means of g'(U) into dg (U: k × N).
  /// (M: MatrixXd, or MatrixXf for the screening of screened restarts.)
  template <typename M>
  void apply(const M& u, M& gu, Eigen::VectorXd& dg) const {
    using S = typename M::Scalar;
    using A = Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic>;
    const double inv_n = 1.0 / double(u.cols());
    const S one(1), two(2), al(alpha);
    switch (fun) {
      case Nonlinearity::LogCosh:
        // tanh(αu) = 1 − 2 / (e^{2αu} + 1): Eigen vectorises exp for double, not tanh.
        gu = (one - two / ((two * al * u.array()).exp() + one)).matrix();
        dg = (al * (one - gu.array().square())).matrix().rowwise().sum().template cast<double>() *
             inv_n;
        break;
      case Nonlinearity::Exp: {
        const A e = (S(-0.5) * u.array().square()).exp();
        gu = (u.array() * e).matrix();
        dg = ((one - u.array().square()) * e).matrix().rowwise().sum().template cast<double>() *
             inv_n;
        break;
      }
      case Nonlinearity::Cube:
        gu = u.array().cube().matrix();
        dg = (S(3) * u.array().square()).matrix().rowwise().sum().template cast<double>() * inv_n;
        break;
    }
  }

  /// As apply() for double U, with g evaluated in float (the exponential is the cost: four floats
  /// per SIMD operation instead of two doubles) and everything else — g'(U)'s row sums, the
  /// product with z — in double. LogCosh only; the other contrasts evaluate in double.
  void apply_float_g(const Eigen::MatrixXd& u, Eigen::MatrixXd& gu, Eigen::VectorXd& dg) const {
    if (fun != Nonlinearity::LogCosh) {
      apply(u, gu, dg);
      return;
    }
    const float two(2), al(static_cast<float>(alpha));
    gu = (1.0f - two / ((two * al * u.cast<float>().array()).exp() + 1.0f)).matrix().cast<double>();
    dg = (alpha * (1.0 - gu.array().square())).matrix().rowwise().sum() * (1.0 / double(u.cols()));
  }

  /// E G(ν) (p = 1) or E G(ν)² (p = 2) for ν ~ N(0, 1), by composite Simpson quadrature on
  /// [−12, 12].
  double gaussian_moment(int p) const {
    constexpr int kIntervals = 4800;
    constexpr double kLo = -12.0, kHi = 12.0;
    const double h = (kHi - kLo) / kIntervals;
    const double c = 1.0 / std::sqrt(2.0 * 3.14159265358979323846);
    double sum = 0;
    for (int i = 0; i <= kIntervals; ++i) {
      const double u = kLo + h * i;
      const double wgt = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      const double g = big_g(u);
      sum += wgt * (p == 2 ? g * g : g) * c * std::exp(-0.5 * u * u);
    }
    return sum * h / 3.0;
  }
};

/// g zᵀ (k × a) for g (k × N) and zt = zᵀ (N × a), accumulated over column chunks of 256
/// samples in a fixed order: Eigen's GEMM blocking is ~4× slower on this shape (a small result,
/// a long inner dimension) than on chunks of it.
template <typename M>
M times_transposed(const M& g, const M& zt) {
  constexpr Index kChunk = 256;
  M out = M::Zero(g.rows(), zt.cols());
  for (Index c = 0; c < g.cols(); c += kChunk) {
    const Index nc = std::min(kChunk, g.cols() - c);
    out.noalias() += g.middleCols(c, nc) * zt.middleRows(c, nc);
  }
  return out;
}

/// (W Wᵀ)^{-1/2} W, the symmetric decorrelation.
Eigen::MatrixXd sym_decorrelation(const Eigen::MatrixXd& w) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(w * w.transpose());
  const Eigen::VectorXd d = es.eigenvalues().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  return es.eigenvectors() * d.asDiagonal() * es.eigenvectors().transpose() * w;
}

struct RunResult {
  Eigen::MatrixXd w;
  IcaRun run;
  RefineStats refine;
  Eigen::VectorXd change;  ///< per row of w, the last change
  std::vector<int> iters;  ///< per row of w, the iterations spent
};

void cancel_check(const ProgressCallback& cb, int restart, int restarts, int it, int max_iter,
                  double change) {
  if (!cb) return;
  const double f = (double(restart) + double(it) / double(max_iter)) / double(restarts);
  report_progress(cb, {"fastica", std::min(1.0, f),
                       fmt::format("run {}/{}, iteration {}, change {:.2e}", restart + 1, restarts,
                                   it, change)});
}

/// Parallel FastICA iterations on r.w (already decorrelated), continuing from r.run.iterations
/// up to `until` iterations in all or convergence. run_parallel is decorrelation plus this up to
/// max_iter, so a screened start continued later gives the same bits as a run made in one go.
/// M = MatrixXf (z and zt in float, w and the decorrelation in double) for the screening.
template <typename M>
void iterate_parallel(const M& z, const M& zt, RunResult& r, const Contrast& c, const IcaOptions& o,
                      int restart, int until) {
  const double inv_n = 1.0 / double(z.cols());
  Eigen::MatrixXd w = std::move(r.w), w_prev;  // w_prev: two iterations back
  M u, gu;
  Eigen::VectorXd dg;
  // The two-cycle stop (docs/ica.md, "Two-cycle stop") only applies to runs going to max_iter,
  // never to the screening (whose bits a continued start must reproduce).
  const bool cycle_stop = o.stop_on_cycle && until == o.max_iter;
  const int first = r.run.iterations + 1;
  for (int it = first; it <= until && !r.run.converged; ++it) {
    u.noalias() = w.cast<typename M::Scalar>() * z;
    if constexpr (std::is_same_v<typename M::Scalar, double>) {
      if (o.float_contrast)
        c.apply_float_g(u, gu, dg);
      else
        c.apply(u, gu, dg);
    } else {
      c.apply(u, gu, dg);
    }
    Eigen::MatrixXd w1 =
        times_transposed(gu, zt).template cast<double>() * inv_n - dg.asDiagonal() * w;
    w1 = sym_decorrelation(w1);
    // As scikit-learn: max_i |1 − |⟨w1_i, w_i⟩||, kept per row to name rotating components.
    r.change = ((w1.cwiseProduct(w)).rowwise().sum().cwiseAbs().array() - 1.0).abs().matrix();
    const double change = r.change.maxCoeff();
    r.run.iterations = it;
    r.run.final_change = change;
    if (it % 10 == 0) cancel_check(o.progress, restart, o.restarts, it, o.max_iter, change);
    if (change < o.tol) {
      r.run.converged = true;
    } else if (cycle_stop && it >= first + 1) {
      // Two-cycle: W_it equals W_{it−2} to within cycle_tol (the change measure) while it still
      // differs from W_{it−1} by ≥ tol: the iteration alternates between two states (a near-flat
      // pair flipping back and forth) and only drifts slowly from there. Stop on a state of
      // max_iter's parity; the run stays "not converged".
      const double back =
          ((w1.cwiseProduct(w_prev)).rowwise().sum().cwiseAbs().array() - 1.0).abs().maxCoeff();
      if (back < o.cycle_tol && (o.max_iter - it) % 2 == 0) {
        w = std::move(w1);
        r.run.cycle = true;
        break;
      }
    }
    w_prev = std::move(w);
    w = std::move(w1);
  }
  r.w = std::move(w);
  r.iters.assign(static_cast<std::size_t>(r.w.rows()), r.run.iterations);
  if (r.change.size() != r.w.rows()) r.change = Eigen::VectorXd::Zero(r.w.rows());
}

RunResult run_parallel(const Eigen::MatrixXd& z, const Eigen::MatrixXd& w0, const Contrast& c,
                       const IcaOptions& o, int restart) {
  RunResult r;
  r.w = sym_decorrelation(w0);
  const Eigen::MatrixXd zt = z.transpose();
  iterate_parallel(z, zt, r, c, o, restart, o.max_iter);
  return r;
}

RunResult run_deflation(const Eigen::MatrixXd& z, const Eigen::MatrixXd& w0, const Contrast& c,
                        const IcaOptions& o, int restart) {
  const Index a = z.rows();
  const double inv_n = 1.0 / double(z.cols());
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(a, a);
  RunResult r;
  r.run.converged = true;
  r.change = Eigen::VectorXd::Zero(a);
  r.iters.assign(static_cast<std::size_t>(a), 0);
  Eigen::MatrixXd u, gu;
  Eigen::VectorXd dg;
  for (Index j = 0; j < a; ++j) {
    Eigen::RowVectorXd wj = w0.row(j);
    auto project = [&](Eigen::RowVectorXd& v) {
      for (Index k = 0; k < j; ++k) v -= v.dot(w.row(k)) * w.row(k);  // Gram–Schmidt
      v /= v.norm();
    };
    project(wj);
    bool conv = false;
    int its = 0;
    double change = 0;
    for (int it = 1; it <= o.max_iter; ++it) {
      u.noalias() = wj * z;
      c.apply(u, gu, dg);
      Eigen::RowVectorXd w1 = (gu * z.transpose()) * inv_n - dg(0) * wj;
      project(w1);
      change = std::abs(std::abs(w1.dot(wj)) - 1.0);
      wj = w1;
      its = it;
      if (change < o.tol) {
        conv = true;
        break;
      }
    }
    w.row(j) = wj;
    r.change(j) = change;
    r.iters[static_cast<std::size_t>(j)] = its;
    r.run.iterations = std::max(r.run.iterations, its);
    r.run.final_change = std::max(r.run.final_change, change);
    r.run.converged = r.run.converged && conv;
    cancel_check(o.progress, restart, o.restarts, int(j + 1) * o.max_iter / int(a), o.max_iter,
                 change);
  }
  r.w = std::move(w);
  return r;
}

Eigen::MatrixXd random_start(Index a, Rng rng) {
  Eigen::MatrixXd w(a, a);
  for (Index j = 0; j < a; ++j)
    for (Index i = 0; i < a; ++i) w(i, j) = rng.normal();
  return w;
}

/// Per row of s (k × N): (E G(s_i) − E G(ν))².
Eigen::VectorXd negentropies(const Eigen::MatrixXd& s, const Contrast& c, double gauss_mean) {
  Eigen::VectorXd j(s.rows());
  for (Index i = 0; i < s.rows(); ++i) {
    const Eigen::ArrayXd row = s.row(i).transpose().array();
    const double d = c.mean_big_g(row) - gauss_mean;
    j(i) = d * d;
  }
  return j;
}

/// Pairwise refinement of a converged parallel run (docs/ica.md, "Pairwise refinement"). A sweep
/// visits every pair (i, j) of rows of the rotation (after the first sweep only pairs with a row
/// rotated in the previous sweep) and evaluates, for the angles θ_k = k (π/2) / K (k < K =
/// refine_angles), the pair's summed negentropy J(cos θ y_i + sin θ y_j) + J(−sin θ y_i +
/// cos θ y_j) (y = W_r z; 2 K N evaluations of G, cheap because the a × N data are small). The pair
/// is rotated to the best angle when that raises its negentropy by more than refine_tolerance
/// (relative) — a global 1-D search, so it leaves the saddles and poor local optima where the
/// fixed-point iteration stops. After a sweep with rotations, parallel FastICA iterations polish
/// the rotation (same tol and max_iter); sweeps repeat until no pair improves or refine_sweeps.
void refine_pairs(const Eigen::MatrixXd& z, RunResult& r, const Contrast& c, double gauss_mean,
                  const IcaOptions& o, int restart) {
  const Index a = r.w.rows();
  if (a < 2 || o.refine_sweeps < 1) return;
  const int kk = o.refine_angles;
  const double step = 0.5 * 3.14159265358979323846 / double(kk);
  // Angles θ_k for k < 2K: y(θ_{k+K}) = −sin θ_k y_i + cos θ_k y_j, the pair's second row.
  Eigen::ArrayXd cs(2 * kk), sn(2 * kk);
  for (int k = 0; k < 2 * kk; ++k) {
    cs(k) = std::cos(step * k);
    sn(k) = std::sin(step * k);
  }
  cs(0) = 1.0, sn(0) = 0.0, cs(kk) = 0.0, sn(kk) = 1.0;
  auto neg = [&](const auto& y) {
    const double d = c.mean_big_g(y) - gauss_mean;
    return d * d;
  };
  const double before = negentropies(r.w * z, c, gauss_mean).sum();
  const RunResult start = r;  // restored if the polished result ends below the start
  double level = before;      // total negentropy after the last accepted polish
  std::vector<char> active(static_cast<std::size_t>(a), 1);
  Eigen::ArrayXd f(2 * kk), pair(kk);
  Eigen::ArrayXf yf;
  const Eigen::ArrayXf csf = cs.cast<float>(), snf = sn.cast<float>();
  for (int sweep = 1; sweep <= o.refine_sweeps; ++sweep) {
    const Eigen::MatrixXd w_prev = r.w;          // the polished state before this sweep
    Eigen::MatrixXd yt = (r.w * z).transpose();  // N × a: columns are the sources
    // The grid is searched in float (4 samples per SIMD operation); the chosen rotation is then
    // checked in double, so rounding can only miss an improvement, never accept a loss.
    Eigen::MatrixXf ytf = yt.cast<float>();
    Eigen::VectorXd jc(a);
    for (Index i = 0; i < a; ++i) jc(i) = neg(yt.col(i).array());
    Eigen::VectorXd jcf(a);
    for (Index i = 0; i < a; ++i) jcf(i) = neg(ytf.col(i).array());
    std::vector<char> changed(static_cast<std::size_t>(a), 0);
    bool any = false;
    for (Index i = 0; i < a; ++i) {
      for (Index j = i + 1; j < a; ++j) {
        if (!active[static_cast<std::size_t>(i)] && !active[static_cast<std::size_t>(j)]) continue;
        const auto uf = ytf.col(i).array(), vf = ytf.col(j).array();
        for (int k = 0; k < 2 * kk; ++k) {
          if (k == 0 || k == kk) continue;
          yf = csf(k) * uf + snf(k) * vf;
          f(k) = neg(yf);
        }
        f(0) = jcf(i);
        f(kk) = jcf(j);
        for (int k = 0; k < kk; ++k) pair(k) = f(k) + f(k + kk);
        int best = 0;
        for (int k = 1; k < kk; ++k)
          if (pair(k) > pair(best)) best = k;
        if (best == 0 || !(pair(best) > pair(0) * (1.0 + o.refine_tolerance))) continue;
        const double cb = cs(best), sb = sn(best);
        const Eigen::ArrayXd ui = yt.col(i).array(), vj = yt.col(j).array();
        const Eigen::ArrayXd yi = cb * ui + sb * vj, yj = -sb * ui + cb * vj;
        const double ji = neg(yi), jj = neg(yj);
        if (!(ji + jj > (jc(i) + jc(j)) * (1.0 + o.refine_tolerance))) continue;
        yt.col(i).array() = yi;
        yt.col(j).array() = yj;
        ytf.col(i) = yt.col(i).cast<float>();
        ytf.col(j) = yt.col(j).cast<float>();
        const Eigen::RowVectorXd wi = r.w.row(i), wj = r.w.row(j);
        r.w.row(i) = cb * wi + sb * wj;
        r.w.row(j) = -sb * wi + cb * wj;
        jc(i) = ji;
        jc(j) = jj;
        jcf(i) = f(best);
        jcf(j) = f(best + kk);
        changed[static_cast<std::size_t>(i)] = changed[static_cast<std::size_t>(j)] = 1;
        ++r.refine.pairs_rotated;
        any = true;
      }
    }
    r.refine.sweeps = sweep;
    cancel_check(o.progress, restart, o.restarts, o.max_iter, o.max_iter, 0.0);
    if (!any) break;
    RunResult p = run_parallel(z, r.w, c, o, restart);
    r.refine.iterations += p.run.iterations;
    const double polished = negentropies(p.w * z, c, gauss_mean).sum();
    // The rotations lay in the basin of an optimum no better than the last one: restore the
    // state before this sweep and stop.
    if (!(polished > level)) {
      r.w = w_prev;
      break;
    }
    level = polished;
    r.w = std::move(p.w);
    r.change = std::move(p.change);
    r.run.converged = p.run.converged;
    r.run.cycle = p.run.cycle;
    r.run.final_change = p.run.final_change;
    active = std::move(changed);
  }
  const double after = negentropies(r.w * z, c, gauss_mean).sum();
  if (!(after >= before)) {
    // The polish fell back into the old basin below the start: keep the FastICA result (the
    // attempt is still counted in sweeps, pairs_rotated and iterations).
    RefineStats stats = r.refine;
    r = start;
    r.refine = stats;
    r.refine.gain = 0;
    return;
  }
  r.refine.gain = after - before;
}

/// The kept run: the largest total negentropy, converged or not (a run can "converge" to a poor
/// optimum while a better one still rotates a near-flat pair, see docs/ica.md); ties keep the
/// earlier run.
std::size_t best_run(const std::vector<RunResult>& results) {
  std::size_t best = 0;
  for (std::size_t r = 1; r < results.size(); ++r)
    if (results[r].run.total_negentropy > results[best].run.total_negentropy) best = r;
  return best;
}

/// Screened restarts run when more starts are screened than runs continued (parallel only; the
/// screen must stop before max_iter).
bool screening_active(const IcaOptions& o) {
  return o.algorithm == Algorithm::Parallel && o.screen_starts > o.restarts &&
         o.screen_iterations > 0 && o.screen_iterations < o.max_iter;
}

/// Per row i of the kept rotation, max over the other runs r and their rows j of
/// |⟨w_kept,i, w_r,j⟩| (rows are unit vectors, so this is the |cosine| of the best match).
Eigen::VectorXd component_agreement(const std::vector<RunResult>& results, std::size_t best) {
  const Eigen::MatrixXd& wk = results[best].w;
  Eigen::VectorXd agree = Eigen::VectorXd::Zero(wk.rows());
  for (std::size_t r = 0; r < results.size(); ++r) {
    if (r == best) continue;
    const Eigen::MatrixXd p = (wk * results[r].w.transpose()).cwiseAbs();
    agree = agree.cwiseMax(p.rowwise().maxCoeff());
  }
  return agree;
}

/// Per row of s (k × N, rows zero-mean and unit-variance up to rounding): N/6 (S² + K²/4).
Eigen::VectorXd jarque_bera(const Eigen::MatrixXd& s) {
  const double n = double(s.cols());
  Eigen::VectorXd jb(s.rows());
  for (Index i = 0; i < s.rows(); ++i) {
    const Eigen::ArrayXd v = s.row(i).array() - s.row(i).mean();
    const double m2 = v.square().mean();
    if (!(m2 > 0)) {
      jb(i) = 0;
      continue;
    }
    const double skew = v.cube().mean() / std::pow(m2, 1.5);
    const double kurt = v.square().square().mean() / (m2 * m2) - 3.0;
    jb(i) = n / 6.0 * (skew * skew + 0.25 * kurt * kurt);
  }
  return jb;
}

void validate_options(const IcaOptions& o) {
  if (o.max_iter < 1)
    throw UsageError(fmt::format("ica: max_iter = {} (expected ≥ 1)", o.max_iter));
  if (!(o.tol > 0)) throw UsageError(fmt::format("ica: tol = {} (expected > 0)", o.tol));
  if (o.restarts < 1)
    throw UsageError(fmt::format("ica: restarts = {} (expected ≥ 1)", o.restarts));
  if (!(o.gaussian_threshold >= 0))
    throw UsageError(
        fmt::format("ica: gaussian_threshold = {} (expected ≥ 0)", o.gaussian_threshold));
  if (!(o.restart_tolerance > 0 && o.restart_tolerance < 1))
    throw UsageError(
        fmt::format("ica: restart_tolerance = {} (expected in (0, 1))", o.restart_tolerance));
  if (o.screen_starts < 0)
    throw UsageError(fmt::format("ica: screen_starts = {} (expected ≥ 0)", o.screen_starts));
  if (o.screen_iterations < 0)
    throw UsageError(
        fmt::format("ica: screen_iterations = {} (expected ≥ 0)", o.screen_iterations));
  if (o.refine_angles < 2)
    throw UsageError(fmt::format("ica: refine_angles = {} (expected ≥ 2)", o.refine_angles));
  if (o.refine_sweeps < 0)
    throw UsageError(fmt::format("ica: refine_sweeps = {} (expected ≥ 0)", o.refine_sweeps));
  if (!(o.refine_tolerance >= 0))
    throw UsageError(fmt::format("ica: refine_tolerance = {} (expected ≥ 0)", o.refine_tolerance));
  if (o.fun == Nonlinearity::LogCosh && !(o.logcosh_alpha >= 1 && o.logcosh_alpha <= 2))
    throw UsageError(fmt::format("ica: logcosh alpha = {} (expected in [1, 2])", o.logcosh_alpha));
}

WhitenOptions whiten_options(const IcaOptions& o) {
  WhitenOptions w;
  w.components = o.components;
  w.variance = o.variance;
  w.max_components = o.max_components;
  w.route = o.route;
  w.oversampling = o.oversampling;
  w.power_iterations = o.power_iterations;
  w.seed = o.seed;
  w.rank_tolerance = o.rank_tolerance;
  w.progress = o.progress;
  return w;
}

/// Puts the per-component report fields of fastica_rotation (rotation row order) into the output
/// order: entry i of the result is entry order[i] of the input; index lists are mapped and sorted.
void permute_report(IcaReport& r, const std::vector<Index>& order) {
  auto permute = [&](auto& v) {
    if (v.size() != order.size()) return;
    auto out = v;
    for (std::size_t i = 0; i < order.size(); ++i) out[i] = v[static_cast<std::size_t>(order[i])];
    v = std::move(out);
  };
  permute(r.negentropy);
  permute(r.component_change);
  permute(r.component_iterations);
  permute(r.component_agreement);
  permute(r.jarque_bera);
  std::vector<int> where(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) where[static_cast<std::size_t>(order[i])] = int(i);
  auto remap = [&](std::vector<int>& idx) {
    for (int& i : idx) i = where[static_cast<std::size_t>(i)];
    std::sort(idx.begin(), idx.end());
  };
  remap(r.unconverged_components);
  remap(r.unstable_components);
  remap(r.gaussian_components);
}

IcaModel assemble(const Whitening& wh, const Eigen::MatrixXd& w_rot, IcaReport report) {
  const Index a = w_rot.rows();
  const double sqrt_n = std::sqrt(double(wh.z.cols()));
  // Variance explained by component i: N ‖A_i‖² = Σ_k σ_k² W_r(i,k)².
  const Eigen::VectorXd sigma2 = wh.singular.array().square();
  const Eigen::VectorXd var = w_rot.array().square().matrix() * sigma2;
  std::vector<Index> order(static_cast<std::size_t>(a));
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Index i, Index j) { return var(i) > var(j); });
  Eigen::MatrixXd wr(a, a);
  for (Index i = 0; i < a; ++i) wr.row(i) = w_rot.row(order[static_cast<std::size_t>(i)]);
  permute_report(report, order);
  IcaModel model;
  // A = U Σ W_rᵀ / √N (m × a).
  model.mixing.noalias() = wh.basis * (wh.singular.asDiagonal() * wr.transpose() / sqrt_n);
  // Sign: the entry of largest |A| in each column is positive.
  for (Index i = 0; i < a; ++i) {
    Index arg = 0;
    model.mixing.col(i).cwiseAbs().maxCoeff(&arg);
    if (model.mixing(arg, i) < 0) {
      model.mixing.col(i) *= -1.0;
      wr.row(i) *= -1.0;
    }
  }
  // W = W_r diag(√N / σ) Uᵀ (a × m), s = W_r z (a × N).
  model.unmixing.noalias() =
      (wr * (sqrt_n * wh.singular.cwiseInverse()).asDiagonal()) * wh.basis.transpose();
  model.sources.noalias() = wr * wh.z;
  model.mean = wh.mean;
  report.component_variance.resize(static_cast<std::size_t>(a));
  for (Index i = 0; i < a; ++i)
    report.component_variance[static_cast<std::size_t>(i)] =
        wh.total_ss > 0 ? var(order[static_cast<std::size_t>(i)]) / wh.total_ss : 0.0;
  model.report = std::move(report);
  return model;
}

template <typename Mat>
IcaModel decompose_impl(const Mat& x, const IcaOptions& o) {
  validate_options(o);
  const auto t0 = Clock::now();
  const Whitening wh = whiten(x, whiten_options(o));
  IcaReport report;
  report.seconds_whiten = seconds_since(t0);
  report.components = int(wh.z.rows());
  report.explained_variance = wh.explained;
  report.variance_components = wh.variance_components;
  report.whitening_route = wh.route;
  report.rank = wh.rank;
  const auto t1 = Clock::now();
  const Eigen::MatrixXd w_rot = fastica_rotation(wh.z, o, report);
  report.seconds_fastica = seconds_since(t1);
  return assemble(wh, w_rot, std::move(report));
}

}  // namespace

Eigen::MatrixXd fastica_rotation(const Eigen::Ref<const Eigen::MatrixXd>& z_in, const IcaOptions& o,
                                 IcaReport& report) {
  validate_options(o);
  const Eigen::MatrixXd z = z_in;
  const Index a = z.rows();
  if (o.init == InitMode::Given && (o.w_init.rows() != a || o.w_init.cols() != a))
    throw UsageError(fmt::format("ica: w_init is {} × {} (expected {} × {}, the component count)",
                                 o.w_init.rows(), o.w_init.cols(), a, a));
  const Contrast c{o.fun, o.logcosh_alpha};
  const double gauss_mean = c.gaussian_moment(1);
  auto start_matrix = [&](int k) -> Eigen::MatrixXd {
    if (k == 0 && o.init == InitMode::Identity) return Eigen::MatrixXd::Identity(a, a);
    if (k == 0 && o.init == InitMode::Given) return o.w_init;
    return random_start(a, Rng(o.seed).split(std::uint64_t(k) + 1));
  };
  auto finish = [&](RunResult& res, int k) {
    res.run.start = k;
    res.run.total_negentropy = negentropies(res.w * z, c, gauss_mean).sum();
  };
  std::vector<RunResult> results;
  report.screen_negentropy.clear();
  report.screen_kept.clear();
  report.screen_iterations = 0;
  int next_start = 0;
  if (screening_active(o)) {
    // Screened restarts: screen_starts starts, screen_iterations iterations each (or fewer when
    // one converges), ranked by total negentropy; the best `restarts` continue to max_iter.
    // The screening iterates in float (z and the products; w and its decorrelation in double):
    // twice as fast, and only the ranking depends on it. The continuation is in double.
    const Eigen::MatrixXf zf = z.cast<float>(), ztf = zf.transpose();
    const Eigen::MatrixXd zt = z.transpose();
    std::vector<RunResult> cand;
    for (int k = 0; k < o.screen_starts; ++k) {
      RunResult res;
      res.w = sym_decorrelation(start_matrix(k));
      iterate_parallel(zf, ztf, res, c, o, 0, o.screen_iterations);
      finish(res, k);
      report.screen_negentropy.push_back(res.run.total_negentropy);
      cand.push_back(std::move(res));
    }
    std::vector<std::size_t> rank(cand.size());
    std::iota(rank.begin(), rank.end(), std::size_t{0});
    std::stable_sort(rank.begin(), rank.end(), [&](std::size_t i, std::size_t j) {
      return cand[i].run.total_negentropy > cand[j].run.total_negentropy;
    });
    for (int r = 0; r < o.restarts; ++r) {
      RunResult res = std::move(cand[rank[std::size_t(r)]]);
      res.run.converged = false;  // a start converged in float is checked again in double
      iterate_parallel(z, zt, res, c, o, r, o.max_iter);
      finish(res, res.run.start);
      report.screen_kept.push_back(res.run.start);
      results.push_back(std::move(res));
    }
    report.screen_iterations = o.screen_iterations;
    next_start = o.screen_starts;
  } else {
    for (int k = 0; k < o.restarts; ++k) {
      RunResult res = o.algorithm == Algorithm::Parallel
                          ? run_parallel(z, start_matrix(k), c, o, k)
                          : run_deflation(z, start_matrix(k), c, o, k);
      finish(res, k);
      results.push_back(std::move(res));
    }
    next_start = o.restarts;
  }
  const int cap = o.restarts > 1 ? std::max(o.restarts, o.max_restarts) : 1;
  std::size_t best = best_run(results);
  Eigen::VectorXd agreement =  // per row of the kept run, best |cos| with another run
      results.size() > 1 ? component_agreement(results, best) : Eigen::VectorXd();
  // Extra runs (max_restarts) while some kept component is reproduced by no other run.
  while (int(results.size()) < cap && agreement.size() > 0 &&
         agreement.minCoeff() < 1.0 - o.restart_tolerance) {
    const int k = next_start++;
    RunResult res = o.algorithm == Algorithm::Parallel ? run_parallel(z, start_matrix(k), c, o, k)
                                                       : run_deflation(z, start_matrix(k), c, o, k);
    finish(res, k);
    results.push_back(std::move(res));
    best = best_run(results);
    agreement = component_agreement(results, best);
  }
  // The pairwise refinement of the kept run only (the others serve as the agreement check).
  if (o.refine && o.algorithm == Algorithm::Parallel && results[best].run.converged) {
    RunResult& kr = results[best];
    refine_pairs(z, kr, c, gauss_mean, o, int(best));
    kr.run.refine = kr.refine;
    kr.run.total_negentropy = negentropies(kr.w * z, c, gauss_mean).sum();
    if (results.size() > 1) agreement = component_agreement(results, best);
  }
  report.runs.clear();
  report.restart_max_amari = 0;
  const Eigen::MatrixXd& wk = results[best].w;
  for (std::size_t r = 0; r < results.size(); ++r) {
    IcaRun run = results[r].run;
    const Eigen::MatrixXd p = wk * results[r].w.transpose();
    run.amari_to_kept = r == best ? 0.0 : amari_index(p);
    run.reproduced =
        int((p.cwiseAbs().rowwise().maxCoeff().array() >= 1.0 - o.restart_tolerance).count());
    report.restart_max_amari = std::max(report.restart_max_amari, run.amari_to_kept);
    report.runs.push_back(run);
  }
  report.restarts = int(results.size());
  report.kept_restart = int(best);
  const RunResult& kept = results[best];
  report.iterations = kept.run.iterations;
  report.final_change = kept.run.final_change;
  report.converged = kept.run.converged;
  report.refine = kept.refine;
  const Eigen::VectorXd neg = negentropies(kept.w * z, c, gauss_mean);
  report.negentropy.assign(neg.data(), neg.data() + neg.size());
  report.component_change.assign(kept.change.data(), kept.change.data() + kept.change.size());
  report.component_iterations = kept.iters;
  report.unconverged_components.clear();
  for (Index i = 0; i < a; ++i)
    if (!(kept.change(i) < o.tol)) report.unconverged_components.push_back(int(i));
  report.component_agreement.assign(agreement.data(), agreement.data() + agreement.size());
  report.unstable_components.clear();
  for (Index i = 0; i < agreement.size(); ++i)
    if (agreement(i) < 1.0 - o.restart_tolerance) report.unstable_components.push_back(int(i));
  report.restarts_disagree = !report.unstable_components.empty();
  const Eigen::VectorXd jb = jarque_bera(kept.w * z);
  report.jarque_bera.assign(jb.data(), jb.data() + jb.size());
  report.gaussian_components.clear();
  for (Index i = 0; i < a; ++i)
    if (jb(i) < o.gaussian_threshold) report.gaussian_components.push_back(int(i));
  if (report.gaussian_components.size() < 2) report.gaussian_components.clear();
  report_progress(o.progress, {"fastica", 1.0, "done"});
  return kept.w;
}

std::vector<std::string> trust_warnings(const IcaReport& r) {
  std::vector<std::string> out;
  auto at = [](const std::vector<double>& v, int i) {
    return std::size_t(i) < v.size() ? v[std::size_t(i)] : 0.0;
  };
  auto list = [&](const std::vector<int>& idx, const std::vector<double>& v, const char* fmt_v) {
    std::string s;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (k == 8) {
        s += fmt::format(", … ({} in all)", idx.size());
        break;
      }
      s += fmt::format(fmt::runtime(k ? ", {} ({}" : "{} ({}"), idx[k],
                       fmt::format(fmt::runtime(fmt_v), at(v, idx[k])));
      s += ")";
    }
    return s;
  };
  // Median negentropy of the settled components, as the yardstick for "near-Gaussian".
  std::vector<double> settled;
  for (std::size_t i = 0; i < r.negentropy.size(); ++i)
    if (std::find(r.unconverged_components.begin(), r.unconverged_components.end(), int(i)) ==
        r.unconverged_components.end())
      settled.push_back(r.negentropy[i]);
  std::sort(settled.begin(), settled.end());
  const double median = settled.empty() ? 0.0 : settled[settled.size() / 2];
  if (!r.converged) {
    const std::string settled_note =
        settled.empty()
            ? std::string("no component has settled: raise max_iter or check the data")
            : fmt::format(
                  "median negentropy of the settled ones {:.2e}. Rotating components far below "
                  "that are near-Gaussian and cannot be separated from each other (their "
                  "mixing is arbitrary); the settled ones are usable",
                  median);
    const bool cycle =
        std::size_t(r.kept_restart) < r.runs.size() && r.runs[std::size_t(r.kept_restart)].cycle;
    out.push_back(fmt::format(
        "FastICA did not converge: after {} iterations{} the change is {:.2e}; {} of {} "
        "components keep rotating — component (negentropy): {}; {}",
        r.iterations, cycle ? " (stopped early: the iteration alternates between two states)" : "",
        r.final_change, r.unconverged_components.size(), r.components,
        list(r.unconverged_components, r.negentropy, "{:.2e}"), settled_note));
  }
  if (r.restarts_disagree) {
    out.push_back(fmt::format(
        "restarts disagree: {} of {} components were reproduced by none of the other {} runs — "
        "component (best |cos| with another run): {}; their separation depends on the start "
        "(try more restarts or iterations, or fewer components)",
        r.unstable_components.size(), r.components, r.restarts - 1,
        list(r.unstable_components, r.component_agreement, "{:.3f}")));
  }
  if (!r.gaussian_components.empty()) {
    out.push_back(fmt::format(
        "{} components are near-Gaussian (Jarque–Bera statistic below the threshold, as "
        "Gaussian noise of this many samples) — component (Jarque–Bera): {}; their mutual "
        "rotation is not identifiable, whatever FastICA reports: treat them as one subspace",
        r.gaussian_components.size(), list(r.gaussian_components, r.jarque_bera, "{:.1f}")));
  }
  return out;
}

IcaModel decompose(const Eigen::Ref<const Eigen::MatrixXd>& x, const IcaOptions& options) {
  return decompose_impl(x, options);
}

IcaModel decompose(const Eigen::Ref<const Eigen::MatrixXf>& x, const IcaOptions& options) {
  return decompose_impl(x, options);
}

}  // namespace clothmix::ica
