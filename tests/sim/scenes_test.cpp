// The shipped scenes end to end (label `slow`): the drop settles above the ground, the flag keeps
// fluttering at one step per frame for cotton and silk, cotton strain stays within Blender's
// range, and the look does not depend on the resolution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include <nlohmann/json.hpp>

#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/self_collision.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::sim {
namespace {

const std::string kScenes = std::string(CLOTHMIX_SOURCE_DIR) + "/scenes/";

mesh::StrainStats strain_of(const Scene& s, const SimResult& r) {
  const auto topo = mesh::build_topology(s.mesh.F, s.mesh.vertex_count());
  Eigen::VectorXd l0(topo.edges.cols());
  for (Index e = 0; e < topo.edges.cols(); ++e)
    l0(e) = (s.mesh.uv.col(topo.edges(0, e)) - s.mesh.uv.col(topo.edges(1, e))).norm();
  return mesh::animation_strain(r.motion.X, topo.edges, l0);
}

TEST(Scenes, DropSettlesAboveTheGround) {
  const Scene s = load_scene(kScenes + "drop.toml", SceneOverrides{.frames = 96});
  const SimResult r = simulate(s);
  // Settled: held by friction at the thickness (measured 3e-20 J at frame 95).
  EXPECT_LT(r.frames.back().kinetic_energy, 1e-6);
  for (const auto& f : r.frames) EXPECT_GE(f.min_collider_distance, -1e-9);
  const auto st = strain_of(s, r);
  EXPECT_LE(st.p99, 0.01);
  EXPECT_LT(st.max, 0.10);
  // Flat on the ground at the end.
  const auto [lo, hi] = mesh::bounding_box(r.motion.X.rightCols(1));
  EXPECT_LT(hi.y(), 0.2);
}

TEST(Scenes, DropLandsInSubStepsWithinBlendersStrain) {
  // The drop scene's landing sub-steps (solver.landing_levels = 2): the landing frames are
  // stepped in halves or quarters and the strain they leave falls from the limiter's band to
  // under Blender's 0.45 % (64×64, docs/simulation.md); once the sheet lies still, one step per
  // frame again. Measured at 16×16 over 60 frames: p99 0.42 % (0.80 % without), quarter steps on
  // 4 frames and halves on 10, one step per frame from frame 26. Off (0), no landing retry.
  const Scene s = load_scene(kScenes + "drop.toml", SceneOverrides{.frames = 60});
  ASSERT_EQ(s.solver.landing_levels, 2);
  Scene off = s;
  off.solver.landing_levels = 0;
  const SimResult with = simulate(s);
  const SimResult without = simulate(off);
  EXPECT_LT(strain_of(s, with).p99, 0.005);
  EXPECT_GT(strain_of(off, without).p99, 0.006);
  int quartered = 0, landing_retries = 0;
  for (const auto& f : with.frames) {
    quartered += f.steps >= 4 ? 1 : 0;
    landing_retries += f.retry_causes.landing;
  }
  EXPECT_GE(quartered, 3);
  EXPECT_GE(landing_retries, 1);
  for (std::size_t f = 50; f < with.frames.size(); ++f) EXPECT_EQ(with.frames[f].steps, 1) << f;
  for (const auto& f : without.frames) EXPECT_EQ(f.retry_causes.landing, 0);
  EXPECT_LT(with.frames.back().kinetic_energy, 1e-4);
}

TEST(Scenes, DropLandsInWholeStepsWhereItsEdgesAreShort) {
  // solver.landing_min_edge: the landing sub-steps only on a mesh whose median rest edge is at
  // least that long. The shipped drop (0.028 m) takes them up to 72×72 (2.82 cm edges) and lands
  // whole from 73×73 on: at 80×80–128×128 the quarter steps left 2–4 % of the edges beyond the
  // band, over their 2 % threshold, and laid wrinkles the coarser sheets do not have
  // (docs/simulation.md, "Landing sub-steps").
  const auto levels = [](int res) {
    return ClothSimulator(load_scene(kScenes + "drop.toml", SceneOverrides{.resolution = res}))
        .landing_levels();
  };
  EXPECT_EQ(levels(16), 2);
  EXPECT_EQ(levels(72), 2);
  EXPECT_EQ(levels(73), 0);
  EXPECT_EQ(levels(128), 0);
  // Below the bound the run is the one without sub-steps, bit for bit; above it, the one without
  // the bound (16×16: 13.3 cm edges).
  const Scene s = load_scene(kScenes + "drop.toml", SceneOverrides{.frames = 30});
  Scene whole = s, shorter = s, plain = s, off = s;
  whole.solver.landing_min_edge = 0.2;
  shorter.solver.landing_min_edge = 0.1;
  plain.solver.landing_min_edge = 0;
  off.solver.landing_levels = 0;
  const SimResult r_whole = simulate(whole), r_off = simulate(off);
  const SimResult r_shorter = simulate(shorter), r_plain = simulate(plain);
  EXPECT_EQ(r_whole.landing_levels, 0);
  EXPECT_EQ(r_shorter.landing_levels, 2);
  EXPECT_TRUE(r_whole.motion.X == r_off.motion.X);
  EXPECT_TRUE(r_shorter.motion.X == r_plain.motion.X);
  EXPECT_FALSE(r_whole.motion.X == r_plain.motion.X);
}

TEST(Scenes, SilkDropLeavesItsQuarterStepsOnceItLies) {
  // The silk drop lands in sub-steps like the cotton one, but lying on the ground it re-lands a
  // few vertices on every step and those steps leave 0.75–0.9 % of its edges beyond the band (the
  // limiter's steady work): above the third of the threshold that lets a frame start a level up,
  // under the threshold that retries it. It stayed at quarter steps to the end (64×64: 3.7 steps
  // a frame over 120 frames). Every kLandingProbe-th frame kept at its level without a landing
  // retry now tries the level above. 32×32 over 60 frames: without the probe 4 or 5 steps a
  // frame from frame 13 to the end; with it quarter steps to frame 33 and one step a frame from
  // frame 38. (At 16×16 the sheet comes to rest without re-landing: one step from frame 31 either
  // way.)
  const Scene s = load_scene(kScenes + "drop.toml",
                             SceneOverrides{.frames = 60, .resolution = 32, .material = "silk"});
  ASSERT_EQ(s.solver.landing_levels, 2);
  const SimResult r = simulate(s);
  int quartered = 0;
  for (const auto& f : r.frames) quartered += f.steps >= 4 ? 1 : 0;
  EXPECT_GE(quartered, 3);  // it still lands in quarter steps
  for (std::size_t f = 45; f < r.frames.size(); ++f) EXPECT_EQ(r.frames[f].steps, 1) << f;
  EXPECT_LE(strain_of(s, r).p99, 0.01);
}

TEST(Scenes, AutoTurnsToMultigridWhereSgsSolvesAreHard) {
  // "auto" below kMultigridFromVertices starts with SGS and turns to multigrid for good once the
  // last kAutoMultigridWindow SGS solves averaged more than kAutoMultigridIterations: the foil
  // flag at 24×24 (about 120 SGS iterations a solve, 13 with multigrid; docs/simulation.md,
  // "Multigrid when the solves are hard"). Up to the turn it is the SGS run bit for bit. The cotton
  // drop at 24×24 (20–30 a solve) and the foil flag at 16×16 (below kAutoMultigridFromVertices)
  // never turn and are the SGS runs.
  const auto run = [](const char* scene, int res, const char* material, PreconditionerType pc) {
    Scene s = load_scene(kScenes + scene,
                         SceneOverrides{.frames = 36, .resolution = res, .material = material});
    s.solver.preconditioner = pc;
    return simulate(s);
  };
  const SimResult autom = run("flag.toml", 24, "foil", PreconditionerType::Auto);
  const SimResult sgs = run("flag.toml", 24, "foil", PreconditionerType::SymmetricGaussSeidel);
  std::size_t turn = 0;
  while (turn < autom.frames.size() && !autom.frames[turn].multigrid) ++turn;
  ASSERT_GT(turn, 0U);
  ASSERT_LT(turn, 30U);
  for (std::size_t f = turn; f < autom.frames.size(); ++f) EXPECT_TRUE(autom.frames[f].multigrid);
  for (const auto& f : sgs.frames) EXPECT_FALSE(f.multigrid);
  // The frames before the turn were computed by SGS alone.
  EXPECT_EQ(autom.motion.X.leftCols(static_cast<Index>(turn)),
            sgs.motion.X.leftCols(static_cast<Index>(turn)));
  long its_auto = 0, its_sgs = 0;
  for (std::size_t f = turn + 1; f < autom.frames.size(); ++f) {
    its_auto += autom.frames[f].cg_iterations;
    its_sgs += sgs.frames[f].cg_iterations;
  }
  EXPECT_LT(3 * its_auto, its_sgs);
  const auto json = nlohmann::json::parse(
      sidecar_json(load_scene(kScenes + "flag.toml",
                              SceneOverrides{.frames = 36, .resolution = 24, .material = "foil"}),
                   autom));
  EXPECT_EQ(json["summary"]["multigrid_from_frame"], static_cast<long>(turn));
  for (const auto& [scene, res, material] :
       {std::tuple{"drop.toml", 24, "cotton"}, std::tuple{"flag.toml", 16, "foil"}}) {
    const SimResult a = run(scene, res, material, PreconditionerType::Auto);
    const SimResult b = run(scene, res, material, PreconditionerType::SymmetricGaussSeidel);
    for (const auto& f : a.frames) EXPECT_FALSE(f.multigrid) << scene << " " << res;
    EXPECT_EQ(a.motion.X, b.motion.X) << scene << " " << res;
  }
}

TEST(Scenes, FlagKeepsFlutteringAtOneStepPerFrame) {
  for (const char* material : {"cotton", "silk"}) {
    SceneOverrides o;
    o.frames = 96;
    o.resolution = 16;
    o.material = material;
    o.steps_per_frame = 1;
    const Scene s = load_scene(kScenes + "flag.toml", o);
    const SimResult r = simulate(s);
    ASSERT_EQ(r.motion.X.cols(), 96) << material;
    EXPECT_TRUE(r.motion.X.allFinite());
    // Still moving in the last second: mean vertex speed above 5 cm/s.
    double moving = 0;
    for (Index f = 72; f < 96; ++f)
      moving += (r.motion.X.col(f) - r.motion.X.col(f - 1)).norm() /
                std::sqrt(static_cast<double>(s.mesh.vertex_count()));
    EXPECT_GT(moving / 24 * s.fps, 0.05) << material;
    // Not blown up: the cloth stays within its own size of the pole.
    const auto [lo, hi] = mesh::bounding_box(r.motion.X);
    EXPECT_LT((hi - lo).maxCoeff(), 4.0) << material;
    if (std::string(material) == "cotton") {
      const auto st = strain_of(s, r);
      EXPECT_LE(st.p99, 0.01);
      EXPECT_LT(st.max, 0.10);
    }
  }
}

TEST(Scenes, FlagWithATightStrainLimitStaysStable) {
  // Cotton limited to 0.3 % instead of its 0.8 %: the fine sweeps cannot meet that band on the
  // flag in the wind, and the limiter's coarse passes used to stretch the edges across the lines
  // they moved a little further every pass (its free edge 4 → 10 % in one pass) until the moves
  // diverged the run at frame 39. The limiter now falls back to fine sweeps when its coarse passes
  // left it worse than before them.
  SceneOverrides o;
  o.frames = 60;
  o.resolution = 32;
  o.steps_per_frame = 1;
  Scene s = load_scene(kScenes + "flag.toml", o);
  s.material.strain_limit = 0.003;
  SimResult r;
  ASSERT_NO_THROW(r = simulate(s));
  ASSERT_EQ(r.motion.X.cols(), 60);
  int retries = 0;
  for (const auto& f : r.frames) retries += f.retries;
  EXPECT_EQ(retries, 0);
  const auto st = strain_of(s, r);
  EXPECT_LT(st.max, 0.10);
  EXPECT_LT(st.p99, 0.006);
  const auto [lo, hi] = mesh::bounding_box(r.motion.X);
  EXPECT_LT((hi - lo).maxCoeff(), 4.0);
}

TEST(Scenes, DrapeStrainStaysWithinBlendersRange) {
  // The cotton drape's p99 edge strain over its first two seconds (the impact on the sphere and
  // the folding skirt) at most 1 %, the largest below 10 % (measured 0.87 % / 9.1 %; the largest
  // is at the landing on the sphere, between contacts the limiter holds; 0.81 % / 1.6 % before
  // sticking contacts). At 64×64 the same scene measured 1.04 % before the strain limiter's sweep
  // cap went from a fixed 64 to "until no edge is a quarter of the limit out, at most 128" (0.89 %
  // after; bench command in docs/simulation.md); 32×32 stays within 1 % either way, so this guards
  // the model, it does not reproduce the 64×64 figure.
  const Scene s =
      load_scene(kScenes + "drape.toml", SceneOverrides{.frames = 48, .resolution = 32});
  const SimResult r = simulate(s);
  for (const auto& f : r.frames) EXPECT_GE(f.min_collider_distance, -1e-9);
  const auto st = strain_of(s, r);
  EXPECT_LE(st.p99, 0.01);
  EXPECT_LT(st.max, 0.10);
}

// Same look across resolutions (issue 3). Before contacts held by friction the 32×32 drop kept
// sliding at about 0.9 m/s (the strain limiter's moves of contact vertices, turned into velocity,
// drove it) and settled 86 cm from the 16×16 one; now both stop where they land. With friction a
// force in the solve (2026-12-18) both lie flat (height 5 mm, the thickness) and unstretched where
// sticking contacts had kept a fold (3.7 cm) and the limiter's 0.8 % stretch. Measured (96
// frames): lower box corner 16 vs 32 1.4 cm apart, upper 5.0 cm, centroids 2.2 cm, largest edge
// strain at the end 7e-5 % / 1.6e-4 %, kinetic energy 3e-20 / 2e-19 J. The upper corner is the
// landed sheet's yaw (1.3° at 16×16, 0.1° at 32×32: a degree turns a 2 m sheet's box corner by
// 3.5 cm), so the footprint is asserted at 6 cm, the centroid at 5 cm, the height below 12 cm.
TEST(Scenes, DropLooksTheSameAt16And32) {
  std::pair<Vec3, Vec3> box[2];
  Vec3 centroid[2];
  int k = 0;
  for (int res : {16, 32}) {
    const Scene s =
        load_scene(kScenes + "drop.toml", SceneOverrides{.frames = 96, .resolution = res});
    const SimResult r = simulate(s);
    ASSERT_EQ(r.motion.X.cols(), 96) << res;
    EXPECT_LT(r.frames.back().kinetic_energy, 1e-6) << res;
    for (const auto& f : r.frames) EXPECT_GE(f.min_collider_distance, -1e-9) << res;
    box[k] = mesh::bounding_box(r.motion.X.rightCols(1));
    const Eigen::Map<const Points> last(r.motion.X.rightCols(1).data(), 3, s.mesh.vertex_count());
    centroid[k] = last.rowwise().mean();
    EXPECT_LT(box[k].second.y(), 0.12) << res;
    // Friction does not hold the landing's stretch: it relaxes where the sheet lies.
    const auto topo = mesh::build_topology(s.mesh.F, s.mesh.vertex_count());
    for (Index e = 0; e < topo.edges.cols(); ++e) {
      const int a = topo.edges(0, e), b = topo.edges(1, e);
      const double l0 = (s.mesh.uv.col(a) - s.mesh.uv.col(b)).norm();
      EXPECT_NEAR((last.col(a) - last.col(b)).norm(), l0, 1e-3 * l0) << res << " edge " << e;
    }
    ++k;
  }
  const auto ground = [](const Vec3& p) { return Eigen::Vector2d(p.x(), p.z()); };
  EXPECT_LT((ground(box[0].first) - ground(box[1].first)).norm(), 0.06);
  EXPECT_LT((ground(box[0].second) - ground(box[1].second)).norm(), 0.06);
  EXPECT_LT((ground(centroid[0]) - ground(centroid[1])).norm(), 0.05);
}

// The drape's bounding box is not comparable across resolutions: the symmetric drape is chaotic
// (moving the sheet by 2 mm at one resolution changes it by 5–20 cm; measured 16 vs 32 after
// sticking contacts: 11 cm on the upper corner), so this checks what must not depend on the folds:
// the sheet stays centred on the sphere — before sticking contacts the strain limiter slid static
// contacts and the centroid crept off the axis (4.7 / 4.4 cm at frame 72, 4.4 / 11 cm at frame
// 120), with friction in the solve ≤ 1.0 / 1.5 cm from frame 24 through 120 (1.4 mm at 16×16 after
// 10 s: no creep) — its height, and the mean radius of its hem (16 vs
// 32: 5.6 cm apart at frame 95, 4.5 cm before; a guard against a different drape, not a test of
// the creep).
TEST(Scenes, DrapeStaysCentredOnTheSphereAt16And32) {
  double hem[2], height[2];
  int k = 0;
  for (int res : {16, 32}) {
    const Scene s =
        load_scene(kScenes + "drape.toml", SceneOverrides{.frames = 96, .resolution = res});
    const SimResult r = simulate(s);
    ASSERT_EQ(r.motion.X.cols(), 96) << res;
    const Index n = s.mesh.vertex_count();
    double off_axis = 0;  // the centroid's largest distance from the sphere's axis
    for (Index f = 24; f < 96; ++f) {
      const Eigen::Map<const Points> x(r.motion.X.col(f).data(), 3, n);
      const Vec3 c = x.rowwise().mean();
      off_axis = std::max(off_axis, std::hypot(c.x(), c.z()));
      if (f == 95) height[k] = c.y();
    }
    EXPECT_LT(off_axis, 0.03) << res;
    for (const auto& f : r.frames) EXPECT_GE(f.min_collider_distance, -1e-9) << res;
    const double u0 = s.mesh.uv.row(0).minCoeff(), u1 = s.mesh.uv.row(0).maxCoeff();
    const double v0 = s.mesh.uv.row(1).minCoeff(), v1 = s.mesh.uv.row(1).maxCoeff();
    const Eigen::Map<const Points> last(r.motion.X.col(95).data(), 3, n);
    double sum = 0;
    int count = 0;
    for (Index i = 0; i < n; ++i) {
      const double u = s.mesh.uv(0, i), v = s.mesh.uv(1, i);
      if (u != u0 && u != u1 && v != v0 && v != v1) continue;
      sum += std::hypot(last(0, i), last(2, i));
      ++count;
    }
    hem[k] = sum / count;
    ++k;
  }
  EXPECT_NEAR(height[0], height[1], 0.02);
  EXPECT_NEAR(hem[0], hem[1], 0.07);
}

TEST(Scenes, DrapeSelfAt96NeitherHalvesToTheFloorNorGoesThroughItself) {
  // At 96×96 the drape_self pile's hem went through itself at frame 18 (a step's solve put six
  // edges through triangles two rows away in a tight fold, the self-collision pass took back
  // three) and stayed so: the pass keeps each vertex on the side it started the step on, so the
  // tangle was held, its vertices pushed back and forth by 11–14 mm at any step size, and every
  // step was halved to the floor (64 steps a frame, 9.2 s of CPU). Now a step that leaves an edge
  // through a triangle is redone in halves (`solver.self_crossing_check`), and a half step whose
  // push does not shrink is kept (`ClothSimulator::step`). Every frame: no edge through a
  // triangle, at most a quarter of the floor's steps, strain under the bound.
  const Scene s =
      load_scene(kScenes + "drape_self.toml", SceneOverrides{.frames = 24, .resolution = 96});
  const SimResult r = simulate(s);
  const int floor_steps = s.steps_per_frame << s.solver.max_halvings;
  const Eigen::Matrix2Xi edges = mesh::build_topology(s.mesh.F, s.mesh.vertex_count()).edges;
  for (std::size_t f = 1; f < r.frames.size(); ++f) {
    EXPECT_LE(r.frames[f].steps, floor_steps / 4) << f;
    EXPECT_LT(r.frames[f].max_strain, s.material.max_strain + 1e-9) << f;
    const Points x = frame_points(r.motion.X, static_cast<Index>(f));
    EXPECT_TRUE(edge_triangle_crossings(x, s.mesh.F, edges).empty()) << f;
  }
}

}  // namespace
}  // namespace clothmix::sim
