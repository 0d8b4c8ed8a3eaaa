// The JSON sidecar of a simulation run: parameters, per-frame statistics and timings.
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <utility>

#include "clothmix/io/atomic_write.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::sim {

namespace {

nlohmann::json vec(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
nlohmann::json finite_or_null(double d) {
  return std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr);
}

}  // namespace

std::string sidecar_json(const Scene& scene, const SimResult& result,
                         const std::string& cache_path) {
  using nlohmann::json;
  json j;
  j["generator"] = "clothmix simulate";
  j["scene"] = {{"name", scene.name},
                {"source", scene.source},
                {"vertices", scene.mesh.vertex_count()},
                {"triangles", scene.mesh.triangle_count()},
                {"fps", scene.fps},
                {"frames", scene.frames},
                {"steps_per_frame", scene.steps_per_frame},
                {"seed", scene.seed},
                {"gravity", vec(scene.gravity)}};
  if (!cache_path.empty()) j["cache"] = cache_path;
  const auto& m = scene.material;
  j["material"] = {{"name", m.name},
                   {"density_kg_m2", m.density},
                   {"stretch_stiffness_N_m", m.stretch_stiffness},
                   {"shear_stiffness_N_m", m.shear_stiffness},
                   {"bend_stiffness_N_m", m.bend_stiffness},
                   {"stretch_damping_s", m.stretch_damping},
                   {"shear_damping_s", m.shear_damping},
                   {"bend_damping_s", m.bend_damping},
                   {"strain_limit", m.strain_limit},
                   {"max_strain", m.max_strain}};
  j["pins"] = json::array();
  for (const auto& p : scene.pins)
    j["pins"].push_back({{"vertices", p.vertices.size()}, {"animated", !p.path.is_static()}});
  j["colliders"] = json::array();
  for (const auto& c : scene.colliders) {
    json cj;
    switch (c.type) {
      case ColliderType::Ground:
        cj = {{"type", "ground"}, {"height", c.height}};
        break;
      case ColliderType::Sphere:
        cj = {{"type", "sphere"}, {"center", vec(c.center)}, {"radius", c.radius}};
        break;
      case ColliderType::Capsule:
        cj = {{"type", "capsule"}, {"a", vec(c.center)}, {"b", vec(c.end)}, {"radius", c.radius}};
        break;
    }
    cj["friction"] = c.friction;
    j["colliders"].push_back(cj);
  }
  const auto& w = scene.wind;
  j["wind"] = {{"velocity", vec(w.velocity)},        {"air_density", w.air_density},
               {"drag_normal", w.drag_normal},       {"drag_tangential", w.drag_tangential},
               {"gust_amplitude", w.gust_amplitude}, {"gust_frequency", w.gust_frequency},
               {"turbulence", w.turbulence},         {"seed", w.seed}};
  const auto& s = scene.solver;
  const PreconditionerType pc = resolve_preconditioner(s.preconditioner, scene.mesh.vertex_count());
  j["solver"] = {{"integrator", "linearised backward Euler (Baraff-Witkin 1998)"},
                 {"linear_solver", pc == PreconditionerType::Multigrid
                                       ? "filtered PCG, smoothed-aggregation multigrid"
                                   : pc == PreconditionerType::Cholesky
                                       ? "filtered PCG, sparse-Cholesky preconditioner"
                                   : pc == PreconditionerType::IncompleteCholesky
                                       ? "filtered PCG, incomplete-Cholesky preconditioner"
                                   : pc == PreconditionerType::SymmetricGaussSeidel
                                       ? "filtered PCG, 3x3 block symmetric Gauss-Seidel"
                                       : "filtered PCG, 3x3 block-Jacobi"},
                 {"refactor_interval", s.refactor_interval},
                 {"cg_tolerance", resolve_cg_tolerance(s.cg_tolerance, pc)},
                 {"cg_max_iterations", s.cg_max_iterations},
                 {"max_halvings", s.max_halvings},
                 {"thickness", s.thickness},
                 {"max_speed", s.max_speed},
                 {"strain_limit_sweeps", s.strain_limit_sweeps},
                 {"strain_limit_levels", s.strain_limit_levels},
                 {"strain_limit_relaxation", s.strain_limit_relaxation},
                 {"limiter_held_weight", s.limiter_held_weight},
                 {"limiter_pin_ramp", s.limiter_pin_ramp},
                 {"static_friction_speed", s.static_friction_speed},
                 {"landing_levels", s.landing_levels},
                 {"landing_over_band", s.landing_over_band},
                 {"landing_min_edge", s.landing_min_edge},
                 {"late_contacts", s.late_contacts},
                 {"carry_substeps", s.carry_substeps},
                 {"self_collision", s.self_collision}};
  if (s.self_collision) {
    j["solver"]["self_thickness"] = s.self_thickness;
    j["solver"]["self_friction"] = s.self_friction;
    j["solver"]["self_sweeps"] = s.self_sweeps;
    j["solver"]["self_strain_check"] = s.self_strain_check;
    j["solver"]["self_crossing_check"] = s.self_crossing_check;
    j["solver"]["self_repulsion"] = s.self_repulsion;
    j["solver"]["self_edge_edge"] = s.self_edge_edge;
    j["solver"]["self_solve_friction"] = s.self_solve_friction;
  }
  // Only the causes that occurred, so a frame without retries has an empty object.
  const auto causes_json = [](const RetryCauses& c) {
    json o = json::object();
    for (const auto& [name, count] : {std::pair<const char*, long>{"unstable", c.unstable},
                                      {"cg", c.cg},
                                      {"strain", c.strain},
                                      {"collider", c.collider},
                                      {"self_collision", c.self_collision},
                                      {"crossing", c.crossing},
                                      {"landing", c.landing}})
      if (count > 0) o[name] = count;
    return o;
  };
  json frames = json::array();
  RetryCauses total_causes;
  long total_retries = 0;
  long total_steps = 0, total_cg = 0;
  long total_self_pairs = 0;
  long total_crossings = 0;
  long total_late = 0;
  double max_strain = 0, min_dist = HUGE_VAL, min_self = HUGE_VAL;
  json multigrid_from = nullptr;  // the first frame whose solves ended with the multigrid
  for (const auto& f : result.frames) {
    if (f.multigrid && multigrid_from.is_null())
      multigrid_from = static_cast<long>(&f - result.frames.data());
    json fj = {{"steps", f.steps},
               {"retries", f.retries},
               {"retry_causes", causes_json(f.retry_causes)},
               {"cg_iterations", f.cg_iterations},
               {"max_strain", f.max_strain},
               {"min_collider_distance", finite_or_null(f.min_collider_distance)},
               {"kinetic_energy", f.kinetic_energy},
               {"late_contacts", f.late_contacts},
               {"seconds", f.seconds}};
    if (s.self_collision) {
      fj["self_collision_pairs"] = f.self_collision_pairs;
      fj["min_self_distance"] = finite_or_null(f.min_self_distance);
      fj["crossings_left"] = f.crossings_left;
    }
    frames.push_back(std::move(fj));
    total_self_pairs += f.self_collision_pairs;
    total_crossings += f.crossings_left;
    total_late += f.late_contacts;
    total_retries += f.retries;
    total_causes += f.retry_causes;
    min_self = std::min(min_self, f.min_self_distance);
    total_steps += f.steps;
    total_cg += f.cg_iterations;
    max_strain = std::max(max_strain, f.max_strain);
    min_dist = std::min(min_dist, f.min_collider_distance);
  }
  const auto nf = static_cast<double>(std::max<std::size_t>(1, result.frames.size() - 1));
  j["summary"] = {{"frames_written", result.motion.X.cols()},
                  {"total_seconds", result.seconds},
                  {"seconds_per_frame", result.seconds / nf},
                  {"steps", total_steps},
                  {"retries", total_retries},
                  {"retry_causes", causes_json(total_causes)},
                  {"cg_iterations", total_cg},
                  {"max_strain", max_strain},
                  {"min_collider_distance", finite_or_null(min_dist)},
                  {"multigrid_from_frame", multigrid_from},
                  {"landing_levels", result.landing_levels},
                  {"late_contacts", total_late},
                  {"diverged", result.diverged}};
  if (s.self_collision) {
    j["summary"]["self_collision_pairs"] = total_self_pairs;
    j["summary"]["min_self_distance"] = finite_or_null(min_self);
    j["summary"]["crossings_left"] = total_crossings;
  }
  if (result.diverged)
    j["summary"]["divergence"] = {{"frame", result.diverged_frame},
                                  {"cause", result.divergence_cause}};
  j["frames"] = frames;
  return j.dump(1);
}

void write_sidecar_json(const std::string& path, const Scene& scene, const SimResult& result,
                        const std::string& cache_path) {
  const std::string text = sidecar_json(scene, result, cache_path);
  io::atomic_write(path, [&](std::ostream& out) { out << text << '\n'; });
}

}  // namespace clothmix::sim
