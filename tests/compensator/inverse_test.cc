// Exact inverse of the forward Lagging-domain (Prandtl-Ishlinskii) model, Kuhnen (2003).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/fixtures.h"
#include "tests/support/measured.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

LaggingDomainParams RandomParams(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  LaggingDomainParams p;
  p.period = 0;
  double phi = 0;
  for (int i = 0; i < n; ++i) {
    phi += 0.2 + 3.0 * xmr::UnitFromBits(rng());
    p.phi.push_back(phi);
    p.w.push_back((0.6 / n) * xmr::UnitFromBits(rng()));
  }
  return p;
}

TEST(Inverse, ReturnsTheInputFromAnyConsistentStart) {
  for (int n : {1, 3, 5, 16}) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const auto f = RandomParams(n, seed);
      // A start state that some history reached: a random prefix from a neutral start.
      const auto prefix = sim::ValidationRun(-100, 100, 0.37, 1.0, 7, seed * 31);
      const auto x = sim::ValidationRun(-100, 100, 0.37, 5.0, 60, seed);
      LaggingDomainModel<double> fwd(f);
      fwd.ResetNeutral(prefix[0]);
      for (double v : prefix) fwd.Update(v);
      fwd.Update(x[0]);
      const std::vector<double> d0(fwd.lags().begin(), fwd.lags().end());
      const auto y = ApplyForward(fwd, x);
      LaggingDomainModel<double> inv(InverseOf(f));
      inv.ResetState(InverseState(f, d0), y[0]);
      double worst = 0;
      for (size_t k = 0; k < x.size(); ++k) {
        const double e = k == 0 ? inv.Estimate() : inv.Update(y[k]);
        worst = std::max(worst, std::abs((y[k] - e) - x[k]));
      }
      EXPECT_LT(worst, 1e-9) << "N = " << n << ", seed " << seed;
    }
  }
}

TEST(Inverse, KuhnenFormulaForOneDomain) {
  // y = (1 - w) x + w P_phi[x]: the inverse has phi' = (1 - w) phi and w' = w / (1 - w).
  const LaggingDomainParams f{{2.0}, {0.2}, 0, {}};
  const auto inv = InverseOf(f);
  EXPECT_DOUBLE_EQ(inv.phi[0], 0.8 * 2.0);
  EXPECT_DOUBLE_EQ(inv.w[0], 0.2 / 0.8);
}

TEST(Inverse, RefusesANonInvertibleModel) {
  EXPECT_THROW(InverseOf(LaggingDomainParams{{1, 2}, {0.6, 0.5}, 0, {}}), std::invalid_argument);
}

TEST(Inverse, CompensationLeavesNoHysteresis) {
  const auto truth = testing::TypicalTruth();
  std::vector<double> x = sim::ValidationRun(0, 1080, 0.05, 20, 40, 9);
  for (auto& v : x) v = WrapPositive(v, 360.0);
  const auto y = testing::Forward(truth, x);
  std::vector<double> yc(y.size());
  CompensateLog(truth, CompensationMode::kInverse, y, yc, {});
  const auto before = ComputeHme(x, y, {});
  const auto after = ComputeHme(x, yc, {});
  ASSERT_TRUE(before.valid && after.valid);
  EXPECT_NEAR(before.hme, truth.loop_width(), 1e-9);
  EXPECT_LE(after.hme, 1e-6 * before.hme) << "after " << after.hme;
  // The paper's feed-output method with the same (reference-fed) parameters: a residual remains.
  std::vector<double> yf(y.size());
  CompensateLog(truth, CompensationMode::kFeedOutput, y, yf, {});
  const auto feed = ComputeHme(x, yf, {});
  std::printf(
      "[ measured ] HME before %.6g deg, inverse after %.3g deg, feed-output after %.6g deg "
      "(%.2f%% of before)\n",
      before.hme, after.hme, feed.hme, 100 * feed.hme / before.hme);
  testing::Measured("hme_before_deg", before.hme);
  testing::Measured("hme_inverse_deg", after.hme);
  testing::Measured("hme_feed_output_deg", feed.hme);
  EXPECT_GT(feed.hme, after.hme);
  EXPECT_LT(feed.hme, 0.2 * before.hme);
}

}  // namespace
}  // namespace xmr::compensator
