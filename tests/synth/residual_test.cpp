// The truncated residual follows the selected weights (ResidualMode::Follow, METHOD.md §4.3
// Decision; docs/recipes.md "The truncated residual"): with every component selected an edit acts
// on the whole column, x'_j = a x_j + Σ_k b^k x_{j'_k}, truncated or not; with some selected the
// part outside the components, u_j = x_j − A s_j, is mixed by the selected share of L_Max (6).
#include <gtest/gtest.h>

#include "clothmix/synth/mixer.hpp"
#include "clothmix/synth/reconstruct.hpp"
#include "synth/fixtures.hpp"

namespace clothmix::synth {
namespace {

using testing::hand_decomposition;

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// u = x − A s over global columns [begin, end).
Eigen::MatrixXd outside(const Decomposition& d, Index begin, Index end) {
  return d.data.middleCols(begin, end - begin) -
         d.model.mixing * d.model.sources.middleCols(begin, end - begin);
}

EditSpec full_swap(Index begin = 0, Index end = -1) {
  EditSpec e;
  e.mode = EditMode::Swap;
  e.target_frames = {begin, end};
  e.sources = {EditSource{1, {begin, end}, 1.0}};
  return e;
}

TEST(ResidualFollow, FullSwapWithTruncationReproducesTheSource) {
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    // 4 of 12 components: most of the data is in the truncated residual.
    const Decomposition d = hand_decomposition({14, 14}, domain, /*components=*/4);
    ASSERT_GT(max_abs(truncation_residual(d, 0, 28)), 1e-3);
    const SynthesisResult r = synthesize(d, {full_swap()});
    // Both motions start from the rest pose, so in the velocity domain too the swap of every
    // frame is motion 1 exactly.
    EXPECT_LE(max_abs(r.motions[0].X - d.motions[1].X), 1e-12) << to_string(domain);
    // The previous rules leave the target's residual in place: far from the source.
    for (ResidualMode old : {ResidualMode::Scaled, ResidualMode::Kept}) {
      const SynthesisResult o = synthesize(d, {full_swap()}, {.residual = old});
      EXPECT_GT(max_abs(o.motions[0].X - d.motions[1].X), 1e-3) << to_string(old);
    }
    // A swap of a range: inside it the data is the source's, outside the target's.
    const SynthesisResult part = synthesize(d, {full_swap(4, 10)});
    const Eigen::MatrixXd x =
        reconstruct_data(d, part.edited_sources, 0, {.residual_mix = part.residual_mix});
    for (Index j = 0; j < 14; ++j) {
      const Eigen::VectorXd expect = j >= 4 && j < 10 ? d.data.col(14 + j) : d.data.col(j);
      EXPECT_LE(max_abs(x.col(j) - expect), 1e-12) << j;
    }
    if (domain == Domain::Position) {
      EXPECT_LE(max_abs(part.motions[0].X.middleCols(4, 6) - d.motions[1].X.middleCols(4, 6)),
                1e-12);
      EXPECT_EQ(part.motions[0].X.col(3), d.motions[0].X.col(3));
    }
  }
}

TEST(ResidualFollow, FullWeightedIsTheWeightedSumOfTheColumns) {
  // Three motions, two sources with shares 1/4 and 3/4: x'_j = α x_j + β (¼ x_j' + ¾ x_j'').
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    const Decomposition d = hand_decomposition({12, 12, 12}, domain, /*components=*/5);
    for (const auto& [alpha, beta, constrain] :
         {std::tuple{0.3, 0.7, true}, std::tuple{1.0, 1.0, false}, std::tuple{0.6, 1.3, false}}) {
      EditSpec e;
      e.target_frames = {2, 10};
      e.sources = {EditSource{1, {1, 9}, 1.0}, EditSource{2, {3, 11}, 3.0}};
      e.alpha = alpha;
      e.beta = constrain ? std::nullopt : std::optional<double>(beta);
      e.constrain = constrain;
      const SynthesisResult r = synthesize(d, {e});
      ASSERT_DOUBLE_EQ(r.plans[0].weights.beta, beta);
      const Eigen::MatrixXd x =
          reconstruct_data(d, r.edited_sources, 0, {.residual_mix = r.residual_mix});
      for (Index j = 0; j < 12; ++j) {
        const bool edited = j >= 2 && j < 10;
        const Eigen::VectorXd expect =
            edited ? Eigen::VectorXd(alpha * d.data.col(j) + beta * (0.25 * d.data.col(12 + j - 1) +
                                                                     0.75 * d.data.col(24 + j + 1)))
                   : Eigen::VectorXd(d.data.col(j));
        EXPECT_LE(max_abs(x.col(j) - expect), 1e-12) << alpha << " " << beta << " frame " << j;
      }
      // The positions integrate the same data.
      EXPECT_LE(max_abs(r.motions[0].X - to_positions(d, x, 0)), 1e-11);
    }
  }
}

TEST(ResidualFollow, PartialSelectionMixesTheOutsidePartByTheSelectedShare) {
  // A swap of components {0, 2} of 4, ranked on the source: the residual's selection is
  // w_j = (|s_0j'| + |s_2j'|) / Σ_i |s_ij'|, and u'_j = (1 − w_j) u_j + w_j u_j'.
  const Decomposition d = hand_decomposition({10, 10}, Domain::Position, /*components=*/4);
  EditSpec e = full_swap(2, 8);
  e.selection = {.mode = SelectionMode::Components, .components = {0, 2}};
  const SynthesisResult r = synthesize(d, {e});
  const EditPlan& plan = r.plans[0];
  ASSERT_EQ(plan.residual_share.size(), 1u);
  const Eigen::MatrixXd& s = d.model.sources;
  const Eigen::MatrixXd u = outside(d, 0, 20);
  const Eigen::MatrixXd x =
      reconstruct_data(d, r.edited_sources, 0, {.residual_mix = r.residual_mix});
  for (Index c = 0; c < 6; ++c) {
    const Index j = 2 + c;
    const Index src = 10 + j;
    const double w = (std::abs(s(0, src)) + std::abs(s(2, src))) / s.col(src).cwiseAbs().sum();
    EXPECT_NEAR(plan.residual_share[0](c), w, 1e-15);
    EXPECT_NEAR(plan.residual_a(c), 1 - w, 1e-15);
    EXPECT_NEAR(plan.residual_b[0](c), w, 1e-15);
    EXPECT_GT(w, 0.05);
    EXPECT_LT(w, 0.95);
    const Eigen::VectorXd expect =
        d.model.mixing * r.edited_sources.col(j) + (1 - w) * u.col(j) + w * u.col(src);
    EXPECT_LE(max_abs(x.col(j) - expect), 1e-12) << j;
  }
  // Weighted with a per-frame selection: u'_j = α u_j + β w_j u_j' with w_j > p (eq. 8).
  EditSpec wsel;
  wsel.target_frames = {2, 8};
  wsel.sources = {EditSource{1, {2, 8}, 1.0}};
  wsel.alpha = 0.6;
  wsel.selection = {.mode = SelectionMode::PerFrame, .p = 0.7};
  const SynthesisResult rw = synthesize(d, {wsel});
  const EditPlan& pw = rw.plans[0];
  const Eigen::MatrixXd xw =
      reconstruct_data(d, rw.edited_sources, 0, {.residual_mix = rw.residual_mix});
  for (Index c = 0; c < 6; ++c) {
    const Index j = 2 + c;
    const double w = pw.residual_share[0](c);
    EXPECT_GT(w, 0.7);
    EXPECT_LE(w, 1.0);
    EXPECT_DOUBLE_EQ(pw.residual_a(c), 0.6);
    EXPECT_NEAR(pw.residual_b[0](c), pw.weights.beta * w, 1e-15);
    const Eigen::VectorXd expect = d.model.mixing * rw.edited_sources.col(j) + 0.6 * u.col(j) +
                                   pw.weights.beta * w * u.col(10 + j);
    EXPECT_LE(max_abs(xw.col(j) - expect), 1e-12) << j;
  }
  // Nothing selected (a muted only component set): the residual is the target's, untouched.
  EditSpec none = full_swap(2, 8);
  none.selection = {.mode = SelectionMode::Components, .components = {1}, .mute = {1}};
  const SynthesisResult rn = synthesize(d, {none});
  EXPECT_EQ(rn.motions[0].X, d.motions[0].X);
}

TEST(ResidualFollow, EditsOfTheSameFramesCompose) {
  // Two full weighted edits of the same frames compose like the sources do:
  // x'' = α2 (α1 x + β1 x') + β2 x'' (the source term reads the original data).
  const Decomposition d = hand_decomposition({10, 10, 10}, Domain::Position, 4);
  EditSpec e1;
  e1.target_frames = {1, 9};
  e1.sources = {EditSource{1, {1, 9}, 1.0}};
  e1.alpha = 0.5;
  EditSpec e2 = e1;
  e2.sources = {EditSource{2, {1, 9}, 1.0}};
  e2.alpha = 0.8;
  const SynthesisResult r = synthesize(d, {e1, e2});
  const Eigen::MatrixXd x =
      reconstruct_data(d, r.edited_sources, 0, {.residual_mix = r.residual_mix});
  for (Index j = 1; j < 9; ++j) {
    const Eigen::VectorXd expect =
        0.8 * (0.5 * d.data.col(j) + 0.5 * d.data.col(10 + j)) + 0.2 * d.data.col(20 + j);
    EXPECT_LE(max_abs(x.col(j) - expect), 1e-12) << j;
  }
}

TEST(ResidualFollow, MixerMatchesTheBatchPath) {
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    auto d = std::make_shared<const Decomposition>(hand_decomposition({20, 16, 12}, domain, 4));
    Mixer mixer(d);
    const auto check = [&](const char* what) {
      const SynthesisResult ref = synthesize(*d, mixer.edits());
      for (int k = 0; k < d->motion_count(); ++k) {
        const mesh::Motion* m = ref.find(k);
        const Frames& expect = m ? m->X : d->motions[k].X;
        EXPECT_LE(max_abs(mixer.positions(k) - expect), 1e-10)
            << what << ", motion " << k << ", " << to_string(domain);
      }
      const SynthesisResult got = mixer.result();
      EXPECT_EQ(got.residual_mix, ref.residual_mix) << what;
    };
    EditSpec e = full_swap(0, -1);
    e.sources = {EditSource{1, {0, -1}, 1.0}};
    mixer.set_edits({e});
    mixer.update();
    check("full swap");
    // The full swap of every frame is motion 1 (clamped beyond its 16 frames).
    EXPECT_LE(max_abs(mixer.positions(0).leftCols(16) - d->motions[1].X), 1e-10);
    mixer.set_selection(0, {.mode = SelectionMode::PerFrame, .p = 0.7});
    mixer.update();
    check("per-frame swap");
    mixer.set_mode(0, EditMode::Weighted);
    mixer.set_weights(0, 0.4, std::nullopt, true);
    mixer.update();
    check("weighted");
    EditSpec two;
    two.target_frames = {3, 15};
    two.sources = {EditSource{1, {2, 9}, 1.0}, EditSource{2, {0, 12}, 2.0}};
    two.alpha = 0.7;
    two.mapping = RangeMapping::Resample;
    two.selection = {.mode = SelectionMode::PerInterval, .p = 0.8, .split = 4};
    mixer.set_edits({e, two});
    mixer.update();
    check("two edits, resampled sources");
    mixer.set_weights(1, 1.0, 0.5, false);
    mixer.update();
    check("unconstrained");
    mixer.set_residual_mode(ResidualMode::Scaled);
    const SynthesisResult scaled =
        synthesize(*d, mixer.edits(), {.residual = ResidualMode::Scaled});
    EXPECT_LE(max_abs(mixer.positions(0) - scaled.find(0)->X), 1e-10);
    mixer.set_residual_mode(ResidualMode::Follow);
    check("back to follow");
    mixer.set_edits({});
    mixer.update();
    EXPECT_EQ(mixer.positions(0), d->motions[0].X);
  }
}

}  // namespace
}  // namespace clothmix::synth
