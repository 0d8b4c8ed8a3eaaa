#include "clothmix/synth/selection.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "clothmix/core/error.hpp"

namespace clothmix::synth {

std::string to_string(SelectionMode mode) {
  switch (mode) {
    case SelectionMode::All:
      return "all";
    case SelectionMode::PerFrame:
      return "per_frame";
    case SelectionMode::PerInterval:
      return "per_interval";
    case SelectionMode::Components:
      return "components";
  }
  return "all";
}

std::string to_string(IntervalMeasure measure) {
  return measure == IntervalMeasure::Abs ? "abs" : "squared";
}

std::string to_string(RankOn rank_on) { return rank_on == RankOn::Source ? "source" : "target"; }

SelectionMode parse_selection_mode(const std::string& text) {
  if (text == "all") return SelectionMode::All;
  if (text == "per_frame") return SelectionMode::PerFrame;
  if (text == "per_interval") return SelectionMode::PerInterval;
  if (text == "components") return SelectionMode::Components;
  throw UsageError("unknown selection '" + text +
                   "' (expected all, per_frame, per_interval or components)");
}

IntervalMeasure parse_interval_measure(const std::string& text) {
  if (text == "abs") return IntervalMeasure::Abs;
  if (text == "squared") return IntervalMeasure::Squared;
  throw UsageError("unknown measure '" + text + "' (expected abs or squared)");
}

RankOn parse_rank_on(const std::string& text) {
  if (text == "source") return RankOn::Source;
  if (text == "target") return RankOn::Target;
  throw UsageError("unknown rank_on '" + text + "' (expected source or target)");
}

void check_selection(const SelectionSpec& spec, Index component_count) {
  if (!(spec.p > 0 && spec.p <= 1)) {
    throw UsageError("selection threshold p = " + std::to_string(spec.p) +
                     " (expected 0 < p ≤ 1, e.g. 0.9)");
  }
  if (spec.split < 0)
    throw UsageError("split = " + std::to_string(spec.split) + " (expected ≥ 0 frames)");
  if (spec.mode == SelectionMode::Components) {
    if (spec.components.empty())
      throw UsageError("selection 'components' with an empty component list");
    for (int c : spec.components) {
      if (c < 0 || c >= component_count) {
        throw UsageError("component " + std::to_string(c) + " does not exist (expected 0 … " +
                         std::to_string(component_count - 1) + ")");
      }
    }
  }
  for (const auto* list : {&spec.solo, &spec.mute}) {
    for (int c : *list) {
      if (c < 0 || c >= component_count) {
        throw UsageError(std::string(list == &spec.solo ? "solo" : "mute") + ": component " +
                         std::to_string(c) + " does not exist (expected 0 … " +
                         std::to_string(component_count - 1) + ")");
      }
    }
  }
}

Eigen::VectorXd select_top(const Eigen::Ref<const Eigen::VectorXd>& scores, double p) {
  const Index a = scores.size();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(a);
  const double total = scores.sum();  // L_Max (6) / S_Max
  if (!(total > 0)) return q;
  std::vector<Index> order(static_cast<std::size_t>(a));
  std::iota(order.begin(), order.end(), Index{0});
  // (7): decreasing order; ties keep the lower component index first.
  std::stable_sort(order.begin(), order.end(),
                   [&](Index i, Index j) { return scores(i) > scores(j); });
  const double threshold = p * total;
  double accumulated = 0;  // L_n (8)
  for (Index i : order) {
    q(i) = 1;
    accumulated += scores(i);
    if (accumulated > threshold) break;
  }
  return q;
}

Eigen::MatrixXd select_per_frame(const Eigen::Ref<const Eigen::MatrixXd>& s, double p) {
  Eigen::MatrixXd q(s.rows(), s.cols());
  Eigen::VectorXd scores(s.rows());
  for (Index j = 0; j < s.cols(); ++j) {
    scores = s.col(j).cwiseAbs();
    q.col(j) = select_top(scores, p);
  }
  return q;
}

Eigen::MatrixXd select_per_interval(const Eigen::Ref<const Eigen::MatrixXd>& s, double p,
                                    IntervalMeasure measure, Index split) {
  Eigen::MatrixXd q(s.rows(), s.cols());
  const Index n = s.cols();
  const Index length = split > 0 ? split : std::max<Index>(n, 1);
  for (Index begin = 0; begin < n; begin += length) {
    const Index count = std::min(length, n - begin);
    const auto block = s.middleCols(begin, count);
    const Eigen::VectorXd scores = measure == IntervalMeasure::Abs
                                       ? Eigen::VectorXd(block.cwiseAbs().rowwise().sum())  // (9)
                                       : Eigen::VectorXd(block.array().square().rowwise().sum());
    const Eigen::VectorXd chosen = select_top(scores, p);
    q.middleCols(begin, count) = chosen.replicate(1, count);
  }
  return q;
}

namespace {

Eigen::MatrixXd select_by_mode(const Eigen::Ref<const Eigen::MatrixXd>& s,
                               const SelectionSpec& spec) {
  switch (spec.mode) {
    case SelectionMode::All:
      return Eigen::MatrixXd::Ones(s.rows(), s.cols());
    case SelectionMode::Components: {
      Eigen::MatrixXd q = Eigen::MatrixXd::Zero(s.rows(), s.cols());
      for (int c : spec.components)
        if (c >= 0 && c < s.rows()) q.row(c).setOnes();
      return q;
    }
    case SelectionMode::PerFrame:
      return select_per_frame(s, spec.p);
    case SelectionMode::PerInterval:
      return select_per_interval(s, spec.p, spec.measure, spec.split);
  }
  return Eigen::MatrixXd::Ones(s.rows(), s.cols());
}

}  // namespace

Eigen::MatrixXd select(const Eigen::Ref<const Eigen::MatrixXd>& s, const SelectionSpec& spec) {
  Eigen::MatrixXd q = select_by_mode(s, spec);
  if (!spec.solo.empty()) {
    for (Index i = 0; i < q.rows(); ++i) {
      if (std::find(spec.solo.begin(), spec.solo.end(), static_cast<int>(i)) == spec.solo.end())
        q.row(i).setZero();
    }
  }
  for (int c : spec.mute)
    if (c >= 0 && c < q.rows()) q.row(c).setZero();
  return q;
}

double constraint_p(const SelectionSpec& spec) {
  return spec.mode == SelectionMode::PerFrame || spec.mode == SelectionMode::PerInterval ? spec.p
                                                                                         : 1.0;
}

}  // namespace clothmix::synth
