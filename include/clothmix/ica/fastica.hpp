#pragma once
// FastICA (Hyvärinen 1999) over PCA-whitened data: x = A s (METHOD.md §3, eq. 3).
//   x: m × N observations (rows = signals, e.g. vertex coordinates; columns = samples/frames)
//   A: m × a mixing, W: a × m unmixing (s = W (x − mean)), s: a × N sources.
// One-shot `decompose()`; the result `IcaModel` is reused by synthesis.
//
// Conventions (docs/ica.md):
// - Sources have zero mean and unit variance over the N samples (s sᵀ / N = I).
// - Order: components are sorted by the variance they explain, N ‖A_i‖², descending.
// - Sign: each column A_i is flipped (together with row i of W and of s) so that its entry of
//   largest magnitude is positive (ties: the lowest row index).
// - A s + mean 1ᵀ equals the rank-a PCA reconstruction of x (exactly, up to rounding).
// - Deterministic: same input, options and seed give the same bits (single-threaded Eigen,
//   reductions in a fixed order; the thread count is never consulted).
#include <cstdint>
#include <string>
#include <vector>

#include "clothmix/core/progress.hpp"
#include "clothmix/core/types.hpp"
#include "clothmix/ica/whiten.hpp"

namespace clothmix::ica {

enum class Algorithm { Parallel, Deflation };
enum class Nonlinearity { LogCosh, Exp, Cube };
enum class InitMode { Random, Identity, Given };

struct IcaOptions {
  int components = 0;       ///< a; 0 = choose by `variance`
  double variance = 0.999;  ///< retained variance when components == 0 (METHOD.md §3 Decision)
  int max_components = 0;   ///< by variance: at most this many (0 = no cap; WhitenOptions)
  Algorithm algorithm = Algorithm::Parallel;
  Nonlinearity fun = Nonlinearity::LogCosh;
  double logcosh_alpha = 1.0;  ///< α of G(u) = log cosh(α u) / α, in [1, 2]
  double tol = 1e-4;           ///< convergence: max |1 − |diag(W_new W_oldᵀ)||
  int max_iter = 200;
  std::uint64_t seed = 1;
  /// Runs from different seeded starts; the largest total negentropy wins, converged or not
  /// (docs/ica.md, "Restarts and trust"). With ≥ 2 runs every kept component is checked against
  /// the other runs. Default 1, chosen among `screen_starts` screened starts (below), which is what
  /// escapes the multi-component poor optima the refinement cannot (docs/ica.md, "Benchmark").
  int restarts = 1;
  /// When some kept component is reproduced by no other run, further runs are added (one at a
  /// time, seeds continuing) until every kept component is reproduced or this many runs were
  /// made in total. ≤ restarts (the default 0, or restarts == 1) disables the extra runs.
  int max_restarts = 0;
  /// Screened restarts (docs/ica.md, "Screened restarts"): when screen_starts > restarts
  /// (parallel algorithm), screen_starts starts (the first as `init`, the others random) are
  /// iterated screen_iterations times each, ranked by total negentropy, and only the best
  /// `restarts` of them continue to convergence or max_iter. Several starts for little more than
  /// the cost of one run; 0 (or ≤ restarts) = every start runs to the end, as before.
  int screen_starts = 8;
  /// Iterations per screened start (< max_iter; a start that converges earlier stops there).
  int screen_iterations = 20;
  /// Two-cycle stop (docs/ica.md, "Two-cycle stop"): a parallel run going to max_iter that has
  /// not converged stops when W equals W two iterations back to within `cycle_tol` (the change
  /// measure, max_i |1 − |⟨w_i, w_i'⟩||; 1e-6 ≈ 0.08°) although it still differs from the
  /// previous W by ≥ tol: the iteration alternates between two states (a near-flat pair flipping
  /// back and forth) and running on to max_iter only drifts along that flat direction. It stops
  /// on a state of max_iter's parity and is still reported as not converged (IcaRun::cycle).
  /// Never applies to the screening iterations.
  bool stop_on_cycle = true;
  double cycle_tol = 1e-6;
  /// Parallel runs in double (the continuation of screened starts, unscreened runs, the
  /// refinement's polish): g = tanh(α u) of logcosh is evaluated in float, the rest (W, the
  /// product g(U) zᵀ, the row means of g') in double (docs/ica.md, "Float contrast"). Off by
  /// default: it saves ≈ 5–8 % of the FastICA stage, too little to leave double precision.
  bool float_contrast = false;
  InitMode init = InitMode::Random;  ///< start of the first run; later restarts are random
  Eigen::MatrixXd w_init;            ///< a × a start when init == Given
  /// A kept component counts as reproduced by another run when some row of that run's rotation
  /// has |cosine| ≥ 1 − restart_tolerance with it (0.02: within ≈ 11°).
  double restart_tolerance = 0.02;
  /// A component counts as near-Gaussian when its Jarque–Bera statistic N/6 (S² + K²/4)
  /// (S skewness, K excess kurtosis over the N samples; χ²₂ for Gaussian data) is below this.
  /// Two or more such components are flagged: their mutual rotation is not identifiable even
  /// when FastICA "converges". 0 disables.
  double gaussian_threshold = 20.0;
  /// Pairwise refinement of the kept run when it is a converged parallel run (docs/ica.md,
  /// "Pairwise refinement"): for every pair of components a global search over the rotation
  /// angle in their plane for the largest summed negentropy J(c y_i + s y_j) + J(−s y_i + c y_j),
  /// then FastICA iterations; repeated until no pair improves. Escapes the saddles of the
  /// fixed-point iteration that are visible in one pair's plane; never lowers the negentropy.
  bool refine = true;
  /// Grid angles over [0°, 90°) per pair (≥ 2; 16: 5.6° apart).
  int refine_angles = 16;
  /// At most this many sweeps over the pairs (0 disables).
  int refine_sweeps = 10;
  /// A pair is rotated when its summed negentropy rises by more than this fraction.
  double refine_tolerance = 1e-3;
  WhitenRoute route = WhitenRoute::Auto;  ///< PCA route (whiten.hpp)
  int oversampling = 10;                  ///< randomized route: extra basis vectors
  int power_iterations = 1;               ///< randomized route: subspace (power) iterations, ≥ 1
  double rank_tolerance = 1e-6;  ///< singular values ≤ this × σ_1 count as rank deficiency
  ProgressCallback progress;
};

/// What the pairwise refinement did to one run (all zero when it did not run).
struct RefineStats {
  int sweeps = 0;         ///< sweeps over the pairs (the last one found nothing to improve)
  int pairs_rotated = 0;  ///< pair rotations accepted, over all sweeps
  int iterations = 0;     ///< FastICA iterations polishing after the rotations
  double gain = 0;        ///< total negentropy after the refinement minus before
};

/// One FastICA run (one restart).
struct IcaRun {
  int start =
      0;  ///< the start it came from: 0 = `init`, k ≥ 1 = random from Rng(seed).split(k + 1)
  int iterations = 0;  ///< in all, including the screening iterations
  double final_change = 0;
  bool converged = false;
  bool cycle = false;  ///< not converged, stopped early in a two-cycle (IcaOptions::stop_on_cycle)
  double total_negentropy = 0;
  double amari_to_kept = 0;  ///< Amari index of W_kept · W_thisᵀ (whitened space); 0 = same
  int reproduced = 0;        ///< kept components this run reproduces (|cos| ≥ 1 − tolerance)
  RefineStats refine;        ///< the pairwise refinement of this run
};

struct IcaReport {
  int components = 0;
  double explained_variance = 0;  ///< fraction of total variance kept by whitening
  int variance_components = 0;    ///< Whitening::variance_components (what `variance` asked for)
  std::vector<double> component_variance;  ///< per component (output order), fraction of total
  int iterations = 0;                      ///< of the kept run
  double final_change = 0;
  bool converged = false;
  RefineStats refine;              ///< the pairwise refinement of the kept run
  std::vector<double> negentropy;  ///< per component (output order), (E G(s_i) − E G(ν))²
  /// Per component (output order), the kept run's last change |1 − |⟨w_i^new, w_i^old⟩||; a
  /// component whose change stays ≥ tol keeps rotating (typically a near-Gaussian pair).
  std::vector<double> component_change;
  /// Per component (output order), the iterations spent on it (deflation: its own loop;
  /// parallel: the run's iterations).
  std::vector<int> component_iterations;
  /// Output indices of the components whose last change is ≥ tol (empty when converged).
  std::vector<int> unconverged_components;
  int restarts = 1;      ///< runs made (restarts plus the extra runs, see max_restarts)
  int kept_restart = 0;  ///< index of the kept run in `runs`
  std::vector<IcaRun> runs;
  /// Screened restarts: per screened start (index = start), its total negentropy after the
  /// screening iterations, and the starts continued (best first). Empty without screening.
  std::vector<double> screen_negentropy;
  std::vector<int> screen_kept;
  int screen_iterations = 0;  ///< iterations per screened start (0 = no screening)
  /// Per component (output order), the best |cosine| between it and a row of any other run's
  /// rotation (1 = reproduced exactly). Empty with a single run.
  std::vector<double> component_agreement;
  /// Output indices of the kept components reproduced by no other run (agreement below
  /// 1 − restart_tolerance): their separation depends on the start and is not trustworthy.
  std::vector<int> unstable_components;
  bool restarts_disagree = false;  ///< unstable_components is not empty
  /// Per component (output order), the Jarque–Bera statistic N/6 (S² + K²/4) of its source.
  std::vector<double> jarque_bera;
  /// Output indices of the components with jarque_bera below gaussian_threshold, when there
  /// are at least two (one alone is still determined as the complement of the others).
  std::vector<int> gaussian_components;
  double restart_max_amari = 0;  ///< largest Amari index between the kept and the others
  std::string whitening_route;   ///< "gram", "randomized" or "dense"
  int rank = 0;                  ///< numerical rank found (≥ components)
  double seconds_whiten = 0, seconds_fastica = 0;
};

struct IcaModel {
  Eigen::MatrixXd mixing;    ///< A, m × a
  Eigen::MatrixXd unmixing;  ///< W, a × m (s = W (x − mean))
  Eigen::MatrixXd sources;   ///< s, a × N, ordered by variance explained (descending)
  Eigen::VectorXd mean;      ///< m, the row means removed before whitening
  IcaReport report;
};

/// Decomposes x (m × N). Throws UsageError for NaN/Inf input, fewer than 2 rows or columns, or
/// more components than the rank allows; Cancelled when options.progress returns false.
IcaModel decompose(const Eigen::Ref<const Eigen::MatrixXd>& x, const IcaOptions& options = {});

/// The same with float32 storage (half the memory); all sums are accumulated in double.
IcaModel decompose(const Eigen::Ref<const Eigen::MatrixXf>& x, const IcaOptions& options = {});

/// Human-readable warnings about a report that should not be trusted blindly: no convergence
/// (naming the components that keep rotating, with their negentropy), components that no
/// other restart reproduced, and two or more near-Gaussian components. Empty when the run converged
/// and every component was reproduced.
std::vector<std::string> trust_warnings(const IcaReport& report);

/// FastICA on already whitened data z (a × N, z zᵀ / N ≈ I): returns the orthogonal rotation
/// W_r (a × a, s = W_r z) of the kept run and fills the run fields of `report`.
Eigen::MatrixXd fastica_rotation(const Eigen::Ref<const Eigen::MatrixXd>& z,
                                 const IcaOptions& options, IcaReport& report);

}  // namespace clothmix::ica
