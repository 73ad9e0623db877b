// Scheduled Lagging-domain parameters (compensator/schedule.h): the interpolation rules against
// their closed forms, the carry-over of the play-operator states when the schedule moves (the
// output jumps by exactly what the model predicts, and by no more than its Lipschitz bound),
// and the freestanding core's scheduled kernels against the host (float bit for bit, q32 within
// 1e-4 of the period).
#include "xmrsim/compensator/schedule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/fixtures.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/lagging_domain_core.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

// Three sets whose hysteresis grows with s (as with distance): lags 1x, 1.4x, 1.2x, weights
// summing to 0.02, 0.06, 0.18 with changing shares.
ScheduledParams ThreeSets(ScheduleInterpolation interp = ScheduleInterpolation::kGeometric) {
  ScheduledParams p;
  p.variable = "distance";
  p.variable_unit = "mm";
  p.values = {0.4, 0.8, 1.2};
  p.interpolation = interp;
  const auto base = testing::TypicalTruth();  // phi 1, 2.5, 4.5, 7
  const double scale[] = {1.0, 1.4, 1.2}, total[] = {0.02, 0.06, 0.18};
  const double shares[3][4] = {
      {0.4, 0.3, 0.2, 0.1}, {0.25, 0.25, 0.25, 0.25}, {0.1, 0.2, 0.3, 0.4}};
  for (int k = 0; k < 3; ++k) {
    LaggingDomainParams s = base;
    for (int i = 0; i < 4; ++i) {
      s.phi[i] = base.phi[i] * scale[k];
      s.w[i] = total[k] * shares[k][i];
    }
    p.sets.push_back(s);
  }
  return p;
}

std::vector<double> Trajectory(uint64_t seed) {
  std::vector<double> x = sim::ValidationRun(0, 1440, 0.7, 5, 200, seed);
  for (auto& v : x) v = WrapPositive(v, 360.0);
  return x;
}

TEST(Schedule, TheSetsAreReproducedAtTheirValuesAndTheEndsBeyond) {
  const ScheduledParams p = ThreeSets();
  for (size_t k = 0; k < 3; ++k) {
    const LaggingDomainParams a = p.At(p.values[k]);
    EXPECT_EQ(a.phi, p.sets[k].phi) << k;
    EXPECT_EQ(a.w, p.sets[k].w) << k;
  }
  EXPECT_EQ(p.At(-5.0).w, p.sets[0].w);  // no extrapolation
  EXPECT_EQ(p.At(7.0).w, p.sets[2].w);
  EXPECT_EQ(p.At(7.0).phi, p.sets[2].phi);
  EXPECT_FALSE(p.InRange(0.3));
  EXPECT_TRUE(p.InRange(0.8));
}

TEST(Schedule, LinearAndGeometricRulesMatchTheirClosedForms) {
  const ScheduledParams lin = ThreeSets(ScheduleInterpolation::kLinear);
  const ScheduledParams geo = ThreeSets(ScheduleInterpolation::kGeometric);
  const double s = 0.5;  // t = 0.25 in the first interval
  const LaggingDomainParams a = lin.At(s), g = geo.At(s);
  for (int i = 0; i < 4; ++i) {
    const double phi = 0.75 * lin.sets[0].phi[i] + 0.25 * lin.sets[1].phi[i];
    EXPECT_NEAR(a.phi[i], phi, 1e-15);
    EXPECT_NEAR(g.phi[i], phi, 1e-15);  // the lags are linear under both rules
    EXPECT_NEAR(a.w[i], 0.75 * lin.sets[0].w[i] + 0.25 * lin.sets[1].w[i], 1e-15);
  }
  // Geometric: the sum is 0.02^0.75 0.06^0.25, the shares linear.
  const double total = std::pow(0.02, 0.75) * std::pow(0.06, 0.25);
  EXPECT_NEAR(g.total_weight(), total, 1e-15);
  const double share0 = 0.75 * 0.4 + 0.25 * 0.25;
  EXPECT_NEAR(g.w[0] / g.total_weight(), share0, 1e-12);
  // The geometric rule is the exact one when the hysteresis grows by a constant factor per unit
  // distance: 0.02 * 3^((s - 0.4) / 0.4) at every s.
  for (double v : {0.45, 0.6, 0.77, 0.9, 1.1})
    EXPECT_NEAR(geo.At(v).total_weight(), 0.02 * std::pow(3.0, (v - 0.4) / 0.4), 1e-14) << v;
}

TEST(Schedule, AConstantScheduleIsThePlainModelBitForBit) {
  ScheduledParams p;
  p.interpolation = ScheduleInterpolation::kLinear;  // w + t (w - w) = w exactly
  p.variable = "field_channel";
  p.values = {0.01, 0.05};
  p.sets = {testing::TypicalTruth(), testing::TypicalTruth()};
  const auto y = Trajectory(3);
  for (const double s : {0.0, 0.01, 0.03, 0.2}) {
    std::vector<double> yc(y.size()), ye(y.size()), ref(y.size()), re(y.size());
    CompensateScheduledLog(p, y, std::vector<double>{s}, yc, ye);
    CompensateLog(p.sets[0], CompensationMode::kFeedOutput, y, ref, re);
    EXPECT_EQ(yc, ref) << s;
    EXPECT_EQ(ye, re) << s;
  }
  // Per-sample values that wander over the range: the same bits too.
  std::vector<double> s(y.size());
  for (size_t k = 0; k < s.size(); ++k) s[k] = 0.03 + 0.02 * std::sin(0.01 * k);
  std::vector<double> yc(y.size()), ref(y.size());
  CompensateScheduledLog(p, y, s, yc, {});
  CompensateLog(p.sets[0], CompensationMode::kFeedOutput, y, ref, {});
  EXPECT_EQ(yc, ref);
  // The geometric rule rescales the shares by the sum: the same model to rounding.
  p.interpolation = ScheduleInterpolation::kGeometric;
  CompensateScheduledLog(p, y, s, yc, {});
  for (size_t k = 0; k < y.size(); ++k) ASSERT_NEAR(yc[k], ref[k], 1e-12) << k;
}

// When s moves at a standstill, the lags are clamped to the new phi and the output moves by
// sum_i (w'_i clamp(d_i, phi'_i) - w_i d_i): computed here independently of the compensator.
TEST(Schedule, StatesCarryOverAndTheOutputJumpsOnlyByWhatTheModelPredicts) {
  const ScheduledParams p = ThreeSets();
  const auto y = Trajectory(5);
  ScheduledCompensator<double> c(p);
  c.ResetNeutral(y[0], 1.2);
  std::mt19937_64 rng(9);
  double worst_ratio = 0;
  for (size_t k = 1; k < y.size(); ++k) {
    const double s0 = c.schedule_value();
    const std::vector<double> d(c.lags().begin(), c.lags().end());
    const LaggingDomainParams before = p.At(s0);
    double e0 = 0;
    for (size_t i = 0; i < d.size(); ++i) e0 += before.w[i] * d[i];
    // A step of s now and then (runout, a new install), else a small drift.
    const double s1 = k % 97 == 0 ? 0.3 + 1.0 * UnitFromBits(rng())
                                  : std::clamp(s0 + 0.002 * (UnitFromBits(rng()) - 0.5), 0.3, 1.3);
    const LaggingDomainParams after = p.At(s1);
    double predicted = 0, bound = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      const double di = std::clamp(d[i], -after.phi[i], after.phi[i]);
      predicted += after.w[i] * di;
      bound += std::abs(after.w[i] - before.w[i]) * before.phi[i] +
               after.w[i] * std::abs(after.phi[i] - before.phi[i]);
    }
    predicted -= e0;
    c.SetSchedule(s1);
    double e1 = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      EXPECT_LE(std::abs(c.lags()[i]), after.phi[i]) << k;
      e1 += c.coefficients().w[i] * c.lags()[i];
    }
    ASSERT_NEAR(e1 - e0, predicted, 1e-15) << k;
    ASSERT_LE(std::abs(e1 - e0), bound + 1e-15) << k;
    if (bound > 0) worst_ratio = std::max(worst_ratio, std::abs(e1 - e0) / bound);
    c.Compensate(y[k], s1);
  }
  EXPECT_GT(worst_ratio, 0.1);  // the bound is reached in part: the test saw real jumps
}

TEST(Schedule, InvalidSchedulesAreRefusedWithTheReason) {
  std::string why;
  ScheduledParams p = ThreeSets();
  EXPECT_TRUE(p.IsValid(&why)) << why;
  p.values[2] = 0.8;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("strictly ascending"), std::string::npos) << why;
  p = ThreeSets();
  p.sets[1].phi.pop_back();
  p.sets[1].w.pop_back();
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("same N"), std::string::npos) << why;
  p = ThreeSets();
  p.sets[2].w[1] = -0.01;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("negative weight"), std::string::npos) << why;
  p.interpolation = ScheduleInterpolation::kLinear;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  p = ThreeSets();
  p.sets.resize(1);
  p.values.resize(1);
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("expected 2.."), std::string::npos) << why;
  p = ThreeSets();
  p.sets[0].modulation.assign(4, 1.0);
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_THROW(ScheduledCompensator<double>{p}, std::invalid_argument);
  const std::vector<double> y(8, 1.0), bad = {std::nan("")};
  std::vector<double> yc(8);
  EXPECT_THROW(CompensateScheduledLog(ThreeSets(), y, bad, yc, {}), std::invalid_argument);
}

TEST(Schedule, ResamplingForFirmwareIsExactForLinearAndBoundedForGeometric) {
  double err = -1;
  const ScheduledParams lin = ThreeSets(ScheduleInterpolation::kLinear).Resampled(4, &err);
  EXPECT_EQ(lin.num_sets(), 9);
  EXPECT_LT(err, 1e-15);
  const ScheduledParams geo = ThreeSets().Resampled(8, &err);
  EXPECT_EQ(geo.interpolation, ScheduleInterpolation::kLinear);
  EXPECT_EQ(geo.num_sets(), 17);
  // Linear between nodes 0.05 apart on a sum growing 3x per 0.4: a relative error of about
  // (ln 3 / 8)^2 / 8 = 0.24%, of the largest sum 0.18: 4.2e-4, plus the shares' part.
  EXPECT_GT(err, 0.0);
  EXPECT_LT(err, 1e-3);
  double err4 = 0;
  ThreeSets().Resampled(4, &err4);
  EXPECT_GT(err4, 3.0 * err);  // quadratic in the node spacing
}

TEST(FirmwareCore, ScheduledFloatMatchesTheHostBitForBit) {
  const ScheduledParams p = ThreeSets(ScheduleInterpolation::kLinear);
  std::vector<float> s, phi, w;
  for (int k = 0; k < 3; ++k) {
    s.push_back(static_cast<float>(p.values[k]));
    for (int i = 0; i < 4; ++i) {
      phi.push_back(static_cast<float>(p.sets[k].phi[i]));
      w.push_back(static_cast<float>(p.sets[k].w[i]));
    }
  }
  xmr_ld_sched_f32 core{};
  ASSERT_EQ(xmr_ld_sched_f32_init(&core, 4, 3, s.data(), phi.data(), w.data(), 360.0f), 0);
  ScheduledCompensator<float> host(p);
  const auto y = Trajectory(7);
  auto sched = [](size_t k) {  // across the whole range and beyond it, steps now and then
    return static_cast<float>(0.8 + 0.55 * std::sin(0.003 * k) + (k % 500 < 3 ? 0.2 : 0.0));
  };
  xmr_ld_sched_f32_reset(&core, static_cast<float>(y[0]), sched(0));
  host.ResetNeutral(static_cast<float>(y[0]), sched(0));
  for (size_t k = 0; k < y.size(); ++k) {
    const float v = static_cast<float>(y[k]);
    ASSERT_EQ(xmr_ld_sched_f32_compensate(&core, v, sched(k)), host.Compensate(v, sched(k))) << k;
  }
  std::vector<float> descending = {0.8f, 0.4f, 1.2f};
  EXPECT_EQ(xmr_ld_sched_f32_init(&core, 4, 3, descending.data(), phi.data(), w.data(), 360.0f),
            -1);
  EXPECT_EQ(xmr_ld_sched_f32_init(&core, 4, 1, s.data(), phi.data(), w.data(), 360.0f), -1);
}

TEST(FirmwareCore, ScheduledQ32AgreesWithDoubleWithinATenThousandthOfThePeriod) {
  const ScheduledParams p = ThreeSets(ScheduleInterpolation::kLinear);
  std::vector<int32_t> s, phi, w;
  for (int k = 0; k < 3; ++k) {
    s.push_back(static_cast<int32_t>(std::llround(p.values[k] * 1e6)));  // um
    for (int i = 0; i < 4; ++i) {
      phi.push_back(static_cast<int32_t>(std::llround(p.sets[k].phi[i] / 360.0 * 4294967296.0)));
      w.push_back(static_cast<int32_t>(std::llround(p.sets[k].w[i] * 2147483648.0)));
    }
  }
  xmr_ld_sched_q32 core{};
  ASSERT_EQ(xmr_ld_sched_q32_init(&core, 4, 3, s.data(), phi.data(), w.data()), 0);
  ScheduledCompensator<double> host(p);
  const auto y = Trajectory(8);
  auto sched = [](size_t k) { return 0.8 + 0.55 * std::sin(0.003 * k); };
  auto b32 = [](double deg) {
    return static_cast<uint32_t>(std::llround(deg / 360.0 * 4294967296.0) & 0xffffffffLL);
  };
  xmr_ld_sched_q32_reset(&core, b32(y[0]), static_cast<int32_t>(std::llround(sched(0) * 1e6)));
  host.ResetNeutral(y[0], std::llround(sched(0) * 1e6) * 1e-6);
  uint32_t worst = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    const int32_t sq = static_cast<int32_t>(std::llround(sched(k) * 1e6));
    const uint32_t out = xmr_ld_sched_q32_compensate(&core, b32(y[k]), sq);
    const int32_t d = static_cast<int32_t>(out - b32(host.Compensate(y[k], sq * 1e-6)));
    worst = std::max(worst, static_cast<uint32_t>(d < 0 ? -d : d));
  }
  EXPECT_LT(worst, 429497u);  // 1e-4 of the period
  EXPECT_GT(worst, 0u);       // fixed point does round: the comparison is a real one
}

}  // namespace
}  // namespace xmr::compensator
