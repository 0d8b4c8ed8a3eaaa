// Re-synthesis after a slider change (α, p, range) with synth::Mixer: the decomposition is built
// once (a hand-made model of the right shape: A m × a, s a × N — its values do not change the
// cost), then each iteration changes one parameter and calls update(), which rebuilds the plans
// and adds the change of the edited columns (through the data where it is the same on every
// component, A · Δ on the rest) and the integrated tail.
//
// Reference case (METHOD.md speed goal): 65×65 flag (4225 vertices), two 600-frame motions,
// 40 components, a 200-frame edited range. Arguments: {grid side, edited range length}.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/synth/generate.hpp"
#include "clothmix/synth/mixer.hpp"

namespace {

using namespace clothmix;

constexpr Index kFrames = 600;
constexpr Index kComponents = 40;

std::shared_ptr<const synth::Decomposition> make(int side) {
  static std::map<int, std::shared_ptr<const synth::Decomposition>> made;  // bench-local reuse
  if (auto it = made.find(side); it != made.end()) return it->second;
  const mesh::TriMesh flag = mesh::make_grid({.nx = side,
                                              .ny = side,
                                              .width = 2.0,
                                              .height = 2.0,
                                              .plane = mesh::GridPlane::XY,
                                              .origin = Vec3(0, 3, 0)});
  std::vector<mesh::Motion> motions{
      synth::generate(flag, {.kind = synth::GeneratorKind::Wave, .frames = kFrames, .name = "a"}),
      synth::generate(flag, {.kind = synth::GeneratorKind::Sway, .frames = kFrames, .name = "b"})};
  const Index m = 3 * flag.vertex_count();
  Rng rng(1);
  ica::IcaModel model;
  model.mixing.resize(m, kComponents);
  for (Index i = 0; i < model.mixing.size(); ++i) model.mixing.data()[i] = 1e-3 * rng.normal();
  model.sources.resize(kComponents, 2 * kFrames);
  for (Index i = 0; i < model.sources.size(); ++i) model.sources.data()[i] = rng.normal();
  model.mean = Eigen::VectorXd::Zero(m);
  auto d = std::make_shared<const synth::Decomposition>(
      synth::make_decomposition(std::move(motions), synth::Domain::Velocity, std::move(model)));
  made[side] = d;
  return d;
}

synth::EditSpec edit(Index range, synth::SelectionMode mode) {
  synth::EditSpec e;
  e.target = 0;
  e.target_frames = {200, 200 + range};
  e.sources = {synth::EditSource{1, {100, 100 + range}, 1.0}};
  e.mode = synth::EditMode::Weighted;
  e.alpha = 0.5;
  e.selection = {.mode = mode, .p = 0.9};
  return e;
}

void run(benchmark::State& state, synth::SelectionMode mode, bool change_p,
         synth::ResidualMode residual = synth::ResidualMode::Follow) {
  const int side = static_cast<int>(state.range(0));
  const Index range = state.range(1);
  synth::Mixer mixer(make(side), synth::ReconstructMode::Residual, residual);
  mixer.set_edits({edit(range, mode)});
  mixer.update();
  int tick = 0;
  for (auto _ : state) {
    ++tick;
    if (change_p)
      mixer.set_threshold(0, tick % 2 ? 0.8 : 0.95);
    else
      mixer.set_weights(0, tick % 2 ? 0.3 : 0.7, std::nullopt, true);
    auto changed = mixer.update();
    benchmark::DoNotOptimize(changed);
    benchmark::DoNotOptimize(mixer.positions(0).data());
  }
  state.counters["vertices"] = side * side;
  state.counters["range"] = static_cast<double>(range);
  // What the last update computed: components of A in the product, data/residual columns read.
  state.counters["product_a"] = static_cast<double>(mixer.last_cost().product_components);
  state.counters["reads"] = static_cast<double>(mixer.last_cost().column_reads);
}

void BM_MixerAlpha(benchmark::State& s) { run(s, synth::SelectionMode::All, false); }
// The same α change with the residual scaled or kept instead of following the weights (the cost
// of ResidualMode::Follow, side by side).
void BM_MixerAlphaResidualScaled(benchmark::State& s) {
  run(s, synth::SelectionMode::All, false, synth::ResidualMode::Scaled);
}
void BM_MixerAlphaResidualKept(benchmark::State& s) {
  run(s, synth::SelectionMode::All, false, synth::ResidualMode::Kept);
}
void BM_MixerThresholdPerFrame(benchmark::State& s) {
  run(s, synth::SelectionMode::PerFrame, true);
}
void BM_MixerThresholdPerInterval(benchmark::State& s) {
  run(s, synth::SelectionMode::PerInterval, true);
}

/// The one-shot synthesize (reconstructs the whole target motion) for comparison.
void BM_SynthesizeOneShot(benchmark::State& state) {
  const auto d = make(static_cast<int>(state.range(0)));
  const std::vector<synth::EditSpec> edits{edit(state.range(1), synth::SelectionMode::All)};
  for (auto _ : state) {
    auto r = synth::synthesize(*d, edits);
    benchmark::DoNotOptimize(r.motions.data());
  }
  state.counters["vertices"] = static_cast<double>(state.range(0) * state.range(0));
  state.counters["range"] = static_cast<double>(state.range(1));
}

}  // namespace

// Scaling with the edited range at 65×65, then with the vertex count at a 200-frame range.
BENCHMARK(BM_MixerAlpha)
    ->Args({65, 50})
    ->Args({65, 100})
    ->Args({65, 200})
    ->Args({65, 400})
    ->Args({17, 200})
    ->Args({33, 200})
    ->Args({49, 200})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MixerAlphaResidualScaled)
    ->Args({65, 200})
    ->Args({65, 400})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MixerAlphaResidualKept)
    ->Args({65, 200})
    ->Args({65, 400})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MixerThresholdPerFrame)
    ->Args({65, 200})
    ->Args({65, 400})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MixerThresholdPerInterval)
    ->Args({65, 200})
    ->Args({65, 400})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthesizeOneShot)->Args({65, 200})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
