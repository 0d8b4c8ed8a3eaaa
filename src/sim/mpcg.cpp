#include "clothmix/sim/mpcg.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>

#include "clothmix/core/assert.hpp"

namespace clothmix::sim {

void Filter::apply(Eigen::VectorXd& x) const {
  if (s.empty() || !any_constrained) return;
  const Index n = static_cast<Index>(s.size());
  CLOTHMIX_ASSERT(x.size() == 3 * n, "filter size");
  for (Index i = 0; i < n; ++i) {
    const Mat3& si = s[static_cast<std::size_t>(i)];
    if (si == Mat3::Identity()) continue;
    x.segment<3>(3 * i) = (si * x.segment<3>(3 * i)).eval();
  }
}

Preconditioner block_jacobi(const Eigen::SparseMatrix<double>& A) {
  const Index n3 = A.rows();
  const Index n = n3 / 3;
  auto pinv = std::make_shared<std::vector<Mat3>>(static_cast<std::size_t>(n), Mat3::Zero());
  for (Index col = 0; col < n3; ++col) {
    const Index vi = col / 3;
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, col); it; ++it) {
      if (it.row() / 3 == vi)
        (*pinv)[static_cast<std::size_t>(vi)](it.row() % 3, col % 3) = it.value();
    }
  }
  for (auto& p : *pinv) {
    const Mat3 sym = 0.5 * (p + p.transpose());
    p = sym.determinant() > 0 ? Mat3(sym.inverse()) : Mat3::Identity();
  }
  return [pinv, n, n3](const Eigen::VectorXd& r, Eigen::VectorXd& out) {
    out.resize(n3);
    for (Index i = 0; i < n; ++i)
      out.segment<3>(3 * i) = (*pinv)[static_cast<std::size_t>(i)] * r.segment<3>(3 * i);
  };
}

namespace {

// True when every column of A stores rows in whole aligned 3×3 blocks (rows 3i, 3i+1, 3i+2 in
// order) and the three columns of a block column share one row pattern: the cloth systems' layout.
bool full_blocks(const Eigen::SparseMatrix<double>& A) {
  if (A.rows() % 3 != 0 || A.cols() % 3 != 0 || !A.isCompressed()) return false;
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  for (Index j = 0; j < A.cols() / 3; ++j) {
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    if (len % 3 != 0 || outer[3 * j + 2] - outer[3 * j + 1] != len ||
        outer[3 * j + 3] - outer[3 * j + 2] != len)
      return false;
    for (int k = 0; k < len; k += 3) {
      const int r = inner[b0 + k];
      if (r % 3 != 0) return false;
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < 3; ++q)
          if (inner[b0 + c * len + k + q] != r + q) return false;
    }
  }
  return true;
}

// y = A x for a full-block matrix (full_blocks(A)): 3×3 block operations, one index per block.
void block_multiply(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& x,
                    Eigen::VectorXd& y) {
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* val = A.valuePtr();
  const Index nb = A.cols() / 3;
  y.setZero(A.rows());
  double* yp = y.data();
  const double* xp = x.data();
  for (Index j = 0; j < nb; ++j) {
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    const double x0 = xp[3 * j], x1 = xp[3 * j + 1], x2 = xp[3 * j + 2];
    const double* c0 = val + b0;
    const double* c1 = c0 + len;
    const double* c2 = c1 + len;
    const int* rows = inner + b0;
    for (int k = 0; k < len; k += 3) {
      double* yi = yp + rows[k];
      yi[0] += c0[k] * x0 + c1[k] * x1 + c2[k] * x2;
      yi[1] += c0[k + 1] * x0 + c1[k + 1] * x1 + c2[k + 1] * x2;
      yi[2] += c0[k + 2] * x0 + c1[k + 2] * x1 + c2[k + 2] * x2;
    }
  }
}

}  // namespace

PcgResult filtered_pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                       const Filter& filter, const PcgOptions& options,
                       const Eigen::VectorXd* guess, const Preconditioner& given) {
  const Index n3 = b.size();
  CLOTHMIX_ASSERT(A.rows() == n3 && A.cols() == n3 && n3 % 3 == 0, "system shape");
  const Preconditioner precondition = given ? given : block_jacobi(A);
  const bool blocks = full_blocks(A);
  const auto multiply = [&](const Eigen::VectorXd& x, Eigen::VectorXd& y) {
    if (blocks)
      block_multiply(A, x, y);
    else
      y.noalias() = A * x;
  };
  // The filter acts only on the constrained vertices.
  std::vector<Index> constrained;
  if (!filter.s.empty() && filter.any_constrained) {
    CLOTHMIX_ASSERT(static_cast<Index>(filter.s.size()) * 3 == n3, "filter size");
    for (std::size_t i = 0; i < filter.s.size(); ++i)
      if (filter.s[i] != Mat3::Identity()) constrained.push_back(static_cast<Index>(i));
  }
  const auto apply_filter = [&](Eigen::VectorXd& x) {
    for (Index i : constrained)
      x.segment<3>(3 * i) = (filter.s[static_cast<std::size_t>(i)] * x.segment<3>(3 * i)).eval();
  };

  PcgResult res;
  res.x = filter.z.size() == n3 ? filter.z : Eigen::VectorXd::Zero(n3);
  if (guess && guess->size() == n3) {
    Eigen::VectorXd g = *guess;
    apply_filter(g);
    res.x += g;
  }
  Eigen::VectorXd fb = b;
  apply_filter(fb);
  Eigen::VectorXd tmp;
  precondition(fb, tmp);
  const double delta0 = fb.dot(tmp);
  Eigen::VectorXd r;
  multiply(res.x, r);
  r = b - r;
  apply_filter(r);
  Eigen::VectorXd c;
  precondition(r, c);
  apply_filter(c);
  double delta_new = r.dot(c);
  const double tol2 = options.tolerance * options.tolerance * delta0;
  Eigen::VectorXd q(n3), s(n3);
  int it = 0;
  while (delta_new > tol2 && it < options.max_iterations) {
    multiply(c, q);
    apply_filter(q);
    const double cq = c.dot(q);
    if (!(cq > 0)) break;  // not positive definite on the free subspace (or breakdown)
    const double alpha = delta_new / cq;
    res.x.noalias() += alpha * c;
    r.noalias() -= alpha * q;
    precondition(r, s);
    const double delta_old = delta_new;
    delta_new = r.dot(s);
    c = s + (delta_new / delta_old) * c;
    apply_filter(c);
    ++it;
  }
  res.report.iterations = it;
  res.report.converged = delta_new <= tol2 && std::isfinite(delta_new);
  res.report.relative_residual = delta0 > 0 ? std::sqrt(std::max(0.0, delta_new) / delta0) : 0.0;
  return res;
}

}  // namespace clothmix::sim

// ---------------------------------------------------------------------------------------------
// Smoothed-aggregation multigrid.

namespace clothmix::sim {

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// Block adjacency (3×3 blocks, diagonal excluded) of a 3n × 3n column-major matrix.
std::vector<std::vector<int>> block_graph(const SpMat& A) {
  const Index n = A.cols() / 3;
  std::vector<std::vector<int>> g(static_cast<std::size_t>(n));
  for (Index j = 0; j < n; ++j) {
    auto& l = g[static_cast<std::size_t>(j)];
    for (SpMat::InnerIterator it(A, 3 * j); it; ++it) {
      const int i = static_cast<int>(it.row() / 3);
      if (i != j && (l.empty() || l.back() != i)) l.push_back(i);
    }
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  return g;
}

// Greedy aggregation (Vaněk et al. 1996): roots whose whole neighbourhood is free take it; the
// rest join a neighbouring aggregate; leftovers form new ones. Returns the aggregate of each node.
std::vector<int> aggregate(const std::vector<std::vector<int>>& g, int& count) {
  const std::size_t n = g.size();
  std::vector<int> agg(n, -1);
  count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    bool free = true;
    for (int j : g[i]) free = free && agg[static_cast<std::size_t>(j)] < 0;
    if (!free) continue;
    agg[i] = count;
    for (int j : g[i]) agg[static_cast<std::size_t>(j)] = count;
    ++count;
  }
  const std::vector<int> first = agg;
  for (std::size_t i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    for (int j : g[i])
      if (first[static_cast<std::size_t>(j)] >= 0) {
        agg[i] = first[static_cast<std::size_t>(j)];
        break;
      }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    agg[i] = count;
    for (int j : g[i])
      if (agg[static_cast<std::size_t>(j)] < 0) agg[static_cast<std::size_t>(j)] = count;
    ++count;
  }
  return agg;
}

// Inverses of the 3×3 diagonal blocks; false when one is not positive definite.
bool block_diagonal_inverse(const SpMat& A, std::vector<Mat3>& dinv) {
  const Index n = A.cols() / 3;
  dinv.assign(static_cast<std::size_t>(n), Mat3::Zero());
  for (Index col = 0; col < 3 * n; ++col) {
    const Index vi = col / 3;
    for (SpMat::InnerIterator it(A, col); it; ++it)
      if (it.row() / 3 == vi)
        dinv[static_cast<std::size_t>(vi)](it.row() % 3, col % 3) = it.value();
  }
  for (auto& d : dinv) {
    const Mat3 sym = 0.5 * (d + d.transpose());
    Eigen::LLT<Mat3> llt(sym);
    if (llt.info() != Eigen::Success) return false;
    d = llt.solve(Mat3::Identity());
  }
  return true;
}

// The block-diagonal matrix of 3×3 blocks `d`.
SpMat block_diagonal_matrix(const std::vector<Mat3>& d) {
  const Index n = static_cast<Index>(d.size());
  SpMat D(3 * n, 3 * n);
  D.reserve(Eigen::VectorXi::Constant(3 * n, 3));
  for (Index i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r)
        D.insert(3 * i + r, 3 * i + c) = d[static_cast<std::size_t>(i)](r, c);
  D.makeCompressed();
  return D;
}

void apply_blocks(const std::vector<Mat3>& d, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.resize(x.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const Index k = 3 * static_cast<Index>(i);
    y.segment<3>(k).noalias() = d[i] * x.segment<3>(k);
  }
}

}  // namespace

struct BlockMultigrid::Impl {
  MultigridOptions options;
  std::vector<int> fine_aggregates;  // from analyze()
  int fine_count = 0;
  struct Level {
    SpMat A;                               // 3n × 3n
    std::vector<Mat3> dinv;                // block-diagonal inverse
    double omega = 0;                      // smoothing weight 4 / (3 ρ(D⁻¹A))
    SpMat P;                               // 3n × 3n_coarse (empty on the coarsest level)
    bool blocks = false;                   // full 3×3 block layout: multiply block-wise
    mutable Eigen::VectorXd rhs, z, r, t;  // workspace (rhs: the restricted residual)
    void multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
      if (blocks)
        block_multiply(A, x, y);
      else
        y.noalias() = A * x;
    }
  };
  std::vector<Level> levels;
  Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> coarse;

  // ρ(D⁻¹A) by a fixed number of power iterations from a fixed start (deterministic).
  static double spectral_radius(const Level& l) {
    const Index n3 = l.A.rows();
    Eigen::VectorXd x(n3), y, t;
    for (Index i = 0; i < n3; ++i) x(i) = 1.0 + 0.5 * std::sin(0.7 * static_cast<double>(i));
    x.normalize();
    double rho = 1;
    for (int k = 0; k < 12; ++k) {
      l.multiply(x, t);
      apply_blocks(l.dinv, t, y);
      rho = y.norm();
      if (!(rho > 0)) return 1;
      x = y / rho;
    }
    return rho;
  }

  void cycle(std::size_t k, const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    const Level& l = levels[k];
    if (k + 1 == levels.size()) {
      z = coarse.solve(r);
      return;
    }
    apply_blocks(l.dinv, r, z);
    z *= l.omega;
    for (int s = 1; s < options.smoothing_steps; ++s) smooth(l, r, z);
    l.multiply(z, l.t);
    l.r = r - l.t;
    const Level& c = levels[k + 1];
    c.rhs.noalias() = l.P.transpose() * l.r;
    cycle(k + 1, c.rhs, c.z);
    z.noalias() += l.P * c.z;
    for (int s = 0; s < options.smoothing_steps; ++s) smooth(l, r, z);
  }

  static void smooth(const Level& l, const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    l.multiply(z, l.t);
    l.r = r - l.t;
    apply_blocks(l.dinv, l.r, l.t);
    z.noalias() += l.omega * l.t;
  }
};

BlockMultigrid::BlockMultigrid(const MultigridOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
BlockMultigrid::~BlockMultigrid() = default;
BlockMultigrid::BlockMultigrid(BlockMultigrid&&) noexcept = default;
BlockMultigrid& BlockMultigrid::operator=(BlockMultigrid&&) noexcept = default;

int BlockMultigrid::levels() const { return static_cast<int>(impl_->levels.size()); }

void BlockMultigrid::analyze(const Eigen::SparseMatrix<double>& A) {
  CLOTHMIX_ASSERT(A.rows() == A.cols() && A.rows() % 3 == 0, "multigrid: 3N × 3N matrix");
  impl_->fine_aggregates = aggregate(block_graph(A), impl_->fine_count);
}

bool BlockMultigrid::compute(const Eigen::SparseMatrix<double>& A) {
  Impl& m = *impl_;
  if (m.fine_aggregates.empty()) analyze(A);
  m.levels.clear();
  m.levels.emplace_back();
  m.levels.back().A = A;
  for (int lev = 0;; ++lev) {
    Impl::Level& l = m.levels.back();
    const Index n = l.A.rows() / 3;
    l.blocks = full_blocks(l.A);
    if (!block_diagonal_inverse(l.A, l.dinv)) return false;
    const bool last = n <= m.options.coarse_vertices || lev + 1 >= m.options.max_levels;
    int count = 0;
    std::vector<int> agg;
    if (!last) {
      if (lev == 0) {
        agg = m.fine_aggregates;
        count = m.fine_count;
      } else {
        agg = aggregate(block_graph(l.A), count);
      }
    }
    if (last || count >= n) {
      m.coarse.compute(l.A);
      return m.coarse.info() == Eigen::Success;
    }
    // ρ(D⁻¹A): a power-iteration estimate with a margin (the damped smoother must converge for
    // the cycle to stay positive definite: ω ρ < 2).
    const SpMat dinv_sp = block_diagonal_matrix(l.dinv);
    const double rho = 1.25 * Impl::spectral_radius(l);
    l.omega = 4.0 / (3.0 * rho);
    // Tentative prolongator: translations of each aggregate.
    SpMat P0(3 * n, 3 * static_cast<Index>(count));
    P0.reserve(Eigen::VectorXi::Constant(3 * count, 3 * static_cast<int>(n / count + 8)));
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(3 * n));
    for (Index i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        trip.emplace_back(static_cast<int>(3 * i + c), 3 * agg[static_cast<std::size_t>(i)] + c,
                          1.0);
    P0.setFromTriplets(trip.begin(), trip.end());
    // Smoothed: P = P0 − ω D⁻¹ A P0.
    const SpMat DA_P0 = dinv_sp * SpMat(l.A * P0);
    SpMat P = P0 - l.omega * DA_P0;
    SpMat AP = l.A * P;
    SpMat Ac = P.transpose() * AP;
    l.P = std::move(P);
    m.levels.emplace_back();
    m.levels.back().A = std::move(Ac);
  }
}

void BlockMultigrid::apply(const Eigen::VectorXd& r, Eigen::VectorXd& out) const {
  CLOTHMIX_ASSERT(!impl_->levels.empty(), "multigrid: compute() first");
  impl_->cycle(0, r, out);
}

}  // namespace clothmix::sim
