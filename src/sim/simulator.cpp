#include "clothmix/sim/simulator.hpp"

#include <fmt/format.h>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "clothmix/core/assert.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/energies.hpp"
#include "clothmix/sim/mpcg.hpp"
#include "clothmix/sim/self_collision.hpp"
#include "sim/detail/system.hpp"

namespace clothmix::sim {

// With solver.self_solve_friction, a contact that the self-collision pass moved keeps the
// Coulomb clamp for this many accepted steps (`Impl::self_clamp_left`).
constexpr char kSelfClampSteps = 24;

struct ClothSimulator::Impl {
  Scene scene;
  detail::ClothSystem system;
  Points x, v;
  double t = 0;
  int frame = 0;
  Eigen::VectorXd normal_force;      // contact force per vertex at the last step's end (N)
  Eigen::VectorXd accel;             // last Δv / h, warm start of the next CG
  std::optional<SelfCollider> self;  // with solver.self_collision
  Eigen::Matrix2Xi self_edges;       // the mesh's edges, with solver.self_crossing_check
  // With solver.self_solve_friction: per vertex, the accepted steps left for which it keeps the
  // Coulomb clamp (kSelfClampSteps from a step in which the self-collision pass moved it); nonzero
  // is the mask the system's step takes (`clamped`).
  std::vector<char> self_clamp_left;
  int landing_held = 0;   // frames in a row kept at landing_level without a landing retry
  int landing_level = 0;  // the next frame's steps are 1 / 2^landing_level of its own
  int carry_level = 0;    // solver.carry_substeps: the next frame's steps are at least as short
                          // as 1 / 2^carry_level of its own

  explicit Impl(const Scene& s) : scene(s), system(s) {
    x = system.pinned_start_positions();
    const Index n = x.cols();
    if (s.initial_velocity.cols() == n) {
      v = s.initial_velocity;
    } else {
      v = Points::Zero(3, n);
    }
    if (s.solver.self_collision) {
      Eigen::VectorXd inv = system.mass().cwiseInverse();
      for (const auto& p : s.pins)
        for (int vi : p.vertices) inv(vi) = 0;
      self.emplace(s.mesh.F, std::move(inv), s.solver.self_thickness, s.solver.self_friction,
                   s.solver.self_sweeps, s.solver.self_edge_edge);
      self->set_rest_layout(RestLayout::of(s.mesh));
      if (s.solver.self_crossing_check) self_edges = mesh::build_topology(s.mesh.F, n).edges;
    }
  }

  // The self-collision pass on a step from x_prev (start of the step); marks the step not
  // acceptable when a vertex had to be moved back further than max(2 · self_thickness, 1 cm) (it
  // went that far into or through the cloth: a smaller step is needed, as for colliders), or when
  // its push-outs left an edge strained beyond `material.max_strain`: the system's strain check
  // runs before the pass, and without this one the pass's corrections (7–10 mm on the same pairs
  // every step in a pile) stretched edges the limiter had brought back into the band up to 20 %
  // (64×64 drape_self) and 13 % (40×40). See docs/simulation.md, "Self-collision".
  // `may_stop`: the caller redoes a step rejected for a push-back over the bound whatever else the
  // pass finds (not at the halving floor, and not a half step the halving rule may keep for its
  // parent's push): the pass then stops after the sweep that made such a push, and the limiter
  // rounds and checks after it are skipped. The rejected step's results are discarded either way.
  SelfCollisionStats resolve_self(const Points& x_prev, detail::StepOutcome& r, double h,
                                  bool may_stop) const {
    SelfCollisionStats sc;
    if (!self || !r.finite) return sc;
    const bool keep = scene.solver.self_strain_rounds > 0 || scene.solver.self_solve_friction;
    const Points x_solved = keep ? r.x : Points();
    SelfPairs candidates;
    const double limit = std::max(2 * scene.solver.self_thickness, 0.01);
    sc =
        self->resolve(x_prev, r.x, r.v, h, scene.colliders, &candidates,
                      may_stop && r.acceptable() ? limit : std::numeric_limits<double>::infinity());
    if (!sc.stopped) {
      limit_after_self(x_prev, x_solved, r, h, sc, candidates);
      if (scene.solver.self_solve_friction) {
        r.self_moved.assign(static_cast<std::size_t>(r.x.cols()), 0);
        for (Index i = 0; i < r.x.cols(); ++i)
          r.self_moved[static_cast<std::size_t>(i)] = r.x.col(i) != x_solved.col(i) ? 1 : 0;
      }
    }
    if (sc.max_correction > limit && r.acceptable()) {
      r.problem = fmt::format("self-collision moved a vertex back {:.3g} m", sc.max_correction);
      r.kind = detail::StepProblem::SelfCollision;
    }
    if (sc.stopped) return sc;  // rejected above: the checks below would be thrown away
    if (sc.corrections > 0 && r.acceptable()) {
      if (const auto strain = strain_beyond_bound(r.x)) {
        r.problem = fmt::format("edge strain {:.1f}% above the limit {:.1f}% after self-collision",
                                100 * *strain, 100 * scene.material.max_strain);
        r.kind = detail::StepProblem::Strain;
      }
    }
    // The cloth through itself (`solver.self_crossing_check`), counted on a step rejected already
    // as well: the halving rule (`advance`) and the floor may keep it.
    if (self_edges.cols() > 0) {
      sc.crossings = static_cast<int>(new_crossings(x_prev, r.x, scene.mesh.F, self_edges).size());
      if (sc.crossings > 0 && r.acceptable()) {
        r.problem = fmt::format("{} edge(s) through the cloth after self-collision", sc.crossings);
        r.kind = detail::StepProblem::Crossing;
      }
    }
    return sc;
  }
  // The strain check after the pass (`solver.self_strain_check`): the largest edge strain
  // of `pos` when it is beyond material.max_strain, else nothing (also with the check off).
  std::optional<double> strain_beyond_bound(const Points& pos) const {
    if (!scene.solver.self_strain_check) return std::nullopt;
    const double strain = system.max_strain(pos);
    if (strain > scene.material.max_strain) return strain;
    return std::nullopt;
  }
  // Strain limiting after the self-collision pass (docs/simulation.md, "Self-collision"). The
  // system's limiter runs inside the step, before the pass, and the pass's push-outs in a tight
  // fold or a crumpled pile (vertices two or three rows apart pressed within the thickness of each
  // other) move a vertex 4–9 mm along its own edges: at 128×128 (12.5 mm edges) drape_self ended
  // frames with edges 20–63 % off their rest length. So while the pass corrected a pair and left
  // an edge beyond material.max_strain, up to `self_strain_rounds` rounds of the limiter run,
  // the pass again between two of them (on the same candidate pairs, as further sweeps), each
  // limiter call with the band 0.8 × max_strain (it stops with no edge more than a quarter of the
  // band beyond it, so within max_strain) rather than the material's 0.8 %: only the edges the
  // pass overstretched are brought back, not every push undone. The vertices the pass moved weigh
  // as held contacts (1 / limiter_held_weight their mass): their neighbours follow them. The moves
  // are position corrections, as the pass's own (no velocity: made velocity, the pull back towards
  // the other layer carried vertices into it on the next step — 2.9 instead of 2.5 steps per frame,
  // 14 steps rejected for a push over 1 cm); vertices moved into a collider are projected out.
  // Inside each limiter call the pass's close pairs are constraints as well, projected between its
  // sweeps (below), so that the call ends with both the band and the separation met.
  void limit_after_self(const Points& x_prev, const Points& x_solved, detail::StepOutcome& r,
                        double h, SelfCollisionStats& sc, SelfPairs& candidates) const {
    constexpr double kBandShare = 0.8;
    const int rounds = scene.solver.self_strain_rounds;
    if (rounds <= 0 || scene.material.strain_limit <= 0 || sc.corrections == 0) return;
    const double band = kBandShare * scene.material.max_strain;
    const Index n = r.x.cols();
    std::vector<char> pushed(static_cast<std::size_t>(n), 0);
    for (Index i = 0; i < n; ++i)
      pushed[static_cast<std::size_t>(i)] = r.x.col(i) != x_solved.col(i) ? 1 : 0;
    // The pass's pairs as constraints of the limiter: after each of its Gauss–Seidel sweeps, one
    // position-only sweep of the pass (`SelfCollider::project`: same side, same mass weighting, no
    // impulse) over the candidate pairs within kReach · thickness at the start of the call, and
    // the limiter goes on while that sweep moved a pair by more than kPairSlack · thickness. An
    // edge-only limiter pulled pushed vertices back towards the other layer (denim 48×48: 1.7 mm
    // closest approach, paper 0.009 mm), a pass after it gave the strain back.
    constexpr double kReach = 2.0;
    constexpr double kPairSlack = 0.1;
    const double thick = self->thickness();
    SelfPairs close;
    // The projection's looks carry over between the limiter's sweeps (`ProjectionMemo`): only the
    // pairs at vertices moved since their last look are looked at again, the same bits. Looking
    // at every close pair after every sweep was 35–50 % of the CPU of the 128×128 denim
    // drape_self (`perf`).
    ProjectionMemo memo;
    const detail::ClothSystem::CoupledProjection couple = [&](Points& xs, std::vector<int>& moved) {
      const SelfCollisionStats st =
          self->project(x_prev, xs, r.v, scene.colliders, close, 1, &moved, &memo);
      return st.max_correction > kPairSlack * thick;
    };
    const Triangles& F = scene.mesh.F;
    // The distance of a pair is at least the gap between the boxes of its two sides' vertices:
    // a pair whose gap is beyond the reach (with a relative margin of 1e-9 over rounding) is not
    // close, and its distance is not taken (most of the pass's candidates at 128×128).
    const double reach = kReach * thick;
    const double cut = reach * (1 + 1e-9);
    const auto gap_beyond = [&](const Vec3& lo_a, const Vec3& hi_a, const Vec3& lo_b,
                                const Vec3& hi_b) {
      return (lo_a - hi_b).cwiseMax(lo_b - hi_a).cwiseMax(0.0).norm() > cut;
    };
    for (int round = 0; round < rounds; ++round) {
      if (system.max_strain(r.x) <= scene.material.max_strain) break;
      close.clear();
      memo = ProjectionMemo{};
      for (const auto& [vi, tri] : candidates.vertex_triangle) {
        const Vec3 p = r.x.col(vi), a = r.x.col(F(0, tri)), b = r.x.col(F(1, tri)),
                   c = r.x.col(F(2, tri));
        if (gap_beyond(p, p, a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c))) continue;
        if (point_triangle_distance(p, a, b, c) < reach)
          close.vertex_triangle.emplace_back(vi, tri);
      }
      const Eigen::Matrix2Xi& E = self->edges();
      for (const auto& [e, f] : candidates.edge_edge) {
        const Vec3 a0 = r.x.col(E(0, e)), a1 = r.x.col(E(1, e)), b0 = r.x.col(E(0, f)),
                   b1 = r.x.col(E(1, f));
        if (gap_beyond(a0.cwiseMin(a1), a0.cwiseMax(a1), b0.cwiseMin(b1), b0.cwiseMax(b1)))
          continue;
        if (segment_segment_distance(a0, a1, b0, b1) < reach) close.edge_edge.emplace_back(e, f);
      }
      system.limit_strain(r.x, band, scene.solver.strain_limit_sweeps, &pushed,
                          close.empty() ? nullptr : &couple);
      // Should the two not meet within the sweeps (the last move the pairs' projection, an edge
      // left beyond the bound), the bound comes first: an edge-only call, as without the pairs.
      if (!close.empty() && system.max_strain(r.x) > scene.material.max_strain)
        system.limit_strain(r.x, band, scene.solver.strain_limit_sweeps, &pushed);
      for (Index i = 0; i < n; ++i) push_out_of_colliders(scene.colliders, r.x, r.v, i);
      if (round + 1 == rounds) break;
      const Points limited = r.x;
      const SelfCollisionStats again =
          self->resolve(x_prev, r.x, r.v, h, scene.colliders, &candidates);
      sc.corrections += again.corrections;
      sc.sweeps += again.sweeps;
      if (again.corrections == 0) break;
      for (Index i = 0; i < n; ++i)
        if (r.x.col(i) != limited.col(i)) pushed[static_cast<std::size_t>(i)] = 1;
    }
  }
  // The contacts that keep the Coulomb clamp in the next step (solver.self_solve_friction), or
  // nothing (the system's default: with self-collision, every contact).
  const std::vector<char>* clamped() {
    if (!self || !scene.solver.self_solve_friction) return nullptr;
    self_clamp_left.resize(static_cast<std::size_t>(x.cols()), 0);
    return &self_clamp_left;
  }
  // Takes the state of a step.
  void take(detail::StepOutcome& r) {
    if (!r.self_moved.empty()) {
      self_clamp_left.resize(r.self_moved.size(), 0);
      for (std::size_t i = 0; i < r.self_moved.size(); ++i)
        self_clamp_left[i] = r.self_moved[i]
                                 ? kSelfClampSteps
                                 : static_cast<char>(std::max(0, self_clamp_left[i] - 1));
    }
    x = std::move(r.x);
    v = std::move(r.v);
    normal_force = std::move(r.normal_force);
  }
};

ClothSimulator::ClothSimulator(const Scene& scene) {
  validate(scene);
  impl_ = std::make_unique<Impl>(scene);
}
ClothSimulator::~ClothSimulator() = default;
ClothSimulator::ClothSimulator(ClothSimulator&&) noexcept = default;
ClothSimulator& ClothSimulator::operator=(ClothSimulator&&) noexcept = default;

const Points& ClothSimulator::positions() const { return impl_->x; }
const Points& ClothSimulator::velocities() const { return impl_->v; }
double ClothSimulator::time() const { return impl_->t; }
int ClothSimulator::frame() const { return impl_->frame; }
const Eigen::VectorXd& ClothSimulator::vertex_masses() const { return impl_->system.mass(); }
int ClothSimulator::landing_levels() const { return impl_->system.landing_levels(); }

FrameStats ClothSimulator::current_stats() const {
  FrameStats st;
  st.max_strain = impl_->system.max_strain(impl_->x);
  st.min_collider_distance = impl_->system.min_collider_distance(impl_->x);
  st.kinetic_energy = impl_->system.kinetic_energy(impl_->v);
  st.multigrid = impl_->system.preconditioner() == PreconditionerType::Multigrid;
  if (impl_->self) {
    const double r = 4 * impl_->self->thickness();
    // Neighbours at r in the rest layout left out: at 64×64 the drape's sheet has a vertex 18 mm
    // from four triangles of its second ring, which it is at rest (`RestLayout`).
    st.min_self_distance =
        min_self_distance(impl_->x, impl_->scene.mesh.F, r, &impl_->self->rest_layout());
  }
  return st;
}

ClothSimulator::StepReport ClothSimulator::step_once(double h) {
  Impl& s = *impl_;
  auto r = s.system.step(s.x, s.v, s.t, h, &s.normal_force, nullptr, s.clamped());
  StepReport out;
  out.cg_iterations = r.cg_iterations;
  out.cg_converged = r.cg_converged;
  s.resolve_self(s.x, r, h, false);
  out.acceptable = r.acceptable();
  out.problem = r.problem;
  s.take(r);
  s.t += h;
  return out;
}

FrameStats ClothSimulator::step() {
  Impl& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  FrameStats st;
  const double frame_time = 1.0 / s.scene.fps;
  const int steps = s.scene.steps_per_frame;
  const int max_depth = s.scene.solver.max_halvings;
  const int frame_index = s.frame + 1;
  // Landing sub-steps (solver.landing_levels; docs/simulation.md, "Landing sub-steps"): at a
  // landing the linearised step turns the edges at the contact line and the swinging rest of the
  // sheet as if they moved straight, so the solve leaves 10–20 % of the 64×64 drop's edges beyond
  // the band and the limiter pulls them back only to its edge; a quarter of the step leaves about
  // a tenth as many. A landing step at a level above landing_levels with more than
  // landing_over_band of its edges beyond the band is redone in halves (a retry, cause "landing"),
  // the next frame starts at the deepest level a landing step was taken at, and a frame whose
  // landing steps all had less than a third of the threshold (about what the level above would
  // have had) lets the next one start a level up. So does the kLandingProbe-th frame in a row
  // kept at its level without a landing retry: a sheet lying on the ground re-lands a few
  // vertices on every step, and the silk drop's steps left 0.75–0.9 % of its edges beyond the
  // band for a hundred frames at rest — the limiter's steady work, not the step's — which kept
  // it at quarter steps to the end (3.7 steps a frame, 2.3× the CPU of no sub-steps). A probe
  // the level above cannot take is retried like any landing step.
  constexpr int kLandingProbe = 4;
  const int landing_levels = s.system.landing_levels();
  const double landing_over = s.scene.solver.landing_over_band;
  constexpr double kLevelUp = 3;
  bool landing_retried = false;
  bool landing_hard = false;
  int landing_depth = 0;
  // Recursive step halving: a rejected step is redone as two half steps. A half step that the
  // self-collision pass rejects again for a push-back over its bound is kept, as at the floor,
  // unless its largest push-back is under kSelfHalvingGain of the one that had the parent step
  // rejected (`parent_push`, 0 when the parent was not rejected for one): a push that the step's
  // motion caused shrinks with the step, but one from a layer pressed into a tight crease does
  // not — the repulsion springs (stiffness κ m / h²) move their pairs by the same fraction of
  // their overlap whatever h, and the pass pushes them back. The 96×96 drape_self's hem, its
  // vertices pressed into a fold, had every step from frame 19 on halved to the floor (64 steps
  // a frame, 9.2 s of CPU) with pushes of 11–14 mm at each level (docs/simulation.md,
  // "Self-collision"); that fold was the hem gone through itself at frame 18, which the crossing
  // check (`resolve_self`) now has redone. The step kept must still pass the strain check after
  // the pass, and leave no edge through the cloth.
  constexpr double kSelfHalvingGain = 0.75;
  // For solver.carry_substeps: how many steps of this frame were redone (not for a landing), and
  // the level of the largest step it took.
  int redone = 0;
  int largest_taken = max_depth;
  std::function<void(double, int, double)> advance = [&](double h, int depth, double parent_push) {
    const Points x0 = s.x, v0 = s.v;
    const double t0 = s.t;
    const Eigen::VectorXd normal_force0 = s.normal_force;
    const Eigen::VectorXd guess = s.accel.size() ? Eigen::VectorXd(s.accel * h) : Eigen::VectorXd();
    auto r = s.system.step(s.x, s.v, s.t, h, &s.normal_force, s.accel.size() ? &guess : nullptr,
                           s.clamped());
    st.cg_iterations += r.cg_iterations;
    const bool fatal = !r.finite || r.too_fast;
    // At the smallest step a converged, finite step is kept even with strain or contact slightly
    // over the limit (the check is a step-size criterion, not a failure).
    const bool floor_ok = depth >= max_depth && !fatal && r.cg_converged;
    if (r.acceptable() && r.landing && depth < std::min(landing_levels, max_depth) &&
        r.over_band > landing_over) {
      r.problem =
          fmt::format("{:.1f}% of the edges beyond the band at a landing", 100 * r.over_band);
      r.kind = detail::StepProblem::Landing;
      landing_retried = true;
    }
    // A step the system already rejects is redone whatever the pass does (its result is
    // discarded): the pass runs only on a step that can be kept.
    const SelfCollisionStats pass =
        r.acceptable() || floor_ok
            ? s.resolve_self(x0, r, h, depth < max_depth && !(parent_push > 0))
            : SelfCollisionStats{};
    const bool self_rejected = r.kind == detail::StepProblem::SelfCollision;
    const bool push_kept = self_rejected && parent_push > 0 &&
                           pass.max_correction >= kSelfHalvingGain * parent_push &&
                           !s.strain_beyond_bound(r.x) && pass.crossings == 0;
    const int self_pairs = pass.pairs;
    if (r.acceptable() || floor_ok || push_kept) {
      if (r.acceptable()) s.accel = r.dv / h;
      if (r.landing) {
        landing_depth = std::max(landing_depth, depth);
        if (kLevelUp * r.over_band >= landing_over) landing_hard = true;
      }
      st.self_collision_pairs += self_pairs;
      st.crossings_left += pass.crossings;
      st.late_contacts += r.late_contacts;
      s.take(r);
      s.t = t0 + h;
      ++st.steps;
      largest_taken = std::min(largest_taken, depth);
      return;
    }
    if (depth >= max_depth)
      throw SimulationDiverged(frame_index,
                               fmt::format("step size {:.3g} s below the floor: {}", h, r.problem));
    ++st.retries;
    if (r.kind != detail::StepProblem::Landing) ++redone;
    switch (r.kind) {
      case detail::StepProblem::Unstable:
        ++st.retry_causes.unstable;
        break;
      case detail::StepProblem::Cg:
        ++st.retry_causes.cg;
        break;
      case detail::StepProblem::Strain:
        ++st.retry_causes.strain;
        break;
      case detail::StepProblem::Collider:
        ++st.retry_causes.collider;
        break;
      case detail::StepProblem::SelfCollision:
        ++st.retry_causes.self_collision;
        break;
      case detail::StepProblem::Crossing:
        ++st.retry_causes.crossing;
        break;
      case detail::StepProblem::Landing:
        ++st.retry_causes.landing;
        break;
      case detail::StepProblem::None:
        break;
    }
    s.x = x0;
    s.v = v0;
    s.t = t0;
    s.normal_force = normal_force0;
    const double push = self_rejected ? pass.max_correction : 0.0;
    advance(0.5 * h, depth + 1, push);
    advance(0.5 * h, depth + 1, push);
  };
  // Sub-steps aim at absolute times so rounding never accumulates; s.t stays the time the last
  // accepted step evaluated pins and colliders at, so time() is the time of positions().
  const int landing_start = std::min({s.landing_level, landing_levels, max_depth});
  const int level = std::max(landing_start, std::min(s.carry_level, max_depth));
  const int sub = steps << level;
  for (int k = 0; k < sub; ++k) {
    const double t_target = (frame_index - 1) * frame_time + (k + 1) * frame_time / sub;
    advance(t_target - s.t, level, 0.0);
  }
  if (landing_retried) {
    s.landing_level = std::min(landing_levels, landing_depth);
    s.landing_held = 0;
  } else if (landing_start > 0) {
    if (!landing_hard || ++s.landing_held >= kLandingProbe) {
      s.landing_level = landing_start - 1;
      s.landing_held = 0;
    }
  }
  // Sub-steps carried over (solver.carry_substeps): a frame that redid more than one step starts
  // the next at the level of the largest step it took; any other lets the next go a level up.
  if (s.scene.solver.carry_substeps) {
    if (redone > 1)
      s.carry_level = largest_taken;
    else if (s.carry_level > 0)
      --s.carry_level;
  }
  s.frame = frame_index;
  const FrameStats cur = current_stats();
  st.max_strain = cur.max_strain;
  st.min_collider_distance = cur.min_collider_distance;
  st.kinetic_energy = cur.kinetic_energy;
  st.min_self_distance = cur.min_self_distance;
  st.multigrid = cur.multigrid;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

SimResult simulate(const Scene& scene, const SimulateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ClothSimulator sim(scene);
  SimResult res;
  res.landing_levels = sim.landing_levels();
  const Index n = sim.positions().cols();
  res.motion.mesh = scene.mesh;
  res.motion.fps = scene.fps;
  res.motion.start_frame = 0;
  res.motion.name = scene.name;
  res.motion.X.resize(3 * n, scene.frames);
  res.motion.X.col(0) = Eigen::Map<const Eigen::VectorXd>(sim.positions().data(), 3 * n);
  res.frames.push_back(sim.current_stats());
  int done = 1;
  for (int f = 1; f < scene.frames; ++f) {
    FrameStats st;
    try {
      st = sim.step();
    } catch (const SimulationDiverged& e) {
      if (!options.keep_partial) throw;
      res.diverged = true;
      res.diverged_frame = e.frame();
      res.divergence_cause = e.cause();
      break;
    }
    res.motion.X.col(f) = Eigen::Map<const Eigen::VectorXd>(sim.positions().data(), 3 * n);
    res.frames.push_back(st);
    done = f + 1;
    report_progress(options.progress,
                    ProgressEvent{"simulate", static_cast<double>(f) / (scene.frames - 1),
                                  fmt::format("frame {}/{}, {} steps, {} CG its, strain {:.2f}%", f,
                                              scene.frames - 1, st.steps, st.cg_iterations,
                                              100 * st.max_strain)});
  }
  if (done < scene.frames) res.motion.X.conservativeResize(Eigen::NoChange, done);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace clothmix::sim
