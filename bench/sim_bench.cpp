// Prints per-frame cost of the cloth simulator on the shipped scenes at several resolutions:
//   clothmix_sim_bench [--frames F] [--res 16,32,64] [--scenes flag,drop,drape] [--csv]
//                      [--material M] [--seed K]
//                      [--pre jacobi|sgs|ichol|cholesky|multigrid] [--refactor N]
//                      [--refactor-its N] [--tol X]
//                      [--sweeps N] [--levels N] [--relaxation W] [--held-weight W]
//                      [--pin-ramp K]
//                      [--landing-levels L] [--landing-min-edge M]
//                      [--strain-limit S]
//                      [--self-strain-check 0|1] [--self-crossing-check 0|1]
//                      [--self-strain-rounds N]
//                      [--self-edge-edge 0|1] [--self-solve-friction 0|1]
//                      [--late-contacts 0|1] [--carry-substeps 0|1] [--hash]
//                      [--allocator-defaults]
// One thread. The allocator keeps freed memory, as in the CLI (clothmix/core/memory.hpp);
// `--allocator-defaults` leaves it as the C library sets it. Columns: scene, resolution, vertices,
// ms/frame, steps/frame, CG its/frame, retries, p99 and max edge strain over the run, min collider
// distance. A scene with self-collision adds a line with the smallest frame-end self distance (mm)
// and the retries by cause, and a line with the smallest frame-end distance between two edges
// without a common vertex whose closest points are inside both (mm; computed after the timing).
// `--hash` adds a line per run with an FNV-1a hash of every frame's positions (bit-for-bit A/B of
// two builds).
#include <fmt/format.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "clothmix/core/memory.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/self_collision.hpp"
#include "clothmix/sim/simulator.hpp"

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace clothmix;
  int frames = 120;
  std::vector<std::string> res = {"16", "32", "64", "128"};
  std::vector<std::string> scenes = {"flag", "drop", "drape"};
  std::string material;
  long long seed = -1;  // scene seed override (the wind's gusts)
  bool csv = false;
  std::string pre;                  // preconditioner override: jacobi, ichol, cholesky, multigrid
  int refactor = -1;                // solver.refactor_interval override
  int refactor_its = -1;            // solver.refactor_iterations override
  double tol = 0;                   // solver.cg_tolerance override
  int sweeps = -1;                  // solver.strain_limit_sweeps override
  int levels = -1;                  // solver.strain_limit_levels override
  double relax = -1;                // solver.strain_limit_relaxation override
  double held = -1;                 // solver.limiter_held_weight override
  int pin_ramp = -1;                // solver.limiter_pin_ramp override
  int landing = -1;                 // solver.landing_levels override
  double landing_edge = -1;         // solver.landing_min_edge override (m)
  double limit = -1;                // material.strain_limit override (a fraction: 0.008 = 0.8 %)
  int self_rounds = -1;             // solver.self_strain_rounds override
  int self_check = -1;              // solver.self_strain_check override (0 / 1)
  int cross_check = -1;             // solver.self_crossing_check override (0 / 1)
  int self_ee = -1;                 // solver.self_edge_edge override (0 / 1)
  int self_sf = -1;                 // solver.self_solve_friction override (0 / 1)
  int late = -1;                    // solver.late_contacts override (0 / 1)
  int carry = -1;                   // solver.carry_substeps override (0 / 1)
  bool hash = false;                // also print a hash of the positions of every frame
  bool allocator_defaults = false;  // leave the allocator as the C library sets it
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--res" && i + 1 < argc)
      res = split(argv[++i]);
    else if (a == "--scenes" && i + 1 < argc)
      scenes = split(argv[++i]);
    else if (a == "--material" && i + 1 < argc)
      material = argv[++i];
    else if (a == "--seed" && i + 1 < argc)
      seed = std::atoll(argv[++i]);
    else if (a == "--csv")
      csv = true;
    else if (a == "--pre" && i + 1 < argc)
      pre = argv[++i];
    else if (a == "--refactor" && i + 1 < argc)
      refactor = std::atoi(argv[++i]);
    else if (a == "--refactor-its" && i + 1 < argc)
      refactor_its = std::atoi(argv[++i]);
    else if (a == "--tol" && i + 1 < argc)
      tol = std::atof(argv[++i]);
    else if (a == "--sweeps" && i + 1 < argc)
      sweeps = std::atoi(argv[++i]);
    else if (a == "--levels" && i + 1 < argc)
      levels = std::atoi(argv[++i]);
    else if (a == "--relaxation" && i + 1 < argc)
      relax = std::atof(argv[++i]);
    else if (a == "--held-weight" && i + 1 < argc)
      held = std::atof(argv[++i]);
    else if (a == "--pin-ramp" && i + 1 < argc)
      pin_ramp = std::atoi(argv[++i]);
    else if (a == "--landing-levels" && i + 1 < argc)
      landing = std::atoi(argv[++i]);
    else if (a == "--landing-min-edge" && i + 1 < argc)
      landing_edge = std::atof(argv[++i]);
    else if (a == "--strain-limit" && i + 1 < argc)
      limit = std::atof(argv[++i]);
    else if (a == "--self-strain-rounds" && i + 1 < argc)
      self_rounds = std::atoi(argv[++i]);
    else if (a == "--self-strain-check" && i + 1 < argc)
      self_check = std::atoi(argv[++i]);
    else if (a == "--self-crossing-check" && i + 1 < argc)
      cross_check = std::atoi(argv[++i]);
    else if (a == "--self-edge-edge" && i + 1 < argc)
      self_ee = std::atoi(argv[++i]);
    else if (a == "--self-solve-friction" && i + 1 < argc)
      self_sf = std::atoi(argv[++i]);
    else if (a == "--late-contacts" && i + 1 < argc)
      late = std::atoi(argv[++i]);
    else if (a == "--carry-substeps" && i + 1 < argc)
      carry = std::atoi(argv[++i]);
    else if (a == "--hash")
      hash = true;
    else if (a == "--allocator-defaults")
      allocator_defaults = true;
    else {
      fmt::print(
          stderr,
          "usage: clothmix_sim_bench [--frames F] [--res 16,32] [--scenes flag,drop] "
          "[--material M] [--seed K] [--csv] [--pre jacobi|sgs|ichol|cholesky|multigrid] "
          "[--refactor N] [--refactor-its N] [--tol X] [--sweeps N] [--levels N] [--relaxation W] "
          "[--held-weight W] [--pin-ramp K] [--landing-levels L] [--landing-min-edge M] "
          "[--strain-limit S] "
          "[--self-strain-check 0|1] [--self-crossing-check 0|1] "
          "[--self-strain-rounds N] [--self-edge-edge 0|1] [--self-solve-friction 0|1] "
          "[--late-contacts 0|1] [--carry-substeps 0|1] [--hash] [--allocator-defaults]\n");
      return 2;
    }
  }
  // As the CLI runs its simulations (clothmix::keep_freed_memory).
  if (!allocator_defaults) keep_freed_memory();
  if (csv)
    fmt::print(
        "scene,resolution,vertices,ms_per_frame,steps_per_frame,cg_per_frame,retries,"
        "strain_p99,strain_max,min_distance,cpu_ms_per_frame\n");
  else
    fmt::print("{:<6} {:>4} {:>6} {:>10} {:>7} {:>8} {:>7} {:>8} {:>8} {:>9} {:>9}\n", "scene",
               "res", "verts", "ms/frame", "steps", "CG/frame", "retries", "p99 %", "max %",
               "min dist", "cpu ms");
  for (const auto& name : scenes) {
    for (const auto& r : res) {
      sim::SceneOverrides o;
      o.frames = frames;
      o.resolution = std::atoi(r.c_str());
      if (!material.empty()) o.material = material;
      if (seed >= 0) o.seed = static_cast<std::uint64_t>(seed);
      auto scene =
          sim::load_scene(std::string(CLOTHMIX_SOURCE_DIR) + "/scenes/" + name + ".toml", o);
      if (pre == "jacobi") scene.solver.preconditioner = sim::PreconditionerType::BlockJacobi;
      if (pre == "ichol") scene.solver.preconditioner = sim::PreconditionerType::IncompleteCholesky;
      if (pre == "cholesky") scene.solver.preconditioner = sim::PreconditionerType::Cholesky;
      if (pre == "multigrid") scene.solver.preconditioner = sim::PreconditionerType::Multigrid;
      if (pre == "sgs") scene.solver.preconditioner = sim::PreconditionerType::SymmetricGaussSeidel;
      if (refactor >= 0) scene.solver.refactor_interval = refactor;
      if (refactor_its >= 0) scene.solver.refactor_iterations = refactor_its;
      if (tol > 0) scene.solver.cg_tolerance = tol;
      if (sweeps >= 0) scene.solver.strain_limit_sweeps = sweeps;
      if (levels >= 0) scene.solver.strain_limit_levels = levels;
      if (relax >= 0) scene.solver.strain_limit_relaxation = relax;
      if (held >= 0) scene.solver.limiter_held_weight = held;
      if (pin_ramp >= 0) scene.solver.limiter_pin_ramp = pin_ramp;
      if (landing >= 0) scene.solver.landing_levels = landing;
      if (landing_edge >= 0) scene.solver.landing_min_edge = landing_edge;
      if (limit >= 0) scene.material.strain_limit = limit;
      if (self_check >= 0) scene.solver.self_strain_check = self_check != 0;
      if (cross_check >= 0) scene.solver.self_crossing_check = cross_check != 0;
      if (self_rounds >= 0) scene.solver.self_strain_rounds = self_rounds;
      if (self_ee >= 0) scene.solver.self_edge_edge = self_ee != 0;
      if (self_sf >= 0) scene.solver.self_solve_friction = self_sf != 0;
      if (late >= 0) scene.solver.late_contacts = late != 0;
      if (carry >= 0) scene.solver.carry_substeps = carry != 0;
      sim::SimResult result;
      const std::clock_t cpu0 = std::clock();
      try {
        result = sim::simulate(scene);
      } catch (const std::exception& e) {
        fmt::print("{:<6} {:>4} failed: {}\n", name, r, e.what());
        continue;
      }
      double steps = 0, cg = 0, retries = 0, mind = HUGE_VAL;
      for (std::size_t f = 1; f < result.frames.size(); ++f) {
        steps += result.frames[f].steps;
        cg += result.frames[f].cg_iterations;
        retries += result.frames[f].retries;
        mind = std::min(mind, result.frames[f].min_collider_distance);
      }
      const double nf = static_cast<double>(result.frames.size() - 1);
      const auto topo = mesh::build_topology(scene.mesh.F, scene.mesh.vertex_count());
      Eigen::VectorXd l0(topo.edges.cols());
      for (Index e = 0; e < topo.edges.cols(); ++e)
        l0(e) = (scene.mesh.uv.col(topo.edges(0, e)) - scene.mesh.uv.col(topo.edges(1, e))).norm();
      const auto st = mesh::animation_strain(result.motion.X, topo.edges, l0);
      const double ms = 1000 * result.seconds / nf;
      // Process CPU time (set-up included): the fair figure when the machine is shared.
      const double cpu_ms = 1000.0 * static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC / nf;
      if (csv)
        fmt::print("{},{},{},{:.3f},{:.2f},{:.1f},{},{:.4f},{:.4f},{:.4f},{:.3f}\n", name, r,
                   scene.mesh.vertex_count(), ms, steps / nf, cg / nf, retries, 100 * st.p99,
                   100 * st.max, mind, cpu_ms);
      else
        fmt::print(
            "{:<6} {:>4} {:>6} {:>10.2f} {:>7.2f} {:>8.1f} {:>7} {:>8.3f} {:>8.3f} {:>9.4f} "
            "{:>9.2f}\n",
            name, r, scene.mesh.vertex_count(), ms, steps / nf, cg / nf, retries, 100 * st.p99,
            100 * st.max, mind, cpu_ms);
      if (scene.solver.self_collision && !csv) {  // CSV stays one row per run
        double msd = HUGE_VAL;
        sim::RetryCauses causes;
        for (std::size_t f = 1; f < result.frames.size(); ++f) {
          msd = std::min(msd, result.frames[f].min_self_distance);
          causes += result.frames[f].retry_causes;
        }
        fmt::print(
            "self {} {} min_self_distance_mm {:.3f} retries self {} crossing {} collider {} "
            "strain {} cg {} unstable {}\n",
            name, r, 1000 * msd, causes.self_collision, causes.crossing, causes.collider,
            causes.strain, causes.cg, causes.unstable);
        double mee = HUGE_VAL;
        for (Index f = 1; f < result.motion.X.cols(); ++f)
          mee = std::min(
              mee, sim::min_edge_edge_distance(Points(frame_points(result.motion.X, f)),
                                               scene.mesh.F, 4 * scene.solver.self_thickness));
        fmt::print("edge_edge {} {} min_edge_edge_distance_mm {:.3f}\n", name, r, 1000 * mee);
        // The cloth through itself: edges through a triangle, in the last frame and in any frame.
        const Eigen::Matrix2Xi edges =
            mesh::build_topology(scene.mesh.F, scene.mesh.vertex_count()).edges;
        std::size_t last = 0;
        int frames_with = 0;
        for (Index f = 1; f < result.motion.X.cols(); ++f) {
          last = sim::edge_triangle_crossings(Points(frame_points(result.motion.X, f)),
                                              scene.mesh.F, edges)
                     .size();
          if (last > 0) ++frames_with;
        }
        fmt::print("crossings {} {} last_frame {} frames_with_any {}\n", name, r, last,
                   frames_with);
      }
      if (hash) {
        std::uint64_t hv = 14695981039346656037ull;
        const auto* bytes = reinterpret_cast<const unsigned char*>(result.motion.X.data());
        for (std::size_t k = 0;
             k < sizeof(double) * static_cast<std::size_t>(result.motion.X.size()); ++k)
          hv = (hv ^ bytes[k]) * 1099511628211ull;
        fmt::print("hash {} {} {:016x}\n", name, r, hv);
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
