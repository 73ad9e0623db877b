// The model-selection policy has one entry point (fitting/model_choice.h): `run` adds nothing to
// it but presentation, and its steps keep their documented order and vetoes.
#include "xmrsim/fitting/model_choice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

#include "tests/support/example_log.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::fitting {
namespace {
namespace cmp = xmr::compensator;

// `run` on a shipped scenario hands out exactly the model that ChooseModel gives for the same
// sweep, held-out half and lead, whichever steps the scenario takes (the veto only, the position
// model's choice among lengths, refinement).
TEST(ModelChoice, RunHandsOutWhatTheOneEntryPointChooses) {
  for (const char* name : {"amr_default", "tmr_position", "tmr_refined"}) {
    SCOPED_TRACE(name);
    const sim::Scenario s =
        io::LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
    sim::Simulation sim = sim::Simulate(s, {});
    const std::vector<double> cx = sim.calibration.x_deg, cy = sim.calibration.y_deg;
    const std::vector<double> vx = sim.validation.x_deg, vy = sim.validation.y_deg;
    const sim::RunReport r = sim::CalibrateAndCompensate(&sim);

    ModelChoiceOptions o;
    o.calibration = sim::CalibrationOptionsOf(s);
    o.mode = *o.calibration.mode;
    o.position = s.model == "position";
    o.modulation_order = s.modulation_order;
    o.refine = s.refine;
    o.selection.max_domains = s.max_domains;
    const size_t half = vx.size() / 2;
    const HeldOutLog h{"held-out half", "held-out motion", std::span(vx).first(half),
                       std::span(vy).first(half), cy};
    const ModelChoice c = ChooseModel(cx, cy, &h, o);
    ASSERT_TRUE(c.calibration.success);
    EXPECT_EQ(c.params.phi, r.final_params.phi);
    EXPECT_EQ(c.params.w, r.final_params.w);
    EXPECT_EQ(c.params.modulation, r.final_params.modulation);
    EXPECT_EQ(c.model, r.model_chosen);
    EXPECT_EQ(c.refined, r.refined);
    EXPECT_EQ(c.verified, r.verified);
    EXPECT_EQ(c.calibration.length, r.calibration.length);
    // The steps the scenario asks for, and only those.
    EXPECT_EQ(!c.candidates.empty(), o.position);
    EXPECT_EQ(c.refined, o.refine && c.calibration.compensable);
    EXPECT_EQ(c.verified, !c.refined && (c.compensates() || c.vetoed));
    // The lead (the calibration sweep) warms every held-out rating: rated from its first sample.
    if (c.verified) {
      EXPECT_TRUE(c.verification.start.warm);
      EXPECT_EQ(c.verification.start.first_rated, 0u);
      EXPECT_EQ(c.verification.start.lead, cx.size());
    }
  }
}

// The veto is the last step: a model that makes the held-out log worse is replaced by the
// identity with the calibration's lags, and the verdict names the held-out log. Here the
// held-out log is the sweep's motion with its hysteresis reversed (a leading loop), which any
// lagging model the sweep gives makes worse.
TEST(ModelChoice, AModelThatMakesTheHeldOutLogWorseEndsAsTheIdentity) {
  const testing::ExampleLog log = testing::MakeExampleLog({});
  std::vector<double> hy(log.val_y.size());
  for (size_t k = 0; k < hy.size(); ++k)
    hy[k] = cmp::WrapPositive(log.val_x[k] - cmp::WrapSymmetric(log.val_y[k] - log.val_x[k], 360.0),
                              360.0);
  ModelChoiceOptions o;
  o.calibration.num_domains = 4;
  const HeldOutLog h{"h.csv", "the held-out log h.csv", log.val_x, hy, {}};
  const ModelChoice plain = ChooseModel(log.cal_x, log.cal_y, nullptr, o);
  ASSERT_TRUE(plain.compensates());
  EXPECT_FALSE(plain.verified);  // nothing to verify on
  const ModelChoice c = ChooseModel(log.cal_x, log.cal_y, &h, o);
  ASSERT_TRUE(c.verified);
  EXPECT_TRUE(c.vetoed);
  EXPECT_FALSE(c.compensates());
  EXPECT_EQ(c.params.phi, plain.params.phi);
  EXPECT_FALSE(c.calibration.compensable);
  EXPECT_NE(c.calibration.verdict.find("the held-out log h.csv"), std::string::npos)
      << c.calibration.verdict;
  EXPECT_GT(c.verification.after.hme, c.verification.before.hme);
}

// The options that cannot be combined, and a held-out log that cannot be rated, are refused
// before any calibration, naming what is wrong.
TEST(ModelChoice, RefusesWhatItCannotRate) {
  const testing::ExampleLog log = testing::MakeExampleLog({});
  ModelChoiceOptions o;
  o.position = true;
  EXPECT_THROW(ChooseModel(log.cal_x, log.cal_y, nullptr, o), std::invalid_argument);
  o.refine = true;
  const HeldOutLog h{"h.csv", "the held-out log h.csv", log.val_x, log.val_y, {}};
  EXPECT_THROW(ChooseModel(log.cal_x, log.cal_y, &h, o), std::invalid_argument);
  o = {};
  const std::vector<double> up{0, 1, 2, 3, 4};  // one direction only: no HME
  const HeldOutLog one_way{"one_way.csv", "the held-out log one_way.csv", up, up, {}};
  try {
    ChooseModel(log.cal_x, log.cal_y, &one_way, o);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("one_way.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace xmr::fitting
