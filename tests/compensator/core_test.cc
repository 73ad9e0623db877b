// The freestanding firmware core against the host library: float bit for bit, fixed point
// within 1e-4 of the period, on long random trajectories with reversals and wraps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/fixtures.h"
#include "tests/support/measured.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/lagging_domain_core.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

std::vector<double> Trajectory(uint64_t seed) {
  std::vector<double> x =
      sim::ValidationRun(0, 3600, 0.7, 5, 400, seed);  // ten turns, many reversals
  for (auto& v : x) v = WrapPositive(v, 360.0);
  return x;
}

// A model's lags and weights in the core's fixed-point formats (period 360 deg): q32 lags in
// 2^-32 periods with Q31 weights, q16 lags in 2^-16 periods with Q15 weights.
struct FixedPoint {
  explicit FixedPoint(const LaggingDomainParams& p) {
    for (int i = 0; i < p.num_domains(); ++i) {
      phi32.push_back(static_cast<int32_t>(std::llround(p.phi[i] / 360.0 * 4294967296.0)));
      w31.push_back(static_cast<int32_t>(std::llround(p.w[i] * 2147483648.0)));
      phi16.push_back(static_cast<int32_t>(std::llround(p.phi[i] / 360.0 * 65536.0)));
      w15.push_back(static_cast<int32_t>(std::llround(p.w[i] * 32768.0)));
    }
  }
  std::vector<int32_t> phi32, w31, phi16, w15;
};

// Degrees as the core's binary angles.
uint32_t b32(double deg) {
  return static_cast<uint32_t>(std::llround(deg / 360.0 * 4294967296.0) & 0xffffffffLL);
}
uint16_t b16(double deg) {
  return static_cast<uint16_t>(std::llround(deg / 360.0 * 65536.0) & 0xffff);
}

TEST(FirmwareCore, FloatMatchesTheHostBitForBit) {
  const auto p = testing::TypicalTruth();
  std::vector<float> phi(p.phi.begin(), p.phi.end()), w(p.w.begin(), p.w.end());
  xmr_ld_f32 core{};
  ASSERT_EQ(xmr_ld_f32_init(&core, p.num_domains(), phi.data(), w.data(), 360.0f), 0);
  Compensator<float> host(p, CompensationMode::kFeedOutput);
  const auto y = Trajectory(1);
  xmr_ld_f32_reset(&core, static_cast<float>(y[0]));
  host.ResetNeutral(static_cast<float>(y[0]));
  for (size_t k = 0; k < y.size(); ++k) {
    const float v = static_cast<float>(y[k]);
    ASSERT_EQ(xmr_ld_f32_compensate(&core, v), host.Compensate(v)) << k;
  }
  EXPECT_EQ(xmr_ld_f32_init(&core, 0, phi.data(), w.data(), 360.0f), -1);
  EXPECT_EQ(xmr_ld_f32_init(&core, XMR_LD_MAX_DOMAINS + 1, phi.data(), w.data(), 360.0f), -1);
}

TEST(FirmwareCore, FixedPointAgreesWithDoubleWithinATenThousandthOfThePeriod) {
  const auto p = testing::TypicalTruth();
  const FixedPoint fx(p);
  const auto &phi32 = fx.phi32, &w31 = fx.w31, &phi16 = fx.phi16, &w15 = fx.w15;
  xmr_ld_q32 q32{};
  xmr_ld_q16 q16{};
  ASSERT_EQ(xmr_ld_q32_init(&q32, p.num_domains(), phi32.data(), w31.data()), 0);
  ASSERT_EQ(xmr_ld_q16_init(&q16, p.num_domains(), phi16.data(), w15.data()), 0);
  double all32 = 0, all16 = 0;
  size_t samples = 0;
  for (uint64_t seed : {2, 3, 4}) {
    const auto y = Trajectory(seed);
    samples = y.size();
    Compensator<double> host(p, CompensationMode::kFeedOutput);
    host.ResetNeutral(y[0]);
    xmr_ld_q32_reset(&q32, b32(y[0]));
    xmr_ld_q16_reset(&q16, b16(y[0]));
    double worst32 = 0, worst16 = 0;
    for (size_t k = 0; k < y.size(); ++k) {
      const double ref = host.Compensate(y[k]) / 360.0;  // [periods]
      const double o32 = xmr_ld_q32_compensate(&q32, b32(y[k])) / 4294967296.0;
      const double o16 = xmr_ld_q16_compensate(&q16, b16(y[k])) / 65536.0;
      worst32 = std::max(worst32, std::abs(WrapSymmetric(o32 - ref, 1.0)));
      worst16 = std::max(worst16, std::abs(WrapSymmetric(o16 - ref, 1.0)));
    }
    std::printf(
        "[ measured ] seed %d: q32 worst %.3g, q16 worst %.3g of the period (%zu samples)\n",
        static_cast<int>(seed), worst32, worst16, y.size());
    EXPECT_LT(worst32, 1e-4);
    EXPECT_LT(worst16, 1e-4);
    all32 = std::max(all32, worst32);
    all16 = std::max(all16, worst16);
  }
  testing::Measured("samples", static_cast<double>(samples));
  testing::Measured("q32_worst_periods", all32);
  testing::Measured("q16_worst_periods", all16);
}

// A start whose previous motion is known (--initial-state up / down): the core's lags start
// saturated as the host's do, bit for bit in float and within 1e-4 of the period in q32 and q16.
TEST(FirmwareCore, StartsMovingUpOrDownAsTheHostDoes) {
  const auto p = testing::TypicalTruth();
  std::vector<float> phi(p.phi.begin(), p.phi.end()), w(p.w.begin(), p.w.end());
  const FixedPoint fx(p);
  const auto &phi32 = fx.phi32, &w31 = fx.w31, &phi16 = fx.phi16, &w15 = fx.w15;
  const auto y = Trajectory(5);
  for (const auto& [dir, start] :
       {std::pair{1, InitialState::kUp}, std::pair{-1, InitialState::kDown},
        std::pair{0, InitialState::kNeutral}}) {
    xmr_ld_f32 core{};
    ASSERT_EQ(xmr_ld_f32_init(&core, p.num_domains(), phi.data(), w.data(), 360.0f), 0);
    Compensator<float> host(p, CompensationMode::kFeedOutput);
    xmr_ld_f32_reset_moving(&core, static_cast<float>(y[0]), dir);
    host.Reset(static_cast<float>(y[0]), start);
    for (size_t k = 0; k < y.size(); ++k) {
      const float v = static_cast<float>(y[k]);
      ASSERT_EQ(xmr_ld_f32_compensate(&core, v), host.Compensate(v)) << k << " dir " << dir;
    }
    xmr_ld_q32 q32{};
    xmr_ld_q16 q16{};
    ASSERT_EQ(xmr_ld_q32_init(&q32, p.num_domains(), phi32.data(), w31.data()), 0);
    ASSERT_EQ(xmr_ld_q16_init(&q16, p.num_domains(), phi16.data(), w15.data()), 0);
    Compensator<double> ref(p, CompensationMode::kFeedOutput);
    ref.Reset(y[0], start);
    xmr_ld_q32_reset_moving(&q32, b32(y[0]), dir);
    xmr_ld_q16_reset_moving(&q16, b16(y[0]), dir);
    double worst32 = 0, worst16 = 0, first = 0;
    for (size_t k = 0; k < y.size(); ++k) {
      const double r = ref.Compensate(y[k]) / 360.0;
      if (k == 0) first = r;
      worst32 = std::max(
          worst32,
          std::abs(WrapSymmetric(xmr_ld_q32_compensate(&q32, b32(y[k])) / 4294967296.0 - r, 1.0)));
      worst16 = std::max(worst16, std::abs(WrapSymmetric(
                                      xmr_ld_q16_compensate(&q16, b16(y[k])) / 65536.0 - r, 1.0)));
    }
    EXPECT_LT(worst32, 1e-4) << dir;
    EXPECT_LT(worst16, 1e-4) << dir;
    // The first output already carries the saturated estimate: y0 - sum w_i (-dir phi_i).
    EXPECT_NEAR(first * 360.0, WrapPositive(y[0] + dir * 0.5 * p.loop_width(), 360.0), 1e-9);
  }
}

}  // namespace
}  // namespace xmr::compensator
