#pragma once
// Separation quality measures (METHOD.md §5).
#include "clothmix/core/types.hpp"

namespace clothmix::ica {

/// Amari index of a square matrix P (n × n, n ≥ 2), normalised to [0, 1]; 0 iff P is a scaled
/// permutation (perfect separation):
///   d(P) = [Σ_i (Σ_j |p_ij| / max_j |p_ij| − 1) + Σ_j (Σ_i |p_ij| / max_i |p_ij| − 1)]
///          / (2 n (n − 1)).
/// For n = 1 it is 0.
double amari_index(const Eigen::Ref<const Eigen::MatrixXd>& p);

/// Amari index of W · A (W: n × m estimated unmixing, A: m × n true mixing).
double amari_index(const Eigen::Ref<const Eigen::MatrixXd>& w,
                   const Eigen::Ref<const Eigen::MatrixXd>& a);

/// How well the worst true source is recovered from P = W A_true (n × n): min over true sources
/// j of max over estimates i of |p_ij| / ‖p_i‖ (≈ the correlation of the estimate with the true
/// source when both are unit-variance). 1 = every source found; a pair left mixed at 45° gives
/// ≈ 0.71. Rows of P that are zero are skipped. The benchmark's `worst match` column.
double worst_match(const Eigen::Ref<const Eigen::MatrixXd>& p);

}  // namespace clothmix::ica
