#include "sim/detail/system.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "clothmix/core/assert.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/sim/self_collision.hpp"

namespace clothmix::sim::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A block of the filtered matrix S A S + (I − S): S_i B S_j, plus I − S_i on the diagonal.
Mat3 filtered_block(const Mat3& blk, const Mat3& si, const Mat3& sj, bool diagonal) {
  if (si == Mat3::Identity() && sj == Mat3::Identity()) return blk;
  Mat3 out = (si * blk * sj).eval();
  if (diagonal) out += Mat3::Identity() - si;
  return out;
}

Eigen::Vector2d rest_uv(const mesh::TriMesh& m, int i) { return m.uv.col(i); }

// Rest (u,v) of a triangle from its 3D rest positions, in the triangle's own plane.
std::array<Eigen::Vector2d, 3> flatten(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  const Vec3 e1 = p1 - p0, e2 = p2 - p0;
  const Vec3 ax = e1.normalized();
  const Vec3 nrm = e1.cross(e2).normalized();
  const Vec3 ay = nrm.cross(ax);
  return {Eigen::Vector2d(0, 0), Eigen::Vector2d(e1.norm(), 0),
          Eigen::Vector2d(e2.dot(ax), e2.dot(ay))};
}

}  // namespace

ClothSystem::ClothSystem(const Scene& scene) : scene_(scene) {
  const auto& m = scene_.mesh;
  n_ = m.vertex_count();
  // The preconditioner in use is kind_ (scene_.solver.preconditioner stays the scene's choice).
  kind_ = resolve_preconditioner(scene_.solver.preconditioner, n_);
  auto_multigrid_ = scene_.solver.preconditioner == PreconditionerType::Auto &&
                    n_ >= kAutoMultigridFromVertices &&
                    kind_ == PreconditionerType::SymmetricGaussSeidel;
  topo_ = mesh::build_topology(m.F, n_);
  if (scene_.solver.self_collision) rest_layout_ = RestLayout::of(m);
  // The assembly visits each bending edge right after the later of its two triangles
  // (`assemble_into_pattern`): the edges in that order.
  std::stable_sort(topo_.interior.begin(), topo_.interior.end(),
                   [](const mesh::InteriorEdge& a, const mesh::InteriorEdge& b) {
                     return std::max(a.t0, a.t1) < std::max(b.t0, b.t1);
                   });
  rest_positions_ = m.V;
  const bool uv = m.has_uv();
  const Index nt = m.triangle_count();

  // Triangle rest data and lumped masses (ρ a / 3 per vertex).
  mass_ = Eigen::VectorXd::Zero(n_);
  tri_rest_.resize(static_cast<std::size_t>(nt));
  for (Index t = 0; t < nt; ++t) {
    const int i0 = m.F(0, t), i1 = m.F(1, t), i2 = m.F(2, t);
    TriangleRest r;
    try {
      if (uv) {
        r = triangle_rest(rest_uv(m, i0), rest_uv(m, i1), rest_uv(m, i2));
      } else {
        const auto q = flatten(m.V.col(i0), m.V.col(i1), m.V.col(i2));
        r = triangle_rest(q[0], q[1], q[2]);
      }
    } catch (const InternalError&) {
      throw InputError(Location{scene_.source, {}, {}, "cloth"},
                       fmt::format("triangle {} has zero rest area", t),
                       "non-degenerate triangles");
    }
    tri_rest_[static_cast<std::size_t>(t)] = r;
    const double mv = scene_.material.density * r.area / 3.0;
    mass_(i0) += mv;
    mass_(i1) += mv;
    mass_(i2) += mv;
  }
  for (Index i = 0; i < n_; ++i) {
    if (!(mass_(i) > 0)) mass_(i) = 1e-6;  // isolated vertex: keep the system definite
  }
  total_mass_ = mass_.sum();

  // Rest edge lengths.
  const Index ne = topo_.edges.cols();
  rest_lengths_.resize(ne);
  for (Index e = 0; e < ne; ++e) {
    const int a = topo_.edges(0, e), b = topo_.edges(1, e);
    rest_lengths_(e) = uv ? (m.uv.col(a) - m.uv.col(b)).norm() : (m.V.col(a) - m.V.col(b)).norm();
    if (!(rest_lengths_(e) > 0)) rest_lengths_(e) = 1e-9;
  }
  // The landing sub-steps only where the mesh is coarse enough for them (solver.landing_min_edge):
  // its median rest edge at least that long.
  if (ne > 0 && scene_.solver.landing_min_edge > 0) {
    std::vector<double> sorted(rest_lengths_.begin(), rest_lengths_.end());
    const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    if (*mid < scene_.solver.landing_min_edge) scene_.solver.landing_levels = 0;
  }

  // Edges around each vertex (ascending), for the strain limiter's worklist.
  vertex_edge_start_.assign(static_cast<std::size_t>(n_) + 1, 0);
  for (Index e = 0; e < ne; ++e)
    for (int k = 0; k < 2; ++k)
      ++vertex_edge_start_[static_cast<std::size_t>(topo_.edges(k, e)) + 1];
  for (Index i = 0; i < n_; ++i)
    vertex_edge_start_[static_cast<std::size_t>(i) + 1] +=
        vertex_edge_start_[static_cast<std::size_t>(i)];
  vertex_edges_.resize(static_cast<std::size_t>(2 * ne));
  {
    std::vector<int> fill(vertex_edge_start_.begin(), vertex_edge_start_.end() - 1);
    for (Index e = 0; e < ne; ++e)
      for (int k = 0; k < 2; ++k)
        vertex_edges_[static_cast<std::size_t>(
            fill[static_cast<std::size_t>(topo_.edges(k, e))]++)] = static_cast<int>(e);
  }
  // The same edges as words of the worklist bitsets: one (word, bits) entry per 64-edge word the
  // vertex has edges in, so that queueing a vertex's edges is one read-modify-write per word
  // rather than one per edge (the edges at a vertex of a grid lie in two or three words).
  vertex_word_start_.assign(static_cast<std::size_t>(n_) + 1, 0);
  vertex_words_.clear();
  for (Index i = 0; i < n_; ++i) {
    const std::size_t first = vertex_words_.size();
    for (const int f : edges_around(static_cast<int>(i))) {
      const std::uint64_t bit = std::uint64_t{1} << (f & 63);
      if (vertex_words_.size() > first && vertex_words_.back().word == f >> 6)
        vertex_words_.back().bits |= bit;
      else
        vertex_words_.push_back({f >> 6, bit});
    }
    vertex_word_start_[static_cast<std::size_t>(i) + 1] = static_cast<int>(vertex_words_.size());
  }

  // Bending rest data.
  edge_rest_.resize(topo_.interior.size());
  for (std::size_t k = 0; k < topo_.interior.size(); ++k) {
    const auto& ie = topo_.interior[k];
    const double el =
        uv ? (m.uv.col(ie.v0) - m.uv.col(ie.v1)).norm() : (m.V.col(ie.v0) - m.V.col(ie.v1)).norm();
    const double a = tri_rest_[static_cast<std::size_t>(ie.t0)].area +
                     tri_rest_[static_cast<std::size_t>(ie.t1)].area;
    Vec12 x;
    x << m.V.col(ie.v0), m.V.col(ie.v1), m.V.col(ie.o0), m.V.col(ie.o1);
    edge_rest_[k].weight = 3.0 * el * el / a;
    edge_rest_[k].rest_angle = dihedral_angle(x);
  }

  // Pins.
  pinned_.assign(static_cast<std::size_t>(n_), -1);
  for (std::size_t p = 0; p < scene_.pins.size(); ++p)
    for (int vi : scene_.pins[p].vertices)
      pinned_[static_cast<std::size_t>(vi)] = static_cast<int>(p);

  build_limiter_chains();

  // The limiter's weights near the pins: hops over the mesh edges from the nearest pinned vertex
  // (breadth first), a vertex k < ramp hops away weighted k / ramp.
  const int ramp = scene_.solver.limiter_pin_ramp;
  if (ramp > 1) {
    std::vector<int> hops(static_cast<std::size_t>(n_), -1);
    std::vector<int> order;
    for (Index i = 0; i < n_; ++i)
      if (pinned_[static_cast<std::size_t>(i)] >= 0) {
        hops[static_cast<std::size_t>(i)] = 0;
        order.push_back(static_cast<int>(i));
      }
    for (std::size_t k = 0; k < order.size(); ++k) {
      const int vtx = order[k];
      const int next = hops[static_cast<std::size_t>(vtx)] + 1;
      if (next >= ramp) break;  // breadth first: every vertex after this one is as far or further
      for (const int f : edges_around(vtx)) {
        const int w = other_end(f, vtx);
        if (hops[static_cast<std::size_t>(w)] >= 0) continue;
        hops[static_cast<std::size_t>(w)] = next;
        order.push_back(w);
        if (limiter_pin_scale_.empty())
          limiter_pin_scale_.assign(static_cast<std::size_t>(n_), 1.0);
        limiter_pin_scale_[static_cast<std::size_t>(w)] =
            static_cast<double>(next) / static_cast<double>(ramp);
      }
    }
  }

  // Sparsity pattern: every vertex pair in a triangle or a bending stencil, as full 3×3 blocks.
  std::vector<std::vector<int>> nbr(static_cast<std::size_t>(n_));
  for (Index i = 0; i < n_; ++i) nbr[static_cast<std::size_t>(i)].push_back(static_cast<int>(i));
  const auto link = [&](int a, int b) {
    nbr[static_cast<std::size_t>(a)].push_back(b);
    nbr[static_cast<std::size_t>(b)].push_back(a);
  };
  for (Index t = 0; t < nt; ++t)
    for (int a = 0; a < 3; ++a) link(m.F(a, t), m.F((a + 1) % 3, t));
  for (const auto& ie : topo_.interior) link(ie.o0, ie.o1);
  Index nnz = 0;
  for (auto& l : nbr) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    nnz += 9 * static_cast<Index>(l.size());
  }
  pattern_.resize(3 * n_, 3 * n_);
  pattern_.resizeNonZeros(nnz);
  {
    int* outer = pattern_.outerIndexPtr();
    int* inner = pattern_.innerIndexPtr();
    int pos = 0;
    for (Index j = 0; j < n_; ++j)
      for (int c = 0; c < 3; ++c) {
        outer[3 * j + c] = pos;
        for (int i : nbr[static_cast<std::size_t>(j)])
          for (int r = 0; r < 3; ++r) inner[pos++] = 3 * i + r;
      }
    outer[3 * n_] = pos;
    std::fill(pattern_.valuePtr(), pattern_.valuePtr() + nnz, 0.0);
  }
  const auto ref = [&](int a, int b) {
    BlockRef br{};
    [[maybe_unused]] const bool found = find_block(a, b, &br);
    CLOTHMIX_ASSERT(found, "pattern lookup");
    return br;
  };
  diag_blocks_.resize(static_cast<std::size_t>(n_));
  for (Index i = 0; i < n_; ++i)
    diag_blocks_[static_cast<std::size_t>(i)] = ref(static_cast<int>(i), static_cast<int>(i));
  tri_blocks_.resize(static_cast<std::size_t>(9 * nt));
  for (Index t = 0; t < nt; ++t)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        tri_blocks_[static_cast<std::size_t>(9 * t + 3 * a + b)] = ref(m.F(a, t), m.F(b, t));
  bend_blocks_.resize(16 * topo_.interior.size());
  for (std::size_t k = 0; k < topo_.interior.size(); ++k) {
    const auto& ie = topo_.interior[k];
    const int idx[4] = {ie.v0, ie.v1, ie.o0, ie.o1};
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) bend_blocks_[16 * k + 4 * a + b] = ref(idx[a], idx[b]);
  }

  // Every 3×3 block of the pattern, for the preconditioner.
  for (Index j = 0; j < n_; ++j) {
    const int begin = pattern_.outerIndexPtr()[3 * j];
    const int end = pattern_.outerIndexPtr()[3 * j + 1];
    for (int k = begin; k < end; k += 3) {
      all_blocks_.push_back({pattern_.innerIndexPtr()[k] / 3, static_cast<int>(j), k - begin});
    }
  }

  // For each block (j, i) of block column i, the offset of block (i, j) within block column j
  // (the pattern is symmetric), for `contact_impulse`.
  row_block_start_.resize(static_cast<std::size_t>(n_) + 1);
  row_block_offset_.reserve(all_blocks_.size());
  for (Index i = 0; i < n_; ++i) {
    row_block_start_[static_cast<std::size_t>(i)] = static_cast<int>(row_block_offset_.size());
    const int begin = pattern_.outerIndexPtr()[3 * i];
    const int end = pattern_.outerIndexPtr()[3 * i + 1];
    for (int k = begin; k < end; k += 3) {
      const int j = pattern_.innerIndexPtr()[k] / 3;
      row_block_offset_.push_back(ref(static_cast<int>(i), j).o[0] -
                                  pattern_.outerIndexPtr()[3 * j]);
    }
  }
  row_block_start_[static_cast<std::size_t>(n_)] = static_cast<int>(row_block_offset_.size());

  // Gust modes: frozen turbulence convected with the mean wind, seeded.
  Rng rng(scene_.wind.seed);
  const auto& w = scene_.wind;
  const double speed = w.velocity.norm();
  const Vec3 dir = speed > 0 ? Vec3(w.velocity / speed) : Vec3::UnitX();
  const double conv = std::max(speed, 1.0);
  const int modes = 6;
  double norm2 = 0;
  for (int k = 0; k < modes; ++k) {
    GustMode g{};
    g.amplitude = 0.5 + rng.uniform();
    g.frequency = w.gust_frequency * std::pow(2.0, rng.uniform(-1.0, 1.5));
    g.phase = rng.uniform(0, 2 * std::numbers::pi);
    Vec3 trans(rng.normal(), rng.normal(), rng.normal());
    trans -= trans.dot(dir) * dir;
    const double k_along = 2 * std::numbers::pi * g.frequency / conv;
    g.wave = k_along * dir + 0.5 * k_along * trans;
    Vec3 d(rng.normal(), rng.normal(), rng.normal());
    g.direction = d.normalized();
    norm2 += g.amplitude * g.amplitude;
    gusts_.push_back(g);
  }
  for (auto& g : gusts_) g.amplitude /= std::sqrt(norm2 / 2.0);  // RMS of Σ a sin ≈ 1
}

Points ClothSystem::pinned_start_positions() const {
  Points x = rest_positions_;
  for (const auto& p : scene_.pins) {
    const Vec3 off = p.path.offset(0.0);
    for (int vi : p.vertices) x.col(vi) = rest_positions_.col(vi) + off;
  }
  return x;
}

Vec3 ClothSystem::wind_at(const Vec3& p, double t) const {
  const auto& w = scene_.wind;
  if (w.gust_amplitude == 0 && w.turbulence == 0) return w.velocity;
  const double speed = w.velocity.norm();
  double g = 0;
  Vec3 turb = Vec3::Zero();
  for (const auto& m : gusts_) {
    const double s = std::sin(2 * std::numbers::pi * m.frequency * t - m.wave.dot(p) + m.phase);
    g += m.amplitude * s;
    turb += m.amplitude *
            std::cos(2 * std::numbers::pi * m.frequency * t - m.wave.dot(p) + 1.7 * m.phase) *
            m.direction;
  }
  return w.velocity * (1.0 + w.gust_amplitude * g) + w.turbulence * speed * turb;
}

template <typename Matrix>
void ClothSystem::add_block(const BlockRef& ref, const Matrix& H, int r0, int c0,
                            double* values) const {
  for (int c = 0; c < 3; ++c)
    Eigen::Map<Vec3>(values + ref.o[static_cast<std::size_t>(c)]) +=
        H.template block<3, 1>(r0, c0 + c);
}

Vec3 ClothSystem::contact_impulse(int i, const Eigen::VectorXd& dv,
                                  const Eigen::VectorXd& b) const {
  // Row i of A Δv − b summed as the column-major product `A * dv - b` sums it (the columns in
  // ascending order, from +0), so the result is that product's, bit for bit.
  const int* outer = pattern_.outerIndexPtr();
  const int* inner = pattern_.innerIndexPtr();
  const double* av = pattern_.valuePtr();
  const int begin = outer[3 * i], end = outer[3 * i + 1];
  double y[3] = {0.0, 0.0, 0.0};
  for (int k = begin; k < end; k += 3) {
    const int j = inner[k] / 3;
    const int p = row_block_offset_[static_cast<std::size_t>((k - begin) / 3) +
                                    static_cast<std::size_t>(row_block_start_[i])];
    for (int c = 0; c < 3; ++c) {
      const double xc = dv(3 * j + c);
      const double* col = av + outer[3 * j + c] + p;
      for (int r = 0; r < 3; ++r) y[r] += col[r] * xc;
    }
  }
  return Vec3(y[0] - b(3 * i), y[1] - b(3 * i + 1), y[2] - b(3 * i + 2));
}

void ClothSystem::assemble_into_pattern(const Points& x, const Points& v, double t, double h,
                                        Eigen::VectorXd& b, Eigen::VectorXd* f_out,
                                        Eigen::SparseMatrix<double>* A_out) const {
  const auto& m = scene_.mesh;
  const auto& mat = scene_.material;
  const auto& w = scene_.wind;
  const bool air = w.air_density > 0 && (w.drag_normal > 0 || w.drag_tangential > 0);
  Eigen::Map<Eigen::VectorXd> values(pattern_.valuePtr(), pattern_.nonZeros());
  values.setZero();
  double* val = pattern_.valuePtr();
  b = Eigen::VectorXd::Zero(3 * n_);
  // The total force is summed only when asked for (`assemble(..., f)`; the step does not).
  const bool want_f = f_out != nullptr;
  Eigen::VectorXd f;
  if (want_f) f = Eigen::VectorXd::Zero(3 * n_);
  const double h2 = h * h;
  for (Index i = 0; i < n_; ++i) {
    const auto& br = diag_blocks_[static_cast<std::size_t>(i)];
    for (int c = 0; c < 3; ++c) val[br.o[static_cast<std::size_t>(c)] + c] += mass_(i);
    if (want_f) f.segment<3>(3 * i) += mass_(i) * scene_.gravity;
  }
  const Index nt = m.triangle_count();
  Vec9 xl, vl;
  // Stretch, shear, their damping and the air drag of each triangle in one kernel, formed from
  // the conditions' structure (`triangle_system`): the per-kernel form (stretch_energy,
  // shear_energy, condition_damping, wind_force: five 9 × 9 matrices summed) took 70 % of the
  // assembly.
  AirDrag drag;
  if (air) {
    drag.density = w.air_density;
    drag.normal = w.drag_normal;
    drag.tangential = w.drag_tangential;
  }
  // One pass: each triangle, then the bending edges whose later triangle it is (the edges are
  // in that order, see the constructor), so that the blocks they add to are still in cache (the
  // 128×128 system's values are 13 MB; in two passes each was read and written twice).
  Vec12 xe, ve;
  const auto bend = [&](std::size_t k) {
    const auto& ie = topo_.interior[k];
    const int idx[4] = {ie.v0, ie.v1, ie.o0, ie.o1};
    for (int a = 0; a < 4; ++a) {
      xe.segment<3>(3 * a) = x.col(idx[a]);
      ve.segment<3>(3 * a) = v.col(idx[a]);
    }
    const auto cond = bend_conditions(xe, edge_rest_[k]);
    const double kb = mat.bend_stiffness;
    // E = ½ k C², definite Hessian K = k ∇C ∇Cᵀ (the same as bend_energy(..., Definite)), and
    // condition damping: force −k_d ∇C (∇C·v), Jacobian −k_d ∇C∇Cᵀ = −(k_d/k) K. Rank one: K v
    // is k ∇C (∇C·v), and the system's block (a, b) is (h² + h c_d) k g_a g_bᵀ (g_a: ∇C at vertex
    // a), formed per block instead of the 12 × 12 K.
    const Vec12 g = cond.dc.transpose();
    const double cdot = g.dot(ve);
    const double kd = mat.bend_damping * kb;
    const Vec12 fe = -(kb * cond.c(0) + kd * cdot) * g;
    const Vec12 be = h * fe - (h2 * kb * cdot) * g;
    const double scale = (h2 + h * mat.bend_damping) * kb;
    for (int a = 0; a < 4; ++a) {
      b.segment<3>(3 * idx[a]) += be.segment<3>(3 * a);
      if (want_f) f.segment<3>(3 * idx[a]) += fe.segment<3>(3 * a);
      const Vec3 ga = scale * g.segment<3>(3 * a);
      for (int bb = 0; bb < 4; ++bb) {
        const auto& br =
            bend_blocks_[16 * k + 4 * static_cast<std::size_t>(a) + static_cast<std::size_t>(bb)];
        // Column c of the block is g_a (g_b)_c.
        for (int c = 0; c < 3; ++c)
          Eigen::Map<Vec3>(val + br.o[static_cast<std::size_t>(c)]) += g(3 * bb + c) * ga;
      }
    }
  };
  std::size_t next_edge = 0;
  for (Index t_i = 0; t_i < nt; ++t_i) {
    const int idx[3] = {m.F(0, t_i), m.F(1, t_i), m.F(2, t_i)};
    for (int a = 0; a < 3; ++a) {
      xl.segment<3>(3 * a) = x.col(idx[a]);
      vl.segment<3>(3 * a) = v.col(idx[a]);
    }
    if (air)
      drag.velocity = wind_at((xl.segment<3>(0) + xl.segment<3>(3) + xl.segment<3>(6)) / 3.0, t);
    const auto ts =
        triangle_system(xl, vl, tri_rest_[static_cast<std::size_t>(t_i)], mat.stretch_stiffness,
                        mat.shear_stiffness, mat.stretch_damping, mat.shear_damping, drag, h);
    for (int a = 0; a < 3; ++a) {
      b.segment<3>(3 * idx[a]) += ts.b.segment<3>(3 * a);
      if (want_f) f.segment<3>(3 * idx[a]) += ts.f.segment<3>(3 * a);
      for (int bb = 0; bb < 3; ++bb)
        add_block(tri_blocks_[static_cast<std::size_t>(9 * t_i + 3 * a + bb)], ts.a, 3 * a, 3 * bb,
                  val);
    }
    for (; next_edge < topo_.interior.size(); ++next_edge) {
      const auto& ie = topo_.interior[next_edge];
      if (std::max(ie.t0, ie.t1) != t_i) break;
      bend(next_edge);
    }
  }
  CLOTHMIX_ASSERT(next_edge == topo_.interior.size(), "bending edges in triangle order");
  // Gravity and the mass term's contribution to b: h f_gravity.
  for (Index i = 0; i < n_; ++i) b.segment<3>(3 * i) += h * mass_(i) * scene_.gravity;
  if (A_out) *A_out = pattern_;
  if (f_out) *f_out = std::move(f);
}

void ClothSystem::assemble(const Points& x, const Points& v, double t, double h,
                           Eigen::SparseMatrix<double>& A, Eigen::VectorXd& b,
                           Eigen::VectorXd* f) const {
  assemble_into_pattern(x, v, t, h, b, f, &A);
}

const Eigen::SparseMatrix<double>& ClothSystem::assemble_in_place(const Points& x, const Points& v,
                                                                  double t, double h,
                                                                  Eigen::VectorXd& b) const {
  assemble_into_pattern(x, v, t, h, b, nullptr, nullptr);
  return pattern_;
}

void ClothSystem::constrain_to_contact(Filter& flt, Index i, const Vec3& vi, const Vec3& nrm,
                                       double d, double h) const {
  // The normal velocity that lands the vertex at the thickness by the end of the step; the
  // tangential components free.
  const double target_vn = (scene_.solver.thickness - d) / h;
  Mat3& si = flt.s[static_cast<std::size_t>(i)];
  si = Mat3::Identity() - nrm * nrm.transpose();
  // Exact for axis-aligned normals (the ground): zero the component instead of subtracting.
  for (int a = 0; a < 3; ++a) {
    if (std::abs(nrm(a)) == 1.0) {
      si.setIdentity();
      si(a, a) = 0;
    }
  }
  flt.z.segment<3>(3 * i) = (target_vn - vi.dot(nrm)) * nrm;
}

Filter ClothSystem::constraints(const Points& x, const Points& v, double t, double h,
                                const Eigen::VectorXd* normal_force, std::vector<int>* contact_of,
                                std::vector<Vec3>* contact_normal) const {
  Filter flt;
  flt.s.assign(static_cast<std::size_t>(n_), Mat3::Identity());
  flt.z = Eigen::VectorXd::Zero(3 * n_);
  if (contact_of) contact_of->assign(static_cast<std::size_t>(n_), -1);
  if (contact_normal) contact_normal->assign(static_cast<std::size_t>(n_), Vec3::Zero());
  const double thick = scene_.solver.thickness;
  const bool carried = normal_force && normal_force->size() == n_;
  const auto pulled = [&](Index i) { return carried && (*normal_force)(i) < 0; };
  // −∞: let go for a pull at an earlier step and free since (`StepOutcome::normal_force`).
  const auto released = [&](Index i) { return carried && (*normal_force)(i) == -kInf; };
  for (Index i = 0; i < n_; ++i) {
    const int p = pinned_[static_cast<std::size_t>(i)];
    if (p >= 0) {
      const Vec3 target =
          rest_positions_.col(i) + scene_.pins[static_cast<std::size_t>(p)].path.offset(t + h);
      flt.s[static_cast<std::size_t>(i)].setZero();
      flt.z.segment<3>(3 * i) = (target - x.col(i)) / h - v.col(i);
      continue;
    }
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    Vec3 best_n = Vec3::Zero();
    for (std::size_t c = 0; c < scene_.colliders.size(); ++c) {
      Vec3 nrm;
      const double d = scene_.colliders[c].distance(x.col(i), &nrm);
      const double vn = v.col(i).dot(nrm);
      // Contact when the vertex is inside the thickness (with a 1 % band, so that a vertex a
      // contact step left exactly at the thickness stays in contact instead of falling free for
      // a step and being pushed back: rest jitter) or would cross it during the step. Not the
      // band for a vertex let go for a pull and free since (`released`): it caught one that had
      // lifted by a few micrometres (a compressed sheet on the sphere), its target pulled it back
      // down to the thickness, it pulled, was let go, lifted, ... — in and out of contact on
      // every other step (the 128×128 drape at rest: 111–144 vertices a step; docs/simulation.md,
      // "Contact chatter").
      const bool near = d < (released(i) ? 1.0 : 1.01) * thick || d + h * vn < thick;
      if (!near) continue;
      if (pulled(i) && !released(i) && d >= 0) continue;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(c);
        best_n = nrm;
      }
    }
    if (best >= 0) {
      constrain_to_contact(flt, i, v.col(i), best_n, best_d, h);
      if (contact_of) (*contact_of)[static_cast<std::size_t>(i)] = best;
      if (contact_normal) (*contact_normal)[static_cast<std::size_t>(i)] = best_n;
    }
  }
  flt.any_constrained = false;
  for (const auto& si : flt.s)
    if (si != Mat3::Identity()) {
      flt.any_constrained = true;
      break;
    }
  return flt;
}

StepOutcome ClothSystem::step(const Points& x, const Points& v, double t, double h,
                              const Eigen::VectorXd* normal_force, const Eigen::VectorXd* guess,
                              const std::vector<char>* clamped) const {
  StepOutcome out;
  Eigen::VectorXd b;
  assemble_into_pattern(x, v, t, h, b, nullptr, nullptr);
  const Eigen::SparseMatrix<double>& A = pattern_;
  std::vector<int> contact_of;
  std::vector<Vec3> contact_normal;
  Filter flt = constraints(x, v, t, h, normal_force, &contact_of, &contact_normal);
  const auto friction_of = [&](Index i) {
    return scene_.colliders[static_cast<std::size_t>(contact_of[static_cast<std::size_t>(i)])]
        .friction;
  };
  // Collider friction in the solve (regularised Coulomb): a contact that pressed on its collider
  // with force F_n at the end of the last step gets friction from its tangential velocity v_t.
  // Sliding faster than v_s (`solver.static_friction_speed`) it is Coulomb's −μ F_n v_t / |v_t|,
  // whose derivative −μ F_n / |v_t| (P − t tᵀ) (P = I − n nᵀ, t = v_t / |v_t|: it turns the
  // velocity, it does not slow it) joins A; slower, the viscous −c v_t with c = μ F_n / v_s, all
  // of it implicit (h c P on the diagonal block). Both keep A SPD, and they agree at v_s. A rigid
  // slide thus loses μ F_n h / m of speed per step as a block does, a load below μ F_n creeps at
  // most at v_s, and — friction being a force in the one solve of the whole sheet — a sheet lying
  // stretched on the ground relaxes where it lies: its elastic forces are orders of magnitude
  // above friction. (Sticking contacts before — all three components prescribed while a
  // per-vertex test held — froze the strain limiter's 0.8 % into a landed sheet for good.)
  // With self-collision the contacts keep the clamp after the solve (known limitation, below),
  // all of them unless a mask names those that do (`clamped`, solver.self_solve_friction).
  const bool all_clamped = scene_.solver.self_collision && !clamped;
  const auto solve_friction = [&](Index i) {
    return !all_clamped && !(clamped && (*clamped)[static_cast<std::size_t>(i)]);
  };
  const double vs = scene_.solver.static_friction_speed;
  enum class Rub { None, Viscous, Sliding };
  const bool carried = normal_force && normal_force->size() == n_;
  std::vector<char> late;  // 1: made a contact after the first solve (below)
  // Which friction the solve gives vertex i (from its start velocity and last normal force; none
  // to a late contact, whose friction was not in the solve).
  const auto rub_of = [&](Index i) {
    if (!late.empty() && late[static_cast<std::size_t>(i)]) return Rub::None;
    if (!solve_friction(i) || !carried || contact_of[static_cast<std::size_t>(i)] < 0 ||
        (*normal_force)(i) <= 0)
      return Rub::None;
    const Vec3 nrm = contact_normal[static_cast<std::size_t>(i)];
    const Vec3 vt = (Mat3::Identity() - nrm * nrm.transpose()) * v.col(i);
    return vt.norm() <= vs ? Rub::Viscous : Rub::Sliding;
  };
  double* av = pattern_.valuePtr();
  for (Index i = 0; i < n_; ++i) {
    const Rub rub = rub_of(i);
    if (rub == Rub::None) continue;
    const Vec3 nrm = contact_normal[static_cast<std::size_t>(i)];
    Mat3 jac = Mat3::Identity() - nrm * nrm.transpose();
    const Vec3 vt = jac * v.col(i);
    const double mu_fn = friction_of(i) * (*normal_force)(i);
    Vec3 force;
    if (rub == Rub::Viscous) {
      jac *= mu_fn / vs;
      force = -(mu_fn / vs) * vt;
    } else {
      const double speed = vt.norm();
      const Vec3 dir = vt / speed;
      jac = (mu_fn / speed) * (jac - dir * dir.transpose());
      force = -mu_fn * dir;
    }
    const auto& br = diag_blocks_[static_cast<std::size_t>(i)];
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r < 3; ++r) av[br.o[static_cast<std::size_t>(col)] + r] += h * jac(r, col);
    b.segment<3>(3 * i) += h * force;
  }
  // Self-collision repulsion in the solve (Baraff & Witkin 1998 §6, Bridson et al. 2002 §7.1 as
  // forces): a damped penalty spring for every vertex–triangle pair closer than 2 · self_thickness
  // at the start of the step, or approaching to within it during the step; see `repulsion`.
  Eigen::SparseMatrix<double> augmented;  // A with the pair blocks outside the mesh's pattern
  const bool repel = scene_.solver.self_collision && scene_.solver.self_repulsion;
  if (repel) add_repulsion(x, v, h, b, augmented);
  const Eigen::SparseMatrix<double>& As = augmented.nonZeros() > 0 ? augmented : pattern_;
  PcgOptions po;
  const auto kind = kind_;
  po.tolerance = resolve_cg_tolerance(scene_.solver.cg_tolerance, kind);
  po.max_iterations = scene_.solver.cg_max_iterations;
  po.absolute = total_mass_ * kCgRestSpeed * kCgRestSpeed;
  Preconditioner pre;
  bool rebuilt = false;
  if (kind != PreconditionerType::BlockJacobi && kind != PreconditionerType::SymmetricGaussSeidel) {
    rebuilt = refresh_preconditioner(A, flt, h);
    if (chol_valid_ && kind == PreconditionerType::Multigrid) {
      pre = [this](const Eigen::VectorXd& r, Eigen::VectorXd& z) { multigrid_.apply(r, z); };
    } else if (chol_valid_ && kind == PreconditionerType::Cholesky) {
      pre = [this](const Eigen::VectorXd& r, Eigen::VectorXd& z) { z = llt_.solve(r); };
    } else if (chol_valid_) {
      pre = [this](const Eigen::VectorXd& r, Eigen::VectorXd& z) { z = chol_.solve(r); };
    }
  }
  auto sol = kind == PreconditionerType::SymmetricGaussSeidel
                 ? sgs_.solve(As, b, flt, po, guess)
                 : filtered_pcg(As, b, flt, po, guess, pre);
  out.cg_iterations = sol.report.iterations;
  // Late contacts (solver.late_contacts): the vertices that were no contacts but that the solve
  // carried into a collider (the end of the step's position x + h (v + Δv) inside it) become
  // contacts, as `constraints` makes a vertex it predicts will reach the thickness — the normal
  // velocity that lands it there from its start — and the step is solved again from the first
  // solution, the cloth around them answering their stop. The push-out after the limiter moved
  // them back along the normal alone, up to 2–3 cm at the 128×128 drop's landing, which left edges
  // 20–65 % long and the step rejected for strain, or for a vertex more than 1 cm deep. A vertex
  // in two colliders takes the deepest.
  if (scene_.solver.late_contacts && sol.report.converged && !scene_.colliders.empty()) {
    for (Index i = 0; i < n_; ++i) {
      if (contact_of[static_cast<std::size_t>(i)] >= 0 || pinned_[static_cast<std::size_t>(i)] >= 0)
        continue;
      const Vec3 end = x.col(i) + h * (v.col(i) + sol.x.segment<3>(3 * i));
      int best = -1;
      double deepest = 0;
      for (std::size_t c = 0; c < scene_.colliders.size(); ++c) {
        Vec3 nrm;
        const double d = scene_.colliders[c].distance(end, &nrm);
        if (d < deepest) {
          deepest = d;
          best = static_cast<int>(c);
        }
      }
      if (best < 0) continue;
      if (late.empty()) late.assign(static_cast<std::size_t>(n_), 0);
      Vec3 nrm;
      const double d0 = scene_.colliders[static_cast<std::size_t>(best)].distance(x.col(i), &nrm);
      // The filter of the first solve is not read again (the preconditioner kept a copy of its S).
      constrain_to_contact(flt, i, v.col(i), nrm, d0, h);
      flt.any_constrained = true;
      contact_of[static_cast<std::size_t>(i)] = best;
      contact_normal[static_cast<std::size_t>(i)] = nrm;
      late[static_cast<std::size_t>(i)] = 1;
      ++out.late_contacts;
    }
    if (out.late_contacts > 0) {
      const Eigen::VectorXd first = sol.x;
      sol = kind == PreconditionerType::SymmetricGaussSeidel
                ? sgs_.solve(As, b, flt, po, &first)
                : filtered_pcg(As, b, flt, po, &first, pre);
      out.cg_iterations += sol.report.iterations;
    }
  }
  // Constraint impulses A Δv − b (N·s) on the constrained components: contact force and friction.
  // Only the contacts' rows are read below, so only those are formed (`contact_impulse`): a full
  // product read the whole matrix on every step, also on the steps without any contact. With
  // repulsion blocks outside the mesh's pattern (`augmented`), or when most vertices are contacts
  // (a sheet lying on the ground), the rows come from the full product: it streams the
  // column-major matrix, where a row gathers three scattered column pieces per block (the 128×128
  // drop at rest spent 5–6.5 % of its time in `contact_impulse`). Same bits either way (the row is
  // summed as the product sums it).
  std::size_t contacts = 0;
  for (const int c : contact_of) contacts += c >= 0 ? 1 : 0;
  Eigen::VectorXd impulse;
  if (&As != &pattern_ || 2 * contacts > static_cast<std::size_t>(n_)) impulse = As * sol.x - b;
  const auto impulse_of = [&](Index i) -> Vec3 {
    return impulse.size() > 0 ? Vec3(impulse.segment<3>(3 * i))
                              : contact_impulse(static_cast<int>(i), sol.x, b);
  };
  last_iterations_ = sol.report.iterations;
  if (rebuilt) fresh_iterations_ = sol.report.iterations;
  if (auto_multigrid_ && kind == PreconditionerType::SymmetricGaussSeidel)
    note_sgs_solve(sol.report.iterations);
  out.cg_converged = sol.report.converged;
  const Eigen::VectorXd& dv = sol.x;
  out.v = v;
  out.x = x;
  out.normal_force = Eigen::VectorXd::Zero(n_);
  std::vector<char> held(static_cast<std::size_t>(n_), 0);
  // Known limitation: with self-collision the contacts keep the Coulomb clamp below on every step
  // (no friction in the solve, and the limiter's moves of contacts become velocity as before):
  // friction that holds stops the sheet sliding out on the ground, so the drape_self pile folds
  // into tight creases that the self-collision pass resolves with pushes over its 1 cm step
  // criterion (32×32: 20 steps per frame instead of 1.9 with the sticking contacts of before); see
  // docs/simulation.md. With solver.self_solve_friction only the contacts the pass moved lately
  // keep it (`clamped`).
  const double thick = scene_.solver.thickness;
  for (Index i = 0; i < n_; ++i) {
    Vec3 vi = v.col(i) + dv.segment<3>(3 * i);
    const int c = contact_of[static_cast<std::size_t>(i)];
    if (c >= 0) {
      const Vec3 nrm = contact_normal[static_cast<std::size_t>(i)];
      const Vec3 j = impulse_of(i);
      const double jn = j.dot(nrm);
      // The next step's friction budget, or (negative) a pull: let go next step. (Less the
      // momentum that stopped the normal velocity — not pressing a landing's impact again — it let
      // the 16×16 drape creep 26 mm off the sphere's axis over 10 s instead of 1.4 mm, with the
      // drop's footprint no closer to 32×32's.)
      out.normal_force(i) = jn / h;
      const Vec3 vt = vi - vi.dot(nrm) * nrm;
      const double lt = vt.norm();
      const Rub rub = rub_of(i);
      if (rub != Rub::None) {
        // Friction was in the solve. A slide it reversed (its full μ F_n over the step was more
        // than the momentum left) it stopped; a contact it holds (slower than v_s) is held in the
        // limiter.
        if (rub == Rub::Sliding && vt.dot(v.col(i)) < 0) {
          vi = vi.dot(nrm) * nrm;
          held[static_cast<std::size_t>(i)] = 1;
        } else if (lt <= vs) {
          held[static_cast<std::size_t>(i)] = 1;
        }
      } else {
        // (Self-collision runs keep this clamp on resting contacts too: a landing is a contact
        // that carried no pressing force.)
        if (!(carried && (*normal_force)(i) > 0)) out.landing = true;
        // A new contact (no normal force yet): Coulomb friction on the tangential velocity,
        // limited by μ · this step's normal impulse.
        const double dvmax = friction_of(i) * std::max(jn, 0.0) / mass_(i);
        const Vec3 vt_new =
            lt <= dvmax ? Vec3::Zero() : Vec3(vt * (1.0 - dvmax / std::max(lt, 1e-300)));
        vi = vi.dot(nrm) * nrm + vt_new;
        if (solve_friction(i) && lt <= dvmax && jn > 0) held[static_cast<std::size_t>(i)] = 1;
      }
      out.x.col(i) = x.col(i) + h * vi;
      // The normal velocity that carried the vertex onto the surface is spent (inelastic).
      const double vn = vi.dot(nrm);
      vi -= vn * nrm;
    } else {
      out.x.col(i) = x.col(i) + h * vi;
      // A vertex let go for a pull stays marked until it is a contact again (`constraints`).
      if (carried && (*normal_force)(i) < 0) out.normal_force(i) = -kInf;
    }
    out.v.col(i) = vi;
  }
  // Strain limiting, then the velocities that go with the corrected positions. Contacts that
  // static friction holds this step move little (a free vertex moving them like itself slid them
  // past friction: the drape's creep over the sphere).
  if (scene_.material.strain_limit > 0) {
    if (out.landing && scene_.solver.landing_levels > 0) {
      // For the landing sub-steps (simulator.cpp): how much of the sheet the solve left beyond
      // the band.
      out.over_band = fraction_beyond(out.x, scene_.material.strain_limit);
    }
    const Points before = out.x;
    limit_strain(out.x, scene_.material.strain_limit, scene_.solver.strain_limit_sweeps, &held);
    for (Index i = 0; i < n_; ++i) {
      Vec3 dvl = (out.x.col(i) - before.col(i)) / h;
      const int c = contact_of[static_cast<std::size_t>(i)];
      if (c >= 0 && solve_friction(i)) {
        // A sliding contact's limiter move is not turned into a tangential velocity: friction
        // takes it (before, `v += Δx / h` on contacts drove the drop's 32×32 slide).
        const Vec3 nrm = contact_normal[static_cast<std::size_t>(i)];
        dvl = dvl.dot(nrm) * nrm;
      }
      out.v.col(i) += dvl;
    }
  }
  // Pins land exactly on their path.
  for (std::size_t p = 0; p < scene_.pins.size(); ++p) {
    const Vec3 off = scene_.pins[p].path.offset(t + h);
    for (int vi : scene_.pins[p].vertices) out.x.col(vi) = rest_positions_.col(vi) + off;
  }
  // Position correction of penetrating vertices; deep penetration rejects the step.
  double deepest = 0;
  for (Index i = 0; i < n_; ++i) {
    if (pinned_[static_cast<std::size_t>(i)] >= 0) continue;
    deepest = std::min(deepest, push_out_of_colliders(scene_.colliders, out.x, out.v, i));
  }
  out.finite = out.x.allFinite() && out.v.allFinite();
  double vmax = 0;
  if (out.finite) vmax = out.v.colwise().norm().maxCoeff();
  out.too_fast = !(vmax <= scene_.solver.max_speed);
  double strain = out.finite ? max_strain(out.x) : 0.0;
  if (!out.finite) {
    out.problem = "non-finite positions or velocities";
    out.kind = StepProblem::Unstable;
  } else if (out.too_fast) {
    out.problem =
        fmt::format("vertex speed {:.3g} m/s above {:.3g} m/s", vmax, scene_.solver.max_speed);
    out.kind = StepProblem::Unstable;
  } else if (!out.cg_converged) {
    out.problem = fmt::format("CG did not converge in {} iterations (residual {:.2g})",
                              sol.report.iterations, sol.report.relative_residual);
    out.kind = StepProblem::Cg;
  } else if (strain > scene_.material.max_strain) {
    out.problem = fmt::format("edge strain {:.1f}% above the limit {:.1f}%", 100 * strain,
                              100 * scene_.material.max_strain);
    out.kind = StepProblem::Strain;
  } else if (deepest < -std::max(2 * thick, 0.01)) {
    out.problem = fmt::format("a vertex went {:.3g} m into a collider", -deepest);
    out.kind = StepProblem::Collider;
  }
  out.dv = std::move(sol.x);
  return out;
}

void ClothSystem::add_repulsion(const Points& x, const Points& v, double h, Eigen::VectorXd& b,
                                Eigen::SparseMatrix<double>& augmented) const {
  // Every pair closer than 2 · self_thickness at the start of the step, or approaching so that it
  // would come that close within the step, gets a damped penalty spring (`repulsion`) towards the
  // radius. Stiffness k = κ m / h² and dashpot c = m / h (on an approach only), m the pair's mass
  // at its contact point, 1 / (1/m_p + Σ β_a² / m_a): in one backward-Euler step an isolated pair
  // ends with normal velocity (m v + h k (radius − d)) / (m + h c + h² k), so with κ = 64 it keeps
  // under 2 % of its approach speed, settles within 0.3 mm (g h² / κ) of the radius under its own
  // weight, and the spring's period, 2π h / √κ, is under one step. κ = 1 and 8 left the 40×40
  // drape_self at 13.4 % without the pass's strain check (docs/simulation.md).
  constexpr double kStiffness = 64;  // κ
  const double thick = scene_.solver.self_thickness;
  const double radius = 2 * thick;
  // Edge–edge pairs (`solver.self_edge_edge`): the same spring between the closest points of two
  // edges without a common vertex (`edge_repulsion`), its mass at the contact point
  // 1 / Σ w_a² / m_a with the closest points' weights w = (1 − s, s, −(1 − t), −t).
  const Eigen::Matrix2Xi no_edges;
  // A retry starts from the same x and v with a shorter step: the held pairs are filtered
  // (`SelfProximityCache`, the same pairs as a new search). Pairs within the radius of each other
  // in the rest layout are neighbours, not contacts (`RestLayout`): on the 128×128 drape_self
  // sheet every vertex is 8.9 mm from four triangles of its second ring, and those 65 000 springs
  // were taken on every step (their forces cancel inside a flat sheet, all but at its border).
  const SelfProximity& found = proximity_cache_.find(
      x, v, h, scene_.mesh.F, scene_.solver.self_edge_edge ? topo_.edges : no_edges, radius,
      &rest_layout_);
  const auto& pairs = found.vertex_triangle;
  const auto& edge_pairs = found.edge_edge;
  if (pairs.empty() && edge_pairs.empty()) return;
  const auto inv_mass = [&](int i) {
    return pinned_[static_cast<std::size_t>(i)] >= 0 ? 0.0 : 1.0 / mass_(i);
  };
  double* val = pattern_.valuePtr();
  std::vector<Eigen::Triplet<double>> extra;
  const double h2 = h * h;
  Vec12 xl, vl;
  const auto assemble = [&](const int(&idx)[4], const Repulsion& rep) {
    // As the elastic terms: A += h² K + h D, b += h f − h² K v.
    const Mat12 Al = h2 * rep.stiffness + h * rep.damping;
    const Vec12 bl = h * rep.force - h2 * (rep.stiffness * vl);
    for (int a = 0; a < 4; ++a) {
      b.segment<3>(3 * idx[a]) += bl.segment<3>(3 * a);
      for (int bb = 0; bb < 4; ++bb) {
        BlockRef br;
        if (find_block(idx[a], idx[bb], &br)) {
          add_block(br, Al, 3 * a, 3 * bb, val);
        } else {
          for (int cc = 0; cc < 3; ++cc)
            for (int r = 0; r < 3; ++r)
              extra.emplace_back(3 * idx[a] + r, 3 * idx[bb] + cc, Al(3 * a + r, 3 * bb + cc));
        }
      }
    }
  };
  // One pair: its four vertices, their weights at the contact point (the pair's mass is
  // 1 / Σ w_a² / m_a) and the kernel (`repulsion` or `edge_repulsion`).
  const auto add_pair = [&](const int(&idx)[4], const double(&w)[4], auto kernel) {
    double wsum = 0;
    for (int a = 0; a < 4; ++a) wsum += w[a] * w[a] * inv_mass(idx[a]);
    if (!(wsum > 0)) return;
    const double m = 1.0 / wsum;
    for (int a = 0; a < 4; ++a) {
      xl.segment<3>(3 * a) = x.col(idx[a]);
      vl.segment<3>(3 * a) = v.col(idx[a]);
    }
    assemble(idx, kernel(xl, vl, radius, kStiffness * m / h2, m / h));
  };
  for (const auto& pr : pairs) {
    const int idx[4] = {pr.vertex, scene_.mesh.F(0, pr.triangle), scene_.mesh.F(1, pr.triangle),
                        scene_.mesh.F(2, pr.triangle)};
    const double w[4] = {1, pr.bary(0), pr.bary(1), pr.bary(2)};
    add_pair(idx, w, repulsion);
  }
  for (const auto& pr : edge_pairs) {
    const int idx[4] = {topo_.edges(0, pr.edge_a), topo_.edges(1, pr.edge_a),
                        topo_.edges(0, pr.edge_b), topo_.edges(1, pr.edge_b)};
    const double w[4] = {1 - pr.s, pr.s, 1 - pr.t, pr.t};
    add_pair(idx, w, edge_repulsion);
  }
  if (extra.empty()) return;
  // The blocks outside the pattern: A = pattern + E, merged column by column (E's blocks are
  // full 3×3 and never in the pattern, so the result keeps the full-block layout the solvers use).
  const Index n3 = 3 * n_;
  Eigen::SparseMatrix<double> e(n3, n3);
  e.setFromTriplets(extra.begin(), extra.end());
  augmented.resize(n3, n3);
  augmented.resizeNonZeros(pattern_.nonZeros() + e.nonZeros());
  int* outer = augmented.outerIndexPtr();
  int* inner = augmented.innerIndexPtr();
  double* av = augmented.valuePtr();
  int pos = 0;
  for (Index j = 0; j < n3; ++j) {
    outer[j] = pos;
    int p = pattern_.outerIndexPtr()[j];
    const int pe = pattern_.outerIndexPtr()[j + 1];
    int q = e.outerIndexPtr()[j];
    const int qe = e.outerIndexPtr()[j + 1];
    while (p < pe || q < qe) {
      if (q >= qe || (p < pe && pattern_.innerIndexPtr()[p] < e.innerIndexPtr()[q])) {
        inner[pos] = pattern_.innerIndexPtr()[p];
        av[pos++] = pattern_.valuePtr()[p++];
      } else {
        inner[pos] = e.innerIndexPtr()[q];
        av[pos++] = e.valuePtr()[q++];
      }
    }
  }
  outer[n3] = pos;
}

bool ClothSystem::find_block(int a, int b, BlockRef* out) const {
  // The pattern is made of full 3×3 blocks: the three columns of block column b have the same
  // rows, so one search in the first gives the block's place in all three (a search per column
  // was 10 % of the CPU of a 128×128 sheet's set-up and first step, `perf`).
  const int* outer = pattern_.outerIndexPtr();
  const int col = 3 * b;
  const int* begin = pattern_.innerIndexPtr() + outer[col];
  const int* end = pattern_.innerIndexPtr() + outer[col + 1];
  const int* it = std::lower_bound(begin, end, 3 * a);
  if (it == end || *it != 3 * a) return false;
  const auto k = static_cast<int>(it - begin);
  for (int c = 0; c < 3; ++c) out->o[static_cast<std::size_t>(c)] = outer[col + c] + k;
  return true;
}

bool ClothSystem::refresh_preconditioner(const Eigen::SparseMatrix<double>& A, const Filter& flt,
                                         double h) const {
  ++chol_age_;
  const auto kind = kind_;
  const bool complete = kind == PreconditionerType::Cholesky;
  const int slow = scene_.solver.refactor_iterations > 0 ? scene_.solver.refactor_iterations
                                                         : (3 * fresh_iterations_) / 2 + 2;
  // The multigrid hierarchy is rebuilt on every step: one built for the previous step's matrix
  // cost the 128×128 flag 100–170 CG iterations instead of 15–21 with a fresh one (a rebuild is
  // about ten fresh iterations' worth), and h differs from the last step's in its last bits on
  // most steps anyway (t_target − t), which forced a rebuild on some steps and not on others.
  // It is kept, under the same filters and about the same h, (a) while the last solve with it
  // took at most kMultigridReuseIterations iterations: a falling sheet's warm-started CG
  // converges in 1–5, and a rebuild there would cost ten times the solve; or (b) while the
  // filtered matrix is still close to the one it was built from — no diagonal block moved by more
  // than kMultigridReuseDrift of its norm (`multigrid_drift`) — and the last solve took at most
  // kMultigridReuseMargin iterations more than the first one after the build: a sheet lying on
  // the ground drifts by 2e-4 and solves in 4–8 iterations with a hierarchy 50 steps old, where
  // the flag's matrix moves by 13–44 % a step (docs/simulation.md).
  if (kind == PreconditionerType::Multigrid) {
    const bool same = chol_valid_ && std::abs(h - chol_h_) <= 1e-9 * h && flt.s == chol_filter_;
    const bool reuse = same && (last_iterations_ <= kMultigridReuseIterations ||
                                (last_iterations_ <= fresh_iterations_ + kMultigridReuseMargin &&
                                 multigrid_drift(A, flt) <= kMultigridReuseDrift));
    if (reuse) return false;
    chol_filter_ = flt.s;
  } else if (chol_valid_ && h == chol_h_ && chol_age_ <= scene_.solver.refactor_interval &&
             last_iterations_ <= slow) {
    return false;  // the factor is still fresh
  }
  ++preconditioner_builds_;
  if (!chol_analyzed_) tilde_ = A;
  const int* outer = A.outerIndexPtr();
  const double* av = A.valuePtr();
  double* tv = tilde_.valuePtr();
  // S A S + (I − S) is A but for the blocks in the rows and columns of the constrained vertices:
  // a copy of A's values, then those blocks filtered (`filtered_block`).
  std::copy(av, av + A.nonZeros(), tv);
  if (!flt.s.empty() && flt.any_constrained) {
    std::vector<char> filtered(static_cast<std::size_t>(n_));
    for (Index i = 0; i < n_; ++i)
      filtered[static_cast<std::size_t>(i)] =
          flt.s[static_cast<std::size_t>(i)] != Mat3::Identity();
    for (const auto& bp : all_blocks_) {
      if (!filtered[static_cast<std::size_t>(bp.i)] && !filtered[static_cast<std::size_t>(bp.j)])
        continue;
      Mat3 blk;
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) blk(r, c) = av[outer[3 * bp.j + c] + bp.p + r];
      blk = filtered_block(blk, flt.s[static_cast<std::size_t>(bp.i)],
                           flt.s[static_cast<std::size_t>(bp.j)], bp.i == bp.j);
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) tv[outer[3 * bp.j + c] + bp.p + r] = blk(r, c);
    }
  }
  if (kind == PreconditionerType::Multigrid) {
    if (!chol_analyzed_) multigrid_.analyze(tilde_);
    chol_analyzed_ = true;
    chol_valid_ = multigrid_.compute(tilde_);
  } else if (complete) {
    // The pattern is fixed: the ordering and the symbolic factor are computed once.
    if (!chol_analyzed_) llt_.analyzePattern(tilde_);
    chol_analyzed_ = true;
    llt_.factorize(tilde_);
    chol_valid_ = llt_.info() == Eigen::Success;
  } else {
    if (!chol_analyzed_) chol_.analyzePattern(tilde_);
    chol_analyzed_ = true;
    chol_.factorize(tilde_);
    chol_valid_ = chol_.info() == Eigen::Success;
  }
  chol_h_ = h;
  chol_age_ = 0;
  return true;
}

void ClothSystem::note_sgs_solve(int iterations) const {
  // "auto" below kMultigridFromVertices: SGS's iterations grow with the stiffness ratio
  // h² k / (ρ Δx²) — with the mesh size and with stiff materials — where multigrid's stay at
  // 10–25, for a rebuild of about ten of its iterations. Measured per 120 frames at 24×24 to
  // 80×80 (docs/simulation.md, "Multigrid when the solves are hard"): where SGS solves took more
  // than about 100 iterations (the cotton flag at 64×64, paper and foil from 24×24, in the wind
  // and on the sphere) multigrid was 1.0–4× cheaper per frame; at 30–80 (the cotton drop and
  // drape) it was 1.05–1.4× dearer. A window, not one solve, so that a landing's few hard steps do
  // not decide the rest of the run. Turned once, for good: a rule that could turn back would
  // rebuild the hierarchy each time a run's solves crossed the line.
  const auto slot = static_cast<std::size_t>(sgs_solves_ % kAutoMultigridWindow);
  sgs_recent_sum_ += iterations - sgs_recent_[slot];
  sgs_recent_[slot] = iterations;
  ++sgs_solves_;
  if (sgs_solves_ >= kAutoMultigridWindow &&
      sgs_recent_sum_ > kAutoMultigridIterations * kAutoMultigridWindow) {
    kind_ = PreconditionerType::Multigrid;
    auto_multigrid_ = false;
    chol_valid_ = false;
  }
}

double ClothSystem::multigrid_drift(const Eigen::SparseMatrix<double>& A, const Filter& flt) const {
  // tilde_ still holds the filtered matrix the multigrid was built from (same pattern as A).
  const double* av = A.valuePtr();
  const double* tv = tilde_.valuePtr();
  double worst = 0;
  for (Index i = 0; i < n_; ++i) {
    const auto& br = diag_blocks_[static_cast<std::size_t>(i)];
    Mat3 blk, old;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) {
        blk(r, c) = av[br.o[static_cast<std::size_t>(c)] + r];
        old(r, c) = tv[br.o[static_cast<std::size_t>(c)] + r];
      }
    const Mat3& si = flt.s[static_cast<std::size_t>(i)];
    blk = filtered_block(blk, si, si, true);
    const double d2 = (blk - old).squaredNorm(), o2 = old.squaredNorm();
    if (d2 > worst * worst * o2) worst = std::sqrt(d2 / o2);
  }
  return worst;
}

int ClothSystem::limit_strain(Points& x, double limit, int sweeps, const std::vector<char>* held,
                              const CoupledProjection* couple) const {
  // Sweeps stop once no edge was more than this fraction of the limit outside the band
  // [1 − s, 1 + s] l0 (every edge outside it is still corrected): the last sweeps of a converging
  // limiter make corrections of a few 1e-5 in strain and cost as much as the first, while an
  // impact or a frustrated drape needs more sweeps than a fixed small cap allows. With cotton's
  // s = 0.8 % the limiter leaves the edges within about 1.0 % when it converges.
  //
  // Worklist form of the Gauss–Seidel sweeps, with the same result bit for bit: an edge whose two
  // vertices did not move since it was last looked at is still where that look left it — inside
  // the band (a corrected edge moved its own vertices, so it is looked at again) — so a sweep only
  // visits, in edge order, the edges next to a vertex moved since their last visit. Sweep 0 visits
  // every edge. A move by edge e queues the later edges of its vertices for this sweep and the
  // earlier ones (and e) for the next.
  constexpr double kSlack = 0.25;
  int first = 0;
  const Index ne = topo_.edges.cols();
  const std::size_t words = (static_cast<std::size_t>(ne) + 63) / 64;
  auto& cur = limiter_now_;
  auto& next = limiter_next_;
  cur.assign(words, ~std::uint64_t{0});
  if (ne % 64 != 0) cur[words - 1] = (std::uint64_t{1} << (ne % 64)) - 1;
  next.assign(words, 0);
  const int* ex = topo_.edges.data();
  // Inverse masses: 0 for pinned vertices; a contact that static friction holds moves with
  // `limiter_held_weight` of its own (0.2). Held fixed (0), an edge between two contacts that
  // stuck where they landed — a tilted sheet lands about 10 % shorter than it is — can never be
  // brought back into the band: at the 64×64 drop's impact thousands of edges stayed out after
  // the full 192 sweeps on every step for two seconds, the limiter took a third of the run, and
  // 20 of 48 frames were retried for edge strain above 10 %. With 0.2 the frustrated contacts
  // yield — the landing sheet's compression pushes it out over the ground against friction — while
  // a held contact beside a free vertex takes 17 % of their edge's correction, so the drape does
  // not creep off the sphere. Measured in docs/simulation.md ("Held contacts in the limiter").
  auto& inv = limiter_inv_mass_;
  inv.resize(static_cast<std::size_t>(n_));
  auto& plain = limiter_plain_;
  plain.resize(static_cast<std::size_t>(n_));
  const double held_weight = scene_.solver.limiter_held_weight;
  // Heavier near the pins (solver.limiter_pin_ramp). A pinned corner that the wind's load
  // stretches — the flag's hem at the pole, the solve leaving its first edge 12–14 % long — was
  // otherwise met by the sweeps only halfway: every correction of the hem's next edge moved the
  // vertex beside the pin back as far as the one after it, the sweeps settled at 10–11 % on that
  // edge (192 sweeps; the coarse passes made it worse), and the steps were retried for strain
  // over 10 %, at every step size down to h/8 (the 128×128 flag: 20 retries in 120 frames).
  // Lighter further out, the hem's corrections move its outer vertices more and reach the free
  // end; the weights stay per vertex (a projection weighted like the masses: pushing every
  // correction outwards, ignoring the inner vertex, diverged within 30 sweeps).
  for (Index i = 0; i < n_; ++i) {
    const bool pin = pinned_[static_cast<std::size_t>(i)] >= 0;
    const bool hold = held && (*held)[static_cast<std::size_t>(i)];
    const double near_pin =
        limiter_pin_scale_.empty() ? 1.0 : limiter_pin_scale_[static_cast<std::size_t>(i)];
    inv[static_cast<std::size_t>(i)] = pin ? 0.0 : (hold ? held_weight : 1.0) / mass_(i) * near_pin;
    plain[static_cast<std::size_t>(i)] = !pin && (!hold || held_weight == 1.0) && near_pin == 1.0;
  }
  // Over-relaxed projections (solver.strain_limit_relaxation, ω): an edge out of the band is
  // moved past the band's edge by (ω − 1) times how far out it was, at most to the band's other
  // edge, where both its vertices move with their plain weight. At a whole-step landing of the
  // 128×128 drop the plain sweeps ran into the 192-sweep cap on 17 of 31 calls (about 12 700 edges
  // still corrected per sweep, the ones over the slack halving only every 17 sweeps); with
  // ω = 1.9, 10 of 29, half the edge visits. Not next to pins, held contacts or in the pin ramp:
  // there the weights differ and over-relaxed corrections are fought over (relaxing those too,
  // the flag's pinned corner stayed at 10.5 % instead of under 9 %). docs/simulation.md,
  // "Over-relaxed strain limiting".
  const double omega = scene_.solver.strain_limit_relaxation;
  const auto queue_around = [&](int vtx, int e) {
    const int we = e >> 6;
    // The bits of word we above e's: the edges after e in this sweep.
    const std::uint64_t after = ~std::uint64_t{0} << (e & 63) << 1;
    for (const EdgeWord& ew : words_around(vtx)) {
      const auto w = static_cast<std::size_t>(ew.word);
      if (ew.word > we) {
        cur[w] |= ew.bits;
      } else if (ew.word < we) {
        next[w] |= ew.bits;
      } else {
        cur[w] |= ew.bits & after;
        next[w] |= ew.bits & ~after;
      }
    }
  };
  // Multilevel: Gauss–Seidel moves a length error by about one edge per sweep, so a stretch spread
  // over a 128-edge hanging sheet needs hundreds of sweeps. When the fine sweeps have not
  // converged after kCoarseAfter sweeps and more than 1/kCoarseShare of the edges still took a
  // correction over the slack in the last one (an impact, a drape landing), every kCoarseEvery
  // sweeps a coarse pass runs over the straight lines of mesh edges cut into segments of 2^k
  // edges, from the longest down (`limit_chains`, kCoarseSweeps sweeps per level); it moves whole
  // runs of vertices at once, and the fine sweeps then fix what it left. Steps the fine sweeps
  // converge on, or leave with a few edges out (the flag's flutter), are unchanged: with the
  // coarse passes on those as well the 64×64 flag cost 1.24× the CPU for no strain gained.
  // Measured in docs/simulation.md ("Growth with resolution").
  constexpr int kCoarseAfter = 32;
  constexpr int kCoarseEvery = 4;
  constexpr int kCoarseSweeps = 2;
  constexpr Index kCoarseShare = 20;
  const int top =
      std::min(scene_.solver.strain_limit_levels, static_cast<int>(chain_levels_.size()));
  bool normals = false;
  int last_large = 0;
  // The state before the first coarse pass, kept to fall back on (below).
  int snap_sweep = -1;
  const auto run = [&](int s0, int levels) {
    for (int s = s0; s < sweeps; ++s) {
      int count = 0;
      int large = 0;
      if (levels > 0 && s >= kCoarseAfter && (s - kCoarseAfter) % kCoarseEvery == 0 &&
          kCoarseShare * static_cast<Index>(last_large) > ne) {
        if (!normals) {
          normals = true;
          // Vertices at a collider do not move into it with a coarse correction (interpolated
          // between a segment's ends, it can point anywhere; letting it in rejected steps for
          // vertices more than 1 cm inside a collider).
          limiter_normal_.assign(static_cast<std::size_t>(n_), Vec3::Zero());
          const double near = std::max(2 * scene_.solver.thickness, 0.01);
          for (Index i = 0; i < n_; ++i)
            for (const auto& col : scene_.colliders) {
              Vec3 nrm;
              if (col.distance(x.col(i), &nrm) < near)
                limiter_normal_[static_cast<std::size_t>(i)] = nrm;
            }
        }
        if (snap_sweep < 0) {
          snap_sweep = s;
          limiter_snapshot_ = x;
          limiter_snapshot_queue_ = cur;
        }
        for (int k = levels - 1; k >= 0; --k)
          for (int r = 0; r < kCoarseSweeps; ++r)
            if (limit_chains(x, limit, static_cast<std::size_t>(k), cur) == 0) break;
      }
      for (std::size_t w = 0; w < words; ++w) {
        while (cur[w] != 0) {
          const int bit = std::countr_zero(cur[w]);
          cur[w] &= cur[w] - 1;
          const int e = static_cast<int>(64 * w) + bit;
          const int a = ex[2 * e], b = ex[2 * e + 1];
          const Vec3 d = x.col(b) - x.col(a);
          const double l0 = rest_lengths_(e);
          const double lmax = (1 + limit) * l0;
          const double lmin = (1 - limit) * l0;
          // Surely inside the band, by the squared length (with a relative margin of 1e-12 over
          // the rounding of the squares and the root): the square root is taken for the rest.
          const double l2 = d.squaredNorm();
          if (l2 < (1 - 1e-12) * (lmax * lmax) && l2 > (1 + 1e-12) * (lmin * lmin)) continue;
          const double l = std::sqrt(l2);
          if (l <= lmax && l >= lmin) continue;
          double target = l > lmax ? lmax : lmin;
          if (omega != 1.0 && plain[static_cast<std::size_t>(a)] &&
              plain[static_cast<std::size_t>(b)])
            target = std::clamp(target - (omega - 1) * (l - target), lmin, lmax);
          const double wa = inv[static_cast<std::size_t>(a)];
          const double wb = inv[static_cast<std::size_t>(b)];
          if (wa + wb == 0) continue;
          const Vec3 corr = ((l - target) / (std::max(l, 1e-300) * (wa + wb))) * d;
          x.col(a) += wa * corr;
          x.col(b) -= wb * corr;
          if (wa != 0) queue_around(a, e);
          if (wb != 0) queue_around(b, e);
          ++count;
          if (std::abs(l - target) > kSlack * limit * l0) ++large;
        }
      }
      if (s == 0) first = count;
      last_large = large;
      bool coupled_large = false;
      if (couple) {
        // The coupled constraints after the sweep; the edges at the vertices they moved are
        // looked at again in the next one.
        limiter_moved_.clear();
        coupled_large = (*couple)(x, limiter_moved_);
        for (int vtx : limiter_moved_) queue_around(vtx, static_cast<int>(ne));
      }
      if (large == 0 && !coupled_large) break;
      std::swap(cur, next);
      std::fill(next.begin(), next.end(), 0);
    }
  };
  run(0, top);
  // The coarse passes move whole segments along their line and leave their neighbours across it to
  // the fine sweeps. Where the fine sweeps cannot meet the band (a band tighter than the cloth's
  // stretch under load: cotton at 0.4 % on the pinned flag), each pass stretched those cross edges
  // further (the flag's free edge: 4 → 10 % in one level-4 pass), the moves added up to 18 cm in
  // one call, and the velocity they gave diverged the run (h/64, 277 m/s). A call that ends
  // unconverged with a larger maximum strain than it had before its first coarse pass is redone
  // from there with fine sweeps only.
  if (snap_sweep >= 0 && last_large > 0 && max_strain(x) > max_strain(limiter_snapshot_)) {
    x = limiter_snapshot_;
    cur = limiter_snapshot_queue_;
    std::fill(next.begin(), next.end(), 0);
    run(snap_sweep, 0);
  }
  return first;
}

void ClothSystem::build_limiter_chains() {
  const auto& m = scene_.mesh;
  const bool uv = m.has_uv();
  const auto rest = [&](int i) -> Vec3 {
    return uv ? Vec3(m.uv(0, i), m.uv(1, i), 0.0) : Vec3(m.V.col(i));
  };
  const Index ne = topo_.edges.cols();
  const int* ex = topo_.edges.data();
  // The edge at v that goes on in direction d within about 2.6° (the best aligned), or −1.
  constexpr double kStraight = 0.999;
  const auto onward = [&](int v, const Vec3& d, int* to) {
    int best = -1;
    double best_cos = kStraight;
    for (const int f : edges_around(v)) {
      const int w = other_end(f, v);
      const Vec3 u = rest(w) - rest(v);
      const double c = u.dot(d) / std::max(u.norm(), 1e-300);
      if (c > best_cos) {
        best_cos = c;
        best = f;
        *to = w;
      }
    }
    return best;
  };
  const auto pinned = [&](int chain_index) {
    return pinned_[static_cast<std::size_t>(chain_verts_[static_cast<std::size_t>(chain_index)])] >=
           0;
  };
  // Straight lines: every edge in exactly one, found from the first edge not yet in one by
  // walking back, then on, along the best-aligned unused edges.
  std::vector<char> used(static_cast<std::size_t>(ne), 0);
  std::vector<int> back, line;
  int longest = 0;
  struct Line {
    int first, edges;
  };
  std::vector<Line> lines;
  for (Index e = 0; e < ne; ++e) {
    if (used[static_cast<std::size_t>(e)]) continue;
    used[static_cast<std::size_t>(e)] = 1;
    const int a = ex[2 * e], b = ex[2 * e + 1];
    const auto walk = [&](int v, Vec3 d, std::vector<int>& out) {
      for (;;) {
        int w = -1;
        const int f = onward(v, d.normalized(), &w);
        if (f < 0 || used[static_cast<std::size_t>(f)]) return;
        used[static_cast<std::size_t>(f)] = 1;
        out.push_back(w);
        d = rest(w) - rest(v);
        v = w;
      }
    };
    back.clear();
    walk(a, rest(a) - rest(b), back);
    line.assign(back.rbegin(), back.rend());
    line.push_back(a);
    line.push_back(b);
    walk(b, rest(b) - rest(a), line);
    const int edges = static_cast<int>(line.size()) - 1;
    if (edges < 2) continue;
    lines.push_back({static_cast<int>(chain_verts_.size()), edges});
    longest = std::max(longest, edges);
    double arc = 0;
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (i > 0) arc += (rest(line[i]) - rest(line[i - 1])).norm();
      chain_verts_.push_back(line[i]);
      chain_arc_.push_back(arc);
    }
  }
  // Level k: each line cut into segments of 2^k edges from its first vertex on; a shorter rest
  // is kept when it spans more than half of that (else it is the level below's segment). A
  // segment with a pinned vertex inside, or pinned at both ends, is left out; its ends' moves
  // fade out over up to 2^k edges on either side, stopping at a pinned vertex.
  for (int span = 2; span / 2 < longest; span *= 2) {
    std::vector<ChainSegment> level;
    for (const auto& ln : lines) {
      for (int j = 0; j < ln.edges; j += span) {
        const int c = std::min(span, ln.edges - j);
        if (2 * c <= span) continue;
        const int f = ln.first + j;
        bool inside = false;
        for (int i = 1; i < c; ++i) inside = inside || pinned(f + i);
        if (inside || (pinned(f) && pinned(f + c))) continue;
        int before = std::min(span, j), after = std::min(span, ln.edges - j - c);
        for (int i = 1; i < before; ++i)
          if (pinned(f - i)) {
            before = i;
            break;
          }
        for (int i = 1; i < after; ++i)
          if (pinned(f + c + i)) {
            after = i;
            break;
          }
        const double r =
            chain_arc_[static_cast<std::size_t>(f + c)] - chain_arc_[static_cast<std::size_t>(f)];
        if (r > 0) level.push_back({f, c, r, before, after});
      }
    }
    chain_levels_.push_back(std::move(level));
  }
}

int ClothSystem::limit_chains(Points& x, double limit, std::size_t level,
                              std::vector<std::uint64_t>& queue) const {
  // A segment stretched beyond (1 + s) × its rest length is shortened to (1 + s/2) × it: with the
  // target at the band's edge the fine sweeps soon pushed it out again (128×128 drape p99 1.04 %
  // against 0.98 % with the target halfway in). One compressed below (1 − s) × its rest along its
  // path (the sum of its edges, so a buckled segment, long along its path, is left alone) is
  // lengthened by what its path lacks. Between a segment's ends the move is interpolated along the
  // rest arc (a straight segment shrinks or grows evenly) and it fades out over the segments on
  // either side (moving the ends alone put the whole correction on the next edge out: strains of
  // 10 % and more that cost steps), each vertex's share scaled by its weight against a free one.
  const auto& inv = limiter_inv_mass_;
  int count = 0;
  for (const auto& sg : chain_levels_[level]) {
    const int* cv = chain_verts_.data() + sg.first;
    const int a = cv[0], b = cv[sg.count];
    const Vec3 d = x.col(b) - x.col(a);
    const double l = d.norm();
    double target = (1 + 0.5 * limit) * sg.rest;
    if (l <= (1 + limit) * sg.rest) {
      const double lmin = (1 - limit) * sg.rest;
      if (l >= lmin) continue;
      double path = 0;
      for (int i = 1; i <= sg.count; ++i) path += (x.col(cv[i]) - x.col(cv[i - 1])).norm();
      if (path >= lmin) continue;
      target = l + (lmin - path);
    }
    const double wa = inv[static_cast<std::size_t>(a)];
    const double wb = inv[static_cast<std::size_t>(b)];
    if (wa + wb == 0 || !(l > 0)) continue;
    const Vec3 corr = ((l - target) / (l * (wa + wb))) * d;
    const Vec3 da = wa * corr, db = -wb * corr;
    const double* arc = chain_arc_.data() + sg.first;
    const int lo = -sg.before, hi = sg.count + sg.after;
    for (int i = lo; i <= hi; ++i) {
      const int v = cv[i];
      const double scale = inv[static_cast<std::size_t>(v)] * mass_(v);
      Vec3 mv;
      if (i == 0) {
        mv = da;
      } else if (i == sg.count) {
        mv = db;
      } else if (scale == 0) {
        continue;
      } else if (i < 0) {
        mv = (scale * (arc[i] - arc[lo]) / (arc[0] - arc[lo])) * da;
      } else if (i > sg.count) {
        mv = (scale * (arc[hi] - arc[i]) / (arc[hi] - arc[sg.count])) * db;
      } else {
        const double t = (arc[i] - arc[0]) / sg.rest;
        mv = scale * ((1 - t) * da + t * db);
      }
      const Vec3& nrm = limiter_normal_[static_cast<std::size_t>(v)];
      const double into = mv.dot(nrm);
      if (into < 0) mv -= into * nrm;
      x.col(v) += mv;
      for (const EdgeWord& ew : words_around(v))
        queue[static_cast<std::size_t>(ew.word)] |= ew.bits;
    }
    ++count;
  }
  return count;
}

double ClothSystem::edge_strain(const Points& x, Index e) const {
  const double l = (x.col(topo_.edges(0, e)) - x.col(topo_.edges(1, e))).norm();
  return std::abs(l - rest_lengths_(e)) / rest_lengths_(e);
}

double ClothSystem::max_strain(const Points& x) const {
  double mx = 0;
  for (Index e = 0; e < topo_.edges.cols(); ++e) mx = std::max(mx, edge_strain(x, e));
  return mx;
}

double ClothSystem::fraction_beyond(const Points& x, double band) const {
  const Index ne = topo_.edges.cols();
  Index over = 0;
  for (Index e = 0; e < ne; ++e) over += edge_strain(x, e) > band ? 1 : 0;
  return ne > 0 ? static_cast<double>(over) / static_cast<double>(ne) : 0.0;
}

double ClothSystem::min_collider_distance(const Points& x) const {
  double mn = std::numeric_limits<double>::infinity();
  for (const auto& c : scene_.colliders)
    for (Index i = 0; i < n_; ++i) {
      Vec3 nrm;
      mn = std::min(mn, c.distance(x.col(i), &nrm));
    }
  return mn;
}

double ClothSystem::kinetic_energy(const Points& v) const {
  double e = 0;
  for (Index i = 0; i < n_; ++i) e += 0.5 * mass_(i) * v.col(i).squaredNorm();
  return e;
}

double ClothSystem::potential_energy(const Points& x) const {
  const auto& m = scene_.mesh;
  double e = 0;
  for (Index i = 0; i < n_; ++i) e -= mass_(i) * scene_.gravity.dot(x.col(i));
  Vec9 xl;
  for (Index t = 0; t < m.triangle_count(); ++t) {
    for (int a = 0; a < 3; ++a) xl.segment<3>(3 * a) = x.col(m.F(a, t));
    const auto& r = tri_rest_[static_cast<std::size_t>(t)];
    e += stretch_energy(xl, r, scene_.material.stretch_stiffness, HessianMode::None).energy;
    e += shear_energy(xl, r, scene_.material.shear_stiffness, HessianMode::None).energy;
  }
  Vec12 xe;
  for (std::size_t k = 0; k < topo_.interior.size(); ++k) {
    const auto& ie = topo_.interior[k];
    xe << x.col(ie.v0), x.col(ie.v1), x.col(ie.o0), x.col(ie.o1);
    e += bend_energy(xe, edge_rest_[k], scene_.material.bend_stiffness, HessianMode::None).energy;
  }
  return e;
}

}  // namespace clothmix::sim::detail
