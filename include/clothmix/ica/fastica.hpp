#pragma once
// FastICA (Hyvärinen 1999) over PCA-whitened data: x = A s (METHOD.md §3, eq. 3).
//   x: m × N observations (rows = signals, e.g. vertex coordinates; columns = samples/frames)
//   A: m × a mixing, W: a × m unmixing (s = W (x − mean)), s: a × N sources.
// One-shot `decompose()`; the result `IcaModel` is reused by synthesis.
#include <cstdint>
#include <string>
#include <vector>

#include "clothmix/core/progress.hpp"
#include "clothmix/core/types.hpp"

namespace clothmix::ica {

enum class Algorithm { Parallel, Deflation };
enum class Nonlinearity { LogCosh, Exp, Cube };
enum class InitMode { Random, Identity, Given };

struct IcaOptions {
  int components = 0;          ///< a; 0 = choose by `variance`
  double variance = 0.999;     ///< retained variance when components == 0 (METHOD.md §3 Decision)
  Algorithm algorithm = Algorithm::Parallel;
  Nonlinearity fun = Nonlinearity::LogCosh;
  double logcosh_alpha = 1.0;  ///< α of G(u) = log cosh(α u) / α, in [1, 2]
  double tol = 1e-4;           ///< convergence: max |1 − |diag(W_new W_oldᵀ)||
  int max_iter = 200;
  std::uint64_t seed = 1;
  int restarts = 1;            ///< runs from different seeded starts; the best total negentropy wins
  InitMode init = InitMode::Random;
  Eigen::MatrixXd w_init;      ///< a × a start when init == Given
  ProgressCallback progress;
};

struct IcaReport {
  int components = 0;
  double explained_variance = 0;             ///< fraction of total variance kept by whitening
  std::vector<double> component_variance;    ///< per component, fraction of total variance
  int iterations = 0;                        ///< of the kept run
  double final_change = 0;
  bool converged = false;
  std::vector<double> negentropy;            ///< per component
  int restarts = 1;
  bool restarts_disagree = false;            ///< best runs differ beyond a tolerance
  double restart_max_amari = 0;              ///< largest Amari index between the kept and others
  std::string whitening_route;               ///< "gram", "randomized" or "dense"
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
/// more components than the rank allows.
IcaModel decompose(const Eigen::Ref<const Eigen::MatrixXd>& x, const IcaOptions& options = {});

}  // namespace clothmix::ica
