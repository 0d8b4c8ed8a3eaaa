// Set-up and apply cost of the CG preconditioners on a real cloth system: the flag scene's matrix
// A = M − h ∂f/∂v − h² ∂f/∂x at N×N vertices (h = 1/24 s, a seeded perturbation of the rest pose
// so that stretch terms are active), and the cost of assembling it (Assemble: the drop scene, whose
// triangles also feel air drag, as a step assembles it). Google Benchmark:
//   build/<dir>/bench/clothmix_sim_mpcg_bench --benchmark_counters_tabular=true
// MultigridRefactor is what every preconditioner refresh of the simulator costs (the pattern is
// analysed once per run); MultigridFullBuild adds the analysis (the first refresh). MultigridCycle
// and FilteredPcgMultigrid take the smoother as a second argument (see smoother_options).
// EdgeTriangleCrossings is the simulator's check for the cloth through itself after each step with
// self-collision, on a sheet folded onto itself; MinSelfDistance, the per-frame closest approach
// on the same sheet, is there for its scale.
#include <benchmark/benchmark.h>

#include <string>

#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/mpcg.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/self_collision.hpp"
#include "sim/detail/system.hpp"

namespace {

using namespace clothmix;

struct ClothMatrix {
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b;
};

sim::Scene shipped_scene(const std::string& name, int resolution) {
  sim::SceneOverrides o;
  o.resolution = resolution;
  return sim::load_scene(std::string(CLOTHMIX_SOURCE_DIR) + "/scenes/" + name + ".toml", o);
}

// The start pose with each vertex moved by a seeded 5 % of an edge, and with `moving` a seeded
// velocity of about 0.1 m/s per axis (else at rest).
void perturbed_state(const sim::detail::ClothSystem& sys, int resolution, std::uint64_t seed,
                     bool moving, Points& x, Points& v) {
  Rng rng(seed);
  x = sys.pinned_start_positions();
  v = Points::Zero(3, x.cols());
  const double edge = 2.0 / resolution;
  for (Index i = 0; i < x.cols(); ++i) {
    x.col(i) += 0.05 * edge * Vec3(rng.normal(), rng.normal(), rng.normal());
    if (moving) v.col(i) = 0.1 * Vec3(rng.normal(), rng.normal(), rng.normal());
  }
}

ClothMatrix cloth_matrix(int resolution, std::uint64_t seed = 3) {
  const sim::detail::ClothSystem sys(shipped_scene("flag", resolution));
  Points x, v;
  perturbed_state(sys, resolution, seed, false, x, v);
  ClothMatrix m;
  sys.assemble(x, v, 0.0, 1.0 / 24, m.A, m.b);
  return m;
}

void set_counters(benchmark::State& state, const Eigen::SparseMatrix<double>& A) {
  state.counters["vertices"] = static_cast<double>(A.rows() / 3);
}

// One assembly of A and b in place (stretch, shear, bend, their damping, air drag) from a
// perturbed, moving state.
void BM_Assemble(benchmark::State& state) {
  const int resolution = static_cast<int>(state.range(0));
  const sim::detail::ClothSystem sys(shipped_scene("drop", resolution));
  Points x, v;
  perturbed_state(sys, resolution, 3, true, x, v);
  Eigen::VectorXd b;
  const Eigen::SparseMatrix<double>* A = nullptr;
  for (auto _ : state) {
    A = &sys.assemble_in_place(x, v, 0.0, 1.0 / 24, b);
    benchmark::DoNotOptimize(b.data());
  }
  set_counters(state, *A);
}

void BM_MultigridFullBuild(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    sim::BlockMultigrid mg;
    mg.analyze(m.A);
    benchmark::DoNotOptimize(mg.compute(m.A));
  }
  set_counters(state, m.A);
}

void BM_MultigridRefactor(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  const auto m2 = cloth_matrix(static_cast<int>(state.range(0)), 4);  // same pattern, new values
  sim::BlockMultigrid mg;
  mg.analyze(m.A);
  bool flip = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(mg.compute(flip ? m2.A : m.A));
    flip = !flip;
  }
  set_counters(state, m.A);
  state.counters["levels"] = mg.levels();
}

// The second argument picks the smoother: 0 damped block-Jacobi, 1 Gauss–Seidel (double blocks),
// 2 Gauss–Seidel with float32 blocks (the default).
sim::MultigridOptions smoother_options(std::int64_t kind) {
  sim::MultigridOptions mo;
  mo.smoother = kind == 0 ? sim::MultigridOptions::Smoother::Jacobi
                          : sim::MultigridOptions::Smoother::GaussSeidel;
  mo.single_precision = kind == 2;
  return mo;
}

void BM_MultigridCycle(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  sim::BlockMultigrid mg(smoother_options(state.range(1)));
  mg.analyze(m.A);
  if (!mg.compute(m.A)) state.SkipWithError("multigrid set-up failed");
  Eigen::VectorXd z;
  for (auto _ : state) {
    mg.apply(m.b, z);
    benchmark::DoNotOptimize(z.data());
  }
  set_counters(state, m.A);
}

void BM_BlockJacobiBuild(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const auto pre = sim::block_jacobi(m.A);
    benchmark::DoNotOptimize(&pre);
  }
  set_counters(state, m.A);
}

// One filtered PCG solve to the simulator's tolerance (1e-2) from a zero guess.
void BM_FilteredPcgJacobi(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  int iterations = 0;
  for (auto _ : state) {
    const auto r = sim::filtered_pcg(m.A, m.b, sim::Filter{}, sim::PcgOptions{1e-2, 500});
    iterations = r.report.iterations;
    benchmark::DoNotOptimize(r.x.data());
  }
  set_counters(state, m.A);
  state.counters["cg_its"] = iterations;
}

void BM_FilteredPcgMultigrid(benchmark::State& state) {
  const auto m = cloth_matrix(static_cast<int>(state.range(0)));
  sim::BlockMultigrid mg(smoother_options(state.range(1)));
  mg.analyze(m.A);
  if (!mg.compute(m.A)) state.SkipWithError("multigrid set-up failed");
  const sim::Preconditioner pre = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    mg.apply(r, z);
  };
  int iterations = 0;
  for (auto _ : state) {
    const auto r =
        sim::filtered_pcg(m.A, m.b, sim::Filter{}, sim::PcgOptions{1e-2, 500}, nullptr, pre);
    iterations = r.report.iterations;
    benchmark::DoNotOptimize(r.x.data());
  }
  set_counters(state, m.A);
  state.counters["cg_its"] = iterations;
}

// A 2 m sheet of N×N vertices in the ground plane folded in half over the line x = 0 onto itself,
// the upper half 1 cm above the lower, every vertex moved by a seeded 5 % of an edge: two layers
// everywhere, as in a pile.
struct FoldedSheet {
  Points x;
  Triangles F;
  Eigen::Matrix2Xi E;
  explicit FoldedSheet(int resolution) {
    mesh::GridOptions g;
    g.nx = g.ny = resolution;
    g.width = g.height = 2.0;
    g.origin = Vec3(-1, 0, -1);
    const mesh::TriMesh m = mesh::make_grid(g);
    F = m.F;
    x = m.V;
    Rng rng(5);
    const double edge = 2.0 / (resolution - 1);
    for (Index i = 0; i < x.cols(); ++i) {
      if (x(0, i) > 0) {
        x(0, i) = -x(0, i);
        x(1, i) += 0.01;
      }
      x.col(i) += 0.05 * edge * Vec3(rng.normal(), rng.normal(), rng.normal());
    }
    E = mesh::build_topology(F, x.cols()).edges;
  }
};

void BM_EdgeTriangleCrossings(benchmark::State& state) {
  const FoldedSheet f(static_cast<int>(state.range(0)));
  std::size_t found = 0;
  for (auto _ : state) found = sim::edge_triangle_crossings(f.x, f.F, f.E).size();
  state.counters["vertices"] = static_cast<double>(f.x.cols());
  state.counters["crossings"] = static_cast<double>(found);
}

void BM_MinSelfDistance(benchmark::State& state) {
  const FoldedSheet f(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(sim::min_self_distance(f.x, f.F, 0.02));
  state.counters["vertices"] = static_cast<double>(f.x.cols());
}

}  // namespace

BENCHMARK(BM_EdgeTriangleCrossings)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MinSelfDistance)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Assemble)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultigridFullBuild)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultigridRefactor)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultigridCycle)
    ->ArgsProduct({{32, 64, 128}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BlockJacobiBuild)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FilteredPcgJacobi)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FilteredPcgMultigrid)
    ->ArgsProduct({{32, 64, 128}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
