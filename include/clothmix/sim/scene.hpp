#pragma once
// Everything one cloth simulation needs (METHOD.md §2), and the TOML scene files that describe it
// (docs/simulation.md lists every key). Parameters have physical units so that the same scene
// looks the same at 16×16 and at 64×64 vertices.
#include <optional>
#include <string>
#include <vector>

#include "clothmix/core/types.hpp"
#include "clothmix/mesh/tri_mesh.hpp"

namespace clothmix::sim {

/// A cloth material. Stiffnesses are per unit rest area (stretch, shear) or per unit length
/// (bend), so the look does not depend on the mesh resolution. Damping coefficients are times:
/// each condition's damping stiffness is k_d = damping · k (Baraff–Witkin §4.5).
struct Material {
  std::string name = "cotton";
  double density = 0.20;            ///< areal density, kg/m²
  double stretch_stiffness = 8000;  ///< membrane stiffness along u and v, N/m (E·thickness)
  double shear_stiffness = 2000;    ///< in-plane shear stiffness, N/m
  double bend_stiffness = 2e-5;    ///< bending stiffness, N·m (energy ½ k θ² · 3|e|²/(A0+A1))
  double stretch_damping = 0.002;  ///< s
  double shear_damping = 0.002;    ///< s
  double bend_damping = 0.02;      ///< s
  double strain_limit = 0.008;     ///< edges stretched beyond this are shortened after each
                                   ///< step (strain limiting); 0 = off
  double max_strain = 0.10;        ///< a step whose largest edge strain exceeds this is retried
};

/// The presets "cotton", "silk", "denim", "leather", "paper", "foil" (aluminium foil).
/// Throws InputError (key "material") for any other name.
Material material_preset(const std::string& name);
/// Names of the presets, in the order above.
std::vector<std::string> material_preset_names();

/// A time-dependent translation of a pin set: piecewise-linear keys plus an oscillation.
/// offset(t) = lerp(keys, t) + amplitude · sin(2π frequency t + phase).
struct PinPath {
  std::vector<std::pair<double, Vec3>> keys;  ///< (time s, offset m), sorted by time; may be empty
  Vec3 amplitude = Vec3::Zero();              ///< m
  double frequency = 0;                       ///< Hz
  double phase = 0;                           ///< radians
  /// The offset at time t (s).
  Vec3 offset(double t) const;
  bool is_static() const { return keys.empty() && (amplitude.isZero() || frequency == 0); }
};

/// A set of vertices held at their rest positions plus the path's offset.
struct PinSet {
  std::vector<int> vertices;  ///< vertex indices (sorted, unique)
  PinPath path;
};

enum class ColliderType { Ground, Sphere, Capsule };

/// A rigid obstacle. Ground: the plane y = height (cloth stays above). Sphere: center, radius.
/// Capsule: the segment center–end swept by radius.
struct Collider {
  ColliderType type = ColliderType::Ground;
  double height = 0;           ///< ground only, m
  Vec3 center = Vec3::Zero();  ///< sphere centre, or capsule end A, m
  Vec3 end = Vec3::Zero();     ///< capsule end B, m
  double radius = 0.5;         ///< sphere / capsule radius, m
  double friction = 0.5;       ///< Coulomb coefficient μ
  /// Signed distance of p to the surface (negative inside) and the outward unit normal.
  double distance(const Vec3& p, Vec3* normal) const;
};

/// Moves vertex i of x out of every collider it is inside (onto the surface, along the normal)
/// and removes the normal velocity in v that carried it in. Returns the deepest signed distance
/// it was found at (≤ 0; 0 when it was inside none).
double push_out_of_colliders(const std::vector<Collider>& colliders, Points& x, Points& v, Index i);

/// Wind (an aerodynamic force on each triangle from the relative air velocity, with normal
/// pressure and tangential drag) and seeded gusts. Still air (velocity 0) still gives air drag.
struct Wind {
  Vec3 velocity = Vec3::Zero();   ///< mean wind, m/s
  double air_density = 1.2;       ///< kg/m³
  double drag_normal = 1.0;       ///< C_n, normal pressure coefficient
  double drag_tangential = 0.02;  ///< C_t, skin-friction coefficient
  double gust_amplitude = 0.0;    ///< relative strength of the gusts (0 = steady)
  double gust_frequency = 0.5;    ///< typical gust frequency, Hz
  double turbulence = 0.0;        ///< cross-wind fluctuations, relative to |velocity|
  std::uint64_t seed = 1;         ///< gust seed (the scene seed unless given)
};

enum class PreconditionerType {
  /// Chosen by mesh size and by how hard the solves are (the default): multigrid from
  /// `kMultigridFromVertices` vertices; below that symmetric Gauss–Seidel, which a run of at least
  /// `kAutoMultigridFromVertices` vertices leaves for multigrid, for good, once its solves average
  /// more than `kAutoMultigridIterations` CG iterations over `kAutoMultigridWindow` solves (a stiff
  /// material, a flag in the wind). Measured: at 64×64 SGS is ~1.3× faster per frame on the
  /// cotton drop and drape; at 128×128 multigrid wins on the flag and the drop and keeps the
  /// drop's strain lower (docs/simulation.md, "Growth with resolution"); solves of more than about
  /// 100 SGS iterations (the cotton flag at 64×64, paper and foil from 24×24) are 1.2–4× cheaper
  /// with multigrid ("Multigrid when the solves are hard").
  Auto,
  BlockJacobi,         ///< 3×3 block-Jacobi (Baraff–Witkin's diagonal, per vertex; the fastest
                       ///< per frame up to 64×64 on the shipped scenes)
  IncompleteCholesky,  ///< incomplete Cholesky of the filtered system S A S + (I − S), refreshed
                       ///< every few steps (fewer iterations, costlier set-up)
  /// Complete sparse Cholesky (AMD ordering, symbolic analysis once) of S A S + (I − S), rebuilt
  /// like the incomplete one: few iterations, but the factorisation grows faster than linearly
  /// (fine up to about 32×32).
  Cholesky,
  Multigrid,  ///< smoothed-aggregation multigrid V-cycle (BlockMultigrid) of S A S + (I − S),
              ///< rebuilt like the Cholesky factor: iterations nearly constant with resolution
  SymmetricGaussSeidel,  ///< block symmetric Gauss–Seidel of S A S + (I − S) with Eisenstat's
                         ///< trick (SgsPcg): an iteration costs about a block-Jacobi one
};

/// Vertex count from which `PreconditionerType::Auto` picks multigrid.
inline constexpr Index kMultigridFromVertices = 9000;
/// Below `kMultigridFromVertices`, the vertex count from which `PreconditionerType::Auto` may turn
/// from SGS to multigrid during a run, and the rule: the mean CG iterations of the last
/// `kAutoMultigridWindow` SGS solves above `kAutoMultigridIterations` (about the cost of a
/// multigrid rebuild and its solve, in SGS iterations).
inline constexpr Index kAutoMultigridFromVertices = 500;
inline constexpr int kAutoMultigridIterations = 100;
inline constexpr int kAutoMultigridWindow = 8;

/// The preconditioner a run on a mesh of `vertices` vertices starts with: `Auto` resolved ("sgs"
/// below `kMultigridFromVertices`, multigrid from there on), any other choice unchanged (an "auto"
/// run may still turn to multigrid later, see `PreconditionerType::Auto`). Measured
/// 2026-12-18 (docs/simulation.md): "sgs" is faster at 64×64 and at 96×96 (but with a higher
/// p99 strain there), multigrid faster at 128×128 on the flag and the drop.
constexpr PreconditionerType resolve_preconditioner(PreconditionerType chosen, Index vertices) {
  if (chosen != PreconditionerType::Auto) return chosen;
  return vertices >= kMultigridFromVertices ? PreconditionerType::Multigrid
                                            : PreconditionerType::SymmetricGaussSeidel;
}

/// The CG tolerance actually used: `tolerance` when given (> 0), else 3e-3 with the symmetric
/// Gauss–Seidel preconditioner (its norm rᵀM⁻¹r weighs the smooth error more than block-Jacobi's:
/// at 1e-2 the 64×64 drop's p99 edge strain rose to 1.07 %) and 1e-2 with the others.
constexpr double resolve_cg_tolerance(double tolerance, PreconditionerType resolved) {
  if (tolerance > 0) return tolerance;
  return resolved == PreconditionerType::SymmetricGaussSeidel ? 3e-3 : 1e-2;
}

/// Numerical controls. Defaults are fine for the shipped scenes.
struct SolverSettings {
  double cg_tolerance = 0;      ///< relative residual (in the preconditioned norm) to stop at; 0 =
                                ///< automatic (`resolve_cg_tolerance`: 3e-3 with "sgs", else 1e-2)
  int cg_max_iterations = 500;  ///< a step that needs more is retried with half the step
  int max_halvings = 6;         ///< step-size floor = frame time / (steps · 2^max_halvings)
  double thickness = 0.005;     ///< collision distance kept from colliders, m
  double max_speed = 100;       ///< any vertex faster than this (m/s) counts as divergence
  PreconditionerType preconditioner = PreconditionerType::Auto;
  int refactor_interval = 8;      ///< steps between (incomplete-)Cholesky refreshes (also on h
                                  ///< change or slow CG); the multigrid is rebuilt on every step
                                  ///< (kept only while its solves take ≤ 2 iterations)
  int refactor_iterations = 0;    ///< rebuild the (incomplete) Cholesky preconditioner when a
                                  ///< solve takes more iterations (0 = automatic: 1.5 × the first
                                  ///< solve's after the last rebuild, plus 2)
  int strain_limit_sweeps = 192;  ///< Gauss–Seidel sweeps of the strain limiter per step at most
                                  ///< (it stops once no edge is more than a quarter of the limit
                                  ///< out of range)
  int strain_limit_levels = 16;   ///< coarse levels of the strain limiter: straight lines of
                                  ///< edges cut into segments of 2, 4, …, 2^levels edges, used
                                  ///< when the sweeps have not converged after 32 (0: plain
                                  ///< Gauss–Seidel sweeps only)
  /// Over-relaxation ω of the strain limiter's projections, in [1, 2): an edge out of the band is
  /// moved past the band's edge by (ω − 1) times how far out it was (at most to the band's other
  /// edge), between vertices that move with their plain weight (not pinned, held or in the pin
  /// ramp). 1: plain Gauss–Seidel projections. See docs/simulation.md, "Over-relaxed strain
  /// limiting".
  double strain_limit_relaxation = 1.9;
  double limiter_held_weight = 0.2;  ///< the strain limiter moves a contact that static friction
                                     ///< holds this step with this fraction of its inverse mass
                                     ///< (0: never, 1: like a free vertex); see docs/simulation.md
  /// The strain limiter weighs the vertices near the pins heavier: a vertex k edges from the
  /// nearest pin, 0 < k < limiter_pin_ramp, moves with k / limiter_pin_ramp of its inverse mass,
  /// so the limiter's corrections spread away from the anchor instead of being fought over next
  /// to it (the flag's corner at the pole: docs/simulation.md, "The flag's pinned corner"). 0 or
  /// 1: off.
  int limiter_pin_ramp = 4;
  /// Landing sub-steps: while the cloth lands (a vertex became a collider contact in the step)
  /// and the solve left more than `landing_over_band` of the edges beyond material.strain_limit
  /// before the strain limiter, the step is redone in halves, down to 2^landing_levels sub-steps;
  /// the next frame starts at the level the landing needed and steps back up one level once the
  /// worst landing step at it had under a third of that fraction (docs/simulation.md, "Landing
  /// sub-steps"). 0: off. The shipped drop scene sets 2 (64×64: p99 edge strain 0.80 → 0.34 %
  /// for 1.24× the CPU); the drape does not (its 16×16 sheet then no longer drapes like 32×32).
  int landing_levels = 0;
  double landing_over_band = 0.02;  ///< fraction of the edges, see landing_levels
  /// The landing sub-steps are taken only on a mesh whose median rest edge is at least this long
  /// (m; 0: any mesh). Finer sheets' quarter steps miss landing_over_band (the cotton drop: 1–2 %
  /// of the edges beyond the band at 64×64, 3 cm edges; 2–4 % at 80×80, 96×96 and 128×128), lay
  /// standing wrinkles no coarser sheet has, and cost 1.5–1.8× the CPU; `scenes/drop.toml` sets
  /// 0.028 (docs/simulation.md, "Landing sub-steps").
  double landing_min_edge = 0;
  /// Contacts found after the solve: a vertex that was no collider contact at the start of the
  /// step (neither touching nor predicted to reach the thickness at its start velocity) but that
  /// the solve carried into a collider is made a contact — its normal velocity prescribed to land
  /// it at the thickness, as a predicted contact's — and the step is solved again, once, from the
  /// first solution. Off, such a vertex was pushed out along the normal alone after the strain
  /// limiter (up to 2–3 cm at the 128×128 drop's landing), stretching its edges; see
  /// docs/simulation.md, "Late contacts".
  bool late_contacts = true;
  /// Sub-steps carried from frame to frame: after a frame that redid more than one step (for any
  /// cause but a landing, which has its own levels), the next frame starts with the sub-steps of
  /// the largest step this frame took (frame time / (steps · 2^L)), not with a whole step that
  /// would be redone again; any other frame lets the next take steps twice as long, up to its
  /// own. A single retry (an impact) is not carried. Off, every frame tried its whole step first:
  /// the 128×128 drape_self spent 44 % of its CPU in steps it redid (docs/simulation.md,
  /// "Sub-steps carried over").
  bool carry_substeps = true;
  double static_friction_speed = 1e-3;  ///< collider friction in the solve is Coulomb's μ F_n
                                        ///< above this tangential speed (m/s) and viscous below
                                        ///< it: a load under μ F_n creeps at most this fast
  bool self_collision = false;          ///< vertex–triangle proximity repulsion within the cloth
                                        ///< (self_collision.hpp), after every accepted step
  double self_thickness = 0.005;        ///< separation kept between a vertex and a non-incident
                                        ///< triangle of the same cloth, m
  double self_friction = 0.3;           ///< Coulomb coefficient between touching layers
  int self_sweeps = 8;  ///< Gauss–Seidel sweeps of the self-collision pass per step
  /// Also retry a step whose self-collision pass (and the limiter rounds after it,
  /// self_strain_rounds) left an edge above material.max_strain. On by default since the rounds:
  /// where they bound the strain it never rejects a step (drape_self cotton 64×64 and 128×128
  /// over 72 frames: the same run as without it), and where they do not it keeps the bound
  /// (paper drape_self 48×48: 9.9 % instead of 16.5 %; leather 56×56: 9.7 % instead of 17.4 %).
  /// Before the rounds it halved to the floor at 128×128. docs/simulation.md, "Self-collision".
  bool self_strain_check = true;
  /// With self_collision: a step that leaves an edge through a triangle it was not through at the
  /// start (`new_crossings`, after the pass and its limiter) is redone in halves (retry cause
  /// `crossing`), as one the pass pushed too far; at the floor it is kept. The 96×96 drape_self's
  /// hem went through itself at frame 18 and stayed so (2 % of its edges beyond 1 % strain from
  /// frame 24 on). docs/simulation.md, "Self-collision".
  bool self_crossing_check = true;
  /// With self_collision: a damped penalty spring in the implicit solve for every vertex–triangle
  /// pair closer than 2 · self_thickness (or approaching to within it in the step), before the
  /// pass (`repulsion` in self_collision.hpp; docs/simulation.md, "Self-collision").
  bool self_repulsion = true;
  /// With self_collision: while the self-collision pass corrected a pair and left an edge beyond
  /// material.max_strain, up to this many calls of the strain limiter (band 0.8 × max_strain, the
  /// vertices the pass moved weighted like held contacts, the pass's close pairs projected between
  /// its sweeps), the pass run again between two calls.
  /// 0: none (the pass alone, as before: drape_self 128×128 max 43.7 %, 2 rounds 9.2 %).
  /// docs/simulation.md, "Self-collision".
  int self_strain_rounds = 2;
  /// With self_collision: edge–edge proximity as well — pairs of edges without a common vertex
  /// whose closest points are inside both, in the repulsion (with self_repulsion) and in the pass,
  /// so crossing edges (folds at an angle, narrow strips) cannot pass through each other without a
  /// vertex coming near a triangle. false: vertex–triangle pairs only (as before).
  /// docs/simulation.md, "Self-collision".
  bool self_edge_edge = true;
  /// With self_collision: collider friction in the solve, as without self-collision, for every
  /// contact but those the self-collision pass moved in the last 24 steps (layers pressed in a
  /// pile), which keep the Coulomb clamp after the solve. false (default): the clamp for every
  /// contact, as before. On, the 128×128 drape_self's first 24 frames take 1.35 instead of 2.61
  /// steps a frame (0.45–0.59× the CPU) and the 64×64 one's 120 frames 0.83–0.87×, but 32×32 and
  /// 48×48 cost 1.13–1.16×, and the sheet, held on the sphere, comes down later and on its other
  /// side (docs/simulation.md, "Self-collision with friction in the solve").
  bool self_solve_friction = false;
};

/// Everything a run needs. Built by load_scene() or by hand.
struct Scene {
  std::string name;    ///< for reports
  std::string source;  ///< the scene file, for messages (empty when built in code)
  mesh::TriMesh mesh;  ///< initial positions V, triangles F, rest uv (metres)
  Material material;
  std::vector<PinSet> pins;
  std::vector<Collider> colliders;
  Wind wind;
  Vec3 gravity{0, -9.81, 0};  ///< m/s²
  Points initial_velocity;    ///< 3 × N, or empty for rest
  double fps = 24;
  int frames = 120;         ///< output frames including frame 0 (the initial pose)
  int steps_per_frame = 1;  ///< implicit steps per frame before any step-size reduction
  std::uint64_t seed = 1;
  SolverSettings solver;
};

/// Values that override a scene file, from the command line or the demo.
struct SceneOverrides {
  std::optional<int> frames;      ///< output frame count
  std::optional<int> resolution;  ///< grid vertices per side (grid meshes only)
  std::optional<int> steps_per_frame;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> material;  ///< a preset name
};

/// Reads a TOML scene (docs/simulation.md). Throws InputError naming the file, the key (and line
/// when known) and what was expected, for a missing, mistyped, out-of-range or unknown key; IoError
/// when the file (or its OBJ mesh, resolved relative to the scene) cannot be read.
Scene load_scene(const std::string& path, const SceneOverrides& overrides = {});

/// Parses a scene from TOML text; `source` names it in messages and relative paths resolve
/// against `base_dir`.
Scene parse_scene(const std::string& toml_text, const std::string& source,
                  const std::string& base_dir = ".", const SceneOverrides& overrides = {});

/// Checks a hand-built scene (mesh, pins in range, positive fps/frames/steps, material values);
/// throws InputError naming `scene.source`.
void validate(const Scene& scene);

}  // namespace clothmix::sim
