#pragma once
// Row centring and PCA whitening (METHOD.md §3) without ever forming the m × m covariance or a
// full m × N singular-vector matrix. The input is read in row blocks that are centred in double.
//   Xc = x − mean 1ᵀ ≈ U Σ Vᵀ (top a),  z = √N Vᵀ (a × N, z zᵀ / N = I).
#include <cstdint>
#include <string>

#include "clothmix/core/progress.hpp"
#include "clothmix/core/types.hpp"

namespace clothmix::ica {

/// How the top singular triplets of the centred data are found.
enum class WhitenRoute {
  Auto,        ///< by shape: see docs/ica.md
  Gram,        ///< eigen-decomposition of the N × N Gram matrix Xcᵀ Xc (double accumulation)
  Randomized,  ///< randomized subspace iteration (Halko, Martinsson, Tropp 2011, alg. 4.4)
  Dense,       ///< thin SVD (BDCSVD) of a centred copy; for small inputs and tests
};

struct WhitenOptions {
  int components = 0;       ///< a; 0 = choose by `variance`
  double variance = 0.999;  ///< retained variance fraction when components == 0
  /// By variance: at most this many components (0 = no cap); Whitening::variance_components
  /// says what the target alone asked for.
  int max_components = 0;
  WhitenRoute route = WhitenRoute::Auto;
  int oversampling = 10;         ///< randomized: basis size l = a + oversampling
  int power_iterations = 1;      ///< randomized: q ≥ 1 passes of Xcᵀ Xc
  std::uint64_t seed = 1;        ///< randomized: seed of the Gaussian test matrix
  double rank_tolerance = 1e-6;  ///< σ_i ≤ tol · σ_1 counts as rank deficiency
  ProgressCallback progress;
};

struct Whitening {
  Eigen::VectorXd mean;      ///< m, row means
  Eigen::MatrixXd basis;     ///< U, m × a left singular vectors of Xc
  Eigen::VectorXd singular;  ///< σ_1 ≥ … ≥ σ_a
  Eigen::MatrixXd z;         ///< √N Vᵀ, a × N whitened samples
  double total_ss = 0;       ///< ‖Xc‖_F², the total sum of squares
  double explained = 0;      ///< Σ σ_i² / total_ss
  int rank = 0;              ///< numerical rank (for the randomized route: found within l)
  /// By variance: the count the target asks for before max_components caps it; −1 when the
  /// target is not reached within the computed basis (the randomized route stops at the cap).
  /// Equal to the component count when chosen by count.
  int variance_components = 0;
  std::string route;  ///< "gram", "randomized" or "dense"
};

/// Centres x (m × N) by rows and whitens it to a components. Throws UsageError for NaN/Inf, fewer
/// than 2 rows or columns, or more components than the rank allows.
Whitening whiten(const Eigen::Ref<const Eigen::MatrixXd>& x, const WhitenOptions& options = {});
/// The same with float32 storage; every sum is accumulated in double.
Whitening whiten(const Eigen::Ref<const Eigen::MatrixXf>& x, const WhitenOptions& options = {});

/// The route Auto picks for an m × N input with `components` (0 = by variance).
WhitenRoute choose_route(Index m, Index n, int components, int oversampling, int power_iterations);

}  // namespace clothmix::ica
