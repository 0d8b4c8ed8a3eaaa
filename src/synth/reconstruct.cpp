#include "clothmix/synth/reconstruct.hpp"

#include <algorithm>
#include <set>

#include "clothmix/core/error.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

std::string to_string(ReconstructMode mode) {
  return mode == ReconstructMode::Residual ? "residual" : "plain";
}

ReconstructMode parse_reconstruct_mode(const std::string& text) {
  if (text == "residual") return ReconstructMode::Residual;
  if (text == "plain") return ReconstructMode::Plain;
  throw UsageError("unknown reconstruction '" + text + "' (expected residual or plain)");
}

std::string to_string(ResidualMode mode) {
  switch (mode) {
    case ResidualMode::Follow:
      return "follow";
    case ResidualMode::Scaled:
      return "scaled";
    case ResidualMode::Kept:
      return "kept";
  }
  return "follow";
}

ResidualMode parse_residual_mode(const std::string& text) {
  if (text == "follow") return ResidualMode::Follow;
  if (text == "scaled") return ResidualMode::Scaled;
  if (text == "kept") return ResidualMode::Kept;
  throw UsageError("unknown residual mode '" + text + "' (expected follow, scaled or kept)");
}

namespace {

// Adds weight · r_column to the terms (merging a repeated column).
void add_term(std::vector<ResidualTerm>& terms, Index column, double weight) {
  if (weight == 0) return;
  for (auto& t : terms) {
    if (t.column == column) {
      t.weight += weight;
      return;
    }
  }
  terms.push_back({column, weight});
}

ResidualMix identity_mix(const Decomposition& d) {
  ResidualMix mix(static_cast<std::size_t>(d.column_count()));
  for (Index j = 0; j < d.column_count(); ++j) mix[static_cast<std::size_t>(j)].terms = {{j, 1.0}};
  return mix;
}

// The mix ReconstructOptions asks for: residual_mix, else residual_scale as ρ_j r_j, else none.
ResidualMix options_mix(const Decomposition& d, const ReconstructOptions& options) {
  if (!options.residual_mix.empty()) return options.residual_mix;
  if (options.residual_scale.size() != d.column_count()) return {};
  ResidualMix mix = identity_mix(d);
  for (Index j = 0; j < d.column_count(); ++j)
    mix[static_cast<std::size_t>(j)].terms[0].weight = options.residual_scale(j);
  return mix;
}

}  // namespace

ResidualMix residual_mix(const Decomposition& d, const std::vector<EditPlan>& plans,
                         ResidualMode mode) {
  if (mode == ResidualMode::Kept || plans.empty()) return {};
  ResidualMix mix = identity_mix(d);
  for (const EditPlan& plan : plans) {
    for (std::size_t c = 0; c < plan.columns.size(); ++c) {
      ResidualColumn& col = mix[static_cast<std::size_t>(plan.columns[c])];
      if (mode == ResidualMode::Scaled) {
        for (auto& t : col.terms) t.weight *= plan.residual;
        continue;
      }
      // Follow (METHOD.md §4.3 Decision): u' = ρ u'_prev + Σ_k c^k u_{j'_k} with u = mean + r,
      // so the terms scale by ρ, gain c^k r_{j'_k}, and 1 + μ' = ρ (1 + μ) + Σ_k c^k.
      const Index cc = static_cast<Index>(c);
      const double rho = plan.residual_a.size() > cc ? plan.residual_a(cc) : plan.residual;
      for (auto& t : col.terms) t.weight *= rho;
      double sum_c = 0;
      for (std::size_t k = 0; k < plan.residual_b.size(); ++k) {
        const double ck = plan.residual_b[k](cc);
        const SourceColumn& r = plan.refs[k][c];
        add_term(col.terms, r.col0, ck * (1 - r.t));
        if (r.t != 0) add_term(col.terms, r.col1, ck * r.t);
        sum_c += ck;
      }
      col.mean_weight = rho * (1 + col.mean_weight) + sum_c - 1;
    }
  }
  return mix;
}

Eigen::VectorXd residual_scale(const Decomposition& d, const std::vector<EditPlan>& plans) {
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(d.column_count());
  for (const auto& plan : plans)
    for (Index j : plan.columns) rho(j) *= plan.residual;
  return rho;
}

Eigen::VectorXd own_residual_weights(const Decomposition& d, const ResidualMix& mix) {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(d.column_count());
  if (static_cast<Index>(mix.size()) != d.column_count()) return w;
  for (Index j = 0; j < d.column_count(); ++j) {
    double own = 0;
    for (const auto& t : mix[static_cast<std::size_t>(j)].terms)
      if (t.column == j) own += t.weight;
    w(j) = own;
  }
  return w;
}

Eigen::MatrixXd truncation_residual(const Decomposition& d, Index begin, Index end) {
  Eigen::MatrixXd r = d.data.middleCols(begin, end - begin);
  r.colwise() -= d.model.mean;
  r.noalias() -= d.model.mixing * d.model.sources.middleCols(begin, end - begin);
  return r;
}

std::pair<Index, Index> detail::changed_columns(const Decomposition& d,
                                                const Eigen::Ref<const Eigen::MatrixXd>& edited,
                                                int motion, const ResidualMix& mix) {
  const MotionSpan& span = d.spans.at(static_cast<std::size_t>(motion));
  Index begin = span.frames;
  Index end = 0;
  const bool mixed = static_cast<Index>(mix.size()) == d.column_count();
  for (Index j = 0; j < span.frames; ++j) {
    const Index g = span.offset + j;
    if (edited.col(g) != d.model.sources.col(g) ||
        (mixed && !mix[static_cast<std::size_t>(g)].is_identity(g))) {
      begin = std::min(begin, j);
      end = j + 1;
    }
  }
  if (end <= begin) return {0, 0};
  return {begin, end};
}

void detail::add_residual_change(const Decomposition& d, const ResidualColumn& now,
                                 const ResidualColumn& was, const AddResidual& add,
                                 Eigen::Ref<Eigen::VectorXd> out) {
  std::vector<ResidualTerm> terms;
  terms.reserve(now.terms.size() + was.terms.size());
  for (const auto& t : now.terms) terms.push_back(t);
  for (const auto& t : was.terms) terms.push_back({t.column, -t.weight});
  std::sort(terms.begin(), terms.end(),
            [](const ResidualTerm& a, const ResidualTerm& b) { return a.column < b.column; });
  for (std::size_t i = 0; i < terms.size();) {
    double w = 0;
    std::size_t k = i;
    for (; k < terms.size() && terms[k].column == terms[i].column; ++k) w += terms[k].weight;
    if (w != 0) add(terms[i].column, w, out);
    i = k;
  }
  const double mean_weight = now.mean_weight - was.mean_weight;
  if (mean_weight != 0) out.noalias() += mean_weight * d.model.mean;
}

Eigen::MatrixXd detail::data_delta(const Decomposition& d,
                                   const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                   Index begin, Index end, const ResidualMix& mix) {
  const Index g = d.spans.at(static_cast<std::size_t>(motion)).offset + begin;
  const Index n = end - begin;
  Eigen::MatrixXd delta =
      d.model.mixing * (edited.middleCols(g, n) - d.model.sources.middleCols(g, n));
  if (static_cast<Index>(mix.size()) == d.column_count()) {
    const auto add = [&](Index c, double w, Eigen::Ref<Eigen::VectorXd> out) {
      out.noalias() += w * truncation_residual(d, c, c + 1).col(0);
    };
    for (Index j = 0; j < n; ++j) {
      const ResidualColumn& col = mix[static_cast<std::size_t>(g + j)];
      if (col.is_identity(g + j)) continue;
      const ResidualColumn unedited{{ResidualTerm{g + j, 1.0}}, 0.0};
      add_residual_change(d, col, unedited, add, delta.col(j));
    }
  }
  return delta;
}

void detail::add_data_delta(const Decomposition& d, Index begin, Index end,
                            const Eigen::Ref<const Eigen::MatrixXd>& delta_x, Frames& positions) {
  if (end <= begin) return;
  const Index frames = positions.cols();
  if (d.domain == Domain::Position) {
    positions.middleCols(begin, end - begin) += delta_x;
    return;
  }
  // Velocity domain: p'_j = p_j + Σ_{k ≤ j} Δx_k (frame 0's velocity is not used).
  const Index first = std::max<Index>(begin, 1);
  if (first >= end) return;
  Eigen::VectorXd running = Eigen::VectorXd::Zero(delta_x.rows());
  for (Index j = first; j < end; ++j) {
    running += delta_x.col(j - begin);
    positions.col(j) += running;
  }
  if (end < frames) positions.rightCols(frames - end).colwise() += running;
}

Eigen::MatrixXd reconstruct_data(const Decomposition& d,
                                 const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                 const ReconstructOptions& options) {
  const MotionSpan& span = d.spans.at(static_cast<std::size_t>(motion));
  if (options.mode == ReconstructMode::Plain) {
    Eigen::MatrixXd x = d.model.mixing * edited.middleCols(span.offset, span.frames);
    x.colwise() += d.model.mean;
    return x;
  }
  Eigen::MatrixXd x = d.data.middleCols(span.offset, span.frames);
  const ResidualMix mix = options_mix(d, options);
  const auto [begin, end] = detail::changed_columns(d, edited, motion, mix);
  if (end > begin) {
    x.middleCols(begin, end - begin) += detail::data_delta(d, edited, motion, begin, end, mix);
  }
  return x;
}

Frames to_positions(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& data,
                    int motion) {
  const mesh::Motion& input = d.motions.at(static_cast<std::size_t>(motion));
  if (d.domain == Domain::Position) return data;
  return mesh::from_velocities(data, input.X.col(0));
}

mesh::Motion reconstruct_motion(const Decomposition& d,
                                const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                const ReconstructOptions& options) {
  const mesh::Motion& input = d.motions.at(static_cast<std::size_t>(motion));
  mesh::Motion out;
  out.mesh = input.mesh;
  out.fps = input.fps;
  out.start_frame = input.start_frame;
  out.name = input.name.empty() ? std::string("mixed") : input.name + "_mixed";
  if (options.mode == ReconstructMode::Plain) {
    out.X = to_positions(d, reconstruct_data(d, edited, motion, options), motion);
    return out;
  }
  // Residual: start from the input positions and add the (integrated) change of the changed
  // columns, so frames before the first edited one stay exactly as they were.
  out.X = input.X;
  const ResidualMix mix = options_mix(d, options);
  const auto [begin, end] = detail::changed_columns(d, edited, motion, mix);
  if (end > begin) {
    detail::add_data_delta(d, begin, end, detail::data_delta(d, edited, motion, begin, end, mix),
                           out.X);
  }
  return out;
}

const mesh::Motion* SynthesisResult::find(int motion) const {
  for (std::size_t k = 0; k < edited_motions.size(); ++k)
    if (edited_motions[k] == motion) return &motions[k];
  return nullptr;
}

Eigen::MatrixXd SynthesisResult::selection(std::size_t plan) const {
  const EditPlan& p = plans.at(plan);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(p.a.rows(), p.a.cols());
  for (const auto& qk : p.q) q = q.cwiseMax(qk);
  return q;
}

SynthesisResult synthesize(const Decomposition& d, const std::vector<EditSpec>& edits,
                           const SynthesisOptions& options) {
  SynthesisResult result;
  result.edited_sources = d.model.sources;
  std::set<int> edited;
  for (std::size_t i = 0; i < edits.size(); ++i) {
    report_progress(
        options.progress,
        {.stage = "edit",
         .fraction = static_cast<double>(i) / static_cast<double>(edits.size()),
         .detail = "edit " + std::to_string(i + 1) + "/" + std::to_string(edits.size())});
    std::vector<EditSpec> specs{edits[i]};
    if (edits[i].symmetric) specs.push_back(mirror(edits[i]));
    for (const EditSpec& spec : specs) {
      EditPlan plan = build_plan(d, d.model.sources, spec);
      apply_plan(plan, d.model.sources, result.edited_sources);
      edited.insert(plan.target);
      result.plans.push_back(std::move(plan));
      result.plan_edit.push_back(static_cast<int>(i));
    }
  }
  ReconstructOptions reconstruct{.mode = options.reconstruct};
  if (options.reconstruct == ReconstructMode::Residual) {
    result.residual_mix = residual_mix(d, result.plans, options.residual);
    reconstruct.residual_mix = result.residual_mix;
  }
  result.residual_scale = own_residual_weights(d, result.residual_mix);
  std::size_t done = 0;
  for (int motion : edited) {
    report_progress(options.progress,
                    {.stage = "reconstruct",
                     .fraction = static_cast<double>(done++) / static_cast<double>(edited.size()),
                     .detail = "motion " + std::to_string(motion)});
    result.edited_motions.push_back(motion);
    result.motions.push_back(reconstruct_motion(d, result.edited_sources, motion, reconstruct));
  }
  return result;
}

}  // namespace clothmix::synth
