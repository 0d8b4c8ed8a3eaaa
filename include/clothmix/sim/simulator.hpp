#pragma once
// The cloth simulator (METHOD.md §2): Baraff–Witkin stretch/shear/bend with condition damping,
// linearised backward Euler solved by a filtered preconditioned CG, pins and contacts as filter
// constraints, adaptive step halving. Two forms: simulate() for one shot and ClothSimulator for
// stepping by hand. Deterministic: the same scene gives the same bits (single thread).
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "clothmix/core/progress.hpp"
#include "clothmix/mesh/motion.hpp"
#include "clothmix/sim/scene.hpp"

namespace clothmix::sim {

struct SimulateOptions {
  ProgressCallback progress;  ///< called once per frame (stage "simulate"); false cancels
  bool keep_partial = false;  ///< on divergence, return the frames so far instead of throwing
};

/// Why the steps of a frame were rejected and halved: one count per failed check (the first that
/// failed, in this order), summing to FrameStats::retries.
struct RetryCauses {
  int unstable = 0;  ///< non-finite values or a vertex above solver.max_speed
  int cg = 0;        ///< CG did not converge within solver.cg_max_iterations
  int strain = 0;    ///< an edge above material.max_strain (also after the self-collision pass)
  int collider = 0;  ///< a vertex deeper than max(2 · thickness, 1 cm) inside a collider
  int self_collision = 0;  ///< the self-collision pass moved a vertex back too far
  int crossing = 0;  ///< the step left an edge through a triangle (after the self-collision pass)
  int landing = 0;   ///< a landing step left too many edges beyond the band (solver.landing_levels)

  RetryCauses& operator+=(const RetryCauses& o) {
    unstable += o.unstable;
    cg += o.cg;
    strain += o.strain;
    collider += o.collider;
    self_collision += o.self_collision;
    crossing += o.crossing;
    landing += o.landing;
    return *this;
  }
};

/// Statistics of one output frame (frame 0, the initial pose, has zero steps).
struct FrameStats {
  int steps = 0;                     ///< implicit steps taken (after any retries)
  int retries = 0;                   ///< steps rejected and retried with half the step
  RetryCauses retry_causes;          ///< why they were
  int cg_iterations = 0;             ///< summed over the frame's steps
  double max_strain = 0;             ///< largest edge strain |l − l0| / l0 at the frame's end
  double min_collider_distance = 0;  ///< smallest signed vertex distance to any collider, m
                                     ///< (+inf without colliders)
  double kinetic_energy = 0;         ///< ½ Σ m v², J
  double seconds = 0;                ///< wall time of the frame
  int self_collision_pairs = 0;      ///< pairs the self-collision pass corrected (vertex–triangle
                                     ///< and edge–edge), summed over the frame's steps (0 when
                                     ///< it is off)
  /// Smallest distance from a vertex to a non-incident triangle of the cloth at the frame's end,
  /// among pairs closer than 4 · solver.self_thickness, m (+inf when none is, or when
  /// self-collision is off).
  double min_self_distance = std::numeric_limits<double>::infinity();
  /// Edges that the frame's steps left through a triangle of the cloth, summed over its steps
  /// (`new_crossings`, with solver.self_crossing_check): only a step kept at the step-size floor
  /// (solver.max_halvings) can leave one, the check redoing every other in halves. 0 with the check
  /// off or self-collision off.
  int crossings_left = 0;
  /// Vertices made collider contacts after the first solve of a step (solver.late_contacts),
  /// summed over the frame's steps.
  int late_contacts = 0;
  /// The preconditioner in use at the frame's end is the multigrid (from the start, or since an
  /// "auto" run turned to it; `PreconditionerType::Auto`).
  bool multigrid = false;
};

struct SimResult {
  mesh::Motion motion;               ///< 3N × frames positions at scene.fps
  std::vector<FrameStats> frames;    ///< one per column of motion.X
  double seconds = 0;                ///< total wall time
  bool diverged = false;             ///< only with keep_partial: the run stopped early
  std::int64_t diverged_frame = -1;  ///< the frame that failed (with keep_partial)
  std::string divergence_cause;      ///< why (with keep_partial)
  /// solver.landing_levels as the run took them: 0 where the mesh's median rest edge was shorter
  /// than solver.landing_min_edge.
  int landing_levels = 0;
};

/// Runs the whole scene. Throws SimulationDiverged(frame, cause) when a frame cannot be computed
/// even at the smallest step (NaN, speed blow-up, CG failure, strain or contact violation) —
/// unless options.keep_partial, which returns the frames so far with `diverged` set.
/// Throws Cancelled when the progress callback returns false.
SimResult simulate(const Scene& scene, const SimulateOptions& options = {});

/// The stateful form: owns positions and velocities and advances one frame per step().
class ClothSimulator {
 public:
  explicit ClothSimulator(const Scene& scene);
  ~ClothSimulator();
  ClothSimulator(ClothSimulator&&) noexcept;
  ClothSimulator& operator=(ClothSimulator&&) noexcept;

  /// Advances one output frame (1/fps s) with scene.steps_per_frame steps, halving on failure.
  /// Throws SimulationDiverged with the index of the frame being computed.
  FrameStats step();
  /// Advances by one implicit step of `h` seconds without step-size control; returns the CG
  /// iteration count and whether the step was acceptable (for tests and experiments).
  struct StepReport {
    int cg_iterations = 0;
    bool cg_converged = false;
    bool acceptable = false;
    std::string problem;  ///< why not acceptable
  };
  StepReport step_once(double h);

  const Points& positions() const;               ///< 3 × N, m
  const Points& velocities() const;              ///< 3 × N, m/s
  double time() const;                           ///< s since the start
  int frame() const;                             ///< output frames completed (0 at the start)
  const Eigen::VectorXd& vertex_masses() const;  ///< N lumped masses, kg
  /// solver.landing_levels as this mesh takes them: 0 where its median rest edge is shorter than
  /// solver.landing_min_edge.
  int landing_levels() const;
  /// Statistics of the current state (steps/cg/seconds zero).
  FrameStats current_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the JSON sidecar of a run (parameters, per-frame statistics, timings) through
/// io::atomic_write. `cache_path` is the motion file it describes.
void write_sidecar_json(const std::string& path, const Scene& scene, const SimResult& result,
                        const std::string& cache_path = {});

/// The sidecar's JSON text (what write_sidecar_json writes).
std::string sidecar_json(const Scene& scene, const SimResult& result,
                         const std::string& cache_path = {});

}  // namespace clothmix::sim
