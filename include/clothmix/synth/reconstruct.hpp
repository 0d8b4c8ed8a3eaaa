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
  /// Default: x'_j = x_j + A (s'_j − s_j) + (ρ_j − 1) r_j, with ρ_j the edit's factor for the
  /// components it does not select (EditPlan::residual: α for weighted edits, 1 for add and swap).
  /// The dropped part is treated like a non-selected component; equal to Kept when ρ = 1 and to
  /// A s' + mean when nothing was truncated.
  Scaled,
  Kept,  ///< x'_j = x_j + A (s'_j − s_j): r_j at full weight whatever α is
};

std::string to_string(ResidualMode mode);                   ///< "scaled", "kept"
ResidualMode parse_residual_mode(const std::string& text);  ///< throws UsageError

struct ReconstructOptions {
  ReconstructMode mode = ReconstructMode::Residual;
  /// Residual mode: per global column (N entries) the factor ρ_j on the truncated residual r_j
  /// (ResidualMode::Scaled); empty = 1 everywhere (r kept). synthesize() fills it from the plans.
  Eigen::VectorXd residual_scale;
};

/// Per global column (N), the product of EditPlan::residual over the plans that edit it (1 for
/// columns no plan edits).
Eigen::VectorXd residual_scale(const Decomposition& d, const std::vector<EditPlan>& plans);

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
  ResidualMode residual = ResidualMode::Scaled;             ///< residual reconstruction only
  ProgressCallback progress;
};

/// Everything a list of edits produced.
struct SynthesisResult {
  Eigen::MatrixXd edited_sources;     ///< s', a × N (equal to s outside the edited columns)
  std::vector<EditPlan> plans;        ///< applied in order; a symmetric swap adds its mirror
  std::vector<int> plan_edit;         ///< per plan: index of the EditSpec it came from
  std::vector<int> edited_motions;    ///< motions changed by some plan, ascending
  std::vector<mesh::Motion> motions;  ///< per edited motion (same order): the reconstruction
  /// Per global column (N), the factor ρ_j applied to the truncated residual (residual_scale();
  /// all 1 with ResidualMode::Kept or plain reconstruction).
  Eigen::VectorXd residual_scale;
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
