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

struct ReconstructOptions {
  ReconstructMode mode = ReconstructMode::Residual;
};

/// The domain data x' (m × F) of motion `motion` from edited sources `edited` (a × N):
/// Residual updates only the columns where `edited` differs from d.model.sources.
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
  ProgressCallback progress;
};

/// Everything a list of edits produced.
struct SynthesisResult {
  Eigen::MatrixXd edited_sources;     ///< s', a × N (equal to s outside the edited columns)
  std::vector<EditPlan> plans;        ///< applied in order; a symmetric swap adds its mirror
  std::vector<int> plan_edit;         ///< per plan: index of the EditSpec it came from
  std::vector<int> edited_motions;    ///< motions changed by some plan, ascending
  std::vector<mesh::Motion> motions;  ///< per edited motion (same order): the reconstruction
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
