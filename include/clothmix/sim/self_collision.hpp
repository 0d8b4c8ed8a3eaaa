#pragma once
// Self-collision of a cloth mesh (docs/simulation.md, "Self-collision"): proximity repulsion
// between a vertex and the triangles not incident to it, after each implicit step, in the manner
// of Bridson, Fedkiw & Anderson 2002 ("Robust treatment of collisions, contact and friction for
// cloth animation", §7.2): candidates from a spatial hash of the swept triangles, the side of
// each vertex taken from the start of the step, position correction back to `thickness` on that
// side, an inelastic impulse on the approaching relative normal velocity and Coulomb friction on
// the relative tangential velocity. Edge–edge pairs (two edges without a common vertex whose
// closest points are inside both) get the same treatment, so edges crossing each other cannot
// pass through without a vertex coming near a triangle. Deterministic: fixed pair order,
// Gauss–Seidel sweeps.
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "clothmix/core/types.hpp"
#include "clothmix/mesh/tri_mesh.hpp"
#include "clothmix/sim/energies.hpp"
#include "clothmix/sim/scene.hpp"

namespace clothmix::sim {

/// Closest point on the triangle (a, b, c) to p (Ericson, "Real-Time Collision Detection" §5.1.5).
/// Returns the distance and, when `bary` is given, the barycentric coordinates (sum 1, each ≥ 0)
/// of the closest point.
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               Vec3* bary = nullptr);

/// Closest points of the segments p0–p1 and q0–q1 (Ericson, "Real-Time Collision Detection"
/// §5.1.9): p0 + s (p1 − p0) and q0 + t (q1 − q0), s, t in [0, 1]. Parallel (or degenerate)
/// segments take s at an end (0) and the t closest to it, clamped, then s again: a closest pair all
/// the same. Returns the distance; s and t when given.
double segment_segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                                double* s = nullptr, double* t = nullptr);

/// Whether the closest points of two segments (as `segment_segment_distance` gives them) are
/// inside both (0 < s, t < 1): an edge–edge contact. With s or t at an end the closest point is a
/// vertex, which the vertex–triangle pairs of the triangles at the other edge already cover.
inline bool interior_edge_contact(double s, double t) { return s > 0 && s < 1 && t > 0 && t < 1; }

/// The cloth's rest layout, which tells a contact from a neighbour: a vertex and a triangle, or two
/// edges, of one connected piece that are closer than a radius to each other at rest are held at
/// that distance by the cloth between them, so at that radius they are neighbours, not a contact.
/// On a fine mesh a vertex's second ring comes inside the self-collision's radii: on the 1.6 m
/// sheet at 128×128 (edges 12.6 mm) a vertex is 8.9 mm from four triangles that do not contain
/// it, inside the repulsion's 2 · self_thickness = 1 cm, and at 64×64 18 mm from them, inside the
/// frames' 4 · self_thickness statistic (docs/simulation.md, "Self-collision").
class RestLayout {
 public:
  /// No layout: every pair is a contact.
  RestLayout() = default;
  /// rest: 3 × N rest positions (the mesh's (u, v) in metres at z = 0 when it has them, its
  /// initial pose otherwise); F: 3 × T triangles over them (the pieces: vertices joined by
  /// triangles).
  RestLayout(Points rest, const Triangles& F);
  /// The rest layout of a mesh: its (u, v) when it has them, else its vertices V.
  static RestLayout of(const mesh::TriMesh& mesh);
  bool empty() const { return rest_.cols() == 0; }
  /// Vertex i and the triangle (k0, k1, k2) are of one piece and closer than `radius` at rest.
  bool vertex_triangle_near(int i, int k0, int k1, int k2, double radius) const;
  /// Vertex i and the triangle (k0, k1, k2) are of one piece and the pass (`SelfCollider`) would
  /// correct them at rest with this thickness: the vertex closer than it to the triangle, or
  /// within it of the triangle's plane in its face region (the triangle grown a thickness beyond
  /// each edge, whose corners reach further: on a grid of 4 mm squares, 13 mm for a 5 mm
  /// thickness).
  bool vertex_triangle_touching(int i, int k0, int k1, int k2, double thickness) const;
  /// The edges a0–a1 and b0–b1 are of one piece and closer than `radius` at rest.
  bool edges_near(int a0, int a1, int b0, int b1, double radius) const;

  /// Which test a list of vertex–triangle neighbours holds: `near`, the repulsion's and the
  /// statistic's (`vertex_triangle_near`); `touching`, the pass's (`vertex_triangle_touching`).
  enum class Test { near, touching };
  /// Pairs that are neighbours at rest, per element k (a vertex, or an edge) the others
  /// ids[start[k] .. start[k + 1]), ascending.
  struct Neighbours {
    std::vector<int> start, ids;
  };
  /// Every pair of a vertex and a triangle of F (3 × T, not incident to it) for which `test`
  /// holds at rest with `radius` (the thickness for `touching`), per vertex. The searches leave
  /// these pairs out in their broad phase, before the narrow phase reads them: on the 1.6 m sheet
  /// at 256×256 a vertex has about 23 such triangles within the repulsion's 1 cm. Found with a
  /// spatial hash of the rest positions the first time they are asked for, then kept (shared by
  /// the copies of this layout; thread-safe). nullptr for an empty layout, or when F names a
  /// vertex the layout does not have.
  std::shared_ptr<const Neighbours> vertex_triangle_neighbours(Test test, double radius,
                                                               const Triangles& F) const;
  /// Every pair of edges of E (2 × K, no common vertex) closer than `radius` at rest
  /// (`edges_near`), per edge the edges after it; as `vertex_triangle_neighbours` otherwise.
  std::shared_ptr<const Neighbours> edge_neighbours(double radius, const Eigen::Matrix2Xi& E) const;

 private:
  struct Memo;
  Points rest_;
  std::vector<int> piece_;      // per vertex: its connected piece
  std::shared_ptr<Memo> memo_;  // the neighbour lists found so far
};

/// Smallest distance from any vertex of x (3 × N) to a triangle of F (3 × T) that does not contain
/// it, over the pairs closer than `radius` (m) that are no neighbours at that radius in `rest`
/// (when given); +inf when no pair is that close. O(N + T) with a spatial hash.
double min_self_distance(const Points& x, const Triangles& F, double radius,
                         const RestLayout* rest = nullptr);

/// Smallest distance between two edges of F (3 × T) without a common vertex whose closest points
/// are inside both (`interior_edge_contact`), over the pairs closer than `radius` (m); +inf when no
/// pair is that close. O(E) with a spatial hash.
double min_edge_edge_distance(const Points& x, const Triangles& F, double radius);

/// An edge (column of a 2 × E edge list) that passes through a triangle (column of F) sharing
/// no vertex with it: the cloth goes through itself there.
struct EdgeTriangleCrossing {
  int edge = 0;
  int triangle = 0;
};

/// Whether the segment p0–p1 passes through the triangle (a, b, c): its ends strictly on opposite
/// sides of the triangle's plane, and the point where it meets the plane inside the triangle or on
/// its boundary (signed volumes, no division). Degenerate triangles and segments in the plane do
/// not cross.
bool segment_through_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                              const Vec3& c);

/// The edge–triangle crossings of the mesh at x (edge ascending, then triangle), the edge list
/// `edges` (2 × E) over the vertices of F: a spatial hash of the triangles' boxes, cells about
/// three quarters of a mean edge, O(E + T) for a cloth sheet.
std::vector<EdgeTriangleCrossing> edge_triangle_crossings(const Points& x, const Triangles& F,
                                                          const Eigen::Matrix2Xi& edges);

/// The crossings at x1 that were not crossings at x0 (same order): what a step from x0 to x1 put
/// through the cloth. A crossing the step started with is not counted (an imported pose that
/// intersects itself does not make every step fail).
std::vector<EdgeTriangleCrossing> new_crossings(const Points& x0, const Points& x1,
                                                const Triangles& F, const Eigen::Matrix2Xi& edges);

/// A vertex and a non-incident triangle near each other at the start of a step (repulsion in the
/// implicit solve, docs/simulation.md "Self-collision").
struct ProximityPair {
  int vertex = 0;
  int triangle = 0;
  Vec3 bary = Vec3::Zero();  ///< barycentric coordinates of the triangle's closest point
};

/// The vertex–triangle pairs (vertex ascending, then triangle) closer than `radius` at x, or
/// approaching so that they would come within it during a step h at velocities v: the same
/// spatial hash and candidates as the self-collision pass, over the boxes from x to x + h v.
/// Pairs at distance zero (no normal) are left out.
/// With `rest`, pairs that are neighbours at `radius` in the rest layout are left out.
std::vector<ProximityPair> proximity_pairs(const Points& x, const Points& v, double h,
                                           const Triangles& F, double radius,
                                           const RestLayout* rest = nullptr);

/// Two edges without a common vertex near each other at the start of a step, their closest points
/// inside both (repulsion in the implicit solve, docs/simulation.md "Self-collision").
struct EdgeProximityPair {
  int edge_a = 0;  ///< column of the 2 × E edge list, edge_a < edge_b
  int edge_b = 0;
  double s = 0;  ///< closest point of edge a: (1 − s) a0 + s a1
  double t = 0;  ///< closest point of edge b: (1 − t) b0 + t b1
};

/// The edge–edge pairs (edge_a ascending, then edge_b) of the 2 × E edge list closer than `radius`
/// at x, or approaching so that they would come within it during a step h at velocities v, with
/// their closest points inside both edges: the same spatial hash as `proximity_pairs`, over the
/// edges' boxes from x to x + h v. Pairs at distance zero (no normal) are left out.
std::vector<EdgeProximityPair> edge_proximity_pairs(const Points& x, const Points& v, double h,
                                                    const Eigen::Matrix2Xi& edges, double radius,
                                                    const RestLayout* rest = nullptr);

/// Both kinds of pair at once, as `proximity_pairs` and (with a non-empty edge list E)
/// `edge_proximity_pairs` give them, from one set-up: x + h v and the hash's cells are computed
/// once (the solve's repulsion takes both on every step).
struct SelfProximity {
  std::vector<ProximityPair> vertex_triangle;
  std::vector<EdgeProximityPair> edge_edge;
};
SelfProximity self_proximity(const Points& x, const Points& v, double h, const Triangles& F,
                             const Eigen::Matrix2Xi& E, double radius,
                             const RestLayout* rest = nullptr);

/// `self_proximity` with a memory of its last answer. The retry of a rejected step starts from the
/// same positions and velocities with half the step, and the pairs for a step h' ≤ h are those
/// for h that still pass the definition with h' (the swept boxes over x → x + h' v lie inside
/// those over x → x + h v, and a pair approaching to within the radius in h' does so in h): asked
/// at the same x, v (bit for bit), F, E and radius with a step no longer than the one it holds, it
/// tests the pairs it holds again with the new step instead of searching; otherwise it searches
/// and holds that answer. The same pairs in the same order as `self_proximity` either way. F and
/// E (and `rest`) are recognised by their storage: they must not change in place between calls.
class SelfProximityCache {
 public:
  const SelfProximity& find(const Points& x, const Points& v, double h, const Triangles& F,
                            const Eigen::Matrix2Xi& E, double radius,
                            const RestLayout* rest = nullptr);
  /// Calls answered from the held pairs (for tests and counters).
  int reused() const { return reused_; }

 private:
  Points x_, v_;
  double h_ = -1;
  double radius_ = 0;
  const int* f_ = nullptr;
  const int* e_ = nullptr;
  const RestLayout* rest_ = nullptr;
  Index fcols_ = -1, ecols_ = -1;
  SelfProximity held_, out_;
  int reused_ = 0;
};

/// A damped penalty spring between a vertex p and the closest point q = Σ β_a x_a of a triangle,
/// pushing them apart to `radius` along n = (p − q) / |p − q|: with w = (1, −β0, −β1, −β2) and
/// the distance d, energy ½ k (radius − d)², force k (radius − d) w ⊗ n, and a dashpot
/// −c (n · Σ w_a v_a) w ⊗ n on the approaching relative normal velocity only. The returned
/// `stiffness` is the positive-definite part of −∂f/∂x, k (w wᵀ) ⊗ (n nᵀ) (the curvature term
/// k (radius − d) ∇²d is left out), `damping` that of −∂f/∂v, c (w wᵀ) ⊗ (n nᵀ) or 0. Beyond the
/// radius there is no force; a pair approaching there keeps the stiffness (the linearised solve
/// then resists the step's own motion into the band) and no dashpot.
struct Repulsion {
  double energy = 0;
  Vec12 force = Vec12::Zero();      ///< on p, a, b, c
  Mat12 stiffness = Mat12::Zero();  ///< PSD
  Mat12 damping = Mat12::Zero();    ///< PSD
};
/// x, v: p, a, b, c stacked (12). The closest point and n come from x.
Repulsion repulsion(const Vec12& x, const Vec12& v, double radius, double k, double c);

/// The same damped penalty spring between two edges a0–a1 and b0–b1 (x, v: a0, a1, b0, b1
/// stacked): the closest points pa = (1 − s) a0 + s a1 and pb = (1 − t) b0 + t b1
/// (`segment_segment_distance`), n = (pa − pb) / |pa − pb|, w = (1 − s, s, −(1 − t), −t); energy,
/// force, stiffness k (w wᵀ) ⊗ (n nᵀ) and dashpot as in `repulsion` (∇d = w ⊗ n is exact while
/// the closest points are inside both edges; the curvature term is left out). Nothing (all zero)
/// when the closest points are not inside both edges (`interior_edge_contact`: a vertex contact,
/// the vertex–triangle pairs' part) or coincide.
Repulsion edge_repulsion(const Vec12& x, const Vec12& v, double radius, double k, double c);

/// Candidate pairs of one self-collision pass: (vertex, triangle) pairs, vertex ascending then
/// triangle, and (edge, edge) pairs of the collider's edge list without a common vertex, first
/// edge ascending then the second (first < second).
struct SelfPairs {
  std::vector<std::pair<int, int>> vertex_triangle;
  std::vector<std::pair<int, int>> edge_edge;
  /// Set by `SelfCollider::resolve` when its sweeps ended with nothing left to correct: the end
  /// positions, at which no pair is corrected. A further `resolve` over these pairs (same x0)
  /// looks first only at the pairs with a vertex no longer there (a pair's correction depends only
  /// on its vertices' start and current positions). Empty otherwise.
  Points clean;
  bool empty() const { return vertex_triangle.empty() && edge_edge.empty(); }
  void clear() {
    vertex_triangle.clear();
    edge_edge.clear();
    clean.resize(3, 0);
  }
};

/// Counters of one resolve() call.
struct SelfCollisionStats {
  int pairs = 0;        ///< distinct pairs corrected (vertex–triangle and edge–edge)
  int edge_pairs = 0;   ///< of which edge–edge
  int corrections = 0;  ///< corrections applied over all sweeps
  int sweeps = 0;       ///< Gauss–Seidel sweeps run (the last found nothing to correct, unless
                        ///< the sweep limit was reached)
  double max_correction = 0;  ///< largest single position correction, m
  bool stopped = false;  ///< the sweeps stopped after the one in which a correction went beyond
                         ///< `resolve`'s stop_above (the step is to be redone: not converged)
  int crossings = 0;     ///< edges left through a triangle that were not at the start of the step
                         ///< (`new_crossings`): set by the simulator's check after the pass and
                         ///< its limiter, not by the SelfCollider's calls
};

/// The look state of `SelfCollider::project` carried from one call to the next on the same pairs
/// and start positions (a default-constructed memo: every pair is looked at on the first call).
struct ProjectionMemo {
  std::vector<int> vertices;                 ///< the pairs' vertices, ascending, once each
  Points at;                                 ///< their positions at the end of the last call
  std::vector<std::int64_t> moved_at;        ///< per vertex: the look count of its last move
  std::vector<std::int64_t> looked_at;       ///< per vertex–triangle pair: its last look
  std::vector<std::int64_t> looked_at_edge;  ///< per edge–edge pair: its last look
  std::int64_t stamp = 0;
};

/// The self-collision pass of one mesh. Holds the triangle list, the incident-triangle exclusion
/// and the inverse masses (0 for pinned vertices).
class SelfCollider {
 public:
  /// F: 3 × T triangles over `inverse_mass.size()` vertices; inverse masses in 1/kg (0 = pinned,
  /// never moved). thickness (m) is the separation kept between a vertex and a non-incident
  /// triangle, friction the Coulomb coefficient between layers, sweeps the maximum number of
  /// Gauss–Seidel sweeps per call. With `edge_edge`, pairs of edges without a common vertex whose
  /// closest points are inside both are kept `thickness` apart as well (their mesh edges from F).
  SelfCollider(const Triangles& F, Eigen::VectorXd inverse_mass, double thickness, double friction,
               int sweeps, bool edge_edge = true);
  /// Pairs that the pass would correct in the rest pose of `rest` (`RestLayout`:
  /// `vertex_triangle_touching`, `edges_near` at the thickness) are neighbours, never corrected.
  void set_rest_layout(RestLayout rest) { rest_ = std::move(rest); }
  const RestLayout& rest_layout() const { return rest_; }

  /// Resolves the step from x0 (3 × N, start of the step, assumed separated) to x1 with end
  /// velocities v1 (both 3 × N, modified in place), step h (s). A vertex whose projection falls
  /// inside a non-incident triangle and that ends closer than `thickness` to it on the side it
  /// started on — or on the other side, having crossed it during the step — is moved back to
  /// `thickness` on its starting side (mass-weighted between the vertex and the triangle's
  /// vertices by the barycentric weights), its approaching relative normal velocity is removed
  /// (inelastic) and its relative tangential velocity reduced by friction. Vertices pushed into a
  /// collider are projected back out of it.
  ///
  /// Edge–edge pairs (with `edge_edge`): two edges without a common vertex whose closest points
  /// are inside both and that end closer than `thickness` along their common normal, on the side
  /// they started on when they crossed during the step (the crossing inside both edges) or on
  /// the current side otherwise, are moved back to `thickness` the same way, the weights those of
  /// the closest points (1 − s, s, −(1 − t), −t), with the same impulse and friction.
  ///
  /// `candidates` (optional): when empty, filled with the candidate pairs of this call (boxes
  /// over x0 and x1 overlapping, and also in the frame of the step's mean displacement, where a
  /// triangle's box takes in the reach of its face region and every box a thickness more for the
  /// sweeps' own moves: every pair whose boxes come within 4 · thickness of each other at a
  /// common moment of the step); when not empty, used instead of
  /// finding them again, as further sweeps of the same pass (strain limiting between passes,
  /// simulator.cpp).
  ///
  /// `stop_above`: the sweeps stop at the end of the sweep in which a correction was larger (m;
  /// `stopped`): the caller redoes a step with such a push in smaller ones, and the sweeps after
  /// that one, which would bring the pass to its end, are not needed.
  SelfCollisionStats resolve(const Points& x0, Points& x1, Points& v1, double h,
                             const std::vector<Collider>& colliders = {},
                             SelfPairs* candidates = nullptr,
                             double stop_above = std::numeric_limits<double>::infinity()) const;

  /// Position-only sweeps of the pass over the given pairs (both kinds): each pair closer
  /// than `thickness` on its side (taken from x0, as in `resolve`) is moved back to `thickness`
  /// with the pass's mass weighting, no impulse and no friction; vertices pushed into a collider
  /// are projected out (their inward normal velocity in v1 removed). At most `sweeps` Gauss–Seidel
  /// sweeps. `moved` (optional): the vertices moved are appended (may repeat). The strain
  /// limiter after the pass interleaves this with its edge sweeps (simulator.cpp,
  /// `limit_after_self`). `max_correction` is the largest single correction. `memo` (optional,
  /// the same pairs and x0 on every call that shares it): the pairs' looks carry over from the
  /// last call, so a pair is looked at only when one of its vertices moved since its last look
  /// (in this call or an earlier one) — the same result as looking at every pair, since whether
  /// a pair is corrected depends only on its four vertices' start and current positions.
  SelfCollisionStats project(const Points& x0, Points& x1, Points& v1,
                             const std::vector<Collider>& colliders, const SelfPairs& pairs,
                             int sweeps, std::vector<int>* moved = nullptr,
                             ProjectionMemo* memo = nullptr) const;

  double thickness() const { return thickness_; }
  /// The mesh's edges (2 × E, as `mesh::build_topology` lists them): the edge–edge pairs' indices.
  const Eigen::Matrix2Xi& edges() const { return edges_; }

 private:
  // Sweeps of the pass over `pairs`; with h > 0 positions and velocities (`resolve`), with h = 0
  // positions only (`project`).
  // `clean` (optional): positions at which no pair is corrected (`SelfPairs::clean`); the first
  // sweep then looks only at the pairs with a vertex moved from there.
  SelfCollisionStats sweep(const Points& x0, Points& x1, Points& v1, double h,
                           const std::vector<Collider>& colliders, const SelfPairs& pairs,
                           int sweeps, std::vector<int>* moved, const Points* clean = nullptr,
                           ProjectionMemo* memo = nullptr,
                           double stop_above = std::numeric_limits<double>::infinity()) const;
  Triangles F_;
  Eigen::Matrix2Xi edges_;  // empty without edge_edge
  Eigen::VectorXd inv_mass_;
  RestLayout rest_;
  double thickness_;
  double friction_;
  int sweeps_;
};

}  // namespace clothmix::sim
