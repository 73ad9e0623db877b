// HME, mean reversal and the suitability test on hand-built logs with known answers.
#include "xmrsim/compensator/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "tests/support/fixtures.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

// Up 0..100, down 100..0, with error up(x) going up and dn(x) coming down.
template <typename Up, typename Dn>
void UpDown(Up up, Dn dn, std::vector<double>* x, std::vector<double>* y, double step = 0.5) {
  for (double v = 0; v <= 100; v += step) {
    x->push_back(v);
    y->push_back(v + up(v));
  }
  for (double v = 100 - step; v >= 0; v -= step) {
    x->push_back(v);
    y->push_back(v + dn(v));
  }
}

TEST(Hme, ConstantLagBothWays) {
  std::vector<double> x, y;
  UpDown([](double) { return -0.3; }, [](double) { return 0.3; }, &x, &y);
  // The turn sample belongs to both passes, so exclude it by making the lag switch there:
  const auto r = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(r.valid) << r.message;
  EXPECT_NEAR(r.hme, 0.6, 1e-12);
  EXPECT_NEAR(r.mean_reversal, -0.6, 0.02);  // only the turn point differs
  EXPECT_EQ(r.up_passes, 1u);
  EXPECT_EQ(r.down_passes, 1u);
}

TEST(Hme, IsTheLargestUpDownDifferenceOverPositions) {
  std::vector<double> x, y;
  // Common error sin(x/10) in both directions (no hysteresis), plus a direction-dependent part
  // that peaks at x = 70: g(x) = 0.2 + 0.5 exp(-((x-70)/5)^2).
  auto g = [](double v) { return 0.2 + 0.5 * std::exp(-std::pow((v - 70) / 5, 2)); };
  UpDown([&](double v) { return std::sin(v / 10) - g(v) / 2; },
         [&](double v) { return std::sin(v / 10) + g(v) / 2; }, &x, &y, 0.25);
  const auto r = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.hme, 0.7, 1e-9);
  EXPECT_NEAR(r.hme_position, 70.0, 1e-9);
}

TEST(Hme, CommonModeErrorsAloneGiveZero) {
  std::vector<double> x, y;
  UpDown([](double v) { return 0.4 * std::sin(v); }, [](double v) { return 0.4 * std::sin(v); }, &x,
         &y, 0.01);
  const auto r = ComputeHme(x, y, {.period = 0});
  EXPECT_NEAR(r.hme, 0.0, 1e-12);
  EXPECT_NEAR(r.mean_reversal, 0.0, 1e-12);
}

TEST(Hme, InterpolatesPassesSampledAtDifferentPositions) {
  // Up sampled on a 0.3 grid, down on a 0.7 grid; error linear in x, offset by 0.1 between.
  std::vector<double> x, y;
  for (double v = 0; v <= 60; v += 0.3) {
    x.push_back(v);
    y.push_back(v + 0.01 * v);
  }
  for (double v = x.back() - 0.7; v >= 0; v -= 0.7) {
    x.push_back(v);
    y.push_back(v + 0.01 * v + 0.1);
  }
  const auto r = ComputeHme(x, y, {.period = 0, .grid_step = 0.05});
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.hme, 0.1, 1e-9);
  EXPECT_NEAR(r.mean_reversal, -0.1, 1e-3);  // the turn's own interval ramps from 0 to 0.1
}

TEST(Hme, TakesTheWorstOfSeveralPasses) {
  std::vector<double> x, y;
  UpDown([](double) { return -0.1; }, [](double) { return 0.1; }, &x, &y);
  for (double v = 0.5; v <= 100; v += 0.5) {
    x.push_back(v);
    y.push_back(v - 0.25);
  }  // a second up pass, worse
  const auto r = ComputeHme(x, y, {.period = 0});
  EXPECT_NEAR(r.hme, 0.35, 1e-12);
  EXPECT_EQ(r.up_passes, 2u);
}

TEST(Hme, WrappedAnglesEqualTheUnwrappedRun) {
  const auto truth = testing::TypicalTruth(0.0);
  const auto xu = sim::ValidationRun(0, 1440, 0.1, 30, 30, 4);
  const auto yu = testing::Forward(truth, xu);
  std::vector<double> xw(xu.size()), yw(xu.size());
  for (size_t k = 0; k < xu.size(); ++k) {
    xw[k] = WrapPositive(xu[k], 360.0);
    yw[k] = WrapPositive(yu[k], 360.0);
  }
  const auto ru = ComputeHme(xu, yu, {.period = 0});
  const auto rw = ComputeHme(xw, yw, {.period = 360});
  EXPECT_NEAR(ru.hme, truth.loop_width(), 1e-9);
  EXPECT_NEAR(rw.hme, ru.hme, 1e-9);
}

TEST(Hme, MicrometresFromThePeriodLength) {
  std::vector<double> x, y;
  UpDown([](double) { return -0.5; }, [](double) { return 0.5; }, &x, &y);
  // 1 deg of a 2 mm period is 2000/360 um.
  const auto r = ComputeHme(x, y, {.period = 360, .period_length_m = 2e-3});
  EXPECT_NEAR(r.hme_um, 2000.0 / 360.0, 1e-9);
}

TEST(Hme, NeedsBothDirections) {
  std::vector<double> x{0, 1, 2, 3}, y{0, 1, 2, 3};
  const auto r = ComputeHme(x, y, {.period = 0});
  EXPECT_FALSE(r.valid);
  EXPECT_NE(r.message.find("both directions"), std::string::npos);
}

// An independent reference for HME: every up pass against every down pass, each linear between
// its samples, compared at every sample position of either that both cover.
double BruteForceHme(const std::vector<double>& x, const std::vector<double>& y) {
  struct P {
    std::vector<double> x, e;
  };
  std::vector<P> up, dn;
  size_t s = 0;
  while (s + 1 < x.size()) {
    const int dir = x[s + 1] > x[s] ? 1 : -1;
    size_t t = s + 1;
    while (t + 1 < x.size() && (x[t + 1] - x[t]) * dir > 0) ++t;
    P p;
    for (size_t k = s; k <= t; ++k) {
      p.x.push_back(x[k]);
      p.e.push_back(y[k] - x[k]);
    }
    if (dir < 0) {
      std::reverse(p.x.begin(), p.x.end());
      std::reverse(p.e.begin(), p.e.end());
    }
    (dir > 0 ? up : dn).push_back(p);
    s = t;
  }
  auto at = [](const P& p, double v) -> double {
    for (size_t k = 0; k + 1 < p.x.size(); ++k)
      if (v >= p.x[k] && v <= p.x[k + 1])
        return p.e[k] + (v - p.x[k]) / (p.x[k + 1] - p.x[k]) * (p.e[k + 1] - p.e[k]);
    return NAN;
  };
  double best = 0;
  for (const P& u : up)
    for (const P& d : dn) {
      const double lo = std::max(u.x.front(), d.x.front()), hi = std::min(u.x.back(), d.x.back());
      std::vector<double> pos(u.x);
      pos.insert(pos.end(), d.x.begin(), d.x.end());
      for (double v : pos)
        if (v >= lo && v <= hi) best = std::max(best, std::abs(at(u, v) - at(d, v)));
    }
  return best;
}

// A magnet's current-to-field loop measured at 21 set points (0 -> 165 -> 0 in 10% steps): the
// up pass starts at 0.0002, the down pass ends at 0.0015, and the set points are hit with a
// small scatter. The largest up-down difference lies near the end, between 0.0015 and the
// first set point, which a grid from the smallest x with the median step never compared.
TEST(Hme, SparseSetPointLoopMatchesTheBruteForceComparison) {
  std::vector<double> x, y;
  const double offsets[] = {0.0002, 0.0011,  -0.0007, 0.0004,  0.0013, -0.0012,
                            0.0009, -0.0003, 0.0006,  -0.0010, 0.0000};
  for (int i = 0; i <= 10; ++i) {  // up: y lags below
    const double v = 16.5 * i + (i == 0 ? 0.0002 : offsets[i]);
    x.push_back(v);
    y.push_back(v - 0.25 * std::sin(std::numbers::pi * v / 165) - 0.02 * (i == 0));
  }
  for (int i = 9; i >= 0; --i) {  // down: remanence near zero
    const double v = 16.5 * i + (i == 0 ? 0.0015 : -offsets[i]);
    x.push_back(v);
    y.push_back(v + 0.24 * std::sin(std::numbers::pi * v / 165) + 0.47 * (i == 0));
  }
  const auto r = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(r.valid) << r.message;
  const double truth = BruteForceHme(x, y);
  EXPECT_NEAR(r.hme, truth, 1e-9);
  EXPECT_GT(truth, 0.48);  // the pass ends differ by about 0.49
  EXPECT_NEAR(r.hme_position, 0.0015, 1e-12);
  EXPECT_FALSE(r.thinned);
}

// The largest difference sits just inside a pass end, between two points of a median-step grid
// anchored at the log's smallest position, and the up and down passes are sampled on grids
// offset from each other.
TEST(Hme, FindsAPeakBetweenMedianStepGridPointsNearAPassEnd) {
  std::vector<double> x, y;
  for (double v = 0.3; v <= 50.0; v += 1.0) {
    x.push_back(v);
    y.push_back(v - 0.1);
  }
  for (int k = 0; k <= 48; ++k) {  // down from 48.7 to 0.7, between the up pass's samples
    const double v = 48.7 - k;
    x.push_back(v);
    // A spike of 1.0 at the down pass's last sample, 0.4 inside the up pass's start: a grid from
    // 0.3 with the median step 1.0 passes it at 0.3 and 1.3 and sees 0.6 of it at most.
    y.push_back(v + 0.1 + (k == 48 ? 1.0 : 0.0));
  }
  const auto r = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(r.valid) << r.message;
  EXPECT_NEAR(r.hme, BruteForceHme(x, y), 1e-9);
  EXPECT_NEAR(r.hme, 1.2, 1e-9);
  EXPECT_NEAR(r.hme_position, 0.7, 1e-9);
}

// Random moves of random lengths, sampled unevenly: the comparison equals the brute force.
TEST(Hme, UnevenRandomMovesMatchTheBruteForceComparison) {
  std::vector<double> x{0.0}, y{0.0};
  uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  int dir = 1;
  for (int move = 0; move < 12; ++move) {
    const int steps = 3 + static_cast<int>(uniform() * 9);
    for (int k = 0; k < steps; ++k) {
      const double v = std::clamp(x.back() + dir * (0.2 + 3.0 * uniform()), 0.0, 40.0);
      if (v == x.back()) break;
      x.push_back(v);
      y.push_back(v + (dir > 0 ? -0.3 : 0.3) * (0.5 + uniform()));
    }
    dir = -dir;
  }
  const auto r = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(r.valid) << r.message;
  EXPECT_GE(r.up_passes, 5u);
  EXPECT_NEAR(r.hme, BruteForceHme(x, y), 1e-9);
}

// A long log of many overlapping passes needs more interpolations than the bound allows: the
// positions are thinned, the work stays bounded, and the result stays close to the exact one.
TEST(Hme, ThinsTheComparisonPositionsToBoundTheWork) {
  std::vector<double> x, y;
  for (int pass = 0; pass < 40; ++pass) {
    const double shift = 0.0137 * pass;  // every pass sampled at other positions
    for (int k = 0; k <= 500; ++k) {
      const double v = pass % 2 == 0 ? shift + k * 0.2 : shift + (500 - k) * 0.2;
      x.push_back(v);
      y.push_back(v + (pass % 2 == 0 ? -0.2 : 0.2) + 0.05 * std::sin(v));
    }
  }
  const auto exact = ComputeHme(x, y, {.period = 0});
  ASSERT_TRUE(exact.valid) << exact.message;
  EXPECT_FALSE(exact.thinned);
  HmeOptions bounded{.period = 0};
  bounded.max_interpolations = 1e5;
  bounded.max_grid_points = 1000;
  const auto thin = ComputeHme(x, y, bounded);
  // The default bounds, as docs/compensator.md states them.
  EXPECT_EQ(HmeOptions{}.max_grid_points, 2'000'000u);
  EXPECT_EQ(HmeOptions{}.max_interpolations, 6.4e7);
  ASSERT_TRUE(thin.valid) << thin.message;
  EXPECT_TRUE(thin.thinned);
  EXPECT_LE(thin.grid_points, 1000u);
  EXPECT_NEAR(thin.hme, exact.hme, 1e-3);
  EXPECT_NEAR(thin.mean_reversal, exact.mean_reversal, 1e-3);
}

TEST(Hme, Gain) {
  EXPECT_DOUBLE_EQ(Gain(2.0, 0.5), 0.75);
  EXPECT_DOUBLE_EQ(Gain(0.0, 0.5), 0.0);
}

TEST(Suitability, ConstantHysteresisIsSuitable) {
  const auto truth = testing::TypicalTruth();
  const auto x = sim::CalibrationSweep(0, 300, 0, 0.05);
  const auto y = testing::Forward(truth, x);
  const auto r = Suitability(x, y, {});
  ASSERT_TRUE(r.valid) << r.message;
  EXPECT_TRUE(r.suitable) << r.verdict;
  // The settling detector stops within 0.5% of the plateau, so a trace of the transient stays.
  EXPECT_NEAR(r.mean, -truth.loop_width(), 1e-3 * truth.loop_width());
  EXPECT_LT(r.relative_spread, 2e-3);
  EXPECT_NEAR(r.settle_length, 14.0, 1.0);  // L = 2 phi_N
}

TEST(Suitability, HysteresisVaryingOverTheRangeIsNot) {
  const auto x = sim::CalibrationSweep(0, 300, 0, 0.05);
  std::vector<double> y(x.size());
  bool up = true;
  for (size_t k = 0; k < x.size(); ++k) {
    if (k > 0 && x[k] < x[k - 1]) up = false;
    const double width = 0.1 + 0.9 * x[k] / 300;  // grows along the range
    y[k] = x[k] + (up ? -width : width) / 2;
  }
  const auto r = Suitability(x, y, {.period = 360, .settle_length = 5});
  ASSERT_TRUE(r.valid) << r.message;
  EXPECT_FALSE(r.suitable) << r.verdict;
  EXPECT_NE(r.verdict.find("not suitable"), std::string::npos);
}

// The prediction interval of k gains: mean +- t(0.975, k-1) sd sqrt(1 + 1/k), by hand.
TEST(GainInterval, PredictionIntervalIsStudentsByHand) {
  const std::vector<double> two = {0.5, 0.6};
  const GainInterval a = PredictionInterval(two);
  ASSERT_TRUE(a.valid);
  const double half = 12.706 * std::sqrt(0.005) * std::sqrt(1.5);
  EXPECT_NEAR(a.lo, 0.55 - half, 1e-12);
  EXPECT_NEAR(a.hi, 0.55 + half, 1e-12);
  std::vector<double> many(41);
  for (size_t i = 0; i < many.size(); ++i) many[i] = 0.7 + 0.01 * std::sin(1.0 + i);
  const GainInterval b = PredictionInterval(many);
  double mean = 0, ss = 0;
  for (double g : many) mean += g / many.size();
  for (double g : many) ss += (g - mean) * (g - mean);
  const double t40 = 1.959964 + 2.3723 / 40;  // 2.0193, the table's 2.021 within 0.1%
  EXPECT_NEAR(t40, 2.021, 2.5e-3);
  EXPECT_NEAR(b.hi - b.lo, 2 * t40 * std::sqrt(ss / 40) * std::sqrt(1 + 1.0 / 41), 1e-12);
  EXPECT_FALSE(PredictionInterval(std::vector<double>{0.5}).valid);
}

// The pass bootstrap: a compensation that halves the error everywhere has gain 0.5 in every
// draw (interval [0.5, 0.5]); none has [0, 0]; a varied one brackets its gain; the same log
// gives the same interval; fewer than two passes a direction cannot be resampled.
TEST(GainInterval, BootstrapOverPassesOnClosedCases) {
  std::vector<double> x, y, half, wavy;
  for (int pass = 0; pass < 8; ++pass)
    for (int k = 0; k <= 100; ++k) {
      const double xv = pass % 2 == 0 ? 2.0 * k : 200.0 - 2.0 * k;
      const double e = (pass % 2 == 0 ? -0.1 : 0.1) * (1 + 0.2 * pass);
      x.push_back(xv);
      y.push_back(xv + e);
      half.push_back(xv + 0.5 * e);
      wavy.push_back(xv + e * (0.3 + 0.2 * std::sin(0.1 * k + pass)));
    }
  HmeOptions o;
  o.period = 0;
  const GainInterval h = BootstrapGain(x, y, half, o);
  ASSERT_TRUE(h.valid) << h.message;
  EXPECT_NEAR(h.lo, 0.5, 1e-12);
  EXPECT_NEAR(h.hi, 0.5, 1e-12);
  const GainInterval same = BootstrapGain(x, y, y, o);
  EXPECT_NEAR(same.lo, 0.0, 1e-12);
  EXPECT_NEAR(same.hi, 0.0, 1e-12);
  const GainInterval w = BootstrapGain(x, y, wavy, o);
  ASSERT_TRUE(w.valid);
  const double gain = Gain(ComputeHme(x, y, o).hme, ComputeHme(x, wavy, o).hme);
  EXPECT_LT(w.lo, w.hi);
  EXPECT_LE(w.lo, gain);
  EXPECT_GE(w.hi, gain);
  const GainInterval again = BootstrapGain(x, y, wavy, o);
  EXPECT_EQ(again.lo, w.lo);
  EXPECT_EQ(again.hi, w.hi);
  const std::vector<double> x2(x.begin(), x.begin() + 202), y2(y.begin(), y.begin() + 202);
  const GainInterval few = BootstrapGain(x2, y2, y2, o);
  EXPECT_FALSE(few.valid);
  EXPECT_NE(few.message.find("1 up and 1 down passes"), std::string::npos) << few.message;
}

}  // namespace
}  // namespace xmr::compensator
