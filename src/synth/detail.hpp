#pragma once
// Private helpers of the synth module.
#include <functional>

#include "clothmix/synth/decompose.hpp"
#include "clothmix/synth/reconstruct.hpp"

namespace clothmix::synth::detail {

/// make_decomposition with the concatenated data already computed.
Decomposition assemble(std::vector<mesh::Motion> motions, Domain domain, Eigen::MatrixXd data,
                       ica::IcaModel model);

}  // namespace clothmix::synth::detail

namespace clothmix::synth::detail {

/// Columns [begin, end) (within motion `motion`) where `edited` differs from the model's sources
/// or the residual `mix` (N entries, or empty = identity) is not the identity; begin == end when
/// none.
std::pair<Index, Index> changed_columns(const Decomposition& d,
                                        const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                        const ResidualMix& mix = {});

/// Adds weight · r_column (the truncated residual of global column `column`) to `out`.
using AddResidual =
    std::function<void(Index column, double weight, Eigen::Ref<Eigen::VectorXd> out)>;

/// Adds to `out` the change of a column's data when its residual entry goes from `was` to `now`:
/// Σ_now w_t r_{c_t} − Σ_was w_t r_{c_t} + (μ_now − μ_was) mean, the terms of one column merged
/// so each residual column is read once (and not at all when its weight does not change). With
/// `was` the identity {(j, 1)}, 0 this is the change from the unedited column j.
void add_residual_change(const Decomposition& d, const ResidualColumn& now,
                         const ResidualColumn& was, const AddResidual& add,
                         Eigen::Ref<Eigen::VectorXd> out);

/// The change of the domain data of motion `motion` over its local columns [begin, end):
/// A (s'_j − s_j) + the residual change (residual_delta) (m × (end − begin)); `mix` as above.
Eigen::MatrixXd data_delta(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& edited,
                           int motion, Index begin, Index end, const ResidualMix& mix);

/// Adds a change of the domain data (m × (end − begin), local columns [begin, end)) to positions
/// (3N × F) in place: directly (position domain) or integrated (velocity domain: frame 0's
/// velocity is ignored, frames ≥ end move by the accumulated offset).
void add_data_delta(const Decomposition& d, Index begin, Index end,
                    const Eigen::Ref<const Eigen::MatrixXd>& delta_x, Frames& positions);

}  // namespace clothmix::synth::detail
