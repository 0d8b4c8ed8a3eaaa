#pragma once
// The modified (filtered) preconditioned conjugate gradient of Baraff & Witkin 1998 §5.3 for
// A Δv = b with per-vertex constraints Δv_i ∈ z_i + range(S_i): S_i = I (free), I − n nᵀ (contact
// along n) or 0 (pinned / prescribed). Constrained components of the result equal z exactly (up
// to rounding in the filter for non-axis-aligned normals).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <functional>
#include <vector>

#include "clothmix/core/types.hpp"

namespace clothmix::sim {

/// Per-vertex filters. `s` holds one 3×3 S_i per vertex; `z` the 3N prescribed part.
struct Filter {
  std::vector<Mat3> s;          ///< N filters (empty = no constraints)
  Eigen::VectorXd z;            ///< 3N prescribed Δv (empty = zero)
  bool any_constrained = true;  ///< false: every S_i is I (a shortcut; set by the builder)
  /// S applied to a 3N vector, in place.
  void apply(Eigen::VectorXd& x) const;
};

struct PcgOptions {
  double tolerance = 1e-3;  ///< stop when rᵀP⁻¹r ≤ tolerance² · (Sb)ᵀP⁻¹(Sb)
  int max_iterations = 500;
};

struct PcgReport {
  int iterations = 0;
  bool converged = false;
  double relative_residual = 0;  ///< sqrt(rᵀP⁻¹r / (Sb)ᵀP⁻¹(Sb)) at exit
};

struct PcgResult {
  Eigen::VectorXd x;  ///< 3N solution
  PcgReport report;
};

/// A preconditioner: out = P⁻¹ r (3N vectors), P symmetric positive definite.
using Preconditioner = std::function<void(const Eigen::VectorXd& r, Eigen::VectorXd& out)>;

/// The 3×3 block-Jacobi preconditioner of A (the inverses of its diagonal blocks).
Preconditioner block_jacobi(const Eigen::SparseMatrix<double>& A);

/// Solves the filtered system, preconditioned by `precondition` (block-Jacobi of A when empty). `A`
/// is 3N × 3N symmetric (full storage), positive definite on the free subspace. `guess` (3N,
/// optional) warm-starts the free components: x0 = z + S guess.
PcgResult filtered_pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                       const Filter& filter, const PcgOptions& options = {},
                       const Eigen::VectorXd* guess = nullptr,
                       const Preconditioner& precondition = {});

}  // namespace clothmix::sim
