#include "xmrsim/sensor/jiles_atherton.h"

#include <gtest/gtest.h>

#include <cmath>

namespace xmr::sensor {
namespace {

TEST(JilesAtherton, LangevinIsStableEverywhere) {
  for (double x : {1e-12, 1e-6, 9.99e-4, 1.001e-3, 0.5, 5.0, 19.99, 20.01, 1e3}) {
    const double exact = 1.0 / std::tanh(x) - 1.0 / x;
    if (x > 1e-2) {
      EXPECT_NEAR(Langevin(x), exact, 1e-14 * std::max(1.0, std::abs(exact))) << x;
    }
    EXPECT_NEAR(Langevin(-x), -Langevin(x), 0.0);
    // Derivative against a central difference.
    const double h = 1e-5 * std::max(1.0, x);
    if (x > 1e-2) {
      EXPECT_NEAR(LangevinDerivative(x), (Langevin(x + h) - Langevin(x - h)) / (2 * h), 1e-8) << x;
    }
  }
  EXPECT_NEAR(Langevin(1e-8) / 1e-8, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(LangevinDerivative(0.0), 1.0 / 3.0, 0.0);
  EXPECT_TRUE(std::isfinite(Langevin(1e308)) && std::isfinite(LangevinDerivative(1e-300)));
}

TEST(JilesAtherton, InitialAnhystereticSusceptibility) {
  const JilesAthertonParams p;
  EXPECT_NEAR(p.InitialAnhystereticSusceptibility(), 2162.16, 0.01);
}

TEST(JilesAtherton, VectorFormReducesToTheScalarFormAlongAnAxis) {
  const JilesAthertonParams p;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -0.5).normalized();
  for (double h : {-3000.0, -200.0, 10.0, 800.0, 5000.0}) {
    // States a loop reaches: M well within k / alpha = 2.5e5 A/m of the anhysteretic curve.
    const double man = p.ms_A_per_m * Langevin(h / p.a_A_per_m);
    for (double m : {man - 1e5, man - 3e4, man, man + 3e4, man + 1e5}) {
      for (int d : {-1, 1}) {
        Eigen::Vector3d rate;
        const double he = h + p.alpha * m;
        const double gap = p.ms_A_per_m * Langevin(he / p.a_A_per_m) - m;
        if (gap * d > 0 && p.alpha * std::abs(gap) >= p.k_A_per_m) {
          // Outside the model's domain (the slope's denominator changes sign): refused.
          EXPECT_FALSE(JilesAthertonRate(p, h * axis, m * axis, d * 1.0 * axis, &rate));
          continue;
        }
        ASSERT_TRUE(JilesAthertonRate(p, h * axis, m * axis, d * 1.0 * axis, &rate))
            << h << " " << m << " " << d;
        const double scalar = JilesAthertonSlope(p, h, m, d) * d;
        EXPECT_NEAR(rate.dot(axis), scalar, 1e-9 * std::max(1.0, std::abs(scalar)))
            << h << " " << m << " " << d;
        EXPECT_NEAR((rate - rate.dot(axis) * axis).norm(), 0.0,
                    1e-9 * std::max(1.0, std::abs(scalar)));
      }
    }
  }
}

TEST(JilesAtherton, GuardKeepsTheSlopeNonNegative) {
  const JilesAthertonParams p;
  // At the tip of the ascending branch M lies below M_an; reversing there, only the reversible
  // part remains: dM/dH = c/(1+c) dM_an/dHe > 0, never negative.
  const double h = 6000.0, m = 1.3e6;
  const double he = h + p.alpha * m;
  ASSERT_LT(m, p.ms_A_per_m * Langevin(he / p.a_A_per_m));
  const double reversible =
      p.c / (1 + p.c) * p.ms_A_per_m / p.a_A_per_m * LangevinDerivative(he / p.a_A_per_m);
  EXPECT_DOUBLE_EQ(JilesAthertonSlope(p, h, m, -1), reversible);
  EXPECT_GT(JilesAthertonSlope(p, h, m, +1), reversible);
}

TEST(JilesAtherton, BadParametersAreRejected) {
  std::string why;
  JilesAthertonParams p;
  p.c = 1.0;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("0 <= c < 1"), std::string::npos) << why;
  p = {};
  p.c = -0.1;
  EXPECT_FALSE(p.IsValid(&why));
  p = {};
  p.alpha = 3 * p.a_A_per_m / p.ms_A_per_m;  // 3a == alpha Ms
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("3a > alpha Ms"), std::string::npos) << why;
  p = {};
  p.k_A_per_m = 0;
  EXPECT_FALSE(p.IsValid(&why));
  p = {};
  p.alpha = -1e-3;
  EXPECT_FALSE(p.IsValid(&why));
}

// The anisotropic anhysteretic (Ku > 0) by quadrature over the sphere, checked against closed
// forms and one-dimensional integrals.
constexpr double kMu0 = 4e-7 * 3.14159265358979323846;

// <cos> of exp(h t + kappa t^2) over t in [-1, 1] (the field along the easy axis: axially
// symmetric), by a composite Simpson rule on 2e5 intervals.
double AxialMean(double h, double kappa) {
  const int n = 200000;
  double emax = std::max(std::abs(h) + kappa, 0.0), z = 0, s = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = -1.0 + 2.0 * i / n;
    const double c = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    const double wt = c * std::exp(h * t + kappa * t * t - emax);
    z += wt;
    s += wt * t;
  }
  return s / z;
}

JilesAthertonParams WithKappa(double kappa, double axis_deg = 0) {
  JilesAthertonParams p;
  p.ku_J_per_m3 = kappa * kMu0 * p.ms_A_per_m * p.a_A_per_m;
  p.easy_axis_deg = axis_deg;
  return p;
}

TEST(AnisotropicAnhysteretic, VanishingAnisotropyIsTheLangevinCurve) {
  // A tiny Ku runs the quadrature: it must reproduce Ms L(|He|/a) along He and J_an's closed form.
  JilesAthertonParams iso;
  const JilesAthertonParams q = WithKappa(1e-12, 30);
  for (double x : {0.05, 0.7, 3.0, 12.0, 40.0}) {
    const Eigen::Vector3d he = x * iso.a_A_per_m * Eigen::Vector3d(0.6, 0.8, 0.0);
    Eigen::Vector3d m0, m1;
    Eigen::Matrix3d j0, j1;
    Anhysteretic(iso, he, &m0, &j0);
    Anhysteretic(q, he, &m1, &j1);
    EXPECT_LT((m1 - m0).norm(), 1e-9 * iso.ms_A_per_m) << "x = " << x;
    EXPECT_LT((j1 - j0).norm(), 1e-7 * j0.norm()) << "x = " << x;
  }
}

TEST(AnisotropicAnhysteretic, AlongTheEasyAxisItIsTheAxialIntegralAndTendsToTanh) {
  for (double kappa : {1.0, 10.0, 90.0, 500.0, 1000.0}) {
    const JilesAthertonParams p = WithKappa(kappa);
    for (double h : {0.3, 2.0, 15.0}) {
      Eigen::Vector3d m;
      Eigen::Matrix3d j;
      Anhysteretic(p, Eigen::Vector3d(h * p.a_A_per_m, 0, 0), &m, &j);
      EXPECT_NEAR(m.x() / p.ms_A_per_m, AxialMean(h, kappa), 1e-5) << kappa << " " << h;
      EXPECT_NEAR(m.y(), 0.0, 1e-9 * p.ms_A_per_m);
    }
  }
  // Strong anisotropy confines the moments to +-u: the two-state (Ising) limit Ms tanh(He/a),
  // with a correction of order 1/kappa.
  const JilesAthertonParams p = WithKappa(500.0);
  Eigen::Vector3d m;
  Eigen::Matrix3d j;
  Anhysteretic(p, Eigen::Vector3d(0.5 * p.a_A_per_m, 0, 0), &m, &j);
  EXPECT_NEAR(m.x() / p.ms_A_per_m, std::tanh(0.5), 3.0 / 500);
  EXPECT_GT(m.x() / p.ms_A_per_m, 0.5 / 3.0 * 2);  // far above the isotropic L(0.5) = 0.164
}

TEST(AnisotropicAnhysteretic, AlongTheHardAxisItIsTheRotationResponse) {
  // Field across a strong easy axis: the moments rotate towards it as in Stoner-Wohlfarth,
  // <m_perp> = H / H_K with H_K = 2 Ku / (mu0 Ms), below H_K.
  const JilesAthertonParams p = WithKappa(400.0, 0.0);
  const double hk = 2 * p.ku_J_per_m3 / (kMu0 * p.ms_A_per_m);
  for (double f : {0.1, 0.3}) {
    Eigen::Vector3d m;
    Eigen::Matrix3d j;
    Anhysteretic(p, Eigen::Vector3d(0, f * hk, 0), &m, &j);
    EXPECT_NEAR(m.y() / p.ms_A_per_m, f, 0.03 * f) << f;
    EXPECT_NEAR(m.x(), 0.0, 1e-9 * p.ms_A_per_m);  // +u and -u equally likely
  }
}

TEST(AnisotropicAnhysteretic, JacobianIsTheDerivativeOfTheMean) {
  const JilesAthertonParams p = WithKappa(20.0, 25.0);
  const Eigen::Vector3d he(3000.0, -1200.0, 400.0);
  Eigen::Vector3d m;
  Eigen::Matrix3d j;
  Anhysteretic(p, he, &m, &j);
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d dh = 1e-3 * Eigen::Vector3d::Unit(c);
    Eigen::Vector3d mp, mm;
    Eigen::Matrix3d jj;
    Anhysteretic(p, he + dh, &mp, &jj);
    Anhysteretic(p, he - dh, &mm, &jj);
    const Eigen::Vector3d fd = (mp - mm) / 2e-3;
    EXPECT_LT((fd - j.col(c)).norm(), 1e-5 * j.norm()) << "column " << c;
  }
}

TEST(AnisotropicAnhysteretic, OutOfRangeAnisotropyIsRefused) {
  std::string why;
  JilesAthertonParams sharp;
  sharp.a_A_per_m = 10;
  sharp.alpha = 0;
  sharp.ku_J_per_m3 = 5000 * kMu0 * sharp.ms_A_per_m * sharp.a_A_per_m;
  EXPECT_FALSE(sharp.IsValid(&why));
  EXPECT_NE(why.find("Ku / (mu0 Ms a) = 5000"), std::string::npos) << why;
  JilesAthertonParams neg;
  neg.ku_J_per_m3 = -1;
  EXPECT_FALSE(neg.IsValid(&why));
  EXPECT_NE(why.find("Ku = -1 J/m^3"), std::string::npos) << why;
}

}  // namespace
}  // namespace xmr::sensor
