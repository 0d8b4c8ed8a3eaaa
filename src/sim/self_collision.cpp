#include "clothmix/sim/self_collision.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include "clothmix/core/assert.hpp"
#include "clothmix/mesh/topology.hpp"

namespace clothmix::sim {

namespace {

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void inflate(double r) {
    lo.array() -= r;
    hi.array() += r;
  }
  bool overlaps(const Box& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
  bool finite() const { return lo.allFinite() && hi.allFinite(); }
};

// A uniform grid of cells. When the occupied block of cells is small (the usual case: a sheet a
// few metres across), the ids are bucketed per cell by a counting sort over the dense block;
// otherwise they are stored as sorted (cell key, id) pairs, the keys wrapping around every 2^21
// cells per axis (a wrapped collision only adds candidates, which the exact box test removes).
// Either way the ids of a cell come in the order of their boxes: deterministic, no iteration
// over a hash table. Built in two passes over the boxes (the block and the counts, then the
// ids), nothing stored per (cell, id) entry but the id and three bits; the arrays are kept per
// thread from one hash to the next (at 128×128 fresh ones cost a page fault per 4 KiB on every
// build).
//
// A box spans several cells, so a query meets most ids more than once (4.5 times each at
// 128×128 with the cells as asked: 11 million visits a hash for 2.5 million distinct ids). In the
// dense block each entry carries, per axis, whether its cell is the first of its box's cells along
// that axis: a query then takes an id only in the first cell that both boxes span (along each axis
// the query's first cell or the id's), each id once, without the per-query `seen` array the callers
// kept (a random read and write per visit) — the same ids, hence once sorted the same pairs. The
// sparse form (keys that may wrap, cells that may alias) keeps the `seen` stamps.
class CellHash {
 public:
  /// Cells of size kScale · cell(a) along axis a.
  explicit CellHash(const Vec3& cell) : inv_(cell.cwiseInverse() / kScale), buf_(take_buffers()) {}
  ~CellHash() { give_back(std::move(buf_)); }

  // The cells are larger than the callers ask for (about a box long, `axis_cells`): fewer ids met
  // more than once, more met that do not overlap. With the repeats cheap to turn away (the first
  // cells' bits), times of the broad phase (`edge_box_pairs`, `vertex_box_pairs`, interleaved
  // call by call against the cells as asked, the same pairs) at 128×128: 0.95 and 1.0 at scale 1,
  // 0.80 and 0.89 at 1.25, 0.80 and 0.86 at 1.5, 0.80 and 0.90 at 1.75, 0.81 and 0.88 at 2,
  // 0.80 and 0.92 at 2.5, 0.91 and 0.99 at 3; at 64×64, 0.95 and 1.03 at 1, 0.90 and 0.99 at
  // 1.5. The cells change only how the ids are bucketed, never the pairs or their order.
  static constexpr double kScale = 1.5;
  CellHash(const CellHash&) = delete;
  CellHash& operator=(const CellHash&) = delete;

  /// Stores the id k of every finite box boxes[k] (k < 2^28).
  void build(const std::vector<Box>& boxes) {
    CLOTHMIX_ASSERT(boxes.size() < (std::size_t{1} << 28), "CellHash: too many boxes");
    std::size_t n = 0;
    for (const Box& b : boxes) {
      if (!b.finite()) continue;
      const auto [lo, hi] = range(b);
      std::size_t count = 1;
      for (std::size_t a = 0; a < 3; ++a) {
        gmin_[a] = std::min(gmin_[a], lo[a]);
        gmax_[a] = std::max(gmax_[a], hi[a]);
        count *= static_cast<std::size_t>(hi[a] - lo[a] + 1);
      }
      n += count;
    }
    if (n == 0) return;
    empty_ = false;
    std::int64_t total = 1;
    for (std::size_t a = 0; a < 3; ++a) {
      dim_[a] = gmax_[a] - gmin_[a] + 1;
      total = dim_[a] > 0 && total <= (std::int64_t{1} << 40) / dim_[a] ? total * dim_[a]
                                                                        : std::int64_t{1} << 40;
    }
    dense_ =
        total <= std::max<std::int64_t>(std::int64_t{1} << 20, 8 * static_cast<std::int64_t>(n));
    std::vector<int>& start = buf_.start;
    std::vector<int>& sorted = buf_.sorted;
    sorted.resize(n);
    if (dense_) {
      // start[c] counts the ids of cell c, then (prefix sums) ends there; the ids are placed from
      // the last box back, each one before the cell's end, which leaves start[c] at its first.
      start.assign(static_cast<std::size_t>(total) + 1, 0);
      for (const Box& b : boxes)
        if (b.finite()) {
          const auto [lo, hi] = range(b);
          for_cells(lo, hi, [&](std::size_t c, int) { ++start[c]; });
        }
      for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
      for (std::size_t k = boxes.size(); k-- > 0;)
        if (boxes[k].finite()) {
          const auto [lo, hi] = range(boxes[k]);
          for_cells(lo, hi, [&](std::size_t c, int first) {
            sorted[static_cast<std::size_t>(--start[c])] = (static_cast<int>(k) << 3) | first;
          });
        }
      return;
    }
    buf_.seen.assign(boxes.size(), -1);
    std::vector<std::pair<std::int64_t, int>> entries;
    entries.reserve(n);
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      if (!boxes[k].finite()) continue;
      const auto [lo, hi] = range(boxes[k]);
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
          for (std::int64_t l = lo[2]; l <= hi[2]; ++l)
            entries.emplace_back(key(i, j, l), static_cast<int>(k));
    }
    std::sort(entries.begin(), entries.end());
    start.clear();
    keys_.clear();
    for (std::size_t e = 0; e < n; ++e) {
      sorted[e] = (entries[e].second << 3) | 7;
      if (e == 0 || entries[e].first != entries[e - 1].first) {
        keys_.push_back(entries[e].first);
        start.push_back(static_cast<int>(e));
      }
    }
    start.push_back(static_cast<int>(n));
  }

  /// Calls f(id) once for every id above `above` (−1: every id) stored in a cell that b
  /// overlaps, in no particular order. The ids of a cell ascend, so each cell is read from its
  /// end down to the first id not above `above`.
  template <class F>
  void visit_unique(const Box& b, int above, F&& f) {
    if (empty_) return;
    const int* start = buf_.start.data();
    const int* sorted = buf_.sorted.data();
    const int stop = above * 8 + 7;  // entries (id << 3 | bits) not above it: ids not above
    auto [lo, hi] = range(b);
    if (!dense_) {
      int* seen = buf_.seen.data();
      const int q = query_++;
      visit_cells(lo, hi, [&](std::size_t c) {
        for (int e = start[c + 1] - 1; e >= start[c]; --e) {
          const int id = sorted[e] >> 3;
          if (id <= above) break;
          int& last = seen[id];
          if (last == q) continue;
          last = q;
          f(id);
        }
      });
      return;
    }
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::max(lo[a], gmin_[a]);
      hi[a] = std::min(hi[a], gmax_[a]);
    }
    // need: the axes along which this cell is not the query's first, where it has to be the id's.
    for_cells(lo, hi, [&](std::size_t c, int first) {
      const int need = ~first & 7;
      for (int e = start[c + 1] - 1; e >= start[c]; --e) {
        const int entry = sorted[e];
        if (entry <= stop) break;
        if ((entry & need) == need) f(entry >> 3);
      }
    });
  }

 private:
  struct Buffers {
    std::vector<int> start;   // entries of cell c: sorted[start[c] .. start[c + 1])
    std::vector<int> sorted;  // id << 3 | bit a set when the cell is the box's first along axis a
    std::vector<int> seen;    // sparse form: the last query that took each id
  };
  // Buffers of the hashes of this thread no longer in use (a stack: hashes may nest).
  static std::vector<Buffers>& pool() {
    thread_local std::vector<Buffers> p;
    return p;
  }
  static Buffers take_buffers() {
    std::vector<Buffers>& p = pool();
    if (p.empty()) return {};
    Buffers b = std::move(p.back());
    p.pop_back();
    return b;
  }
  static void give_back(Buffers&& b) { pool().push_back(std::move(b)); }

  using Cell = std::array<std::int64_t, 3>;

  // Calls g(c, first) for every cell c of the dense block in the cells lo..hi (inside the block),
  // bit a of `first` set when c is the range's first cell along axis a.
  template <class G>
  void for_cells(const Cell& lo, const Cell& hi, G&& g) const {
    for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
        const auto row = static_cast<std::size_t>(dense({{i, j, lo[2]}}));
        const int first_ij = (i == lo[0] ? 1 : 0) | (j == lo[1] ? 2 : 0);
        for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
          g(row + static_cast<std::size_t>(k - lo[2]), first_ij | (k == lo[2] ? 4 : 0));
      }
  }

  // Calls g(c) for every stored cell c of the sparse form in the cells lo..hi.
  template <class G>
  void visit_cells(const Cell& lo, const Cell& hi, G&& g) const {
    for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
          const std::int64_t kk = key(i, j, k);
          const auto it = std::lower_bound(keys_.begin(), keys_.end(), kk);
          if (it == keys_.end() || *it != kk) continue;
          g(static_cast<std::size_t>(it - keys_.begin()));
        }
  }

  std::pair<Cell, Cell> range(const Box& b) const {
    Cell lo, hi;
    for (int a = 0; a < 3; ++a) {
      lo[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(std::floor(b.lo(a) * inv_(a)));
      hi[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(std::floor(b.hi(a) * inv_(a)));
    }
    return {lo, hi};
  }
  static std::int64_t key(std::int64_t i, std::int64_t j, std::int64_t k) {
    constexpr std::int64_t m = (std::int64_t{1} << 21) - 1;
    return ((i & m) << 42) | ((j & m) << 21) | (k & m);
  }
  std::int64_t dense(const Cell& c) const {
    return ((c[0] - gmin_[0]) * dim_[1] + (c[1] - gmin_[1])) * dim_[2] + (c[2] - gmin_[2]);
  }
  Vec3 inv_;
  Buffers buf_;
  Cell gmin_{{std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
              std::numeric_limits<std::int64_t>::max()}};
  Cell gmax_{{std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min(),
              std::numeric_limits<std::int64_t>::min()}};
  Cell dim_{{0, 0, 0}};
  bool empty_ = true;
  bool dense_ = false;
  int query_ = 0;                   // sparse form: the next query's stamp in buf_.seen
  std::vector<std::int64_t> keys_;  // sparse form: distinct keys, ascending
};

bool incident(const Triangles& F, Index t, Index i) {
  return F(0, t) == i || F(1, t) == i || F(2, t) == i;
}

double mean_edge_length(const Points& x, const Triangles& F) {
  double sum = 0;
  for (Index t = 0; t < F.cols(); ++t)
    for (int a = 0; a < 3; ++a) sum += (x.col(F((a + 1) % 3, t)) - x.col(F(a, t))).norm();
  return F.cols() > 0 ? sum / (3.0 * static_cast<double>(F.cols())) : 0.0;
}

// The mean length of the edges E (2 × K) at x; 0 without edges.
double mean_edge_length_of_edges(const Points& x, const Eigen::Matrix2Xi& E) {
  double len = 0;
  for (Index e = 0; e < E.cols(); ++e) len += (x.col(E(1, e)) - x.col(E(0, e))).norm();
  return E.cols() > 0 ? len / static_cast<double>(E.cols()) : 0.0;
}

// The box of each column of S (a triangle or an edge: its vertices' indices) over its vertices at
// x0 and x1, inflated by `margin`.
template <typename Simplices>
std::vector<Box> swept_boxes(const Points& x0, const Points& x1, const Simplices& S,
                             double margin) {
  std::vector<Box> boxes(static_cast<std::size_t>(S.cols()));
  for (Index k = 0; k < S.cols(); ++k) {
    Box b;
    for (Index a = 0; a < S.rows(); ++a) {
      b.add(x0.col(S(a, k)));
      b.add(x1.col(S(a, k)));
    }
    b.inflate(margin);
    boxes[static_cast<std::size_t>(k)] = b;
  }
  return boxes;
}

// Appends (first, c) to pairs for every c of cand (ascending) that is not one of the neighbours of
// `first` in `skip` (when given).
void append_pairs(std::vector<std::pair<int, int>>& pairs, int first, const std::vector<int>& cand,
                  const RestLayout::Neighbours* skip) {
  if (!skip) {
    for (int c : cand) pairs.emplace_back(first, c);
    return;
  }
  const auto k = static_cast<std::size_t>(first);
  const int* s = skip->ids.data() + skip->start[k];
  const int* const end = skip->ids.data() + skip->start[k + 1];
  for (int c : cand) {
    while (s != end && *s < c) ++s;
    if (s == end || *s != c) pairs.emplace_back(first, c);
  }
}

// Vertex–triangle pairs (vertex ascending, then triangle ascending) whose boxes vbox[i] and
// tbox[t] overlap, and also vbox2[i] and tbox2[t] when given (hashed: tbox, in cells of size
// cell(a) along axis a; only finite boxes count). Incident triangles are left out, and the
// neighbours in `skip` when given.
std::vector<std::pair<int, int>> vertex_box_pairs(const std::vector<Box>& vbox,
                                                  const std::vector<Box>& tbox,
                                                  const std::vector<Box>* vbox2,
                                                  const std::vector<Box>* tbox2, const Triangles& F,
                                                  const Vec3& cell,
                                                  const RestLayout::Neighbours* skip = nullptr) {
  CellHash hash(cell);
  hash.build(tbox);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> cand;
  for (std::size_t ui = 0; ui < vbox.size(); ++ui) {
    const Box& b = vbox[ui];
    if (!b.finite() || (vbox2 && !(*vbox2)[ui].finite())) continue;
    cand.clear();
    const auto i = static_cast<Index>(ui);
    const int vi = static_cast<int>(ui);
    // The box test first: most triangles met do not overlap (about 2 in 3 at 128×128), and F is
    // read for those that do only.
    hash.visit_unique(b, -1, [&](int t) {
      const auto ut = static_cast<std::size_t>(t);
      if (b.overlaps(tbox[ut]) && !incident(F, t, i) &&
          (!vbox2 || ((*vbox2)[ui].overlaps((*tbox2)[ut]) && (*tbox2)[ut].finite())))
        cand.push_back(t);
    });
    std::sort(cand.begin(), cand.end());
    append_pairs(pairs, vi, cand, skip);
  }
  return pairs;
}

// The boxes of the vertices over x0 and x1, inflated by `margin`.
std::vector<Box> vertex_swept_boxes(const Points& x0, const Points& x1, double margin) {
  std::vector<Box> boxes(static_cast<std::size_t>(x1.cols()));
  for (Index i = 0; i < x1.cols(); ++i) {
    Box& b = boxes[static_cast<std::size_t>(i)];
    b.add(x0.col(i));
    b.add(x1.col(i));
    b.inflate(margin);
  }
  return boxes;
}

// Vertex–triangle pairs (vertex ascending, then triangle ascending) whose boxes overlap: the
// vertex's box over x0 and x1 and the triangle's over its vertices at x0 and x1, both inflated by
// `margin`. Incident triangles are left out, and the neighbours in `skip` when given.
std::vector<std::pair<int, int>> candidate_pairs(const Points& x0, const Points& x1,
                                                 const Triangles& F, double margin,
                                                 const Vec3& cell,
                                                 const RestLayout::Neighbours* skip = nullptr) {
  return vertex_box_pairs(vertex_swept_boxes(x0, x1, margin), swept_boxes(x0, x1, F, margin),
                          nullptr, nullptr, F, cell, skip);
}

double total_extent(const std::vector<Box>& boxes) {
  double sum = 0;
  for (const Box& b : boxes)
    if (b.finite()) sum += (b.hi - b.lo).sum();
  return sum;
}

bool share_vertex(const Eigen::Matrix2Xi& E, Index e, Index f) {
  return E(0, e) == E(0, f) || E(0, e) == E(1, f) || E(1, e) == E(0, f) || E(1, e) == E(1, f);
}

// Edge–edge pairs (first edge ascending, then the second, first < second) whose boxes `box`
// overlap, and also their boxes `also` when given (hashed: `box`, in cells of size cell(a) along
// axis a; only finite boxes count). Pairs with a common vertex are left out, and the neighbours in
// `skip` when given.
std::vector<std::pair<int, int>> edge_box_pairs(const std::vector<Box>& box,
                                                const std::vector<Box>* also,
                                                const Eigen::Matrix2Xi& E, const Vec3& cell,
                                                const RestLayout::Neighbours* skip = nullptr) {
  const Index ne = E.cols();
  CellHash hash(cell);
  hash.build(box);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> cand;
  for (Index e = 0; e < ne; ++e) {
    const Box& b = box[static_cast<std::size_t>(e)];
    if (!b.finite() || (also && !(*also)[static_cast<std::size_t>(e)].finite())) continue;
    cand.clear();
    const int ei = static_cast<int>(e);
    // Edges were added in ascending order: only those above e are read.
    hash.visit_unique(b, ei, [&](int f) {
      const auto uf = static_cast<std::size_t>(f);
      if (b.overlaps(box[uf]) && !share_vertex(E, e, f) &&
          (!also ||
           ((*also)[static_cast<std::size_t>(e)].overlaps((*also)[uf]) && (*also)[uf].finite())))
        cand.push_back(f);
    });
    std::sort(cand.begin(), cand.end());
    append_pairs(pairs, ei, cand, skip);
  }
  return pairs;
}

// Edge–edge pairs (first edge ascending, then the second, first < second) whose boxes over their
// vertices at x0 and x1, inflated by `margin`, overlap. Pairs with a common vertex are left out,
// and the neighbours in `skip` when given.
std::vector<std::pair<int, int>> edge_candidate_pairs(
    const Points& x0, const Points& x1, const Eigen::Matrix2Xi& E, double margin, const Vec3& cell,
    const RestLayout::Neighbours* skip = nullptr) {
  return edge_box_pairs(swept_boxes(x0, x1, E, margin), nullptr, E, cell, skip);
}

// The relative velocity change of a pair the pass corrects along nn by `push` (m) in a step h:
// an inelastic normal impulse that stops the approach, then Coulomb friction (coefficient mu) on
// the relative tangential velocity, its budget the normal change that stops the approach plus the
// one implied by the correction.
Vec3 pair_velocity_change(const Vec3& vrel, const Vec3& nn, double push, double h, double mu) {
  const double vn = vrel.dot(nn);
  const double dvn = std::max(-vn, 0.0) + push / h;
  Vec3 dv = Vec3::Zero();
  if (vn < 0) dv -= vn * nn;
  const Vec3 vt = vrel - vn * nn;
  const double lt = vt.norm();
  if (lt > 0) dv -= std::min(1.0, mu * dvn / lt) * vt;
  return dv;
}

// The p-th (0..1) quantile of v (reordered); 0 when v is empty or the quantile is not finite.
double quantile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return std::isfinite(v[k]) ? v[k] : 0.0;
}

// The p-th (0..1) quantile of the vertex displacements |x1 − x0|.
double displacement_quantile(const Points& x0, const Points& x1, double p) {
  const Eigen::VectorXd d = (x1 - x0).colwise().norm().transpose();
  std::vector<double> v(d.data(), d.data() + d.size());
  return quantile(v, p);
}

// Cells for the swept boxes over x0 → x1: along each axis a, max(floor, q + pad), q the 0.9
// quantile of the vertices' |x1 − x0| along a (0 when not finite). A box is about as long as its
// step's motion along each axis: a sheet falling or sliding as one gets cells long along the
// motion and short across it (as long in all three, the cells took in 3–4 times the boxes).
Vec3 axis_cells(const Points& x0, const Points& x1, double floor, double pad) {
  Vec3 cell;
  const Index n = x1.cols();
  std::vector<double> d(static_cast<std::size_t>(n));
  for (int a = 0; a < 3; ++a) {
    for (Index i = 0; i < n; ++i) d[static_cast<std::size_t>(i)] = std::abs(x1(a, i) - x0(a, i));
    cell(a) = std::max(floor, quantile(d, 0.9) + pad);
  }
  return cell;
}

// Barycentric coordinates of q, a point in the plane of the triangle (a, b, c) of unit normal n,
// area2 = |(b − a) × (c − a)|.
Vec3 plane_barycentric(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n,
                       double area2) {
  Vec3 w((b - q).cross(c - q).dot(n) / area2, (c - q).cross(a - q).dot(n) / area2, 0);
  w(2) = 1 - w(0) - w(1);
  return w;
}

// The pass's face-region tolerance for the triangle (a, b, c), area2 = |(b − a) × (c − a)|: a
// thickness beyond each edge in barycentric units (via the heights), thick · longest edge / area2.
double face_tolerance(const Vec3& a, const Vec3& b, const Vec3& c, double thick, double area2) {
  return thick * std::max({(b - a).norm(), (c - b).norm(), (a - c).norm(), 1e-300}) / area2;
}

// How far beyond a triangle's box the pass's face region reaches (`SelfCollider::sweep`): a
// vertex is in it when its projection's barycentric coordinates are all at least
// −tol = −thickness · longest edge / (2 · area), a triangle similar to this one, scaled about the
// centroid g by 1 + 3 tol, so at most 3 tol · max |x_a − g| beyond the triangle along an axis.
// The larger of the reaches at x0 and x1 (the side test reads both); +inf for a degenerate
// triangle.
double face_reach(const Points& x0, const Points& x1, const Triangles& F, Index t, double thick) {
  double reach = 0;
  for (const Points* x : {&x0, &x1}) {
    const Vec3 a = x->col(F(0, t)), b = x->col(F(1, t)), c = x->col(F(2, t));
    const double area2 = (b - a).cross(c - a).norm();
    const Vec3 g = (a + b + c) / 3;
    const double r = std::max({(a - g).norm(), (b - g).norm(), (c - g).norm()});
    const double tol = face_tolerance(a, b, c, thick, area2);
    reach = std::max(reach, 3 * tol * r);
  }
  return std::isfinite(reach) ? reach : std::numeric_limits<double>::infinity();
}

// The pass's candidates (`SelfCollider::resolve`): the pairs whose boxes over x0 and x1, inflated
// by `margin`, overlap, as ever (`candidate_pairs`, `edge_candidate_pairs`: same order), less those
// whose boxes in the frame of the step's common motion do not overlap: over x0 and x1 − c, c the
// mean displacement x1 − x0, inflated by margin + `slack` (a triangle's by its face region's reach
// as well, `face_reach`). The distance of two simplices at a moment τ of the step (positions
// linearly interpolated) does not change when c τ is taken off both, so a pair whose boxes are
// within 2 · (margin + slack) of each other at a common moment has both kinds of box
// overlapping; what the second test leaves out are pairs brought together only by the common
// motion (the start of one near where the other ends). `slack` is for the moves of the pass's own
// sweeps (and of the limiter between its rounds, which reuse the pairs): without it, pairs that
// the sweeps' corrections brought within the thickness were missed
// (`PassCandidatesLeaveOutOnlyTheCommonMotion`). Of the two box sets the one with the smaller
// total extent is hashed (cells per axis: `axis_cells`, over x1 or x1 − c), the other tested pair
// by pair. The neighbours at rest in vt_skip and ee_skip (when given) are left out.
SelfPairs pass_candidates(const Points& x0, const Points& x1, const Triangles& F,
                          const Eigen::Matrix2Xi& E, double margin, double slack, double floor,
                          const RestLayout::Neighbours* vt_skip,
                          const RestLayout::Neighbours* ee_skip) {
  SelfPairs out;
  const Vec3 c = x1.cols() > 0 ? Vec3((x1 - x0).rowwise().mean()) : Vec3::Zero();
  const Vec3 cells = axis_cells(x0, x1, floor, 2 * margin);
  const std::vector<Box> vs = vertex_swept_boxes(x0, x1, margin),
                         ts = swept_boxes(x0, x1, F, margin);
  if (!c.allFinite()) {
    out.vertex_triangle = vertex_box_pairs(vs, ts, nullptr, nullptr, F, cells, vt_skip);
    if (E.cols() > 0)
      out.edge_edge = edge_box_pairs(swept_boxes(x0, x1, E, margin), nullptr, E, cells, ee_skip);
    return out;
  }
  const Points x1c = x1.colwise() - c;
  const double wide = margin + slack;
  const Vec3 cells_c = axis_cells(x0, x1c, floor, 2 * wide);
  const std::vector<Box> vc = vertex_swept_boxes(x0, x1c, wide);
  std::vector<Box> tc = swept_boxes(x0, x1c, F, wide);
  for (Index t = 0; t < F.cols(); ++t) {
    Box& b = tc[static_cast<std::size_t>(t)];
    const double reach = face_reach(x0, x1, F, t, margin);
    if (std::isfinite(reach)) {
      b.inflate(reach);
    } else {  // every vertex: a box that overlaps all (and makes the set too large to hash)
      b.lo.setConstant(-std::numeric_limits<double>::max());
      b.hi.setConstant(std::numeric_limits<double>::max());
    }
  }
  if (total_extent(vc) + total_extent(tc) < total_extent(vs) + total_extent(ts))
    out.vertex_triangle = vertex_box_pairs(vc, tc, &vs, &ts, F, cells_c, vt_skip);
  else
    out.vertex_triangle = vertex_box_pairs(vs, ts, &vc, &tc, F, cells, vt_skip);
  if (E.cols() > 0) {
    const std::vector<Box> es = swept_boxes(x0, x1, E, margin);
    const std::vector<Box> ec = swept_boxes(x0, x1c, E, wide);
    if (total_extent(ec) < total_extent(es))
      out.edge_edge = edge_box_pairs(ec, &es, E, cells_c, ee_skip);
    else
      out.edge_edge = edge_box_pairs(es, &ec, E, cells, ee_skip);
  }
  return out;
}

}  // namespace

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               Vec3* bary) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  Vec3 w;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    w = Vec3(1, 0, 0);
  } else {
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    const double vc = d1 * d4 - d3 * d2;
    const double vb = d5 * d2 - d1 * d6;
    const double va = d3 * d6 - d5 * d4;
    if (d3 >= 0 && d4 <= d3) {
      w = Vec3(0, 1, 0);
    } else if (d6 >= 0 && d5 <= d6) {
      w = Vec3(0, 0, 1);
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      const double s = d1 / (d1 - d3);
      w = Vec3(1 - s, s, 0);
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      const double s = d2 / (d2 - d6);
      w = Vec3(1 - s, 0, s);
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      const double s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
      w = Vec3(0, 1 - s, s);
    } else {
      const double den = va + vb + vc;
      if (!(std::abs(den) > 0)) {  // degenerate triangle: nearest vertex
        const double da = ap.squaredNorm(), db = bp.squaredNorm(), dc = cp.squaredNorm();
        w = da <= db && da <= dc ? Vec3(1, 0, 0) : (db <= dc ? Vec3(0, 1, 0) : Vec3(0, 0, 1));
      } else {
        const double s = vb / den, u = vc / den;
        w = Vec3(1 - s - u, s, u);
      }
    }
  }
  if (bary) *bary = w;
  return (p - (w(0) * a + w(1) * b + w(2) * c)).norm();
}

double segment_segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                                double* s_out, double* t_out) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (!(a > 0) && !(e > 0)) {
    // Both degenerate: s = t = 0.
  } else if (!(a > 0)) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (!(e > 0)) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // ≥ 0, |d1 × d2|²
      // Parallel (to rounding): any s gives a closest pair once t and s are clamped in turn.
      if (denom > 1e-12 * a * e) s = std::clamp((b * f - c * e) / denom, 0.0, 1.0);
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  if (s_out) *s_out = s;
  if (t_out) *t_out = t;
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double min_edge_edge_distance(const Points& x, const Triangles& F, double radius) {
  double best = std::numeric_limits<double>::infinity();
  if (F.cols() == 0 || !(radius > 0)) return best;
  const double cell = std::max(mean_edge_length(x, F), radius);
  if (!(cell > 0) || !std::isfinite(cell)) return best;
  const Eigen::Matrix2Xi E = mesh::build_topology(F, x.cols()).edges;
  for (const auto& [e, f] : edge_candidate_pairs(x, x, E, 0.5 * radius, Vec3::Constant(cell))) {
    double s, t;
    const double d = segment_segment_distance(x.col(E(0, e)), x.col(E(1, e)), x.col(E(0, f)),
                                              x.col(E(1, f)), &s, &t);
    if (d < radius && interior_edge_contact(s, t)) best = std::min(best, d);
  }
  return best;
}

namespace {

// `segment_through_triangle` with the triangle's normal (b − a) × (c − a) given.
bool segment_through_plane_and_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a,
                                        const Vec3& b, const Vec3& c, const Vec3& n) {
  const double s0 = (p0 - a).dot(n), s1 = (p1 - a).dot(n);
  if (!(s0 * s1 < 0)) return false;
  // The line p0 → p1 meets the plane inside the triangle when it passes each of the three edges
  // on the same side: the signed volumes of (p0, p1, edge) have one sign (zero on an edge).
  const Vec3 d = p1 - p0;
  const double va = d.dot((a - p0).cross(b - p0));
  const double vb = d.dot((b - p0).cross(c - p0));
  const double vc = d.dot((c - p0).cross(a - p0));
  return (va >= 0 && vb >= 0 && vc >= 0) || (va <= 0 && vb <= 0 && vc <= 0);
}

}  // namespace

bool segment_through_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                              const Vec3& c) {
  return segment_through_plane_and_triangle(p0, p1, a, b, c, (b - a).cross(c - a));
}

std::vector<EdgeTriangleCrossing> edge_triangle_crossings(const Points& x, const Triangles& F,
                                                          const Eigen::Matrix2Xi& edges) {
  std::vector<EdgeTriangleCrossing> out;
  if (F.cols() == 0 || edges.cols() == 0) return out;
  const double cell = mean_edge_length(x, F);
  if (!(cell > 0) || !std::isfinite(cell)) return out;
  const std::vector<Box> tbox = swept_boxes(x, x, F, 0.0);
  // What the tests of a pair read, per triangle in one place (most pairs an edge's box meets are
  // its neighbours in the sheet, turned away by the box or the sign test): its box, its first
  // vertex, its normal and its vertices.
  struct Tri {
    Box box;
    Vec3 a, n;
    std::array<int, 3> v{};
  };
  std::vector<Tri> tri(static_cast<std::size_t>(F.cols()));
  for (Index t = 0; t < F.cols(); ++t) {
    Tri& r = tri[static_cast<std::size_t>(t)];
    r.box = tbox[static_cast<std::size_t>(t)];
    r.a = x.col(F(0, t));
    r.n = (x.col(F(1, t)) - r.a).cross(x.col(F(2, t)) - r.a);
    for (int k = 0; k < 3; ++k) r.v[k] = F(k, t);
  }
  // Cells about half an edge (three quarters with the hash's scale): the folded sheet of
  // `clothmix_sim_mpcg_bench`'s EdgeTriangleCrossings took less time than with cells an edge
  // long at 32×32 to 128×128 (0.71–0.82×).
  CellHash hash(Vec3::Constant(0.5 * cell));
  hash.build(tbox);
  std::vector<int> cand;
  for (Index e = 0; e < edges.cols(); ++e) {
    const int i = edges(0, e), j = edges(1, e);
    const Vec3 p0 = x.col(i), p1 = x.col(j);
    Box b;
    b.add(p0);
    b.add(p1);
    if (!b.finite()) continue;
    cand.clear();
    hash.visit_unique(b, -1, [&](int t) {
      const Tri& r = tri[static_cast<std::size_t>(t)];
      if (!b.overlaps(r.box)) return;
      if (!((p0 - r.a).dot(r.n) * (p1 - r.a).dot(r.n) < 0)) return;
      for (const int k : r.v)
        if (k == i || k == j) return;
      if (segment_through_plane_and_triangle(p0, p1, r.a, x.col(r.v[1]), x.col(r.v[2]), r.n))
        cand.push_back(t);
    });
    std::sort(cand.begin(), cand.end());
    for (const int t : cand) out.push_back({static_cast<int>(e), t});
  }
  return out;
}

std::vector<EdgeTriangleCrossing> new_crossings(const Points& x0, const Points& x1,
                                                const Triangles& F, const Eigen::Matrix2Xi& edges) {
  std::vector<EdgeTriangleCrossing> out = edge_triangle_crossings(x1, F, edges);
  std::erase_if(out, [&](const EdgeTriangleCrossing& c) {
    const int t = c.triangle;
    return segment_through_triangle(x0.col(edges(0, c.edge)), x0.col(edges(1, c.edge)),
                                    x0.col(F(0, t)), x0.col(F(1, t)), x0.col(F(2, t)));
  });
  return out;
}

// The neighbour lists found so far, each with what it was found for (the simplices' matrix
// compared whole, as a pointer may be reused): at most kEntries, the oldest dropped first.
struct RestLayout::Memo {
  static constexpr std::size_t kEntries = 8;
  struct Entry {
    int kind;  // 0, 1: vertex–triangle, Test::near or Test::touching; 2: edge–edge
    double radius;
    Eigen::MatrixXi simplices;
    std::shared_ptr<const Neighbours> lists;
  };
  std::mutex mutex;
  std::vector<Entry> entries;

  // The lists kept for (kind, radius, S), or those `find` gives (pairs, first ascending, then
  // the second) listed per element, n of them, and kept from then on; nullptr, nothing kept,
  // when `find` gives none (S names a vertex the layout does not have).
  template <typename Simplices, typename Find>
  std::shared_ptr<const Neighbours> lists_for(int kind, double radius, const Simplices& S,
                                              std::size_t n, Find&& find) {
    const std::lock_guard<std::mutex> lock(mutex);
    for (const Entry& e : entries)
      if (e.kind == kind && e.radius == radius && e.simplices.rows() == S.rows() &&
          e.simplices.cols() == S.cols() && e.simplices == S)
        return e.lists;
    const std::optional<std::vector<std::pair<int, int>>> pairs = find();
    if (!pairs) return nullptr;
    auto out = std::make_shared<Neighbours>();
    out->start.assign(n + 1, 0);
    out->ids.reserve(pairs->size());
    for (const auto& [k, other] : *pairs) {
      ++out->start[static_cast<std::size_t>(k) + 1];
      out->ids.push_back(other);
    }
    for (std::size_t k = 0; k < n; ++k) out->start[k + 1] += out->start[k];
    if (entries.size() >= kEntries) entries.erase(entries.begin());
    entries.push_back({kind, radius, S, out});
    return out;
  }
};

namespace {

// Whether every index of S names one of n vertices.
template <typename Simplices>
bool indices_within(const Simplices& S, Index n) {
  return S.size() == 0 || (S.minCoeff() >= 0 && S.maxCoeff() < n);
}

}  // namespace

std::shared_ptr<const RestLayout::Neighbours> RestLayout::vertex_triangle_neighbours(
    Test test, double radius, const Triangles& F) const {
  if (empty() || !memo_ || !(radius > 0) || !std::isfinite(radius)) return nullptr;
  return memo_->lists_for(
      test == Test::near ? 0 : 1, radius, F, static_cast<std::size_t>(rest_.cols()),
      [&]() -> std::optional<std::vector<std::pair<int, int>>> {
        if (!indices_within(F, rest_.cols())) return std::nullopt;
        // The boxes of the rest positions: a vertex's inflated by radius / 2, a triangle's by
        // radius / 2 and, for the pass's test, by its face region's reach (`face_reach`; a
        // degenerate triangle has no face region), so that every pair the test holds for has
        // overlapping boxes.
        const std::vector<Box> vb = vertex_swept_boxes(rest_, rest_, 0.5 * radius);
        std::vector<Box> tb = swept_boxes(rest_, rest_, F, 0.5 * radius);
        if (test == Test::touching)
          for (Index t = 0; t < F.cols(); ++t) {
            const double reach = face_reach(rest_, rest_, F, t, radius);
            if (std::isfinite(reach)) tb[static_cast<std::size_t>(t)].inflate(reach);
          }
        const Vec3 cell = Vec3::Constant(std::max(mean_edge_length(rest_, F), radius));
        std::vector<std::pair<int, int>> pairs;
        for (const auto& [i, t] : vertex_box_pairs(vb, tb, nullptr, nullptr, F, cell)) {
          const int k0 = F(0, t), k1 = F(1, t), k2 = F(2, t);
          if (test == Test::near ? vertex_triangle_near(i, k0, k1, k2, radius)
                                 : vertex_triangle_touching(i, k0, k1, k2, radius))
            pairs.emplace_back(i, t);
        }
        return pairs;
      });
}

std::shared_ptr<const RestLayout::Neighbours> RestLayout::edge_neighbours(
    double radius, const Eigen::Matrix2Xi& E) const {
  if (empty() || !memo_ || !(radius > 0) || !std::isfinite(radius)) return nullptr;
  return memo_->lists_for(
      2, radius, E, static_cast<std::size_t>(E.cols()),
      [&]() -> std::optional<std::vector<std::pair<int, int>>> {
        if (!indices_within(E, rest_.cols())) return std::nullopt;
        std::vector<std::pair<int, int>> pairs;
        const Vec3 cell = Vec3::Constant(std::max(mean_edge_length_of_edges(rest_, E), radius));
        for (const auto& [e, f] : edge_candidate_pairs(rest_, rest_, E, 0.5 * radius, cell))
          if (edges_near(E(0, e), E(1, e), E(0, f), E(1, f), radius)) pairs.emplace_back(e, f);
        return pairs;
      });
}

RestLayout::RestLayout(Points rest, const Triangles& F)
    : rest_(std::move(rest)), memo_(std::make_shared<Memo>()) {
  const auto n = static_cast<std::size_t>(rest_.cols());
  // The pieces: union–find over the triangles' vertices, each vertex then labelled by its root.
  std::vector<int> up(n);
  for (std::size_t i = 0; i < n; ++i) up[i] = static_cast<int>(i);
  const auto root = [&](int i) {
    while (up[static_cast<std::size_t>(i)] != i) {
      up[static_cast<std::size_t>(i)] =
          up[static_cast<std::size_t>(up[static_cast<std::size_t>(i)])];
      i = up[static_cast<std::size_t>(i)];
    }
    return i;
  };
  for (Index t = 0; t < F.cols(); ++t)
    for (int a = 1; a < 3; ++a) {
      const int r0 = root(F(0, t)), r1 = root(F(a, t));
      if (r0 != r1) up[static_cast<std::size_t>(std::max(r0, r1))] = std::min(r0, r1);
    }
  piece_.resize(n);
  for (std::size_t i = 0; i < n; ++i) piece_[i] = root(static_cast<int>(i));
}

RestLayout RestLayout::of(const mesh::TriMesh& mesh) {
  if (!mesh.has_uv()) return RestLayout(mesh.V, mesh.F);
  Points rest = Points::Zero(3, mesh.uv.cols());
  rest.topRows<2>() = mesh.uv;
  return RestLayout(std::move(rest), mesh.F);
}

bool RestLayout::vertex_triangle_near(int i, int k0, int k1, int k2, double radius) const {
  if (empty() || piece_[static_cast<std::size_t>(i)] != piece_[static_cast<std::size_t>(k0)])
    return false;
  return point_triangle_distance(rest_.col(i), rest_.col(k0), rest_.col(k1), rest_.col(k2)) <
         radius;
}

bool RestLayout::vertex_triangle_touching(int i, int k0, int k1, int k2, double thickness) const {
  if (empty() || piece_[static_cast<std::size_t>(i)] != piece_[static_cast<std::size_t>(k0)])
    return false;
  const Vec3 p = rest_.col(i), a = rest_.col(k0), b = rest_.col(k1), c = rest_.col(k2);
  if (point_triangle_distance(p, a, b, c) < thickness) return true;
  // The face region as `SelfCollider::sweep` takes it (`plane_barycentric`, `face_tolerance`).
  const Vec3 nraw = (b - a).cross(c - a);
  const double area2 = nraw.norm();
  if (!(area2 > 0)) return false;
  const Vec3 n = nraw / area2;
  const double s = (p - a).dot(n);
  if (!(std::abs(s) < thickness)) return false;
  return plane_barycentric(p - s * n, a, b, c, n, area2).minCoeff() >=
         -face_tolerance(a, b, c, thickness, area2);
}

bool RestLayout::edges_near(int a0, int a1, int b0, int b1, double radius) const {
  if (empty() || piece_[static_cast<std::size_t>(a0)] != piece_[static_cast<std::size_t>(b0)])
    return false;
  return segment_segment_distance(rest_.col(a0), rest_.col(a1), rest_.col(b0), rest_.col(b1)) <
         radius;
}

namespace {

// The neighbours at rest that a search over n vertices leaves out: none without a layout.
std::shared_ptr<const RestLayout::Neighbours> vertex_triangle_skip(const RestLayout* rest,
                                                                   RestLayout::Test test,
                                                                   double radius,
                                                                   const Triangles& F,
                                                                   [[maybe_unused]] Index n) {
  if (!rest) return nullptr;
  auto skip = rest->vertex_triangle_neighbours(test, radius, F);
  CLOTHMIX_ASSERT(!skip || skip->start.size() == static_cast<std::size_t>(n) + 1,
                  "rest layout: not the mesh's vertices");
  return skip;
}

std::shared_ptr<const RestLayout::Neighbours> edge_skip(const RestLayout* rest, double radius,
                                                        const Eigen::Matrix2Xi& E) {
  return rest ? rest->edge_neighbours(radius, E) : nullptr;
}

}  // namespace

double min_self_distance(const Points& x, const Triangles& F, double radius,
                         const RestLayout* rest) {
  double best = std::numeric_limits<double>::infinity();
  if (F.cols() == 0 || !(radius > 0)) return best;
  const double cell = std::max(mean_edge_length(x, F), radius);
  if (!(cell > 0) || !std::isfinite(cell)) return best;
  // Boxes inflated by radius / 2 each overlap whenever a pair is within radius (inflated by the
  // whole radius, as before, they gave the distance to pairs up to 2 · radius apart for nothing).
  const auto skip = vertex_triangle_skip(rest, RestLayout::Test::near, radius, F, x.cols());
  for (const auto& [i, t] :
       candidate_pairs(x, x, F, 0.5 * radius, Vec3::Constant(cell), skip.get())) {
    const double d =
        point_triangle_distance(x.col(i), x.col(F(0, t)), x.col(F(1, t)), x.col(F(2, t)));
    if (d < radius && d < best) best = d;
  }
  return best;
}

namespace {

// What both kinds of proximity search start from: the positions at the end of a step h at the
// start velocities, and cells about one edge long (`len`), or larger when most vertices move
// further than that in the step. The cell size only sets how the hash buckets the boxes: the
// pairs found, and their order, do not depend on it.
struct ProximitySetUp {
  Points x1;
  double len = 0;
  double cell = 0;
  Vec3 cells = Vec3::Zero();  // the swept boxes' cells, per axis (`axis_cells`)
  bool ok() const { return cell > 0 && std::isfinite(cell); }
};

ProximitySetUp proximity_set_up(const Points& x, const Points& v, double h, double len,
                                double radius) {
  ProximitySetUp su;
  su.x1 = x + h * v;
  su.len = len;
  su.cell = std::max({len, 2 * radius, displacement_quantile(x, su.x1, 0.9) + radius});
  su.cells = axis_cells(x, su.x1, std::max(len, 2 * radius), radius);
  return su;
}

// The repulsion's pair definitions (`self_proximity`), given a pair whose swept boxes overlap:
// vertex i and triangle t, or edges e and f, within the radius or approaching to within it in h
// (d − h · approach < radius, the approach along the closest points' direction); edge pairs only
// with interior closest points. The pair when kept.
std::optional<ProximityPair> vertex_triangle_pair(const Points& x, const Points& v, double h,
                                                  const Triangles& F, int i, int t, double radius) {
  const int k0 = F(0, t), k1 = F(1, t), k2 = F(2, t);
  Vec3 bary;
  const double d = point_triangle_distance(x.col(i), x.col(k0), x.col(k1), x.col(k2), &bary);
  if (!(d > 0)) return std::nullopt;
  const Vec3 n = (x.col(i) - (bary(0) * x.col(k0) + bary(1) * x.col(k1) + bary(2) * x.col(k2))) / d;
  const Vec3 vrel = v.col(i) - (bary(0) * v.col(k0) + bary(1) * v.col(k1) + bary(2) * v.col(k2));
  const double approach = -vrel.dot(n);
  if (d >= radius && d - h * approach >= radius) return std::nullopt;
  return ProximityPair{i, t, bary};
}

std::optional<EdgeProximityPair> edge_edge_pair(const Points& x, const Points& v, double h,
                                                const Eigen::Matrix2Xi& E, int e, int f,
                                                double radius) {
  const int a0 = E(0, e), a1 = E(1, e), b0 = E(0, f), b1 = E(1, f);
  double s, t;
  const double d = segment_segment_distance(x.col(a0), x.col(a1), x.col(b0), x.col(b1), &s, &t);
  if (!(d > 0) || !interior_edge_contact(s, t)) return std::nullopt;
  const Vec3 n = ((1 - s) * x.col(a0) + s * x.col(a1) - (1 - t) * x.col(b0) - t * x.col(b1)) / d;
  const Vec3 vrel = (1 - s) * v.col(a0) + s * v.col(a1) - (1 - t) * v.col(b0) - t * v.col(b1);
  const double approach = -vrel.dot(n);
  if (d >= radius && d - h * approach >= radius) return std::nullopt;
  return EdgeProximityPair{e, f, s, t};
}

std::vector<ProximityPair> vertex_triangle_proximity(const Points& x, const Points& v, double h,
                                                     const ProximitySetUp& su, const Triangles& F,
                                                     double radius, const RestLayout* rest) {
  std::vector<ProximityPair> out;
  // Boxes inflated by radius / 2 each overlap exactly when they are within radius of each other.
  // The candidates (swept boxes overlapping) are found through boxes that leave the common motion
  // out, as for edge–edge pairs (`edge_edge_proximity`): about x, inflated by radius / 2 +
  // h · max |v − c|, c the mean velocity, which overlap for every pair the test below keeps
  // (d < radius + h · |Δv|).
  const std::vector<Box> vswept = vertex_swept_boxes(x, su.x1, 0.5 * radius);
  const std::vector<Box> tswept = swept_boxes(x, su.x1, F, 0.5 * radius);
  const Vec3 c = v.cols() > 0 ? Vec3(v.rowwise().mean()) : Vec3::Zero();
  const auto skip = vertex_triangle_skip(rest, RestLayout::Test::near, radius, F, x.cols());
  std::vector<std::pair<int, int>> cand;
  if (!c.allFinite()) {
    cand = vertex_box_pairs(vswept, tswept, nullptr, nullptr, F, su.cells, skip.get());
  } else {
    const Index n = x.cols(), nt = F.cols();
    std::vector<double> reach(static_cast<std::size_t>(n));
    std::vector<Box> vrel(static_cast<std::size_t>(n)), trel(static_cast<std::size_t>(nt));
    for (Index i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const double a = h * (v.col(i) - c).norm();
      reach[ui] = std::isfinite(a) ? a : 0.0;
      vrel[ui].add(x.col(i));
      vrel[ui].inflate((0.5 * radius + a) * (1 + 1e-9));
    }
    for (Index t = 0; t < nt; ++t) {
      const auto ut = static_cast<std::size_t>(t);
      double a = 0;
      for (Index k = 0; k < 3; ++k) {
        trel[ut].add(x.col(F(k, t)));
        a = std::max(a, h * (v.col(F(k, t)) - c).norm());
      }
      if (!std::isfinite(a)) a = std::numeric_limits<double>::infinity();
      trel[ut].inflate((0.5 * radius + a) * (1 + 1e-9));
    }
    if (total_extent(vrel) + total_extent(trel) < total_extent(vswept) + total_extent(tswept)) {
      const double cell = std::max({su.len, 2 * radius, 2 * quantile(reach, 0.9) + radius});
      cand = vertex_box_pairs(vrel, trel, &vswept, &tswept, F,
                              std::isfinite(cell) ? Vec3::Constant(cell) : su.cells, skip.get());
    } else {
      cand = vertex_box_pairs(vswept, tswept, &vrel, &trel, F, su.cells, skip.get());
    }
  }
  for (const auto& [i, t] : cand)
    if (const auto p = vertex_triangle_pair(x, v, h, F, i, t, radius)) out.push_back(*p);
  return out;
}

std::vector<EdgeProximityPair> edge_edge_proximity(const Points& x, const Points& v, double h,
                                                   const ProximitySetUp& su,
                                                   const Eigen::Matrix2Xi& E, double radius,
                                                   const RestLayout* rest) {
  std::vector<EdgeProximityPair> out;
  // Per edge, the box of its two vertices' positions and that of their velocities: a pair whose
  // boxes are further apart than radius + h · (a bound on the relative speed) is left out before
  // its distance is taken. Both tests below hold for it: the distance is at least the boxes' gap
  // g, the approach at most the relative speed's bound, so d − h · approach ≥ g − h · |Δv| ≥
  // radius (with a relative margin of 1e-9 over rounding). Most candidates of a falling or
  // sliding sheet are such pairs (swept boxes: the common motion brings them in): 95 % of the
  // swept-box candidates at 128×128.
  const Index ne = E.cols();
  std::vector<Box> xbox(static_cast<std::size_t>(ne)), vbox(static_cast<std::size_t>(ne));
  for (Index k = 0; k < ne; ++k) {
    Box& bx = xbox[static_cast<std::size_t>(k)];
    Box& bv = vbox[static_cast<std::size_t>(k)];
    for (Index a = 0; a < 2; ++a) {
      bx.add(x.col(E(a, k)));
      bv.add(v.col(E(a, k)));
    }
  }
  // The candidates are the pairs whose swept boxes (over x and x1, inflated by radius / 2)
  // overlap, as ever, but found through boxes that leave the common motion out: about x, inflated
  // by radius / 2 + h · max |v − c| over the edge's vertices, c the mean velocity. A pair within
  // the test below (d < radius + h · |Δv|, |Δv| ≤ the two edges' bounds added) has these boxes
  // overlapping, so no pair is lost; of the two box sets, the one with the smaller total extent is
  // hashed, the other tested pair by pair. A sheet falling or sliding as one has swept boxes as
  // long as its step's motion: 24 candidates an edge at 128×128 where about 1 in 20 is within
  // the radius.
  const std::vector<Box> swept = swept_boxes(x, su.x1, E, 0.5 * radius);
  const Vec3 c = v.cols() > 0 ? Vec3(v.rowwise().mean()) : Vec3::Zero();
  const auto skip = edge_skip(rest, radius, E);
  std::vector<std::pair<int, int>> cand;
  if (!c.allFinite()) {
    cand = edge_box_pairs(swept, nullptr, E, su.cells, skip.get());
  } else {
    std::vector<Box> rel(static_cast<std::size_t>(ne));
    std::vector<double> reach(static_cast<std::size_t>(ne));
    for (Index k = 0; k < ne; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const double a = h * std::max((v.col(E(0, k)) - c).norm(), (v.col(E(1, k)) - c).norm());
      reach[uk] = std::isfinite(a) ? a : 0.0;
      rel[uk] = xbox[uk];
      rel[uk].inflate((0.5 * radius + a) * (1 + 1e-9));
    }
    if (total_extent(rel) < total_extent(swept)) {
      const double cell = std::max({su.len, 2 * radius, 2 * quantile(reach, 0.9) + radius});
      cand = edge_box_pairs(rel, &swept, E, std::isfinite(cell) ? Vec3::Constant(cell) : su.cells,
                            skip.get());
    } else {
      cand = edge_box_pairs(swept, &rel, E, su.cells, skip.get());
    }
  }
  const double cut = radius * (1 + 1e-9);
  for (const auto& [e, f] : cand) {
    const Box &xe = xbox[static_cast<std::size_t>(e)], &xf = xbox[static_cast<std::size_t>(f)];
    const Box &ve = vbox[static_cast<std::size_t>(e)], &vf = vbox[static_cast<std::size_t>(f)];
    const double gap = (xe.lo - xf.hi).cwiseMax(xf.lo - xe.hi).cwiseMax(0.0).norm();
    if (gap > cut) {
      const double speed = (ve.hi - vf.lo).cwiseAbs().cwiseMax((vf.hi - ve.lo).cwiseAbs()).norm();
      if (gap - h * speed > cut) continue;
    }
    if (const auto p = edge_edge_pair(x, v, h, E, e, f, radius)) out.push_back(*p);
  }
  return out;
}

}  // namespace

std::vector<ProximityPair> proximity_pairs(const Points& x, const Points& v, double h,
                                           const Triangles& F, double radius,
                                           const RestLayout* rest) {
  if (F.cols() == 0 || !(radius > 0) || !(h >= 0)) return {};
  const ProximitySetUp su = proximity_set_up(x, v, h, mean_edge_length(x, F), radius);
  return su.ok() ? vertex_triangle_proximity(x, v, h, su, F, radius, rest)
                 : std::vector<ProximityPair>();
}

std::vector<EdgeProximityPair> edge_proximity_pairs(const Points& x, const Points& v, double h,
                                                    const Eigen::Matrix2Xi& E, double radius,
                                                    const RestLayout* rest) {
  if (E.cols() == 0 || !(radius > 0) || !(h >= 0)) return {};
  // Cells as `proximity_pairs`, the mean edge length taken from the edge list.
  const ProximitySetUp su = proximity_set_up(x, v, h, mean_edge_length_of_edges(x, E), radius);
  return su.ok() ? edge_edge_proximity(x, v, h, su, E, radius, rest)
                 : std::vector<EdgeProximityPair>();
}

SelfProximity self_proximity(const Points& x, const Points& v, double h, const Triangles& F,
                             const Eigen::Matrix2Xi& E, double radius, const RestLayout* rest) {
  SelfProximity out;
  if (F.cols() == 0 || !(radius > 0) || !(h >= 0)) return out;
  const ProximitySetUp su = proximity_set_up(x, v, h, mean_edge_length(x, F), radius);
  if (!su.ok()) return out;
  out.vertex_triangle = vertex_triangle_proximity(x, v, h, su, F, radius, rest);
  if (E.cols() > 0) out.edge_edge = edge_edge_proximity(x, v, h, su, E, radius, rest);
  return out;
}

const SelfProximity& SelfProximityCache::find(const Points& x, const Points& v, double h,
                                              const Triangles& F, const Eigen::Matrix2Xi& E,
                                              double radius, const RestLayout* rest) {
  const bool same = h_ >= 0 && h <= h_ && radius == radius_ && rest == rest_ && F.data() == f_ &&
                    F.cols() == fcols_ && E.data() == e_ && E.cols() == ecols_ &&
                    x.cols() == x_.cols() && v.cols() == v_.cols() && x == x_ && v == v_;
  if (!same || !(radius > 0) || !(h >= 0)) {
    held_ = self_proximity(x, v, h, F, E, radius, rest);
    rest_ = rest;
    x_ = x;
    v_ = v;
    h_ = h;
    radius_ = radius;
    f_ = F.data();
    e_ = E.data();
    fcols_ = F.cols();
    ecols_ = E.cols();
    return held_;
  }
  ++reused_;
  if (h == h_) return held_;
  // The held pairs tested again with h: swept boxes over x → x + h v (as `proximity_set_up` and
  // the searches form them) overlapping, within the radius or approaching to within it.
  const Points x1 = x + h * v;
  const auto vertex_box = [&](std::initializer_list<Index> ids) {
    Box b;
    for (const Index i : ids) {
      b.add(x.col(i));
      b.add(x1.col(i));
    }
    b.inflate(0.5 * radius);
    return b;
  };
  out_.vertex_triangle.clear();
  out_.edge_edge.clear();
  for (const ProximityPair& p : held_.vertex_triangle) {
    const int k0 = F(0, p.triangle), k1 = F(1, p.triangle), k2 = F(2, p.triangle);
    if (!vertex_box({p.vertex}).overlaps(vertex_box({k0, k1, k2}))) continue;
    if (const auto q = vertex_triangle_pair(x, v, h, F, p.vertex, p.triangle, radius))
      out_.vertex_triangle.push_back(*q);
  }
  for (const EdgeProximityPair& p : held_.edge_edge) {
    if (!vertex_box({E(0, p.edge_a), E(1, p.edge_a)})
             .overlaps(vertex_box({E(0, p.edge_b), E(1, p.edge_b)})))
      continue;
    if (const auto q = edge_edge_pair(x, v, h, E, p.edge_a, p.edge_b, radius))
      out_.edge_edge.push_back(*q);
  }
  return out_;
}

namespace {

// The damped penalty spring of `repulsion` / `edge_repulsion` on the distance d along n, with the
// closest-point weights w of the four vertices (∇d = w ⊗ n).
Repulsion penalty(const Eigen::Vector4d& w, const Vec3& n, double d, const Vec12& v, double radius,
                  double k, double c) {
  Repulsion r;
  Vec12 g;
  for (int a = 0; a < 4; ++a) g.segment<3>(3 * a) = w(a) * n;
  double vn = 0;
  for (int a = 0; a < 4; ++a) vn += w(a) * n.dot(v.segment<3>(3 * a));
  if (d >= radius) {
    if (vn < 0) r.stiffness = k * g * g.transpose();
    return r;
  }
  r.energy = 0.5 * k * (radius - d) * (radius - d);
  r.force = k * (radius - d) * g;
  r.stiffness = k * g * g.transpose();
  if (vn < 0 && c > 0) {
    r.force -= c * vn * g;
    r.damping = c * g * g.transpose();
  }
  return r;
}

}  // namespace

Repulsion edge_repulsion(const Vec12& x, const Vec12& v, double radius, double k, double c) {
  double s, t;
  const double d = segment_segment_distance(x.segment<3>(0), x.segment<3>(3), x.segment<3>(6),
                                            x.segment<3>(9), &s, &t);
  if (!(d > 0) || !interior_edge_contact(s, t)) return {};
  const Vec3 pa = (1 - s) * x.segment<3>(0) + s * x.segment<3>(3);
  const Vec3 pb = (1 - t) * x.segment<3>(6) + t * x.segment<3>(9);
  // ∇d = w ⊗ n (exact: the closest points are a minimum over both edges' parameters, inside).
  return penalty(Eigen::Vector4d(1 - s, s, -(1 - t), -t), (pa - pb) / d, d, v, radius, k, c);
}

Repulsion repulsion(const Vec12& x, const Vec12& v, double radius, double k, double c) {
  Vec3 bary;
  const Vec3 p = x.segment<3>(0);
  const double d =
      point_triangle_distance(p, x.segment<3>(3), x.segment<3>(6), x.segment<3>(9), &bary);
  if (!(d > 0)) return {};
  const Vec3 q = bary(0) * x.segment<3>(3) + bary(1) * x.segment<3>(6) + bary(2) * x.segment<3>(9);
  // ∇d = w ⊗ n (exact: the closest point is a minimum over the barycentric point). Beyond the
  // radius but approaching: no force now, the stiffness only, so the solve resists the part of
  // the step's own motion that would take the pair into the band (`penalty`).
  return penalty(Eigen::Vector4d(1, -bary(0), -bary(1), -bary(2)), (p - q) / d, d, v, radius, k, c);
}

SelfCollider::SelfCollider(const Triangles& F, Eigen::VectorXd inverse_mass, double thickness,
                           double friction, int sweeps, bool edge_edge)
    : F_(F),
      inv_mass_(std::move(inverse_mass)),
      thickness_(thickness),
      friction_(friction),
      sweeps_(sweeps) {
  CLOTHMIX_ASSERT(thickness_ > 0 && friction_ >= 0 && sweeps_ >= 0, "self-collision settings");
  if (edge_edge && F_.cols() > 0) edges_ = mesh::build_topology(F_, inv_mass_.size()).edges;
}

SelfCollisionStats SelfCollider::resolve(const Points& x0, Points& x1, Points& v1, double h,
                                         const std::vector<Collider>& colliders,
                                         SelfPairs* candidates, double stop_above) const {
  SelfCollisionStats st;
  CLOTHMIX_ASSERT(x0.cols() == x1.cols() && v1.cols() == x1.cols() && inv_mass_.size() == x1.cols(),
                  "sizes");
  if (F_.cols() == 0 || sweeps_ == 0 || !(h > 0)) return st;
  const double thick = thickness_;
  SelfPairs own;
  if (!candidates || candidates->empty()) {
    // The swept-box pairs less those brought together only by the step's common motion
    // (`pass_candidates`). Cells about one edge long, or longer along an axis when most vertices
    // move further than that along it in the step (`axis_cells`). A mean edge length not
    // finite: nothing.
    const double len = mean_edge_length(x1, F_);
    if (!std::isfinite(len)) return st;
    // The pairs the pass would correct at rest are left out here, once, rather than looked at
    // in every sweep.
    const auto vt_skip =
        vertex_triangle_skip(&rest_, RestLayout::Test::touching, thick, F_, x1.cols());
    const auto ee_skip = edges_.cols() > 0 ? edge_skip(&rest_, thick, edges_) : nullptr;
    own = pass_candidates(x0, x1, F_, edges_, thick, thick, std::max(len, 4 * thick), vt_skip.get(),
                          ee_skip.get());
    if (candidates) *candidates = std::move(own);
  }
  const SelfPairs& pairs = candidates ? *candidates : own;
  const Points* clean =
      candidates && candidates->clean.cols() == x1.cols() ? &candidates->clean : nullptr;
  const SelfCollisionStats out =
      sweep(x0, x1, v1, h, colliders, pairs, sweeps_, nullptr, clean, nullptr, stop_above);
  if (candidates) {
    // Converged (the last sweep corrected nothing): no pair is corrected at these positions.
    if (!out.stopped && (out.sweeps < sweeps_ || (out.sweeps > 0 && out.corrections == 0)))
      candidates->clean = x1;
    else
      candidates->clean.resize(3, 0);
  }
  return out;
}

SelfCollisionStats SelfCollider::project(const Points& x0, Points& x1, Points& v1,
                                         const std::vector<Collider>& colliders,
                                         const SelfPairs& pairs, int sweeps,
                                         std::vector<int>* moved, ProjectionMemo* memo) const {
  CLOTHMIX_ASSERT(x0.cols() == x1.cols() && v1.cols() == x1.cols() && inv_mass_.size() == x1.cols(),
                  "sizes");
  if (F_.cols() == 0) return {};
  return sweep(x0, x1, v1, 0.0, colliders, pairs, sweeps, moved, nullptr, memo);
}

SelfCollisionStats SelfCollider::sweep(const Points& x0, Points& x1, Points& v1, double h,
                                       const std::vector<Collider>& colliders,
                                       const SelfPairs& pairs, int sweeps, std::vector<int>* moved,
                                       const Points* clean, ProjectionMemo* memo,
                                       double stop_above) const {
  SelfCollisionStats st;
  const double thick = thickness_;
  // h > 0: the pass (positions and velocities); h = 0: positions only (`project`).
  const bool velocity = h > 0;

  // A vertex pushed into a collider is projected back out of it right away, so a layer resting
  // on the ground ends up lifted over the sweeps rather than the layer below it pushed down.
  const Eigen::VectorXd& w = inv_mass_;
  const std::vector<std::pair<int, int>>& vt_pairs = pairs.vertex_triangle;
  const std::vector<std::pair<int, int>>& ee_pairs = pairs.edge_edge;
  CLOTHMIX_ASSERT(ee_pairs.empty() || edges_.cols() > 0, "edge–edge pairs without the edge list");
  std::vector<char> hit(vt_pairs.size(), 0), hit_ee(ee_pairs.size(), 0);

  const auto push_out = [&](Index i) { push_out_of_colliders(colliders, x1, v1, i); };

  double max_move = 0;
  // One pair: returns whether it was corrected.
  const auto correct = [&](int i, int t) -> bool {
    const int k[3] = {F_(0, t), F_(1, t), F_(2, t)};
    const Vec3 p1 = x1.col(i);
    const Vec3 a1 = x1.col(k[0]), b1 = x1.col(k[1]), c1 = x1.col(k[2]);
    const Vec3 n1raw = (b1 - a1).cross(c1 - a1);
    const double area2 = n1raw.norm();
    if (!(area2 > 0)) return false;
    const Vec3 n1 = n1raw / area2;
    // Barycentric coordinates of p1's projection onto the triangle's plane.
    const double s1 = (p1 - a1).dot(n1);
    // Most candidates: a thickness or more from the plane, on the side they started on. Such a
    // vertex is as far from the triangle in the edge region, and in the face region its gap is
    // |s1| (the side from the start, the plane not crossed): no correction either way, nor
    // further tests (the 1e-12 keeps the edge region's distance, not taken, clear of rounding).
    if (std::abs(s1) >= thick * (1 - 1e-9) * (1 + 1e-12)) {
      const Vec3 a0 = x0.col(k[0]);
      const double s0 = (x0.col(i) - a0).dot((x0.col(k[1]) - a0).cross(x0.col(k[2]) - a0));
      if (s0 * s1 > 0) return false;
    }
    const Vec3 q = p1 - s1 * n1;
    Vec3 bary = plane_barycentric(q, a1, b1, c1, n1, area2);
    const double tol = face_tolerance(a1, b1, c1, thick, area2);
    Vec3 nn;
    double gap;
    if (bary.minCoeff() >= -tol) {
      // Face region: the side comes from the start of the step, so a crossing is undone.
      const Vec3 a0 = x0.col(k[0]), b0 = x0.col(k[1]), c0 = x0.col(k[2]);
      const Vec3 n0raw = (b0 - a0).cross(c0 - a0);
      if (!(n0raw.norm() > 0)) return false;
      const double area0 = n0raw.norm();
      const Vec3 n0 = n0raw / area0;
      const Vec3 p0 = x0.col(i);
      const double s0 = (p0 - a0).dot(n0);
      if (n0raw.dot(n1) <= 0) return false;  // the triangle turned over in one step: no side
      // The side from the start of the step holds only if the vertex crossed the plane through
      // the face (the relative path, linearly interpolated in the triangle's frame, pierces it
      // within the tolerance). A vertex that passed the plane beyond the edges (a neighbour
      // rotating about a crease) did not go through the cloth: its side is the current one.
      double side = s1 >= 0 ? 1.0 : -1.0;
      if ((s0 >= 0) != (s1 >= 0)) {
        const Vec3 q0 = p0 - s0 * n0;
        const Vec3 bary0 = plane_barycentric(q0, a0, b0, c0, n0, area0);
        const double tau = s0 / (s0 - s1);
        const Vec3 bx = bary0 + tau * (bary - bary0);
        const double tol0 = face_tolerance(a0, b0, c0, thick, area0);
        if (bx.minCoeff() >= -std::max(tol, tol0)) side = s0 >= 0 ? 1.0 : -1.0;
      }
      gap = side * s1;
      if (gap >= thick * (1 - 1e-9)) return false;
      bary = bary.cwiseMax(0.0);
      bary /= bary.sum();
      // A vertex can only be behind the triangle by what it moved relative to it.
      const Vec3 rel =
          (p1 - x0.col(i)) - (bary(0) * (a1 - a0) + bary(1) * (b1 - b0) + bary(2) * (c1 - c0));
      if (gap < -(rel.norm() + thick)) return false;
      nn = side * n1;
    } else {
      // Edge or corner region: plain proximity along the closest-point direction.
      const double d = point_triangle_distance(p1, a1, b1, c1, &bary);
      if (d >= thick * (1 - 1e-9) || !(d > 0)) return false;
      nn = (p1 - (bary(0) * a1 + bary(1) * b1 + bary(2) * c1)) / d;
      gap = d;
    }
    // Neighbours at the thickness in the rest layout: the cloth between them keeps them apart.
    // (`resolve` leaves them out of its own candidates; this is for the pairs a caller gives.)
    if (rest_.vertex_triangle_touching(i, k[0], k[1], k[2], thick)) return false;
    const double wi = w(i);
    double denom = wi;
    for (int a = 0; a < 3; ++a) denom += bary(a) * bary(a) * w(k[a]);
    if (!(denom > 0)) return false;
    // No vertex moves further than the gap in one correction (a triangle vertex with a small
    // weight, alone free to move, would otherwise be thrown by gap / weight); the remaining sweeps
    // close what is left.
    denom = std::max(denom, wi);
    for (int a = 0; a < 3; ++a) denom = std::max(denom, bary(a) * w(k[a]));
    // Position: back to `thickness` on the starting side, mass-weighted.
    const double lam = (thick - gap) / denom;
    max_move = std::max(max_move, thick - gap);
    x1.col(i) += wi * lam * nn;
    for (int a = 0; a < 3; ++a) x1.col(k[a]) -= bary(a) * w(k[a]) * lam * nn;
    if (moved) {
      if (wi != 0) moved->push_back(i);
      for (int a = 0; a < 3; ++a)
        if (bary(a) * w(k[a]) != 0) moved->push_back(k[a]);
    }
    if (velocity) {
      // Inelastic normal impulse, then Coulomb friction on the relative tangential part.
      const Vec3 vrel =
          v1.col(i) - (bary(0) * v1.col(k[0]) + bary(1) * v1.col(k[1]) + bary(2) * v1.col(k[2]));
      const Vec3 j = pair_velocity_change(vrel, nn, thick - gap, h, friction_) / denom;
      v1.col(i) += wi * j;
      for (int a = 0; a < 3; ++a) v1.col(k[a]) -= bary(a) * w(k[a]) * j;
    }
    if (!colliders.empty()) {
      push_out(i);
      for (int a = 0; a < 3; ++a) push_out(k[a]);
    }
    return true;
  };

  // One edge–edge pair (edges e and f, no common vertex): returns whether it was corrected.
  const auto correct_edges = [&](int e, int f) -> bool {
    const int k[4] = {edges_(0, e), edges_(1, e), edges_(0, f), edges_(1, f)};
    const Vec3 a0 = x1.col(k[0]), a1 = x1.col(k[1]), b0 = x1.col(k[2]), b1 = x1.col(k[3]);
    const Vec3 a00 = x0.col(k[0]), a10 = x0.col(k[1]), b00 = x0.col(k[2]), b10 = x0.col(k[3]);
    const Vec3 ea = a1 - a0, eb = b1 - b0;
    const Vec3 cr = ea.cross(eb);
    const double crn = cr.norm();
    const bool lines = crn > 1e-6 * ea.norm() * eb.norm();
    // Cheap test first (the coupled limiter projects the close pairs after every one of its
    // sweeps): lines at least a thickness apart bound the edges' distance, and unless the lines'
    // signed distance changed sign in the step there is nothing to correct.
    if (lines) {
      const double sdl = (a0 - b0).dot(cr) / crn;
      if (std::abs(sdl) >= thick * (1 - 1e-9)) {
        const Vec3 cr0 = (a10 - a00).cross(b10 - b00);
        const bool flipped = cr0.norm() > 1e-6 * (a10 - a00).norm() * (b10 - b00).norm() &&
                             cr0.dot(cr) > 0 && ((a00 - b00).dot(cr0) >= 0) != (sdl >= 0);
        if (!flipped) return false;
      }
    }
    double s, t;
    const double d = segment_segment_distance(a0, a1, b0, b1, &s, &t);
    // Closest points at an end of either edge: a vertex contact (the vertex–triangle pairs').
    // Further apart than the thickness is not enough to leave it: the edges may have gone through
    // each other.
    if (!interior_edge_contact(s, t)) return false;
    const Vec3 pa = (1 - s) * a0 + s * a1, pb = (1 - t) * b0 + t * b1;
    // Signed distance along the common normal ea × eb (= ± d, the closest points being inside);
    // nearly parallel edges (sin below 1e-6): the closest-point direction, no side.
    Vec3 nc;
    double sd;
    if (lines) {
      nc = cr / crn;
      sd = (pa - pb).dot(nc);
    } else {
      if (!(d > 0)) return false;
      nc = (pa - pb) / d;
      sd = d;
    }
    double side = sd >= 0 ? 1.0 : -1.0;
    if (lines) {
      // The side from the start of the step holds if the edges went through each other: the
      // signed distance of their lines changed sign (the common normal kept its orientation) and
      // at that moment (linearly interpolated) the lines' closest points were inside both edges,
      // within a thickness. Edges whose lines crossed beside them keep the current side.
      const Vec3 ea0 = a10 - a00, eb0 = b10 - b00;
      const Vec3 cr0 = ea0.cross(eb0);
      const double crn0 = cr0.norm();
      if (crn0 > 1e-6 * ea0.norm() * eb0.norm() && cr0.dot(nc) > 0) {
        const double sd0 = (a00 - b00).dot(cr0 / crn0);
        if ((sd0 >= 0) != (sd >= 0)) {
          const double tau = sd0 / (sd0 - sd);
          const Vec3 at = a00 + tau * (a0 - a00), bt = b00 + tau * (b0 - b00);
          const Vec3 eat = ea0 + tau * (ea - ea0), ebt = eb0 + tau * (eb - eb0);
          // Closest points of the two lines at that moment (unclamped).
          const Vec3 r = at - bt;
          const double aa = eat.squaredNorm(), bb = eat.dot(ebt), cc = ebt.squaredNorm();
          const double dd = eat.dot(r), ff = ebt.dot(r);
          const double den = aa * cc - bb * bb;
          if (den > 1e-12 * aa * cc) {
            const double sl = (bb * ff - cc * dd) / den, tl = (aa * ff - bb * dd) / den;
            const double tola = thick / std::max(std::sqrt(aa), 1e-300);
            const double tolb = thick / std::max(std::sqrt(cc), 1e-300);
            if (sl >= -tola && sl <= 1 + tola && tl >= -tolb && tl <= 1 + tolb)
              side = sd0 >= 0 ? 1.0 : -1.0;
          }
        }
      }
    }
    const double gap = side * sd;
    if (gap >= thick * (1 - 1e-9)) return false;
    // The edges can only be behind each other by what they moved relative to each other.
    const Vec3 rel = (pa - ((1 - s) * a00 + s * a10)) - (pb - ((1 - t) * b00 + t * b10));
    if (gap < -(rel.norm() + thick)) return false;
    if (rest_.edges_near(k[0], k[1], k[2], k[3], thick)) return false;
    const Vec3 nn = side * nc;
    const double wt[4] = {1 - s, s, -(1 - t), -t};
    double denom = 0;
    for (int a = 0; a < 4; ++a) denom += wt[a] * wt[a] * w(k[a]);
    if (!(denom > 0)) return false;
    // No vertex moves further than the gap in one correction (as for vertex–triangle pairs).
    for (int a = 0; a < 4; ++a) denom = std::max(denom, std::abs(wt[a]) * w(k[a]));
    const double lam = (thick - gap) / denom;
    max_move = std::max(max_move, thick - gap);
    for (int a = 0; a < 4; ++a) x1.col(k[a]) += wt[a] * w(k[a]) * lam * nn;
    if (moved)
      for (int a = 0; a < 4; ++a)
        if (wt[a] * w(k[a]) != 0) moved->push_back(k[a]);
    if (velocity) {
      Vec3 vrel = Vec3::Zero();
      for (int a = 0; a < 4; ++a) vrel += wt[a] * v1.col(k[a]);
      const Vec3 j = pair_velocity_change(vrel, nn, thick - gap, h, friction_) / denom;
      for (int a = 0; a < 4; ++a) v1.col(k[a]) += wt[a] * w(k[a]) * j;
    }
    if (!colliders.empty())
      for (int a = 0; a < 4; ++a) push_out(k[a]);
    return true;
  };

  // Whether a pair is corrected depends only on the start and current positions of its four
  // vertices, so after the first sweep a pair is looked at again only when one of them moved since
  // its last look (same result bit for bit as visiting every pair in every sweep). `stamp` counts
  // corrections; a vertex keeps the count of the last correction that moved it (a correction may
  // move all four vertices, and the collider push-outs move only those), a pair the count at its
  // last look.
  ProjectionMemo local;
  ProjectionMemo& mem = memo ? *memo : local;
  // Carried over from the memo's last call (`project`): the vertices moved since then (by the
  // caller) count as moved now. Only the pairs' vertices are compared: the others' moves are
  // never read.
  const bool carried = memo && mem.moved_at.size() == static_cast<std::size_t>(x1.cols()) &&
                       mem.looked_at.size() == vt_pairs.size() &&
                       mem.looked_at_edge.size() == ee_pairs.size();
  if (carried) {
    ++mem.stamp;
    for (std::size_t q = 0; q < mem.vertices.size(); ++q) {
      const int i = mem.vertices[q];
      if (x1.col(i) != mem.at.col(static_cast<Index>(q)))
        mem.moved_at[static_cast<std::size_t>(i)] = mem.stamp;
    }
  } else {
    mem.moved_at.assign(static_cast<std::size_t>(x1.cols()), 0);
    mem.looked_at.assign(vt_pairs.size(), 0);
    mem.looked_at_edge.assign(ee_pairs.size(), 0);
    mem.stamp = 0;
    if (memo) {
      mem.vertices.clear();
      for (const auto& [i, t] : vt_pairs)
        mem.vertices.insert(mem.vertices.end(), {i, F_(0, t), F_(1, t), F_(2, t)});
      for (const auto& [e, f] : ee_pairs)
        mem.vertices.insert(mem.vertices.end(),
                            {edges_(0, e), edges_(1, e), edges_(0, f), edges_(1, f)});
      std::sort(mem.vertices.begin(), mem.vertices.end());
      mem.vertices.erase(std::unique(mem.vertices.begin(), mem.vertices.end()), mem.vertices.end());
      mem.at.resize(3, static_cast<Index>(mem.vertices.size()));
    }
  }
  std::vector<std::int64_t>& moved_at = mem.moved_at;
  std::vector<std::int64_t>& looked_at = mem.looked_at;
  std::vector<std::int64_t>& looked_at_ee = mem.looked_at_edge;
  std::int64_t& stamp = mem.stamp;
  // From positions at which no pair is corrected (`clean`): the pairs count as looked at there,
  // at stamp 0, and the vertices moved since then as moved at stamp 1.
  if (clean && !carried) {
    stamp = 1;
    for (Index i = 0; i < x1.cols(); ++i)
      if (x1.col(i) != clean->col(i)) moved_at[static_cast<std::size_t>(i)] = 1;
  }
  // Looks at a pair of vertices m in sweep s: again only when one of them moved since its last
  // look (`looked`); true when `fix` corrected it.
  const auto look = [&](int s, const std::array<std::size_t, 4>& m, std::int64_t& looked,
                        auto&& fix) {
    if ((s > 0 || clean || carried) &&
        std::max({moved_at[m[0]], moved_at[m[1]], moved_at[m[2]], moved_at[m[3]]}) <= looked)
      return false;
    looked = stamp;
    if (!fix()) return false;
    ++stamp;
    for (const std::size_t mk : m) moved_at[mk] = stamp;
    return true;
  };
  const auto u = [](int i) { return static_cast<std::size_t>(i); };
  for (int s = 0; s < sweeps; ++s) {
    int count = 0;
    for (std::size_t p = 0; p < vt_pairs.size(); ++p) {
      const int i = vt_pairs[p].first, t = vt_pairs[p].second;
      if (look(s, {u(i), u(F_(0, t)), u(F_(1, t)), u(F_(2, t))}, looked_at[p],
               [&] { return correct(i, t); })) {
        ++count;
        hit[p] = 1;
      }
    }
    // Edge–edge pairs after the vertex–triangle ones, in the same sweep.
    for (std::size_t p = 0; p < ee_pairs.size(); ++p) {
      const int e = ee_pairs[p].first, f = ee_pairs[p].second;
      if (look(s, {u(edges_(0, e)), u(edges_(1, e)), u(edges_(0, f)), u(edges_(1, f))},
               looked_at_ee[p], [&] { return correct_edges(e, f); })) {
        ++count;
        hit_ee[p] = 1;
      }
    }
    ++st.sweeps;
    st.corrections += count;
    if (count == 0) break;
    if (max_move > stop_above) {
      st.stopped = true;
      break;
    }
  }
  for (char c : hit) st.pairs += c;
  for (char c : hit_ee) st.edge_pairs += c;
  st.pairs += st.edge_pairs;
  st.max_correction = max_move;
  if (memo)
    for (std::size_t q = 0; q < mem.vertices.size(); ++q)
      mem.at.col(static_cast<Index>(q)) = x1.col(mem.vertices[q]);
  return st;
}

}  // namespace clothmix::sim
