#pragma once
// Selecting components by a threshold p (METHOD.md §4.4): per frame, eqs. (6)–(8), and per
// interval, eqs. (9) or (10). A selection q is a × n with entries 0 or 1 (component × frame).
#include <string>
#include <vector>

#include "clothmix/core/types.hpp"

namespace clothmix::synth {

/// How the components mixed at each edited frame are chosen.
enum class SelectionMode {
  All,          ///< every component (q = 1): the plain weighted / swap edits
  PerFrame,     ///< eqs. (6)–(8) at every edited frame
  PerInterval,  ///< eqs. (9)/(10) over intervals of the edited range
  Components,   ///< an explicit list of component indices (e.g. Shapiro swap of chosen ones)
};

/// The per-interval score S(i) (METHOD.md §4.4).
enum class IntervalMeasure {
  Abs,      ///< S(i) = Σ_j |s_ij|   (9)
  Squared,  ///< S_2(i) = Σ_j s_ij² (10)
};

/// Which frames' components are ranked (METHOD.md §4.4 Decision; default source).
enum class RankOn {
  Source,  ///< the source frame j' (each source ranked on its own frames)
  Target,  ///< the target frame j (one ranking shared by all sources)
};

std::string to_string(SelectionMode mode);  ///< "all", "per_frame", "per_interval", "components"
std::string to_string(IntervalMeasure measure);  ///< "abs", "squared"
std::string to_string(RankOn rank_on);           ///< "source", "target"
/// Parsers of the strings above; throw UsageError listing the accepted values.
SelectionMode parse_selection_mode(const std::string& text);
IntervalMeasure parse_interval_measure(const std::string& text);
RankOn parse_rank_on(const std::string& text);

struct SelectionSpec {
  SelectionMode mode = SelectionMode::All;
  double p = 0.9;  ///< threshold fraction in (0, 1]; the paper finds 0.7–0.95 works
  IntervalMeasure measure = IntervalMeasure::Abs;  ///< per interval: (9) or (10)
  RankOn rank_on = RankOn::Source;                 ///< METHOD.md §4.4 Decision
  /// Per interval: split the edited range into intervals of this many frames (the last one may
  /// be shorter); 0 = the whole range is one interval (METHOD.md §4.4 Decision).
  Index split = 0;
  std::vector<int> components;  ///< for Components: 0-based component indices
  /// Solo, on top of any mode: when non-empty, components not listed are never mixed (their rows
  /// of q are 0). 0-based indices.
  std::vector<int> solo;
  /// Mute, on top of any mode (and of solo): the listed components are never mixed (rows of q
  /// are 0). 0-based indices.
  std::vector<int> mute;
};

/// Throws UsageError when p is not in (0, 1], split < 0, or a component index (components, solo,
/// mute) is not in [0, a).
void check_selection(const SelectionSpec& spec, Index component_count);

/// The n largest |s_i| of one column such that L_n > p · L_Max (eqs. 6–8): returns a 0/1 vector
/// of the column's size. n is the smallest count with Σ_{k≤n} ŝ_k > p Σ_i |s_i|; with p = 1 (or
/// rounding) n is capped at the number of components. Ties are broken by the lower component
/// index (stable sort), so the result is deterministic. A column of zeros selects nothing.
Eigen::VectorXd select_top(const Eigen::Ref<const Eigen::VectorXd>& scores, double p);

/// Per-frame selection (6)–(8) of every column of `s` (a × n): q is a × n.
Eigen::MatrixXd select_per_frame(const Eigen::Ref<const Eigen::MatrixXd>& s, double p);

/// Per-interval selection (9)/(10) over the columns of `s` (a × n), split into intervals of
/// `split` columns (0 = one interval): within an interval every column gets the same selection,
/// chosen on S(i) (9) or S_2(i) (10) by select_top. q is a × n.
Eigen::MatrixXd select_per_interval(const Eigen::Ref<const Eigen::MatrixXd>& s, double p,
                                    IntervalMeasure measure, Index split = 0);

/// q (a × n) for `spec` over the ranked columns `s` (a × n, already the frames chosen by rank_on).
/// All → ones; Components → ones on the listed rows; PerFrame / PerInterval as above; then the
/// rows outside a non-empty `solo` and the rows in `mute` are set to 0.
Eigen::MatrixXd select(const Eigen::Ref<const Eigen::MatrixXd>& s, const SelectionSpec& spec);

/// The p that enters the constraint α + p β = 1 (14): spec.p for PerFrame / PerInterval, 1 for
/// All and Components (then (14) is (12), α + β = 1).
double constraint_p(const SelectionSpec& spec);

}  // namespace clothmix::synth
