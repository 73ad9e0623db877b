// Sampled sweep keys (a production lot's tolerances, issue 18 item 1): the distributions, their
// reproducibility, and how sampled keys combine with the grid.
#include "xmrsim/sim/sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace xmr::sim {
namespace {

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double StdDev(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TEST(SampleDistribution, MomentsMatchTheirDefinitions) {
  const size_t n = 20000;
  const auto normal = SampleDistribution::Parse("normal(1.3,0.1)", "t").Draw(n, 1, 0);
  EXPECT_NEAR(Mean(normal), 1.3, 3 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(StdDev(normal), 0.1, 0.003);
  auto logn = SampleDistribution::Parse("lognormal(2,0.5)", "t").Draw(n, 1, 1);
  std::nth_element(logn.begin(), logn.begin() + n / 2, logn.end());
  EXPECT_NEAR(logn[n / 2], 2.0, 0.03);  // the median
  const auto uni = SampleDistribution::Parse("uniform(-1,3)", "t").Draw(n, 1, 2);
  EXPECT_GE(*std::min_element(uni.begin(), uni.end()), -1.0);
  EXPECT_LT(*std::max_element(uni.begin(), uni.end()), 3.0);
  EXPECT_NEAR(Mean(uni), 1.0, 3 * 4.0 / std::sqrt(12.0 * n));
  const auto ch = SampleDistribution::Parse("choice(0.5,1,2)", "t").Draw(n, 1, 3);
  for (double v : {0.5, 1.0, 2.0}) {
    const double share = static_cast<double>(std::count(ch.begin(), ch.end(), v)) / n;
    EXPECT_NEAR(share, 1.0 / 3.0, 0.015) << v;
  }
  EXPECT_EQ(std::set<double>(ch.begin(), ch.end()).size(), 3u);
}

TEST(SampleDistribution, SameSeedSameValuesAndStreamsDiffer) {
  const auto d = SampleDistribution::Parse("normal(0,1)", "t");
  EXPECT_EQ(d.Draw(100, 7, 0), d.Draw(100, 7, 0));
  EXPECT_NE(d.Draw(100, 7, 0), d.Draw(100, 7, 1));
  EXPECT_NE(d.Draw(100, 7, 0), d.Draw(100, 8, 0));
  const auto first = d.Draw(10, 7, 0), more = d.Draw(100, 7, 0);
  EXPECT_TRUE(std::equal(first.begin(), first.end(), more.begin()));  // a prefix: N is free
}

TEST(SampleDistribution, BadTextIsRefusedWithWhere) {
  for (const char* bad :
       {"gauss(1,2)", "normal(1)", "normal(1,-1)", "lognormal(0,1)", "uniform(2,1)", "choice()",
        "normal(1,x)", "normal(1,2", "uniform(0,inf)"}) {
    try {
      SampleDistribution::Parse(bad, "--sample k");
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--sample k: ", 0), 0u) << e.what();
    }
  }
}

TEST(Sweep, SampledAxesAreZippedAndCrossedWithTheGrid) {
  std::vector<SweepAxis> axes = {
      {"a", {1, 2, 3}, false}, {"s", {10, 20}, true}, {"t", {100, 200}, true}};
  ASSERT_EQ(SweepSize(axes), 6u);  // 3 grid values x 2 samples, not x 2 x 2
  EXPECT_EQ(SweepPointValues(axes, 0), (std::vector<double>{1, 10, 100}));
  EXPECT_EQ(SweepPointValues(axes, 1), (std::vector<double>{1, 20, 200}));
  EXPECT_EQ(SweepPointValues(axes, 5), (std::vector<double>{3, 20, 200}));
  axes[2].values.push_back(300);
  EXPECT_THROW(SweepSize(axes), std::invalid_argument);  // sampled counts differ
}

// Quantiles by linear interpolation between order statistics (R's type 7, numpy's default).
TEST(Lot, QuantilesInterpolateBetweenOrderStatistics) {
  const Quantiles q = QuantilesOf({5, 1, 4, 2, 3, NAN});  // NaN skipped: 1..5
  EXPECT_EQ(q.count, 5u);
  EXPECT_DOUBLE_EQ(q.median, 3.0);
  EXPECT_DOUBLE_EQ(q.p25, 2.0);
  EXPECT_DOUBLE_EQ(q.p75, 4.0);
  EXPECT_DOUBLE_EQ(q.p05, 1.2);  // h = 0.05 * 4 = 0.2
  EXPECT_DOUBLE_EQ(q.p95, 4.8);
  EXPECT_DOUBLE_EQ(q.mean, 3.0);
  EXPECT_EQ(QuantilesOf({}).count, 0u);
  EXPECT_TRUE(std::isnan(QuantilesOf({}).median));
}

TEST(Lot, SpearmanIsTheRankCorrelation) {
  const std::vector<double> x = {1, 2, 3, 4, 5, 6};
  // Any increasing function: 1; decreasing: -1.
  EXPECT_DOUBLE_EQ(SpearmanCorrelation(x, {1, 8, 27, 64, 125, 216}), 1.0);
  EXPECT_DOUBLE_EQ(SpearmanCorrelation(x, {6, 5, 4, 3, 2, 1}), -1.0);
  // No ties: 1 - 6 sum d^2 / (n (n^2 - 1)), d = (0, -1, 1, -2, 1, 1): 1 - 6 * 8 / 210.
  EXPECT_NEAR(SpearmanCorrelation(x, {1, 3, 2, 6, 4, 5}), 1.0 - 48.0 / 210.0, 1e-15);
  // Ties take their average rank: y's ranks are (1.5, 1.5, 3, 4), x's (1, 2, 3, 4); Pearson of
  // the ranks = 4.5 / sqrt(5 * 4.5).
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 3, 4}, {7, 7, 8, 9}), 4.5 / std::sqrt(5 * 4.5), 1e-15);
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 2, 3}, {4, 4, 4})));  // constant
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 2}, {1, 2})));        // too few
}

TEST(Lot, SummaryCountsStatusesAndRanksTheKeys) {
  std::vector<SweepAxis> axes = {{"scale.distance_mm", {}, true}, {"film.hard_fraction", {}, true}};
  std::vector<SweepPoint> pts;
  for (int i = 0; i < 10; ++i) {
    SweepPoint p;
    p.values = {1.0 + 0.1 * i, 0.1 + 0.01 * ((i * 7) % 10)};
    p.hme_before = 0.1 * (i + 1);  // rises with distance
    p.hme_after = 0.02;
    p.gain = 1 - p.hme_after / p.hme_before;  // rises with distance too
    p.status = i == 9 ? "field_too_weak" : i == 0 ? "not_compensated" : "ok";
    pts.push_back(p);
  }
  SweepPoint bad;
  bad.values = {9, 9};
  bad.status = "error: CVODE failed";
  pts.push_back(bad);
  const LotSummary l = SummarizeLot(axes, pts);
  EXPECT_EQ(l.points, 11u);
  EXPECT_EQ(l.ok, 8u);
  EXPECT_EQ(l.not_compensated, 1u);
  EXPECT_EQ(l.field_too_weak, 1u);
  EXPECT_EQ(l.errors, 1u);
  EXPECT_EQ(l.hme_before.count, 10u);  // the error point is not summarized
  EXPECT_NEAR(l.hme_before.median, 0.55, 1e-12);
  ASSERT_EQ(l.gain_sensitivity.size(), 2u);
  EXPECT_DOUBLE_EQ(l.gain_sensitivity[0], 1.0);
  EXPECT_DOUBLE_EQ(l.hme_sensitivity[0], 1.0);
  EXPECT_LT(std::abs(l.gain_sensitivity[1]), 0.7);  // the shuffled key
}

}  // namespace
}  // namespace xmr::sim
