#pragma once
// Reconstruction of motions from edited sources (METHOD.md §4.3 eq. 4 and Decision), and the
// one-shot synthesis: edit plans + reconstruction.
#include <string>
#include <vector>

#include "clothmix/core/progress.hpp"
#include "clothmix/synth/edit.hpp"

namespace clothmix::synth {

/// METHOD.md §4.3 Decision (default residual).
enum class ReconstructMode {
  Residual,  ///< x'_j = x_j + A (s'_j − s_j): keeps what PCA truncation dropped
  Plain,     ///< x' = A s' + mean (eq. 4), every column of the motion
};

std::string to_string(ReconstructMode mode);                      ///< "residual", "plain"
ReconstructMode parse_reconstruct_mode(const std::string& text);  ///< throws UsageError

/// What residual reconstruction does with the truncated residual r_j = x_j − mean − A s_j (the
/// part of column j that PCA reduction dropped) of an edited column (METHOD.md §4.3 Decision).
enum class ResidualMode {
  /// Default: the part of the column outside the components, u_j = x_j − A s_j = mean + r_j, is
  /// mixed by the edit like one more component (EditPlan::residual_a, residual_b: its selection is
  /// the share of L_Max (6) the selected components carry, 1 when all are selected):
  ///   x'_j = x_j + A (s'_j − s_j) + (u'_j − u_j),  u'_j = ρ_j u_j + Σ_k c^k_j u_{j'_k}.
  /// When every component is selected at j this is x'_j = a x_j + Σ_k b^k x_{j'_k}: a full swap
  /// gives the source motion exactly, truncated or not. Reproduces the input for α = 1, β = 0.
  Follow,
  /// The previous default: x'_j = x_j + A (s'_j − s_j) + (ρ_j − 1) r_j, with ρ_j the edit's factor
  /// for the components it does not select (EditPlan::residual: α for weighted edits, 1 for add
  /// and swap).
  /// The dropped part is treated like a non-selected component; equal to Kept when ρ = 1 and to
  /// A s' + mean when nothing was truncated.
  Scaled,
  Kept,  ///< x'_j = x_j + A (s'_j − s_j): r_j at full weight whatever α is
};

std::string to_string(ResidualMode mode);                   ///< "follow", "scaled", "kept"
ResidualMode parse_residual_mode(const std::string& text);  ///< throws UsageError

/// One term of an edited column's truncated residual: weight · r[:, column].
struct ResidualTerm {
  Index column = 0;  ///< global column
  double weight = 1;
  bool operator==(const ResidualTerm&) const = default;
};

/// The truncated residual of one edited column j after the edits, as a change of its domain
/// data: Σ_t weight_t r_{column_t} − r_j + mean_weight · mean. Unedited: {(j, 1)}, 0.
struct ResidualColumn {
  std::vector<ResidualTerm> terms;
  double mean_weight = 0;
  bool operator==(const ResidualColumn&) const = default;
  bool is_identity(Index column) const {
    return mean_weight == 0 && terms.size() == 1 && terms[0].column == column &&
           terms[0].weight == 1;
  }
};

/// Per global column (N entries, or empty = nothing changes): what residual reconstruction does
/// with the truncated residual (ResidualMode).
using ResidualMix = std::vector<ResidualColumn>;

struct ReconstructOptions {
  ReconstructMode mode = ReconstructMode::Residual;
  /// Residual mode: per global column (N entries) the factor ρ_j on the truncated residual r_j
  /// (ResidualMode::Scaled); empty = 1 everywhere (r kept). Ignored when residual_mix is set.
  Eigen::VectorXd residual_scale;
  /// Residual mode: the residual of every column (residual_mix()); empty = use residual_scale.
  /// synthesize() fills it from the plans.
  ResidualMix residual_mix;
};

/// Per global column (N), the product of EditPlan::residual over the plans that edit it (1 for
/// columns no plan edits).
Eigen::VectorXd residual_scale(const Decomposition& d, const std::vector<EditPlan>& plans);

/// Per global column (N), the weight of its own truncated residual r_j in `mix` (1 where `mix` is
/// empty).
Eigen::VectorXd own_residual_weights(const Decomposition& d, const ResidualMix& mix);

/// The residual of every global column after `plans` (in order, as apply_plan composes them;
/// source terms read the unedited residual) for `mode`: Kept → empty; Scaled → ρ_j r_j
/// (residual_scale); Follow → u'_j = ρ u_j + Σ_k c^k u_{j'_k} per plan (EditPlan::residual_a,
/// residual_b; Resample splits a source term between its two columns), written as residual terms
/// and a mean weight.
ResidualMix residual_mix(const Decomposition& d, const std::vector<EditPlan>& plans,
                         ResidualMode mode);

/// The truncated residual r = x − mean 1ᵀ − A s over global columns [begin, end): m × (end −
/// begin); zero (to rounding) when no component was dropped.
Eigen::MatrixXd truncation_residual(const Decomposition& d, Index begin, Index end);

/// The domain data x' (m × F) of motion `motion` from edited sources `edited` (a × N):
/// Residual updates only the columns where `edited` differs from d.model.sources or the residual
/// factor (options.residual_scale) is not 1.
Eigen::MatrixXd reconstruct_data(const Decomposition& d,
                                 const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                 const ReconstructOptions& options = {});

/// Positions (3N × F) from domain data of motion `motion`: in the velocity domain integrated from
/// the target motion's first frame (p'_0 = p_0, p'_j = p'_{j−1} + v'_j; mesh::from_velocities).
/// In the velocity domain an edit of frames [b, e) therefore leaves frames < b exactly as they
/// were, and shifts frames ≥ e by the displacement accumulated over the edit.
Frames to_positions(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& data,
                    int motion);

/// The edited motion `motion` (mesh, fps, start frame and name of the input; name + "_mixed").
mesh::Motion reconstruct_motion(const Decomposition& d,
                                const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                const ReconstructOptions& options = {});

struct SynthesisOptions {
  ReconstructMode reconstruct = ReconstructMode::Residual;  ///< METHOD.md §4.3 Decision
  ResidualMode residual = ResidualMode::Follow;             ///< residual reconstruction only
  ProgressCallback progress;
};

/// Everything a list of edits produced.
struct SynthesisResult {
  Eigen::MatrixXd edited_sources;     ///< s', a × N (equal to s outside the edited columns)
  std::vector<EditPlan> plans;        ///< applied in order; a symmetric swap adds its mirror
  std::vector<int> plan_edit;         ///< per plan: index of the EditSpec it came from
  std::vector<int> edited_motions;    ///< motions changed by some plan, ascending
  std::vector<mesh::Motion> motions;  ///< per edited motion (same order): the reconstruction
  /// Per global column (N), the weight of the column's own truncated residual r_j after the
  /// edits (ρ_j; all 1 with ResidualMode::Kept or plain reconstruction).
  Eigen::VectorXd residual_scale;
  /// The residual of every column (residual_mix(); empty with Kept or plain reconstruction).
  ResidualMix residual_mix;
  /// The reconstruction of `motion`, or nullptr when it was not edited.
  const mesh::Motion* find(int motion) const;
  /// q of plan `plan` as a × n (the union over its sources: 1 where any source mixes i at j).
  Eigen::MatrixXd selection(std::size_t plan) const;
};

/// Builds and applies every edit in order (later edits of the same frames compose on the earlier
/// result; source terms always read the original s), then reconstructs every edited motion.
/// Throws UsageError from check_edit.
SynthesisResult synthesize(const Decomposition& d, const std::vector<EditSpec>& edits,
                           const SynthesisOptions& options = {});

}  // namespace clothmix::synth
