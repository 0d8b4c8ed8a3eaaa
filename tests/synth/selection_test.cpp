// Selection by a threshold p (METHOD.md §4.4, eqs. 6–10) on small hand-worked matrices.
#include "clothmix/synth/selection.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"

namespace clothmix::synth {
namespace {

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Index>(v.size()));
  Index i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

TEST(Selection, PerFrameTakesSmallestSetAboveThreshold) {
  // |s| = 3, 1, 0.5, 0.5: L_Max = 5 (6); p = 0.7 → 3.5; L_1 = 3, L_2 = 4 > 3.5 (8).
  Eigen::MatrixXd s(4, 1);
  s << 3, -1, 0.5, -0.5;
  const Eigen::MatrixXd q = select_per_frame(s, 0.7);
  EXPECT_EQ(q.col(0), vec({1, 1, 0, 0}));
}

TEST(Selection, PerFrameUsesAbsoluteValues) {
  Eigen::MatrixXd s(3, 1);
  s << -4, 1, 0.5;  // L_Max = 5.5, p = 0.5 → 2.75: the negative component alone suffices
  EXPECT_EQ(select_per_frame(s, 0.5).col(0), vec({1, 0, 0}));
}

TEST(Selection, PerFrameEachColumnOnItsOwn) {
  Eigen::MatrixXd s(3, 2);
  s << 5, 0.1,  //
      0.1, 5,   //
      0.1, 0.1;
  const Eigen::MatrixXd q = select_per_frame(s, 0.8);
  EXPECT_EQ(q.col(0), vec({1, 0, 0}));
  EXPECT_EQ(q.col(1), vec({0, 1, 0}));
}

TEST(Selection, TiesAreBrokenByLowerComponentIndex) {
  // 1, 2, 2 with p = 0.3 → 1.5: one of the two 2s suffices; the lower index (1) is taken.
  EXPECT_EQ(select_top(vec({1, 2, 2}), 0.3), vec({0, 1, 0}));
}

TEST(Selection, SumEqualToThresholdIsNotEnough) {
  // (8) needs L_n > p L_Max strictly: 2 is not > 0.5 · 4.
  EXPECT_EQ(select_top(vec({2, 2}), 0.5), vec({1, 1}));
}

TEST(Selection, PEqualOneSelectsEveryComponent) {
  EXPECT_EQ(select_top(vec({3, 1, 0}), 1.0), vec({1, 1, 1}));
  Eigen::MatrixXd s(3, 2);
  s << 1, 0, 2, 0, 3, 1;
  EXPECT_EQ(select_per_frame(s, 1.0), Eigen::MatrixXd::Ones(3, 2));
}

TEST(Selection, ZeroColumnSelectsNothing) {
  EXPECT_EQ(select_top(vec({0, 0, 0}), 0.9), vec({0, 0, 0}));
}

// Rows: S(i) (9) = 4, 3, 2 and S_2(i) (10) = 4, 9, 1.
Eigen::MatrixXd interval_sources() {
  Eigen::MatrixXd s(3, 4);
  s << 1, 1, 1, 1,  //
      3, 0, 0, 0,   //
      0.5, 0.5, 0.5, 0.5;
  return s;
}

TEST(Selection, PerIntervalAbsEq9) {
  // S_Max = 9, p = 0.5 → 4.5: 4 (row 0) then 4 + 3 = 7 → rows 0 and 1, over all frames.
  const Eigen::MatrixXd q = select_per_interval(interval_sources(), 0.5, IntervalMeasure::Abs);
  for (Index j = 0; j < 4; ++j) EXPECT_EQ(q.col(j), vec({1, 1, 0})) << "frame " << j;
}

TEST(Selection, PerIntervalSquaredEq10) {
  // S_2 total = 14, p = 0.5 → 7: 9 (row 1) alone.
  const Eigen::MatrixXd q = select_per_interval(interval_sources(), 0.5, IntervalMeasure::Squared);
  for (Index j = 0; j < 4; ++j) EXPECT_EQ(q.col(j), vec({0, 1, 0})) << "frame " << j;
}

TEST(Selection, PerIntervalSplitsIntoChosenLength) {
  // Frames 0–1: S = 2, 3, 1 (total 6, 3 needed > 3 strictly → rows 1, 0); frames 2–3: S = 2, 0, 1
  // (total 3 → 1.5: row 0 alone).
  const Eigen::MatrixXd q =
      select_per_interval(interval_sources(), 0.5, IntervalMeasure::Abs, /*split=*/2);
  EXPECT_EQ(q.col(0), vec({1, 1, 0}));
  EXPECT_EQ(q.col(1), vec({1, 1, 0}));
  EXPECT_EQ(q.col(2), vec({1, 0, 0}));
  EXPECT_EQ(q.col(3), vec({1, 0, 0}));
}

TEST(Selection, PerIntervalShorterLastInterval) {
  const Eigen::MatrixXd q =
      select_per_interval(interval_sources(), 0.5, IntervalMeasure::Abs, /*split=*/3);
  EXPECT_EQ(q.col(3), vec({1, 0, 0}));  // the last interval is frame 3 alone: S = 1, 0, 0.5
}

TEST(Selection, ComponentsAndAllModes) {
  const Eigen::MatrixXd s = interval_sources();
  SelectionSpec spec{.mode = SelectionMode::Components, .components = {2}};
  const Eigen::MatrixXd q = select(s, spec);
  EXPECT_EQ(q.row(2), Eigen::RowVectorXd::Ones(4));
  EXPECT_EQ(q.topRows(2), Eigen::MatrixXd::Zero(2, 4));
  EXPECT_EQ(select(s, SelectionSpec{}), Eigen::MatrixXd::Ones(3, 4));
}

TEST(Selection, ConstraintPIsOneUnlessThresholded) {
  EXPECT_EQ(constraint_p({.mode = SelectionMode::All, .p = 0.7}), 1.0);
  EXPECT_EQ(constraint_p({.mode = SelectionMode::PerFrame, .p = 0.7}), 0.7);
  EXPECT_EQ(constraint_p({.mode = SelectionMode::PerInterval, .p = 0.8}), 0.8);
}

TEST(Selection, CheckRejectsBadThresholdAndComponents) {
  EXPECT_THROW(check_selection({.p = 0}, 3), UsageError);
  EXPECT_THROW(check_selection({.p = 1.5}, 3), UsageError);
  EXPECT_THROW(check_selection({.mode = SelectionMode::Components, .components = {3}}, 3),
               UsageError);
  EXPECT_NO_THROW(check_selection({.mode = SelectionMode::Components, .components = {2}}, 3));
}

TEST(Selection, ParsesNames) {
  EXPECT_EQ(parse_selection_mode("per_interval"), SelectionMode::PerInterval);
  EXPECT_EQ(parse_interval_measure("squared"), IntervalMeasure::Squared);
  EXPECT_EQ(parse_rank_on("target"), RankOn::Target);
  EXPECT_THROW(parse_selection_mode("sometimes"), UsageError);
}

}  // namespace
}  // namespace clothmix::synth
