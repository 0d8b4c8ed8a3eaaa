#pragma once
// The interactive form of synthesis (METHOD.md §4.3): a Mixer holds one decomposition and re-runs
// edits + reconstruction fast when α, β, p, the mode, the selection or the ranges change. Only the
// edited columns are recomputed (A · Δs on those columns), and velocities are integrated from the
// first changed frame; the decomposition is never repeated. Not thread-safe: one Mixer per thread.
#include <memory>
#include <vector>

#include "clothmix/synth/reconstruct.hpp"

namespace clothmix::synth {

namespace detail {
/// One term of an edited column s'_j = Σ_c κ_c ∘ s_c (s_c an unedited source column, κ_c per
/// component), as the Mixer composes apply_plan's edits.
struct SourceTerm {
  Index column = 0;   ///< global column of the unedited sources
  Eigen::VectorXd k;  ///< κ_c: one weight per component (a entries)
};
}  // namespace detail

/// What the last Mixer::update() computed, summed over motions (for tests and benchmarks).
struct MixerUpdateCost {
  Index product_components = 0;  ///< components of A used by the product A · Δ (≤ a per motion)
  Index product_columns = 0;     ///< columns the product covered
  Index column_reads = 0;        ///< data / residual columns read instead (m doubles each)
};

/// Frames of one motion whose positions changed in the last update: [begin, end).
struct ChangedFrames {
  int motion = 0;
  Index begin = 0;
  Index end = 0;
};

class Mixer {
 public:
  /// Holds `decomposition` (shared, never modified). Every motion starts as its input.
  /// `mode` and `residual` as in SynthesisOptions: the results equal synthesize()'s.
  explicit Mixer(std::shared_ptr<const Decomposition> decomposition,
                 ReconstructMode mode = ReconstructMode::Residual,
                 ResidualMode residual = ResidualMode::Follow);

  const Decomposition& decomposition() const { return *d_; }

  /// Replaces all edits (validated by check_edit now: throws UsageError, and the Mixer keeps its
  /// previous edits).
  void set_edits(std::vector<EditSpec> edits);
  /// Replaces edit `index` (< edit_count()), validated as above.
  void set_edit(std::size_t index, EditSpec edit);
  /// Cheap setters of edit `index` (validated at the next update()): α/β (std::nullopt clears),
  /// the constraint, p, the selection, the mode and the ranges.
  void set_weights(std::size_t index, std::optional<double> alpha, std::optional<double> beta,
                   bool constrain);
  void set_threshold(std::size_t index, double p);
  void set_selection(std::size_t index, SelectionSpec selection);
  void set_mode(std::size_t index, EditMode mode);
  void set_target_frames(std::size_t index, FrameRange frames);
  void set_source_frames(std::size_t index, std::size_t source, FrameRange frames);
  /// Switches the reconstruction (residual / plain) or what residual reconstruction does with
  /// the truncated residual, and re-applies the edits at once (update(); throws as it does).
  void set_reconstruct_mode(ReconstructMode mode);
  void set_residual_mode(ResidualMode mode);

  std::size_t edit_count() const { return edits_.size(); }
  const std::vector<EditSpec>& edits() const { return edits_; }
  const EditSpec& edit(std::size_t index) const { return edits_.at(index); }

  /// Re-runs the edits and the reconstruction of what changed since the last update; returns the
  /// changed frame ranges per motion (empty when nothing changed). Throws UsageError for an
  /// invalid edit (the state is then as before the call).
  std::vector<ChangedFrames> update();

  /// Current positions of `motion` (3N × F): its input until an edit changes it.
  const Frames& positions(int motion) const;
  /// The current result of `motion` as a Motion (copies the positions).
  mesh::Motion motion(int motion) const;
  /// s' (a × N) after the last update.
  const Eigen::MatrixXd& edited_sources() const { return edited_; }
  /// The plans of the last update (a symmetric swap adds its mirror right after it).
  const std::vector<EditPlan>& plans() const { return plans_; }
  /// What the last update() computed (zero when nothing changed).
  const MixerUpdateCost& last_cost() const { return cost_; }
  /// The last update as a SynthesisResult (copies).
  SynthesisResult result() const;

 private:
  void rebuild_all_positions();
  void reapply();  ///< positions back to the bases, then every edit applied again

  std::shared_ptr<const Decomposition> d_;
  ReconstructMode mode_;
  ResidualMode residual_mode_;
  std::vector<EditSpec> edits_;
  bool dirty_ = true;
  std::vector<EditPlan> plans_;
  std::vector<int> plan_edit_;
  Eigen::MatrixXd edited_;          ///< s', a × N
  std::vector<Frames> positions_;   ///< per motion, 3N × F
  std::vector<Frames> plain_base_;  ///< Plain mode: per motion, positions of A s + mean
  /// Per motion, per local column: the edited column s'_j currently applied to positions_ as
  /// terms over unedited source columns, sorted by column (empty = unedited, s'_j = s_j).
  std::vector<std::vector<std::vector<detail::SourceTerm>>> applied_;
  /// Per motion, F: the residual of each local column currently applied (ResidualMix entries;
  /// identity where nothing is applied).
  std::vector<ResidualMix> applied_mix_;
  /// The truncated residual r of `motion` (computed once, cached in residual_).
  const Eigen::MatrixXd& residual_of(int motion);
  /// Per motion, m × F: the truncated residual r (truncation_residual), computed the first time
  /// an update needs a column of it (empty until then).
  std::vector<Eigen::MatrixXd> residual_;
  /// update()'s scratch, kept between updates (only grows) so that a slider change does not map
  /// and fault in megabytes each time: the components of the change that need the product
  /// (a × range), the columns of A they use (m × ≤ a), and the running change of one column (m).
  Eigen::MatrixXd product_work_;
  Eigen::MatrixXd mixing_work_;
  Eigen::VectorXd running_;
  MixerUpdateCost cost_;
};

}  // namespace clothmix::synth
