// Regression tests of compensation gain: every shipped scenario against its golden values, and
// the physics a user would check across them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "io/hdf5_dataset.h"
#include "io/params_json.h"
#include "io/scenario_yaml.h"
#include "sim/pipeline.h"
#include "sim/scenario.h"
#include "sim/sweep.h"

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
};

// Runs each scenario once per process (tests of one scenario share it).
const Result& RunScenario(const std::string& name) {
  static std::map<std::string, Result> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Simulation sim =
      Simulate(LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml"));
  const RunReport r = CalibrateAndCompensate(&sim);
  return cache[name] = {r.before.hme, r.after.hme, r.gain, r.suitability.relative_spread};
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

TEST(Physics, AmrDefaultGainsAtLeastEightyPercent) {
  EXPECT_GE(RunScenario("amr_default").gain, 0.80);
}

// Issue 13: where the TMR free layer's coupling makes the hysteresis width vary over the period,
// the position-modulated model (a candidate in tmr_position) reaches 75%.
TEST(Physics, TmrWithThePositionModelGainsAtLeastSeventyFivePercent) {
  EXPECT_GE(RunScenario("tmr_position").gain, 0.75);
  EXPECT_GT(RunScenario("tmr_position").gain, RunScenario("tmr_default").gain);
}

TEST(Physics, TmrGainsLessThanAmrBecauseItsHysteresisIsLessUniform) {
  const Result& amr = RunScenario("amr_default");
  const Result& tmr = RunScenario("tmr_default");
  EXPECT_LT(tmr.gain, amr.gain);
  // Why: the free layer's coupling to its reference makes the up-down difference vary over the
  // period (the paper's suitability test), which a constant-width Lagging-domain model misses.
  EXPECT_GT(tmr.spread, 2.0 * amr.spread);
}

TEST(Physics, HmeBeforeRisesWithSensingDistanceAndSpansThePapersRange) {
  Scenario s = LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_distance_sweep.yaml");
  const auto& golden = GoldenValues()["distance_sweep_hme_before"];
  double last = 0, lowest = 1e9;
  for (const char* d : {"0.2", "0.46", "0.72", "0.98", "1.24", "1.5"}) {
    SetScenarioValue(&s, "scale.distance_mm", std::stod(d));
    const double hme = HmeBefore(Simulate(s)).hme;
    std::printf("[ measured ] distance %s mm: HME before %.6g deg\n", d, hme);
    EXPECT_GT(hme, last) << "at " << d << " mm";
    EXPECT_NEAR(hme, golden[d].get<double>(), 0.02 * golden[d].get<double>()) << d << " mm";
    last = hme;
    lowest = std::min(lowest, hme);
  }
  // About 0.1 to 10 electrical degrees across plausible parameters.
  EXPECT_LE(lowest, 0.1);
  EXPECT_GE(RunScenario("rotating_weak_field").before, 5.0);
}

// Issue 13's promise on the project's headline study: over amr_distance_sweep from 0.2 to 1.5 mm
// (14 distances) the compensator never makes the error worse (a point it cannot help is
// not_compensated, gain 0), the plain model gains 60% or more on average, and with the position
// model as a candidate (kept only where it wins on held-out data) 70% or more.
TEST(Physics, DistanceSweepIsNeverMadeWorseAndMeetsTheGainTargets) {
  const Scenario base =
      LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_distance_sweep.yaml");
  SweepAxis axis{"scale.distance_mm", {}};
  for (int i = 0; i < 14; ++i) axis.values.push_back(0.2 + 0.1 * i);
  for (const char* model : {"plain", "position"}) {
    Scenario s = base;
    s.model = model;
    const std::vector<SweepPoint> points = RunSweep(s, {axis}, 2);
    ASSERT_EQ(points.size(), 14u);
    double sum = 0;
    for (const SweepPoint& p : points) {
      std::printf("[ measured ] %s model, %.1f mm: HME %.4g -> %.4g deg, gain %.3f (%s)\n", model,
                  p.values[0], p.hme_before, p.hme_after, p.gain, p.status.c_str());
      ASSERT_TRUE(p.status == "ok" || p.status == "not_compensated")
          << model << " at " << p.values[0] << " mm: " << p.status;
      EXPECT_GE(p.gain, 0.0) << model << " model made the error worse at " << p.values[0] << " mm";
      EXPECT_LE(p.hme_after, p.hme_before) << model << " at " << p.values[0] << " mm";
      sum += p.gain;
    }
    EXPECT_GE(sum / 14, std::string(model) == "plain" ? 0.60 : 0.70) << model << " model";
  }
}

}  // namespace
}  // namespace xmr::sim
