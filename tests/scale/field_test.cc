// Magnetic scale field against closed forms and published numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "xmrsim/scale/cuboid_scale.h"
#include "xmrsim/scale/multipole_scale.h"
#include "xmrsim/scale/read_head.h"

namespace xmr::scale {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMm = 1e-3;

MultipoleScaleOptions Paper() {  // Br = 0.25 T, p = 2 mm, t = 1 mm, no backing
  return {};
}

Points Row(double z, double x0, double x1, int n, double y = 0) {
  Points r(3, n);
  for (int i = 0; i < n; ++i) r.col(i) << x0 + (x1 - x0) * i / (n - 1), y, z;
  return r;
}

double MaxNorm(const Points& h) { return h.colwise().norm().maxCoeff(); }

TEST(MultipoleSeries, PublishedNumbers) {
  const MultipoleSeries s(Paper());
  EXPECT_NEAR(s.HarmonicAmplitude_T(1, 0.5 * kMm) * 1e3, 57.48, 0.005);
  EXPECT_NEAR(s.HarmonicAmplitude_T(1, 1.0 * kMm) * 1e3, 26.21, 0.005);
  const Eigen::Vector3d centre = s.FieldAt({0, 0, 0.5 * kMm});
  EXPECT_NEAR(kMu0 * centre.z() * 1e3, 53.04, 0.005);
  EXPECT_NEAR(centre.x(), 0.0, 1e-9 * centre.z());
  // The fundamental decays as e^{-pi z / p}.
  for (double z : {0.2, 0.7, 1.3}) {
    EXPECT_NEAR(s.HarmonicAmplitude_T(1, z * kMm) / s.HarmonicAmplitude_T(1, 0.1 * kMm),
                std::exp(-kPi * (z - 0.1) / 2.0), 1e-12);
  }
}

// Largest deviation of the field angle from the fundamental's k1 x over one period [deg].
double FieldAngleError(const FieldSource& f, double z) {
  const int n = 4001;
  const Points r = Row(z, 0, 4 * kMm, n);
  Points h(3, n);
  f.Field(r, h);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const double ideal = kPi * r(0, i) / (2 * kMm);
    const double dev = std::remainder(std::atan2(h(0, i), h(2, i)) - ideal, 2 * kPi);
    worst = std::max(worst, std::abs(dev));
  }
  return worst * 180 / kPi;
}

TEST(MultipoleSeries, ThirdHarmonicFieldAngleError) {
  const MultipoleSeries s(Paper());
  std::printf("[ measured ] field-angle error %.4f deg at 0.5 mm, %.4f deg at 1.0 mm\n",
              FieldAngleError(s, 0.5 * kMm), FieldAngleError(s, 1.0 * kMm));
  EXPECT_NEAR(FieldAngleError(s, 0.5 * kMm), 4.98, 0.01 * 4.98);
  EXPECT_NEAR(FieldAngleError(s, 1.0 * kMm), 1.03, 0.02 * 1.03);
}

TEST(MultipoleSeries, AgreesWithStripSuperposition) {
  for (bool backing : {false, true}) {
    auto o = Paper();
    o.soft_iron_backing = backing;
    const MultipoleSeries s(o);
    const StripScale strips(o, MakePoleLayout(o, 4001));
    for (double z : {0.2, 0.5, 1.0}) {
      const Points r = Row(z * kMm, -2 * kMm, 2 * kMm, 81);
      Points a(3, r.cols()), b(3, r.cols());
      s.Field(r, a);
      strips.Field(r, b);
      EXPECT_LT(MaxNorm(a - b) / MaxNorm(a), 1e-6) << "z = " << z << " mm, backing " << backing;
    }
  }
}

TEST(MultipoleSeries, BackingThicknessFactor) {
  auto o = Paper();
  o.soft_iron_backing = true;
  const MultipoleSeries with(o), without(Paper());
  const double k = kPi / (2 * kMm);
  for (int n : {1, 3, 5}) {
    EXPECT_NEAR(with.HarmonicAmplitude_T(n, 0.5 * kMm) / without.HarmonicAmplitude_T(n, 0.5 * kMm),
                (1 - std::exp(-2 * n * k * kMm)) / (1 - std::exp(-n * k * kMm)), 1e-12);
  }
}

TEST(MultipoleSeries, TransitionsMatchSubstripsAndSoftenHarmonics) {
  auto o = Paper();
  o.transition_width_m = 0.4 * kMm;
  const MultipoleSeries s(o);
  const StripScale strips(o, MakePoleLayout(o, 2001), 512);
  const Points r = Row(0.5 * kMm, -2 * kMm, 2 * kMm, 41);
  Points a(3, r.cols()), b(3, r.cols());
  s.Field(r, a);
  strips.Field(r, b);
  EXPECT_LT(MaxNorm(a - b) / MaxNorm(a), 1e-5);
  EXPECT_LT(FieldAngleError(s, 0.5 * kMm), FieldAngleError(MultipoleSeries(Paper()), 0.5 * kMm));
}

TEST(MultipoleSeries, SymmetriesOfAnIdealScale) {
  const MultipoleSeries s(Paper());
  for (double d : {0.13, 0.4, 0.77}) {
    const Eigen::Vector3d a = s.FieldAt({d * kMm, 0, 0.6 * kMm}),
                          b = s.FieldAt({-d * kMm, 0, 0.6 * kMm});
    const Eigen::Vector3d c = s.FieldAt({d * kMm + 2 * kMm, 0, 0.6 * kMm});
    EXPECT_NEAR(a.z(), b.z(), 1e-9 * a.norm());         // Hz even about a pole centre
    EXPECT_NEAR(a.x(), -b.x(), 1e-9 * a.norm());        // Hx odd
    EXPECT_NEAR((a + c).norm(), 0.0, 1e-9 * a.norm());  // one pole further: reversed
  }
}

// Curl and divergence by central differences, relative to |H| / step.
void ExpectCurlAndDivergenceFree(const FieldSource& f, const Eigen::Vector3d& r0) {
  const double h = 1e-6;
  Eigen::Matrix3d J;  // J(i, j) = dH_i / dx_j
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d dr = Eigen::Vector3d::Zero();
    dr(j) = h;
    J.col(j) = (f.FieldAt(r0 + dr) - f.FieldAt(r0 - dr)) / (2 * h);
  }
  const double scale = J.norm();
  ASSERT_GT(scale, 0);
  EXPECT_LT(std::abs(J.trace()) / scale, 1e-6) << "div at " << r0.transpose();
  const Eigen::Vector3d curl(J(2, 1) - J(1, 2), J(0, 2) - J(2, 0), J(1, 0) - J(0, 1));
  EXPECT_LT(curl.norm() / scale, 1e-6) << "curl at " << r0.transpose();
}

TEST(Fields, CurlAndDivergenceFreeAboveTheScale) {
  const auto o = Paper();
  const MultipoleSeries s(o);
  const StripScale strips(o, MakePoleLayout(o, 21));
  const CuboidScale cuboids(o, MakePoleLayout(o, 21), 3 * kMm);
  for (const Eigen::Vector3d& r :
       {Eigen::Vector3d(0.3e-3, 0, 0.4e-3), Eigen::Vector3d(-1.1e-3, 0, 0.9e-3)}) {
    ExpectCurlAndDivergenceFree(s, r);
    ExpectCurlAndDivergenceFree(strips, r);
  }
  for (const Eigen::Vector3d& r :
       {Eigen::Vector3d(0.3e-3, 0.5e-3, 0.4e-3), Eigen::Vector3d(-1.1e-3, 1.4e-3, 0.9e-3)})
    ExpectCurlAndDivergenceFree(cuboids, r);
}

TEST(Cuboid, RectangleAgreesWithNumericalIntegration) {
  const double sigma = 1e5;
  const Eigen::Vector3d r(0.7e-3, -0.2e-3, 0.45e-3);
  const double x1 = -1e-3, x2 = 0.5e-3, y1 = -0.8e-3, y2 = 1.2e-3;
  Eigen::Vector3d num = Eigen::Vector3d::Zero();
  const int n = 1200;
  const double dx = (x2 - x1) / n, dy = (y2 - y1) / n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d d = r - Eigen::Vector3d(x1 + (i + 0.5) * dx, y1 + (j + 0.5) * dy, 0);
      num += d / std::pow(d.norm(), 3);
    }
  }
  num *= sigma * dx * dy / (4 * kPi);
  const Eigen::Vector3d exact = RectangleField(x1, x2, y1, y2, 0, sigma, r);
  EXPECT_LT((exact - num).norm() / exact.norm(), 1e-5)
      << exact.transpose() << " vs " << num.transpose();
}

TEST(Cuboid, WideChainAgreesWithTheTwoDimensionalSeries) {
  const auto o = Paper();
  const MultipoleSeries s(o);
  const CuboidScale wide(o, MakePoleLayout(o, 201), 400 * kMm, 1);
  const Points r = Row(0.5 * kMm, -2 * kMm, 2 * kMm, 17);
  Points a(3, r.cols()), b(3, r.cols());
  s.Field(r, a);
  wide.Field(r, b);
  EXPECT_LT(MaxNorm(a - b) / MaxNorm(a), 0.005);
}

TEST(Cuboid, NarrowScaleEndsAndLateralOffsetWeakenTheField) {
  const auto o = Paper();
  const CuboidScale narrow(o, MakePoleLayout(o, 41), 2 * kMm);
  const double centre = narrow.FieldAt({0, 0, 0.5 * kMm}).norm();
  EXPECT_LT(narrow.FieldAt({0, 0.8 * kMm, 0.5 * kMm}).norm(), centre);
  EXPECT_LT(centre, MultipoleSeries(o).FieldAt({0, 0, 0.5 * kMm}).norm());
  EXPECT_GT(std::abs(narrow.FieldAt({0, 0.8 * kMm, 0.5 * kMm}).y()),
            0.0);  // a field across the scale
  // Past the scale's end the field dies away.
  EXPECT_LT(narrow.FieldAt({60 * kMm, 0, 0.5 * kMm}).norm(), 0.01 * centre);
}

TEST(Imperfections, ShiftsAndScalesAreExact) {
  const auto o = Paper();
  ScaleImperfections shift;
  shift.pitch_profile_m.assign(102, 0.1 * kMm);
  const StripScale ideal(o, MakePoleLayout(o, 101)), shifted(o, MakePoleLayout(o, 101, shift));
  const Eigen::Vector3d a = ideal.FieldAt({0.3 * kMm, 0, 0.5 * kMm}),
                        b = shifted.FieldAt({0.4 * kMm, 0, 0.5 * kMm});
  EXPECT_NEAR((a - b).norm(), 0.0, 1e-9 * a.norm());
  ScaleImperfections rnd;
  rnd.pitch_sigma_m = 10e-6;
  rnd.magnetization_sigma = 0.02;
  rnd.seed = 7;
  const auto l1 = MakePoleLayout(o, 101, rnd), l2 = MakePoleLayout(o, 101, rnd);
  EXPECT_EQ(l1.boundaries_m, l2.boundaries_m);
  rnd.seed = 8;
  EXPECT_NE(MakePoleLayout(o, 101, rnd).boundaries_m, l1.boundaries_m);
  // Pitch errors make the field angle deviate from the ideal scale's.
  EXPECT_GT(FieldAngleError(StripScale(o, l1), 0.5 * kMm), FieldAngleError(ideal, 0.5 * kMm));
}

TEST(ReadHead, ElementPositionsFollowPoseTiltAndRunout) {
  ReadHeadOptions o;
  o.distance_m = 0.5 * kMm;
  o.lateral_offset_m = 0.1 * kMm;
  o.yaw_rad = 0.1;
  o.pitch_tilt_rad = 0.02;
  o.runout_amplitude_m = 0.05 * kMm;
  o.runout_period_m = 10 * kMm;
  o.element_offsets_m = Points(3, 2);
  o.element_offsets_m << 0.25 * kMm, -0.25 * kMm, 0, 0, 0, 0;
  const ReadHead head(o);
  const Points p = head.ElementPoints(2.5 * kMm);  // runout at its peak
  EXPECT_NEAR(p(0, 0), 2.5 * kMm + 0.25 * kMm * std::cos(0.1), 1e-15);
  EXPECT_NEAR(p(1, 0), 0.1 * kMm + 0.25 * kMm * std::sin(0.1), 1e-15);
  EXPECT_NEAR(p(2, 0), 0.55 * kMm + 0.25 * kMm * std::tan(0.02), 1e-15);
  EXPECT_NEAR(p(2, 1), 0.55 * kMm - 0.25 * kMm * std::tan(0.02), 1e-15);
}

TEST(Validation, BadOptionsAreRejectedWithAMessage) {
  auto bad = [](auto mutate) {
    MultipoleScaleOptions o;
    mutate(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why));
    return why;
  };
  EXPECT_NE(bad([](auto& o) { o.pole_length_m = 0; }).find("pole_length_m"), std::string::npos);
  EXPECT_NE(bad([](auto& o) { o.thickness_m = -1; }).find("thickness_m"), std::string::npos);
  EXPECT_NE(bad([](auto& o) { o.remanence_T = NAN; }).find("remanence_T"), std::string::npos);
  EXPECT_THROW(MultipoleSeries(MultipoleScaleOptions{.pole_length_m = -2e-3}),
               std::invalid_argument);
  ReadHeadOptions h;
  h.distance_m = -0.1e-3;
  EXPECT_THROW(ReadHead{h}, std::invalid_argument);
  h.distance_m = 0.5e-3;
  h.element_offsets_m = Points::Constant(3, 1, 0.05);
  EXPECT_THROW(ReadHead{h}, std::invalid_argument);
  const MultipoleSeries s(Paper());
  EXPECT_THROW(s.FieldAt({0, 0, -1e-4}), std::invalid_argument);
}

}  // namespace
}  // namespace xmr::scale
