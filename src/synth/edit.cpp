#include "clothmix/synth/edit.hpp"

#include <algorithm>
#include <cmath>

#include "clothmix/core/error.hpp"

namespace clothmix::synth {

std::string to_string(EditMode mode) {
  switch (mode) {
    case EditMode::Swap:
      return "swap";
    case EditMode::Add:
      return "add";
    case EditMode::Weighted:
      return "weighted";
  }
  return "weighted";
}

EditMode parse_edit_mode(const std::string& text) {
  if (text == "swap") return EditMode::Swap;
  if (text == "add") return EditMode::Add;
  if (text == "weighted" || text == "thresholded") return EditMode::Weighted;
  throw UsageError("unknown edit mode '" + text +
                   "' (expected swap, add, weighted or thresholded)");
}

std::string to_string(RangeMapping mapping) {
  switch (mapping) {
    case RangeMapping::Clamp:
      return "clamp";
    case RangeMapping::Loop:
      return "loop";
    case RangeMapping::Resample:
      return "resample";
  }
  return "clamp";
}

RangeMapping parse_range_mapping(const std::string& text) {
  if (text == "clamp") return RangeMapping::Clamp;
  if (text == "loop") return RangeMapping::Loop;
  if (text == "resample") return RangeMapping::Resample;
  throw UsageError("unknown mapping '" + text + "' (expected clamp, loop or resample)");
}

namespace {

std::string num(double v) {
  std::string s = std::to_string(v);
  // trim trailing zeros of std::to_string's fixed format
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s;
}

std::optional<EditProblem> check_range(const std::string& key, FrameRange range, Index frames,
                                       const std::string& motion) {
  const FrameRange r = range.resolved(frames);
  if (r.begin < 0) {
    return EditProblem{key, "begins at frame " + std::to_string(r.begin), "frames ≥ 0"};
  }
  if (r.end > frames) {
    return EditProblem{key,
                       "ends at frame " + std::to_string(r.end) + " but motion " + motion +
                           " has " + std::to_string(frames) + " frames",
                       "a half-open range [begin, end) with end ≤ " + std::to_string(frames)};
  }
  if (r.end <= r.begin) {
    return EditProblem{
        key, "is empty ([" + std::to_string(r.begin) + ", " + std::to_string(r.end) + "))",
        "begin < end"};
  }
  return std::nullopt;
}

}  // namespace

std::optional<EditProblem> find_edit_problem(const std::vector<Index>& frame_counts,
                                             Index component_count, const EditSpec& spec) {
  const int motions = static_cast<int>(frame_counts.size());
  if (spec.target < 0 || spec.target >= motions) {
    return EditProblem{"target", "motion " + std::to_string(spec.target) + " does not exist",
                       "one of the " + std::to_string(motions) + " motions"};
  }
  if (auto p = check_range("target_frames", spec.target_frames, frame_counts[spec.target],
                           std::to_string(spec.target)))
    return p;
  if (spec.sources.empty()) return EditProblem{"sources", "no source", "at least one source"};
  double weight_sum = 0;
  for (std::size_t k = 0; k < spec.sources.size(); ++k) {
    const EditSource& src = spec.sources[k];
    const std::string key = "sources[" + std::to_string(k) + "]";
    if (src.motion < 0 || src.motion >= motions) {
      return EditProblem{key + ".motion",
                         "motion " + std::to_string(src.motion) + " does not exist",
                         "one of the " + std::to_string(motions) + " motions"};
    }
    if (src.motion == spec.target) {
      return EditProblem{key + ".motion", "is the target motion itself",
                         "a source motion other than the target"};
    }
    if (auto p = check_range(key + ".frames", src.frames, frame_counts[src.motion],
                             std::to_string(src.motion)))
      return p;
    if (!std::isfinite(src.weight) || src.weight < 0) {
      return EditProblem{key + ".weight", "weight " + num(src.weight), "a finite weight ≥ 0"};
    }
    weight_sum += src.weight;
  }
  if (!(weight_sum > 0))
    return EditProblem{"sources", "all source weights are 0", "a positive total weight"};
  const SelectionSpec& sel = spec.selection;
  if (!(sel.p > 0 && sel.p <= 1))
    return EditProblem{"selection.p", "p = " + num(sel.p), "0 < p ≤ 1 (e.g. 0.9)"};
  if (sel.split < 0)
    return EditProblem{"selection.split", "split = " + std::to_string(sel.split), "≥ 0 frames"};
  if (sel.mode == SelectionMode::Components) {
    if (sel.components.empty())
      return EditProblem{"selection.components", "empty list", "at least one component index"};
    for (int c : sel.components) {
      if (c < 0 || (component_count >= 0 && c >= component_count)) {
        return EditProblem{
            "selection.components", "component " + std::to_string(c) + " does not exist",
            component_count >= 0 ? "indices 0 … " + std::to_string(component_count - 1)
                                 : "indices ≥ 0"};
      }
    }
  }
  for (const auto* list : {&sel.solo, &sel.mute}) {
    for (int c : *list) {
      if (c < 0 || (component_count >= 0 && c >= component_count)) {
        return EditProblem{list == &sel.solo ? "selection.solo" : "selection.mute",
                           "component " + std::to_string(c) + " does not exist",
                           component_count >= 0
                               ? "indices 0 … " + std::to_string(component_count - 1)
                               : "indices ≥ 0"};
      }
    }
  }
  if (spec.alpha && !std::isfinite(*spec.alpha))
    return EditProblem{"alpha", "α is not finite", "a finite number"};
  if (spec.beta && !std::isfinite(*spec.beta))
    return EditProblem{"beta", "β is not finite", "a finite number"};
  if (spec.mode == EditMode::Weighted && spec.constrain && spec.alpha && spec.beta) {
    const double p = constraint_p(sel);
    if (std::abs(*spec.alpha + p * *spec.beta - 1) > 1e-9) {
      return EditProblem{"beta",
                         "α = " + num(*spec.alpha) + " and β = " + num(*spec.beta) +
                             " break α + p β = 1 (p = " + num(p) + ")",
                         "only α or only β, or constrain = false"};
    }
  }
  if (spec.symmetric) {
    if (spec.mode != EditMode::Swap)
      return EditProblem{"symmetric", "only a swap can be symmetric", "mode = swap"};
    if (spec.sources.size() != 1)
      return EditProblem{"symmetric",
                         "a symmetric swap has " + std::to_string(spec.sources.size()) + " sources",
                         "exactly one source"};
  }
  return std::nullopt;
}

void check_edit(const Decomposition& d, const EditSpec& spec) {
  std::vector<Index> frames;
  for (const auto& span : d.spans) frames.push_back(span.frames);
  if (auto p = find_edit_problem(frames, d.component_count(), spec)) {
    throw UsageError("edit " + p->key + ": " + p->what +
                     (p->expected.empty() ? "" : " (expected " + p->expected + ")"));
  }
}

Weights resolve_weights(const EditSpec& spec) {
  Weights w;
  switch (spec.mode) {
    case EditMode::Swap:
      return {0, 1};
    case EditMode::Add:
      return {1, spec.beta.value_or(1.0)};
    case EditMode::Weighted:
      break;
  }
  if (!spec.constrain) {
    w.alpha = spec.alpha.value_or(1.0);
    w.beta = spec.beta.value_or(1.0);
  } else {
    const double p = constraint_p(spec.selection);
    if (spec.alpha && spec.beta) {
      if (std::abs(*spec.alpha + p * *spec.beta - 1) > 1e-9) {
        throw UsageError("α = " + num(*spec.alpha) + " and β = " + num(*spec.beta) +
                         " break α + p β = 1 (expected only α or only β, or constrain = false)");
      }
      w = {*spec.alpha, *spec.beta};
    } else if (spec.alpha) {
      w = {*spec.alpha, (1 - *spec.alpha) / p};  // (14)
    } else if (spec.beta) {
      w = {1 - p * *spec.beta, *spec.beta};  // (14)
    } else {
      w = {0.5, 0.5 / p};
    }
  }
  if (!std::isfinite(w.alpha) || !std::isfinite(w.beta))
    throw UsageError("α, β are not finite (expected finite weights)");
  return w;
}

std::vector<SourceColumn> map_frames(const Decomposition& d, int target, FrameRange target_frames,
                                     const EditSource& source, RangeMapping mapping) {
  const FrameRange t = target_frames.resolved(d.spans.at(target).frames);
  const FrameRange s = source.frames.resolved(d.spans.at(source.motion).frames);
  const Index nt = t.size();
  const Index ns = s.size();
  std::vector<SourceColumn> refs(static_cast<std::size_t>(std::max<Index>(nt, 0)));
  for (Index k = 0; k < nt; ++k) {
    SourceColumn ref;
    Index f = s.begin;
    switch (mapping) {
      case RangeMapping::Clamp:
        f = s.begin + std::min(k, ns - 1);
        break;
      case RangeMapping::Loop:
        f = s.begin + k % ns;
        break;
      case RangeMapping::Resample: {
        const double pos = nt > 1 ? static_cast<double>(k) * static_cast<double>(ns - 1) /
                                        static_cast<double>(nt - 1)
                                  : 0.0;
        const Index lo = std::min<Index>(static_cast<Index>(std::floor(pos)), ns - 1);
        const double frac = pos - static_cast<double>(lo);
        f = s.begin + lo;
        if (frac > 1e-12 && lo + 1 < ns) {
          ref.col1 = d.column(source.motion, f + 1);
          ref.t = frac;
        }
        break;
      }
    }
    ref.col0 = d.column(source.motion, f);
    if (ref.t == 0) ref.col1 = ref.col0;
    refs[static_cast<std::size_t>(k)] = ref;
  }
  return refs;
}

namespace {

Eigen::MatrixXd gather(const Eigen::Ref<const Eigen::MatrixXd>& s,
                       const std::vector<SourceColumn>& refs) {
  Eigen::MatrixXd out(s.rows(), static_cast<Index>(refs.size()));
  for (std::size_t c = 0; c < refs.size(); ++c) {
    const SourceColumn& r = refs[c];
    if (r.t == 0)
      out.col(static_cast<Index>(c)) = s.col(r.col0);
    else
      out.col(static_cast<Index>(c)) = (1 - r.t) * s.col(r.col0) + r.t * s.col(r.col1);
  }
  return out;
}

/// w_j = Σ_i q_ij |ŝ_ij| / Σ_i |ŝ_ij| per column of the ranked frames ŝ (a × n): the share of
/// L_Max (6) that the selected components carry; exactly 1 (0) when every (no) component is
/// selected, the fraction of selected components when the column is zero.
Eigen::VectorXd selected_share(const Eigen::Ref<const Eigen::MatrixXd>& ranked,
                               const Eigen::MatrixXd& q) {
  Eigen::VectorXd w(q.cols());
  for (Index c = 0; c < q.cols(); ++c) {
    const auto qc = q.col(c);
    if (qc.minCoeff() >= 1) {
      w(c) = 1;
    } else if (qc.maxCoeff() <= 0) {
      w(c) = 0;
    } else {
      const double total = ranked.col(c).cwiseAbs().sum();
      w(c) = total > 0 ? qc.cwiseProduct(ranked.col(c).cwiseAbs()).sum() / total
                       : qc.sum() / static_cast<double>(qc.size());
    }
  }
  return w;
}

}  // namespace

EditPlan build_plan(const Decomposition& d, const EditSpec& spec) {
  return build_plan(d, d.model.sources, spec);
}

EditPlan build_plan(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& sources,
                    const EditSpec& spec) {
  check_edit(d, spec);
  EditPlan plan;
  plan.target = spec.target;
  plan.target_frames = spec.target_frames.resolved(d.spans[spec.target].frames);
  plan.weights = resolve_weights(spec);
  const Index n = plan.target_frames.size();
  const Index a = sources.rows();
  plan.columns.resize(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k)
    plan.columns[static_cast<std::size_t>(k)] = d.column(spec.target, plan.target_frames.begin + k);

  double weight_sum = 0;
  for (const auto& src : spec.sources) weight_sum += src.weight;

  Eigen::MatrixXd q_target;
  if (spec.selection.rank_on == RankOn::Target) {
    q_target = select(sources.middleCols(d.column(spec.target, plan.target_frames.begin), n),
                      spec.selection);
  }
  plan.residual = spec.mode == EditMode::Weighted ? plan.weights.alpha : 1.0;
  plan.a = Eigen::MatrixXd::Constant(a, n, plan.residual);
  plan.residual_a = Eigen::VectorXd::Constant(n, plan.residual);
  for (const auto& src : spec.sources) {
    plan.refs.push_back(map_frames(d, spec.target, spec.target_frames, src, spec.mapping));
    const bool on_target = spec.selection.rank_on == RankOn::Target;
    const Eigen::MatrixXd ranked = on_target
                                       ? Eigen::MatrixXd(sources.middleCols(
                                             d.column(spec.target, plan.target_frames.begin), n))
                                       : gather(sources, plan.refs.back());
    Eigen::MatrixXd q = on_target ? q_target : select(ranked, spec.selection);
    // The residual's selection (EditPlan::residual_share): the share of L_Max of the ranked frame
    // that the selected components carry.
    Eigen::VectorXd w = selected_share(ranked, q);
    const double share = src.weight / weight_sum;
    switch (spec.mode) {
      case EditMode::Swap:
        plan.a -= share * q;  // a = 1 − Σ_k w_k q^k: selected components are replaced
        plan.b.push_back(share * q);
        plan.residual_a -= share * w;
        plan.residual_b.push_back(share * w);
        break;
      case EditMode::Add:
      case EditMode::Weighted:
        plan.b.push_back(plan.weights.beta * share * q);
        plan.residual_b.push_back(plan.weights.beta * share * w);
        break;
    }
    plan.q.push_back(std::move(q));
    plan.residual_share.push_back(std::move(w));
  }
  return plan;
}

EditSpec mirror(const EditSpec& spec) {
  if (spec.mode != EditMode::Swap || !spec.symmetric || spec.sources.size() != 1)
    throw UsageError("only a symmetric swap with one source has a mirror");
  EditSpec m = spec;
  m.target = spec.sources[0].motion;
  m.target_frames = spec.sources[0].frames;
  m.sources = {EditSource{spec.target, spec.target_frames, 1.0}};
  m.selection.rank_on = spec.selection.rank_on == RankOn::Source ? RankOn::Target : RankOn::Source;
  m.symmetric = false;
  return m;
}

void apply_plan(const EditPlan& plan, const Eigen::Ref<const Eigen::MatrixXd>& original,
                Eigen::Ref<Eigen::MatrixXd> edited) {
  for (std::size_t c = 0; c < plan.columns.size(); ++c) {
    const Index j = plan.columns[c];
    const Index cc = static_cast<Index>(c);
    // Element-wise, so updating the column in place is safe (j is a target column, never a
    // source column of the same plan).
    edited.col(j).array() *= plan.a.col(cc).array();
    for (std::size_t k = 0; k < plan.b.size(); ++k) {
      const SourceColumn& r = plan.refs[k][c];
      if (r.t == 0) {
        edited.col(j).array() += plan.b[k].col(cc).array() * original.col(r.col0).array();
      } else {
        edited.col(j).array() +=
            plan.b[k].col(cc).array() *
            ((1 - r.t) * original.col(r.col0).array() + r.t * original.col(r.col1).array());
      }
    }
  }
}

}  // namespace clothmix::synth
