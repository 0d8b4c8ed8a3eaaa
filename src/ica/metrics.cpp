#include "clothmix/ica/metrics.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "clothmix/core/error.hpp"

namespace clothmix::ica {

double amari_index(const Eigen::Ref<const Eigen::MatrixXd>& p) {
  if (p.rows() != p.cols())
    throw UsageError(
        fmt::format("amari_index: {} × {} matrix (expected square)", p.rows(), p.cols()));
  const Index n = p.rows();
  if (n < 2) return 0.0;
  const Eigen::ArrayXXd q = p.array().abs();
  double sum = 0;
  for (Index i = 0; i < n; ++i) {
    const double mx = q.row(i).maxCoeff();
    sum += mx > 0 ? q.row(i).sum() / mx - 1.0 : double(n - 1);
  }
  for (Index j = 0; j < n; ++j) {
    const double mx = q.col(j).maxCoeff();
    sum += mx > 0 ? q.col(j).sum() / mx - 1.0 : double(n - 1);
  }
  return sum / (2.0 * double(n) * double(n - 1));
}

double amari_index(const Eigen::Ref<const Eigen::MatrixXd>& w,
                   const Eigen::Ref<const Eigen::MatrixXd>& a) {
  if (w.cols() != a.rows())
    throw UsageError(fmt::format("amari_index: W is {} × {} but A is {} × {}", w.rows(), w.cols(),
                                 a.rows(), a.cols()));
  return amari_index(Eigen::MatrixXd(w * a));
}

double worst_match(const Eigen::Ref<const Eigen::MatrixXd>& p) {
  const Eigen::VectorXd norms = p.rowwise().norm();
  double worst = 1.0;
  for (Index j = 0; j < p.cols(); ++j) {
    double best = 0;
    for (Index i = 0; i < p.rows(); ++i)
      if (norms(i) > 0) best = std::max(best, std::abs(p(i, j)) / norms(i));
    worst = std::min(worst, best);
  }
  return worst;
}

}  // namespace clothmix::ica
