// Play operator and Lagging-domain model: eq. 1-2 of Domajnko & Krizaj (2018).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "tests/support/fixtures.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::compensator {
namespace {

// The paper's equations written out plainly, in absolute form.
double PaperStep(std::vector<double>& D, const LaggingDomainParams& p, double u) {
  double e = 0;
  for (size_t i = 0; i < D.size(); ++i) {
    D[i] = std::max(u - p.phi[i], std::min(u + p.phi[i], D[i]));
    e += p.w[i] * (D[i] - u);
  }
  return e;
}

std::vector<double> RandomWalk(size_t n, double step, uint64_t seed, double start = 0) {
  std::mt19937_64 rng(seed);
  std::vector<double> v{start};
  double dir = 1;
  for (size_t k = 1; k < n; ++k) {
    if (rng() % 97 == 0) dir = -dir;
    v.push_back(v.back() + dir * step * xmr::UnitFromBits(rng()));
  }
  return v;
}

TEST(PlayOperator, RelativeFormMatchesThePapersAbsoluteEquations) {
  const auto p = testing::TypicalTruth(0.0);
  LaggingDomainModel<double> m(p);
  const auto u = RandomWalk(20000, 0.3, 7, 50.0);
  m.ResetNeutral(u[0]);
  std::vector<double> D(p.phi.size(), u[0]);
  for (size_t k = 1; k < u.size(); ++k) {
    const double e = m.Update(u[k]);
    ASSERT_NEAR(e, PaperStep(D, p, u[k]), 1e-12) << "sample " << k;
  }
}

TEST(PlayOperator, OutputStaysWithinThePlayBand) {
  LaggingDomainParams p{{3.0}, {1.0}, 0.0, {}};
  LaggingDomainModel<double> m(p);
  const auto u = RandomWalk(5000, 1.0, 3);
  m.ResetNeutral(u[0]);
  for (size_t k = 1; k < u.size(); ++k) {
    m.Update(u[k]);
    ASSERT_LE(std::abs(m.lags()[0]), 3.0 + 1e-15);
  }
}

TEST(PlayOperator, HoldsUntilTravelOfTwoPhiAfterAReversal) {
  LaggingDomainParams p{{2.0}, {1.0}, 0.0, {}};
  LaggingDomainModel<double> m(p);
  m.ResetNeutral(0.0);
  for (double u = 0; u <= 10.0; u += 0.5) m.Update(u);  // moving up: D = u - phi
  EXPECT_DOUBLE_EQ(m.lags()[0], -2.0);
  // Reverse: D stays at 8 until u has come down by 2 phi = 4.
  for (double u = 9.5; u >= 6.0; u -= 0.5) {
    m.Update(u);
    EXPECT_DOUBLE_EQ(m.lags()[0] + u, 8.0) << "u = " << u;
  }
  m.Update(5.0);
  EXPECT_DOUBLE_EQ(m.lags()[0], 2.0);  // now D = u + phi
}

TEST(PlayOperator, StateForgetsItsStartAfterMonotonicTravelOfTwoMaxPhi) {
  const auto p = testing::TypicalTruth(0.0);
  const double two_max_phi = 2.0 * p.phi.back();
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    LaggingDomainModel<double> a(p), b(p);
    a.ResetDemagnetized(0.0, seed);
    b.ResetDemagnetized(0.0, seed + 100);
    ASSERT_NE(a.Estimate(), b.Estimate());
    double u = 0;
    while (u < two_max_phi - 0.1) {
      u += 0.1;
      a.Update(u);
      b.Update(u);
    }
    u = two_max_phi;
    const double ea = a.Update(u), eb = b.Update(u);
    EXPECT_EQ(ea, eb);
    for (size_t i = 0; i < p.phi.size(); ++i) EXPECT_EQ(a.lags()[i], -p.phi[i]);
  }
}

TEST(LaggingDomain, SaturatedLoopWidthIsTwiceTheWeightedLags) {
  const auto p = testing::TypicalTruth(0.0);
  LaggingDomainModel<double> m(p);
  m.ResetNeutral(0);
  double up = 0, down = 0;
  for (double u = 0; u <= 40; u += 0.25) up = m.Update(u);
  for (double u = 40; u >= 0; u -= 0.25) down = m.Update(u);
  EXPECT_NEAR(down - up, p.loop_width(), 1e-12);
  EXPECT_NEAR(p.loop_width(), 2 * (0.05 * 1 + 0.04 * 2.5 + 0.03 * 4.5 + 0.02 * 7), 1e-15);
}

TEST(LaggingDomain, InitialStates) {
  const auto p = testing::TypicalTruth();
  LaggingDomainModel<double> m(p);
  m.ResetNeutral(10.0);
  EXPECT_EQ(m.Estimate(), 0.0);
  m.ResetDemagnetized(10.0, 42);
  std::vector<double> d1(m.lags().begin(), m.lags().end());
  for (size_t i = 0; i < d1.size(); ++i) EXPECT_LE(std::abs(d1[i]), p.phi[i]);
  m.ResetDemagnetized(10.0, 42);
  EXPECT_TRUE(std::equal(d1.begin(), d1.end(), m.lags().begin()));  // reproducible
  m.ResetDemagnetized(10.0, 43);
  EXPECT_FALSE(std::equal(d1.begin(), d1.end(), m.lags().begin()));
  const std::vector<double> given{0.5, -1.0, 2.0, 7.0};
  m.ResetState(given, 10.0);
  EXPECT_NEAR(m.Estimate(), 0.05 * 0.5 - 0.04 + 0.06 + 0.14, 1e-15);
  EXPECT_THROW(m.ResetState(std::vector<double>{0, 0, 0, 7.5}, 0), std::invalid_argument);
  EXPECT_THROW(m.ResetState(std::vector<double>{0, 0}, 0), std::invalid_argument);
}

TEST(LaggingDomain, MultiTurnWrapCompensatesIdenticallyToTheUnwrappedRun) {
  const auto p_wrap = testing::TypicalTruth(360.0);
  auto p_lin = p_wrap;
  p_lin.period = 0.0;
  // Several turns forwards and back, crossing 0/360 many times.
  const auto xu = RandomWalk(200000, 0.7, 11, 100.0);
  std::vector<double> xw(xu.size());
  for (size_t k = 0; k < xu.size(); ++k) xw[k] = WrapPositive(xu[k], 360.0);
  ASSERT_GT(*std::max_element(xu.begin(), xu.end()) - *std::min_element(xu.begin(), xu.end()),
            720.0);
  const auto yu = testing::Forward(p_lin, xu);
  const auto yw = testing::Forward(p_wrap, xw);
  for (size_t k = 0; k < xu.size(); ++k) {
    ASSERT_GE(yw[k], 0.0);
    ASSERT_LT(yw[k], 360.0);
    ASSERT_NEAR(WrapSymmetric(yw[k] - yu[k], 360.0), 0.0, 1e-9) << k;
  }
  std::vector<double> cu(xu.size()), cw(xu.size()), eu(xu.size()), ew(xu.size());
  CompensateLog(p_lin, CompensationMode::kFeedOutput, yu, cu, eu);
  CompensateLog(p_wrap, CompensationMode::kFeedOutput, yw, cw, ew);
  for (size_t k = 0; k < xu.size(); ++k) {
    ASSERT_NEAR(ew[k], eu[k], 1e-9) << k;
    ASSERT_NEAR(WrapSymmetric(cw[k] - cu[k], 360.0), 0.0, 1e-9) << k;
  }
}

TEST(LaggingDomain, FloatAgreesWithDouble) {
  const auto p = testing::TypicalTruth();
  LaggingDomainModel<double> md(p);
  LaggingDomainModel<float> mf(p);
  const auto u = RandomWalk(100000, 0.5, 5, 180.0);
  md.ResetNeutral(WrapPositive(u[0], 360.0));
  mf.ResetNeutral(static_cast<float>(WrapPositive(u[0], 360.0)));
  double worst = 0;
  for (size_t k = 1; k < u.size(); ++k) {
    const double x = WrapPositive(u[k], 360.0);
    worst = std::max(worst, std::abs(md.Update(x) - mf.Update(static_cast<float>(x))));
  }
  EXPECT_LT(worst, 2e-5);  // float resolution of a 360 deg input is 3e-5 deg
}

TEST(LaggingDomain, RejectsBadParameters) {
  std::string why;
  EXPECT_FALSE((LaggingDomainParams{{}, {}, 360, {}}).IsValid(&why));
  EXPECT_NE(why.find("N = 0"), std::string::npos) << why;
  EXPECT_FALSE((LaggingDomainParams{{2, 1}, {0.1, 0.1}, 360, {}}).IsValid(&why));
  EXPECT_NE(why.find("ascending"), std::string::npos) << why;
  EXPECT_FALSE((LaggingDomainParams{{-1}, {0.1}, 360, {}}).IsValid(&why));
  EXPECT_FALSE((LaggingDomainParams{{1}, {0.1, 0.2}, 360, {}}).IsValid(&why));
  EXPECT_FALSE((LaggingDomainParams{{1}, {NAN}, 360, {}}).IsValid(&why));
  EXPECT_FALSE((LaggingDomainParams{{200}, {0.1}, 360, {}}).IsValid(&why));
  EXPECT_THROW(LaggingDomainModel<double>(LaggingDomainParams{{}, {}, 360, {}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace xmr::compensator

namespace xmr::compensator {
namespace {

// Error tiers: outputs sized wrongly by the caller are a broken invariant, which aborts with
// the condition instead of passing for a user's mistake.
TEST(ErrorTiersDeathTest, MissizedOutputAborts) {
  const LaggingDomainParams p{{1.0}, {0.1}, 360.0, {}};
  const std::vector<double> y(10, 1.0);
  std::vector<double> short_out(3);
  EXPECT_DEATH(CompensateLog(p, CompensationMode::kFeedOutput, y, short_out, {}),
               "internal error: y_comp.empty\\(\\) \\|\\| y_comp.size\\(\\) == y.size\\(\\)");
}

// Two play operators of equal width are one: merging equal lags (what refine does when two lags
// converge onto each other) adds their weights and leaves every estimate as it was, and the
// merged model is valid where the unmerged one is not (lags must ascend strictly).
TEST(PlayOperator, EqualLagsMergeIntoOneDomainWithTheSameEstimate) {
  const LaggingDomainParams twin{{1.0, 2.5, 2.5, 7.0}, {0.05, 0.02, 0.03, 0.02}, 360.0, {}};
  std::string why;
  EXPECT_FALSE(twin.IsValid(&why));
  const LaggingDomainParams merged = MergeEqualLags(twin);
  ASSERT_TRUE(merged.IsValid(&why)) << why;
  EXPECT_EQ(merged.phi, (std::vector<double>{1.0, 2.5, 7.0}));
  EXPECT_DOUBLE_EQ(merged.w[1], 0.05);
  // The estimate of the twin, domain by domain (no validity needed), against the merged model.
  LaggingDomainModel<double> m(merged);
  m.ResetNeutral(0.0);
  std::vector<double> d(twin.phi.size(), 0.0);
  double prev = 0.0;
  for (int k = 1; k < 4000; ++k) {
    const double u = 20.0 * std::sin(k * 0.01) + 3.0 * std::sin(k * 0.37);
    double e = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      d[i] = std::clamp(d[i] - (u - prev), -twin.phi[i], twin.phi[i]);
      e += twin.w[i] * d[i];
    }
    prev = u;
    ASSERT_NEAR(m.Update(u), e, 1e-15) << k;
  }
  // Distinct lags are kept as they are.
  const LaggingDomainParams plain{{1.0, 2.0}, {0.1, 0.2}, 360.0, {}};
  EXPECT_EQ(MergeEqualLags(plain).phi, plain.phi);
}

}  // namespace
}  // namespace xmr::compensator
