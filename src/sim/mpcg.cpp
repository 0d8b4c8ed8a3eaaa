#include "clothmix/sim/mpcg.hpp"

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

PcgResult filtered_pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                       const Filter& filter, const PcgOptions& options,
                       const Eigen::VectorXd* guess, const Preconditioner& given) {
  const Index n3 = b.size();
  CLOTHMIX_ASSERT(A.rows() == n3 && A.cols() == n3 && n3 % 3 == 0, "system shape");
  const Preconditioner precondition = given ? given : block_jacobi(A);

  PcgResult res;
  res.x = filter.z.size() == n3 ? filter.z : Eigen::VectorXd::Zero(n3);
  if (guess && guess->size() == n3) {
    Eigen::VectorXd g = *guess;
    filter.apply(g);
    res.x += g;
  }
  Eigen::VectorXd fb = b;
  filter.apply(fb);
  Eigen::VectorXd tmp;
  precondition(fb, tmp);
  const double delta0 = fb.dot(tmp);
  Eigen::VectorXd r = b - A * res.x;
  filter.apply(r);
  Eigen::VectorXd c;
  precondition(r, c);
  filter.apply(c);
  double delta_new = r.dot(c);
  const double tol2 = options.tolerance * options.tolerance * delta0;
  Eigen::VectorXd q(n3), s(n3);
  int it = 0;
  while (delta_new > tol2 && it < options.max_iterations) {
    q.noalias() = A * c;
    filter.apply(q);
    const double cq = c.dot(q);
    if (!(cq > 0)) break;  // not positive definite on the free subspace (or breakdown)
    const double alpha = delta_new / cq;
    res.x.noalias() += alpha * c;
    r.noalias() -= alpha * q;
    precondition(r, s);
    const double delta_old = delta_new;
    delta_new = r.dot(s);
    c = s + (delta_new / delta_old) * c;
    filter.apply(c);
    ++it;
  }
  res.report.iterations = it;
  res.report.converged = delta_new <= tol2 && std::isfinite(delta_new);
  res.report.relative_residual = delta0 > 0 ? std::sqrt(std::max(0.0, delta_new) / delta0) : 0.0;
  return res;
}

}  // namespace clothmix::sim
