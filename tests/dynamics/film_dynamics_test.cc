// Film dynamics through CVODE against closed forms: LLG macrospin, Kittel, quasi-static limit,
// and the Jiles-Atherton benchmark loop.
#include "xmrsim/dynamics/film_dynamics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "xmrsim/common/constants.h"

namespace xmr::dynamics {
namespace {

sensor::SwFilm OneGrain(double hk, double psi, const Eigen::Vector3d& demag, double alpha,
                        double ms = 8e5) {
  sensor::FilmOptions o;
  o.demag_factors = demag;
  o.damping = alpha;
  o.ms_A_per_m = ms;
  return sensor::SwFilm(o, {{hk, psi, 1.0}});
}

FieldSchedule Constant(const Eigen::Vector3d& h, double t_end, int n) {
  FieldSchedule s;
  for (int k = 0; k <= n; ++k) {
    s.t_s.push_back(t_end * k / n);
    s.h_A_per_m.push_back(h);
  }
  return s;
}

IntegratorOptions Tight() {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

TEST(Llg, MacrospinPrecessionAndDampingMatchTheClosedForm) {
  const double alpha = 0.02, h = 10e-3 / kMu0;
  const auto film = OneGrain(0.0, 0.0, Eigen::Vector3d::Zero(), alpha);
  const auto s = Constant({0, 0, h}, 50e-9, 5000);
  const auto traj = IntegrateLlg(film, s, {{1, 0, 0}}, Tight());
  const double lambda = alpha * kGamma0 * h / (1 + alpha * alpha);
  EXPECT_NEAR(lambda, 3.518e7, 0.0005e7);
  double worst = 0, phi_prev = 0, phi_unwrapped = 0;
  double st = 0, sp = 0, stt = 0, stp = 0;
  for (size_t k = 0; k < s.t_s.size(); ++k) {
    const auto& m = traj.m[k][0];
    worst = std::max(worst, std::abs(m.z() - std::tanh(lambda * s.t_s[k])));
    const double phi = std::atan2(m.y(), m.x());
    if (k > 0) phi_unwrapped += std::remainder(phi - phi_prev, 2 * kPi);
    phi_prev = phi;
    const double t = s.t_s[k];
    st += t;
    sp += phi_unwrapped;
    stt += t * t;
    stp += t * phi_unwrapped;
  }
  const double n = static_cast<double>(s.t_s.size());
  const double f = (n * stp - st * sp) / (n * stt - st * st) / (2 * kPi);
  std::printf(
      "[ measured ] precession %.4f MHz, m_par(50 ns) = %.6f, worst |m_par - tanh| = %.2e (%ld "
      "steps)\n",
      f / 1e6, traj.m.back()[0].z(), worst, traj.stats.steps);
  EXPECT_NEAR(f, 279.91e6, 0.001 * 279.91e6);
  EXPECT_NEAR(traj.m.back()[0].z(), 0.9424, 0.001 * 0.9424);
  EXPECT_LT(worst, 1e-6);
}

TEST(Llg, ThinFilmKittelFrequency) {
  const double ms = 800e3, h = 10e-3 / kMu0;
  const auto film = OneGrain(0.0, 0.0, Eigen::Vector3d(0, 0, 1), 1e-3, ms);
  const auto s = Constant({h, 0, 0}, 5e-9, 5000);
  const auto traj = IntegrateLlg(film, s, {Eigen::Vector3d(1, 0.02, 0)}, Tight());
  // Period from the upward zero crossings of m_y.
  std::vector<double> crossings;
  for (size_t k = 1; k < s.t_s.size(); ++k) {
    const double a = traj.m[k - 1][0].y(), b = traj.m[k][0].y();
    if (a < 0 && b >= 0)
      crossings.push_back(s.t_s[k - 1] + (s.t_s[k] - s.t_s[k - 1]) * a / (a - b));
  }
  ASSERT_GE(crossings.size(), 10u);
  const double f = (crossings.size() - 1) / (crossings.back() - crossings.front());
  const double kittel = kGamma0 / (2 * kPi) * std::sqrt(h * (h + ms));
  std::printf("[ measured ] Kittel %.5f GHz (closed form %.5f GHz)\n", f / 1e9, kittel / 1e9);
  EXPECT_NEAR(kittel, 2.822e9, 0.0005e9);
  EXPECT_NEAR(f, 2.822e9, 0.005 * 2.822e9);
}

TEST(Llg, SlowSweepAgreesWithTheQuasiStaticSolver) {
  const double hk = 1000.0, psi = 30 * kPi / 180;
  const auto film = OneGrain(hk, psi, Eigen::Vector3d(0, 0, 1), 1.0);
  // +2 H_K -> -2 H_K -> +2 H_K along x over 2 x 1 ms, a sample every 2 A/m.
  FieldSchedule s;
  const int n = 2000;
  const double leg = 1e-3;
  for (int k = 0; k <= 2 * n; ++k) {
    const double u = k <= n ? static_cast<double>(k) / n : static_cast<double>(2 * n - k) / n;
    s.t_s.push_back(leg * k / n);
    s.h_A_per_m.emplace_back(2 * hk * (1 - 2 * u), 0, 0);
  }
  sensor::QuasiStaticSolver qs(film);
  qs.Reset(0.1);
  qs.Step(s.h_A_per_m[0].head<2>());  // both start relaxed in the first field
  const double th0 = qs.theta()[0];
  const auto traj = IntegrateLlg(film, s, {{std::cos(th0), std::sin(th0), 0}});
  std::vector<double> th_qs, th_llg;
  std::vector<int> jumps_qs;
  for (size_t k = 0; k < s.t_s.size(); ++k) {
    const int j = qs.Step(s.h_A_per_m[k].head<2>());
    if (j > 0) jumps_qs.push_back(static_cast<int>(k));
    th_qs.push_back(qs.theta()[0]);
    th_llg.push_back(std::atan2(traj.m[k][0].y(), traj.m[k][0].x()));
  }
  ASSERT_EQ(jumps_qs.size(), 2u) << "first jump at " << (jumps_qs.empty() ? -1 : jumps_qs[0]);
  // The LLG switches at the same sample (within one sample of 2 A/m = 0.2% H_K).
  std::vector<int> jumps_llg;
  for (size_t k = 1; k < th_llg.size(); ++k)
    if (std::abs(std::remainder(th_llg[k] - th_llg[k - 1], 2 * kPi)) > 0.3 &&
        (jumps_llg.empty() ||
         static_cast<int>(k) - jumps_llg.back() > 5))  // one event may span samples
      jumps_llg.push_back(static_cast<int>(k));
  ASSERT_EQ(jumps_llg.size(), 2u) << "first jump at " << (jumps_llg.empty() ? -1 : jumps_llg[0]);
  for (int i = 0; i < 2; ++i) EXPECT_LE(std::abs(jumps_llg[i] - jumps_qs[i]), 1);
  // Away from the switching events (critical slowing down: 3 samples before each) the angles
  // agree within 0.1 deg.
  double worst = 0;
  for (size_t k = 0; k < th_llg.size(); ++k) {
    bool near = false;
    for (int j : jumps_qs) near |= std::abs(static_cast<int>(k) - j) <= 3;
    if (!near) worst = std::max(worst, std::abs(std::remainder(th_llg[k] - th_qs[k], 2 * kPi)));
  }
  std::printf(
      "[ measured ] LLG vs quasi-static: worst angle difference %.4f deg; switching at samples "
      "%d/%d vs %d/%d\n",
      worst * 180 / kPi, jumps_llg[0], jumps_llg[1], jumps_qs[0], jumps_qs[1]);
  EXPECT_LT(worst * 180 / kPi, 0.1);
}

// A slowly rotating field (10 turns/s, 36 samples a turn) on a film with hard grains that
// switch (H_K 10-30 mT in 16 mT): at BDF order 2 (A-stable) the steps may span a whole sample;
// they give the same magnetization as steps bounded to 1 us, in a quarter of the steps.
TEST(Llg, SlowDriveAtOrderTwoNeedsNoStepBound) {
  sensor::FilmOptions o;
  o.grains = 6;
  o.easy_axis = sensor::EasyAxisDistribution::kIsotropic;
  o.hk_median_A_per_m = 20e-3 / kMu0;
  o.hk_sigma = 0.4;
  const sensor::SwFilm film(o);
  FieldSchedule s;
  const double h = 16e-3 / kMu0;
  for (int k = 0; k <= 72; ++k) {
    const double phi = 2 * kPi * k / 36.0;
    s.t_s.push_back(k / 360.0);
    s.h_A_per_m.emplace_back(h * std::cos(phi), h * std::sin(phi), 0.0);
  }
  const std::vector<Eigen::Vector3d> m0(6, Eigen::Vector3d(1, 0, 0));
  IntegratorOptions free, bounded;
  free.rtol = bounded.rtol = 1e-6;
  free.atol = bounded.atol = 1e-8;
  free.max_order = bounded.max_order = 2;
  bounded.max_step_s = 1e-6;
  const auto a = IntegrateLlg(film, s, m0, free), b = IntegrateLlg(film, s, m0, bounded);
  double worst = 0;
  for (size_t k = 0; k < a.m.size(); ++k)
    for (int i = 0; i < 6; ++i) worst = std::max(worst, (a.m[k][i] - b.m[k][i]).norm());
  std::printf("[ measured ] %ld steps free, %ld bounded to 1 us; worst |dm| %.3g\n", a.stats.steps,
              b.stats.steps, worst);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(a.stats.steps * 3, b.stats.steps);
  IntegratorOptions bad;
  bad.max_order = 6;
  EXPECT_FALSE(bad.IsValid(nullptr));
}

// An uncoupled film's grains run one integrator each: grain for grain the same bits as the grain
// integrated alone, and the film's counts are their sum.
TEST(Llg, UncoupledGrainsIntegrateAsIfAlone) {
  sensor::FilmOptions o;
  o.grains = 3;
  o.easy_axis = sensor::EasyAxisDistribution::kIsotropic;
  o.hk_median_A_per_m = 20e-3 / kMu0;
  const sensor::SwFilm film(o);
  FieldSchedule s;
  for (int k = 0; k <= 36; ++k) {
    const double phi = 2 * kPi * k / 36.0;
    s.t_s.push_back(k / 360.0);
    s.h_A_per_m.emplace_back(16e-3 / kMu0 * std::cos(phi), 16e-3 / kMu0 * std::sin(phi), 0.0);
  }
  IntegratorOptions io;
  io.rtol = 1e-6;
  io.atol = 1e-8;
  io.max_order = 2;
  const auto all = IntegrateLlg(film, s, std::vector<Eigen::Vector3d>(3, {1, 0, 0}), io);
  long steps = 0;
  for (int i = 0; i < 3; ++i) {
    const sensor::SwFilm one(film.options(), {film.grains()[static_cast<size_t>(i)]});
    const auto alone = IntegrateLlg(one, s, {Eigen::Vector3d(1, 0, 0)}, io);
    for (size_t k = 0; k < all.m.size(); ++k) EXPECT_EQ(all.m[k][i], alone.m[k][0]) << k;
    steps += alone.stats.steps;
  }
  EXPECT_EQ(all.stats.steps, steps);
  EXPECT_GT(steps, 0);
}

// The adiabatic shortcut: on a film of switching hard grains in a slowly rotating field (a turn
// in 0.72 s, 0.5 deg per 1 ms sample, relaxation times ~10 ns), grains at rest follow their
// minimum and only switching events are integrated. It reproduces full integration to 1e-5 (the
// solver's own tolerance is 1e-6), switches in the same samples, and integrates under 1% of the
// grain-samples. Under a field step it takes no shortcut (ringdown is integrated).
TEST(Llg, AdiabaticShortcutReproducesFullIntegrationAndIntegratesOnlySwitching) {
  sensor::FilmOptions o;
  o.grains = 4;
  o.hard_fraction = 0.5;
  o.hard_grains = 24;
  o.hard_hk_median_A_per_m = 20e-3 / kMu0;  // many in the rotating-field window 16-32 mT
  const sensor::SwFilm film(o);
  const double h = 16e-3 / kMu0;
  IntegratorOptions io;
  io.rtol = 1e-6;
  io.atol = 1e-8;
  io.max_order = 2;
  AdiabaticOptions on;
  on.max_relaxation_ratio = 1e-3;
  LlgStepper full(film, io), fast(film, io, on);
  const std::vector<Eigen::Vector3d> m0(static_cast<size_t>(film.size()), {1, 0, 0});
  full.Reset(0, {h, 0, 0}, m0);
  fast.Reset(0, {h, 0, 0}, m0);
  double worst = 0;
  int switched_full = 0, switched_fast = 0;
  std::vector<Eigen::Vector3d> pf = full.m(), pa = fast.m();
  for (int k = 1; k <= 1500; ++k) {
    const double a = (k <= 750 ? k : 1500 - k) * 0.5 * kPi / 180;  // 375 deg and back
    const Eigen::Vector3d hk(h * std::cos(a), h * std::sin(a), 0);
    full.Advance(k * 1e-3, hk);
    fast.Advance(k * 1e-3, hk);
    const auto mf = full.m(), ma = fast.m();
    for (size_t i = 0; i < mf.size(); ++i) {
      worst = std::max(worst, (mf[i] - ma[i]).norm());
      switched_full += (mf[i] - pf[i]).norm() > 0.3;
      switched_fast += (ma[i] - pa[i]).norm() > 0.3;
    }
    pf = mf;
    pa = ma;
  }
  const long grain_samples = 1500L * film.size();
  std::printf(
      "[ measured ] adiabatic shortcut: %ld of %ld grain-samples integrated (%ld CVODE "
      "steps against %ld), %d switching events, worst |dm| %.3g\n",
      fast.integrated_steps(), grain_samples, fast.stats().steps, full.stats().steps, switched_fast,
      worst);
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(switched_fast, switched_full);
  EXPECT_GT(switched_full, 5);  // the shortcut was tested across real switching
  EXPECT_LT(fast.integrated_steps(), grain_samples / 100);
  EXPECT_EQ(fast.adiabatic_steps() + fast.integrated_steps(), grain_samples);
  EXPECT_EQ(full.adiabatic_steps(), 0);
  // A field step: 25 ps samples, 1000 of the relaxation time: always integrated.
  LlgStepper step(film, io, on);
  step.Reset(0, {h, 0, 0}, m0);
  for (int k = 1; k <= 200; ++k) step.Advance(k * 25e-12, {0, h, 0});
  EXPECT_EQ(step.adiabatic_steps(), 0);
  AdiabaticOptions bad;
  bad.max_relaxation_ratio = 2;
  EXPECT_THROW(LlgStepper(film, io, bad), std::invalid_argument);
}

TEST(JilesAtherton, BenchmarkLoop) {
  const sensor::JilesAthertonParams p;
  FieldSchedule s;
  double t = 0;
  auto leg = [&](double from, double to) {
    const int n = static_cast<int>(std::abs(to - from) / 5.0);
    for (int k = (s.t_s.empty() ? 0 : 1); k <= n; ++k) {
      s.h_A_per_m.emplace_back(from + (to - from) * k / n, 0, 0);
      s.t_s.push_back(t + std::abs(to - from) * k / n);
    }
    t += std::abs(to - from);
  };
  leg(0, 6000);
  leg(6000, -6000);
  leg(-6000, 6000);
  IntegratorOptions o;
  o.rtol = 1e-9;
  o.atol = 1e-3;
  const auto traj = IntegrateJilesAtherton(p, s, Eigen::Vector3d::Zero(), o);
  double hc = NAN, mr = NAN, worst_slope = 0;
  for (size_t k = 1; k < s.t_s.size(); ++k) {
    const double h0 = s.h_A_per_m[k - 1].x(), h1 = s.h_A_per_m[k].x();
    const double m0 = traj.m_A_per_m[k - 1].x(), m1 = traj.m_A_per_m[k].x();
    worst_slope = std::min(worst_slope, (m1 - m0) / (h1 - h0));
    const bool descending = h1 < h0;
    if (descending && h0 > 0 && h1 <= 0) mr = m0 + (m1 - m0) * (0 - h0) / (h1 - h0);
    if (descending && m0 > 0 && m1 <= 0) hc = -(h0 + (h1 - h0) * m0 / (m0 - m1));
  }
  std::printf(
      "[ measured ] JA loop: Hc = %.2f A/m, Mr = %.5g A/m, smallest slope %.3g (%ld steps)\n", hc,
      mr, worst_slope, traj.stats.steps);
  EXPECT_NEAR(hc, 407.3, 0.01 * 407.3);
  EXPECT_NEAR(mr, 5.875e5, 0.01 * 5.875e5);
  EXPECT_GE(worst_slope, 0.0);
}

TEST(JilesAtherton, RotatingFieldMagnetizationLags) {
  const sensor::JilesAthertonParams p;
  FieldSchedule s;
  const double h = 3000;
  for (int k = 0; k <= 300; ++k) {  // ramp up along x from the demagnetized state
    s.t_s.push_back(k);
    s.h_A_per_m.emplace_back(h * k / 300.0, 0, 0);
  }
  for (int k = 1; k <= 1440; ++k) {  // then two turns
    const double phi = 2 * kPi * k / 720.0;
    s.t_s.push_back(300 + k);
    s.h_A_per_m.emplace_back(h * std::cos(phi), h * std::sin(phi), 0);
  }
  IntegratorOptions o;
  o.atol = 1e-3;
  const auto traj = IntegrateJilesAtherton(p, s, Eigen::Vector3d::Zero(), o);
  const auto& m = traj.m_A_per_m.back();
  const double lag = std::remainder(0.0 - std::atan2(m.y(), m.x()), 2 * kPi);
  EXPECT_GT(lag, 0.0);  // behind the field
  EXPECT_LT(m.norm(), p.ms_A_per_m);
}

class Failing final : public OdeSystem {
 public:
  int size() const override { return 1; }
  int Rhs(double t, const double*, double* ydot) noexcept override {
    ydot[0] = 1;
    return t > 0.5 ? -1 : 0;
  }
};

TEST(Integrator, FailureNamesTimeAndFlag) {
  Failing f;
  CvodeIntegrator integ(f, {});
  const double y0 = 0;
  integ.Reset(0, &y0);
  double y = 0;
  try {
    integ.AdvanceTo(1.0, &y);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("CVode failed at t = "), std::string::npos) << m;
    EXPECT_NE(m.find("CV_RHSFUNC_FAIL"), std::string::npos) << m;
  }
  IntegratorOptions bad;
  bad.rtol = 0;
  EXPECT_THROW(CvodeIntegrator(f, bad), std::invalid_argument);
}

}  // namespace
}  // namespace xmr::dynamics
