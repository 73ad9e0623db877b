// Bridges, electronics and decoding against their closed forms, and the electrical period
// through the scale field.
#include "xmrsim/sensor/bridge.h"

#include <gtest/gtest.h>

#include <cmath>

#include "xmrsim/common/constants.h"
#include "xmrsim/scale/multipole_scale.h"
#include "xmrsim/sensor/decoder.h"
#include "xmrsim/sensor/electronics.h"

namespace xmr::sensor {
namespace {

std::vector<FilmState> Saturated(double theta) {
  return std::vector<FilmState>(8, SaturatedFilm(theta));
}
const std::vector<Eigen::Vector2d> kNoField(8, Eigen::Vector2d::Zero());

TEST(Bridges, AmrOutputsMatchTheClosedForm) {
  for (bool barber : {false, true}) {
    BridgeOptions o;
    o.barber_poles = barber;
    const Bridges b(o);
    const double amp = 0.027 / (2 + 0.027);
    EXPECT_NEAR(b.IdealAmplitude(), amp, 1e-15);
    double peak = 0;
    for (double th = 0; th < 2 * kPi; th += 0.01) {
      const Eigen::Vector2d v = b.Output(Saturated(th), kNoField);
      EXPECT_NEAR(v.x(), amp * std::cos(2 * th), 1e-14);
      EXPECT_NEAR(v.y(), amp * std::sin(2 * th), 1e-14);
      peak = std::max(peak, std::abs(v.x()));
    }
    EXPECT_NEAR(peak, amp, 1e-6);
  }
}

// R = R0 + dR cos^2(theta - i), i the current's direction, so dR/dtheta = -dR sin 2(theta - i).
// A cell magnetized along its strip (theta = the strip's axis) is read at second order when the
// current runs along the strip, and at first order, with slope -+dR, when barber poles turn the
// current by +-45 deg: that is how barber poles reveal a strip's pinned edge cells
// (docs/film.md, "What the AMR readout sees of the edges").
TEST(Bridges, BarberPolesReadACellAlongItsStripAtFirstOrder) {
  for (bool barber : {false, true}) {
    BridgeOptions o;
    o.barber_poles = barber;
    const Bridges b(o);
    const double dr = o.r0_ohm * o.dr_over_r0, h = 1e-5;
    for (int e = 0; e < static_cast<int>(b.elements().size()); ++e) {
      const BridgeElement& el = b.elements()[static_cast<size_t>(e)];
      const double axis = el.axis_rad;
      const double slope = (b.Resistance(e, SaturatedFilm(axis + h), {0, 0}) -
                            b.Resistance(e, SaturatedFilm(axis - h), {0, 0})) /
                           (2 * h);
      EXPECT_NEAR(slope, -dr * std::sin(-2 * el.barber_rad), 1e-6 * dr) << e;
      EXPECT_NEAR(std::abs(slope), barber ? dr : 0.0, 1e-6 * dr) << e;
    }
  }
}

// The position layout (a scale sensor's): channel B is channel A's elements again, a quarter of
// the electrical period behind it along the travel. Given one film everywhere, both channels
// then read the same; the electrical quarter period comes from where they sit.
TEST(Bridges, PositionLayoutBuildsChannelBLikeChannelAAQuarterPeriodBehind) {
  for (BridgeKind kind : {BridgeKind::kAmr, BridgeKind::kTmr}) {
    BridgeOptions o;
    o.kind = kind;
    o.layout = BridgeLayout::kPosition;
    o.quarter_period_m = 0.5e-3;
    const Bridges b(o);
    ASSERT_EQ(b.elements().size(), 8u);
    for (size_t e = 0; e < 4; ++e) {
      const BridgeElement &a = b.elements()[e], &c = b.elements()[e + 4];
      EXPECT_EQ(a.channel, 0);
      EXPECT_EQ(c.channel, 1);
      EXPECT_DOUBLE_EQ(c.axis_rad, a.axis_rad) << e;
      EXPECT_DOUBLE_EQ(a.offset_m.norm(), 0.0) << e;
      EXPECT_DOUBLE_EQ(c.offset_m.x(), -0.5e-3) << e;
    }
    for (double th = 0; th < 2 * kPi; th += 0.1) {
      const Eigen::Vector2d v = b.Output(Saturated(th), kNoField);
      EXPECT_NEAR(v.y(), v.x(), 1e-15) << th;
    }
  }
  BridgeOptions bad;
  bad.layout = BridgeLayout::kPosition;  // no quarter period given
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("quarter_period_m"), std::string::npos) << why;
}

TEST(Bridges, TmrOutputsMatchTheClosedForm) {
  BridgeOptions o;
  o.kind = BridgeKind::kTmr;
  const Bridges b(o);
  EXPECT_NEAR(b.IdealAmplitude(), 1.0 / 3.0, 1e-15);  // TMR / (2 + TMR) at 100%
  for (double th = 0; th < 2 * kPi; th += 0.01) {
    const Eigen::Vector2d v = b.Output(Saturated(th), kNoField);
    EXPECT_NEAR(v.x(), std::cos(th) / 3.0, 1e-14);
    EXPECT_NEAR(v.y(), std::sin(th) / 3.0, 1e-14);
  }
  // One half-bridge of antiparallel references swings by TMR/(2 + TMR) peak to peak.
  const FilmState up = SaturatedFilm(0), down = SaturatedFilm(kPi);
  const double r_top_up = b.Resistance(0, up, {0, 0}), r_bot_up = b.Resistance(1, up, {0, 0});
  const double r_top_dn = b.Resistance(0, down, {0, 0}), r_bot_dn = b.Resistance(1, down, {0, 0});
  EXPECT_NEAR(r_bot_up / (r_top_up + r_bot_up) - r_bot_dn / (r_top_dn + r_bot_dn), 1.0 / 3.0,
              1e-14);
  EXPECT_NEAR(r_bot_up / r_top_up, 2.0, 1e-12);  // Rap = 2 Rp
}

TEST(Bridges, ExchangeBiasTiltsTheReferenceTowardsTheField) {
  BridgeOptions o;
  o.kind = BridgeKind::kTmr;
  o.exchange_bias_A_per_m = 20000;
  const Bridges b(o);
  const double th = 0.7;
  const std::vector<Eigen::Vector2d> strong(8,
                                            8000.0 * Eigen::Vector2d(std::cos(th), std::sin(th)));
  const Eigen::Vector2d rigid =
      Bridges(BridgeOptions{.kind = BridgeKind::kTmr}).Output(Saturated(th), strong);
  const Eigen::Vector2d tilted = b.Output(Saturated(th), strong);
  // Tilted references follow the field: less signal, and an angle error.
  EXPECT_LT(tilted.norm(), rigid.norm());
  EXPECT_NEAR(std::atan2(rigid.y(), rigid.x()), th, 1e-12);
  EXPECT_GT(std::abs(std::atan2(tilted.y(), tilted.x()) - th), 1e-3);
}

TEST(Bridges, PartialMagnetizationReducesTheAmrSignal) {
  const Bridges b(BridgeOptions{});
  FilmState half{{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0)}, {0.5, 0.5}};
  EXPECT_NEAR(b.Output(std::vector<FilmState>(8, half), kNoField).norm(), 0.0, 1e-15);
}

TEST(Decoding, IdealSignalsGiveTheAngleExactly) {
  for (double th = -3.1; th < 3.1; th += 0.05)
    EXPECT_NEAR(std::atan2(std::sin(th), std::cos(th)), th, 1e-15);
  PositionDecoder d(2e-3);
  d.Reset(0.0);
  double pos = 0;
  for (int k = 1; k <= 1000; ++k) pos = d.Update(std::remainder(2 * kPi * 3.0 * k / 1000, 2 * kPi));
  EXPECT_NEAR(pos, 3 * 2e-3, 1e-15);
}

TEST(Decoding, HeydemannCorrectionRemovesOffsetsGainAndPhaseErrors) {
  const double p = 0.13, q = -0.07, r = 1.1, s = 0.93, phi = 0.06;
  std::vector<double> a, b;
  for (int k = 0; k < 360; ++k) {
    const double psi = 2 * kPi * k / 360;
    a.push_back(p + r * std::cos(psi));
    b.push_back(q + s * std::sin(psi + phi));
  }
  const EllipseCorrection e = FitEllipse(a, b);
  EXPECT_NEAR(e.offset_a, p, 1e-9);
  EXPECT_NEAR(e.offset_b, q, 1e-9);
  EXPECT_NEAR(e.amp_a, r, 1e-9);
  EXPECT_NEAR(e.amp_b, s, 1e-9);
  EXPECT_NEAR(e.phase_rad, phi, 1e-9);
  double worst = 0;
  for (double psi = -3.1; psi < 3.1; psi += 0.01)
    worst = std::max(
        worst, std::abs(std::remainder(
                   e.Angle(p + r * std::cos(psi), q + s * std::sin(psi + phi)) - psi, 2 * kPi)));
  EXPECT_LT(worst, 1e-6);
  // Through the electronics model's own error injection, too.
  ElectronicsOptions eo;
  eo.offset_V << 0.05, -0.03;
  eo.gain_mismatch = 0.04;
  eo.phase_error_rad = 0.02;
  eo.adc_bits = 32;
  Electronics el(eo);
  std::vector<double> va, vb, truth;
  for (int k = 0; k < 720; ++k) {
    const double th = 2 * kPi * k / 720;
    const Eigen::Vector2d v = el.Process(0.01 * Eigen::Vector2d(std::cos(th), std::sin(th)));
    va.push_back(v.x());
    vb.push_back(v.y());
    truth.push_back(th);
  }
  const EllipseCorrection f = FitEllipse(va, vb);
  worst = 0;
  for (size_t k = 0; k < va.size(); ++k)
    worst = std::max(worst, std::abs(std::remainder(f.Angle(va[k], vb[k]) - truth[k], 2 * kPi)));
  EXPECT_LT(worst, 1e-6);
  EXPECT_THROW(
      FitEllipse(std::vector<double>{1, 2, 3, 4, 5, 6}, std::vector<double>{1, 2, 3, 4, 5, 6}),
      std::invalid_argument);
}

TEST(Electronics, QuantizationErrorIsUniformWithinHalfAnLsb) {
  ElectronicsOptions o;
  o.adc_bits = 10;
  const Electronics e(o);
  const double lsb = e.lsb_V();
  EXPECT_NEAR(lsb, 5.0 / 1024, 1e-15);
  const int n = 200000;
  double sum = 0, sq = 0;
  int bins[10] = {0};
  for (int k = 0; k < n; ++k) {
    const double v = -2.0 + 4.0 * (k + 0.5) / n;
    const double err = e.Quantize(v) - v;
    ASSERT_LE(std::abs(err), lsb / 2 + 1e-15);
    sum += err;
    sq += err * err;
    bins[std::min(9, static_cast<int>((err / lsb + 0.5) * 10))]++;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01 * lsb);
  EXPECT_NEAR(sq / n, lsb * lsb / 12, 0.02 * lsb * lsb / 12);
  for (int b : bins) EXPECT_NEAR(b, n / 10, 0.05 * n / 10);
  EXPECT_EQ(e.Quantize(100.0), 2.5 - lsb);  // clipped to full scale
  EXPECT_EQ(e.Quantize(-100.0), -2.5);
}

TEST(Electronics, NoiseMatchesTheConfiguredDensity) {
  ElectronicsOptions o;
  o.noise_density_V_per_sqrtHz = 1e-6;
  o.bandwidth_Hz = 250e3;
  o.adc_bits = 32;
  Electronics e(o);
  const double sigma = 1e-6 * std::sqrt(250e3);
  EXPECT_NEAR(e.noise_sigma_V(), sigma, 1e-18);
  const int n = 100000;
  double sum = 0, sq = 0, lag = 0, prev = 0;
  for (int k = 0; k < n; ++k) {
    const double v = e.Process({0, 0}).x();
    sum += v;
    sq += v * v;
    lag += v * prev;
    prev = v;
  }
  EXPECT_NEAR(std::sqrt(sq / n), sigma, 0.01 * sigma);
  EXPECT_NEAR(sum / n, 0.0, 5 * sigma / std::sqrt(n));
  EXPECT_NEAR(lag / sq, 0.0, 0.02);  // white
  // Seeded: the same sequence again.
  Electronics e2(o), e3(o);
  EXPECT_EQ(e2.Process({0, 0}), e3.Process({0, 0}));
}

// The in-plane field of a chip standing on the scale (film x along the travel, film y up).
Eigen::Vector2d FilmField(const scale::FieldSource& f, double x) {
  const Eigen::Vector3d h = f.FieldAt({x, 0, 0.5e-3});
  return {h.x(), h.z()};
}

TEST(Decoding, AmrPeriodIsOnePoleAndTmrTwoPoles) {
  const scale::MultipoleSeries field(scale::MultipoleScaleOptions{});
  for (BridgeKind kind : {BridgeKind::kAmr, BridgeKind::kTmr}) {
    BridgeOptions o;
    o.kind = kind;
    const Bridges b(o);
    double unwrapped = 0, last = 0;
    const int n = 4000;
    for (int k = 0; k <= n; ++k) {
      const double x = 4e-3 * k / n;  // two poles of 2 mm
      const Eigen::Vector2d h = FilmField(field, x);
      const Eigen::Vector2d v =
          b.Output(Saturated(std::atan2(h.y(), h.x())), std::vector<Eigen::Vector2d>(8, h));
      const double el = std::atan2(v.y(), v.x());
      if (k > 0) unwrapped += std::remainder(el - last, 2 * kPi);
      last = el;
    }
    const double periods = std::abs(unwrapped) / (2 * kPi);
    EXPECT_NEAR(periods, kind == BridgeKind::kAmr ? 2.0 : 1.0, 1e-9) << "over two poles";
  }
}

TEST(Validation, BadBridgeAndElectronicsParameters) {
  auto bridge_error = [](BridgeOptions o) {
    std::string why;
    EXPECT_FALSE(o.IsValid(&why));
    return why;
  };
  EXPECT_NE(bridge_error({.dr_over_r0 = -0.01}).find("dR/R0 >= 0"), std::string::npos);
  EXPECT_NE(bridge_error({.kind = BridgeKind::kTmr, .tmr_ratio = 0}).find("TMR ratio > 0"),
            std::string::npos);
  auto el_error = [](ElectronicsOptions o) {
    std::string why;
    EXPECT_FALSE(o.IsValid(&why));
    return why;
  };
  EXPECT_NE(el_error({.adc_bits = 0}).find("1..32"), std::string::npos);
  EXPECT_NE(el_error({.adc_bits = 33}).find("1..32"), std::string::npos);
  EXPECT_NE(el_error({.supply_V = 0}).find("supply_V"), std::string::npos);
  EXPECT_THROW(Bridges(BridgeOptions{.dr_over_r0 = -1}), std::invalid_argument);
  EXPECT_THROW(Electronics(ElectronicsOptions{.supply_V = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace xmr::sensor
