// Ceres refinement of the Lagging-domain parameters.
#include "xmrsim/fitting/refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "tests/support/example_log.h"
#include "tests/support/fixtures.h"
#include "tests/support/measured.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/motion.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::fitting {
namespace {

namespace cmp = xmr::compensator;

std::vector<double> Wrap(std::vector<double> v) {
  for (auto& x : v) x = cmp::WrapPositive(x, 360.0);
  return v;
}

Trace FromModel(const cmp::LaggingDomainParams& truth, const std::vector<double>& xu) {
  Trace t;
  t.x = Wrap(xu);
  t.y = testing::Forward(truth, t.x);
  return t;
}

TEST(Refine, RecoversLagsAndWeightsFromAPerturbedStart) {
  const auto truth = testing::TypicalTruth();
  std::vector<Trace> traces = {FromModel(truth, sim::CalibrationSweep(720, 360, 720, 0.1)),
                               FromModel(truth, sim::ValidationRun(360, 720, 0.1, 5, 30, 3))};
  cmp::LaggingDomainParams start = truth;
  for (size_t i = 0; i < start.phi.size(); ++i) {
    start.phi[i] *= 1.0 + (i % 2 ? 0.08 : -0.06);
    start.w[i] *= 1.0 + (i % 2 ? -0.15 : 0.2);
  }
  RefineOptions o;
  o.input = cmp::ModelInput::kReference;
  o.harmonics = 0;
  const RefineSummary r = Refine(start, traces, o);
  ASSERT_TRUE(r.success) << r.message;
  std::printf("[ measured ] %s", r.BriefReport().c_str());
  for (size_t i = 0; i < truth.phi.size(); ++i) {
    EXPECT_NEAR(r.params.phi[i], truth.phi[i], 1e-6 * truth.phi[i]) << i;
    EXPECT_NEAR(r.params.w[i], truth.w[i], 1e-6 * truth.w[i]) << i;
  }
  EXPECT_LT(r.final_cost, 1e-12 * r.initial_cost);
}

TEST(Refine, IsNeverWorseThanItsStart) {
  xmr::testing::ExampleLogOptions eo;
  eo.harmonic2_deg = 1.0;
  eo.noise_deg = 0.01;
  const auto log = xmr::testing::MakeExampleLog(eo);
  const std::vector<Trace> traces = {{log.cal_x, log.cal_y}};
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 8; ++trial) {
    cmp::LaggingDomainParams start{{}, {}, 360.0, {}};
    double phi = 0;
    for (int i = 0; i < 5; ++i) {
      phi += 0.5 + 3.0 * xmr::UnitFromBits(rng());
      start.phi.push_back(phi);
      start.w.push_back(0.1 * xmr::UnitFromBits(rng()) - 0.02);  // some negative
    }
    const RefineSummary r = Refine(start, traces, {});
    EXPECT_LE(r.final_cost, r.initial_cost) << trial;
  }
}

// Reports held-out HME gains of the paper's calibration and of the refined model, the selection
// on one held-out run and the report on another.
// Records both gains as KEY_paper_gain and KEY_refined_gain (docs/fitting.md quotes them).
void CompareOnOtherHysteresis(const char* what, const std::string& key, const Trace& cal,
                              const Trace& select, const Trace& report, double* paper_gain,
                              double* refined_gain) {
  cmp::CalibrationOptions po;
  po.num_domains = 4;
  SelectionOptions so;
  so.max_domains = 6;
  const SelectionSummary s = SelectAndRefine(cal, select, po, so);
  ASSERT_TRUE(s.success) << s.message;
  // The choice is never worse on held-out data than the paper's model or no compensation.
  EXPECT_LE(s.holdout_hme_chosen, s.holdout_hme_paper);
  EXPECT_LE(s.holdout_hme_chosen, s.holdout_hme_before);
  EXPECT_LE(s.holdout_hme_chosen, s.holdout_hme_refined);
  cmp::HmeOptions ho;
  auto gain = [&](const cmp::LaggingDomainParams& p) {
    std::vector<double> yc(report.y.size());
    cmp::CompensateLog(p, cmp::CompensationMode::kFeedOutput, report.y, yc, {});
    return cmp::Gain(cmp::ComputeHme(report.x, report.y, ho).hme,
                     cmp::ComputeHme(report.x, yc, ho).hme);
  };
  *paper_gain = gain(s.paper.params);
  *refined_gain = gain(s.refined.params);
  std::printf("[ measured ] %s: held-out gain paper %.2f%%, refined %.2f%% (N = %d, L = %.4g)\n",
              what, 100 * *paper_gain, 100 * *refined_gain, s.domains, s.length);
  testing::Measured(key + "_paper_gain", *paper_gain);
  testing::Measured(key + "_refined_gain", *refined_gain);
}

TEST(Refine, ImprovesOnAContinuousPrandtlIshlinskiiDensity) {
  // 200 plays with density rho(r) ~ r exp(-r / 3 deg), total weight 0.2.
  cmp::LaggingDomainParams truth{{}, {}, 360.0, {}};
  double norm = 0;
  for (int i = 1; i <= 200; ++i) norm += i * 0.1 * std::exp(-i * 0.1 / 3.0);
  for (int i = 1; i <= 200; ++i) {
    truth.phi.push_back(i * 0.1);
    truth.w.push_back(0.2 * i * 0.1 * std::exp(-i * 0.1 / 3.0) / norm);
  }
  const Trace cal = FromModel(truth, sim::CalibrationSweep(1440, 720, 1440, 0.25));
  const Trace sel = FromModel(truth, sim::ValidationRun(720, 1440, 0.25, 10, 30, 11));
  const Trace rep = FromModel(truth, sim::ValidationRun(720, 1440, 0.25, 10, 30, 12));
  double paper = 0, refined = 0;
  CompareOnOtherHysteresis("PI density", "pi_density", cal, sel, rep, &paper, &refined);
  EXPECT_GT(refined, paper);
}

// A Duhem-type model: the error relaxes exponentially, with travel, towards -dir e0.
Trace Duhem(const std::vector<double>& xu, double e0, double kappa) {
  Trace t;
  double e = 0;
  for (size_t k = 0; k < xu.size(); ++k) {
    if (k > 0) {
      const double dx = xu[k] - xu[k - 1];
      const double target = dx > 0 ? -e0 : (dx < 0 ? e0 : e);
      e = target + (e - target) * std::exp(-kappa * std::abs(dx));
    }
    t.x.push_back(cmp::WrapPositive(xu[k], 360.0));
    t.y.push_back(cmp::WrapPositive(xu[k] + e, 360.0));
  }
  return t;
}

TEST(Refine, ImprovesOnADuhemModel) {
  const double e0 = 0.4, kappa = 0.15;
  const Trace cal = Duhem(sim::CalibrationSweep(1440, 720, 1440, 0.25), e0, kappa);
  const Trace sel = Duhem(sim::ValidationRun(720, 1440, 0.25, 10, 30, 21), e0, kappa);
  const Trace rep = Duhem(sim::ValidationRun(720, 1440, 0.25, 10, 30, 22), e0, kappa);
  double paper = 0, refined = 0;
  CompareOnOtherHysteresis("Duhem", "duhem", cal, sel, rep, &paper, &refined);
  EXPECT_GT(refined, paper);
}

// The refinement on simulated TMR junctions, held out. On the disc's rim lagging by
// Stoner-Wohlfarth switching alone (no wall motion) the refined model gains more than the
// paper's. With the shipped walls (tmr_default) the rim reverses at asin(H_p/H) past its hard
// axis wherever it points, a loop the paper's equal-spaced model already fits: the refined model
// gains no more there, and the selection (checked in CompareOnOtherHysteresis) never does worse
// on held-out data than the paper's model.
TEST(Refine, ImprovesOnTheSimulatedTmrScenario) {
  for (const double hp_mT : {0.0, 0.5}) {
    sim::Scenario s =
        xmr::io::LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/tmr_default.yaml");
    sim::SetScenarioValue(&s, "film.wall_propagation_mT", hp_mT);
    const sim::Simulation run = sim::Simulate(s);
    const Trace cal{run.calibration.x_deg, run.calibration.y_deg};
    const size_t half = run.validation.x_deg.size() / 2;
    const Trace sel{{run.validation.x_deg.begin(), run.validation.x_deg.begin() + half},
                    {run.validation.y_deg.begin(), run.validation.y_deg.begin() + half}};
    const Trace rep{{run.validation.x_deg.begin() + half, run.validation.x_deg.end()},
                    {run.validation.y_deg.begin() + half, run.validation.y_deg.end()}};
    double paper = 0, refined = 0;
    CompareOnOtherHysteresis(hp_mT > 0 ? "tmr_default" : "tmr_default without walls",
                             hp_mT > 0 ? "walls" : "no_walls", cal, sel, rep, &paper, &refined);
    if (hp_mT == 0) {
      EXPECT_GT(refined, paper);
    }
    EXPECT_GT(paper, 0.5) << hp_mT;
  }
}

// Held out on a log without hysteresis, every model only adds error: the selection chooses no
// compensation (the identity), not the least bad of the fitted models.
TEST(Selection, ChoosesNoCompensationWhenEveryModelHurtsOnHeldOutData) {
  xmr::testing::ExampleLogOptions eo;
  eo.harmonic2_deg = 0.2;
  eo.noise_deg = 0.002;
  const auto log = xmr::testing::MakeExampleLog(eo);
  xmr::testing::ExampleLogOptions flat = eo;
  flat.truth.w = {0.0, 0.0, 0.0, 0.0};
  flat.seed = 9;
  const auto held = xmr::testing::MakeExampleLog(flat);
  cmp::CalibrationOptions po;
  po.num_domains = 4;
  SelectionOptions so;
  so.max_domains = 2;
  const SelectionSummary s =
      SelectAndRefine({log.cal_x, log.cal_y}, {held.val_x, held.val_y}, po, so);
  ASSERT_TRUE(s.success) << s.message;
  EXPECT_GT(s.holdout_hme_paper, s.holdout_hme_before);
  EXPECT_EQ(s.choice, Choice::kNone) << s.BriefReport();
  for (double w : s.chosen.w) EXPECT_EQ(w, 0.0);
  EXPECT_EQ(s.holdout_hme_chosen, s.holdout_hme_before);
  // Held out on the same hysteresis, a model is chosen.
  const SelectionSummary t =
      SelectAndRefine({log.cal_x, log.cal_y}, {log.val_x, log.val_y}, po, so);
  ASSERT_TRUE(t.success) << t.message;
  EXPECT_NE(t.choice, Choice::kNone) << t.BriefReport();
  EXPECT_LT(t.holdout_hme_chosen, 0.2 * t.holdout_hme_before);
}

TEST(Refine, RejectsBadInputWithAMessage) {
  const auto truth = testing::TypicalTruth();
  EXPECT_FALSE(Refine(truth, {}, {}).success);
  const std::vector<Trace> bad = {{{1, 2, 3}, {1, 2}}};
  EXPECT_NE(Refine(truth, bad, {}).message.find("same length"), std::string::npos);
}

}  // namespace
}  // namespace xmr::fitting
