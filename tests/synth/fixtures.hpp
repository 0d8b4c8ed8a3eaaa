#pragma once
// Small hand-made motions and models for the synth tests.
#include <vector>

#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/synth/decompose.hpp"

namespace clothmix::synth::testing {

/// A 2 × 2 grid (4 vertices, m = 12).
inline mesh::TriMesh small_mesh() {
  return mesh::make_grid({.nx = 2, .ny = 2, .width = 1.0, .height = 1.0});
}

/// A random-walk motion of `mesh` over `frames` frames.
inline mesh::Motion random_motion(const mesh::TriMesh& mesh, Index frames, std::uint64_t seed,
                                  const std::string& name) {
  Rng rng(seed);
  mesh::Motion m;
  m.mesh = mesh;
  m.name = name;
  m.X.resize(3 * mesh.vertex_count(), frames);
  for (Index r = 0; r < m.X.rows(); ++r) m.X(r, 0) = mesh.V.reshaped()(r);
  for (Index j = 1; j < frames; ++j)
    for (Index r = 0; r < m.X.rows(); ++r) m.X(r, j) = m.X(r, j - 1) + 0.01 * rng.normal();
  return m;
}

/// An exact (untruncated, a = m) or truncated hand-made model of x: a random well-conditioned
/// mixing A (m × a) and s = A⁺ (x − mean).
inline ica::IcaModel hand_model(const Eigen::MatrixXd& x, Index a, std::uint64_t seed) {
  Rng rng(seed);
  const Index m = x.rows();
  ica::IcaModel model;
  model.mean = x.rowwise().mean();
  model.mixing.resize(m, a);
  for (Index i = 0; i < m; ++i)
    for (Index k = 0; k < a; ++k) model.mixing(i, k) = rng.normal() + (i == k ? 4.0 : 0.0);
  const Eigen::MatrixXd pinv = model.mixing.completeOrthogonalDecomposition().pseudoInverse();
  model.unmixing = pinv;
  model.sources = pinv * (x.colwise() - model.mean);
  return model;
}

/// Motions of lengths `frames` over the small mesh, decomposed by a hand-made model.
inline Decomposition hand_decomposition(const std::vector<Index>& frames, Domain domain,
                                        Index components = 12, std::uint64_t seed = 7) {
  const mesh::TriMesh mesh = small_mesh();
  std::vector<mesh::Motion> motions;
  for (std::size_t k = 0; k < frames.size(); ++k)
    motions.push_back(random_motion(mesh, frames[k], seed + 11 * k, "m" + std::to_string(k)));
  const Eigen::MatrixXd x = concatenate(motions, domain);
  return make_decomposition(std::move(motions), domain, hand_model(x, components, seed + 101));
}

}  // namespace clothmix::synth::testing
