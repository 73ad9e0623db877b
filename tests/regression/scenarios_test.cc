// Regression tests of compensation gain: every shipped scenario against its golden values, and
// the physics a user would check across them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "tests/support/hard_fraction_film.h"
#include "tests/support/paper_tables.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"
#include "xmrsim/sim/sweep.h"

namespace xmr::sim {
using namespace xmr::io;
namespace {

namespace fs = std::filesystem;

const nlohmann::json& GoldenValues() {
  static const nlohmann::json g = [] {
    std::ifstream in(std::string(XMR_SOURCE_DIR) + "/tests/regression/golden.json");
    return nlohmann::json::parse(in);
  }();
  return g;
}

struct Result {
  double before, after, gain, spread;
  double gain_nominal = NAN, gain_scheduled = NAN;  // scenarios with compensator.schedule
};

// Runs each scenario once per process (tests of one scenario share it).
const Result& RunScenario(const std::string& name) {
  static std::map<std::string, Result> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Simulation sim =
      Simulate(LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml"));
  const RunReport r = CalibrateAndCompensate(&sim);
  Result out{r.before.hme, r.after.hme, r.gain, r.suitability.relative_spread};
  if (r.schedule.enabled) {
    out.gain_nominal = r.schedule.gain_nominal;
    out.gain_scheduled = r.schedule.gain_scheduled;
  }
  return cache[name] = out;
}

class Golden : public ::testing::TestWithParam<std::string> {};

TEST_P(Golden, MatchesWithinTolerance) {
  const auto& g = GoldenValues()["scenarios"][GetParam()];
  const Result& r = RunScenario(GetParam());
  std::printf("[ measured ] %s: HME %.6g -> %.6g deg, gain %.4f, suitability spread %.3f\n",
              GetParam().c_str(), r.before, r.after, r.gain, r.spread);
  EXPECT_NEAR(r.before, g["hme_before"].get<double>(), 0.02 * g["hme_before"].get<double>());
  EXPECT_NEAR(r.after, g["hme_after"].get<double>(), 0.02 * g["hme_after"].get<double>());
  EXPECT_GE(r.gain, g["gain"].get<double>() - 0.02) << "the compensation gain regressed";
  EXPECT_NEAR(r.gain, g["gain"].get<double>(), 0.02);
  EXPECT_EQ(g.contains("gain_scheduled"), std::isfinite(r.gain_scheduled));
  if (g.contains("gain_scheduled")) {
    std::printf("[ measured ] %s: gain nominal %.4f, scheduled %.4f\n", GetParam().c_str(),
                r.gain_nominal, r.gain_scheduled);
    EXPECT_NEAR(r.gain_scheduled, g["gain_scheduled"].get<double>(), 0.02);
    EXPECT_NEAR(r.gain_nominal, g["gain_nominal"].get<double>(), 0.02);
  }
}

std::vector<std::string> Shipped() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(std::string(XMR_SOURCE_DIR) + "/scenarios"))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Shipped, Golden, ::testing::ValuesIn(Shipped()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(GoldenFile, CoversEveryShippedScenario) {
  for (const auto& n : Shipped())
    EXPECT_TRUE(GoldenValues()["scenarios"].contains(n)) << n << " has no golden values";
}

// The built-in AMR sensor gains what the paper's AMR samples gain at its hysteresis: at least
// the Table A1 relation less one standard deviation of its scatter (0.53 - 0.10 at 0.1 deg;
// measured 0.70 at 0.107 deg). The grounded strips' hysteresis at 1.3 mm lies at the low end of
// the paper's range, where its samples gain least.
TEST(Physics, AmrDefaultGainsAsThePapersAmrSamplesDoAtItsHysteresis) {
  const Result& r = RunScenario("amr_default");
  const testing::PaperGainRelation paper = testing::PaperGainVersusHme(XMR_SOURCE_DIR, "amr");
  std::printf(
      "[ measured ] amr_default: HME %.4f deg, gain %.3f; Table A1 at that HME %.3f +- %.3f\n",
      r.before, r.gain, paper.At(r.before), paper.sd);
  EXPECT_GE(r.gain, paper.At(r.before) - paper.sd);
}

// A unit of the lot on the hard-fraction film (sweep --sample, seed 2018) whose calibration failed
// with "N = 4 is too large for this sweep": the least residual of the whole-sweep fit lay at the
// shortest L searched (three median steps per segment), where the sweep's uneven steps left a
// segment of two samples. Such an L is no candidate now, and the unit calibrates at the L that
// fits (measured 103.6 deg, gain 86%).
TEST(Physics, ALotUnitWhoseShortestLengthUnderfillsASegmentStillCalibrates) {
  Scenario s = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_lot.yaml");
  testing::UseHardFractionFilm(&s);
  const std::pair<const char*, double> unit[] = {
      {"scale.distance_mm", 1.301654984776727},
      {"film.hard_fraction", 0.05353545309205976},
      {"film.hard_hk_median_mT", 18.163782511211615},
      {"scale.pitch_sigma_um", 0.6833432048707537},
      {"electronics.offset_a_mV", 0.8755463966014474},
      {"electronics.offset_b_mV", -0.6321245010294555},
      {"electronics.gain_mismatch", 0.006422789266415199},
      {"electronics.phase_error_deg", -0.35514603731791483},
      {"compensator.domains", 4}};  // the N whose segments this unit underfilled
  for (const auto& [key, value] : unit) SetScenarioValue(&s, key, value);
  Simulation sim = Simulate(s);
  const RunReport r = CalibrateAndCompensate(&sim);
  const compensator::CalibrationSummary& c = r.calibration;
  std::printf("[ measured ] L = %.4g deg, gain %.3f\n", c.length, r.gain);
  ASSERT_TRUE(c.success) << c.message;
  EXPECT_TRUE(c.length_detected);
  ASSERT_EQ(c.segment_samples.size(), 4u);
  for (size_t n : c.segment_samples) EXPECT_GE(n, 3u);
  // The shortest L searched was 24 deg (3 x 4 median steps of 2 deg); the loop's L lies far
  // beyond it, as for amr_default (128.6 deg).
  EXPECT_GT(c.length, 60.0);
  EXPECT_GE(r.gain, 0.8);
}

// Issue 13: TMR with the position-modulated model as a candidate (tmr_position) reaches 75%.
// The candidate is kept only where it wins on the first half of the validation run, so it never
// costs more than the scatter between the two halves (tmr_position is rated on the second half,
// tmr_default on the whole run). The free layer is a disc (issue 15) whose rim reverses by wall
// motion; the Neel coupling makes the reversal's lag vary over the period, and the position
// model wins the selection: 89.6% against tmr_default's 84.2%.
TEST(Physics, TmrWithThePositionModelGainsAtLeastSeventyFivePercent) {
  EXPECT_GE(RunScenario("tmr_position").gain, 0.75);
  EXPECT_GE(RunScenario("tmr_position").gain, RunScenario("tmr_default").gain - 0.01);
}

// The paper's suitability test (the spread of the up-down difference over the period) tells
// where the constant-width Lagging-domain model falls short and the position model pays. On the
// AMR strips the four strip directions meet the chip's induced axis at their own angles, so the
// hysteresis width varies over the period (measured spread 18.6%); the TMR disc's rim reverses
// at asin(H_p / H) past its hard axis, the same at every angle (6.7%). The position model then
// adds more to the AMR sensor's gain (measured 69.6 -> 83.2%) than to the TMR's (84.0 -> 88.7%).
// Unlike the paper's samples (AMR gaining more than TMR), the plain model gains less on these
// AMR strips than on the TMR disc: their ripple is the chip frame's, which the paper's samples
// need not share (docs/compensator.md).
TEST(Physics, TheSuitabilitySpreadTellsWhereThePositionModelPays) {
  const Result& amr = RunScenario("amr_default");
  const Result& tmr = RunScenario("tmr_default");
  EXPECT_GT(amr.spread, 2 * tmr.spread);
  const double amr_adds = RunScenario("amr_edge_strip").gain - amr.gain;
  const double tmr_adds = RunScenario("tmr_position").gain - tmr.gain;
  std::printf(
      "[ measured ] spread AMR %.3f, TMR %.3f; the position model adds %.3f (AMR), %.3f "
      "(TMR)\n",
      amr.spread, tmr.spread, amr_adds, tmr_adds);
  EXPECT_GT(amr_adds, 0.05);
  EXPECT_GT(amr_adds, tmr_adds);
}

// The shipped distance study's base (amr_distance_sweep: the grounded strips of amr_default).
// Near the scale the hysteresis sits at the noise floor (0.05 deg) and is flat to within 2%;
// from 0.7 mm it rises, to 1.3 deg at 2.5 mm: above the paper's median AMR sample (0.80 deg)
// inside the working range. Never a fall of more than 3% from one distance to the next.
TEST(Physics, HmeBeforeRisesWithSensingDistanceAndSpansThePapersRange) {
  Scenario s = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_distance_sweep.yaml");
  const auto& golden = GoldenValues()["distance_sweep_hme_before"];
  double last = 0, lowest = 1e9;
  for (const char* d : {"0.2", "0.46", "0.72", "0.98", "1.24", "1.5", "2", "2.5"}) {
    SetScenarioValue(&s, "scale.distance_mm", std::stod(d));
    const double hme = HmeBefore(Simulate(s)).hme;
    std::printf("[ measured ] distance %s mm: HME before %.6g deg\n", d, hme);
    EXPECT_GT(hme, 0.97 * last) << "at " << d << " mm";
    if (std::stod(d) >= 0.7) EXPECT_GT(hme, last) << "at " << d << " mm";
    EXPECT_NEAR(hme, golden[d].get<double>(), 0.02 * golden[d].get<double>()) << d << " mm";
    last = hme;
    lowest = std::min(lowest, hme);
  }
  // About 0.05 to 10 electrical degrees across the shipped scenarios.
  EXPECT_LE(lowest, 0.1);
  EXPECT_GE(last, 0.8);
  EXPECT_GE(RunScenario("rotating_weak_field").before, 5.0);
}

// The shipped distance study from 0.2 to 2.7 mm every 0.1 mm (26 distances: the working range,
// whose end the field monitor flags at 2.8 mm): amr_distance_sweep (the plain model) or
// amr_edge_strip (the position model as a candidate); each once per process.
const std::vector<SweepPoint>& DistanceSweep(const std::string& scenario) {
  static std::map<std::string, std::vector<SweepPoint>> cache;
  if (auto it = cache.find(scenario); it != cache.end()) return it->second;
  Scenario s = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + scenario + ".yaml");
  SweepAxis axis{"scale.distance_mm", {}};
  for (int i = 0; i < 26; ++i) axis.values.push_back(0.2 + 0.1 * i);
  return cache[scenario] = RunSweep(s, {axis}, 2);
}

// The AMR strips (amr_default: chip-frame easy axis, rounded ends shared by the four strips):
// doubling any of the quadrature's four counts moves HME by under 3% from where the hysteresis
// starts to rise (0.8 mm) to the amplitude's cliff (2.6 mm, where HME doubles every 0.2 mm).
// The gain is printed, not asserted: the held-out choice among near-equal models and, near the
// scale, the 16-bit ADC move it by several points between quadratures.
TEST(Physics, EdgeStripHmeConvergesWhenItsQuadratureIsDoubled) {
  const Scenario base = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_default.yaml");
  ASSERT_EQ(base.easy_axis_frame, EasyAxisFrame::kChip);
  auto run = [&](double d, const char* key, int n) {
    Scenario s = base;
    SetScenarioValue(&s, "scale.distance_mm", d);
    if (key != nullptr) SetScenarioValue(&s, key, n);
    SimulateOptions o;
    o.encoder.threads = 2;  // the same bits as one thread
    Simulation sim = Simulate(s, o);
    return CalibrateAndCompensate(&sim);
  };
  const std::pair<const char*, int> doubled[] = {{"film.edge_nodes", 2 * base.film.edge_nodes},
                                                 {"film.hk_nodes", 2 * base.film.hk_nodes},
                                                 {"film.axis_nodes", 2 * base.film.axis_nodes},
                                                 {"film.end_nodes", 2 * base.film.end_nodes}};
  for (const double d : {0.8, 1.6, 2.6}) {
    const RunReport r = run(d, nullptr, 0);
    ASSERT_EQ(r.status, "ok") << d << " mm";
    for (const auto& [key, n] : doubled) {
      const RunReport f = run(d, key, n);
      std::printf("[ measured ] %.1f mm, %s doubled: HME %.5f -> %.5f deg, gain %.1f -> %.1f %%\n",
                  d, key, r.before.hme, f.before.hme, 100 * r.gain, 100 * f.gain);
      EXPECT_NEAR(r.before.hme, f.before.hme, 0.03 * f.before.hme) << d << " mm, " << key;
    }
  }
}

// tmr_refined and tmr_position are tmr_default with another compensator: the same scale, free
// layer (its geometry, quadrature and walls) and bridge, so that their goldens and the
// position-model comparison rest on one film.
TEST(Physics, TmrScenariosShareOneFreeLayer) {
  const std::string dir = std::string(XMR_SOURCE_DIR) + "/scenarios/";
  const Scenario a = LoadScenario(dir + "tmr_default.yaml");
  for (const char* other : {"tmr_refined", "tmr_position"}) {
    const Scenario b = LoadScenario(dir + other + ".yaml");
    const sensor::FilmOptions &fa = a.film, &fb = b.film;
    EXPECT_EQ(fa.ensemble, fb.ensemble) << other;
    EXPECT_EQ(fa.ends, fb.ends) << other;
    EXPECT_EQ(fa.edge_nodes, fb.edge_nodes) << other;
    EXPECT_EQ(fa.end_nodes, fb.end_nodes) << other;
    EXPECT_EQ(fa.hk_nodes, fb.hk_nodes) << other;
    EXPECT_EQ(fa.length_m, fb.length_m) << other;
    EXPECT_EQ(fa.width_m, fb.width_m) << other;
    EXPECT_EQ(fa.thickness_m, fb.thickness_m) << other;
    EXPECT_EQ(fa.hk_median_A_per_m, fb.hk_median_A_per_m) << other;
    EXPECT_EQ(fa.wall_propagation_A_per_m, fb.wall_propagation_A_per_m) << other;
    EXPECT_EQ(a.bridge.free_layer_coupling_A_per_m, b.bridge.free_layer_coupling_A_per_m) << other;
    EXPECT_EQ(a.head.distance_m, b.head.distance_m) << other;
  }
  EXPECT_GT(a.film.wall_propagation_A_per_m, 0.0);
}

// The TMR disc with its rim's walls (tmr_default): doubling its distance nodes or its rim's
// tangents moves HME by under 3% and the gain by under 3 points where HME stands above the noise
// (0.45-0.7 mm: 0.12-5 deg). Measured over 0.2-0.725 mm every 0.025 mm: HME by at most 2.6%
// (distance nodes) and 3.8% (tangents, at 0.225 mm); below 0.4 mm the gain of a 0.01-0.07 deg loop
// moves with any change to the film (docs/film.md). With 4 distance nodes left to the cells pinned
// above the window, 32 -> 64 tangents moved HME by 6.5% at 0.45 mm.
TEST(Physics, TmrDiscFilmConvergesWhenItsNodesAreDoubled) {
  const Scenario base = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/tmr_default.yaml");
  ASSERT_GT(base.film.wall_propagation_A_per_m, 0.0);
  auto run = [&](double d, const char* key, double factor) {
    Scenario s = base;
    SetScenarioValue(&s, "scale.distance_mm", d);
    if (key != nullptr) {
      const int n = std::string(key) == "film.edge_nodes" ? s.film.edge_nodes : s.film.end_nodes;
      SetScenarioValue(&s, key, factor * n);
    }
    Simulation sim = Simulate(s);
    return CalibrateAndCompensate(&sim);
  };
  for (const double d : {0.45, 0.6, 0.7}) {
    const RunReport r = run(d, nullptr, 1);
    ASSERT_EQ(r.status, "ok") << d << " mm";
    for (const char* key : {"film.edge_nodes", "film.end_nodes"}) {
      const RunReport f = run(d, key, 2);
      std::printf("[ measured ] %.2f mm, %s doubled: HME %.5f -> %.5f deg, gain %.1f -> %.1f %%\n",
                  d, key, r.before.hme, f.before.hme, 100 * r.gain, 100 * f.gain);
      EXPECT_NEAR(r.before.hme, f.before.hme, 0.03 * f.before.hme) << d << " mm, " << key;
      EXPECT_NEAR(r.gain, f.gain, 0.03) << d << " mm, " << key;
    }
  }
}

// The quasi-static film has no length of its own: it has no exchange, and a body's
// demagnetizing field depends on its shape alone (the film-level check is
// StonerWohlfarth.EdgeQuadratureDependsOnTheStripsShapeNotItsSize). Nothing else in the encoder
// reads the element's size either. So amr_edge_strip with its strips twice as wide, thick and
// long gives the same readings: the same HME, gain and working-range monitors. Only the ratios
// t/w and l/w and H_K set a strip's hysteresis (docs/film.md, "Why the in-range hysteresis of a
// saturated strip stays small"). Measured at the amplitude's cliff (2.6 mm): 1.77181 deg either
// way.
TEST(Physics, EdgeStripHasNoLengthOfItsOwn) {
  Scenario s = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_edge_strip.yaml");
  SetScenarioValue(&s, "scale.distance_mm", 2.6);
  Simulation a_sim = Simulate(s);
  const RunReport a = CalibrateAndCompensate(&a_sim);
  SetScenarioValue(&s, "film.width_um", 2 * s.film.width_m / 1e-6);
  SetScenarioValue(&s, "film.thickness_nm", 2 * s.film.thickness_m / 1e-9);
  SetScenarioValue(&s, "film.length_um", 2 * s.film.length_m / 1e-6);
  Simulation b_sim = Simulate(s);
  const RunReport b = CalibrateAndCompensate(&b_sim);
  std::printf("[ measured ] HME %.6g / %.6g deg, gain %.4f / %.4f, vector length %.4f / %.4f\n",
              a.before.hme, b.before.hme, a.gain, b.gain, a.min_amplitude_ratio,
              b.min_amplitude_ratio);
  ASSERT_EQ(a.status, "ok");
  EXPECT_EQ(b.status, a.status);
  EXPECT_GT(a.before.hme, 1.0);  // at the cliff, far above the noise floor
  EXPECT_NEAR(b.before.hme, a.before.hme, 1e-6 * a.before.hme);
  EXPECT_NEAR(b.after.hme, a.after.hme, 1e-6 * a.after.hme);
  EXPECT_NEAR(b.min_amplitude_ratio, a.min_amplitude_ratio, 1e-9);
  // The thickness alone is a change of shape: with t / w doubled the strip's shape field about
  // doubles, so the same field is a weaker one for it (measured: 6.83 deg, vector length 0.31).
  SetScenarioValue(&s, "film.width_um", s.film.width_m / 2e-6);
  SetScenarioValue(&s, "film.length_um", s.film.length_m / 2e-6);
  Simulation c_sim = Simulate(s);
  const RunReport c = CalibrateAndCompensate(&c_sim);
  std::printf("[ measured ] t / w doubled: HME %.6g deg, vector length %.4f\n", c.before.hme,
              c.min_amplitude_ratio);
  EXPECT_GT(c.before.hme, 2 * a.before.hme);
  EXPECT_LT(c.min_amplitude_ratio, a.min_amplitude_ratio);
}

// The headline study, over the whole working range (0.2-2.7 mm): the compensator never makes
// the error worse (a point it cannot help is not_compensated, gain 0). Its gain is judged
// against the paper's AMR samples at the same hysteresis (Table A1's gain on log10 HME): with
// the position model as a candidate (kept only where it wins on held-out data), every point in
// the paper's range of HME (0.144 deg and up) gains at least that relation less two standard
// deviations (measured 0.71-0.83 against 0.57-0.83 + 0.1 sd). The plain model falls behind it
// where the hysteresis is large (0.48 at 2.7 mm against the paper's 0.83): the strips' ripple
// over the period, which it cannot follow, grows with the hysteresis (docs/compensator.md).
TEST(Physics, DistanceSweepIsNeverMadeWorseAndGainsAsThePapersSamples) {
  const testing::PaperGainRelation paper = testing::PaperGainVersusHme(XMR_SOURCE_DIR, "amr");
  for (const char* model : {"plain", "position"}) {
    const std::vector<SweepPoint>& points =
        DistanceSweep(std::string(model) == "plain" ? "amr_distance_sweep" : "amr_edge_strip");
    ASSERT_EQ(points.size(), 26u);
    for (const SweepPoint& p : points) {
      std::printf(
          "[ measured ] %s model, %.1f mm: HME %.4g -> %.4g deg, gain %.3f (%s); "
          "Table A1 at that HME %.3f\n",
          model, p.values[0], p.hme_before, p.hme_after, p.gain, p.status.c_str(),
          paper.At(p.hme_before));
      ASSERT_TRUE(p.status == "ok" || p.status == "not_compensated")
          << model << " at " << p.values[0] << " mm: " << p.status;
      EXPECT_GE(p.gain, 0.0) << model << " model made the error worse at " << p.values[0] << " mm";
      EXPECT_LE(p.hme_after, p.hme_before) << model << " at " << p.values[0] << " mm";
      if (std::string(model) == "position" && p.hme_before >= 0.144)
        EXPECT_GE(p.gain, paper.At(p.hme_before) - 2 * paper.sd) << p.values[0] << " mm";
    }
  }
}

// Over 1.3-2.3 mm, where HME before grows 7x, the schedule of amr_schedule (type calibrations
// at 1.2, 1.5, 1.8, 2.1 and 2.4 mm, driven per sample by the field-magnitude channel) stands in
// for a calibration made at each distance between its sets (within 5 points of it; measured
// within 3.7) and beats the model calibrated at the nominal 1.8 mm at every distance, by 15
// points or more on average (measured 37).
TEST(Physics, ScheduledCompensationStandsInForACalibrationAtEachDistance) {
  const Scenario base = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_schedule.yaml");
  const SweepAxis axis{"scale.distance_mm", {1.3, 1.5, 1.7, 1.9, 2.1, 2.3}};
  const std::vector<SweepPoint> points = RunSweep(base, {axis}, 2);
  ASSERT_EQ(points.size(), 6u);
  double margin = 0;
  for (const SweepPoint& p : points) {
    std::printf(
        "[ measured ] %.1f mm: HME before %.4g deg; gain at this distance %.3f, "
        "nominal %.3f, scheduled %.3f\n",
        p.values[0], p.hme_before, p.gain, p.gain_nominal, p.gain_scheduled);
    ASSERT_EQ(p.status, "ok") << p.values[0] << " mm";
    EXPECT_GE(p.gain_scheduled, p.gain - 0.05) << p.values[0] << " mm";
    EXPECT_GT(p.gain_scheduled, p.gain_nominal) << p.values[0] << " mm";
    margin += (p.gain_scheduled - p.gain_nominal) / 6;
  }
  EXPECT_GE(margin, 0.15);
  EXPECT_GE(points.back().hme_before, 5.0 * points.front().hme_before);
}

// Issue 20: with +-25% runout of the distance along the travel, the per-sample schedule beats
// the nominal model by 10 points or more (the in-situ calibration cannot saturate at all).
TEST(Physics, PerSampleSchedulingFollowsRunoutAlongTheTravel) {
  const Result& r = RunScenario("amr_runout_schedule");
  EXPECT_GE(r.gain_scheduled, r.gain_nominal + 0.10);
  EXPECT_GE(r.gain_scheduled, r.gain + 0.10);
}

// A scheduled run keeps the schedule's output beside the in-situ model's (dataset
// y_comp_scheduled, drawn by tools/plot_run.py): over the rated samples it gives exactly the
// schedule's reported HME, and it differs from the in-situ output.
TEST(Physics, AScheduledRunKeepsTheSchedulesOutput) {
  Simulation sim =
      Simulate(LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_runout_schedule.yaml"));
  const RunReport r = CalibrateAndCompensate(&sim);
  const SegmentData& v = sim.validation;
  ASSERT_EQ(v.y_comp_scheduled_deg.size(), v.x_deg.size());
  ASSERT_EQ(sim.calibration.y_comp_scheduled_deg.size(), sim.calibration.x_deg.size());
  const size_t from = r.rated_from;
  compensator::HmeOptions ho;
  ho.period_length_m = sim.scenario.period_length_m();
  const std::vector<double> x(v.x_deg.begin() + static_cast<std::ptrdiff_t>(from), v.x_deg.end()),
      y(v.y_comp_scheduled_deg.begin() + static_cast<std::ptrdiff_t>(from),
        v.y_comp_scheduled_deg.end());
  EXPECT_DOUBLE_EQ(compensator::ComputeHme(x, y, ho).hme, r.schedule.after_scheduled.hme);
  EXPECT_NE(v.y_comp_scheduled_deg, v.y_comp_deg);
}

// A log that starts mid-motion (compensate --initial-state auto): the validation run compensated
// on its own, after the calibration sweep left the film magnetized, with the start inferred from
// its first motion. Over the first period of travel, the compensated error never deviates more
// from the settled error than the uncompensated one (rms about each one's median over the rest).
TEST(Physics, AValidationRunCompensatedFromItsOwnStartIsNeverWorseInItsFirstPeriod) {
  namespace cmp = compensator;
  for (const char* name : {"amr_default", "tmr_default", "amr_edge_strip"}) {
    Simulation sim =
        Simulate(LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml"));
    const RunReport r = CalibrateAndCompensate(&sim);
    const auto& x = sim.validation.x_deg;
    const auto& y = sim.validation.y_deg;
    const cmp::WarmStart one = cmp::FindWarmStart(x, 360.0, 360.0);
    ASSERT_TRUE(one.warm) << name;
    // rms over the first period of e less the common mode at the same position: the mean of
    // the up- and the down-moving uncompensated errors after the first period, in 1-deg cells
    // (the common mode is what compensation leaves, so it is taken out of both).
    std::vector<double> su(360, 0), sd(360, 0), nu(360, 0), nd(360, 0);
    for (size_t k = one.first_rated + 1; k < x.size(); ++k) {
      const double step = cmp::WrapSymmetric(x[k] - x[k - 1], 360.0);
      if (step == 0) continue;
      const size_t i = static_cast<size_t>(cmp::WrapPositive(x[k], 360.0)) % 360;
      (step > 0 ? su : sd)[i] += cmp::WrapSymmetric(y[k] - x[k], 360.0);
      (step > 0 ? nu : nd)[i] += 1;
    }
    auto first_period_rms = [&](const std::vector<double>& out) {
      double ss = 0, n = 0;
      for (size_t k = 0; k < one.first_rated; ++k) {
        const size_t i = static_cast<size_t>(cmp::WrapPositive(x[k], 360.0)) % 360;
        if (nu[i] == 0 || nd[i] == 0) continue;
        const double h = 0.5 * (su[i] / nu[i] + sd[i] / nd[i]);
        const double d = cmp::WrapSymmetric(out[k] - x[k], 360.0) - h;
        ss += d * d;
        n += 1;
      }
      return std::sqrt(ss / n);
    };
    const double before = first_period_rms(y);
    const cmp::InitialStateChoice start = cmp::InferInitialState(r.final_params, r.mode, x, y);
    for (auto s : {start.state, cmp::InitialState::kNeutral, cmp::InitialState::kUp,
                   cmp::InitialState::kDown}) {
      std::vector<double> yc(y.size());
      cmp::CompensateLog(r.final_params, r.mode, y, yc, {}, s);
      const double after = first_period_rms(yc);
      std::printf("[ measured ] %s: first period rms %.5f deg uncompensated, %.5f from %s (%s)\n",
                  name, before, after, cmp::ToString(s),
                  s == start.state ? "inferred" : "for comparison");
      if (s == start.state || s == cmp::InitialState::kNeutral)
        EXPECT_LE(after, before) << name << ", " << cmp::ToString(s);
    }
  }
}

// N is chosen once, on the calibration sweep (compensator.domains: auto); the position model and
// the near ties of L are rated at that N. So the model handed out has the N of the summary that
// is reported with it (a mismatch broke the run's figure).
TEST(Physics, TheChosenModelHasTheReportedSummarysDomainCount) {
  for (const char* name : {"tmr_position", "amr_edge_strip"}) {
    Simulation sim =
        Simulate(LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml"));
    const RunReport r = CalibrateAndCompensate(&sim);
    EXPECT_EQ(r.final_params.num_domains(), r.calibration.params.num_domains()) << name;
    for (const auto& c : r.length_candidates) {
      EXPECT_EQ(c.plain.params.num_domains(), r.calibration.params.num_domains()) << name;
      if (std::isfinite(c.hme_position))  // the position model was fitted there
        EXPECT_EQ(c.position_params.num_domains(), r.calibration.params.num_domains()) << name;
    }
  }
}

}  // namespace
}  // namespace xmr::sim
