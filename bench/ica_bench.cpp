// clothmix FastICA against scikit-learn's on the same generated data (docs/ica.md).
//
//   ica_bench [--rows M] [--cols N] [--components A] [--seeds S] [--sklearn-seeds S2]
//             [--data independent|cloth] [--restarts R] [--oracle-starts K] [--no-float32]
//             [--dir DIR] [--python /usr/bin/python3] [--script F]
//
// Generates x = A_true s + noise (A sources: `independent_sources`, separable but with poor
// FastICA optima for some starts, the default; or the older `cloth_like_sources`, which no method
// separates; Gaussian mixing into M rows), writes it to DIR/ica_x.npy (and a float32 copy), then
// runs clothmix (this program with --child: library defaults, plain FastICA = one run without
// the pairwise refinement, 3 refined restarts, float32 storage) and sklearn (the Python script),
// each in its own process so that peak memory is measured per method. Prints whether a good
// separation exists (the oracle line), per seed the Amari index of W · A_true, the worst source
// match and convergence of each, then CPU seconds, their ratio, the Amari index (first, mean,
// worst over the seeds) and peak resident memory.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "clothmix/core/rng.hpp"
#include "clothmix/ica/fastica.hpp"
#include "clothmix/ica/metrics.hpp"
#include "clothmix/io/npy.hpp"
#include "ica_sources.hpp"

namespace {

using clothmix::Index;
using clothmix::Rng;
namespace ica = clothmix::ica;
using ica::bench_sources::independent_sources;
using ica::bench_sources::smooth_noise;

constexpr double kPi = 3.14159265358979323846;

/// k independent smooth sources over n frames, built to be as hard as cloth caches are:
///   i % 5 == 0: slow sway, a sine of 1–5 cycles plus 0.3 smooth noise (similar sub-Gaussians:
///               every fifth source has nearly the same distribution),
///   i % 5 == 1: saturated sway, tanh(2.5 g) (sub-Gaussian),
///   i % 5 == 2: cubed smooth noise g³ (super-Gaussian),
///   i % 5 == 3: exponentiated smooth noise e^{1.2 g} (skewed),
///   i % 5 == 4: sparse smooth bursts (g − 1.5)₊² (very super-Gaussian),
/// and the last two (k ≥ 7) weak, near-Gaussian ones: g + 0.15 g² (slightly skewed) and
/// sign(g) |g|^1.25 (slightly super-Gaussian), whose separation is the hardest.
/// Each zero-mean, unit-variance; g is smooth Gaussian noise of width 3–9 frames.
Eigen::MatrixXd cloth_like_sources(Index k, Index n, Rng& rng) {
  Eigen::MatrixXd s(k, n);
  for (Index i = 0; i < k; ++i) {
    const Eigen::VectorXd g = smooth_noise(n, 3 + 2 * (i % 4), rng);
    const double f = 1.0 + 4.0 * rng.uniform(), phi = 2 * kPi * rng.uniform();
    const int kind = k >= 7 && i >= k - 2 ? int(5 + (i - (k - 2))) : int(i % 5);
    for (Index j = 0; j < n; ++j) {
      const double t = double(j) / double(n);
      double v = 0;
      switch (kind) {
        case 0:
          v = std::sin(2 * kPi * f * t + phi) + 0.3 * g(j);
          break;
        case 1:
          v = std::tanh(2.5 * g(j));
          break;
        case 2:
          v = g(j) * g(j) * g(j);
          break;
        case 3:
          v = std::exp(1.2 * g(j));
          break;
        case 4:
          v = g(j) > 1.5 ? (g(j) - 1.5) * (g(j) - 1.5) : 0.0;
          break;
        case 5:
          v = g(j) + 0.15 * g(j) * g(j);
          break;
        default:
          v = (g(j) < 0 ? -1.0 : 1.0) * std::pow(std::abs(g(j)), 1.25);
          break;
      }
      s(i, j) = v;
    }
    s.row(i).array() -= s.row(i).mean();
    s.row(i) /= std::sqrt(s.row(i).squaredNorm() / double(n));
  }
  return s;
}

/// Reads a float32 C-order (N, m) .npy written by write_npy_matrix(xᵀ, float32) straight into an
/// m × N column-major float matrix (no double copy, so the peak memory is the float32 one).
Eigen::MatrixXf read_float32_transposed(const std::string& path, Index m, Index n) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot open " + path);
  unsigned char head[12];
  if (std::fread(head, 1, 10, f) != 10) throw std::runtime_error("short npy " + path);
  std::size_t len = std::size_t(head[8]) | (std::size_t(head[9]) << 8);
  std::size_t skip = 10;
  if (head[6] >= 2) {
    if (std::fread(head + 10, 1, 2, f) != 2) throw std::runtime_error("short npy " + path);
    len |= (std::size_t(head[10]) << 16) | (std::size_t(head[11]) << 24);
    skip = 12;
  }
  std::string header(len, '\0');
  if (std::fread(header.data(), 1, len, f) != len) throw std::runtime_error("short npy " + path);
  if (header.find("<f4") == std::string::npos || header.find("False") == std::string::npos)
    throw std::runtime_error("expected a float32 C-order npy: " + header);
  (void)skip;
  Eigen::MatrixXf x(m, n);
  const std::size_t count = std::size_t(m) * std::size_t(n);
  if (std::fread(x.data(), sizeof(float), count, f) != count)
    throw std::runtime_error("truncated npy " + path);
  std::fclose(f);
  return x;
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double peak_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

std::map<std::string, std::string> parse(int argc, char** argv) {
  std::map<std::string, std::string> a;
  for (int i = 1; i < argc; ++i) {
    std::string k = argv[i];
    if (k.rfind("--", 0) != 0) continue;
    if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0)
      a[k] = argv[++i];
    else
      a[k] = "1";
  }
  return a;
}

std::string get(const std::map<std::string, std::string>& a, const std::string& k,
                const std::string& def) {
  auto it = a.find(k);
  return it == a.end() ? def : it->second;
}

/// Does a good separation exist? Prints the true unmixing seen as a rotation of the whitened
/// data (its Amari index and worst match only measure whitening and noise), where plain FastICA
/// started from it converges (the sample optimum next to the truth), and the best of `starts`
/// plain random starts by total negentropy.
void oracle(const Eigen::MatrixXd& x, const Eigen::MatrixXd& a_true, int k, int starts) {
  ica::WhitenOptions wo;
  wo.components = k;
  const ica::Whitening wh = ica::whiten(x, wo);
  const double sqrt_n = std::sqrt(double(wh.z.cols()));
  // z ≈ M s with M = √N Σ⁻¹ Uᵀ A_true (orthogonal up to noise), so s ≈ Mᵀ z: R = polar(Mᵀ).
  const Eigen::MatrixXd mt =
      ((sqrt_n * wh.singular.cwiseInverse()).asDiagonal() * (wh.basis.transpose() * a_true))
          .transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(mt, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::MatrixXd r_true = svd.matrixU() * svd.matrixV().transpose();
  auto unmix = [&](const Eigen::MatrixXd& r) {
    return Eigen::MatrixXd(r * (sqrt_n * wh.singular.cwiseInverse()).asDiagonal() *
                           wh.basis.transpose() * a_true);
  };
  ica::IcaOptions o;
  o.components = k;
  o.restarts = 1;
  o.refine = false;
  o.init = ica::InitMode::Given;
  o.w_init = r_true;
  ica::IcaReport rep;
  const Eigen::MatrixXd from_truth = ica::fastica_rotation(wh.z, o, rep);
  double best_neg = -1;
  Eigen::MatrixXd best;
  o.init = ica::InitMode::Random;
  for (int sd = 1; sd <= starts; ++sd) {
    o.seed = std::uint64_t(1000 + sd);
    ica::IcaReport rr;
    const Eigen::MatrixXd w = ica::fastica_rotation(wh.z, o, rr);
    if (rr.runs[0].total_negentropy > best_neg) {
      best_neg = rr.runs[0].total_negentropy;
      best = w;
    }
  }
  const Eigen::MatrixXd pt = unmix(r_true), pf = unmix(from_truth), pb = unmix(best);
  std::printf(
      "ORACLE truth_amari=%.5f truth_match=%.3f from_truth_amari=%.5f from_truth_match=%.3f "
      "from_truth_negentropy=%.6f best_of=%d best_amari=%.5f best_match=%.3f "
      "best_negentropy=%.6f\n",
      ica::amari_index(pt), ica::worst_match(pt), ica::amari_index(pf), ica::worst_match(pf),
      rep.runs[0].total_negentropy, starts, ica::amari_index(pb), ica::worst_match(pb), best_neg);
}

/// Child: decompose DATA for seeds 1..S, print one SEED line per seed and one RESULT line.
int child(const std::map<std::string, std::string>& a) {
  const Eigen::MatrixXd a_true = clothmix::io::read_npy_matrix(get(a, "--a-true", ""));
  const int k = std::stoi(get(a, "--components", "30"));
  const int seeds = std::stoi(get(a, "--seeds", "1"));
  const bool f32 = get(a, "--float32", "0") == "1";
  Eigen::MatrixXd x;
  Eigen::MatrixXf xf;
  if (f32)
    xf = read_float32_transposed(get(a, "--child", ""), a_true.rows(),
                                 std::stol(get(a, "--cols", "0")));
  else
    x = clothmix::io::read_npy_matrix(get(a, "--child", ""));
  std::vector<double> times, cpus, amaris;
  bool all_converged = true, any_disagree = false;
  double whiten_s = 0, ica_s = 0;
  std::string route;
  int restarts_used = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    ica::IcaOptions o;
    o.components = k;
    o.seed = std::uint64_t(seed);
    if (a.count("--restarts")) o.restarts = std::stoi(get(a, "--restarts", "1"));
    if (a.count("--screen-starts")) o.screen_starts = std::stoi(get(a, "--screen-starts", "0"));
    if (a.count("--screen-iterations"))
      o.screen_iterations = std::stoi(get(a, "--screen-iterations", "0"));
    if (a.count("--refine")) o.refine = get(a, "--refine", "1") == "1";
    if (a.count("--refine-tol")) o.refine_tolerance = std::stod(get(a, "--refine-tol", "0"));
    if (a.count("--refine-angles")) o.refine_angles = std::stoi(get(a, "--refine-angles", "16"));
    if (a.count("--cycle-tol")) o.cycle_tol = std::stod(get(a, "--cycle-tol", "1e-10"));
    if (a.count("--no-cycle-stop")) o.stop_on_cycle = false;
    if (a.count("--float-contrast")) o.float_contrast = true;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    const ica::IcaModel m = f32 ? ica::decompose(xf, o) : ica::decompose(x, o);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpus.push_back(cpu_seconds() - c0);
    const Eigen::MatrixXd p = m.unmixing * a_true;
    amaris.push_back(ica::amari_index(p));
    const ica::IcaReport& r = m.report;
    all_converged = all_converged && r.converged;
    any_disagree = any_disagree || r.restarts_disagree;
    restarts_used = std::max(restarts_used, int(r.runs.size()));
    std::printf(
        "SEED seed=%d amari=%.5f match=%.3f converged=%d iterations=%d change=%.2e runs=%zu "
        "disagree=%d unstable=%zu rotated=%d gain=%.2e seconds=%.4f cpu=%.4f neg=%.7f cycle=%d\n",
        seed, amaris.back(), ica::worst_match(p), int(r.converged), r.iterations, r.final_change,
        r.runs.size(), int(r.restarts_disagree), r.unstable_components.size(),
        r.refine.pairs_rotated, r.refine.gain, times.back(), cpus.back(),
        r.runs[std::size_t(r.kept_restart)].total_negentropy,
        int(r.runs[std::size_t(r.kept_restart)].cycle));
    if (seed == 1) {
      whiten_s = r.seconds_whiten;
      ica_s = r.seconds_fastica;
      route = r.whitening_route;
    }
  }
  if (a.count("--stages")) {
    // CPU time per stage, the library defaults (except the bench's options above): whitening
    // alone, then FastICA (runs, screening, refinement) on its output, repeated `--stages` times.
    const int reps = std::stoi(get(a, "--stages", "1"));
    for (int rep = 0; rep < reps; ++rep) {
      ica::IcaOptions o;
      o.components = k;
      if (a.count("--restarts")) o.restarts = std::stoi(get(a, "--restarts", "1"));
      if (a.count("--screen-starts")) o.screen_starts = std::stoi(get(a, "--screen-starts", "0"));
      if (a.count("--screen-iterations"))
        o.screen_iterations = std::stoi(get(a, "--screen-iterations", "0"));
      if (a.count("--refine")) o.refine = get(a, "--refine", "1") == "1";
      if (a.count("--cycle-tol")) o.cycle_tol = std::stod(get(a, "--cycle-tol", "1e-10"));
      if (a.count("--no-cycle-stop")) o.stop_on_cycle = false;
      if (a.count("--float-contrast")) o.float_contrast = true;
      ica::WhitenOptions wo;
      wo.components = k;
      const double c0 = cpu_seconds();
      const ica::Whitening wh = f32 ? ica::whiten(xf, wo) : ica::whiten(x, wo);
      const double c1 = cpu_seconds();
      ica::IcaReport rep_out;
      const Eigen::MatrixXd w = ica::fastica_rotation(wh.z, o, rep_out);
      const double c2 = cpu_seconds();
      std::printf("STAGES whiten_cpu=%.4f fastica_cpu=%.4f route=%s runs=%zu iterations=%d\n",
                  c1 - c0, c2 - c1, wh.route.c_str(), rep_out.runs.size(), rep_out.iterations);
    }
  }
  if (a.count("--oracle") && !f32) oracle(x, a_true, k, std::stoi(get(a, "--oracle", "20")));
  std::size_t worst = 0;
  double mean = 0, amari_mean = 0, cpu_mean = 0;
  for (std::size_t i = 0; i < amaris.size(); ++i) {
    if (amaris[i] > amaris[worst]) worst = i;
    mean += times[i] / double(times.size());
    cpu_mean += cpus[i] / double(cpus.size());
    amari_mean += amaris[i] / double(amaris.size());
  }
  std::printf(
      "RESULT cpu_mean=%.4f cpu_first=%.4f seconds_first=%.4f seconds_mean=%.4f amari_first=%.5f "
      "amari_mean=%.5f amari_worst=%.5f worst_seed=%zu converged_all=%d peak_mb=%.1f "
      "whiten=%.4f fastica=%.4f route=%s disagree=%d runs=%d\n",
      cpu_mean, cpus[0], times[0], mean, amaris[0], amari_mean, amaris[worst], worst + 1,
      int(all_converged), peak_mb(), whiten_s, ica_s, route.c_str(), int(any_disagree),
      restarts_used);
  return 0;
}

struct ChildOutput {
  std::map<std::string, std::string> result, oracle;
  std::vector<std::map<std::string, std::string>> seeds;
};

std::map<std::string, std::string> parse_fields(const std::string& s, std::size_t pos) {
  std::map<std::string, std::string> out;
  while (pos < s.size()) {
    const std::size_t sp = s.find_first_of(" \n", pos);
    const std::string kv = s.substr(pos, sp - pos);
    const std::size_t eq = kv.find('=');
    if (eq != std::string::npos) out[kv.substr(0, eq)] = kv.substr(eq + 1);
    if (sp == std::string::npos) break;
    pos = sp + 1;
  }
  return out;
}

ChildOutput run_and_parse(const std::string& cmd) {
  ChildOutput out;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char line[4096];
  while (std::fgets(line, sizeof line, p)) {
    const std::string s(line);
    if (s.rfind("RESULT ", 0) == 0) out.result = parse_fields(s, 7);
    if (s.rfind("SEED ", 0) == 0) out.seeds.push_back(parse_fields(s, 5));
    if (s.rfind("ORACLE ", 0) == 0) out.oracle = parse_fields(s, 7);
  }
  pclose(p);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const auto a = parse(argc, argv);
  if (a.count("--child")) return child(a);
  const Index m = std::stol(get(a, "--rows", "12675"));
  const Index n = std::stol(get(a, "--cols", "1200"));
  const int k = std::stoi(get(a, "--components", "30"));
  const int seeds = std::stoi(get(a, "--seeds", "3"));
  const int sk_seeds = std::stoi(get(a, "--sklearn-seeds", std::to_string(seeds)));
  const bool no_f32 = a.count("--no-float32") > 0;
  const std::string dir = get(a, "--dir", std::filesystem::temp_directory_path().string());
  const std::string python = get(a, "--python", "/usr/bin/python3");
  const std::string script =
      get(a, "--script", std::string(CLOTHMIX_SOURCE_DIR) + "/bench/ica_sklearn.py");

  Rng rng(2024);
  const std::string data = get(a, "--data", "independent");
  if (data != "independent" && data != "cloth") {
    std::fprintf(stderr, "--data %s: expected independent or cloth\n", data.c_str());
    return 2;
  }
  const Eigen::MatrixXd s =
      data == "cloth" ? cloth_like_sources(k, n, rng) : independent_sources(k, n, rng);
  Eigen::MatrixXd a_true(m, k);
  for (Index j = 0; j < k; ++j)
    for (Index i = 0; i < m; ++i) a_true(i, j) = rng.normal() * 0.01;
  Eigen::MatrixXd x = a_true * s;
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) x(i, j) += 1e-4 * rng.normal();
  const std::string xpath = dir + "/ica_x.npy", x32path = dir + "/ica_x32t.npy",
                    apath = dir + "/ica_a_true.npy";
  clothmix::io::write_npy_matrix(xpath, x);
  if (!no_f32) clothmix::io::write_npy_matrix(x32path, x.transpose(), true);
  clothmix::io::write_npy_matrix(apath, a_true);
  x.resize(0, 0);
  std::printf("data: %s sources, %ld x %ld, %d sources/components, written to %s\n", data.c_str(),
              long(m), long(n), k, xpath.c_str());

  const std::string self = argv[0];
  std::string common = " --a-true " + apath + " --components " + std::to_string(k) + " --seeds " +
                       std::to_string(seeds) + " --cols " + std::to_string(n);
  if (a.count("--restarts")) common += " --restarts " + get(a, "--restarts", "1");
  auto ours = run_and_parse(self + " --child " + xpath + common + " --oracle " +
                            get(a, "--oracle-starts", "20"));
  // Plain FastICA: one run, no refinement, the same work as one sklearn fit; and 3 restarts,
  // each refined (unless --restarts was given).
  ChildOutput ours1, ours3;
  if (!a.count("--restarts")) {
    ours1 = run_and_parse(self + " --child " + xpath + common +
                          " --restarts 1 --refine 0 --screen-starts 0");
    ours3 = run_and_parse(self + " --child " + xpath + common + " --restarts 3");
  }
  ChildOutput ours32;
  if (!no_f32) ours32 = run_and_parse(self + " --child " + x32path + common + " --float32");
  auto sk = run_and_parse("OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 " + python + " " + script +
                          " " + xpath + " " + apath + " " + std::to_string(k) + " " +
                          std::to_string(sk_seeds) + " 200 1e-4");
  std::printf(
      "restarts per clothmix run: %s (runs used, at most: %s); seeds: clothmix %d, "
      "sklearn %d\n",
      a.count("--restarts") ? get(a, "--restarts", "").c_str() : "library default",
      ours.result["runs"].c_str(), seeds, sk_seeds);
  std::printf(
      "per seed (amari = Amari index of W A_true, 0 = perfect; match = worst source's "
      "|correlation| with its best estimate, 1 = perfect):\n");
  auto show_seeds = [](const char* name, ChildOutput& r) {
    for (auto& sd : r.seeds) {
      std::printf("  %-20s seed %-3s amari %s  match %s  converged %s  iterations %s", name,
                  sd["seed"].c_str(), sd["amari"].c_str(), sd["match"].c_str(),
                  sd["converged"].c_str(), sd["iterations"].c_str());
      if (sd.count("runs"))
        std::printf("  runs %s  disagree %s  unstable %s  pairs rotated %s  gain %s  cpu %s",
                    sd["runs"].c_str(), sd["disagree"].c_str(), sd["unstable"].c_str(),
                    sd["rotated"].c_str(), sd["gain"].c_str(), sd["cpu"].c_str());
      std::printf("\n");
    }
  };
  if (!ours.oracle.empty())
    std::printf(
        "separable? true unmixing as a rotation: amari %s match %s; plain FastICA from it: "
        "amari %s match %s (negentropy %s); best of %s plain starts by negentropy: amari %s "
        "match %s (negentropy %s)\n",
        ours.oracle["truth_amari"].c_str(), ours.oracle["truth_match"].c_str(),
        ours.oracle["from_truth_amari"].c_str(), ours.oracle["from_truth_match"].c_str(),
        ours.oracle["from_truth_negentropy"].c_str(), ours.oracle["best_of"].c_str(),
        ours.oracle["best_amari"].c_str(), ours.oracle["best_match"].c_str(),
        ours.oracle["best_negentropy"].c_str());
  show_seeds("clothmix default", ours);
  show_seeds("clothmix plain", ours1);
  show_seeds("clothmix 3 restarts", ours3);
  show_seeds("sklearn FastICA", sk);
  auto worst_of = [](ChildOutput& r) {
    double w = 1;
    for (auto& sd : r.seeds)
      if (!sd["match"].empty()) w = std::min(w, std::stod(sd["match"]));
    return w;
  };
  std::printf("worst match over the seeds: default %.3f", worst_of(ours));
  if (!ours1.seeds.empty()) std::printf(", plain %.3f", worst_of(ours1));
  if (!ours3.seeds.empty()) std::printf(", 3 restarts %.3f", worst_of(ours3));
  std::printf(", sklearn %.3f\n", worst_of(sk));
  auto show = [](const char* name, std::map<std::string, std::string>& r) {
    std::printf(
        "%-20s cpu mean %8s s, first %8s s  wall %8s s (mean %8s)  amari first %8s mean %8s worst "
        "%8s (seed %s)  "
        "converged %s  peak %8s MB",
        name, r["cpu_mean"].c_str(), r["cpu_first"].c_str(), r["seconds_first"].c_str(),
        r["seconds_mean"].c_str(), r["amari_first"].c_str(), r["amari_mean"].c_str(),
        r["amari_worst"].c_str(), r["worst_seed"].c_str(), r["converged_all"].c_str(),
        r["peak_mb"].c_str());
    if (r.count("route"))
      std::printf("  [whiten %s s, fastica %s s, %s, restarts disagree %s]", r["whiten"].c_str(),
                  r["fastica"].c_str(), r["route"].c_str(), r["disagree"].c_str());
    std::printf("\n");
  };
  show("clothmix default", ours.result);
  if (!ours1.result.empty()) show("clothmix plain", ours1.result);
  if (!ours3.result.empty()) show("clothmix 3 restarts", ours3.result);
  if (!no_f32) show("clothmix (float32)", ours32.result);
  show("sklearn FastICA", sk.result);
  auto num = [](std::map<std::string, std::string>& r, const char* key) {
    return r[key].empty() ? 0.0 : std::stod(r[key]);
  };
  // CPU time, mean over the seeds (each process is single-threaded; wall time in brackets).
  auto ratio = [&](const char* name, ChildOutput& r) {
    if (num(r.result, "cpu_mean") > 0 && num(sk.result, "cpu_mean") > 0)
      std::printf("  %s %.1fx (wall %.1fx)", name,
                  num(sk.result, "cpu_mean") / num(r.result, "cpu_mean"),
                  num(sk.result, "seconds_mean") / num(r.result, "seconds_mean"));
  };
  std::printf("speed-up vs sklearn, CPU time mean over the seeds:");
  ratio("default", ours);
  ratio("plain", ours1);
  ratio("3 restarts", ours3);
  ratio("float32", ours32);
  std::printf("\n");
  if (a.count("--keep")) return 0;  // leave the data files for --child runs by hand
  std::filesystem::remove(xpath);
  std::filesystem::remove(x32path);
  std::filesystem::remove(apath);
  return 0;
}
