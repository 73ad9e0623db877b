// Calibration from one sweep (paper section 2.1): round trips on known models, common-mode
// errors, noise, and every failure a user can cause.
#include "xmrsim/compensator/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "tests/support/example_log.h"
#include "tests/support/fixtures.h"
#include "tests/support/measured.h"
#include "xmrsim/common/constants.h"
#include "xmrsim/common/random.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

double MaxRelError(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]) / std::abs(b[i]));
  return worst;
}

struct Sweep {
  std::vector<double> x, y;
};

Sweep KnownSweep(const LaggingDomainParams& truth, bool down_first, double step = 0.01) {
  Sweep s;
  s.x = down_first ? sim::CalibrationSweep(300, 100, 300, step)
                   : sim::CalibrationSweep(100, 300, 100, step);
  s.y = testing::Forward(truth, s.x);
  return s;
}

class RoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(RoundTrip, RecoversWeightsWithLengthGiven) {
  const auto truth = testing::EquidistantTruth(5, 30.0);
  const auto s = KnownSweep(truth, GetParam());
  CalibrationOptions o;
  o.num_domains = 5;
  o.length = 30.0;
  o.input = ModelInput::kReference;
  o.period = 0;
  o.method = CalibrationMethod::kPaper;
  const auto c = Calibrate(s.x, s.y, o);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_EQ(c.direction, GetParam() ? -1 : +1);
  EXPECT_LT(MaxRelError(c.params.w, truth.w), 1e-9);
  EXPECT_LT(MaxRelError(c.params.phi, truth.phi), 1e-12);
  EXPECT_EQ(c.turn_index, 20000u);
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
  // The whole-sweep fit solves normal equations of nearly collinear lag columns (saturated lags
  // are constant multiples of one another): the weights come back to ~1e-8, not 1e-13.
  o.method = CalibrationMethod::kWholeSweep;
  const auto w = Calibrate(s.x, s.y, o);
  ASSERT_TRUE(w.success) << w.message;
  EXPECT_LT(MaxRelError(w.params.w, truth.w), 1e-7);
  EXPECT_LT(MaxRelError(w.params.phi, truth.phi), 1e-12);
  EXPECT_EQ(w.turn_index, 20000u);
  EXPECT_TRUE(w.compensable);
}

TEST_P(RoundTrip, RecoversWeightsAndLengthDetected) {
  const auto truth = testing::EquidistantTruth(5, 30.0);
  const auto s = KnownSweep(truth, GetParam());
  CalibrationOptions o;
  o.num_domains = 5;
  o.input = ModelInput::kReference;
  o.period = 0;
  const auto c = Calibrate(s.x, s.y, o);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_TRUE(c.length_detected);
  EXPECT_NEAR(c.length, 30.0, 0.01 * 30.0);
  EXPECT_LT(MaxRelError(c.params.w, truth.w), 0.01);
  std::printf("[ measured ] detected L = %.9g (true 30), max relative weight error %.3g\n",
              c.length, MaxRelError(c.params.w, truth.w));
  // t2 sits where the post-turn travel reaches L.
  EXPECT_NEAR(std::abs(s.x[c.saturation_index] - s.x[c.turn_index]), c.length, 0.02);
}

std::string DirectionName(const ::testing::TestParamInfo<bool>& p) {
  return p.param ? "DownTurnUp" : "UpTurnDown";
}
INSTANTIATE_TEST_SUITE_P(Directions, RoundTrip, ::testing::Values(true, false), DirectionName);

TEST(Calibration, OutputFedModelCompensatesItsOwnSweep) {
  // Paper default: the sensor output feeds the model. Calibrated on a reference-driven truth,
  // the output-fed model is an approximation; the test measures how good.
  const auto truth = testing::TypicalTruth();
  xmr::testing::ExampleLogOptions eo;
  const auto log = xmr::testing::MakeExampleLog(eo);
  CalibrationOptions o;
  o.num_domains = 8;
  const auto c = Calibrate(log.cal_x, log.cal_y, o);
  ASSERT_TRUE(c.success) << c.message;
  std::vector<double> yc(log.val_y.size());
  CompensateLog(c.params, CompensationMode::kFeedOutput, log.val_y, yc, {});
  const double before = ComputeHme(log.val_x, log.val_y, {}).hme;
  const double after = ComputeHme(log.val_x, yc, {}).hme;
  EXPECT_NEAR(before, truth.loop_width(), 1e-6);
  std::printf("[ measured ] output-fed N = 8: HME %.5g -> %.5g deg, gain %.2f%%\n", before, after,
              100 * Gain(before, after));
  xmr::testing::Measured("gain", Gain(before, after));
  EXPECT_GT(Gain(before, after), 0.95);
}

TEST(Calibration, CommonModeHarmonicsThreeTimesTheHysteresisDoNotLeak) {
  xmr::testing::ExampleLogOptions eo;
  const double hyst = eo.truth.loop_width();  // 0.57 deg
  eo.harmonic2_deg = 3.0 * hyst;
  eo.harmonic4_deg = 0.5 * hyst;
  eo.noise_deg = 0.002;
  eo.seed = 5;
  const auto log = xmr::testing::MakeExampleLog(eo);
  for (ModelInput input : {ModelInput::kOutput, ModelInput::kReference}) {
    CalibrationOptions o;
    o.num_domains = 5;
    o.input = input;
    o.filter_window = 15;
    const auto c = Calibrate(log.cal_x, log.cal_y, o);
    ASSERT_TRUE(c.success) << c.message;
    const auto mode =
        input == ModelInput::kOutput ? CompensationMode::kFeedOutput : CompensationMode::kInverse;
    std::vector<double> yc(log.val_y.size());
    CompensateLog(c.params, mode, log.val_y, yc, {});
    const double before = ComputeHme(log.val_x, log.val_y, {}).hme;
    const double after = ComputeHme(log.val_x, yc, {}).hme;
    std::printf(
        "[ measured ] harmonics 3x hysteresis + noise, %s/%s: HME %.4g -> %.4g deg, gain %.2f%%\n",
        ToString(input), ToString(mode), before, after, 100 * Gain(before, after));
    xmr::testing::Measured(std::string("gain_") + ToString(input), Gain(before, after));
    EXPECT_GE(Gain(before, after), 0.85);
    // Without the common-mode removal the harmonics leak into the weights.
    o.remove_common_mode = false;
    const auto leaky = Calibrate(log.cal_x, log.cal_y, o);
    if (leaky.success) {
      std::vector<double> yl(log.val_y.size());
      CompensateLog(leaky.params, mode, log.val_y, yl, {});
      EXPECT_GT(ComputeHme(log.val_x, yl, {}).hme, after);
    }
  }
}

TEST(Calibration, HammingFilterKeepsConstantsAndLinesAndCutsNoise) {
  std::vector<double> c(50, 3.0), line(50), noisy(2000);
  for (int i = 0; i < 50; ++i) line[i] = 0.5 * i;
  xmr::GaussianSource g(3);
  for (auto& v : noisy) v = g.Next();
  for (double v : HammingSmooth(c, 9)) EXPECT_DOUBLE_EQ(v, 3.0);
  const auto ls = HammingSmooth(line, 9);
  for (int i = 5; i < 45; ++i) EXPECT_NEAR(ls[i], line[i], 1e-12);
  const auto ns = HammingSmooth(noisy, 21);
  double var = 0;
  for (double v : ns) var += v * v;
  EXPECT_LT(var / ns.size(), 0.2);
}

TEST(Calibration, WarnsAboutNegativeWeights) {
  // A truth whose error curve bends the other way in the middle: w_2 < 0.
  const LaggingDomainParams truth{{3, 6, 9}, {0.05, -0.02, 0.04}, 0, {}};
  const auto s = KnownSweep(truth, true);
  CalibrationOptions o;
  o.method = CalibrationMethod::kPaper;  // the segment slopes can imply w < 0
  o.num_domains = 3;
  o.length = 18;
  o.input = ModelInput::kReference;
  o.period = 0;
  const auto c = Calibrate(s.x, s.y, o);
  ASSERT_TRUE(c.success) << c.message;
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings.front().find("negative weights at domains 2"), std::string::npos)
      << c.warnings.front();
  // The whole-sweep fit keeps every weight >= 0 (non-negative least squares).
  o.method = CalibrationMethod::kWholeSweep;
  o.min_self_check_gain = -1e9;
  const auto w = Calibrate(s.x, s.y, o);
  ASSERT_TRUE(w.success) << w.message;
  for (double wi : w.params.w) EXPECT_GE(wi, 0.0);
}

// ---- failures: a summary that says what is wrong, never silent garbage ----

CalibrationSummary CalibrateRef(const std::vector<double>& x, const std::vector<double>& y, int n,
                                double l = 0) {
  CalibrationOptions o;
  o.num_domains = n;
  o.length = l;
  o.input = ModelInput::kReference;
  o.period = 0;
  return Calibrate(x, y, o);
}

TEST(CalibrationFailure, NoTurningPoint) {
  std::vector<double> x;
  for (int i = 0; i < 1000; ++i) x.push_back(i * 0.1);
  const auto c = CalibrateRef(x, x, 5);
  EXPECT_FALSE(c.success);
  EXPECT_NE(c.message.find("no turning point"), std::string::npos) << c.message;
}

// A given L longer than the sweep's return leg cannot be fitted: refused, saying why.
TEST(CalibrationFailure, SweepShorterThanAGivenL) {
  const auto truth = testing::EquidistantTruth(5, 30.0);
  Sweep s;
  s.x = sim::CalibrationSweep(300, 100, 120, 0.01);  // only 20 back, L = 30
  s.y = testing::Forward(truth, s.x);
  const auto c = CalibrateRef(s.x, s.y, 5, 30.0);
  EXPECT_FALSE(c.success);
  EXPECT_NE(c.message.find("too short to saturate"), std::string::npos) << c.message;
}

// A sweep that turns back before the error has saturated (0.67 L here) shows the reversal curve
// F(t) of the hysteresis up to its return travel t_max. A play-operator model with L = t_max
// reproduces every loop of amplitude up to t_max: a play that never clamps within the amplitude
// acts alike whether it would clamp at t_max or later. So L is set to the return travel, with a
// warning that larger motion is extrapolated; under noise too (every draw). Loops within the
// sweep's amplitude are then compensated nearly exactly; and the error saturating before the
// sweep turns back but after half its return (a plateau shorter than L) places L by that
// plateau.
TEST(Calibration, ASweepThatTurnsBackBeforeLFitsTheLoopsWithinItsAmplitude) {
  const auto truth = testing::EquidistantTruth(5, 30.0);  // L = 30: plays clamp at 6..30
  const std::vector<double> hold_x = sim::ValidationRun(102, 118, 0.01, 4, 40, 3);  // within 20
  for (uint64_t seed = 0; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    Sweep s;
    s.x = sim::CalibrationSweep(300, 100, 120, 0.01);  // only 20 back
    s.y = testing::Forward(truth, s.x);
    GaussianSource g(seed);
    if (seed > 0)
      for (double& y : s.y) y += 0.003 * g.Next();
    CalibrationOptions o;
    o.num_domains = 0;
    o.period = 0;
    o.input = ModelInput::kReference;  // the truth's own input: its travel is the reference's
    const auto c = Calibrate(s.x, s.y, o);
    ASSERT_TRUE(c.success) << c.message;
    EXPECT_EQ(c.length_basis, LengthBasis::kTurnBack);
    EXPECT_NEAR(c.length, 20.0, 0.05);
    bool warned = false;
    for (const auto& w : c.warnings) warned = warned || w.find("still changing") != w.npos;
    EXPECT_TRUE(warned);
    // Loops of up to 16 within the sweep's 20, after the sweep (the same log).
    std::vector<double> all = s.x;
    all.insert(all.end(), hold_x.begin(), hold_x.end());
    const std::vector<double> y = testing::Forward(truth, all);
    std::vector<double> yc(y.size());
    CompensateLog(c.params, DefaultMode(o.input), y, yc, {});
    HmeOptions ho;
    ho.period = 0;
    const auto tail = [&](const std::vector<double>& v) {
      return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(s.x.size()), v.end());
    };
    const double before = ComputeHme(hold_x, tail(y), ho).hme;
    const double after = ComputeHme(hold_x, tail(yc), ho).hme;
    std::printf(
        "[ measured ] seed %d: L = %.4g, loops within the sweep: HME %.4g -> %.4g (%.1f%%)\n",
        static_cast<int>(seed), c.length, before, after, 100 * Gain(before, after));
    EXPECT_GT(Gain(before, after), 0.99) << before << " -> " << after;
  }
  // Plays that all clamp by 24 (L = 24) on a sweep that turns back 40: a plateau of 16, shorter
  // than L, places it.
  const auto early = testing::EquidistantTruth(4, 24.0);
  Sweep e;
  e.x = sim::CalibrationSweep(300, 100, 140, 0.01);
  e.y = testing::Forward(early, e.x);
  CalibrationOptions o;
  o.num_domains = 4;
  o.period = 0;
  o.input = ModelInput::kReference;
  const auto c = Calibrate(e.x, e.y, o);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_EQ(c.length_basis, LengthBasis::kShortPlateau);
  EXPECT_NEAR(c.length, 24.0, 0.1);
}

// A return leg too short for the segments of the model is refused, and says why: how far it
// travels against what N segments need.
TEST(CalibrationFailure, AReturnTooShortToEstimateL) {
  const auto truth = testing::EquidistantTruth(5, 30.0);
  Sweep s;
  s.x = sim::CalibrationSweep(300, 100, 100.1, 0.01);  // 10 samples back
  s.y = testing::Forward(truth, s.x);
  const auto c = CalibrateRef(s.x, s.y, 5);
  EXPECT_FALSE(c.success);
  EXPECT_NE(c.message.find("too large for this sweep"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("the model input travels 0.1"), std::string::npos) << c.message;
}

// N = 0: the order chosen by the data. A truth of 2 equidistant domains is fitted exactly by
// N = 2 and by every N whose lags contain its own (4, 6, 8, ...): the smallest, 2, is chosen. A
// truth of 8 needs 8: fewer leave a residual far above the noise. With noise of the loop's size,
// more order than 1-2 fits nothing but noise.
TEST(Calibration, AutomaticOrderIsTheSmallestTheDataSupport) {
  for (const auto& [truth_n, expect] : {std::pair{2, 2}, std::pair{8, 8}}) {
    const auto truth = testing::EquidistantTruth(truth_n, 30.0);
    auto s = KnownSweep(truth, true, 0.02);
    GaussianSource g(5);
    for (double& y : s.y) y += 1e-4 * g.Next();
    const auto c = CalibrateRef(s.x, s.y, 0, 30);
    ASSERT_TRUE(c.success) << c.message;
    EXPECT_TRUE(c.domains_auto);
    EXPECT_EQ(c.params.num_domains(), expect) << "truth N = " << truth_n;
    EXPECT_EQ(c.domains_scan.size(), static_cast<size_t>(kMaxAutoDomains));
    EXPECT_NEAR(c.length, 30.0, 1e-9);
  }
  const auto truth = testing::EquidistantTruth(8, 30.0);
  auto s = KnownSweep(truth, true, 0.02);
  GaussianSource g(6);
  for (double& y : s.y) y += 0.5 * truth.loop_width() * g.Next();
  const auto c = CalibrateRef(s.x, s.y, 0, 30);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_LE(c.params.num_domains(), 3);
}

// A leading loop (the up branch above the down branch): the lagging fit finds no weight, the
// mirrored log's fit gives the weights with their sign, and the model compensates the sweep.
TEST(Calibration, ALeadingLoopIsFittedWithNegativeWeights) {
  auto truth = testing::EquidistantTruth(4, 30.0);
  for (double& w : truth.w) w = -w;
  const auto s = KnownSweep(truth, true, 0.02);
  const auto c = CalibrateRef(s.x, s.y, 4, 30);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_TRUE(c.compensable) << c.verdict;
  EXPECT_TRUE(c.leading);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.params.w[i], truth.w[i], 1e-6) << i;
  ASSERT_TRUE(c.self_check.valid);
  EXPECT_GT(c.self_check.gain, 0.99);
  // A lagging one is left as it is.
  const auto lag =
      CalibrateRef(KnownSweep(testing::EquidistantTruth(4, 30.0), true, 0.02).x,
                   KnownSweep(testing::EquidistantTruth(4, 30.0), true, 0.02).y, 4, 30);
  EXPECT_FALSE(lag.leading);
}

TEST(CalibrationFailure, DomainCountOutOfRange) {
  const auto s = KnownSweep(testing::EquidistantTruth(5, 30.0), true, 1.0);
  auto c = CalibrateRef(s.x, s.y, -1, 30);
  EXPECT_FALSE(c.success);
  EXPECT_NE(c.message.find("N = -1"), std::string::npos) << c.message;
  c = CalibrateRef(s.x, s.y, 40, 30);  // L/N = 0.75 with 1.0 steps
  EXPECT_FALSE(c.success);
  EXPECT_NE(c.message.find("too large for this sweep"), std::string::npos) << c.message;
}

TEST(CalibrationFailure, NotFiniteNamesTheSample) {
  auto s = KnownSweep(testing::EquidistantTruth(5, 30.0), true, 1.0);
  s.y[17] = NAN;
  const auto c = CalibrateRef(s.x, s.y, 5);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.failure_index, 17u);
  EXPECT_NE(c.message.find("not finite"), std::string::npos) << c.message;
}

TEST(CalibrationFailure, NonMonotonicSweepNamesTheSample) {
  auto s = KnownSweep(testing::EquidistantTruth(5, 30.0), true, 1.0);
  s.x[50] = s.x[48];  // a step back before the turn
  const auto c = CalibrateRef(s.x, s.y, 5);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.failure_index, 50u);
  EXPECT_NE(c.message.find("not monotonic"), std::string::npos) << c.message;
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// Do no harm: a sweep without hysteresis (common-mode harmonics and noise only) gives no model
// that reduces its HME, so the calibration hands out the identity and says why.
TEST(CalibrationGuard, NoHysteresisIsNotCompensable) {
  xmr::testing::ExampleLogOptions eo;
  eo.truth.w = {0.0, 0.0, 0.0, 0.0};
  eo.harmonic2_deg = 0.05;
  eo.noise_deg = 0.003;
  const auto log = xmr::testing::MakeExampleLog(eo);
  CalibrationOptions o;
  o.num_domains = 4;
  o.length = 14.0;
  const auto c = Calibrate(log.cal_x, log.cal_y, o);
  ASSERT_TRUE(c.success) << c.message;
  ASSERT_TRUE(c.self_check.valid) << c.self_check.message;
  EXPECT_LT(c.self_check.gain, 0.15);
  EXPECT_FALSE(c.compensable);
  EXPECT_EQ(c.verdict.rfind("not compensable: ", 0), 0u) << c.verdict;
  for (double w : c.params.w) EXPECT_EQ(w, 0.0);
  EXPECT_EQ(c.fitted_w.size(), 4u);
  // The identity model leaves the log as it is: it cannot make the error worse.
  std::vector<double> yc(log.val_y.size());
  CompensateLog(c.params, CompensationMode::kFeedOutput, log.val_y, yc, {});
  EXPECT_EQ(yc, log.val_y);
  // A threshold below any gain keeps the fitted model (and still reports the rating).
  o.min_self_check_gain = -1e9;
  const auto kept = Calibrate(log.cal_x, log.cal_y, o);
  EXPECT_TRUE(kept.compensable);
  EXPECT_EQ(kept.params.w, c.fitted_w);
}

// A sweep whose hysteresis is at the noise floor, with L detected: whatever the draw of its
// noise, the calibration reaches a verdict instead of failing. Before the plateau test allowed
// for the slope the plateau's noise alone makes, some draws failed as "too short to saturate"
// and others did not (a distance sweep of a hysteresis-free film had error rows at 3 of its 10
// distances). A sweep that really is too short still fails (CalibrationFailure above).
TEST(CalibrationGuard, HysteresisAtTheNoiseFloorGetsAVerdictWhateverTheNoise) {
  int refused = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    xmr::testing::ExampleLogOptions eo;
    eo.truth.w = {0.0, 0.0, 0.0, 0.0};
    eo.harmonic2_deg = 0.05;
    eo.noise_deg = 0.003;
    eo.seed = seed;
    const auto log = xmr::testing::MakeExampleLog(eo);
    CalibrationOptions o;
    o.num_domains = 4;
    o.method = CalibrationMethod::kWholeSweep;
    const auto c = Calibrate(log.cal_x, log.cal_y, o);
    ASSERT_TRUE(c.success) << "seed " << seed << ": " << c.message;
    // No model that makes the sweep's error worse is handed out.
    std::vector<double> yc(log.cal_y.size());
    CompensateLog(c.params, CompensationMode::kFeedOutput, log.cal_y, yc, {});
    EXPECT_LE(ComputeHme(log.cal_x, yc, {}).hme, ComputeHme(log.cal_x, log.cal_y, {}).hme)
        << "seed " << seed;
    refused += c.compensable ? 0 : 1;
  }
  // Noise gives no gain worth a model: most draws are refused.
  std::printf("[ measured ] %d of 12 noise-floor sweeps refused\n", refused);
  EXPECT_GE(refused, 9);
}

// The self-check rates the model where it matters: a known hysteresis is removed on its sweep,
// and the rating predicts the validation gain.
TEST(CalibrationGuard, RealHysteresisPassesTheSelfCheck) {
  xmr::testing::ExampleLogOptions eo;
  eo.harmonic2_deg = 0.3;
  eo.noise_deg = 0.002;
  const auto log = xmr::testing::MakeExampleLog(eo);
  CalibrationOptions o;
  o.num_domains = 8;
  const auto c = Calibrate(log.cal_x, log.cal_y, o);
  ASSERT_TRUE(c.success) << c.message;
  ASSERT_TRUE(c.self_check.valid) << c.self_check.message;
  EXPECT_TRUE(c.compensable) << c.verdict;
  EXPECT_GT(c.self_check.gain, 0.8);
  EXPECT_NEAR(c.self_check.hme_before, testing::TypicalTruth().loop_width(), 0.05);
  std::vector<double> yc(log.val_y.size());
  CompensateLog(c.params, CompensationMode::kFeedOutput, log.val_y, yc, {});
  const double val_gain =
      Gain(ComputeHme(log.val_x, log.val_y, {}).hme, ComputeHme(log.val_x, yc, {}).hme);
  std::printf("[ measured ] self-check gain %.3f, validation gain %.3f\n", c.self_check.gain,
              val_gain);
  EXPECT_NEAR(c.self_check.gain, val_gain, 0.1);
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// Issue 13's known-answer test: a Lagging-domain truth under common-mode harmonics that repeat
// every period (360 deg) and every two periods (720 deg, an AMR bridge over a pole pair), five
// times the hysteresis, plus noise. The whole-sweep fit over two periods recovers the weights
// and L; the paper's segment method, for comparison, is reported.
TEST(WholeSweepFit, RecoversAKnownModelUnderHarmonicsOfOneAndTwoPeriods) {
  const LaggingDomainParams truth = testing::EquidistantTruth(4, 24.0, 360.0);
  const double loop = truth.loop_width();  // 2 sum w phi [deg]
  const std::vector<double> xu = sim::CalibrationSweep(360.0 * 7, 360.0, 360.0 * 7, 0.25);
  LaggingDomainModel<double> m(truth);
  m.ResetNeutral(xu.front());
  const std::vector<double> forward = ApplyForward(m, xu);
  xmr::GaussianSource noise(11);
  std::vector<double> x(xu.size()), y(xu.size());
  const double a360 = 2.5 * loop, a720 = 2.5 * loop;  // together five times the loop
  for (size_t k = 0; k < xu.size(); ++k) {
    const double r = xu[k] * kDegToRad;
    const double h = a360 * std::sin(r + 0.4) + a720 * std::sin(0.5 * r + 1.1);
    x[k] = WrapPositive(xu[k], 360.0);
    y[k] = WrapPositive(forward[k] + h + 0.002 * noise.Next(), 360.0);
  }
  CalibrationOptions o;
  o.num_domains = 4;
  o.input = ModelInput::kReference;
  o.common_mode_periods = 2;
  const auto c = Calibrate(x, y, o);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_TRUE(c.compensable) << c.verdict;
  EXPECT_NEAR(c.length, 24.0, 0.5);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.params.w[i], truth.w[i], 0.1 * truth.w[i]) << i;
  std::printf(
      "[ measured ] whole sweep, 720-deg common mode: L = %.3f (24), w = %.4f %.4f %.4f "
      "%.4f (truth %.4f %.4f %.4f %.4f), self-check %.1f%%\n",
      c.length, c.params.w[0], c.params.w[1], c.params.w[2], c.params.w[3], truth.w[0], truth.w[1],
      truth.w[2], truth.w[3], 100 * c.self_check.gain);
  double worst_w = 0;
  for (int i = 0; i < 4; ++i) worst_w = std::max(worst_w, std::abs(c.params.w[i] / truth.w[i] - 1));
  xmr::testing::Measured("length_deg", c.length);
  xmr::testing::Measured("worst_relative_weight_error", worst_w);
  xmr::testing::Measured("fit_rms_deg", c.fit_rms);
  // One period of common mode cannot follow the 720-deg harmonic: a worse fit.
  o.common_mode_periods = 1;
  const auto one = Calibrate(x, y, o);
  ASSERT_TRUE(one.success) << one.message;
  EXPECT_GT(one.fit_rms, 3 * c.fit_rms);
  xmr::testing::Measured("fit_rms_one_period_deg", one.fit_rms);
  o.method = CalibrationMethod::kPaper;
  const auto paper = Calibrate(x, y, o);
  std::printf(
      "[ measured ] same log: one-period common mode %s (rms %.4g vs %.4g); paper method "
      "%s, L = %.3f\n",
      one.success ? "fits" : "fails", one.fit_rms, c.fit_rms,
      paper.success ? "succeeds" : paper.message.c_str(), paper.length);
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// A log of a known model: x along xu (wrapped), y = x + the model's error + a common mode
// `harmonic` sin(2 x) + noise (sd 0.002), all in degrees.
std::pair<std::vector<double>, std::vector<double>> KnownModelLog(const LaggingDomainParams& truth,
                                                                  const std::vector<double>& xu,
                                                                  uint64_t seed, double harmonic) {
  LaggingDomainModel<double> m(truth);
  m.ResetNeutral(WrapPositive(xu.front(), 360.0));
  xmr::GaussianSource noise(seed);
  std::vector<double> x, y;
  for (size_t k = 0; k < xu.size(); ++k) {
    const double xw = WrapPositive(xu[k], 360.0);
    const double err = k ? m.Update(xw) : 0.0;
    x.push_back(xw);
    y.push_back(WrapPositive(
        xw + err + harmonic * std::sin(2 * xu[k] * kDegToRad) + 0.002 * noise.Next(), 360.0));
  }
  return {x, y};
}

// A hysteresis whose width varies +-35% over the period (as TMR's does): automatic L succeeds
// with the plain model, and the position model recovers the modulation and compensates better.
TEST(PositionModel, RecoversAWidthThatVariesOverThePeriod) {
  LaggingDomainParams truth = testing::EquidistantTruth(4, 24.0, 360.0);
  truth.modulation.resize(64);
  for (size_t j = 0; j < 64; ++j)
    truth.modulation[j] = 1.0 + 0.35 * std::cos(2.0 * kPi * (static_cast<double>(j) + 0.5) / 64);
  auto make = [&](const std::vector<double>& xu, uint64_t seed) {
    return KnownModelLog(truth, xu, seed, 0.3);
  };
  const auto [cx, cy] = make(sim::CalibrationSweep(360.0 * 7, 360.0 + 90.0, 360.0 * 7, 0.25), 1);
  const auto [vx, vy] = make(sim::ValidationRun(360.0, 360.0 * 7, 0.25, 100, 30, 4), 2);
  CalibrationOptions o;
  o.num_domains = 4;
  const auto plain = Calibrate(cx, cy, o);
  ASSERT_TRUE(plain.success) << plain.message;
  o.position_model = true;
  const auto pos = Calibrate(cx, cy, o);
  ASSERT_TRUE(pos.success) << pos.message;
  ASSERT_EQ(pos.params.modulation.size(), 64u);
  ASSERT_EQ(pos.modulation_coefficients.size(), 4u);
  EXPECT_NEAR(pos.modulation_coefficients[0], 0.35, 0.07);  // a_1
  EXPECT_NEAR(pos.modulation_coefficients[1], 0.0, 0.07);   // b_1
  // Structured bindings are captured by name: clang 14 (the fuzz build) cannot capture them
  // implicitly.
  auto gain = [&vx = vx, &vy = vy](const LaggingDomainParams& p) {
    std::vector<double> yc(vy.size());
    CompensateLog(p, CompensationMode::kFeedOutput, vy, yc, {});
    return Gain(ComputeHme(vx, vy, {}).hme, ComputeHme(vx, yc, {}).hme);
  };
  const double g_plain = gain(plain.params), g_pos = gain(pos.params);
  std::printf(
      "[ measured ] +-35%% width: L plain %.2f; a1 = %.3f b1 = %.3f; validation gain plain "
      "%.1f%%, position %.1f%%\n",
      plain.length, pos.modulation_coefficients[0], pos.modulation_coefficients[1], 100 * g_plain,
      100 * g_pos);
  EXPECT_GT(g_pos, g_plain + 0.1);
  // The position model has no exact inverse.
  EXPECT_THROW(InverseOf(pos.params), std::invalid_argument);
}

// A width that ripples four times per period (an AMR bridge whose strips lie in four
// directions, docs/film.md): order 2 cannot follow it, order 4 recovers the 4th harmonic.
TEST(PositionModel, HigherOrdersFollowAFourfoldRipple) {
  LaggingDomainParams truth = testing::EquidistantTruth(4, 24.0, 360.0);
  truth.modulation.resize(64);
  for (size_t j = 0; j < 64; ++j)
    truth.modulation[j] = 1.0 + 0.5 * std::cos(4 * 2.0 * kPi * (static_cast<double>(j) + 0.5) / 64);
  auto make = [&](const std::vector<double>& xu, uint64_t seed) {
    return KnownModelLog(truth, xu, seed, 0.0);
  };
  const auto [cx, cy] = make(sim::CalibrationSweep(360.0 * 7, 360.0 + 90.0, 360.0 * 7, 0.25), 1);
  const auto [vx, vy] = make(sim::ValidationRun(360.0, 360.0 * 7, 0.25, 100, 30, 4), 2);
  // Structured bindings are captured by name: clang 14 (the fuzz build) cannot capture them
  // implicitly.
  auto gain = [&vx = vx, &vy = vy](const LaggingDomainParams& p) {
    std::vector<double> yc(vy.size());
    CompensateLog(p, CompensationMode::kFeedOutput, vy, yc, {});
    return Gain(ComputeHme(vx, vy, {}).hme, ComputeHme(vx, yc, {}).hme);
  };
  CalibrationOptions o;
  o.num_domains = 4;
  o.position_model = true;
  o.modulation_order = 2;
  const auto two = Calibrate(cx, cy, o);
  o.modulation_order = 4;
  const auto four = Calibrate(cx, cy, o);
  ASSERT_TRUE(two.success && four.success) << two.message << four.message;
  ASSERT_EQ(four.modulation_coefficients.size(), 8u);
  EXPECT_NEAR(four.modulation_coefficients[6], 0.5, 0.1);  // a_4
  EXPECT_NEAR(four.modulation_coefficients[7], 0.0, 0.1);  // b_4
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(four.modulation_coefficients[k], 0.0, 0.1) << k;
  const double g2 = gain(two.params), g4 = gain(four.params);
  std::printf(
      "[ measured ] fourfold ripple: a4 = %.3f; validation gain order 2 %.1f%%, order 4 "
      "%.1f%%\n",
      four.modulation_coefficients[6], 100 * g2, 100 * g4);
  xmr::testing::Measured("a4", four.modulation_coefficients[6]);
  xmr::testing::Measured("gain_order_2", g2);
  xmr::testing::Measured("gain_order_4", g4);
  EXPECT_GT(g4, g2 + 0.1);
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// The near ties of the L search (CalibrationSummary::length_candidates), offered to a held-out
// choice: none where the sweep identifies L sharply (a loop far above the noise), several and
// spread where the residual is nearly flat in L (a loop of the noise's size), each fitting the
// sweep within the residual's own scatter of the chosen L.
TEST(WholeSweepFit, OffersTheNearTiesOfItsLengthSearch) {
  const std::vector<double> xu = sim::CalibrationSweep(360.0 * 7, 360.0 + 90.0, 360.0 * 7, 0.25);
  CalibrationOptions o;
  o.num_domains = 4;
  o.min_self_check_gain = -1e9;  // rate every L; the guard is not what is tested
  const auto [sx, sy] = KnownModelLog(testing::EquidistantTruth(4, 24.0, 360.0), xu, 3, 0.3);
  const auto sharp = Calibrate(sx, sy, o);
  ASSERT_TRUE(sharp.success) << sharp.message;
  EXPECT_TRUE(sharp.length_candidates.empty()) << sharp.length_candidates.front();
  LaggingDomainParams faint = testing::EquidistantTruth(4, 120.0, 360.0);
  for (double& w : faint.w) w *= 0.0005;
  const auto [fx, fy] = KnownModelLog(faint, xu, 4, 0.3);
  const auto flat = Calibrate(fx, fy, o);
  ASSERT_TRUE(flat.success) << flat.message;
  std::printf(
      "[ measured ] sharp L = %.2f with %zu near ties; faint loop (%.4f deg) L = %.2f, "
      "rms %.5f; near ties:",
      sharp.length, sharp.length_candidates.size(), faint.loop_width(), flat.length, flat.fit_rms);
  ASSERT_GE(flat.length_candidates.size(), 2u);
  EXPECT_LE(flat.length_candidates.size(), 4u);
  double lo = HUGE_VAL, hi = 0;
  for (double l : flat.length_candidates) {
    CalibrationOptions at = o;
    at.length = l;
    const auto c = Calibrate(fx, fy, at);
    ASSERT_TRUE(c.success) << l << ": " << c.message;
    std::printf(" %.1f (rms %.5f)", l, c.fit_rms);
    EXPECT_LE(c.fit_rms * c.fit_rms, flat.fit_rms * flat.fit_rms * 1.1) << l;
    EXPECT_GT(std::abs(l - flat.length), 1.0) << l;
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  std::printf("\n");
  EXPECT_GT(hi - lo, 60.0);
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// The model-family limit (compensator/held_out.h): the family fitted on an arbitrary log (random
// moves, not a sweep) recovers a truth of that family; a log whose loop width ripples over the
// period, which no constant-weight model follows, leaves the limit's fit residual far above the
// noise.
TEST(ModelFamilyLimit, RecoversATruthOfItsFamilyFromAnyLog) {
  const auto truth = testing::EquidistantTruth(4, 30.0, 360.0);
  const std::vector<double> xu = sim::ValidationRun(0, 1440, 0.05, 20, 40, 11);
  const std::vector<double> y = testing::Forward(truth, xu);
  std::vector<double> x(xu.size());
  for (size_t k = 0; k < xu.size(); ++k) x[k] = WrapPositive(xu[k], 360.0);
  const FamilyFit f = FitFamilyOnLog(x, y, 4, 30.0, ModelInput::kReference, 360.0, 1);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_DOUBLE_EQ(f.length, 30.0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(f.params.w[i], truth.w[i], 1e-6) << i;
  EXPECT_LT(f.rms, 1e-6);
  // The width rippling by +-50% four times a period: the family's best leaves a residual.
  std::vector<double> yr(y.size());
  for (size_t k = 0; k < y.size(); ++k)
    yr[k] = x[k] + (y[k] - x[k]) * (1.0 + 0.5 * std::cos(4 * xu[k] * std::numbers::pi / 180));
  const FamilyFit r = FitFamilyOnLog(x, yr, 4, 30.0, ModelInput::kReference, 360.0, 1);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.rms, 0.05 * truth.loop_width());
}

}  // namespace
}  // namespace xmr::compensator
