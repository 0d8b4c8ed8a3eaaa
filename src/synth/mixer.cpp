#include "clothmix/synth/mixer.hpp"

#include <algorithm>

#include "clothmix/core/error.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

namespace {

using detail::SourceTerm;
using Terms = std::vector<SourceTerm>;

// The identity residual entries of motion `motion`'s columns.
ResidualMix identity_columns(const Decomposition& d, int motion) {
  const MotionSpan& span = d.spans[static_cast<std::size_t>(motion)];
  ResidualMix mix(static_cast<std::size_t>(span.frames));
  for (Index j = 0; j < span.frames; ++j)
    mix[static_cast<std::size_t>(j)].terms = {{span.offset + j, 1.0}};
  return mix;
}

// Adds k to the term of `column` (terms sorted by column).
void add_source_term(Terms& terms, Index column, const Eigen::Ref<const Eigen::VectorXd>& k) {
  auto it = std::lower_bound(terms.begin(), terms.end(), column,
                             [](const SourceTerm& t, Index c) { return t.column < c; });
  if (it != terms.end() && it->column == column)
    it->k += k;
  else
    terms.insert(it, SourceTerm{column, k});
}

// Per global column, s'_j as terms over unedited source columns, composed like apply_plan (the
// column's terms scale by a, the sources add b^k, split (1 − t), t for Resample); empty for the
// columns no plan edits.
std::vector<Terms> source_terms(const Decomposition& d, const std::vector<EditPlan>& plans) {
  std::vector<Terms> terms(static_cast<std::size_t>(d.column_count()));
  const Index a = d.component_count();
  for (const EditPlan& plan : plans) {
    for (std::size_t c = 0; c < plan.columns.size(); ++c) {
      const Index cc = static_cast<Index>(c);
      const Index g = plan.columns[c];
      Terms& t = terms[static_cast<std::size_t>(g)];
      if (t.empty()) t.push_back({g, Eigen::VectorXd::Ones(a)});
      for (auto& term : t) term.k.array() *= plan.a.col(cc).array();
      for (std::size_t k = 0; k < plan.b.size(); ++k) {
        const SourceColumn& r = plan.refs[k][c];
        if (r.t == 0) {
          add_source_term(t, r.col0, plan.b[k].col(cc));
        } else {
          add_source_term(t, r.col0, (1 - r.t) * plan.b[k].col(cc));
          add_source_term(t, r.col1, r.t * plan.b[k].col(cc));
        }
      }
    }
  }
  return terms;
}

// True when s'_j = s_j: no terms, or the own term all ones and every other term zero.
bool is_unedited(const Terms& terms, Index column) {
  for (const auto& t : terms) {
    if (t.column == column ? !(t.k.array() == 1).all() : !t.k.isZero(0)) return false;
  }
  return true;
}

// now − was per source column (an empty list stands for the unedited {(column, 1)}), merged by
// column, exactly zero differences dropped.
Terms term_change(const Terms& now, const Terms& was, Index column, Index a) {
  const Terms unedited{{column, Eigen::VectorXd::Ones(a)}};
  const Terms& n = now.empty() ? unedited : now;
  const Terms& w = was.empty() ? unedited : was;
  Terms out;
  std::size_t i = 0;
  std::size_t k = 0;
  while (i < n.size() || k < w.size()) {
    SourceTerm t;
    if (k == w.size() || (i < n.size() && n[i].column < w[k].column)) {
      t = n[i++];
    } else if (i == n.size() || w[k].column < n[i].column) {
      t = {w[k].column, -w[k++].k};
    } else {
      t = {n[i].column, n[i].k - w[k].k};
      ++i;
      ++k;
    }
    if (!t.k.isZero(0)) out.push_back(std::move(t));
  }
  return out;
}

// Σ weight · column terms, merged by column (sorted), exactly zero weights dropped.
std::vector<ResidualTerm> merged(std::vector<ResidualTerm> terms) {
  std::sort(terms.begin(), terms.end(),
            [](const ResidualTerm& x, const ResidualTerm& y) { return x.column < y.column; });
  std::vector<ResidualTerm> out;
  for (std::size_t i = 0; i < terms.size();) {
    double w = 0;
    std::size_t k = i;
    for (; k < terms.size() && terms[k].column == terms[i].column; ++k) w += terms[k].weight;
    if (w != 0) out.push_back({terms[i].column, w});
    i = k;
  }
  return out;
}

// The most frequent value of v (exact equality; 0 when it is as frequent or no value repeats).
double most_frequent(const Eigen::VectorXd& v) {
  std::vector<double> x(v.data(), v.data() + v.size());
  std::sort(x.begin(), x.end());
  double best = 0;
  std::size_t best_count = 1;
  std::size_t zeros = 0;
  for (std::size_t i = 0; i < x.size();) {
    std::size_t k = i;
    while (k < x.size() && x[k] == x[i]) ++k;
    if (x[i] == 0) zeros = k - i;
    if (k - i > best_count) {
      best = x[i];
      best_count = k - i;
    }
    i = k;
  }
  return zeros >= best_count ? 0.0 : best;
}

// The change of one local column's domain data since the last update, without the product:
// Σ x-weights · x_c + Σ r-weights · r_c + mean_weight · mean (+ A · the column's product part).
struct ColumnChange {
  std::vector<ResidualTerm> x;  ///< columns of the domain data d.data
  std::vector<ResidualTerm> r;  ///< columns of the truncated residual
  double mean = 0;
  bool empty() const { return x.empty() && r.empty() && mean == 0; }
};

}  // namespace

const Eigen::MatrixXd& Mixer::residual_of(int motion) {
  const std::size_t k = static_cast<std::size_t>(motion);
  if (residual_[k].size() == 0) {
    const MotionSpan& span = d_->spans[k];
    residual_[k] = truncation_residual(*d_, span.offset, span.offset + span.frames);
  }
  return residual_[k];
}

Mixer::Mixer(std::shared_ptr<const Decomposition> decomposition, ReconstructMode mode,
             ResidualMode residual)
    : d_(std::move(decomposition)), mode_(mode), residual_mode_(residual) {
  if (!d_) throw UsageError("Mixer needs a decomposition");
  edited_ = d_->model.sources;
  for (int k = 0; k < d_->motion_count(); ++k) {
    applied_.emplace_back(static_cast<std::size_t>(d_->spans[k].frames));
    applied_mix_.push_back(identity_columns(*d_, k));
  }
  residual_.resize(static_cast<std::size_t>(d_->motion_count()));
  rebuild_all_positions();
  dirty_ = false;
}

void Mixer::rebuild_all_positions() {
  positions_.clear();
  plain_base_.clear();
  for (int k = 0; k < d_->motion_count(); ++k) {
    Frames base;
    if (mode_ == ReconstructMode::Plain) {
      base = reconstruct_motion(*d_, d_->model.sources, k, {.mode = ReconstructMode::Plain}).X;
      plain_base_.push_back(base);
    } else {
      base = d_->motions[static_cast<std::size_t>(k)].X;
    }
    positions_.push_back(std::move(base));
  }
}

void Mixer::set_edits(std::vector<EditSpec> edits) {
  for (const auto& e : edits) check_edit(*d_, e);
  edits_ = std::move(edits);
  dirty_ = true;
}

void Mixer::set_edit(std::size_t index, EditSpec edit) {
  if (index >= edits_.size())
    throw UsageError("edit " + std::to_string(index) + " does not exist (" +
                     std::to_string(edits_.size()) + " edits)");
  check_edit(*d_, edit);
  edits_[index] = std::move(edit);
  dirty_ = true;
}

void Mixer::set_weights(std::size_t index, std::optional<double> alpha, std::optional<double> beta,
                        bool constrain) {
  EditSpec& e = edits_.at(index);
  e.alpha = alpha;
  e.beta = beta;
  e.constrain = constrain;
  dirty_ = true;
}

void Mixer::set_threshold(std::size_t index, double p) {
  edits_.at(index).selection.p = p;
  dirty_ = true;
}

void Mixer::set_selection(std::size_t index, SelectionSpec selection) {
  edits_.at(index).selection = std::move(selection);
  dirty_ = true;
}

void Mixer::set_mode(std::size_t index, EditMode mode) {
  edits_.at(index).mode = mode;
  dirty_ = true;
}

void Mixer::set_target_frames(std::size_t index, FrameRange frames) {
  edits_.at(index).target_frames = frames;
  dirty_ = true;
}

void Mixer::set_source_frames(std::size_t index, std::size_t source, FrameRange frames) {
  edits_.at(index).sources.at(source).frames = frames;
  dirty_ = true;
}

void Mixer::set_reconstruct_mode(ReconstructMode mode) {
  if (mode == mode_) return;
  mode_ = mode;
  reapply();
}

void Mixer::set_residual_mode(ResidualMode mode) {
  if (mode == residual_mode_) return;
  residual_mode_ = mode;
  reapply();
}

void Mixer::reapply() {
  for (auto& e : applied_)
    for (auto& t : e) t.clear();
  for (int k = 0; k < d_->motion_count(); ++k)
    applied_mix_[static_cast<std::size_t>(k)] = identity_columns(*d_, k);
  rebuild_all_positions();
  dirty_ = true;
  update();
}

std::vector<ChangedFrames> Mixer::update() {
  std::vector<ChangedFrames> changed;
  if (!dirty_) {
    cost_ = {};
    return changed;
  }
  MixerUpdateCost cost;
  const Decomposition& d = *d_;
  const Eigen::MatrixXd& s = d.model.sources;
  // Build everything first: an invalid edit throws here and leaves the state as it was.
  Eigen::MatrixXd edited = s;
  std::vector<EditPlan> plans;
  std::vector<int> plan_edit;
  for (std::size_t i = 0; i < edits_.size(); ++i) {
    std::vector<EditSpec> specs{edits_[i]};
    if (edits_[i].symmetric) {
      check_edit(d, edits_[i]);
      specs.push_back(mirror(edits_[i]));
    }
    for (const EditSpec& spec : specs) {
      EditPlan plan = build_plan(d, s, spec);
      apply_plan(plan, s, edited);
      plans.push_back(std::move(plan));
      plan_edit.push_back(static_cast<int>(i));
    }
  }
  // The truncated residual of every column after the edits (ResidualMode; METHOD.md §4.3
  // Decision), exactly as synthesize() computes it.
  const ResidualMix mix =
      mode_ == ReconstructMode::Residual ? residual_mix(d, plans, residual_mode_) : ResidualMix{};
  std::vector<Terms> terms = source_terms(d, plans);
  const Index a = d.component_count();
  const Index m = d.data.rows();
  const bool velocity = d.domain == Domain::Velocity;
  const bool residual = mode_ == ReconstructMode::Residual;
  const Eigen::MatrixXd& mixing = d.model.mixing;
  for (int k = 0; k < d.motion_count(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const MotionSpan& span = d.spans[kk];
    const Index frames = span.frames;
    // Frame 0's velocity is not used: its column stays unedited.
    const Index first = velocity ? 1 : 0;
    std::vector<Terms> now(static_cast<std::size_t>(frames));
    ResidualMix mix_now = identity_columns(d, k);
    bool unedited = true;
    for (Index j = first; j < frames; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      const Index g = span.offset + j;
      now[jj] = std::move(terms[static_cast<std::size_t>(g)]);
      if (!mix.empty()) mix_now[jj] = mix[static_cast<std::size_t>(g)];
      unedited = unedited && is_unedited(now[jj], g) && mix_now[jj].is_identity(g);
    }
    const std::vector<Terms>& was = applied_[kk];
    const ResidualMix& mix_was = applied_mix_[kk];
    // The change of every column since the last update: a part that is the same for all
    // components of a source column (δκ_c = v) needs no product, A (v s_c) = v (x_c − mean − r_c)
    // (the PCA part of the data), and its −v r_c usually cancels the residual's own change; the
    // rest is A · (δκ ∘ s_c), accumulated in product_work_ (a × F).
    const std::size_t nf = static_cast<std::size_t>(frames);
    std::vector<ColumnChange> change(nf);
    std::vector<Terms> dks(nf);                      // per column: δκ, the change of its terms
    std::vector<std::vector<ResidualTerm>> drs(nf);  // and the change of its residual entry
    std::vector<char> touched(nf, 0);
    for (Index j = first; j < frames; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      const Index g = span.offset + j;
      const bool same_mix = mix_now[jj] == mix_was[jj];
      if (now[jj].empty() && was[jj].empty() && same_mix) continue;
      touched[jj] = 1;
      dks[jj] = term_change(now[jj], was[jj], g, a);
      if (!same_mix) {
        std::vector<ResidualTerm> dr;
        for (const auto& t : mix_now[jj].terms) dr.push_back(t);
        for (const auto& t : mix_was[jj].terms) dr.push_back({t.column, -t.weight});
        drs[jj] = merged(std::move(dr));
        change[jj].mean = mix_now[jj].mean_weight - mix_was[jj].mean_weight;
      }
    }
    // The uniform part v of each δκ: either only where δκ is constant (a weighted edit with every
    // component selected), or its most frequent value (a p change under per-interval selection:
    // Δβ on every component selected before and after, so only the few that changed need the
    // product). The most frequent value costs the source's data and residual columns where the
    // constant would not; the cheaper of the two by the cost of this update: product rows ×
    // product columns, plus 8 per data or residual column read (measured: reading a column
    // costs about as much as 8 components of A · Δ).
    std::vector<std::vector<double>> modes(nf);
    bool use_mode = false;
    {
      std::vector<char> rows_c(static_cast<std::size_t>(a), 0);
      std::vector<char> rows_m(static_cast<std::size_t>(a), 0);
      double reads_c = 0;
      double reads_m = 0;
      double cols_c = 0;
      double cols_m = 0;
      for (Index j = first; j < frames; ++j) {
        const std::size_t jj = static_cast<std::size_t>(j);
        if (!touched[jj]) continue;
        bool product_c = false;
        bool product_m = false;
        for (const SourceTerm& t : dks[jj]) {
          const bool constant = residual && (t.k.array() == t.k(0)).all();
          const double v = residual ? most_frequent(t.k) : 0.0;
          modes[jj].push_back(v);
          if (constant) {
            reads_c += 2;
          } else {
            product_c = true;
            for (Index i = 0; i < a; ++i)
              if (t.k(i) != 0) rows_c[static_cast<std::size_t>(i)] = 1;
          }
          if (v != 0) reads_m += 2;
          for (Index i = 0; i < a; ++i) {
            if (t.k(i) != v) {
              rows_m[static_cast<std::size_t>(i)] = 1;
              product_m = true;
            }
          }
        }
        cols_c += product_c ? 1 : 0;
        cols_m += product_m ? 1 : 0;
      }
      const auto count = [](const std::vector<char>& r) {
        return static_cast<double>(std::count(r.begin(), r.end(), 1));
      };
      use_mode = count(rows_m) * cols_m + 8 * reads_m < count(rows_c) * cols_c + 8 * reads_c;
    }
    if (product_work_.rows() != a || product_work_.cols() < frames) product_work_.resize(a, frames);
    product_work_.leftCols(frames).setZero();
    std::vector<char> used(static_cast<std::size_t>(a), 0);
    Index lo = frames;  // changed columns [lo, hi)
    Index hi = 0;
    Index plo = frames;  // columns with a product part [plo, phi)
    Index phi = 0;
    for (Index j = first; j < frames; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      if (!touched[jj]) continue;
      ColumnChange& ch = change[jj];
      std::vector<ResidualTerm>& dr = drs[jj];
      auto col = product_work_.col(j);
      bool product = false;
      for (std::size_t ti = 0; ti < dks[jj].size(); ++ti) {
        const SourceTerm& t = dks[jj][ti];
        const bool constant = residual && (t.k.array() == t.k(0)).all();
        const double v = use_mode ? modes[jj][ti] : constant ? t.k(0) : 0.0;
        if (v != 0) {
          ch.x.push_back({t.column, v});
          // Subtract v from r_c's weight in place, so that an equal residual change cancels to
          // exactly zero.
          auto it = std::lower_bound(dr.begin(), dr.end(), t.column,
                                     [](const ResidualTerm& x, Index c) { return x.column < c; });
          if (it != dr.end() && it->column == t.column)
            it->weight -= v;
          else
            dr.insert(it, {t.column, -v});
          ch.mean -= v;
        }
        if (!(t.k.array() == v).all()) {
          col.array() += (t.k.array() - v) * s.col(t.column).array();
          product = true;
        }
      }
      for (const auto& t : dr)
        if (t.weight != 0) ch.r.push_back(t);
      if (product) {
        product = false;
        for (Index i = 0; i < a; ++i) {
          if (col(i) != 0) {
            used[static_cast<std::size_t>(i)] = 1;
            product = true;
          }
        }
      }
      if (!product && ch.empty()) continue;
      lo = std::min(lo, j);
      hi = j + 1;
      if (product) {
        plo = std::min(plo, j);
        phi = j + 1;
      }
    }
    if (lo >= hi) {
      applied_[kk] = std::move(now);
      applied_mix_[kk] = std::move(mix_now);
      continue;  // this motion did not change
    }
    Frames& pos = positions_[kk];
    Index changed_hi = hi;
    if (unedited) {
      // Back to the unedited motion: restore it exactly rather than subtracting.
      const Frames& base = mode_ == ReconstructMode::Plain ? plain_base_[kk] : d.motions[kk].X;
      pos.rightCols(frames - lo) = base.rightCols(frames - lo);
      changed_hi = frames;
    } else {
      // The product part, on the components it uses: A · Δ over [plo, phi) (its running sum in
      // the velocity domain, whose last column then moves every later frame).
      Eigen::VectorXd product_tail;
      if (phi > plo) {
        auto delta = product_work_.middleCols(plo, phi - plo);
        if (velocity)
          for (Index j = 1; j < delta.cols(); ++j) delta.col(j) += delta.col(j - 1);
        std::vector<Index> rows;
        for (Index i = 0; i < a; ++i)
          if (used[static_cast<std::size_t>(i)]) rows.push_back(i);
        cost.product_components += static_cast<Index>(rows.size());
        cost.product_columns += phi - plo;
        auto target = pos.middleCols(plo, phi - plo);
        if (static_cast<Index>(rows.size()) == a) {
          target.noalias() += mixing * delta;
          if (velocity && phi < frames) product_tail = mixing * delta.col(delta.cols() - 1);
        } else {
          const Index u = static_cast<Index>(rows.size());
          if (mixing_work_.rows() != m || mixing_work_.cols() < u) mixing_work_.resize(m, u);
          Eigen::MatrixXd sub(u, delta.cols());
          for (Index i = 0; i < u; ++i) {
            mixing_work_.col(i) = mixing.col(rows[static_cast<std::size_t>(i)]);
            sub.row(i) = delta.row(rows[static_cast<std::size_t>(i)]);
          }
          target.noalias() += mixing_work_.leftCols(u) * sub;
          if (velocity && phi < frames)
            product_tail = mixing_work_.leftCols(u) * sub.col(sub.cols() - 1);
        }
      }
      // One pass over the changed columns for the rest: the change of each column (its data,
      // residual and mean terms), summed as it goes in the velocity domain, added to the
      // positions; then the accumulated offset on every later frame.
      if (running_.size() != m) running_.resize(m);
      auto& run = running_;
      run.setZero();
      bool live = false;
      for (Index j = lo; j < hi; ++j) {
        const ColumnChange& ch = change[static_cast<std::size_t>(j)];
        if (!velocity) {
          if (ch.empty()) continue;
          run.setZero();
        }
        if (velocity && j == phi && product_tail.size() > 0) {
          run += product_tail;
          live = true;
        }
        cost.column_reads += static_cast<Index>(ch.x.size() + ch.r.size());
        for (const auto& t : ch.x) run.noalias() += t.weight * d.data.col(t.column);
        for (const auto& t : ch.r) {
          const ColumnRef ref = d.column_ref(t.column);
          run.noalias() += t.weight * residual_of(ref.motion).col(ref.frame);
        }
        if (ch.mean != 0) run.noalias() += ch.mean * d.model.mean;
        live = live || !ch.empty();
        if (live) pos.col(j) += run;
      }
      if (velocity && hi < frames) {
        if (phi == hi && product_tail.size() > 0) {
          run += product_tail;
          live = true;
        }
        if (live) {
          pos.rightCols(frames - hi).colwise() += run;
          changed_hi = frames;
        }
      }
    }
    applied_[kk] = std::move(now);
    applied_mix_[kk] = std::move(mix_now);
    changed.push_back({k, lo, changed_hi});
  }
  cost_ = cost;
  edited_ = std::move(edited);
  plans_ = std::move(plans);
  plan_edit_ = std::move(plan_edit);
  dirty_ = false;
  return changed;
}

const Frames& Mixer::positions(int motion) const {
  return positions_.at(static_cast<std::size_t>(motion));
}

mesh::Motion Mixer::motion(int motion) const {
  const mesh::Motion& input = d_->motions.at(static_cast<std::size_t>(motion));
  mesh::Motion out;
  out.mesh = input.mesh;
  out.fps = input.fps;
  out.start_frame = input.start_frame;
  out.name = input.name.empty() ? std::string("mixed") : input.name + "_mixed";
  out.X = positions_[static_cast<std::size_t>(motion)];
  return out;
}

SynthesisResult Mixer::result() const {
  SynthesisResult r;
  r.edited_sources = edited_;
  r.plans = plans_;
  r.plan_edit = plan_edit_;
  if (mode_ == ReconstructMode::Residual)
    r.residual_mix = residual_mix(*d_, plans_, residual_mode_);
  r.residual_scale = own_residual_weights(*d_, r.residual_mix);
  for (int k = 0; k < d_->motion_count(); ++k) {
    bool edited = false;
    for (const auto& p : plans_) edited = edited || p.target == k;
    if (!edited) continue;
    r.edited_motions.push_back(k);
    r.motions.push_back(motion(k));
  }
  return r;
}

}  // namespace clothmix::synth
