#pragma once
// Private: the assembled cloth system of one scene (rest data, sparsity pattern, constraints) and
// one linearised backward-Euler step (Baraff & Witkin 1998 §5, eq. 15):
//   (M − h ∂f/∂v − h² ∂f/∂x) Δv = h (f0 + h ∂f/∂x v0),
// written with K = −∂f/∂x (definiteness-fixed, PSD) and D = −∂f/∂v (PSD) as
//   A = M + h D + h² K,  b = h (f0 − h K v0).
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "clothmix/mesh/topology.hpp"
#include "clothmix/sim/energies.hpp"
#include "clothmix/sim/mpcg.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/self_collision.hpp"

namespace clothmix::sim::detail {

/// What made a step not acceptable (the first check that failed, in the order of the checks).
enum class StepProblem { None, Unstable, Cg, Strain, Collider, SelfCollision, Crossing, Landing };

struct StepOutcome {
  Points x, v;
  Eigen::VectorXd dv;            // the solved velocity change (3N), for warm starts
  Eigen::VectorXd normal_force;  // N: contact force (N) along the normal at the end of the step,
                                 // 0 off contact: the next step's friction budget; negative for a
                                 // contact that pulled, which the next step lets go; −∞ for a
                                 // vertex let go so and free since (not caught again by the band
                                 // above the thickness, `constraints`)
  int cg_iterations = 0;
  bool cg_converged = false;
  bool finite = true;
  bool too_fast = false;
  bool landing = false;   // a vertex became a collider contact in this step
  int late_contacts = 0;  // vertices made contacts after the first solve (solver.late_contacts)
  double over_band = 0;   // with landing and solver.landing_levels: the fraction of the edges
                          // beyond material.strain_limit before the strain limiter
  // With solver.self_solve_friction: the vertices the self-collision pass (or its limiter
  // rounds) moved in this step, 1 each (`ClothSimulator`'s resolve_self).
  std::vector<char> self_moved;
  StepProblem kind = StepProblem::None;  // the first check that failed
  std::string problem;                   // why, for messages (empty when acceptable)
  bool acceptable() const { return kind == StepProblem::None; }
};

class ClothSystem {
 public:
  explicit ClothSystem(const Scene& scene);

  const Eigen::VectorXd& mass() const { return mass_; }
  const mesh::Topology& topology() const { return topo_; }
  Index vertex_count() const { return n_; }
  /// solver.landing_levels, or 0 where the mesh's median rest edge is shorter than
  /// solver.landing_min_edge.
  int landing_levels() const { return scene_.solver.landing_levels; }
  /// Initial positions with pinned vertices at their path's offset at t = 0.
  Points pinned_start_positions() const;
  /// Air velocity at p and time t (mean wind plus seeded gusts).
  Vec3 wind_at(const Vec3& p, double t) const;

  /// Assembles A (3N × 3N, symmetric) and b (3N) at state (x, v), time t, step h.
  /// Also returns the total force f0 (3N) when `f` is given.
  void assemble(const Points& x, const Points& v, double t, double h,
                Eigen::SparseMatrix<double>& A, Eigen::VectorXd& b,
                Eigen::VectorXd* f = nullptr) const;
  /// The same A as `assemble`, in place: the system's own matrix (valid until the next assembly
  /// or step), without the copy — what a step assembles.
  const Eigen::SparseMatrix<double>& assemble_in_place(const Points& x, const Points& v, double t,
                                                       double h, Eigen::VectorXd& b) const;
  /// Filter constraints (pins, contacts) for a step from (x, v) at time t with step h.
  /// `normal_force` (N, optional): the previous step's StepOutcome::normal_force; a vertex whose
  /// contact pulled (negative) is not a contact unless it penetrates, and one let go so and free
  /// since (−∞) is one only below the thickness (or crossing it), not within the 1 % band above
  /// it that keeps a resting contact in contact. Any other contact gets the
  /// 1D normal filter S = I − nnᵀ with z landing it at the thickness (friction is a force in the
  /// solve, `step`).
  Filter constraints(const Points& x, const Points& v, double t, double h,
                     const Eigen::VectorXd* normal_force, std::vector<int>* contact_of = nullptr,
                     std::vector<Vec3>* contact_normal = nullptr) const;
  /// One step (no step-size control). `normal_force` (N, optional): the previous step's
  /// StepOutcome::normal_force, which sets the friction of the contacts that pressed and releases
  /// those that pulled.
  /// `guess` (3N, optional) warm-starts the CG.
  /// `clamped` (N, optional, self-collision runs): nonzero for the contacts that keep the Coulomb
  /// clamp after the solve instead of friction in it — with self-collision on, every contact
  /// without it (see `step`).
  StepOutcome step(const Points& x, const Points& v, double t, double h,
                   const Eigen::VectorXd* normal_force = nullptr,
                   const Eigen::VectorXd* guess = nullptr,
                   const std::vector<char>* clamped = nullptr) const;
  /// Strain limiting (Provot 1995; Bridson et al. 2002): Gauss–Seidel sweeps that shorten every
  /// edge stretched beyond (1 + limit) l0, moving vertices in inverse proportion to their mass
  /// (pinned vertices do not move); edges compressed below (1 − limit) l0 are lengthened likewise
  /// (cloth buckles rather than compresses). Stops after `sweeps` sweeps or once no edge is more
  /// than a quarter of the limit outside the band. Vertices with `held[i]` (optional, N; contacts
  /// in static friction) move with `solver.limiter_held_weight` of their inverse mass, vertices
  /// near the pins with less (`solver.limiter_pin_ramp`). With
  /// `solver.strain_limit_levels` > 0, sweeps that converge slowly are interleaved with coarse
  /// passes over segments of the mesh's straight lines (`limit_chains`); a call those passes leave
  /// unconverged and with a larger maximum strain than before the first of them is redone from
  /// there with fine sweeps only. Returns the number of edges corrected in the first sweep.
  ///
  /// `couple` (optional): further constraints projected after every fine sweep (the
  /// self-collision pairs, `ClothSimulator`'s limiter after the pass): called with x, it appends
  /// to its second argument the vertices it moved (their edges are looked at again in the next
  /// sweep) and returns whether it made a correction beyond its own slack; the sweeps then go on
  /// even when no edge was out by more than the slack.
  using CoupledProjection = std::function<bool(Points&, std::vector<int>&)>;
  int limit_strain(Points& x, double limit, int sweeps, const std::vector<char>* held = nullptr,
                   const CoupledProjection* couple = nullptr) const;

  /// How many times the (multigrid or Cholesky) preconditioner has been built (for tests).
  int preconditioner_builds() const { return preconditioner_builds_; }
  /// The preconditioner the next solve uses: the scene's choice resolved
  /// (`resolve_preconditioner`), which with "auto" may turn from SGS to multigrid during the run
  /// (`PreconditionerType::Auto`; `note_sgs_solve`).
  PreconditionerType preconditioner() const { return kind_; }

  /// |l − l0| / l0 of edge e (topology().edges) at x.
  double edge_strain(const Points& x, Index e) const;
  double max_strain(const Points& x) const;
  /// The fraction of the edges whose strain (`edge_strain`) is beyond `band`.
  double fraction_beyond(const Points& x, double band) const;
  double min_collider_distance(const Points& x) const;
  double kinetic_energy(const Points& v) const;
  /// Total potential (elastic + gravity) energy, J.
  double potential_energy(const Points& x) const;

 private:
  struct BlockRef {
    std::array<int, 3> o;  // value offsets of rows 3a.. in columns 3b + c
  };
  void assemble_into_pattern(const Points& x, const Points& v, double t, double h,
                             Eigen::VectorXd& b, Eigen::VectorXd* f,
                             Eigen::SparseMatrix<double>* A) const;
  // Adds the self-collision repulsion of the pairs near each other at (x, v) to the pattern's
  // values and b; blocks outside the pattern go, with the pattern, into `augmented`.
  void add_repulsion(const Points& x, const Points& v, double h, Eigen::VectorXd& b,
                     Eigen::SparseMatrix<double>& augmented) const;
  // The value offsets of block (a, b) when the pattern has it.
  bool find_block(int a, int b, BlockRef* out) const;
  /// Makes vertex i (velocity vi, at distance d from a collider with normal nrm) a contact of flt:
  /// the normal component of Δv prescribed to land it at solver.thickness in a step h.
  void constrain_to_contact(Filter& flt, Index i, const Vec3& vi, const Vec3& nrm, double d,
                            double h) const;
  // values += the 3×3 block of H at (r0, c0) (H: a fixed-size element matrix).
  template <typename Matrix>
  void add_block(const BlockRef& ref, const Matrix& H, int r0, int c0, double* values) const;
  /// Rows 3i..3i+2 of A dv − b (A: the assembled `pattern_`).
  Vec3 contact_impulse(int i, const Eigen::VectorXd& dv, const Eigen::VectorXd& b) const;

  Scene scene_;
  Index n_ = 0;
  mesh::Topology topo_;
  Eigen::VectorXd mass_;
  double total_mass_ = 0;  // Σ mass_, kg
  /// The CG also stops once its residual says the velocity change is within kCgRestSpeed (m/s,
  /// mass-weighted RMS) of the solution: rᵀP⁻¹r ≤ Σm · kCgRestSpeed² (`PcgOptions::absolute`).
  /// The relative test alone ran 4–5 iterations on round-off for a sheet lying still (the 128×128
  /// drop without landing sub-steps, frames 60–119: (Sb)ᵀP⁻¹(Sb) ≈ 1e-21); 1e-6 m/s moves a vertex
  /// 0.04 µm in a 1/24 s step. Moving cloth never gets near it: its Sb is 1e-3–10.
  static constexpr double kCgRestSpeed = 1e-6;
  Eigen::VectorXd rest_lengths_;
  std::vector<TriangleRest> tri_rest_;
  std::vector<EdgeRest> edge_rest_;
  std::vector<int> pinned_;  // per vertex: pin set index or −1
  Points rest_positions_;    // initial V (pin anchors)
  mutable Eigen::SparseMatrix<double> pattern_;
  std::vector<BlockRef> diag_blocks_;
  std::vector<BlockRef> tri_blocks_;   // 9 per triangle
  std::vector<BlockRef> bend_blocks_;  // 16 per interior edge
  struct GustMode {
    double amplitude, frequency, phase;
    Vec3 wave;       // spatial phase per metre (rad/m)
    Vec3 direction;  // turbulence direction
  };
  std::vector<GustMode> gusts_;

  // (Incomplete or complete) sparse-Cholesky preconditioner of the filtered matrix
  // S A S + (I − S), refreshed every `refactor_interval` steps, when h changes, or when the CG
  // slows down (the multigrid one on every step, unless its last solve took ≤ 2 iterations or its
  // matrix has hardly changed since it was built, `kMultigridReuseDrift`). With
  // the complete factor of the current step's matrix the filtered PCG converges in one iteration; a
  // factor a few steps old still needs only a handful.
  struct BlockPos {
    int i, j, p;  // block (i, j) starts at offset p within the columns of block column j
  };
  std::vector<BlockPos> all_blocks_;
  std::vector<int> row_block_start_;   // N + 1 offsets into row_block_offset_
  std::vector<int> row_block_offset_;  // per block (j, i) of column i: offset of (i, j) in column j
  /// Rebuilds the preconditioner when stale; true when it did.
  bool refresh_preconditioner(const Eigen::SparseMatrix<double>& A, const Filter& flt,
                              double h) const;
  mutable Eigen::SparseMatrix<double> tilde_;
  mutable Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>> chol_;
  mutable Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>>
      llt_;
  mutable BlockMultigrid multigrid_;
  mutable SgsPcg sgs_;
  // The preconditioner in use, and whether "auto" may still turn it from SGS to multigrid.
  mutable PreconditionerType kind_ = PreconditionerType::SymmetricGaussSeidel;
  mutable bool auto_multigrid_ = false;
  // The CG iterations of the last kAutoMultigridWindow SGS solves (a ring), their sum and count.
  mutable std::array<int, kAutoMultigridWindow> sgs_recent_{};
  mutable int sgs_recent_sum_ = 0;
  mutable int sgs_solves_ = 0;
  /// Counts an SGS solve of `iterations` for "auto"; turns to multigrid when the rule holds.
  void note_sgs_solve(int iterations) const;
  mutable int fresh_iterations_ = 0;  // iterations of the first solve after the last rebuild
  mutable bool chol_analyzed_ = false;
  mutable bool chol_valid_ = false;
  mutable double chol_h_ = 0;
  mutable int chol_age_ = 0;
  mutable int last_iterations_ = 0;
  mutable std::vector<Mat3> chol_filter_;  // the filters the multigrid was last built with
  /// How far the filtered matrix's diagonal blocks are from those the multigrid was built from:
  /// max over vertices of ‖ΔÃ_ii‖_F / ‖Ã_ii‖_F (Ã = S A S + I − S, under the same filters).
  double multigrid_drift(const Eigen::SparseMatrix<double>& A, const Filter& flt) const;
  mutable int preconditioner_builds_ = 0;
  /// The multigrid is kept for the next step (under unchanged filters and h) while a solve with
  /// it takes at most kMultigridReuseIterations CG iterations, or while no filtered diagonal
  /// block is more than kMultigridReuseDrift (relative, Frobenius) from the one it was built from
  /// and its last solve took at most kMultigridReuseMargin iterations more than the first one
  /// after the build; else it is rebuilt on every step.
  static constexpr int kMultigridReuseIterations = 2;
  static constexpr double kMultigridReuseDrift = 1e-2;
  static constexpr int kMultigridReuseMargin = 2;
  std::vector<int> vertex_edge_start_;  // N + 1 offsets into vertex_edges_
  std::vector<int> vertex_edges_;       // edges around each vertex, ascending
  /// The edges at vertex v, ascending.
  std::span<const int> edges_around(int v) const {
    const int b = vertex_edge_start_[static_cast<std::size_t>(v)];
    const int e = vertex_edge_start_[static_cast<std::size_t>(v) + 1];
    return {vertex_edges_.data() + b, static_cast<std::size_t>(e - b)};
  }
  /// The edges at a vertex as bits of the limiter's worklists: word `word` (edges 64 word to
  /// 64 word + 63), the vertex's edges in it set in `bits`; ascending words.
  struct EdgeWord {
    int word;
    std::uint64_t bits;
  };
  std::vector<int> vertex_word_start_;  // N + 1 offsets into vertex_words_
  std::vector<EdgeWord> vertex_words_;
  std::span<const EdgeWord> words_around(int v) const {
    const int b = vertex_word_start_[static_cast<std::size_t>(v)];
    const int e = vertex_word_start_[static_cast<std::size_t>(v) + 1];
    return {vertex_words_.data() + b, static_cast<std::size_t>(e - b)};
  }
  /// The other vertex of edge f, which has vertex v.
  int other_end(int f, int v) const {
    return topo_.edges(0, f) == v ? topo_.edges(1, f) : topo_.edges(0, f);
  }
  // The repulsion's last pairs: a retry (same x and v, a shorter step) filters them.
  mutable SelfProximityCache proximity_cache_;
  RestLayout rest_layout_;  // with solver.self_collision: the repulsion's neighbours (`RestLayout`)
  mutable std::vector<std::uint64_t> limiter_now_, limiter_next_;  // limiter worklists (bitsets)
  mutable std::vector<int> limiter_moved_;  // vertices the coupled projection moved in a sweep
  mutable std::vector<double> limiter_inv_mass_;  // the limiter's weights
  mutable std::vector<char> limiter_plain_;       // moves with its plain weight (relaxation)
  // Per vertex: the fraction of its inverse mass the limiter moves it with for its distance from
  // the pins (solver.limiter_pin_ramp); empty when no vertex is within the ramp.
  std::vector<double> limiter_pin_scale_;
  // The limiter's positions and worklist before its first coarse pass (see `limit_strain`).
  mutable Points limiter_snapshot_;
  mutable std::vector<std::uint64_t> limiter_snapshot_queue_;
  // The strain limiter's coarse levels: the mesh's straight lines of edges (at rest), each cut
  // into segments of 2^k edges for k = 1, 2, ...; see `limit_chains`.
  struct ChainSegment {
    int first;    // chain_verts_[first] .. chain_verts_[first + count]
    int count;    // edges spanned
    double rest;  // rest length along the chain
    int before;   // edges of the line before `first` (at most a segment's length) ...
    int after;    // ... and after the segment's end, over which its ends' moves fade out
  };
  void build_limiter_chains();
  /// One Gauss–Seidel sweep over the segments of `level`: every segment longer than
  /// (1 + limit) × its rest length is shortened to it, its end vertices moving by their inverse
  /// masses and the vertices in between by linear interpolation of the ends' moves (times their
  /// own weight against a free vertex's). Returns the number of segments corrected.
  int limit_chains(Points& x, double limit, std::size_t level,
                   std::vector<std::uint64_t>& queue) const;
  mutable std::vector<Vec3> limiter_normal_;  // per vertex: a nearby collider's normal, or 0
  std::vector<int> chain_verts_;              // vertices of the straight lines, line after line
  std::vector<double> chain_arc_;             // rest arc length from the line's first vertex
  std::vector<std::vector<ChainSegment>> chain_levels_;  // [k − 1]: segments of 2^k edges
};

}  // namespace clothmix::sim::detail
