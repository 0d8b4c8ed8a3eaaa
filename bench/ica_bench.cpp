// clothmix FastICA against scikit-learn's on the same generated, cloth-like data (docs/ica.md).
//
//   ica_bench [--rows M] [--cols N] [--components A] [--seeds S] [--restarts R] [--float32]
//             [--dir DIR] [--python /usr/bin/python3] [--script bench/ica_sklearn.py]
//
// Generates x = A_true s + noise (A sources: smooth sines, smoothed squares, triangles, chirps
// and sparse smooth bursts; Gaussian mixing into M rows), writes it to DIR/ica_x.npy, then runs
// clothmix (this program with --child) and sklearn (the Python script) each in its own process so
// that peak memory is measured per method. Prints seconds, their ratio, the Amari index of
// W · A_true of the first seed and the worst over S seeds, and peak resident memory.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "clothmix/core/rng.hpp"
#include "clothmix/ica/fastica.hpp"
#include "clothmix/ica/metrics.hpp"
#include "clothmix/io/npy.hpp"

namespace {

using clothmix::Index;
using clothmix::Rng;
namespace ica = clothmix::ica;

constexpr double kPi = 3.14159265358979323846;

/// Smooth Gaussian noise: white noise through a moving average of `width` frames, twice.
Eigen::VectorXd smooth_noise(Index n, Index width, Rng& rng) {
  Eigen::VectorXd v(n + 2 * width);
  for (Index j = 0; j < v.size(); ++j) v(j) = rng.normal();
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(v.size());
    for (Index j = 0; j < v.size(); ++j) {
      const Index lo = std::max<Index>(0, j - width / 2);
      const Index hi = std::min<Index>(v.size() - 1, j + width / 2);
      w(j) = v.segment(lo, hi - lo + 1).mean();
    }
    v = w;
  }
  Eigen::VectorXd out = v.segment(width, n);
  out.array() -= out.mean();
  return out / std::sqrt(out.squaredNorm() / double(n));
}

/// k independent smooth sources over n frames, sub- and super-Gaussian: a slow sway (sine),
/// saturated sway (tanh of smooth noise), cubed smooth noise, exponentiated smooth noise (skewed),
/// sparse smooth bursts. Each zero-mean, unit-variance.
Eigen::MatrixXd cloth_like_sources(Index k, Index n, Rng& rng) {
  Eigen::MatrixXd s(k, n);
  for (Index i = 0; i < k; ++i) {
    const Eigen::VectorXd g = smooth_noise(n, 3 + 2 * (i % 4), rng);
    const double f = 0.5 + 2.5 * rng.uniform(), phi = 2 * kPi * rng.uniform();
    for (Index j = 0; j < n; ++j) {
      const double t = double(j) / double(n);
      double v = 0;
      switch (i % 5) {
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
        default:
          v = g(j) > 1.5 ? (g(j) - 1.5) * (g(j) - 1.5) : 0.0;
          break;
      }
      s(i, j) = v;
    }
    s.row(i).array() -= s.row(i).mean();
    s.row(i) /= std::sqrt(s.row(i).squaredNorm() / double(n));
  }
  return s;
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

/// Child: decompose DATA for seeds 1..S and print one RESULT line.
int child(const std::map<std::string, std::string>& a) {
  const Eigen::MatrixXd a_true = clothmix::io::read_npy_matrix(get(a, "--a-true", ""));
  const int k = std::stoi(get(a, "--components", "30"));
  const int seeds = std::stoi(get(a, "--seeds", "1"));
  const bool f32 = get(a, "--float32", "0") == "1";
  Eigen::MatrixXd x = clothmix::io::read_npy_matrix(get(a, "--child", ""));
  Eigen::MatrixXf xf;
  if (f32) {
    xf = x.cast<float>();
    x.resize(0, 0);
  }
  std::vector<double> times, cpus, amaris;
  bool all_converged = true, any_disagree = false;
  double whiten_s = 0, ica_s = 0;
  std::string route;
  for (int seed = 1; seed <= seeds; ++seed) {
    ica::IcaOptions o;
    o.components = k;
    o.seed = std::uint64_t(seed);
    o.restarts = std::stoi(get(a, "--restarts", "1"));
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    const ica::IcaModel m = f32 ? ica::decompose(xf, o) : ica::decompose(x, o);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpus.push_back(cpu_seconds() - c0);
    amaris.push_back(ica::amari_index(m.unmixing, a_true));
    all_converged = all_converged && m.report.converged;
    any_disagree = any_disagree || m.report.restarts_disagree;
    if (seed == 1) {
      whiten_s = m.report.seconds_whiten;
      ica_s = m.report.seconds_fastica;
      route = m.report.whitening_route;
    }
  }
  std::size_t worst = 0;
  double mean = 0;
  for (std::size_t i = 0; i < amaris.size(); ++i) {
    if (amaris[i] > amaris[worst]) worst = i;
    mean += times[i] / double(times.size());
  }
  std::printf(
      "RESULT cpu_first=%.4f seconds_first=%.4f seconds_mean=%.4f amari_first=%.5f "
      "amari_worst=%.5f "
      "worst_seed=%zu converged_all=%d peak_mb=%.1f whiten=%.4f fastica=%.4f route=%s "
      "disagree=%d\n",
      cpus[0], times[0], mean, amaris[0], amaris[worst], worst + 1, int(all_converged), peak_mb(),
      whiten_s, ica_s, route.c_str(), int(any_disagree));
  return 0;
}

std::map<std::string, std::string> run_and_parse(const std::string& cmd) {
  std::map<std::string, std::string> out;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char line[4096];
  while (std::fgets(line, sizeof line, p)) {
    std::string s(line);
    if (s.rfind("RESULT ", 0) != 0) continue;
    std::size_t pos = 7;
    while (pos < s.size()) {
      const std::size_t sp = s.find_first_of(" \n", pos);
      const std::string kv = s.substr(pos, sp - pos);
      const std::size_t eq = kv.find('=');
      if (eq != std::string::npos) out[kv.substr(0, eq)] = kv.substr(eq + 1);
      if (sp == std::string::npos) break;
      pos = sp + 1;
    }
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
  const std::string restarts = get(a, "--restarts", "1");
  const std::string dir = get(a, "--dir", std::filesystem::temp_directory_path().string());
  const std::string python = get(a, "--python", "/usr/bin/python3");
  const std::string script =
      get(a, "--script", std::string(CLOTHMIX_SOURCE_DIR) + "/bench/ica_sklearn.py");

  Rng rng(2024);
  const Eigen::MatrixXd s = cloth_like_sources(k, n, rng);
  Eigen::MatrixXd a_true(m, k);
  for (Index j = 0; j < k; ++j)
    for (Index i = 0; i < m; ++i) a_true(i, j) = rng.normal() * 0.01;
  Eigen::MatrixXd x = a_true * s;
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) x(i, j) += 1e-4 * rng.normal();
  const std::string xpath = dir + "/ica_x.npy", apath = dir + "/ica_a_true.npy";
  clothmix::io::write_npy_matrix(xpath, x);
  clothmix::io::write_npy_matrix(apath, a_true);
  x.resize(0, 0);
  std::printf("data: %ld x %ld, %d sources/components, written to %s\n", long(m), long(n), k,
              xpath.c_str());

  const std::string self = argv[0];
  const std::string common = " --a-true " + apath + " --components " + std::to_string(k) +
                             " --seeds " + std::to_string(seeds) + " --restarts " + restarts;
  auto ours = run_and_parse(self + " --child " + xpath + common);
  auto ours32 = run_and_parse(self + " --child " + xpath + common + " --float32");
  auto sk = run_and_parse("OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 " + python + " " + script +
                          " " + xpath + " " + apath + " " + std::to_string(k) + " " +
                          std::to_string(sk_seeds) + " 200 1e-4");
  auto show = [](const char* name, std::map<std::string, std::string>& r) {
    std::printf(
        "%-20s cpu %8s s  wall %8s s (mean %8s)  amari first %8s worst %8s (seed %s)  converged %s "
        " "
        "peak %8s MB",
        name, r["cpu_first"].c_str(), r["seconds_first"].c_str(), r["seconds_mean"].c_str(),
        r["amari_first"].c_str(), r["amari_worst"].c_str(), r["worst_seed"].c_str(),
        r["converged_all"].c_str(), r["peak_mb"].c_str());
    if (r.count("route"))
      std::printf("  [whiten %s s, fastica %s s, %s, restarts disagree %s]", r["whiten"].c_str(),
                  r["fastica"].c_str(), r["route"].c_str(), r["disagree"].c_str());
    std::printf("\n");
  };
  std::printf("restarts per clothmix run: %s; seeds: clothmix %d, sklearn %d\n", restarts.c_str(),
              seeds, sk_seeds);
  show("clothmix (double)", ours);
  show("clothmix (float32)", ours32);
  show("sklearn FastICA", sk);
  if (!ours["cpu_first"].empty() && !sk["cpu_first"].empty() && !ours32["cpu_first"].empty())
    std::printf(
        "speed-up vs sklearn, first seed, CPU time (wall): double %.1fx (%.1fx), float32 %.1fx "
        "(%.1fx)\n",
        std::stod(sk["cpu_first"]) / std::stod(ours["cpu_first"]),
        std::stod(sk["seconds_first"]) / std::stod(ours["seconds_first"]),
        std::stod(sk["cpu_first"]) / std::stod(ours32["cpu_first"]),
        std::stod(sk["seconds_first"]) / std::stod(ours32["seconds_first"]));
  std::filesystem::remove(xpath);
  std::filesystem::remove(apath);
  return 0;
}
