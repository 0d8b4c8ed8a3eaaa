#pragma once
// Private helpers of the synth module.
#include "clothmix/synth/decompose.hpp"

namespace clothmix::synth::detail {

/// make_decomposition with the concatenated data already computed.
Decomposition assemble(std::vector<mesh::Motion> motions, Domain domain, Eigen::MatrixXd data,
                       ica::IcaModel model);

}  // namespace clothmix::synth::detail

namespace clothmix::synth::detail {

/// Columns [begin, end) (within motion `motion`) where `edited` differs from the model's sources;
/// begin == end when none.
std::pair<Index, Index> changed_columns(const Decomposition& d,
                                        const Eigen::Ref<const Eigen::MatrixXd>& edited,
                                        int motion);

/// Residual reconstruction of positions in place: `positions` (3N × F) holds the input motion on
/// entry; adds the effect of A Δs over local columns [begin, end) — in the velocity domain
/// integrated, so frames ≥ end move by the accumulated offset; frame 0's velocity is ignored.
/// `delta_s` is a × (end − begin).
void add_residual(const Decomposition& d, int motion, Index begin, Index end,
                  const Eigen::Ref<const Eigen::MatrixXd>& delta_s, Frames& positions);

}  // namespace clothmix::synth::detail
