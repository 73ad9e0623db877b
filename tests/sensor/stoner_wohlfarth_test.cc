// Stoner-Wohlfarth grains against the astroid and the rotational-hysteresis closed forms.
#include "xmrsim/sensor/stoner_wohlfarth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <set>
#include <tuple>

#include "xmrsim/common/constants.h"
#include "xmrsim/scale/cuboid_scale.h"
#include "xmrsim/sensor/demag.h"
#include "xmrsim/sensor/sw_relax.h"

namespace xmr::sensor {
namespace {

constexpr double kDeg = kPi / 180.0;

// A bare film: no shape anisotropy, the given grains.
SwFilm Bare(std::vector<SwGrain> grains) {
  FilmOptions o;
  o.demag_factors = Eigen::Vector3d::Zero();
  return SwFilm(o, std::move(grains));
}

TEST(Demag, PrismFactors) {
  const Eigen::Vector3d cube = PrismDemagFactors(1, 1, 1);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cube(i), 1.0 / 3.0, 1e-12);
  const Eigen::Vector3d strip = PrismDemagFactors(100e-6, 20e-6, 30e-9);
  EXPECT_NEAR(strip.sum(), 1.0, 1e-9);
  EXPECT_GT(strip.z(), 0.99);
  EXPECT_GT(strip.y(), strip.x());  // the long axis is the easy one
  // Independently: Nz = -<Hz>/M over the volume, Hz from the two charged faces (closed-form
  // rectangle field), averaged on a midpoint grid.
  const double lx = 1.0, ly = 0.6, lz = 0.2;
  const int g = 24;
  double sum = 0;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      for (int k = 0; k < g; ++k) {
        const Eigen::Vector3d r(lx * ((i + 0.5) / g - 0.5), ly * ((j + 0.5) / g - 0.5),
                                lz * ((k + 0.5) / g - 0.5));
        sum += scale::RectangleField(-lx / 2, lx / 2, -ly / 2, ly / 2, lz / 2, 1.0, r).z() +
               scale::RectangleField(-lx / 2, lx / 2, -ly / 2, ly / 2, -lz / 2, -1.0, r).z();
      }
  EXPECT_NEAR(-sum / (g * g * g), PrismDemagFactors(lx, ly, lz).z(), 3e-3);
}

TEST(StonerWohlfarth, AstroidSwitchingFields) {
  EXPECT_NEAR(AstroidSwitchingField(0), 1.0, 1e-12);
  EXPECT_NEAR(AstroidSwitchingField(10 * kDeg), 0.67381, 1e-5);
  EXPECT_NEAR(AstroidSwitchingField(30 * kDeg), 0.52402, 1e-5);
  EXPECT_NEAR(AstroidSwitchingField(45 * kDeg), 0.50000, 1e-5);
  // The quasi-static solver switches there: sweep the field along psi from +2 to -2 H_K.
  const double hk = 1000.0;
  for (double psi_deg : {0.0, 10.0, 30.0, 45.0}) {
    const SwFilm film = Bare({{hk, -psi_deg * kDeg, 1.0}});  // the field along x, psi from the axis
    QuasiStaticSolver qs(film);
    qs.Reset(0.0);
    double h_switch = NAN;
    const double dh = 2e-5 * hk;
    for (double h = 2 * hk; h > -2 * hk; h -= dh) {
      if (qs.Step({h, 0}) > 0) {
        h_switch = -h / hk;
        break;
      }
    }
    EXPECT_NEAR(h_switch, AstroidSwitchingField(psi_deg * kDeg),
                2e-3 * AstroidSwitchingField(psi_deg * kDeg))
        << "psi = " << psi_deg;
  }
}

// A grain with its easy axis on x in a field of h H_K rotating once (ccw or cw) after one
// settling turn: returns the number of jumps in the second turn and the angles.
int RotatingJumps(double h, bool ccw, std::vector<double>* theta_of_phi) {
  const double hk = 1000.0;
  const SwFilm film = Bare({{hk, 0.0, 1.0}});
  QuasiStaticSolver qs(film);
  qs.Reset(0.0);
  const int n = 3600;
  int jumps = 0;
  theta_of_phi->assign(n, 0.0);
  for (int turn = 0; turn < 2; ++turn) {
    for (int k = 0; k < n; ++k) {
      const double phi = (ccw ? 1 : -1) * 2 * kPi * k / n;
      const int j = qs.Step({h * hk * std::cos(phi), h * hk * std::sin(phi)});
      if (turn == 1) {
        jumps += j;
        const int idx = ccw ? k : (n - k) % n;  // index by field angle
        (*theta_of_phi)[idx] =
            std::remainder(qs.theta()[0] - (ccw ? 1 : -1) * 2 * kPi * k / n, 2 * kPi);
      }
    }
  }
  return jumps;
}

TEST(StonerWohlfarth, RotatingFieldJumpsOnlyBetweenHalfAndOne) {
  std::vector<double> ccw, cw;
  for (double h : {0.2, 0.45}) EXPECT_EQ(RotatingJumps(h, true, &ccw), 0) << "h = " << h;
  for (double h : {0.6, 0.8, 0.95}) EXPECT_GT(RotatingJumps(h, true, &ccw), 0) << "h = " << h;
  for (double h : {1.05, 1.5, 3.0}) {
    EXPECT_EQ(RotatingJumps(h, true, &ccw), 0) << "h = " << h;
    EXPECT_EQ(RotatingJumps(h, false, &cw), 0) << "h = " << h;
    double worst = 0;
    for (size_t k = 0; k < ccw.size(); ++k) worst = std::max(worst, std::abs(ccw[k] - cw[k]));
    EXPECT_LT(worst, 1e-9) << "h = " << h << ": cw and ccw paths differ";
  }
}

// Isotropic in-plane ensemble (a uniform quadrature of easy axes) in a rotating field.
std::complex<double> AmrAverage(double h) {
  const double hk = 1000.0;
  std::vector<SwGrain> grains;
  // Easy axes and field steps on incommensurate grids (a golden-ratio offset): on commensurate
  // grids every grain jumps at the same phase of a step and the lag is biased by the step size.
  const int k = 360, n = 997;
  for (int i = 0; i < k; ++i)
    grains.push_back({hk, kPi * (i + 0.5) / k + 0.3819660113 * kPi / n, 1.0});
  const SwFilm film = Bare(grains);
  QuasiStaticSolver qs(film);
  std::vector<double> start(k);
  for (int i = 0; i < k; ++i) start[i] = grains[i].easy_axis_rad;  // demagnetized-ish start
  qs.Reset(start);
  std::complex<double> acc = 0;
  for (int turn = 0; turn < 3; ++turn) {
    for (int s = 0; s < n; ++s) {
      const double phi = 2 * kPi * s / n;
      qs.Step({h * hk * std::cos(phi), h * hk * std::sin(phi)});
      if (turn == 2)
        for (int i = 0; i < k; ++i)
          acc += film.grains()[i].weight * std::polar(1.0, 2 * (qs.theta()[i] - phi));
    }
  }
  return acc / static_cast<double>(n);
}

TEST(StonerWohlfarth, IsotropicEnsembleRotationalLag) {
  // The AMR-read lag 0.5 arg <exp(2i(theta - phi_H))> (ccw rotation, so the film lags: negative).
  const double lag08 = -0.5 * std::arg(AmrAverage(0.8)) / kDeg;
  const double lag09 = -0.5 * std::arg(AmrAverage(0.9)) / kDeg;
  std::printf("[ measured ] isotropic ensemble lag %.4f deg at h = 0.8, %.4f deg at h = 0.9\n",
              lag08, lag09);
  EXPECT_NEAR(lag08, 1.77, 0.04 * 1.77);
  EXPECT_NEAR(lag09, 0.40, 0.04 * 0.40);
  EXPECT_NEAR(std::arg(AmrAverage(1.2)), 0.0, 1e-9);
  const auto a15 = AmrAverage(1.5);
  EXPECT_NEAR(std::arg(a15), 0.0, 1e-9);
  EXPECT_NEAR(std::abs(a15), 0.889, 0.002);
}

TEST(StonerWohlfarth, EnsembleDrawIsSeededAndShapeAnisotropyIsAlongTheStrip) {
  FilmOptions o;
  o.grains = 32;
  o.seed = 3;
  const SwFilm a(o), b(o);
  for (int i = 0; i < 32; ++i) EXPECT_EQ(a.grains()[i].hk_A_per_m, b.grains()[i].hk_A_per_m);
  o.seed = 4;  // stratified H_K: same quantiles, other easy axes
  EXPECT_EQ(SwFilm(o).grains()[0].hk_A_per_m, a.grains()[0].hk_A_per_m);
  EXPECT_NE(SwFilm(o).grains()[0].easy_axis_rad, a.grains()[0].easy_axis_rad);
  o.stratified = false;  // random draws differ with the seed
  o.seed = 3;
  const SwFilm r3(o);
  o.seed = 4;
  EXPECT_NE(SwFilm(o).grains()[0].hk_A_per_m, r3.grains()[0].hk_A_per_m);
  EXPECT_GT(a.shape_field_A_per_m(), 0.0);
  const Eigen::Vector3d n = PrismDemagFactors(o.length_m, o.width_m, o.thickness_m);
  EXPECT_NEAR(a.shape_field_A_per_m(), o.ms_A_per_m * (n.y() - n.x()), 1e-9);
}

TEST(StonerWohlfarth, MeanFieldCouplingConvergesAndAligns) {
  FilmOptions o;
  o.grains = 16;
  o.easy_axis = EasyAxisDistribution::kIsotropic;
  o.coupling_A_per_m = 300;
  const SwFilm film(o);
  QuasiStaticSolver qs(film);
  qs.Reset(0.0);
  qs.Step({2000, 0});
  const double coupled = qs.MeanM().x();
  o.coupling_A_per_m = 0;
  const SwFilm free_film(o);
  QuasiStaticSolver qf(free_film);
  qf.Reset(0.0);
  qf.Step({2000, 0});
  EXPECT_GT(coupled, qf.MeanM().x());  // ferromagnetic coupling aligns the grains further
}

TEST(StonerWohlfarth, BadParametersAreRejected) {
  FilmOptions o;
  o.grains = 0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("K = 0"), std::string::npos) << why;
  o = FilmOptions{};
  o.damping = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("alpha"), std::string::npos) << why;
  EXPECT_THROW(SwFilm(FilmOptions{}, {{-5.0, 0.0, 1.0}}), std::invalid_argument);
  o = FilmOptions{};
  o.hk_median_A_per_m = -1;
  EXPECT_THROW(SwFilm{o}, std::invalid_argument);
}

// The film of amr_default (a soft bulk and 1024 hard grains on isotropic axes) in the field a
// head sees near the scale: a rotating field whose magnitude swings through the hard grains'
// switching window, forwards and back.
FilmOptions HardFilm(int hard_grains) {
  FilmOptions o;
  o.grains = 16;
  o.hk_median_A_per_m = 400;
  o.hard_fraction = 0.1;
  o.hard_grains = hard_grains;
  o.hard_hk_median_A_per_m = 16e3;
  o.hard_hk_sigma = 0.7;
  o.length_m = 2e-3;
  o.width_m = 1e-3;
  return o;
}
std::vector<Eigen::Vector2d> ScaleLikeField(int n) {
  std::vector<Eigen::Vector2d> h;
  for (int k = 0; k < n; ++k) {
    const double u = 4.0 * kPi * k / n;
    const double phi = k < n / 2 ? u : 4.0 * kPi - u + 2.0 * kPi;  // forwards, then back
    const double mag = 12e3 * (1.0 + 0.3 * std::cos(2 * phi));
    h.emplace_back(mag * std::cos(phi), mag * std::sin(phi));
  }
  return h;
}

TEST(StonerWohlfarth, FastSolverFollowsTheReferenceAndJumpsAtTheSameSteps) {
  const SwFilm film(HardFilm(256));
  QuasiStaticSolver fast(film);
  ReferenceQuasiStaticSolver ref(film);
  fast.Reset(0.0);
  ref.Reset(0.0);
  double worst = 0;
  int jumps = 0, differ = 0;
  for (const auto& h : ScaleLikeField(2000)) {
    const int jf = fast.Step(h), jr = ref.Step(h);
    jumps += jr;
    differ += jf != jr ? 1 : 0;
    const std::vector<double> tf = fast.theta();
    for (int i = 0; i < film.size(); ++i) worst = std::max(worst, std::abs(tf[i] - ref.theta()[i]));
  }
  std::printf("[ measured ] %d jumps; largest angle difference %.3g rad\n", jumps, worst);
  EXPECT_GT(jumps, 100);  // the trajectory does switch hard grains
  EXPECT_EQ(differ, 0);
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR((fast.MeanM() - ref.MeanM()).norm(), 0.0, 1e-10);
}

// A jumping grain descends in steps of up to kJumpStep_rad (sw_relax.h). An independent
// descent in steps of at most 1e-3 rad (explicit gradient flow, then Newton once the step is
// that small) must land in the same minimum, winding included, at every jump of the run.
double FineDescent(const SwFilm& film, int i, double th, const Eigen::Vector2d& h) {
  for (int it = 0; it < 200000; ++it) {
    const double g = film.Torque(i, th, h), c = film.Stiffness(i, th, h);
    if (c > 0 && std::abs(g / c) < 1e-3) {
      th -= g / c;
      if (std::abs(g / c) < 1e-15) break;
      continue;
    }
    th -= g > 0 ? 1e-3 : -1e-3;
  }
  return th;
}

TEST(StonerWohlfarth, JumpingGrainsLandInTheMinimumAFineDescentFinds) {
  const SwFilm film(HardFilm(256));
  std::vector<double> theta(film.size(), 0.0);
  int jumps = 0;
  double worst = 0;
  for (const auto& h : ScaleLikeField(2000)) {
    for (int i = 0; i < film.size(); ++i) {
      bool jumped = false;
      const double next = FollowMinimum(film, i, theta[i], h, &jumped);
      if (jumped) {
        ++jumps;
        worst = std::max(worst, std::abs(next - FineDescent(film, i, theta[i], h)));
      }
      theta[i] = next;
    }
  }
  std::printf("[ measured ] %d jumps; largest difference from the fine descent %.3g rad\n", jumps,
              worst);
  EXPECT_GT(jumps, 100);
  EXPECT_LT(worst, 1e-9);
}

// Every grain the fast solver hands back sits in an energy minimum: a positive stiffness and a
// Newton distance |torque / stiffness| that the stopping rule (sw_relax.h: Halley's step, its
// estimated remainder below 1e-12 rad) bounds, at every sample of the scale-like run, including
// the grains next to a vanishing minimum, where the stiffness is small.
TEST(StonerWohlfarth, FastSolverStopsInTheEnergyMinimum) {
  const SwFilm film(HardFilm(256));
  QuasiStaticSolver fast(film);
  fast.Reset(0.0);
  double worst = 0, softest = 1e30;
  for (const auto& h : ScaleLikeField(2000)) {
    fast.Step(h);
    const std::vector<double> th = fast.theta();
    for (int i = 0; i < film.size(); ++i) {
      const double g = film.Torque(i, th[i], h), c = film.Stiffness(i, th[i], h);
      ASSERT_GT(c, 0.0) << "grain " << i << " is not in a minimum";
      softest = std::min(softest, c / film.grains()[i].hk_A_per_m);
      worst = std::max(worst, std::abs(g / c));
    }
  }
  std::printf("[ measured ] largest distance to the minimum %.3g rad; softest stiffness %.3g H_K\n",
              worst, softest);
  EXPECT_LT(softest, 0.05);  // the run passes close to vanishing minima
  EXPECT_LT(worst, 1e-10);
}

// The warm start's predictor (sw_relax.h, GrainHistory) on one grain easy along x, in a field
// against it. Far from switching the extrapolated start is taken and lands in the same minimum as
// the plain start; at 0.9999 H_K the energy maximum lies 0.014 rad from the minimum, and a
// predicted step of 0.02 rad would cross it into the reversed well: the convexity guard must
// refuse that start, and the grain must stay.
TEST(StonerWohlfarth, PredictedStartNeverCrossesIntoAnotherWell) {
  const double hk = 400.0;  // A/m
  GrainArrays g;
  g.n = 1;
  g.hk.assign(16, hk);
  g.cpsi.assign(16, 1.0);
  g.spsi.assign(16, 0.0);
  g.shape.assign(16, 0.0);
  g.weight.assign(16, 0.0);
  g.weight[0] = 1.0;
  auto relax = [&](double theta0, double hx, double hy, GrainHistory* history) {
    GrainStates st{std::vector<double>(16, std::cos(theta0)),
                   std::vector<double>(16, std::sin(theta0)), std::vector<double>(16, theta0)};
    const int jumps =
        RelaxGrains(g, 0.0, hx, hy, st, st, 0, 1, SimdLevel::kBaseline, true, history);
    return std::make_pair(st.theta[0], jumps);
  };
  // Followed: a field of 3 H_K at 0.5 rad; the grain starts 0.015 rad behind its minimum and the
  // history predicts 0.012 rad of that.
  {
    GrainHistory hist{std::vector<double>(16, 0.008), std::vector<double>(16, 0.004)};
    const double hx = 3 * hk * std::cos(0.5), hy = 3 * hk * std::sin(0.5);
    const auto plain = relax(0.46, hx, hy, nullptr), predicted = relax(0.46, hx, hy, &hist);
    EXPECT_EQ(plain.second, 0);
    EXPECT_EQ(predicted.second, 0);
    EXPECT_NEAR(predicted.first, plain.first, 1e-12);
    EXPECT_NEAR(hist.d1[0], predicted.first - 0.46, 1e-15);  // the history moved on
    EXPECT_EQ(hist.d2[0], 0.008);
  }
  // At the verge: the field along -x at 0.9999 H_K keeps theta = 0 a minimum (stiffness 1e-4
  // H_K), with maxima at +-acos(0.9999) = +-0.0141 rad.
  {
    const double theta_max = std::acos(0.9999);
    ASSERT_LT(theta_max, 0.02);
    GrainHistory hist{std::vector<double>(16, 0.01), std::vector<double>(16, 0.0)};  // d = 0.02
    const auto plain = relax(0.0, -0.9999 * hk, 0.0, nullptr);
    const auto predicted = relax(0.0, -0.9999 * hk, 0.0, &hist);
    EXPECT_EQ(plain.second, 0);
    EXPECT_NEAR(plain.first, 0.0, 1e-9);
    EXPECT_EQ(predicted.second, 0) << "the predicted start crossed the energy maximum";
    EXPECT_NEAR(predicted.first, plain.first, 1e-12);
    // Started where the prediction pointed, the grain does reverse: the guard is what kept it.
    const auto beyond = relax(0.02, -0.9999 * hk, 0.0, nullptr);
    EXPECT_GT(std::abs(beyond.first), 3.0);
  }
}

// The predicted warm start against the plain one on a whole film through a scale-like run: the
// same jumps at every step and the same angles within the stopping tolerance.
TEST(StonerWohlfarth, PredictedStartReachesThePlainStartsMinima) {
  const SwFilm film(HardFilm(256));
  QuasiStaticSolver predicted(film), plain(film);
  plain.set_predicted_start(false);
  predicted.Reset(0.0);
  plain.Reset(0.0);
  int jumps = 0, differ = 0;
  double worst = 0;
  for (const auto& h : ScaleLikeField(2000)) {
    const int jp = predicted.Step(h), jq = plain.Step(h);
    jumps += jq;
    differ += jp != jq ? 1 : 0;
    const std::vector<double> a = predicted.theta(), b = plain.theta();
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  }
  std::printf("[ measured ] %d jumps; largest angle difference %.3g rad\n", jumps, worst);
  EXPECT_GT(jumps, 100);
  EXPECT_EQ(differ, 0);
  EXPECT_LT(worst, 1e-9);
}

TEST(StonerWohlfarth, FastSolverGivesTheSameBitsOnEveryKernelAndThreadCount) {
  const SwFilm film(HardFilm(300));  // 316 grains: the last lanes and blocks are partial
  const std::vector<Eigen::Vector2d> h = ScaleLikeField(600);
  std::vector<std::vector<FilmMoments>> runs;
  std::vector<std::vector<double>> thetas;
  for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    for (int threads : {1, 2, 3}) {
      QuasiStaticSolver qs(film, level);
      qs.Reset(0.3);
      std::vector<FilmMoments> m(h.size());
      if (threads == 1) {
        for (size_t k = 0; k < h.size(); ++k) {
          qs.Step(h[k]);
          m[k] = qs.Moments();
        }
      } else {
        qs.Run(h.data(), h.size(), m.data(), threads);
      }
      runs.push_back(m);
      thetas.push_back(qs.theta());
    }
  }
  for (size_t r = 1; r < runs.size(); ++r) {
    EXPECT_EQ(thetas[r], thetas[0]) << "run " << r;
    for (size_t k = 0; k < h.size(); ++k) {
      ASSERT_EQ(runs[r][k].mx, runs[0][k].mx) << "run " << r << ", step " << k;
      ASSERT_EQ(runs[r][k].my, runs[0][k].my) << "run " << r << ", step " << k;
      ASSERT_EQ(runs[r][k].mxx, runs[0][k].mxx) << "run " << r << ", step " << k;
      ASSERT_EQ(runs[r][k].mxy, runs[0][k].mxy) << "run " << r << ", step " << k;
    }
  }
}

TEST(StonerWohlfarth, MomentsAreTheWeightedAveragesOfTheGrains) {
  const SwFilm film(HardFilm(100));
  QuasiStaticSolver qs(film);
  qs.Reset(0.0);
  for (const auto& h : ScaleLikeField(300)) qs.Step(h);
  const FilmMoments m = qs.Moments();
  double mx = 0, mxy = 0, myy = 0;
  const std::vector<double> th = qs.theta();
  for (int i = 0; i < film.size(); ++i) {
    const double w = film.grains()[i].weight;
    mx += w * std::cos(th[i]);
    mxy += w * std::cos(th[i]) * std::sin(th[i]);
    myy += w * std::sin(th[i]) * std::sin(th[i]);
  }
  EXPECT_NEAR(m.mx, mx, 1e-12);
  EXPECT_NEAR(m.mxy, mxy, 1e-12);
  EXPECT_NEAR(m.myy, myy, 1e-12);
  EXPECT_NEAR(m.mxx + m.myy, 1.0, 1e-12);  // unit vectors
}

// The edge-domain quadrature's local shape fields average to the closed-form width average of
// the mid-plane transverse demagnetizing factor,
//   <N> = (2 / (pi w)) [w atan(t / (2w)) + (t / 4) ln(1 + 4 w^2 / t^2)],
// which for a long thin strip is close to Aharoni's prism factor N_y.
TEST(StonerWohlfarth, EdgeQuadratureAveragesTheStripsDemagnetizingField) {
  FilmOptions o;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.width_m = 20e-6;
  o.thickness_m = 30e-9;
  o.length_m = 1.0;  // a long strip: N_x ~ 0
  o.edge_nodes = 256;
  o.hk_nodes = 3;
  o.axis_nodes = 3;
  const SwFilm film(o);
  ASSERT_EQ(film.size(), 256 * 9);
  double mean_n = 0, sum_w = 0;
  for (const auto& g : film.grains()) {
    mean_n += g.weight * (film.shape_field_A_per_m() + g.shape_A_per_m) / o.ms_A_per_m;
    sum_w += g.weight;
  }
  const double w = o.width_m, t = o.thickness_m;
  const double closed =
      2 / (kPi * w) * (w * std::atan(t / (2 * w)) + t / 4 * std::log(1 + 4 * w * w / (t * t)));
  std::printf("[ measured ] strip <N> quadrature %.6g, closed form %.6g, Aharoni N_y %.6g\n",
              mean_n, closed, PrismDemagFactors(o.length_m, w, t).y());
  EXPECT_NEAR(sum_w, 1.0, 1e-12);
  EXPECT_NEAR(mean_n, closed, 2e-3 * closed);
  EXPECT_NEAR(mean_n, PrismDemagFactors(o.length_m, w, t).y(), 0.1 * closed);
  // The fast solver still follows the reference with per-grain shape fields.
  QuasiStaticSolver fast(film);
  ReferenceQuasiStaticSolver ref(film);
  fast.Reset(0.0);
  ref.Reset(0.0);
  double worst = 0;
  int jumps = 0;
  for (const auto& h : ScaleLikeField(400)) {
    const int jf = fast.Step(0.1 * h), jr = ref.Step(0.1 * h);  // 1.2 mT: edges switch
    EXPECT_EQ(jf, jr);
    jumps += jr;
    const std::vector<double> tf = fast.theta();
    for (int i = 0; i < film.size(); ++i) worst = std::max(worst, std::abs(tf[i] - ref.theta()[i]));
  }
  EXPECT_GT(jumps, 0);
  EXPECT_LT(worst, 1e-9);
  o.hard_fraction = 0.1;  // not a parameter of the edge model
  EXPECT_THROW(SwFilm{o}, std::invalid_argument);
}

// A strip among parallel neighbours (FilmOptions::array_gap_m). The closed form against a direct
// sum of every face's exact field over 2 x 10^5 strips on each side (and the dipole tail beyond);
// the limits; Pant's
// statement that strips a gap of more than 1.8 widths apart behave essentially as isolated
// strips (J. Appl. Phys. 79, 6123, 1996); and the quadrature's nodes against the width average.
TEST(StonerWohlfarth, StripArrayFieldIsTheSumOfEveryStripsEdgeCharges) {
  const double w = 20e-6, t = 30e-9;
  auto face = [&](double u) { return std::copysign(std::atan(t / (2 * std::abs(u))), u) / kPi; };
  auto direct = [&](double y, double g) {
    const double p = w + g;
    double s = 0;
    const int m = 200000;
    for (int n = -m; n <= m; ++n) s += face(y - n * p) - face(y - n * p - w);
    // The strips beyond m, each a line dipole t w / (2 pi (n p)^2) against ours: -t w / (pi p^2 m).
    return s - t * w / (kPi * p * p * m);
  };
  for (double g : {0.5e-6, 2e-6, 5e-6, 36e-6})
    for (double y : {1e-9, 0.3e-6, 2e-6, 7e-6, 10e-6}) {
      const double n = StripTransverseDemag(y, w, t, g);
      EXPECT_NEAR(n, direct(y, g), 1e-8 * n + 2e-11) << "gap " << g << " y " << y;
      EXPECT_LT(n, StripTransverseDemag(y, w, t, 0.0)) << "the neighbours' charges oppose ours";
    }
  // Isolated: the own faces; a far array tends to it; a closing gap to a continuous film.
  EXPECT_EQ(StripTransverseDemag(3e-6, w, t, 0.0),
            (std::atan(t / 6e-6) + std::atan(t / (2 * 17e-6))) / kPi);
  EXPECT_NEAR(StripTransverseDemag(10e-6, w, t, 1.0), StripTransverseDemag(10e-6, w, t, 0.0), 1e-9);
  EXPECT_LT(StripTransverseDemag(10e-6, w, t, 10e-9), 2e-3 * StripTransverseDemag(10e-6, w, t, 0));
  // The width average (midpoint rule, fine enough to resolve the edge) at gap / width = 1.8.
  auto average = [&](double g) {
    const int n = 400000;
    double s = 0;
    for (int i = 0; i < n; ++i) s += StripTransverseDemag((i + 0.5) * w / n, w, t, g);
    return s / n;
  };
  const double isolated = average(0.0), at_1_8 = average(1.8 * w), at_0_1 = average(0.1 * w);
  std::printf("[ measured ] <N> / isolated: %.4f at gap 1.8 w, %.4f at 0.1 w\n", at_1_8 / isolated,
              at_0_1 / isolated);
  EXPECT_NEAR(at_1_8, isolated, 0.03 * isolated);
  EXPECT_LT(at_0_1, 0.8 * isolated);
  // The quadrature's side cells take the array's field: their mean is the width average.
  FilmOptions o;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.width_m = w;
  o.thickness_m = t;
  o.length_m = 1.0;
  o.edge_nodes = 256;
  o.hk_nodes = 1;
  o.axis_nodes = 1;
  o.array_gap_m = 0.1 * w;
  const SwFilm film(o);
  double mean_n = 0;
  for (const auto& g : film.grains())
    mean_n += g.weight * (film.shape_field_A_per_m() + g.shape_A_per_m) / o.ms_A_per_m;
  EXPECT_NEAR(mean_n, at_0_1, 2e-3 * at_0_1);
  // Drawn grains have no edge cells to take it.
  o.ensemble = Ensemble::kGrains;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("edge_quadrature"), std::string::npos) << why;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.array_gap_m = -1e-6;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find(">= 0"), std::string::npos) << why;
}

// The strip's outline (StripEnds): the cells nearest an end take that edge's tangent as their
// local easy axis. With no intrinsic anisotropy and the film-level shape field switched off,
// each end grain is then exactly its local shape field Ms N along the tangent, so the shares and
// the axes can be read off the grains and checked against the geometry.
TEST(StonerWohlfarth, EdgeQuadratureOutlineSharesAndTangentsFollowTheGeometry) {
  FilmOptions o;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.width_m = 20e-6;
  o.thickness_m = 30e-9;
  o.length_m = 100e-6;
  o.hk_median_A_per_m = 0;  // no intrinsic anisotropy: end grains are their shape field alone
  o.demag_factors = Eigen::Vector3d::Zero();
  o.edge_nodes = 64;
  o.hk_nodes = 1;
  o.axis_nodes = 1;
  o.end_nodes = 8;
  const double w = o.width_m, l = o.length_m;
  for (StripEnds ends : {StripEnds::kSquare, StripEnds::kRounded}) {
    o.ends = ends;
    const SwFilm film(o);
    double sum = 0, end_share = 0;
    std::complex<double> axes = 0;  // sum of weight e^{2 i psi} over the end grains
    int end_grains = 0;
    for (const auto& g : film.grains()) {
      sum += g.weight;
      if (g.hk_A_per_m == 0) continue;  // a side cell: its field is shape_A_per_m along x
      ++end_grains;
      EXPECT_EQ(g.shape_A_per_m, 0.0);
      end_share += g.weight;
      axes += g.weight * std::polar(1.0, 2 * g.easy_axis_rad);
      if (ends == StripEnds::kSquare) {
        EXPECT_NEAR(std::abs(g.easy_axis_rad), kPi / 2, 1e-12);
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    // The area nearest the ends: two triangles w^2/4 each of a rectangle; two half discs of a
    // stadium.
    const double expected =
        ends == StripEnds::kSquare ? w / (2 * l) : kPi * w / (4 * (l - w) + kPi * w);
    EXPECT_NEAR(end_share, expected, 1e-12 * expected);
    if (ends == StripEnds::kRounded) {
      // The arc's tangents cover [0, pi) evenly: the axes' second moment vanishes.
      EXPECT_EQ(end_grains, 64 * 8);
      EXPECT_LT(std::abs(axes), 1e-12);
    }
  }
  o.length_m = 0.5 * o.width_m;  // the strip runs along x
  EXPECT_THROW(SwFilm{o}, std::invalid_argument);
  o.ends = StripEnds::kIgnored;
  EXPECT_NO_THROW(SwFilm{o});
}

// A body's demagnetizing field depends on its shape, not its size (the mid-plane factor N(y) of
// a strip is a function of y / w and t / w alone), and the quasi-static film has no exchange
// length. So a strip scaled by k in width, thickness, length and array gap has the same cells:
// the same H_K, axes, shares and local shape fields, to rounding. Its response to a field, and
// every HME computed from it, is then the same (Physics.EdgeStripHasNoLengthOfItsOwn through a
// scenario). What sets a strip's hysteresis is t / w, l / w and H_K / Ms.
TEST(StonerWohlfarth, EdgeQuadratureDependsOnTheStripsShapeNotItsSize) {
  FilmOptions o;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.ends = StripEnds::kRounded;
  o.width_m = 20e-6;
  o.thickness_m = 30e-9;
  o.length_m = 100e-6;
  o.array_gap_m = 4e-6;
  o.edge_nodes = 40;
  o.hk_nodes = 2;
  o.axis_nodes = 2;
  o.end_nodes = 8;
  o.window_lo_A_per_m = 1.5e-3 / kMu0;
  o.window_hi_A_per_m = 5e-3 / kMu0;
  const SwFilm base(o);
  for (const double k : {0.5, 3.0}) {
    FilmOptions s = o;
    s.width_m *= k;
    s.thickness_m *= k;
    s.length_m *= k;
    s.array_gap_m *= k;
    const SwFilm scaled(s);
    ASSERT_EQ(scaled.size(), base.size()) << k;
    // Aharoni's prism factors are evaluated in floating point: the film's H_s agrees to 1e-9.
    const double hs = base.shape_field_A_per_m();
    EXPECT_NEAR(scaled.shape_field_A_per_m(), hs, 1e-8 * hs) << k;
    const double tol = 1e-5;  // [A/m], 1.3e-11 T
    for (int i = 0; i < base.size(); ++i) {
      const SwGrain &a = base.grains()[i], &b = scaled.grains()[i];
      EXPECT_NEAR(b.hk_A_per_m, a.hk_A_per_m, 1e-9 * a.hk_A_per_m + tol) << k << " grain " << i;
      // An end cell's axis combines H_K, its local field and H_s: it moves by H_s's rounding
      // over its anisotropy.
      EXPECT_NEAR(b.easy_axis_rad, a.easy_axis_rad, 1e-12 + tol / a.hk_A_per_m)
          << k << " grain " << i;
      EXPECT_NEAR(b.weight, a.weight, 1e-12 * a.weight) << k << " grain " << i;
      // A side cell's local shape field Ms N (stored less the film's H_s).
      const double na = a.shape_A_per_m + hs, nb = b.shape_A_per_m + scaled.shape_field_A_per_m();
      if (a.shape_A_per_m != 0) {
        EXPECT_NEAR(nb, na, 1e-9 * na + tol) << k << " grain " << i;
      }
    }
  }
  // The thickness alone changes the shape: t / w doubled raises the strip's shape field
  // (Aharoni's N_y of a thin prism, nearly t / w times a logarithm) by 1.5-2 times.
  FilmOptions thick = o;
  thick.thickness_m *= 2;
  const double ratio = SwFilm(thick).shape_field_A_per_m() / base.shape_field_A_per_m();
  std::printf("[ measured ] shape field, thickness doubled: x %.4f\n", ratio);
  EXPECT_GT(ratio, 1.5);
  EXPECT_LT(ratio, 2.0);
}

// FilmOptions::edge_part splits a strip's cells into its sides' and its ends' (the encoder's
// shared end cells): the two parts are the whole film's grains, weights not renormalized. And
// ends_tangent_offset_rad turns every end cell's tangent by the offset: a strip along 45 deg
// with offset -45 deg, seen from the chip, has the end cells of a strip along x.
TEST(StonerWohlfarth, EdgePartsPartitionTheStripAndTheTangentOffsetTurnsTheEnds) {
  FilmOptions o;
  o.ensemble = Ensemble::kEdgeQuadrature;
  o.ends = StripEnds::kRounded;
  o.edge_nodes = 24;
  o.end_nodes = 8;
  o.window_lo_A_per_m = 1.5e-3 / kMu0;
  o.window_hi_A_per_m = 5e-3 / kMu0;
  const SwFilm all(o);
  o.edge_part = EdgePart::kSides;
  const SwFilm sides(o);
  o.edge_part = EdgePart::kEnds;
  const SwFilm ends(o);
  ASSERT_EQ(sides.size() + ends.size(), all.size());
  EXPECT_EQ(ends.size(), 24 * 8);
  double w_sides = 0, w_ends = 0, w_all = 0;
  for (const auto& g : sides.grains()) w_sides += g.weight;
  for (const auto& g : ends.grains()) w_ends += g.weight;
  for (const auto& g : all.grains()) w_all += g.weight;
  EXPECT_NEAR(w_all, 1.0, 1e-12);
  EXPECT_NEAR(w_sides + w_ends, w_all, 1e-12);
  EXPECT_GT(w_ends, 0.1);  // the stadium's half discs: pi w / (4 (l - w) + pi w) = 16%
  // Every cell of the whole film is in one of the parts, with the same parameters.
  std::multiset<std::tuple<double, double, double, double>> parts, whole;
  for (const SwFilm* f : {&sides, &ends})
    for (const auto& g : f->grains())
      parts.insert({g.hk_A_per_m, g.easy_axis_rad, g.weight, g.shape_A_per_m});
  for (const auto& g : all.grains())
    whole.insert({g.hk_A_per_m, g.easy_axis_rad, g.weight, g.shape_A_per_m});
  EXPECT_EQ(parts, whole);
  // A strip turned by a = 45 deg (its intrinsic axis turned back by a, as the chip frame does,
  // and its tangents offset by -a): each end cell's total anisotropy, turned by a into the chip
  // frame and less the film's own H_s along the strip, is that of the strip along x.
  const double a = kPi / 4;
  FilmOptions turned = o;
  turned.easy_axis_mean_deg = -45;
  turned.ends_tangent_offset_rad = -a;
  const SwFilm t(turned);
  ASSERT_EQ(t.size(), ends.size());
  const double hs = ends.shape_field_A_per_m();
  for (int i = 0; i < t.size(); ++i) {
    // Uniaxial terms add as H e^{2 i axis}; the solver adds hs along the strip to each.
    const auto& g0 = ends.grains()[static_cast<size_t>(i)];
    const auto& g1 = t.grains()[static_cast<size_t>(i)];
    const std::complex<double> chip0 = std::polar(g0.hk_A_per_m, 2 * g0.easy_axis_rad) + hs;
    const std::complex<double> chip1 =
        (std::polar(g1.hk_A_per_m, 2 * g1.easy_axis_rad) + hs) * std::polar(1.0, 2 * a);
    EXPECT_LT(std::abs(chip1 - chip0), 1e-9 * std::abs(chip0)) << i;
  }
  // The ends of a strip whose ends are ignored: refused, not an empty film.
  o.ends = StripEnds::kIgnored;
  EXPECT_THROW(SwFilm{o}, std::invalid_argument);
}

// film.hard_window: three-quarters of the hard grains are equal-probability strata of the
// window of H_K, an eighth each below and above it, each weighted by its stratum's probability.
// So the weights still sum to the hard fraction, the weight inside the window is the
// lognormal's probability there (closed form), and without a known window nothing changes.
TEST(StonerWohlfarth, HardWindowSpendsTheGrainsOnTheWindowAndKeepsTheDistribution) {
  FilmOptions o;
  o.grains = 16;
  o.hard_fraction = 0.1;
  o.hard_grains = 1024;
  o.hard_hk_median_A_per_m = 20e-3 / kMu0;
  o.hard_hk_sigma = 0.7;
  o.hard_window = true;
  const SwFilm plain(o);  // no window known: the whole lognormal's strata, as without the flag
  FilmOptions off = o;
  off.hard_window = false;
  ASSERT_EQ(plain.size(), SwFilm(off).size());
  for (int i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain.grains()[i].hk_A_per_m, SwFilm(off).grains()[i].hk_A_per_m);
    EXPECT_EQ(plain.grains()[i].weight, SwFilm(off).grains()[i].weight);
  }
  o.window_lo_A_per_m = 50e-3 / kMu0;  // about the window of the scale at 0.4 mm
  o.window_hi_A_per_m = 170e-3 / kMu0;
  const SwFilm film(o);
  ASSERT_EQ(film.size(), 16 + 1024);
  auto cdf = [&](double hk) {
    return 0.5 *
           std::erfc(-std::log(hk / o.hard_hk_median_A_per_m) / (o.hard_hk_sigma * std::sqrt(2.0)));
  };
  double sum = 0, in_window = 0;
  int grains_in = 0;
  for (int i = 16; i < film.size(); ++i) {
    const auto& g = film.grains()[i];
    sum += g.weight;
    if (g.hk_A_per_m > o.window_lo_A_per_m && g.hk_A_per_m < o.window_hi_A_per_m) {
      in_window += g.weight;
      ++grains_in;
    }
  }
  const double p = cdf(o.window_hi_A_per_m) - cdf(o.window_lo_A_per_m);
  std::printf("[ measured ] window probability %.4f: %d of 1024 hard grains (%d without)\n", p,
              grains_in, static_cast<int>(std::lround(p * 1024)));
  EXPECT_NEAR(sum, o.hard_fraction, 1e-12);
  EXPECT_NEAR(in_window, o.hard_fraction * p, 1e-12);
  EXPECT_EQ(grains_in, 1024 - 2 * 128);
}

}  // namespace
}  // namespace xmr::sensor

namespace xmr::sensor {
namespace {

// Wall motion (Kondorsky): a grain pinned far above the field reverses when the field along its
// axis, against its magnetization, exceeds H_p: in a rotating field H, asin(H_p / H) past its
// hard axis. Without walls it never reverses (H < H_K / 2: outside the rotating-field window).
TEST(WallMotion, APinnedGrainReversesAsinHpOverHPastItsHardAxis) {
  const double hk = 1e6, h = 1000.0;  // H_K / H = 1000: the grain stays on its axis
  for (double hp : {0.0, 100.0, 500.0}) {
    FilmOptions o;
    o.demag_factors = Eigen::Vector3d::Zero();
    o.wall_propagation_A_per_m = hp;
    const SwFilm film(o, {{hk, 0.0, 1.0}});
    QuasiStaticSolver fast(film);
    ReferenceQuasiStaticSolver ref(film);
    fast.Reset(0.0);
    ref.Reset(0.0);
    double flip_deg = NAN;
    int flips = 0;
    for (int k = 0; k <= 3600; ++k) {  // 0.1 deg steps over one turn
      const double phi = 0.1 * k * kDeg;
      const Eigen::Vector2d hv(h * std::cos(phi), h * std::sin(phi));
      const int jf = fast.Step(hv), jr = ref.Step(hv);
      ASSERT_EQ(jf, jr) << "step " << k;
      ASSERT_NEAR(fast.theta()[0], ref.theta()[0], 1e-9) << "step " << k;
      if (jf > 0 && flips++ == 0) flip_deg = 0.1 * k;
    }
    if (hp == 0.0) {
      EXPECT_EQ(flips, 0) << "Stoner-Wohlfarth alone: pinned for the whole turn";
      continue;
    }
    // Flips at 90 + asin(hp/h) and 270 + asin(hp/h), to the step.
    const double expect = 90.0 + std::asin(hp / h) / kDeg;
    std::printf("[ measured ] H_p/H = %.2f: first reversal at %.1f deg (closed form %.2f)\n",
                hp / h, flip_deg, expect);
    EXPECT_EQ(flips, 2);
    EXPECT_GE(flip_deg, expect - 1e-9);
    EXPECT_LT(flip_deg, expect + 0.1 + 1e-9);
  }
}

// An isotropic ring of pinned grains (a disc's rim: easy along every tangent) whose walls move
// at H_p: each grain points along its axis on the side the field last swept it to, so the ring's
// moment is the mean of a half circle of axes centred asin(H_p / H) behind the field: a lag of
// exactly asin(H_p / H) and a length of 2 / pi.
TEST(WallMotion, AnIsotropicRingOfPinnedGrainsLagsByAsinHpOverH) {
  const double hk = 1e7, h = 1000.0, hp = 300.0;
  const int k = 720, n = 997;  // incommensurate axis and field grids
  std::vector<SwGrain> grains;
  for (int i = 0; i < k; ++i) grains.push_back({hk, kPi * (i + 0.5) / k + 0.382 * kPi / n, 1.0});
  FilmOptions o;
  o.demag_factors = Eigen::Vector3d::Zero();
  o.wall_propagation_A_per_m = hp;
  const SwFilm film(o, grains);
  QuasiStaticSolver qs(film);
  std::vector<double> start(k);
  for (int i = 0; i < k; ++i) start[i] = grains[i].easy_axis_rad;
  qs.Reset(start);
  double lag_sum = 0, len_sum = 0, worst = 0;
  for (int turn = 0; turn < 2; ++turn)
    for (int s = 0; s < n; ++s) {
      const double phi = 2 * kPi * s / n;
      qs.Step({h * std::cos(phi), h * std::sin(phi)});
      if (turn == 0) continue;
      const Eigen::Vector2d m = qs.MeanM();
      const double lag = std::remainder(phi - std::atan2(m.y(), m.x()), 2 * kPi);
      lag_sum += lag;
      len_sum += m.norm();
      worst = std::max(worst, std::abs(lag - std::asin(hp / h)));
    }
  const double lag = lag_sum / n, len = len_sum / n;
  std::printf(
      "[ measured ] ring lag %.4f deg (closed form %.4f), length %.5f (2/pi %.5f), "
      "worst sample %.3f deg off\n",
      lag / kDeg, std::asin(hp / h) / kDeg, len, 2 / kPi, worst / kDeg);
  EXPECT_NEAR(lag, std::asin(hp / h), 0.002);  // canting H/H_K = 1e-4, axis grid 0.25 deg
  EXPECT_NEAR(len, 2 / kPi, 2e-3);
  EXPECT_LT(worst, 0.5 * kDeg);
}

TEST(WallMotion, FastSolverKeepsItsBitsOnEveryKernelAndThreadCountWithWalls) {
  FilmOptions o = HardFilm(300);
  o.wall_propagation_A_per_m = 200.0;
  const SwFilm film(o);
  const std::vector<Eigen::Vector2d> h = ScaleLikeField(600);
  ReferenceQuasiStaticSolver ref(film);
  ref.Reset(0.3);
  std::vector<std::vector<double>> thetas;
  int swept = 0;
  for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512})
    for (int threads : {1, 2}) {
      QuasiStaticSolver qs(film, level);
      qs.Reset(0.3);
      std::vector<FilmMoments> m(h.size());
      swept = qs.Run(h.data(), h.size(), m.data(), threads);
      thetas.push_back(qs.theta());
    }
  for (const auto& hv : h) ref.Step(hv);
  for (size_t r = 1; r < thetas.size(); ++r) EXPECT_EQ(thetas[r], thetas[0]) << "run " << r;
  double worst = 0;
  for (int i = 0; i < film.size(); ++i)
    worst = std::max(worst, std::abs(thetas[0][i] - ref.theta()[i]));
  std::printf("[ measured ] %d jumps and sweeps; fast against reference %.3g rad\n", swept, worst);
  EXPECT_GT(swept, 100);
  EXPECT_LT(worst, 1e-9);
  // A propagation field above every field met never triggers: the same bits as no walls.
  FilmOptions off = HardFilm(300), far = HardFilm(300);
  far.wall_propagation_A_per_m = 1e9;
  const SwFilm film_off(off), film_far(far);
  QuasiStaticSolver a(film_off), b(film_far);
  a.Reset(0.3);
  b.Reset(0.3);
  for (const auto& hv : h) EXPECT_EQ(a.Step(hv), b.Step(hv));
  EXPECT_EQ(a.theta(), b.theta());
  // Refused: negative, and with mean-field coupling.
  std::string why;
  o.wall_propagation_A_per_m = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("wall_propagation_mT"), std::string::npos) << why;
  o.wall_propagation_A_per_m = 100;
  o.coupling_A_per_m = 50;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("coupling"), std::string::npos) << why;
}

}  // namespace
}  // namespace xmr::sensor
