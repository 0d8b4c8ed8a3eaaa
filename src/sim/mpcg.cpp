#include "clothmix/sim/mpcg.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>

#include "clothmix/core/assert.hpp"
#include "sim/detail/block_product.hpp"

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

// One row of a block Gauss–Seidel sweep: D⁻¹ (a − Σ_k B_kᵀ v_{rows[k]}) over `n` packed 3×3 blocks
// B_k (9 values each, column-major, so output c of B_kᵀ v reads 3 contiguous values). Shared by
// the SGS preconditioner and the multigrid smoother.
template <typename T>
Vec3 gauss_seidel_row(const T* blk, const int* rows, int n, const double* v, const Mat3& dinv,
                      double a0, double a1, double a2) {
  for (int k = 0; k < n; ++k, blk += 9) {
    const double* ti = v + rows[k];
    a0 -= blk[0] * ti[0] + blk[1] * ti[1] + blk[2] * ti[2];
    a1 -= blk[3] * ti[0] + blk[4] * ti[1] + blk[5] * ti[2];
    a2 -= blk[6] * ti[0] + blk[7] * ti[1] + blk[8] * ti[2];
  }
  return Vec3(dinv(0, 0) * a0 + dinv(0, 1) * a1 + dinv(0, 2) * a2,
              dinv(1, 0) * a0 + dinv(1, 1) * a1 + dinv(1, 2) * a2,
              dinv(2, 0) * a0 + dinv(2, 1) * a1 + dinv(2, 2) * a2);
}

// A full-block symmetric matrix kept as its diagonal blocks and its strictly upper blocks (9
// values each, column-major), packed by block column: a product reads half of the matrix.
struct SymmetricBlocks {
  std::vector<double> d, u;
  std::vector<int> urow, ustart;  // urow: 3 × the block row of each upper block
};

void pack_symmetric(const Eigen::SparseMatrix<double>& A, SymmetricBlocks& s) {
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* val = A.valuePtr();
  const Index nb = A.cols() / 3;
  s.d.assign(9 * static_cast<std::size_t>(nb), 0.0);
  s.u.clear();
  s.urow.clear();
  s.ustart.assign(static_cast<std::size_t>(nb) + 1, 0);
  for (Index j = 0; j < nb; ++j) {
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    for (int k = 0; k < len; k += 3) {
      const int r = inner[b0 + k];
      if (r > 3 * j) break;
      double* dst;
      if (r == 3 * j) {
        dst = s.d.data() + 9 * j;
      } else {
        s.u.resize(s.u.size() + 9);
        dst = s.u.data() + s.u.size() - 9;
        s.urow.push_back(r);
      }
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < 3; ++q) dst[3 * c + q] = val[b0 + c * len + k + q];
    }
    s.ustart[static_cast<std::size_t>(j) + 1] = static_cast<int>(s.urow.size());
  }
}

// y = A x from the packed upper triangle (SymmetricBlocks).
void symmetric_multiply(const SymmetricBlocks& s, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  const Index nb = static_cast<Index>(s.ustart.size()) - 1;
  detail::half_stored_multiply(
      nb, [&](Index j) { return s.d.data() + 9 * j; }, s.u.data(), s.ustart.data(), s.urow.data(),
      x, y);
}

}  // namespace

PcgResult filtered_pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                       const Filter& filter, const PcgOptions& options,
                       const Eigen::VectorXd* guess, const Preconditioner& given) {
  const Index n3 = b.size();
  CLOTHMIX_ASSERT(A.rows() == n3 && A.cols() == n3 && n3 % 3 == 0, "system shape");
  const Preconditioner precondition = given ? given : block_jacobi(A);
  const bool blocks = full_blocks(A);
  // With a given (costlier) preconditioner the CG's products use the packed upper triangle of A
  // (A symmetric, as documented): half the memory traffic of the bandwidth-bound SpMV for one
  // packing pass per solve. Kept per thread between solves (no allocation once sized).
  const bool symmetric = blocks && static_cast<bool>(given);
  thread_local SymmetricBlocks sym;
  if (symmetric) pack_symmetric(A, sym);
  const auto multiply = [&](const Eigen::VectorXd& x, Eigen::VectorXd& y) {
    if (symmetric)
      symmetric_multiply(sym, x, y);
    else if (blocks)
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
  const double tol2 = std::max(options.tolerance * options.tolerance * delta0, options.absolute);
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

PcgResult SgsPcg::solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                        const Filter& filter, const PcgOptions& options,
                        const Eigen::VectorXd* guess) {
  const Index n3 = b.size();
  CLOTHMIX_ASSERT(A.rows() == n3 && A.cols() == n3 && n3 % 3 == 0, "system shape");
  if (!full_blocks(A)) return filtered_pcg(A, b, filter, options, guess);
  const Index nb = n3 / 3;
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const bool filtered = !filter.s.empty() && filter.any_constrained;
  CLOTHMIX_ASSERT(!filtered || static_cast<Index>(filter.s.size()) == nb, "filter size");
  std::vector<char> cons(static_cast<std::size_t>(nb), 0);
  std::vector<Index> constrained;
  if (filtered)
    for (Index i = 0; i < nb; ++i)
      if (filter.s[static_cast<std::size_t>(i)] != Mat3::Identity()) {
        cons[static_cast<std::size_t>(i)] = 1;
        constrained.push_back(i);
      }
  const auto apply_filter = [&](Eigen::VectorXd& x) {
    for (Index i : constrained)
      x.segment<3>(3 * i) = (filter.s[static_cast<std::size_t>(i)] * x.segment<3>(3 * i)).eval();
  };
  // Ã = S A S + (I − S), packed for the two sweeps: the transposed strictly lower blocks of every
  // block column (= the blocks of block row j left of the diagonal) in forward order, the upper
  // ones in backward order, 9 contiguous values each; its diagonal blocks and their inverses.
  lower_.clear();
  upper_.clear();
  lower_rows_.clear();
  upper_rows_.clear();
  lower_start_.assign(static_cast<std::size_t>(nb) + 1, 0);
  upper_start_.assign(static_cast<std::size_t>(nb) + 1, 0);
  d_.resize(static_cast<std::size_t>(nb));
  dinv_.resize(static_cast<std::size_t>(nb));
  const double* av = A.valuePtr();
  const auto block_at = [&](Index j, int k, Index i) {
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    Mat3 blk;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) blk(r, c) = av[b0 + c * len + k + r];
    if (cons[static_cast<std::size_t>(j)] || cons[static_cast<std::size_t>(i)]) {
      const Mat3& si = filter.s[static_cast<std::size_t>(i)];
      const Mat3& sj = filter.s[static_cast<std::size_t>(j)];
      blk = (si * blk * sj).eval();
      if (i == j) blk += Mat3::Identity() - si;
    }
    return blk;
  };
  const auto push = [](std::vector<double>& dst, const Mat3& blk) {
    // Column-major: value 3c + r is Ã_ij(r, c), so output c of Ã_ijᵀ t_i reads 3 contiguous values.
    dst.insert(dst.end(), blk.data(), blk.data() + 9);
  };
  for (Index j = 0; j < nb; ++j) {
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    for (int k = 0; k < len; k += 3) {
      const Index i = inner[b0 + k] / 3;
      if (i > j) break;
      const Mat3 blk = block_at(j, k, i);
      if (i == j) {
        const Mat3 dj = 0.5 * (blk + blk.transpose());
        d_[static_cast<std::size_t>(j)] = dj;
        dinv_[static_cast<std::size_t>(j)] =
            dj.determinant() > 0 ? Mat3(dj.inverse()) : Mat3::Identity();
      } else {
        push(lower_, blk);
        lower_rows_.push_back(static_cast<int>(3 * i));
      }
    }
    lower_start_[static_cast<std::size_t>(j) + 1] = static_cast<int>(lower_rows_.size());
  }
  for (Index jj = 0; jj < nb; ++jj) {
    const Index j = nb - 1 - jj;
    const int b0 = outer[3 * j], len = outer[3 * j + 1] - b0;
    for (int k = 0; k < len; k += 3) {
      const Index i = inner[b0 + k] / 3;
      if (i <= j) continue;
      push(upper_, block_at(j, k, i));
      upper_rows_.push_back(static_cast<int>(3 * i));
    }
    upper_start_[static_cast<std::size_t>(jj) + 1] = static_cast<int>(upper_rows_.size());
  }
  const auto row = [&](Index j, const double* blk, const int* rows, int n, const double* ip,
                       double* op) {
    const Vec3 o = gauss_seidel_row(blk, rows, n, op, dinv_[static_cast<std::size_t>(j)], ip[3 * j],
                                    ip[3 * j + 1], ip[3 * j + 2]);
    op[3 * j] = o(0);
    op[3 * j + 1] = o(1);
    op[3 * j + 2] = o(2);
  };
  // out = (D̃ + L̃)⁻¹ in (forward).
  const auto forward = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
    out.resize(n3);
    const double* ip = in.data();
    double* op = out.data();
    const double* blk = lower_.data();
    const int* rows = lower_rows_.data();
    for (Index j = 0; j < nb; ++j) {
      const int n =
          lower_start_[static_cast<std::size_t>(j) + 1] - lower_start_[static_cast<std::size_t>(j)];
      row(j, blk, rows, n, ip, op);
      blk += 9 * n;
      rows += n;
    }
  };
  // out = (D̃ + L̃ᵀ)⁻¹ in (backward).
  const auto backward = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
    out.resize(n3);
    const double* ip = in.data();
    double* op = out.data();
    const double* blk = upper_.data();
    const int* rows = upper_rows_.data();
    for (Index jj = 0; jj < nb; ++jj) {
      const Index j = nb - 1 - jj;
      const int n = upper_start_[static_cast<std::size_t>(jj) + 1] -
                    upper_start_[static_cast<std::size_t>(jj)];
      row(j, blk, rows, n, ip, op);
      blk += 9 * n;
      rows += n;
    }
  };
  // out = D̃ in.
  const auto diag_mul = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
    out.resize(n3);
    for (Index j = 0; j < nb; ++j)
      out.segment<3>(3 * j) = d_[static_cast<std::size_t>(j)] * in.segment<3>(3 * j);
  };

  PcgResult res;
  res.x = filter.z.size() == n3 ? filter.z : Eigen::VectorXd::Zero(n3);
  y_.setZero(n3);
  if (guess && guess->size() == n3) {
    y_ = *guess;
    apply_filter(y_);
    res.x += y_;
  }
  // δ0 = (Sb)ᵀ M⁻¹ (Sb) = ‖(D̃ + L̃)⁻¹ S b‖²_D̃.
  u_ = b;
  apply_filter(u_);
  forward(u_, rh_);
  diag_mul(rh_, s_);
  const double delta0 = rh_.dot(s_);
  // r = S (b − A x0); r̂ = (D̃ + L̃)⁻¹ r.
  block_multiply(A, res.x, r_);
  r_ = b - r_;
  apply_filter(r_);
  forward(r_, rh_);
  diag_mul(rh_, c_);
  double delta_new = rh_.dot(c_);
  const double tol2 = std::max(options.tolerance * options.tolerance * delta0, options.absolute);
  int it = 0;
  while (delta_new > tol2 && it < options.max_iterations) {
    // q = (D̃ + L̃)⁻¹ Ã (D̃ + L̃ᵀ)⁻¹ c = t + (D̃ + L̃)⁻¹ (c − D̃ t), t = (D̃ + L̃ᵀ)⁻¹ c.
    backward(c_, t_);
    diag_mul(t_, u_);
    u_ = c_ - u_;
    forward(u_, q_);
    q_ += t_;
    const double cq = c_.dot(q_);
    if (!(cq > 0)) break;
    const double alpha = delta_new / cq;
    y_.noalias() += alpha * t_;
    rh_.noalias() -= alpha * q_;
    diag_mul(rh_, s_);
    const double delta_old = delta_new;
    delta_new = rh_.dot(s_);
    c_ = s_ + (delta_new / delta_old) * c_;
    ++it;
  }
  apply_filter(y_);
  res.x = (filter.z.size() == n3 ? filter.z : Eigen::VectorXd::Zero(n3)) + y_;
  res.report.iterations = it;
  res.report.converged = delta_new <= tol2 && std::isfinite(delta_new);
  res.report.relative_residual = delta0 > 0 ? std::sqrt(std::max(0.0, delta_new) / delta0) : 0.0;
  return res;
}

}  // namespace clothmix::sim

// ---------------------------------------------------------------------------------------------
// Smoothed-aggregation multigrid.
//
// analyze() builds everything that depends only on the sparsity pattern: the aggregates of every
// level, the block patterns of the tentative and smoothed prolongators P0 and P, of Pᵀ, of A P and
// of the Galerkin matrices PᵀAP, and the ordering and symbolic factor of the coarsest matrix.
// It also lists, per product, where each block product goes (product_plan, aggregate_sum_plan).
// compute() then only fills values into those patterns (block Gustavson products streamed along
// the lists, without any allocation, sorting or row look-up) and factorizes the coarsest matrix
// numerically. All patterns are structural (no value is ever dropped), so they do not depend on
// the values.

namespace clothmix::sim {

namespace {

using SpMat = Eigen::SparseMatrix<double>;

/// `a` itself when it is compressed, else a compressed copy kept in `storage`.
const SpMat& compressed_view(const SpMat& a, SpMat& storage) {
  if (a.isCompressed()) return a;
  storage = a;
  storage.makeCompressed();
  return storage;
}

// A matrix of 3×3 blocks stored by block columns, block rows ascending within each column.
struct Bsr {
  int rows = 0;               // block rows
  int cols = 0;               // block columns
  std::vector<int> start{0};  // cols + 1 offsets into row / val
  std::vector<int> row;       // block row of each stored block
  std::vector<Mat3> val;      // the blocks
};

// y = A x.
void bsr_multiply(const Bsr& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.setZero(3 * static_cast<Index>(A.rows));
  double* yp = y.data();
  for (int j = 0; j < A.cols; ++j) {
    const Vec3 xj = x.segment<3>(3 * static_cast<Index>(j));
    for (int q = A.start[static_cast<std::size_t>(j)]; q < A.start[static_cast<std::size_t>(j) + 1];
         ++q) {
      const Mat3& b = A.val[static_cast<std::size_t>(q)];
      double* yi = yp + 3 * static_cast<Index>(A.row[static_cast<std::size_t>(q)]);
      yi[0] += b(0, 0) * xj(0) + b(0, 1) * xj(1) + b(0, 2) * xj(2);
      yi[1] += b(1, 0) * xj(0) + b(1, 1) * xj(1) + b(1, 2) * xj(2);
      yi[2] += b(2, 0) * xj(0) + b(2, 1) * xj(1) + b(2, 2) * xj(2);
    }
  }
}

// y += A x.
void bsr_multiply_add(const Bsr& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  for (int j = 0; j < A.cols; ++j) {
    const Vec3 xj = x.segment<3>(3 * static_cast<Index>(j));
    for (int q = A.start[static_cast<std::size_t>(j)]; q < A.start[static_cast<std::size_t>(j) + 1];
         ++q)
      y.segment<3>(3 * static_cast<Index>(A.row[static_cast<std::size_t>(q)])).noalias() +=
          A.val[static_cast<std::size_t>(q)] * xj;
  }
}

// y = Aᵀ x.
void bsr_multiply_transpose(const Bsr& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.resize(3 * static_cast<Index>(A.cols));
  for (int j = 0; j < A.cols; ++j) {
    Vec3 s = Vec3::Zero();
    for (int q = A.start[static_cast<std::size_t>(j)]; q < A.start[static_cast<std::size_t>(j) + 1];
         ++q)
      s.noalias() += A.val[static_cast<std::size_t>(q)].transpose() *
                     x.segment<3>(3 * static_cast<Index>(A.row[static_cast<std::size_t>(q)]));
    y.segment<3>(3 * static_cast<Index>(j)) = s;
  }
}

// The block pattern of C = A B (values zero). `mark`: scratch.
Bsr product_pattern(const Bsr& A, const Bsr& B, std::vector<int>& mark) {
  Bsr C;
  C.rows = A.rows;
  C.cols = B.cols;
  C.start.assign(static_cast<std::size_t>(B.cols) + 1, 0);
  mark.assign(static_cast<std::size_t>(A.rows), -1);
  std::vector<int> col;
  for (int b = 0; b < B.cols; ++b) {
    col.clear();
    for (int q = B.start[static_cast<std::size_t>(b)]; q < B.start[static_cast<std::size_t>(b) + 1];
         ++q) {
      const int k = B.row[static_cast<std::size_t>(q)];
      for (int p = A.start[static_cast<std::size_t>(k)];
           p < A.start[static_cast<std::size_t>(k) + 1]; ++p) {
        const int i = A.row[static_cast<std::size_t>(p)];
        if (mark[static_cast<std::size_t>(i)] != b) {
          mark[static_cast<std::size_t>(i)] = b;
          col.push_back(i);
        }
      }
    }
    std::sort(col.begin(), col.end());
    C.row.insert(C.row.end(), col.begin(), col.end());
    C.start[static_cast<std::size_t>(b) + 1] = static_cast<int>(C.row.size());
  }
  C.val.assign(C.row.size(), Mat3::Zero());
  return C;
}

// For C = A B on C's pattern (product_pattern(A, B)): where each block product A(i, k) B(k, b)
// goes, in the order Gustavson's loops form them (per block column b of B, per block B(k, b), per
// block A(i, k) of column k): the place of block (i, b) within C's column b. Made once per
// pattern, so that compute() streams the products without looking up a row. `pos`: scratch of
// A.rows.
std::vector<int> product_plan(const Bsr& A, const Bsr& B, const Bsr& C, std::vector<int>& pos) {
  pos.resize(static_cast<std::size_t>(A.rows));
  std::vector<int> plan;
  for (int b = 0; b < B.cols; ++b) {
    const int c0 = C.start[static_cast<std::size_t>(b)];
    for (int q = c0; q < C.start[static_cast<std::size_t>(b) + 1]; ++q)
      pos[static_cast<std::size_t>(C.row[static_cast<std::size_t>(q)])] = q - c0;
    for (int q = B.start[static_cast<std::size_t>(b)]; q < B.start[static_cast<std::size_t>(b) + 1];
         ++q) {
      const int k = B.row[static_cast<std::size_t>(q)];
      for (int p = A.start[static_cast<std::size_t>(k)];
           p < A.start[static_cast<std::size_t>(k) + 1]; ++p)
        plan.push_back(pos[static_cast<std::size_t>(A.row[static_cast<std::size_t>(p)])]);
    }
  }
  return plan;
}

// For C = A P0 (product_pattern(A, P0)) with P0 the tentative prolongator (one identity block
// per row, in the aggregate's column): the slot of C that each block A(i, k), in A's order, adds
// to, block (i, aggregate of k). Summed in A's order, each block of C gets its terms in the order
// of Gustavson's loop over P0's column (the aggregate's columns k ascending). `pos`: scratch.
std::vector<int> aggregate_sum_plan(const Bsr& A, const Bsr& P0, const Bsr& C,
                                    std::vector<int>& pos) {
  pos.resize(static_cast<std::size_t>(A.rows));
  std::vector<int> plan(A.row.size());
  for (int b = 0; b < P0.cols; ++b) {
    for (int q = C.start[static_cast<std::size_t>(b)]; q < C.start[static_cast<std::size_t>(b) + 1];
         ++q)
      pos[static_cast<std::size_t>(C.row[static_cast<std::size_t>(q)])] = q;
    for (int q = P0.start[static_cast<std::size_t>(b)];
         q < P0.start[static_cast<std::size_t>(b) + 1]; ++q) {
      const int k = P0.row[static_cast<std::size_t>(q)];
      for (int p = A.start[static_cast<std::size_t>(k)];
           p < A.start[static_cast<std::size_t>(k) + 1]; ++p)
        plan[static_cast<std::size_t>(p)] =
            pos[static_cast<std::size_t>(A.row[static_cast<std::size_t>(p)])];
    }
  }
  return plan;
}

// One block column of C = A B: Σ_q A(:, rows[q]) B_q over B's column, its n blocks B_q at block
// rows rows[q]. Into `col` (the column's `len` blocks in C's order), at the places `plan`
// (product_plan(A, B, C)) lists from position t on, summed in product_plan's order; t is
// advanced past the column.
void product_column(const Bsr& A, const int* rows, const Mat3* bval, int n, const int* plan,
                    std::size_t& t, Mat3* col, int len) {
  for (int s = 0; s < len; ++s) col[s].setZero();
  const int* start = A.start.data();
  const Mat3* val = A.val.data();
  const int* at = plan + t;
  for (int q = 0; q < n; ++q) {
    const detail::BlockTimes bkb(bval[q]);
    const int k = rows[q];
    for (int p = start[k], e = start[k + 1]; p < e; ++p) bkb.add_to(val[p], col[*at++]);
  }
  t = static_cast<std::size_t>(at - plan);
}

// The block pattern of Aᵀ; perm[q] is the slot of A's block q in it (its value is A.val[q]ᵀ).
Bsr transpose_pattern(const Bsr& A, std::vector<int>& perm) {
  Bsr T;
  T.rows = A.cols;
  T.cols = A.rows;
  T.start.assign(static_cast<std::size_t>(A.rows) + 1, 0);
  for (int r : A.row) ++T.start[static_cast<std::size_t>(r) + 1];
  for (std::size_t i = 1; i < T.start.size(); ++i) T.start[i] += T.start[i - 1];
  std::vector<int> next(T.start.begin(), T.start.end() - 1);
  T.row.resize(A.row.size());
  perm.resize(A.row.size());
  for (int j = 0; j < A.cols; ++j)
    for (int q = A.start[static_cast<std::size_t>(j)]; q < A.start[static_cast<std::size_t>(j) + 1];
         ++q) {
      const int d = next[static_cast<std::size_t>(A.row[static_cast<std::size_t>(q)])]++;
      T.row[static_cast<std::size_t>(d)] = j;
      perm[static_cast<std::size_t>(q)] = d;
    }
  T.val.assign(T.row.size(), Mat3::Zero());
  return T;
}

// The 3×3 block pattern of a compressed 3n × 3n matrix; slot[q] is where its stored scalar q goes
// in the block values (9 · block + 3 · column + row, column-major blocks).
Bsr block_pattern(const SpMat& A, std::vector<int>& slot) {
  const int n = static_cast<int>(A.cols() / 3);
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  Bsr B;
  B.rows = static_cast<int>(A.rows() / 3);
  B.cols = n;
  B.start.assign(static_cast<std::size_t>(n) + 1, 0);
  std::vector<int> mark(static_cast<std::size_t>(B.rows), -1), col;
  slot.assign(static_cast<std::size_t>(A.nonZeros()), 0);
  for (int j = 0; j < n; ++j) {
    col.clear();
    for (int k = outer[3 * j]; k < outer[3 * j + 3]; ++k) {
      const int i = inner[k] / 3;
      if (mark[static_cast<std::size_t>(i)] != j) {
        mark[static_cast<std::size_t>(i)] = j;
        col.push_back(i);
      }
    }
    std::sort(col.begin(), col.end());
    const int base = static_cast<int>(B.row.size());
    for (std::size_t p = 0; p < col.size(); ++p)
      mark[static_cast<std::size_t>(col[p])] = -2 - (base + static_cast<int>(p));
    for (int c = 0; c < 3; ++c)
      for (int k = outer[3 * j + c]; k < outer[3 * j + c + 1]; ++k) {
        const int q = -2 - mark[static_cast<std::size_t>(inner[k] / 3)];
        slot[static_cast<std::size_t>(k)] = 9 * q + 3 * c + inner[k] % 3;
      }
    for (int i : col) mark[static_cast<std::size_t>(i)] = -1;
    B.row.insert(B.row.end(), col.begin(), col.end());
    B.start[static_cast<std::size_t>(j) + 1] = static_cast<int>(B.row.size());
  }
  B.val.assign(B.row.size(), Mat3::Zero());
  return B;
}

// A Bsr as a scalar sparse matrix (full 3×3 blocks; the values are filled by fill_scalar).
SpMat scalar_pattern(const Bsr& B) {
  SpMat S(3 * static_cast<Index>(B.rows), 3 * static_cast<Index>(B.cols));
  S.resizeNonZeros(9 * static_cast<Index>(B.row.size()));
  int* outer = S.outerIndexPtr();
  int* inner = S.innerIndexPtr();
  int pos = 0;
  for (int j = 0; j < B.cols; ++j)
    for (int c = 0; c < 3; ++c) {
      outer[3 * j + c] = pos;
      for (int q = B.start[static_cast<std::size_t>(j)];
           q < B.start[static_cast<std::size_t>(j) + 1]; ++q)
        for (int r = 0; r < 3; ++r) inner[pos++] = 3 * B.row[static_cast<std::size_t>(q)] + r;
    }
  outer[3 * B.cols] = pos;
  std::fill(S.valuePtr(), S.valuePtr() + S.nonZeros(), 0.0);
  return S;
}

// The values of B into S = scalar_pattern(B).
void fill_scalar(const Bsr& B, SpMat& S) {
  double* v = S.valuePtr();
  const int* outer = S.outerIndexPtr();
  for (int j = 0; j < B.cols; ++j) {
    const int b0 = B.start[static_cast<std::size_t>(j)];
    const int len = B.start[static_cast<std::size_t>(j) + 1] - b0;
    for (int c = 0; c < 3; ++c) {
      double* col = v + outer[3 * j + c];
      for (int p = 0; p < len; ++p)
        for (int r = 0; r < 3; ++r) col[3 * p + r] = B.val[static_cast<std::size_t>(b0 + p)](r, c);
    }
  }
}

// Block adjacency (diagonal excluded) of a square Bsr.
std::vector<std::vector<int>> block_graph(const Bsr& A) {
  std::vector<std::vector<int>> g(static_cast<std::size_t>(A.cols));
  for (int j = 0; j < A.cols; ++j)
    for (int q = A.start[static_cast<std::size_t>(j)]; q < A.start[static_cast<std::size_t>(j) + 1];
         ++q)
      if (A.row[static_cast<std::size_t>(q)] != j)
        g[static_cast<std::size_t>(j)].push_back(A.row[static_cast<std::size_t>(q)]);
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
  bool analyzed = false;
  bool ready = false;  // compute() succeeded
  bool missing_diagonal = false;
  // The analysed fine pattern (compressed), to detect a changed pattern in compute().
  Index fine_rows = 0;
  std::vector<int> fine_outer, fine_inner;
  std::vector<int> fine_slot;  // scalar → block value slot of the finest level
  bool fine_full = false;      // every block value of the finest level has one scalar (fine_slot)
  struct Level {
    Bsr A;                     // this level's matrix
    std::vector<int> diag;     // slot of each diagonal block
    std::vector<Mat3> dinv;    // block-diagonal inverse
    double omega = 0;          // smoothing weight 4 / (3 ρ(D⁻¹A))
    std::vector<int> agg;      // aggregate of each block (not on the coarsest)
    Bsr P0, P, Pt;             // prolongators and Pᵀ (not on the coarsest)
    Bsr AP;                    // the pattern of A P (its values are formed a column at a time)
    std::vector<int> pt_perm;  // P's blocks in Pt
    // compute()'s products A P0, A P and Pᵀ (A P) on their fixed patterns (aggregate_sum_plan,
    // product_plan).
    std::vector<int> p_plan, ap_plan, c_plan;
    std::vector<double> dblk;     // the diagonal blocks, 9 values each (column-major), contiguous
    Eigen::VectorXd power_start;  // spectral_radius's start vector (unit length)
    // Gauss–Seidel smoother: the strictly upper blocks A(i, j), i < j, of each block column j,
    // packed (9 values each, column-major) in column order: ustart[j] .. ustart[j + 1].
    std::vector<int> ustart, urow, uslot;  // urow: 3 × the block row; uslot: the block in A.val
    std::vector<double> ud;                // the blocks in double, or
    std::vector<float> uf;                 // in float (MultigridOptions::single_precision)
    // With single_precision: P's blocks in float (9 each, column-major, in P's order) for the
    // cycle's restriction and prolongation; P itself is rounded to these values before the
    // Galerkin product, so the coarse matrix is exactly PᵀAP of the P the cycle applies.
    std::vector<float> pf;
    mutable Eigen::VectorXd rhs, z, r, t;  // workspace (rhs: the restricted residual)
  };
  std::vector<Level> levels;
  SpMat coarse_matrix;  // the coarsest level as a scalar matrix
  Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> coarse;
  std::vector<int> scratch;
  std::vector<Mat3> column;  // one block column of a level's A P (compute())

  // y = A x from the diagonal blocks and the packed strictly upper blocks `u` (the Gauss–Seidel
  // smoother's copy, float or double): reads half of the level matrix, a third of its bytes in
  // float, instead of the whole double Bsr.
  template <typename T>
  static void packed_multiply(const Level& l, const T* u, const Eigen::VectorXd& x,
                              Eigen::VectorXd& y) {
    detail::half_stored_multiply(
        l.A.cols, [&](Index j) { return l.dblk.data() + 9 * j; }, u, l.ustart.data(), l.urow.data(),
        x, y);
  }

  // ρ(D⁻¹A) by a fixed number of power iterations from a fixed start (deterministic,
  // Level::power_start). With the Gauss–Seidel smoother the products use its packed copy of the
  // level matrix (in float with single_precision: ρ of the matrix the smoother sweeps), else the
  // full Bsr.
  double spectral_radius(const Level& l) const {
    Eigen::VectorXd x = l.power_start, y, t;
    double rho = 1;
    const bool packed = options.smoother == MultigridOptions::Smoother::GaussSeidel;
    for (int k = 0; k < 12; ++k) {
      if (packed && options.single_precision)
        packed_multiply(l, l.uf.data(), x, t);
      else if (packed)
        packed_multiply(l, l.ud.data(), x, t);
      else
        bsr_multiply(l.A, x, t);
      apply_blocks(l.dinv, t, y);
      rho = y.norm();
      if (!(rho > 0)) return 1;
      x = y / rho;
    }
    return rho;
  }

  // Inverses of the 3×3 diagonal blocks, and the blocks' contiguous copy (Level::dblk); false
  // when one is not positive definite.
  static bool invert_diagonal(Level& l) {
    l.dinv.resize(l.diag.size());
    l.dblk.resize(9 * l.diag.size());
    for (std::size_t i = 0; i < l.diag.size(); ++i) {
      const Mat3& d = l.A.val[static_cast<std::size_t>(l.diag[i])];
      std::copy(d.data(), d.data() + 9, l.dblk.begin() + static_cast<std::ptrdiff_t>(9 * i));
      const Mat3 sym = 0.5 * (d + d.transpose());
      Eigen::LLT<Mat3> llt(sym);
      if (llt.info() != Eigen::Success) return false;
      l.dinv[i] = llt.solve(Mat3::Identity());
    }
    return true;
  }

  // Row j of a sweep: d = D_j⁻¹ (a − Σ_q U_qᵀ v_{rows[q]}) over column j's upper blocks q ∈ [b, e)
  // (the lower part of row j applied to v).
  template <typename T>
  static Vec3 solve_row(const Level& l, const T* u, int j, int b, int e, const double* v, double a0,
                        double a1, double a2) {
    return gauss_seidel_row(u + 9 * static_cast<std::size_t>(b), l.urow.data() + b, e - b, v,
                            l.dinv[static_cast<std::size_t>(j)], a0, a1, a2);
  }
  // out_{rows[q]} += sign · U_q d over column j's upper blocks q ∈ [b, e).
  template <typename T>
  static void scatter_column(const Level& l, const T* u, int b, int e, const Vec3& d, double sign,
                             double* out) {
    const int* rows = l.urow.data();
    const double d0 = sign * d(0), d1 = sign * d(1), d2 = sign * d(2);
    for (int q = b; q < e; ++q) {
      const T* m = u + 9 * static_cast<std::size_t>(q);
      double* oi = out + rows[q];
      oi[0] += m[0] * d0 + m[3] * d1 + m[6] * d2;
      oi[1] += m[1] * d0 + m[4] * d1 + m[7] * d2;
      oi[2] += m[2] * d0 + m[5] * d1 + m[8] * d2;
    }
  }

  // One forward Gauss–Seidel sweep from zero on A' = D + L + U for the right-hand side in `res`:
  // d = (D + L)⁻¹ res, and `res` becomes the residual res − A' d = −U d. Column j's upper blocks
  // A(i, j) (i < j) give row j's lower part A(j, i) = A(i, j)ᵀ (gathered with the new d_i) and
  // then row i's upper part (d_j scattered into res_i, i < j: row i's sweep is already done).
  template <typename T>
  static void forward_from_zero(const Level& l, const T* u, Eigen::VectorXd& res,
                                Eigen::VectorXd& d) {
    const int n = l.A.cols;
    d.resize(3 * static_cast<Index>(n));
    double* rp = res.data();
    double* dp = d.data();
    for (int j = 0; j < n; ++j) {
      const int b = l.ustart[static_cast<std::size_t>(j)],
                e = l.ustart[static_cast<std::size_t>(j) + 1];
      const Vec3 dj = solve_row(l, u, j, b, e, dp, rp[3 * j], rp[3 * j + 1], rp[3 * j + 2]);
      dp[3 * j] = dj(0);
      dp[3 * j + 1] = dj(1);
      dp[3 * j + 2] = dj(2);
      rp[3 * j] = rp[3 * j + 1] = rp[3 * j + 2] = 0;
      scatter_column(l, u, b, e, dj, -1.0, rp);
    }
  }

  // One backward Gauss–Seidel sweep on A' = D + L + U, in place: z_j = D_j⁻¹ (r_j − Σ_{i<j} A(j, i)
  // z_i − Σ_{i>j} A(j, i) z_i) for j descending, the first sum with the old z (gathered from
  // column j's upper blocks, transposed), the second with the new (scattered into `acc` by the
  // columns done before).
  template <typename T>
  static void backward(const Level& l, const T* u, const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    const int n = l.A.cols;
    l.t.setZero(3 * static_cast<Index>(n));
    double* acc = l.t.data();
    double* zp = z.data();
    const double* rp = r.data();
    for (int j = n - 1; j >= 0; --j) {
      const int b = l.ustart[static_cast<std::size_t>(j)],
                e = l.ustart[static_cast<std::size_t>(j) + 1];
      const Vec3 zj = solve_row(l, u, j, b, e, zp, rp[3 * j] - acc[3 * j],
                                rp[3 * j + 1] - acc[3 * j + 1], rp[3 * j + 2] - acc[3 * j + 2]);
      zp[3 * j] = zj(0);
      zp[3 * j + 1] = zj(1);
      zp[3 * j + 2] = zj(2);
      scatter_column(l, u, b, e, zj, 1.0, acc);
    }
  }

  // The coarse correction of level l: c.rhs = Pᵀ l.r, the cycle of level c, z += P c.z; P as
  // its Bsr (double) or as packed float blocks (Level::pf, P's order).
  void restrict_prolong(const Level& l, const Bsr& P, const Level& c, Eigen::VectorXd& z) const {
    bsr_multiply_transpose(P, l.r, c.rhs);
    cycle(static_cast<std::size_t>(&c - levels.data()), c.rhs, c.z);
    bsr_multiply_add(P, c.z, z);
  }
  void restrict_prolong(const Level& l, const float* pf, const Level& c, Eigen::VectorXd& z) const {
    const Bsr& P = l.P;
    c.rhs.resize(3 * static_cast<Index>(P.cols));
    const double* rp = l.r.data();
    for (int a = 0; a < P.cols; ++a) {
      double s0 = 0, s1 = 0, s2 = 0;
      for (int q = P.start[static_cast<std::size_t>(a)];
           q < P.start[static_cast<std::size_t>(a) + 1]; ++q) {
        const float* b = pf + 9 * static_cast<std::size_t>(q);
        const double* ri = rp + 3 * static_cast<std::size_t>(P.row[static_cast<std::size_t>(q)]);
        s0 += b[0] * ri[0] + b[1] * ri[1] + b[2] * ri[2];
        s1 += b[3] * ri[0] + b[4] * ri[1] + b[5] * ri[2];
        s2 += b[6] * ri[0] + b[7] * ri[1] + b[8] * ri[2];
      }
      c.rhs(3 * a) = s0;
      c.rhs(3 * a + 1) = s1;
      c.rhs(3 * a + 2) = s2;
    }
    cycle(static_cast<std::size_t>(&c - levels.data()), c.rhs, c.z);
    double* zp = z.data();
    const double* cz = c.z.data();
    for (int a = 0; a < P.cols; ++a) {
      const double x0 = cz[3 * a], x1 = cz[3 * a + 1], x2 = cz[3 * a + 2];
      for (int q = P.start[static_cast<std::size_t>(a)];
           q < P.start[static_cast<std::size_t>(a) + 1]; ++q) {
        const float* b = pf + 9 * static_cast<std::size_t>(q);
        double* zi = zp + 3 * static_cast<std::size_t>(P.row[static_cast<std::size_t>(q)]);
        zi[0] += b[0] * x0 + b[3] * x1 + b[6] * x2;
        zi[1] += b[1] * x0 + b[4] * x1 + b[7] * x2;
        zi[2] += b[2] * x0 + b[5] * x1 + b[8] * x2;
      }
    }
  }

  template <typename T>
  void gauss_seidel_cycle(std::size_t k, const T* u, const Eigen::VectorXd& r,
                          Eigen::VectorXd& z) const {
    const Level& l = levels[k];
    l.r = r;
    forward_from_zero(l, u, l.r, z);
    for (int s = 1; s < options.smoothing_steps; ++s) {
      forward_from_zero(l, u, l.r, l.t);  // (l.z may be `z` itself: the output of level k)
      z += l.t;
    }
    const Level& c = levels[k + 1];
    if (options.single_precision)
      restrict_prolong(l, l.pf.data(), c, z);
    else
      restrict_prolong(l, l.P, c, z);
    for (int s = 0; s < options.smoothing_steps; ++s) backward(l, u, r, z);
  }

  void cycle(std::size_t k, const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    const Level& l = levels[k];
    if (k + 1 == levels.size()) {
      z = coarse.solve(r);
      return;
    }
    if (options.smoother == MultigridOptions::Smoother::GaussSeidel) {
      if (options.single_precision)
        gauss_seidel_cycle(k, l.uf.data(), r, z);
      else
        gauss_seidel_cycle(k, l.ud.data(), r, z);
      return;
    }
    apply_blocks(l.dinv, r, z);
    z *= l.omega;
    for (int s = 1; s < options.smoothing_steps; ++s) smooth(l, r, z);
    bsr_multiply(l.A, z, l.t);
    l.r = r - l.t;
    const Level& c = levels[k + 1];
    bsr_multiply_transpose(l.P, l.r, c.rhs);
    cycle(k + 1, c.rhs, c.z);
    bsr_multiply_add(l.P, c.z, z);
    for (int s = 0; s < options.smoothing_steps; ++s) smooth(l, r, z);
  }

  static void smooth(const Level& l, const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    bsr_multiply(l.A, z, l.t);
    l.r = r - l.t;
    apply_blocks(l.dinv, l.r, l.t);
    z.noalias() += l.omega * l.t;
  }

  bool same_pattern(const SpMat& A) const {
    if (!analyzed || !A.isCompressed() || A.rows() != fine_rows || A.cols() != fine_rows ||
        A.nonZeros() != static_cast<Index>(fine_inner.size()))
      return false;
    return std::equal(fine_outer.begin(), fine_outer.end(), A.outerIndexPtr()) &&
           std::equal(fine_inner.begin(), fine_inner.end(), A.innerIndexPtr());
  }
};

BlockMultigrid::BlockMultigrid(const MultigridOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
BlockMultigrid::~BlockMultigrid() = default;
BlockMultigrid::BlockMultigrid(BlockMultigrid&&) noexcept = default;
BlockMultigrid& BlockMultigrid::operator=(BlockMultigrid&&) noexcept = default;

int BlockMultigrid::levels() const { return static_cast<int>(impl_->levels.size()); }

void BlockMultigrid::analyze(const Eigen::SparseMatrix<double>& A_in) {
  CLOTHMIX_ASSERT(A_in.rows() == A_in.cols() && A_in.rows() % 3 == 0, "multigrid: 3N × 3N matrix");
  Impl& m = *impl_;
  SpMat storage;
  const SpMat& A = compressed_view(A_in, storage);
  m.analyzed = false;
  m.ready = false;
  m.missing_diagonal = false;
  m.fine_rows = A.rows();
  m.fine_outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.cols() + 1);
  m.fine_inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
  m.levels.clear();
  m.levels.emplace_back();
  m.levels.back().A = block_pattern(A, m.fine_slot);
  // The slots are distinct, so they cover all values when there are as many scalars as values.
  m.fine_full = m.fine_slot.size() == 9 * m.levels.back().A.val.size();
  for (int lev = 0;; ++lev) {
    const std::size_t k = m.levels.size() - 1;
    const int n = m.levels[k].A.cols;
    {
      Impl::Level& l = m.levels[k];
      l.diag.assign(static_cast<std::size_t>(n), -1);
      for (int j = 0; j < n; ++j) {
        const auto b = l.A.row.begin() + l.A.start[static_cast<std::size_t>(j)];
        const auto e = l.A.row.begin() + l.A.start[static_cast<std::size_t>(j) + 1];
        const auto it = std::lower_bound(b, e, j);
        if (it == e || *it != j)
          m.missing_diagonal = true;  // never positive definite: compute() fails
        else
          l.diag[static_cast<std::size_t>(j)] = static_cast<int>(it - l.A.row.begin());
      }
    }
    bool last = n <= m.options.coarse_vertices || lev + 1 >= m.options.max_levels;
    int count = 0;
    std::vector<int> agg;
    if (!last) {
      agg = aggregate(block_graph(m.levels[k].A), count);
      last = count >= n;
    }
    if (last) {
      if (k == 0) {
        m.coarse_matrix = A;
      } else {
        m.coarse_matrix = scalar_pattern(m.levels[k].A);
      }
      m.coarse.analyzePattern(m.coarse_matrix);
      break;
    }
    Impl::Level& l = m.levels[k];
    l.agg = std::move(agg);
    l.power_start.resize(3 * static_cast<Index>(n));
    for (Index i = 0; i < 3 * n; ++i)
      l.power_start(i) = 1.0 + 0.5 * std::sin(0.7 * static_cast<double>(i));
    l.power_start.normalize();
    // The strictly upper blocks of every column, for the Gauss–Seidel smoother.
    l.ustart.assign(static_cast<std::size_t>(n) + 1, 0);
    l.urow.clear();
    l.uslot.clear();
    for (int j = 0; j < n; ++j) {
      for (int q = l.A.start[static_cast<std::size_t>(j)];
           q < l.A.start[static_cast<std::size_t>(j) + 1]; ++q)
        if (l.A.row[static_cast<std::size_t>(q)] < j) {
          l.urow.push_back(3 * l.A.row[static_cast<std::size_t>(q)]);
          l.uslot.push_back(q);
        }
      l.ustart[static_cast<std::size_t>(j) + 1] = static_cast<int>(l.urow.size());
    }
    // Tentative prolongator: translations of each aggregate (one identity block per row).
    l.P0.rows = n;
    l.P0.cols = count;
    l.P0.start.assign(static_cast<std::size_t>(count) + 1, 0);
    for (int a : l.agg) ++l.P0.start[static_cast<std::size_t>(a) + 1];
    for (std::size_t i = 1; i < l.P0.start.size(); ++i) l.P0.start[i] += l.P0.start[i - 1];
    {
      std::vector<int> next(l.P0.start.begin(), l.P0.start.end() - 1);
      l.P0.row.resize(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i)
        l.P0.row[static_cast<std::size_t>(
            next[static_cast<std::size_t>(l.agg[static_cast<std::size_t>(i)])]++)] = i;
    }
    l.P0.val.assign(static_cast<std::size_t>(n), Mat3::Identity());
    l.P = product_pattern(l.A, l.P0, m.scratch);  // P = P0 − ω D⁻¹ A P0 has A P0's pattern
    l.Pt = transpose_pattern(l.P, l.pt_perm);
    l.AP = product_pattern(l.A, l.P, m.scratch);
    Bsr coarse = product_pattern(l.Pt, l.AP, m.scratch);
    l.p_plan = aggregate_sum_plan(l.A, l.P0, l.P, m.scratch);
    l.ap_plan = product_plan(l.A, l.P, l.AP, m.scratch);
    l.c_plan = product_plan(l.Pt, l.AP, coarse, m.scratch);
    l.AP.val = {};
    for (int b = 0; b < l.AP.cols; ++b)
      m.column.resize(std::max(
          m.column.size(), static_cast<std::size_t>(l.AP.start[static_cast<std::size_t>(b) + 1] -
                                                    l.AP.start[static_cast<std::size_t>(b)])));
    m.levels.emplace_back();
    m.levels.back().A = std::move(coarse);
  }
  m.analyzed = true;
}

bool BlockMultigrid::compute(const Eigen::SparseMatrix<double>& A_in) {
  Impl& m = *impl_;
  SpMat storage;
  const SpMat& A = compressed_view(A_in, storage);
  if (!m.same_pattern(A)) analyze(A);
  m.ready = false;
  if (m.missing_diagonal) return false;
  {
    Bsr& f = m.levels.front().A;
    double* fv = f.val.front().data();
    const double* av = A.valuePtr();
    // Mat3 is a plain column-major 3×3 of doubles; the blocks are contiguous in the vector.
    static_assert(sizeof(Mat3) == 9 * sizeof(double));
    if (m.fine_full) {
      // Full blocks (the cloth systems): each value is its one scalar, summed from zero (0 + a,
      // so that −0 is +0 as from the zeroed values below) without a pass zeroing the values.
      for (std::size_t q = 0; q < m.fine_slot.size(); ++q) fv[m.fine_slot[q]] = 0.0 + av[q];
    } else {
      for (auto& b : f.val) b.setZero();
      for (std::size_t q = 0; q < m.fine_slot.size(); ++q) fv[m.fine_slot[q]] += av[q];
    }
  }
  for (std::size_t k = 0; k < m.levels.size(); ++k) {
    Impl::Level& l = m.levels[k];
    if (!Impl::invert_diagonal(l)) return false;
    if (k + 1 == m.levels.size()) {
      if (k == 0)
        std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), m.coarse_matrix.valuePtr());
      else
        fill_scalar(l.A, m.coarse_matrix);
      m.coarse.factorize(m.coarse_matrix);
      m.ready = m.coarse.info() == Eigen::Success;
      return m.ready;
    }
    // The Gauss–Seidel smoother's copy of the upper blocks (in float with single_precision).
    if (m.options.smoother == MultigridOptions::Smoother::GaussSeidel) {
      const std::size_t nu = l.uslot.size();
      if (m.options.single_precision)
        l.uf.resize(9 * nu);
      else
        l.ud.resize(9 * nu);
      for (std::size_t q = 0; q < nu; ++q) {
        const double* b = l.A.val[static_cast<std::size_t>(l.uslot[q])].data();
        if (m.options.single_precision)
          for (int t = 0; t < 9; ++t)
            l.uf[9 * q + static_cast<std::size_t>(t)] = static_cast<float>(b[t]);
        else
          std::copy(b, b + 9, l.ud.begin() + static_cast<std::ptrdiff_t>(9 * q));
      }
    }
    // ρ(D⁻¹A): a power-iteration estimate with a margin (the damped smoother must converge for
    // the cycle to stay positive definite: ω ρ < 2; ω also smooths the prolongator below).
    const double rho = 1.25 * m.spectral_radius(l);
    l.omega = 4.0 / (3.0 * rho);
    // Smoothed prolongator P = P0 − ω D⁻¹ A P0. A P0 sums each aggregate's columns of A (block
    // additions instead of products with P0's identity blocks: x · 1 + y · 0 + z · 0 = x), in one
    // pass over A in its order; then each block (with single_precision rounded to float, the
    // cycle's copy in pf) and its transpose in Pᵀ.
    for (auto& b : l.P.val) b.setZero();
    for (std::size_t p = 0; p < l.A.val.size(); ++p) l.P.val[l.p_plan[p]] += l.A.val[p];
    const bool round =
        m.options.smoother == MultigridOptions::Smoother::GaussSeidel && m.options.single_precision;
    if (round) l.pf.resize(9 * l.P.val.size());
    for (int a = 0; a < l.P.cols; ++a) {
      const int q0 = l.P.start[static_cast<std::size_t>(a)];
      const int q1 = l.P.start[static_cast<std::size_t>(a) + 1];
      for (int q = q0; q < q1; ++q) {
        const int i = l.P.row[static_cast<std::size_t>(q)];
        Mat3& b = l.P.val[static_cast<std::size_t>(q)];
        b = (-l.omega * l.dinv[static_cast<std::size_t>(i)] * b).eval();
        if (l.agg[static_cast<std::size_t>(i)] == a) b += Mat3::Identity();
        if (round)
          for (int e = 0; e < 9; ++e) {
            const float f = static_cast<float>(b.data()[e]);
            l.pf[9 * static_cast<std::size_t>(q) + static_cast<std::size_t>(e)] = f;
            b.data()[e] = f;
          }
        l.Pt.val[static_cast<std::size_t>(l.pt_perm[static_cast<std::size_t>(q)])] = b.transpose();
      }
    }
    // Galerkin coarse matrix Pᵀ (A P), a block column at a time: column b of A P (kept only while
    // its column of the coarse matrix is formed), then Pᵀ times it.
    Bsr& C = m.levels[k + 1].A;
    std::size_t ta = 0, tc = 0;
    for (int b = 0; b < l.P.cols; ++b) {
      const int q0 = l.P.start[static_cast<std::size_t>(b)];
      const int s0 = l.AP.start[static_cast<std::size_t>(b)];
      const int ns = l.AP.start[static_cast<std::size_t>(b) + 1] - s0;
      const int c0 = C.start[static_cast<std::size_t>(b)];
      product_column(l.A, l.P.row.data() + q0, l.P.val.data() + q0,
                     l.P.start[static_cast<std::size_t>(b) + 1] - q0, l.ap_plan.data(), ta,
                     m.column.data(), ns);
      product_column(l.Pt, l.AP.row.data() + s0, m.column.data(), ns, l.c_plan.data(), tc,
                     C.val.data() + c0, C.start[static_cast<std::size_t>(b) + 1] - c0);
    }
  }
  return false;  // not reached: the last level returns above
}

void BlockMultigrid::apply(const Eigen::VectorXd& r, Eigen::VectorXd& out) const {
  CLOTHMIX_ASSERT(impl_->ready, "multigrid: a successful compute() first");
  impl_->cycle(0, r, out);
}

}  // namespace clothmix::sim
