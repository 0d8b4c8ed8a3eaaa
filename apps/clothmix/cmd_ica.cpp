// clothmix ica: Decompose a matrix (rows = signals, columns = samples) by FastICA (METHOD.md §3).
//   clothmix ica IN.npy (-k K | --variance V) [--algorithm parallel|deflation]
//                [--fun logcosh|exp|cube] [--seed S] [--restarts R] [--max-iter I] [--tol T]
//                [--no-refine] -o DIR
// writes DIR/{mixing,unmixing,sources,mean}.npy (float64) and DIR/report.json.
#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/ica/fastica.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "clothmix/io/npy.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct IcaArgs {
  std::string input;
  std::string output;
  int components = 0;
  double variance = 0.999;
  ica::Algorithm algorithm = ica::Algorithm::Parallel;
  ica::Nonlinearity fun = ica::Nonlinearity::LogCosh;
  double alpha = 1.0;
  std::uint64_t seed = 1;
  int restarts = ica::IcaOptions{}.restarts;
  int max_restarts = ica::IcaOptions{}.max_restarts;
  int screen_starts = ica::IcaOptions{}.screen_starts;
  int screen_iterations = ica::IcaOptions{}.screen_iterations;
  int max_iter = 200;
  double tol = 1e-4;
  ica::WhitenRoute route = ica::WhitenRoute::Auto;
  int power_iterations = 1;
  bool float32 = false;
  bool no_refine = false;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json refine_json(const ica::RefineStats& r) {
  return {{"sweeps", r.sweeps},
          {"pairs_rotated", r.pairs_rotated},
          {"iterations", r.iterations},
          {"negentropy_gain", r.gain}};
}

nlohmann::json report_json(const IcaArgs& args, const ica::IcaModel& model, Index rows, Index cols,
                           double seconds_read, double seconds_write) {
  const ica::IcaReport& r = model.report;
  nlohmann::json runs = nlohmann::json::array();
  for (const ica::IcaRun& run : r.runs)
    runs.push_back({{"start", run.start},
                    {"iterations", run.iterations},
                    {"final_change", run.final_change},
                    {"converged", run.converged},
                    {"cycle", run.cycle},
                    {"total_negentropy", run.total_negentropy},
                    {"amari_to_kept", run.amari_to_kept},
                    {"reproduced_components", run.reproduced},
                    {"refine", refine_json(run.refine)}});
  return {
      {"input", {{"file", args.input}, {"rows", rows}, {"cols", cols}}},
      {"components", r.components},
      {"rank", r.rank},
      {"explained_variance", r.explained_variance},
      {"component_variance", r.component_variance},
      {"whitening_route", r.whitening_route},
      {"iterations", r.iterations},
      {"final_change", r.final_change},
      {"converged", r.converged},
      {"negentropy", r.negentropy},
      {"refine", refine_json(r.refine)},
      {"component_change", r.component_change},
      {"component_iterations", r.component_iterations},
      {"unconverged_components", r.unconverged_components},
      {"restarts", r.restarts},
      {"screen",
       {{"iterations", r.screen_iterations},
        {"negentropy", r.screen_negentropy},
        {"kept_starts", r.screen_kept}}},
      {"kept_restart", r.kept_restart},
      {"component_agreement", r.component_agreement},
      {"unstable_components", r.unstable_components},
      {"jarque_bera", r.jarque_bera},
      {"gaussian_components", r.gaussian_components},
      {"restarts_disagree", r.restarts_disagree},
      {"restart_max_amari", r.restart_max_amari},
      {"warnings", ica::trust_warnings(r)},
      {"runs", runs},
      {"seconds",
       {{"read", seconds_read},
        {"whiten", r.seconds_whiten},
        {"fastica", r.seconds_fastica},
        {"write", seconds_write}}},
      {"conventions",
       "s = W (x - mean), x ~ A s + mean; sources unit variance; components by variance "
       "explained, descending; sign: largest-|A| entry of each column positive"},
  };
}

void run_ica(const IcaArgs& args, const GlobalOptions& global) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::MatrixXd x = io::read_npy_matrix(args.input);
  const double seconds_read = seconds_since(t0);
  const Location where{args.input, {}, {}, {}};
  if (x.rows() < 2)
    throw InputError(where, fmt::format("the matrix has {} row(s)", x.rows()),
                     "an m × N matrix with m ≥ 2 rows (signals) and N ≥ 2 columns (samples)");
  if (x.cols() < 2)
    throw InputError(where, fmt::format("the matrix has {} column(s)", x.cols()),
                     "an m × N matrix with N ≥ 2 columns (samples)");
  for (Index j = 0; j < x.cols(); ++j)
    for (Index i = 0; i < x.rows(); ++i)
      if (!std::isfinite(x(i, j)))
        throw InputError(where, fmt::format("entry ({}, {}) is {}", i, j, x(i, j)),
                         "finite values");

  ica::IcaOptions o;
  o.components = args.components;
  o.variance = args.variance;
  o.algorithm = args.algorithm;
  o.fun = args.fun;
  o.logcosh_alpha = args.alpha;
  o.seed = args.seed;
  o.restarts = args.restarts;
  o.max_restarts = args.max_restarts;
  o.screen_starts = args.screen_starts;
  o.screen_iterations = args.screen_iterations;
  o.max_iter = args.max_iter;
  o.tol = args.tol;
  o.route = args.route;
  o.power_iterations = args.power_iterations;
  o.refine = !args.no_refine;
  ProgressPrinter printer(global);
  o.progress = printer.callback();
  const ica::IcaModel model =
      args.float32 ? ica::decompose(Eigen::MatrixXf(x.cast<float>()), o) : ica::decompose(x, o);
  printer.finish();

  const auto t1 = std::chrono::steady_clock::now();
  std::error_code ec;
  std::filesystem::create_directories(args.output, ec);
  if (ec) throw IoError(args.output, "cannot create the output directory: " + ec.message());
  const std::filesystem::path dir(args.output);
  io::write_npy_matrix((dir / "mixing.npy").string(), model.mixing);
  io::write_npy_matrix((dir / "unmixing.npy").string(), model.unmixing);
  io::write_npy_matrix((dir / "sources.npy").string(), model.sources);
  io::write_npy_matrix((dir / "mean.npy").string(), model.mean);
  const nlohmann::json report =
      report_json(args, model, x.rows(), x.cols(), seconds_read, seconds_since(t1));
  io::atomic_write((dir / "report.json").string(),
                   [&](std::ostream& out) { out << report.dump(2) << '\n'; });

  const ica::IcaReport& r = model.report;
  if (!global.quiet) {
    fmt::print(stderr,
               "ica: {} components ({} route), {:.4f} of the variance, {} iterations, {}; "
               "refinement: {} pair rotations, negentropy gain {:.3g}\n",
               r.components, r.whitening_route, r.explained_variance, r.iterations,
               r.converged ? "converged" : "NOT converged", r.refine.pairs_rotated, r.refine.gain);
    for (const std::string& line : ica::trust_warnings(r))
      fmt::print(stderr, "ica: warning: {}\n", line);
  }
}

}  // namespace

void register_ica(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "ica", "Decompose a matrix (rows = signals, columns = samples) by FastICA");
  auto args = std::make_shared<IcaArgs>();
  cmd->add_option("input", args->input, "m × N .npy matrix (rows = signals, columns = samples)")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output directory")->required();
  auto* k = cmd->add_option("-k,--components", args->components, "Number of components a")
                ->check(CLI::PositiveNumber);
  auto* v = cmd->add_option("--variance", args->variance,
                            "Retained variance fraction choosing a (default 0.999)")
                ->check(CLI::Range(1e-9, 1.0));
  k->excludes(v);
  v->excludes(k);
  const std::map<std::string, ica::Algorithm> algorithms{{"parallel", ica::Algorithm::Parallel},
                                                         {"deflation", ica::Algorithm::Deflation}};
  cmd->add_option("--algorithm", args->algorithm, "parallel (default) or deflation")
      ->transform(CLI::CheckedTransformer(algorithms, CLI::ignore_case));
  const std::map<std::string, ica::Nonlinearity> funs{{"logcosh", ica::Nonlinearity::LogCosh},
                                                      {"exp", ica::Nonlinearity::Exp},
                                                      {"cube", ica::Nonlinearity::Cube}};
  cmd->add_option("--fun", args->fun, "Contrast: logcosh (default), exp or cube")
      ->transform(CLI::CheckedTransformer(funs, CLI::ignore_case));
  cmd->add_option("--alpha", args->alpha, "α of logcosh, in [1, 2] (default 1)")
      ->check(CLI::Range(1.0, 2.0));
  cmd->add_option("--seed", args->seed, "Random seed (default 1)");
  cmd->add_option("--restarts", args->restarts,
                  "FastICA runs; the best negentropy wins, the others check it (default 1)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-restarts", args->max_restarts,
                  "Add runs (up to this many in all) while some component is reproduced by no "
                  "other run (default 0: none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--screen-starts", args->screen_starts,
                  "Screened restarts: iterate this many starts briefly, continue the best "
                  "--restarts of them (default 8; ≤ restarts: off)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--screen-iterations", args->screen_iterations,
                  "Iterations per screened start (default 20)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-iter", args->max_iter, "Iteration limit per run (default 200)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--tol", args->tol, "Convergence tolerance (default 1e-4)")
      ->check(CLI::PositiveNumber);
  const std::map<std::string, ica::WhitenRoute> routes{{"auto", ica::WhitenRoute::Auto},
                                                       {"gram", ica::WhitenRoute::Gram},
                                                       {"randomized", ica::WhitenRoute::Randomized},
                                                       {"dense", ica::WhitenRoute::Dense}};
  cmd->add_option("--route", args->route, "PCA route: auto (default), gram, randomized, dense")
      ->transform(CLI::CheckedTransformer(routes, CLI::ignore_case));
  cmd->add_option("--power-iterations", args->power_iterations,
                  "Randomized route: power iterations, ≥ 1 (default 1)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-refine", args->no_refine,
                "Skip the pairwise refinement of the kept run (plain FastICA, as scikit-learn)");
  cmd->add_flag("--float32", args->float32,
                "Keep the data in float32 (half the memory; sums still in double)");
  cmd->callback([args, &global] { run_command("ica", [&] { run_ica(*args, global); }); });
}

}  // namespace clothmix::cli
