#pragma once
// Edits of independent components, all one formula (METHOD.md §4.3):
//
//     s'_ij = a_ij · s_ij + Σ_k b^k_ij · s_{i, j'_k}
//
// for every edited target frame j, its source frame j'_k in source k, and per-component weights.
// An EditSpec says what the user wants (mode, α/β, selection, ranges); build_plan turns it into
// the explicit a, b^k and source columns (EditPlan); apply_plan evaluates the formula.
//
// Frame ranges are half-open [begin, end) of 0-based frame indices within a motion.
#include <optional>
#include <string>
#include <vector>

#include "clothmix/synth/decompose.hpp"
#include "clothmix/synth/selection.hpp"

namespace clothmix::synth {

/// A half-open range [begin, end) of 0-based frames; end = −1 means "to the motion's last frame".
struct FrameRange {
  Index begin = 0;
  Index end = -1;
  /// The range with end resolved against a motion of `frames` frames.
  FrameRange resolved(Index frames) const { return {begin, end < 0 ? frames : end}; }
  Index size() const { return end - begin; }  ///< valid once resolved
};

/// The edits of METHOD.md §4.3.
enum class EditMode {
  Swap,      ///< Shapiro et al.: selected components a = 0, b = 1 (others a = 1, b = 0)
  Add,       ///< (5): s' = s + β q s_j'   (a = 1, b = β q; β defaults to 1)
  Weighted,  ///< (11)(12) and, with a selection, (13)(14): s' = α s + β q s_j'
};

std::string to_string(EditMode mode);  ///< "swap", "add", "weighted"
/// Parses "swap", "add", "weighted" ("thresholded" is accepted as weighted); throws UsageError.
EditMode parse_edit_mode(const std::string& text);

/// How a target range maps onto a source range of a different length (n_t target frames,
/// n_s source frames, offset d = j − target.begin):
enum class RangeMapping {
  Clamp,     ///< j' = source.begin + min(d, n_s − 1): a shorter source holds its last frame, a
             ///< longer one is cut (the paper's j' = j + n for equal lengths). Default.
  Loop,      ///< j' = source.begin + (d mod n_s): a short (e.g. periodic designer) source repeats
  Resample,  ///< j' = source.begin + d (n_s − 1)/(n_t − 1), linear interpolation between the two
             ///< nearest source columns (the source is stretched to the target's length)
};

std::string to_string(RangeMapping mapping);                ///< "clamp", "loop", "resample"
RangeMapping parse_range_mapping(const std::string& text);  ///< throws UsageError

/// One source motion of an edit.
struct EditSource {
  int motion = 1;     ///< index into Decomposition::motions (must differ from the target's)
  FrameRange frames;  ///< source frames; default the whole motion
  double weight = 1;  ///< relative share of β (β_k = β w_k / Σ w); for swap, b_k = w_k / Σ w
};

/// What one edit does; see EditMode. Frames of the target outside `target_frames` are untouched.
struct EditSpec {
  int target = 0;                   ///< the motion being changed ("motion 1")
  FrameRange target_frames;         ///< edited target frames; default the whole motion
  std::vector<EditSource> sources;  ///< at least one; several sources at once are allowed
  EditMode mode = EditMode::Weighted;
  /// Weights of (11)–(14). With `constrain` give α or β and the other follows from
  /// α + p β = 1 (p = constraint_p(selection); with all components mixed this is (12),
  /// α + β = 1); giving neither means α = 0.5. Without `constrain` both are free: α defaults to
  /// 1 and β to 1. Swap ignores both; Add uses only β (default 1).
  std::optional<double> alpha;
  std::optional<double> beta;
  bool constrain = true;    ///< enforce α + p β = 1 (14) (METHOD.md §4.3 Decision)
  SelectionSpec selection;  ///< which components are mixed (q); default all
  RangeMapping mapping = RangeMapping::Clamp;
  /// Swap only: also write the target's components into the source frames (the symmetric
  /// Shapiro swap); needs exactly one source. The mirrored edit is a separate plan.
  bool symmetric = false;
};

/// The α and β an edit actually uses, after the constraint (14).
struct Weights {
  double alpha = 1;
  double beta = 0;
};

/// Resolves α, β of `spec` (see EditSpec::alpha). Throws UsageError when the constraint is on and
/// both are given inconsistently, or when the result is not finite.
Weights resolve_weights(const EditSpec& spec);

/// A source column reference, possibly interpolated: (1 − t) s[:, col0] + t s[:, col1].
struct SourceColumn {
  Index col0 = 0;  ///< global column in the decomposition
  Index col1 = 0;  ///< global column (= col0 unless Resample falls between frames)
  double t = 0;    ///< interpolation weight of col1, in [0, 1)
};

/// The explicit form of one edit: s'_ij = a_ij s_ij + Σ_k b^k_ij s_{i, j'_k}.
///   n = number of edited target frames, a = component count, K = number of sources.
struct EditPlan {
  int target = 0;                               ///< target motion
  FrameRange target_frames;                     ///< resolved [begin, end) within the target
  std::vector<Index> columns;                   ///< n global target columns, ascending
  Eigen::MatrixXd a;                            ///< a × n
  std::vector<Eigen::MatrixXd> b;               ///< K of a × n
  std::vector<std::vector<SourceColumn>> refs;  ///< K × n source columns j'_k
  std::vector<Eigen::MatrixXd> q;               ///< K of a × n selections (0/1) used for b^k
  Weights weights;                              ///< α, β actually used
  /// Factor on the truncated residual r_j = x_j − mean − A s_j of every edited target column: the
  /// a of a component that is not selected (α for Weighted, 1 for Add and Swap), so that what PCA
  /// dropped is treated like the components the selection left out (METHOD.md §4.3 Decision;
  /// ReconstructOptions::residual_scale).
  double residual = 1;
  /// ResidualMode::Follow (METHOD.md §4.3 Decision, docs/recipes.md "The truncated residual"):
  /// the part of a column outside the components, u_j = x_j − A s_j (mean + truncated residual),
  /// is mixed like one more component whose selection for source k at frame j is
  /// residual_share[k](j) = w^k_j, the share of L_Max (6) of the ranked column that the selected
  /// components carry (Σ_i q_ij |ŝ_ij| / Σ_i |ŝ_ij|; exactly 1 when every component is selected,
  /// 0 when none is): u'_j = residual_a(j) u_j + Σ_k residual_b[k](j) u_{j'_k}, with
  ///   swap:      residual_a = 1 − Σ_k σ_k w^k,  residual_b[k] = σ_k w^k
  ///   weighted:  residual_a = α,                residual_b[k] = β σ_k w^k
  ///   add:       residual_a = 1,                residual_b[k] = β σ_k w^k
  /// (σ_k = the source's share of the weights). When every component is selected at j this is
  /// the components' own a, b^k, so the edit acts on the whole column: a full swap gives the
  /// source's x_{j'} exactly and a full weighted edit α x_j + β x_{j'}.
  Eigen::VectorXd residual_a;                   ///< n
  std::vector<Eigen::VectorXd> residual_b;      ///< K of n
  std::vector<Eigen::VectorXd> residual_share;  ///< K of n: w^k_j
};

/// A problem found in an EditSpec: `key` names the part ("target", "target_frames",
/// "sources[1].frames", "alpha", "selection.p", …), `what` the problem and `expected` the fix.
struct EditProblem {
  std::string key;
  std::string what;
  std::string expected;
};

/// The first problem of `spec` for motions of `frame_counts` frames and `component_count`
/// components (−1 = unknown yet: component indices are then not checked), or nullopt.
std::optional<EditProblem> find_edit_problem(const std::vector<Index>& frame_counts,
                                             Index component_count, const EditSpec& spec);

/// Checks `spec` against the decomposition: motions exist, target ≠ sources, ranges inside the
/// motions and non-empty, selection valid (check_selection), symmetric only for a one-source
/// swap. Throws UsageError naming the edit part (e.g. "sources[0].frames: end 700 > 600 frames").
void check_edit(const Decomposition& d, const EditSpec& spec);

/// The source columns j'_k of every target frame for one source (RangeMapping), n entries.
std::vector<SourceColumn> map_frames(const Decomposition& d, int target, FrameRange target_frames,
                                     const EditSource& source, RangeMapping mapping);

/// Builds the plan of `spec` over d.model.sources (check_edit first). Selection is ranked on the
/// source frames (each source separately) or on the target frames (RankOn), per METHOD.md §4.4.
EditPlan build_plan(const Decomposition& d, const EditSpec& spec);

/// Same, ranking and reading sources from `sources` (a × N) instead of d.model.sources.
EditPlan build_plan(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& sources,
                    const EditSpec& spec);

/// The mirrored edit of a symmetric swap: target and source exchanged, ranges exchanged, rank_on
/// flipped so that the same frames are ranked. Throws UsageError unless spec is a symmetric swap.
EditSpec mirror(const EditSpec& spec);

/// Applies `plan` to the columns plan.columns of `edited` (a × N) in place, reading the target
/// term s_ij from `edited` (so edits on the same frames compose in order) and the source terms
/// s_{i,j'} from `original` (a × N, the unedited sources).
void apply_plan(const EditPlan& plan, const Eigen::Ref<const Eigen::MatrixXd>& original,
                Eigen::Ref<Eigen::MatrixXd> edited);

}  // namespace clothmix::synth
