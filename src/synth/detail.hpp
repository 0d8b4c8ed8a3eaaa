#pragma once
// Private helpers of the synth module.
#include "clothmix/synth/decompose.hpp"

namespace clothmix::synth::detail {

/// make_decomposition with the concatenated data already computed.
Decomposition assemble(std::vector<mesh::Motion> motions, Domain domain, Eigen::MatrixXd data,
                       ica::IcaModel model);

}  // namespace clothmix::synth::detail

namespace clothmix::synth::detail {

/// Columns [begin, end) (within motion `motion`) where `edited` differs from the model's sources
/// or the residual factor `residual_scale` (N entries, or empty = all 1) is not 1; begin == end
/// when none.
std::pair<Index, Index> changed_columns(const Decomposition& d,
                                        const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                        const Eigen::VectorXd& residual_scale = {});

/// The change of the domain data of motion `motion` over its local columns [begin, end):
/// A (s'_j − s_j) + (ρ_j − 1) r_j (m × (end − begin)); `residual_scale` as above.
Eigen::MatrixXd data_delta(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& edited,
                           int motion, Index begin, Index end,
                           const Eigen::VectorXd& residual_scale);

/// Adds a change of the domain data (m × (end − begin), local columns [begin, end)) to positions
/// (3N × F) in place: directly (position domain) or integrated (velocity domain: frame 0's
/// velocity is ignored, frames ≥ end move by the accumulated offset).
void add_data_delta(const Decomposition& d, Index begin, Index end,
                    const Eigen::Ref<const Eigen::MatrixXd>& delta_x, Frames& positions);

}  // namespace clothmix::synth::detail
