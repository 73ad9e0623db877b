// The streaming encoder: a state stepped sample by sample over a trajectory gives Simulate's
// bits, and datasets do not depend on the thread count or the SIMD kernel level.
#include "xmrsim/sim/encoder.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include "tests/support/hard_fraction_film.h"
#include "tests/support/measured.h"
#include "xmrsim/common/constants.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sensor/decoder.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"
#include "xmrsim/sim/pipeline.h"

namespace xmr::sim {
namespace {

// amr_default's scale and motion on the hard-fraction film of grains, with fewer hard grains
// (300: partial SIMD lanes and grain blocks) and a shorter run.
Scenario Small(const std::string& extra = "") {
  return io::ParseScenario("name: small\n" + testing::HardFractionFilm({{"hard_grains", "300"}}) +
                               "motion:\n  validation:\n    moves: 6\n" + extra,
                           "small.yaml");
}

void ExpectSameBits(const SegmentData& a, const SegmentData& b, const char* what) {
  ASSERT_EQ(a.y_deg.size(), b.y_deg.size()) << what;
  for (size_t k = 0; k < a.y_deg.size(); ++k) {
    ASSERT_EQ(a.y_deg[k], b.y_deg[k]) << what << ": y, sample " << k;
    ASSERT_EQ(a.x_deg[k], b.x_deg[k]) << what << ": x, sample " << k;
    ASSERT_EQ(a.time_s[k], b.time_s[k]) << what << ": time, sample " << k;
    ASSERT_EQ(a.position_m[k], b.position_m[k]) << what << ": position, sample " << k;
    ASSERT_EQ(a.signals_V[k], b.signals_V[k]) << what << ": signals, sample " << k;
    ASSERT_EQ(a.field[k], b.field[k]) << what << ": field, sample " << k;
    ASSERT_EQ(a.magnetization_deg[k], b.magnetization_deg[k]) << what << ": m, sample " << k;
    ASSERT_EQ(a.amplitude_ratio[k], b.amplitude_ratio[k]) << what << ": amplitude, sample " << k;
    ASSERT_EQ(a.film_saturation[k], b.film_saturation[k]) << what << ": saturation, " << k;
  }
}

// Drives a state by hand over the scenario's motion, as a user with their own trajectory would.
Simulation StepByHand(const Scenario& s, bool by_position) {
  const EncoderModel model(s);
  const MotionSamples m = MotionOf(s);
  EncoderState state(model, m.x_el_deg[0], m.time_s[0]);
  Simulation out;
  out.scenario = s;
  std::vector<EncoderSample> cal;
  for (size_t k = 0; k < m.x_el_deg.size(); ++k) {
    const EncoderSample e = by_position ? state.Step(model.PositionOf(m.x_el_deg[k]), m.time_s[k])
                                        : state.StepElectrical(m.x_el_deg[k], m.time_s[k]);
    if (k < m.calibration) {
      cal.push_back(e);
      if (k + 1 == m.calibration) {  // the decoder's correction from the sweep's readings
        std::vector<double> a, b;
        for (const auto& c : cal) a.push_back(c.signals_V.x()), b.push_back(c.signals_V.y());
        state.SetCorrection(sensor::FitEllipse(a, b));
        for (const auto& c : cal) {
          SegmentData& d = out.calibration;
          d.time_s.push_back(c.time_s);
          d.position_m.push_back(c.position);
          d.x_deg.push_back(std::fmod(std::fmod(c.x_el_deg, 360.0) + 360.0, 360.0));
          d.y_deg.push_back(state.Decode(c.signals_V));
          d.field.push_back(c.field);
          d.magnetization_deg.push_back(c.magnetization_deg[0]);
          d.amplitude_ratio.push_back(state.AmplitudeRatio(c.signals_V));
          d.film_saturation.push_back(c.film_saturation);
          d.signals_V.push_back(c.signals_V);
        }
      }
      continue;
    }
    SegmentData& d = out.validation;
    d.time_s.push_back(e.time_s);
    d.position_m.push_back(e.position);
    d.x_deg.push_back(std::fmod(std::fmod(e.x_el_deg, 360.0) + 360.0, 360.0));
    d.y_deg.push_back(e.y_deg);
    d.field.push_back(e.field);
    d.magnetization_deg.push_back(e.magnetization_deg[0]);
    d.amplitude_ratio.push_back(e.amplitude_ratio);
    d.film_saturation.push_back(e.film_saturation);
    d.signals_V.push_back(e.signals_V);
  }
  return out;
}

TEST(Encoder, StepOverATrajectoryMatchesSimulateBitForBit) {
  const Scenario s = Small();
  const Simulation sim = Simulate(s);
  ASSERT_GT(sim.validation.y_deg.size(), 1000u);
  const Simulation hand = StepByHand(s, false);
  ExpectSameBits(sim.calibration, hand.calibration, "calibration");
  ExpectSameBits(sim.validation, hand.validation, "validation");
}

TEST(Encoder, StepByPositionFollowsTheSameTrajectory) {
  const Scenario s = Small();
  const Simulation sim = Simulate(s);
  const Simulation hand = StepByHand(s, true);  // position -> electrical angle rounds
  ASSERT_EQ(sim.validation.y_deg.size(), hand.validation.y_deg.size());
  double worst = 0;
  for (size_t k = 0; k < sim.validation.y_deg.size(); ++k)
    worst = std::max(
        worst, std::abs(std::remainder(sim.validation.y_deg[k] - hand.validation.y_deg[k], 360.0)));
  EXPECT_LT(worst, 0.01);  // an ADC step at most (16 bits over the range)
  const EncoderModel model(s);
  for (double x : {-400.0, 0.0, 123.456, 1e4})
    EXPECT_NEAR(model.ElectricalOf(model.PositionOf(x)), x, 1e-9 * std::max(1.0, std::abs(x)));
}

TEST(Encoder, DatasetsAreTheSameForAnyThreadCountAndKernelLevel) {
  const Scenario s = Small();
  const Simulation ref = Simulate(s);
  for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    for (int threads : {1, 2, 3}) {
      SimulateOptions o;
      o.encoder.threads = threads;
      o.encoder.kernels = level;
      o.chunk = 1000;  // chunks that do not divide the run
      const Simulation sim = Simulate(s, o);
      const std::string what =
          std::string(ToString(level)) + ", " + std::to_string(threads) + " threads";
      ExpectSameBits(ref.calibration, sim.calibration, what.c_str());
      ExpectSameBits(ref.validation, sim.validation, what.c_str());
    }
  }
}

TEST(Encoder, FastSolverGivesTheReferenceSolversDataset) {
  const Scenario s = Small();
  SimulateOptions o;
  o.encoder.reference_solver = true;
  const Simulation ref = Simulate(s, o), fast = Simulate(s);
  double worst_y = 0, worst_m = 0;
  for (size_t k = 0; k < ref.validation.y_deg.size(); ++k) {
    worst_y = std::max(worst_y, std::abs(ref.validation.y_deg[k] - fast.validation.y_deg[k]));
    worst_m = std::max(worst_m, std::abs(ref.validation.magnetization_deg[k] -
                                         fast.validation.magnetization_deg[k]));
  }
  std::printf("[ measured ] fast vs reference solver: y %.3g deg, magnetization %.3g deg\n",
              worst_y, worst_m);
  EXPECT_LT(worst_m, 1e-9);
  EXPECT_LT(worst_y, 1e-9);
}

TEST(Encoder, LlgStatesStreamAsWell) {
  const Scenario s = io::ParseScenario(
      testing::HardFractionFilm(
          {{"grains", "4"}, {"hard_grains", "8"}, {"damping", "0.5"}, {"solver", "llg"}}) +
          "motion:\n  "
          "speed_mm_per_s: 100\n  calibration:\n    span_periods: 1\n    step_deg: 6\n  "
          "validation:\n    span_periods: 1\n    step_deg: 6\n    moves: 2\n    min_move_deg: 30\n",
      "llg.yaml");
  const Simulation sim = Simulate(s);
  const Simulation hand = StepByHand(s, false);
  ExpectSameBits(sim.validation, hand.validation, "llg validation");
}

// bridge.layout: position through a scale: channel B a quarter of the electrical period
// behind channel A (0.5 mm on the 2 mm poles for AMR, 1 mm for TMR), so the films sit at two
// places (a film of grains is one film per place). The decoded angle follows the scale as with
// the angle sensor's layout: on the built-in film with 128 hard grains HME differs by 5% (AMR:
// 0.643 against 0.678 deg; TMR: 0.571 against 0.576), and the decoded angle stays within 1.5 deg
// of the reference. A field without a position (rotating source) is refused, naming the key.
TEST(Encoder, PositionLayoutReadsTheScaleAQuarterPeriodApart) {
  for (const char* sensor : {"amr", "tmr"}) {
    auto run = [&](const char* layout) {
      Scenario s = io::ParseScenario(
          std::string("sensor: ") + sensor + "\n" +
              testing::HardFractionFilm({{"hard_grains", "128"}}) + "bridge:\n  layout: " + layout +
              "\n" + (std::string(sensor) == "tmr" ? "electronics:\n  gain: 1\n" : ""),
          "layout.yaml");
      return Simulate(s);
    };
    const Simulation a = run("orientation"), b = run("position");
    ASSERT_EQ(a.validation.films, 1) << sensor;  // a film of grains: one per place
    ASSERT_EQ(b.validation.films, 2) << sensor;
    const double ha = HmeBefore(a).hme, hb = HmeBefore(b).hme;
    double worst = 0;
    for (size_t k = 0; k < b.validation.x_deg.size(); ++k)
      worst = std::max(worst, std::abs(compensator::WrapSymmetric(
                                  b.validation.y_deg[k] - b.validation.x_deg[k], 360.0)));
    std::printf(
        "[ measured ] %s: HME %.4f deg (orientation) against %.4f (position); largest "
        "error with the position layout %.3f deg\n",
        sensor, ha, hb, worst);
    EXPECT_NEAR(hb, ha, 0.15 * ha) << sensor;
    EXPECT_LT(worst, 5.0) << sensor;
  }
  try {
    io::ParseScenario("field_source: rotating\nbridge:\n  layout: position\n", "rot.yaml");
    ADD_FAILURE() << "a rotating source with the position layout was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bridge.layout"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("field_source: scale"), std::string::npos) << e.what();
  }
}

TEST(Encoder, EveryFilmHasItsMagnetization) {
  // TMR with interlayer coupling: the four reference directions bias four films.
  Scenario s = io::ParseScenario(
      "sensor: tmr\nbridge:\n  free_layer_coupling_mT: 1\nfilm:\n  hard_grains: 32\n"
      "electronics:\n  gain: 1\n",
      "tmr.yaml");
  const EncoderModel model(s);
  ASSERT_EQ(model.films(), 4);
  EXPECT_NE(model.FilmDescription(1).find("elements 1,2"), std::string::npos)
      << model.FilmDescription(1);
  const Simulation sim = Simulate(s);
  ASSERT_EQ(sim.validation.films, 4);
  ASSERT_EQ(sim.validation.magnetization_deg.size(), 4 * sim.validation.y_deg.size());
  // The films are biased differently, so their angles differ (by about the coupling over the
  // field, a fraction of a degree), and each stays near the field.
  double spread = 0;
  for (size_t k = 0; k < sim.validation.y_deg.size(); ++k) {
    const double* m = &sim.validation.magnetization_deg[4 * k];
    spread = std::max(spread, std::abs(std::remainder(m[0] - m[1], 360.0)));
  }
  EXPECT_GT(spread, 0.01);
  EXPECT_LT(spread, 20.0);
}

// The Jiles-Atherton 1986 benchmark material (the defaults of film.jiles_atherton) through a
// scenario: the linear field source sweeps +-6000 A/m in 5 A/m steps after the film's virgin
// curve from 0 to +6000 A/m; the loop's coercivity and remanence are the published ones.
struct Loop {
  double hc, mr;  // coercivity [A/m], remanence [A/m] of the descending branch
};
Loop JilesAthertonLoop(const std::string& extra_ja_keys, double ms = 1.6e6) {
  const Scenario s = io::ParseScenario(
      "field_source: linear\nlinear:\n  amplitude_mT: 7.539822368615503\n"
      "film:\n  ensemble: grains\n  ends: ignored\n  easy_axis_frame: strip\n  width_um: 1000\n"
      "  length_um: 2000\n  model: jiles_atherton\n  jiles_atherton:\n    ms_kA_per_m: 1600\n"
      "    a_A_per_m: 1100\n    k_A_per_m: 400\n    c: 0.2\n    alpha: 0.0016\n" +
          extra_ja_keys +
          "motion:\n  calibration:\n    span_periods: 1\n    step_deg: 0.15\n  validation:\n"
          "    span_periods: 1\n    step_deg: 6\n    moves: 2\n    min_move_deg: 30\n"
          "electronics:\n  ellipse_correction: false\n",  // a field along one axis: no ellipse
      "ja.yaml");
  const Simulation sim = Simulate(s);
  const SegmentData& c = sim.calibration;
  EXPECT_GT(c.x_deg.size(), 4000u);
  EXPECT_NEAR(c.field.front().x(), 6000.0, 1e-4);
  Loop l{NAN, NAN};
  auto m_along = [&](size_t k) {  // M along the field axis [A/m]
    return c.film_saturation[k] * ms *
           (std::cos(c.magnetization_deg[k] * 3.141592653589793 / 180.0) > 0 ? 1.0 : -1.0);
  };
  for (size_t k = 1; k < c.x_deg.size(); ++k) {
    const double h0 = c.field[k - 1].x(), h1 = c.field[k].x(), m0 = m_along(k - 1), m1 = m_along(k);
    if (!(h1 < h0)) continue;  // the descending branch
    if (h0 > 0 && h1 <= 0) l.mr = m0 + (m1 - m0) * (0 - h0) / (h1 - h0);
    if (m0 > 0 && m1 <= 0) l.hc = -(h0 + (h1 - h0) * m0 / (m0 - m1));
  }
  return l;
}

// The Jiles-Atherton 1986 benchmark material (the defaults of film.jiles_atherton) through a
// scenario: the linear field source sweeps +-6000 A/m in 5 A/m steps after the film's virgin
// curve from 0 to +6000 A/m; the loop's coercivity and remanence are the published ones.
TEST(Encoder, JilesAthertonBenchmarkLoopThroughAScenario) {
  const Loop l = JilesAthertonLoop("");
  std::printf("[ measured ] JA through a scenario: Hc = %.2f A/m, Mr = %.5g A/m\n", l.hc, l.mr);
  EXPECT_NEAR(l.hc, 407.3, 0.01 * 407.3);
  EXPECT_NEAR(l.mr, 5.875e5, 0.01 * 5.875e5);
}

// Its uniaxial anisotropy through a scenario: Ku = 2211 J/m^3 (kappa = Ku / (mu0 Ms a) = 1). A
// loop along the easy axis is squarer (the anhysteretic is steeper: the moments sit near +-u),
// across it flatter, than the isotropic benchmark's; Ku = 0 is the benchmark bit for bit.
TEST(Encoder, JilesAthertonAnisotropyThroughAScenario) {
  const Loop iso = JilesAthertonLoop("");
  const Loop zero = JilesAthertonLoop("    ku_J_per_m3: 0\n    easy_axis_deg: 90\n");
  EXPECT_EQ(zero.mr, iso.mr);
  EXPECT_EQ(zero.hc, iso.hc);
  const Loop easy = JilesAthertonLoop("    ku_J_per_m3: 2211\n    easy_axis_deg: 0\n");
  const Loop hard = JilesAthertonLoop("    ku_J_per_m3: 2211\n    easy_axis_deg: 90\n");
  std::printf(
      "[ measured ] JA Mr: isotropic %.4g, easy axis %.4g, hard axis %.4g A/m; Hc %.1f / "
      "%.1f / %.1f A/m\n",
      iso.mr, easy.mr, hard.mr, iso.hc, easy.hc, hard.hc);
  EXPECT_GT(easy.mr, 1.3 * iso.mr);
  EXPECT_LT(hard.mr, 0.85 * iso.mr);
  // (At kappa = 2 the steeper anhysteretic drives |M_an - M| beyond k / alpha after a reversal,
  // where the 1986 equation has no solution; CVODE then reports the right-hand side's failure.)
}

// A Jiles-Atherton film on the scale, end to end: bridges, decoding, calibration, compensation.
TEST(Encoder, JilesAthertonFilmRunsEndToEnd) {
  Scenario s = Small("");
  s.film_model = FilmModel::kJilesAtherton;
  Simulation sim = Simulate(s);
  const RunReport r = CalibrateAndCompensate(&sim);
  std::printf("[ measured ] JA film on amr_default's scale: HME %.4f -> %.4f deg (%s)\n",
              r.before.hme, r.after.hme, r.status.c_str());
  EXPECT_GT(r.before.hme, 0.0);
  EXPECT_LE(r.after.hme, r.before.hme * 1.0001);  // the guard: never worse
}

// Precession through a scenario: the step field source switches on a field along x on a film
// magnetized at 30 deg; the in-plane magnetization angle rings down at the precession frequency.
double RingdownFrequency(const Simulation& sim) {
  const SegmentData& v = sim.validation;
  std::vector<double> crossings;
  for (size_t k = 1; k < v.time_s.size(); ++k) {
    const double a = v.magnetization_deg[k - 1], b = v.magnetization_deg[k];
    if ((a > 0) != (b > 0))
      crossings.push_back(v.time_s[k - 1] + (v.time_s[k] - v.time_s[k - 1]) * a / (a - b));
  }
  if (crossings.size() < 4) return NAN;
  return (crossings.size() - 1) / (2.0 * (crossings.back() - crossings.front()));
}

TEST(Encoder, StepSourceRingsDownAtTheLarmorAndKittelFrequencies) {
  // Kittel's frequency is the small-amplitude limit: the thin film starts 2 deg off the field.
  auto common = [](int angle_deg) {
    return "field_source: step\nstep:\n  field_mT: 10\n  initial_angle_deg: " +
           std::to_string(angle_deg) +
           "\n  duration_ns: 50\n  samples: 2000\nelectronics:\n  ellipse_correction: false\n";
  };
  // A cube (N = 1/3 each: the demagnetizing field is along m) of one grain without anisotropy.
  const Scenario cube = io::ParseScenario(
      common(30) +
          "film:\n  ensemble: grains\n  ends: ignored\n  solver: llg\n  grains: 1\n"
          "  hard_fraction: 0\n  hk_median_mT: 0\n  easy_axis_frame: strip\n"
          "  length_um: 1\n  width_um: 1\n  thickness_nm: 1000\n",
      "cube.yaml");
  const double h = 10e-3 / 1.25663706212e-6, alpha = cube.film.damping;
  const double larmor = 2.211e5 * h / (2 * 3.141592653589793 * (1 + alpha * alpha));
  const double f_cube = RingdownFrequency(Simulate(cube));
  // A thin square film: Kittel's f = gamma/(2 pi) sqrt((H + (Ny - Nx) Ms)(H + (Nz - Nx) Ms)).
  const Scenario film = io::ParseScenario(
      common(2) +
          "film:\n  ensemble: grains\n  ends: ignored\n  solver: llg\n  grains: 1\n"
          "  hard_fraction: 0\n  hk_median_mT: 0\n  easy_axis_frame: strip\n"
          "  length_um: 1000\n  width_um: 1000\n  thickness_nm: 30\n  damping: 0.001\n",
      "film.yaml");
  const sensor::SwFilm f1(film.film);
  const Eigen::Vector3d n = f1.demag_factors();
  const double ms = film.film.ms_A_per_m;
  const double af = film.film.damping;  // light: the film rings for alpha gamma Ms/2 ~ 90 ns
  const double kittel = 2.211e5 / (2 * 3.141592653589793 * (1 + af * af)) *
                        std::sqrt((h + (n.y() - n.x()) * ms) * (h + (n.z() - n.x()) * ms));
  const double f_film = RingdownFrequency(Simulate(film));
  std::printf("[ measured ] ringdown %.2f MHz (Larmor %.2f), thin film %.4f GHz (Kittel %.4f)\n",
              f_cube / 1e6, larmor / 1e6, f_film / 1e9, kittel / 1e9);
  EXPECT_NEAR(f_cube, larmor, 2e-3 * larmor);
  EXPECT_NEAR(f_film, kittel, 5e-3 * kittel);
  Scenario run = cube;
  Simulation sim = Simulate(run);
  EXPECT_THROW(CalibrateAndCompensate(&sim), std::invalid_argument);  // nothing to calibrate
}

// The edge-domain film on 20 um x 30 nm x 100 um permalloy strips (amr_default's scale), at a
// distance, with its outline and node counts; each run once per process (both tests below use
// the ends-ignored film at 64 nodes).
const RunReport& EdgeRun(double d_mm, const std::string& ends, int edge_nodes, int end_nodes) {
  static std::map<std::tuple<double, std::string, int, int>, RunReport> cache;
  const auto key = std::make_tuple(d_mm, ends, edge_nodes, end_nodes);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  Scenario s = io::ParseScenario(
      "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  width_um: 20\n"
      "  thickness_nm: 30\n  length_um: 100\n  easy_axis_frame: strip\n  hk_nodes: 3\n"
      "  axis_nodes: 3\ncompensator:\n  domains: 4\n",
      "edge.yaml");
  s.film.edge_nodes = edge_nodes;
  s.film.end_nodes = end_nodes;
  SetScenarioKey(&s, "film.ends", ends, "test");
  SetScenarioValue(&s, "scale.distance_mm", d_mm);
  SimulateOptions o;
  o.encoder.threads = 2;  // the same bits as one thread
  Simulation sim = Simulate(s, o);
  return cache[key] = CalibrateAndCompensate(&sim);
}

// The edge-domain film (20 um x 30 nm permalloy strips on amr_default's scale): its quadrature
// spends the edge nodes on the hysteretic window of the fields met, so doubling them moves HME
// by under 3% and the gain by under 3 points; and HME rises with the distance.
TEST(Encoder, EdgeDomainFilmConvergesAndItsHysteresisGrowsWithDistance) {
  auto at = [](double d_mm, int nodes) { return EdgeRun(d_mm, "ignored", nodes, 16); };
  double last = 0;
  for (double d : {0.3, 1.3, 2.4}) {
    const RunReport &a = at(d, 64), &b = at(d, 128);
    std::printf("[ measured ] %.1f mm: HME %.4f / %.4f deg, gain %.1f / %.1f %% (64 / 128 nodes)\n",
                d, a.before.hme, b.before.hme, 100 * a.gain, 100 * b.gain);
    EXPECT_NEAR(a.before.hme, b.before.hme, 0.03 * b.before.hme) << d << " mm";
    EXPECT_NEAR(a.gain, b.gain, 0.03) << d << " mm";
    EXPECT_GT(a.before.hme, last) << d << " mm";
    last = a.before.hme;
  }
}

// An induced easy axis in the chip frame (film.easy_axis_frame: chip) against one along each
// strip, on strips whose own shape anisotropy is negligible (1000 um x 1 nm: interior shape
// field 0.5 A/m against H_K 400 A/m). In a field H >> H_K a uniaxial cell lags by
// theta - phi = -(H_K / 2H) sin 2(phi - psi) to first order. With one chip axis psi = 0, every
// strip's magnetization is the same, and the AMR readings (2 theta) carry the error
// -(H_K / H) sin(x) at the electrical field angle x: the first harmonic of the decoded angle.
// With each strip's axis along its own length (0, 45, 90, 135 deg), the lags of the strips at
// 0 and 90 deg (and at 45 and 135) are opposite, and each bridge's first-order phase error
// cancels. This is why AMR angle sensors show a second-harmonic error of the mechanical angle
// from their induced anisotropy (Guo, Deng and Wang, Sens. Actuators A 263 (2017) 159).
TEST(Encoder, ChipFrameEasyAxisShowsAsTheFirstHarmonicOfTheDecodedAngle) {
  auto first_harmonic = [](const char* frame) {
    Scenario s = io::ParseScenario(
        std::string("field_source: rotating\nrotating:\n  field_mT: 10\n"
                    "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  ends: ignored\n"
                    "  width_um: 1000\n  thickness_nm: 1\n  hk_nodes: 1\n  axis_nodes: 1\n"
                    "  easy_axis_sigma_deg: 0\n  easy_axis_frame: ") +
            frame + "\nelectronics:\n  noise_nV_per_sqrtHz: 0\n",
        "frame.yaml");
    const Simulation r = Simulate(s);
    // Least squares of y - x = a sin x + b cos x + c over the validation run.
    Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < r.validation.x_deg.size(); ++k) {
      const double x = r.validation.x_deg[k] * kDegToRad;
      const double e =
          compensator::WrapSymmetric(r.validation.y_deg[k] - r.validation.x_deg[k], 360.0) *
          kDegToRad;
      const Eigen::Vector3d row(std::sin(x), std::cos(x), 1.0);
      n += row * row.transpose();
      v += row * e;
    }
    const Eigen::Vector3d ab = n.ldlt().solve(v);
    return std::make_pair(ab[0], ab[1]);
  };
  const double expected = -sensor::FilmOptions{}.hk_median_A_per_m / (10 * kAPerMPerMilliTesla);
  const auto [a_chip, b_chip] = first_harmonic("chip");
  const auto [a_strip, b_strip] = first_harmonic("strip");
  std::printf(
      "[ measured ] first harmonic of the decoded error: chip frame %.5f sin + %.5f cos, strip "
      "frame %.5f sin + %.5f cos [rad]; -H_K / H = %.5f\n",
      a_chip, b_chip, a_strip, b_strip, expected);
  EXPECT_NEAR(a_chip, expected, 0.03 * std::abs(expected));
  EXPECT_LT(std::abs(b_chip), 0.03 * std::abs(expected));
  EXPECT_LT(std::hypot(a_strip, b_strip), 0.03 * std::abs(expected));
}

// The same readout through a scenario. Barber poles (bridge.barber_poles) read the cells held
// along a strip at first order (Bridges.BarberPolesReadACellAlongItsStripAtFirstOrder): on an
// edge-domain strip, whose edge cells are pinned along it and wobble as the field turns, they
// multiply the hysteresis; on a film of grains without edges (the built-in 2 mm x 1 mm element,
// with its hard fraction) they change nothing, since no cell there is held along the strip.
// Measured on amr_edge_strip: 0.459 against 0.070 deg at 1.0 mm (docs/film.md).
TEST(Encoder, BarberPolesRevealTheStripsPinnedEdgeCells) {
  auto hme = [](const std::string& film, bool barber) {
    Scenario s =
        io::ParseScenario("field_source: rotating\nrotating:\n  field_mT: 20\nfilm:\n" + film +
                              "bridge:\n  barber_poles: " + (barber ? "true" : "false") +
                              "\nelectronics:\n  noise_nV_per_sqrtHz: 0\n  adc_bits: 32\n",
                          "barber.yaml");
    return HmeBefore(Simulate(s)).hme;
  };
  const char* strip =
      "  ensemble: edge_quadrature\n  hard_fraction: 0\n  edge_nodes: 32\n  hk_nodes: 1\n"
      "  axis_nodes: 1\n  width_um: 20\n  thickness_nm: 30\n  length_um: 100\n  ends: ignored\n"
      "  easy_axis_frame: strip\n";
  const std::string grains = testing::HardFractionFilm({{"hard_grains", "256"}}).substr(6);
  const double strip_plain = hme(strip, false), strip_barber = hme(strip, true);
  const double grains_plain = hme(grains, false), grains_barber = hme(grains, true);
  std::printf(
      "[ measured ] HME at 20 mT: strip %.5f deg, with barber poles %.5f; film of grains %.6f / "
      "%.6f deg\n",
      strip_plain, strip_barber, grains_plain, grains_barber);
  EXPECT_GT(strip_barber, 3 * strip_plain);
  EXPECT_GT(grains_plain, 0.01);  // the hard fraction's hysteresis, read alike
  EXPECT_NEAR(grains_barber, grains_plain, 0.01 * grains_plain);
}

// Rounded strip ends (a stadium outline): the cells nearest the end arcs take the arc's
// tangent as their easy axis, so their switching spreads over every field angle instead of the
// four angles of the straight edges, and the paper's model, whose lag does not depend on the
// position within the period, fits it. Measured on the same 20 um x 30 nm x 100 um strips:
// gain 34% (1.3 mm) and 49% (2.4 mm) with the ends ignored, 65% and 63% rounded (HME 0.104 and
// 0.916 deg against 0.054 and 0.538). The arc's 16 tangent nodes (each with one H_K stratum in
// turn, staggered from one distance node to the next) against 32: HME within 0.3%, the gain
// within 2.6 points. Over 12-48 tangents the 2.4 mm gain scatters over 63.3-65.9%, so the
// rounded ends' margin over the ignored ones is asserted at 12 points (measured 14-17).
TEST(Encoder, RoundedStripEndsSpreadTheEdgeHysteresisOverThePeriod) {
  auto at = [](double d_mm, const char* ends, int end_nodes) {
    return EdgeRun(d_mm, ends, 64, end_nodes);
  };
  double last = 0;
  for (double d : {1.3, 2.4}) {
    const RunReport &a = at(d, "rounded", 16), &b = at(d, "rounded", 32), &c = at(d, "ignored", 16);
    std::printf(
        "[ measured ] %.1f mm: rounded HME %.4f / %.4f deg, gain %.1f / %.1f %% (16 / 32 "
        "tangents); ends ignored: HME %.4f deg, gain %.1f %%\n",
        d, a.before.hme, b.before.hme, 100 * a.gain, 100 * b.gain, c.before.hme, 100 * c.gain);
    EXPECT_NEAR(a.before.hme, b.before.hme, 0.03 * b.before.hme) << d << " mm";
    EXPECT_NEAR(a.gain, b.gain, 0.03) << d << " mm";
    EXPECT_GE(a.gain, 0.6) << d << " mm";
    EXPECT_GE(a.gain, c.gain + 0.12) << d << " mm";
    EXPECT_GT(a.before.hme, c.before.hme) << d << " mm";  // the ends add hysteretic cells
    EXPECT_GT(a.before.hme, last) << d << " mm";
    last = a.before.hme;
  }
}

// The same rounded strips side by side in a meander, 2 um apart (film.array_gap_um, a tenth of
// their width, Pant's smallest ratio): the neighbours' facing edges carry the opposite charge, so
// the strips' mean shape field drops to 72% (the bulk saturates at a weaker field) and the edge
// field falls faster beyond the gap. At 2.4 mm the films then keep more of their vector length
// (measured 0.78 against 0.63 isolated), hysteresis (0.59 against 0.92 deg) sets in at a larger
// distance, and the plain model gains 72% against 63%.
TEST(Encoder, NeighbouringStripsOfAMeanderLowerTheShapeFieldAndDelayTheHysteresis) {
  std::map<double, RunReport> r;
  for (double gap : {0.0, 2.0}) {
    Scenario s = io::ParseScenario(
        "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  ends: rounded\n"
        "  width_um: 20\n  thickness_nm: 30\n  length_um: 100\n  easy_axis_frame: strip\n"
        "  hk_nodes: 3\n  axis_nodes: 3\n  array_gap_um: " +
            std::to_string(gap) + "\nscale:\n  distance_mm: 2.4\ncompensator:\n  domains: 4\n",
        "meander.yaml");
    ASSERT_EQ(s.film.array_gap_m, gap * 1e-6);
    SimulateOptions o;
    o.encoder.threads = 2;
    Simulation sim = Simulate(s, o);
    r[gap] = CalibrateAndCompensate(&sim);
    std::printf("[ measured ] gap %.0f um: HME %.4f deg, gain %.1f %%, lowest vector length %.3f\n",
                gap, r[gap].before.hme, 100 * r[gap].gain, r[gap].min_amplitude_ratio);
  }
  EXPECT_GT(r[2.0].min_amplitude_ratio, r[0.0].min_amplitude_ratio + 0.1);
  EXPECT_LT(r[2.0].before.hme, 0.8 * r[0.0].before.hme);
  EXPECT_GE(r[2.0].gain, 0.6);
  EXPECT_EQ(r[2.0].status, "ok");
}

// The guard on held-out motion: a 50 um x 20 nm edge-domain strip at 0.2 mm has hysteresis at
// the noise floor (0.011 deg) that varies over the period (suitability spread 86%). Its model
// gains 26% on its own sweep, so the sweep's guard (15%) passes it, but it made the validation
// run worse (-18%). The first half of the validation run, held out, now vetoes it: the identity
// is handed out, the verdict says why, and before/after are rated on the second half.
TEST(Pipeline, HeldOutMotionVetoesAModelThatItsOwnSweepWouldPass) {
  Scenario s = io::ParseScenario(
      "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  width_um: 50\n"
      "  thickness_nm: 20\n  length_um: 100\n  ends: ignored\n  easy_axis_frame: strip\n"
      "  hk_nodes: 3\n  axis_nodes: 3\nscale:\n  distance_mm: 0.2\n"
      "compensator:\n  domains: 4\n",
      "edge_w50.yaml");
  SimulateOptions o;
  o.encoder.threads = 2;
  Simulation sim = Simulate(s, o);
  const RunReport r = CalibrateAndCompensate(&sim);
  std::printf("[ measured ] self-check %.1f %%, held-out HME %.5f -> %.5f deg, status %s\n",
              100 * r.calibration.self_check.gain, r.verification_hme_before,
              r.verification_hme_after, r.status.c_str());
  xmr::testing::Measured("hme_before_deg", r.before.hme);
  xmr::testing::Measured("suitability_spread", r.suitability.relative_spread);
  xmr::testing::Measured("self_check_gain", r.calibration.self_check.gain);
  xmr::testing::Measured("held_out_gain", 1 - r.verification_hme_after / r.verification_hme_before);
  EXPECT_GE(r.calibration.self_check.gain, 0.15);  // the sweep alone would hand it out
  ASSERT_TRUE(r.verified);
  EXPECT_GT(r.verification_hme_after, r.verification_hme_before);
  EXPECT_EQ(r.status, "not_compensated");
  EXPECT_FALSE(r.calibration.compensable);
  EXPECT_NE(r.calibration.verdict.find("held-out motion"), std::string::npos)
      << r.calibration.verdict;
  double fitted = 0;
  for (double w : r.calibration.fitted_w) fitted += std::abs(w);
  EXPECT_GT(fitted, 0.0);  // the refused weights are kept for the report
  for (double w : r.final_params.w) EXPECT_EQ(w, 0.0);
  EXPECT_EQ(r.gain, 0.0);
  EXPECT_EQ(r.after.hme, r.before.hme);
  // Rated on the second half of the validation run.
  const size_t half = sim.validation.x_deg.size() / 2;
  const compensator::HmeResult second = compensator::ComputeHme(
      std::vector<double>(sim.validation.x_deg.begin() + half, sim.validation.x_deg.end()),
      std::vector<double>(sim.validation.y_deg.begin() + half, sim.validation.y_deg.end()), {});
  EXPECT_DOUBLE_EQ(r.before.hme, second.hme);

  // A model that helps passes the veto and is rated on the whole validation run, as before.
  Simulation good = Simulate(Small());
  const RunReport k = CalibrateAndCompensate(&good);
  ASSERT_TRUE(k.verified);
  EXPECT_LT(k.verification_hme_after, 0.5 * k.verification_hme_before);
  EXPECT_EQ(k.status, "ok");
  EXPECT_DOUBLE_EQ(k.before.hme, HmeBefore(good).hme);
}

// The work estimate bounds the motion from above (so the limit never lets more through) and is
// not loose enough to refuse what fits.
TEST(Encoder, SampleEstimateBoundsEveryMotionProfile) {
  for (const char* extra :
       {"name: plain\n", "motion:\n  validation:\n    profile: constant\n    cycles: 2\n",
        "motion:\n  validation:\n    profile: sinusoidal\n    cycles: 2\n",
        "sensor: tmr\nelectronics:\n  gain: 1\n"}) {
    const Scenario s = io::ParseScenario(extra, "s.yaml");
    const double est = EstimateSamples(s);
    const double n = static_cast<double>(MotionOf(s).x_el_deg.size());
    EXPECT_GE(est, n) << extra;
    EXPECT_LE(est, 3 * n) << extra;
  }
  const Scenario s = io::ParseScenario("name: plain\n", "s.yaml");
  EXPECT_THROW(MotionOf(s, 100.0), std::invalid_argument);
}

TEST(Encoder, BadStepsAreRefused) {
  const Scenario s = Small();
  const EncoderModel model(s);
  EXPECT_THROW(EncoderState(model, NAN), std::invalid_argument);
  EncoderOptions o;
  o.threads = 0;
  EXPECT_THROW(EncoderState(model, 0.0, 0.0, o), std::invalid_argument);
  EncoderState st(model, 0.0);
  EXPECT_THROW(st.StepElectrical(NAN, 0.0), std::invalid_argument);
  EXPECT_EQ(model.films(), 1);
  EXPECT_EQ(model.grains(), s.film.grains + s.film.hard_grains);
}

}  // namespace
}  // namespace xmr::sim

namespace xmr::sim {
namespace {

// Wall motion (film.wall_propagation_mT, Kondorsky's rule) through the whole chain. It does two
// things to an edge-domain film, both checked here:
// - a cell in the rotating-field window, which Stoner-Wohlfarth lets lag until its astroid, is
//   swept as soon as the field along its axis exceeds H_p against it: at permalloy's easy-axis
//   coercivity (0.7 Oe = 0.056 mT: ion-beam sputtered Ni80Fe20 films with H_K ~ 4 Oe, IBM
//   Research, JMMM 1992; docs/film.md) the AMR strips' hysteresis at 2.4 mm falls to a fraction;
// - a rim cell pinned far above the field, which Stoner-Wohlfarth never reverses, is swept each
//   half turn asin(H_p / H) past its hard axis: the TMR disc keeps more of its vector length, and
//   its hysteresis grows with H_p.
TEST(Encoder, WallMotionCutsTheWindowCellsLagAndSweepsThePinnedRim) {
  auto run = [](const std::string& yaml) {
    SimulateOptions o;
    o.encoder.threads = 2;
    Simulation sim = Simulate(io::ParseScenario(yaml, "walls.yaml"), o);
    return CalibrateAndCompensate(&sim);
  };
  const std::string amr =
      "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  ends: rounded\n"
      "  width_um: 20\n  thickness_nm: 30\n  length_um: 100\n  easy_axis_frame: strip\n"
      "  hk_nodes: 3\n  axis_nodes: 3\nscale:\n  distance_mm: 2.4\ncompensator:\n  domains: 4\n";
  // The film block with a propagation field (a key given once: a second film block is refused).
  auto with_walls = [](std::string yaml, const std::string& mT) {
    return yaml.insert(yaml.find("film:\n") + 6, "  wall_propagation_mT: " + mT + "\n");
  };
  const RunReport sw = run(amr), walls = run(with_walls(amr, "0.056"));
  std::printf("[ measured ] AMR strips at 2.4 mm: HME %.4f deg without walls, %.4f with\n",
              sw.before.hme, walls.before.hme);
  EXPECT_LT(walls.before.hme, 0.3 * sw.before.hme);
  const std::string tmr =
      "sensor: tmr\nscale:\n  pole_length_mm: 0.5\n  thickness_mm: 0.5\n  distance_mm: 0.75\n"
      "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  ends: rounded\n  end_nodes: 32\n"
      "  hk_nodes: 1\n  length_um: 10\n  width_um: 10\n  thickness_nm: 5\n"
      "electronics:\n  gain: 1\n";
  const RunReport disc = run(tmr);
  double last = 0;
  for (double hp : {0.2, 0.35, 0.5}) {
    const RunReport r = run(with_walls(tmr, std::to_string(hp)));
    std::printf(
        "[ measured ] TMR disc at 0.75 mm, H_p %.2f mT: HME %.3f deg (%.3f without "
        "walls), vector length %.3f (%.3f), gain %.1f %%, %s\n",
        hp, r.before.hme, disc.before.hme, r.min_amplitude_ratio, disc.min_amplitude_ratio,
        100 * r.gain, r.status.c_str());
    EXPECT_GT(r.min_amplitude_ratio, disc.min_amplitude_ratio + 0.03) << hp;
    EXPECT_GT(r.before.hme, last) << hp;
    EXPECT_TRUE(r.in_range) << hp;
    last = r.before.hme;
  }
  EXPECT_GT(last, 1.5 * disc.before.hme);
  // A rule of the quasi-static Stoner-Wohlfarth film: refused elsewhere, naming the key.
  for (const char* other : {"solver", "model", "coupling_mT"}) {
    const char* value = std::string(other) == "solver"  ? "llg"
                        : std::string(other) == "model" ? "jiles_atherton"
                                                        : "0.1";
    try {
      io::ParseScenario(testing::HardFractionFilm({{"wall_propagation_mT", "0.1"}, {other, value}}),
                        "w.yaml");
      ADD_FAILURE() << other << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("wall_propagation_mT"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace xmr::sim

namespace xmr::sim {
namespace {

// A chip-frame AMR film with rounded ends: every strip's end cells, seen from the chip, are one
// set (their tangents and H_K strata belong to chip-frame directions), so the strips solve them
// once and add their moments. Against each strip solving its own copy: the same readings, to
// the summation's rounding, with 4 x sides + 1 x ends grains instead of 4 x (sides + ends).
TEST(Encoder, ChipFrameStripsShareTheirEndCells) {
  const Scenario s = io::ParseScenario(
      "film:\n  ensemble: edge_quadrature\n  hard_fraction: 0\n  ends: rounded\n"
      "  width_um: 20\n  thickness_nm: 30\n  length_um: 100\n  edge_nodes: 24\n"
      "  end_nodes: 8\n  easy_axis_frame: chip\n  hk_nodes: 3\n  axis_nodes: 3\n"
      "scale:\n  distance_mm: 2.4\n",
      "shared.yaml");
  const EncoderModel shared(s), own(s, false);
  ASSERT_TRUE(shared.shares_end_cells());
  ASSERT_FALSE(own.shares_end_cells());
  ASSERT_EQ(shared.films(), 4);
  ASSERT_EQ(own.films(), 4);
  // 24 distance nodes, each with 3 x 3 H_K and axis strata on the sides and 8 tangents on the
  // ends.
  EXPECT_EQ(own.grains(), 4 * 24 * (9 + 8));
  EXPECT_EQ(shared.grains(), 4 * 24 * 9 + 24 * 8);
  // Forward over two periods and back: the end cells switch.
  std::vector<double> x;
  for (int k = 0; k <= 360; ++k) x.push_back(2.0 * k);
  for (int k = 359; k >= 0; --k) x.push_back(2.0 * k);
  std::vector<double> t(x.size(), 0.0);
  for (size_t k = 0; k < t.size(); ++k) t[k] = 1e-3 * static_cast<double>(k);
  for (const bool reference : {false, true}) {
    EncoderOptions o;
    o.reference_solver = reference;
    EncoderState a(shared, x[0], t[0], o), b(own, x[0], t[0], o);
    std::vector<EncoderSample> sa(x.size()), sb(x.size());
    a.StepMany(x.data(), t.data(), x.size(), sa.data());
    b.StepMany(x.data(), t.data(), x.size(), sb.data());
    double dy = 0, dm = 0, lag = 0;
    for (size_t k = 0; k < x.size(); ++k) {
      dy = std::max(dy, std::abs(compensator::WrapSymmetric(sa[k].y_deg - sb[k].y_deg, 360.0)));
      for (int f = 0; f < 4; ++f)
        dm = std::max(dm, std::abs(compensator::WrapSymmetric(
                              sa[k].magnetization_deg[f] - sb[k].magnetization_deg[f], 360.0)));
      lag = std::max(lag, std::abs(compensator::WrapSymmetric(sa[k].y_deg - x[k], 360.0)));
    }
    std::printf(
        "[ measured ] %s solver: shared against own end cells: y within %.2e deg, film "
        "angles within %.2e deg (largest |y - x| %.3f deg); grains %d against %d\n",
        reference ? "reference" : "fast", dy, dm, lag, shared.grains(), own.grains());
    EXPECT_LT(dy, 1e-9);
    EXPECT_LT(dm, 1e-9);
    EXPECT_GT(lag, 0.05);  // the film lags: the comparison is not between two idle films
  }
  // The strip frame's induced axis turns with each strip: its ends are not one set.
  Scenario strip = s;
  strip.easy_axis_frame = EasyAxisFrame::kStrip;
  EXPECT_FALSE(EncoderModel(strip).shares_end_cells());
}

}  // namespace
}  // namespace xmr::sim
