#pragma once
// The modified (filtered) preconditioned conjugate gradient of Baraff & Witkin 1998 §5.3 for
// A Δv = b with per-vertex constraints Δv_i ∈ z_i + range(S_i): S_i = I (free), I − n nᵀ (contact
// along n) or 0 (pinned / prescribed). Constrained components of the result equal z exactly (up
// to rounding in the filter for non-axis-aligned normals).
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <functional>
#include <memory>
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
  /// ... or when rᵀP⁻¹r ≤ absolute (0: never). With A ≈ M, rᵀP⁻¹r ≈ eᵀAe for the error e of x:
  /// for the cloth's velocity change, twice the kinetic energy of the error (kg m²/s²). A relative
  /// test alone chases round-off when Sb itself is round-off (a sheet lying still).
  int max_iterations = 500;
  double absolute = 0;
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

/// Settings of the aggregation multigrid preconditioner. Defaults suit the cloth systems.
struct MultigridOptions {
  int coarse_vertices = 300;  ///< coarsen until a level has at most this many 3×3 blocks, then
                              ///< solve it by sparse Cholesky
  int max_levels = 6;         ///< at most this many levels (the last one solved directly)
  int smoothing_steps = 1;    ///< smoothing sweeps before and after the coarse correction
  /// The smoother of every level but the coarsest.
  enum class Smoother {
    /// Damped block-Jacobi, z += ω D⁻¹ (r − A z): a residual (one read of the level matrix) per
    /// sweep, so a V-cycle reads the fine matrix twice (the pre-sweep from zero is free).
    Jacobi,
    /// Block Gauss–Seidel in vertex order, forward before the coarse correction and backward
    /// after it (so the cycle stays symmetric). The level matrix is kept as its strictly upper
    /// block triangle (packed, the diagonal apart): the forward sweep from zero also yields the
    /// residual r − A z = −U z by scattering the blocks it has just read, and the backward sweep
    /// gathers with Lᵀ = U and scatters with U, so each sweep reads the matrix half once and a
    /// V-cycle reads the fine matrix once in all.
    GaussSeidel,
  };
  Smoother smoother = Smoother::GaussSeidel;
  /// Gauss–Seidel only: keep the packed off-diagonal blocks in float32 (the diagonal inverses,
  /// vectors and sums stay double). Halves the memory traffic of the bandwidth-bound sweeps; the
  /// cycle is then the exact symmetric Gauss–Seidel V-cycle of the matrix D + L_f + U_f with
  /// rounded off-diagonal blocks, still a fixed SPD operator (M + Mᵀ − A' = D).
  bool single_precision = true;
};

/// A smoothed-aggregation algebraic multigrid V-cycle for 3N × 3N SPD matrices with 3×3 block
/// structure (Vaněk, Mandel & Brezina 1996): greedy aggregation of the block graph, translations as
/// the near-null space (one 3×3 identity block per aggregate), prolongator smoothed by one damped
/// block-Jacobi step P = (I − ω D⁻¹A) P₀ with ω = 4 / (3 ρ(D⁻¹A)), Galerkin coarse matrices PᵀAP,
/// symmetric smoothing (`MultigridOptions::smoother`: forward / backward block Gauss–Seidel by
/// default, or damped block-Jacobi) and a sparse Cholesky solve on the coarsest level. The
/// cycle is a fixed symmetric positive-definite operator, so it preconditions CG. Cost per cycle
/// and per compute() are linear in N (block Gustavson products into fixed patterns); the iteration
/// count of the preconditioned CG stays nearly constant with resolution. Deterministic (no threads,
/// fixed orders).
class BlockMultigrid {
 public:
  explicit BlockMultigrid(const MultigridOptions& options = {});
  ~BlockMultigrid();
  BlockMultigrid(BlockMultigrid&&) noexcept;
  BlockMultigrid& operator=(BlockMultigrid&&) noexcept;
  /// Everything that depends only on the sparsity pattern of `A` (3N × 3N, full symmetric
  /// storage), done once per pattern: the aggregates of every level, the block patterns of the
  /// prolongators P₀ and P, of A P and of the Galerkin matrices PᵀAP (structural, no value is
  /// dropped), and the ordering and symbolic factor of the coarsest matrix.
  void analyze(const Eigen::SparseMatrix<double>& A);
  /// Fills the levels for the values of `A`: ω and P = (I − ω D⁻¹A) P₀, PᵀAP into the analysed
  /// patterns, and the coarsest matrix's numeric Cholesky factor. A pattern other than the
  /// analysed one is analysed first. The result equals a fresh analyze() + compute() bit for bit.
  /// Returns false when a diagonal block or the coarsest matrix is not positive definite (the
  /// cycle is then unusable until a successful compute()).
  bool compute(const Eigen::SparseMatrix<double>& A);
  /// One V-cycle: out ≈ A⁻¹ r (3N vectors).
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& out) const;
  /// Number of levels, including the finest and the directly solved coarsest.
  int levels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Solves the filtered system, preconditioned by `precondition` (block-Jacobi of A when empty). `A`
/// is 3N × 3N symmetric (full storage), positive definite on the free subspace. `guess` (3N,
/// optional) warm-starts the free components: x0 = z + S guess. With a given preconditioner and A
/// in the cloth systems' full 3×3-block layout, the products use a per-solve packed copy of A's
/// diagonal and upper blocks (half the memory traffic; per-thread buffers kept between solves).
PcgResult filtered_pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                       const Filter& filter, const PcgOptions& options = {},
                       const Eigen::VectorXd* guess = nullptr,
                       const Preconditioner& precondition = {});

/// The filtered PCG preconditioned by block symmetric Gauss–Seidel (SGS, natural vertex order) of
/// the filtered matrix Ã = S A S + (I − S), M = (D̃ + L̃) D̃⁻¹ (D̃ + L̃ᵀ), with Eisenstat's trick
/// (Eisenstat 1981): CG runs on (D̃ + L̃)⁻¹ Ã (D̃ + L̃)⁻ᵀ, whose product costs one backward and one
/// forward block-triangular sweep — one read of the matrix, as a block-Jacobi iteration's SpMV —
/// so an iteration costs about what a block-Jacobi one does and fewer are needed. The stopping
/// rule is the one of `filtered_pcg` with P = M: rᵀM⁻¹r ≤ tolerance² · (Sb)ᵀM⁻¹(Sb). Needs A in
/// the cloth systems' full 3×3-block layout (falls back to `filtered_pcg` otherwise). Keeps its
/// buffers between solves (no allocation once sized). Deterministic.
class SgsPcg {
 public:
  PcgResult solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                  const Filter& filter, const PcgOptions& options = {},
                  const Eigen::VectorXd* guess = nullptr);

 private:
  std::vector<double> lower_, upper_;           // Ã's off-diagonal blocks in sweep order
  std::vector<int> lower_rows_, upper_rows_;    // 3 × the block row of each
  std::vector<int> lower_start_, upper_start_;  // per visited block column
  std::vector<Mat3> d_, dinv_;
  Eigen::VectorXd r_, rh_, c_, t_, u_, q_, s_, y_;
};

}  // namespace clothmix::sim
