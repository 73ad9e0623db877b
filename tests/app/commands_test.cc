// The subcommands called as library functions (what the command line runs after parsing).
#include "xmrsim/app/commands.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "tests/support/example_log.h"
#include "tests/support/fixtures.h"
#include "tests/support/measured.h"
#include "xmrsim/app/sweep_checkpoint.h"
#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/fitting/model_choice.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/sim/motion.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::app {
namespace {

namespace fs = std::filesystem;
namespace cmp = xmr::compensator;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `compensate` takes the blocked batch path for long logs; its file is the per-sample one, byte
// for byte, on one thread and on several.
TEST(Commands, CompensateWritesTheSameFileOnTheBatchPath) {
  const fs::path dir = fs::temp_directory_path() / ("xmr_cmd_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::ExampleLogOptions o;
  o.harmonic2_deg = 0.2;
  o.noise_deg = 0.002;
  o.step_deg = 0.05;
  o.validation_moves = 60;  // several blocks of the batch path on every thread count
  const auto log = testing::MakeExampleLog(o);
  ASSERT_GT(log.val_y.size(), 20000u);
  {
    std::ofstream f(dir / "val.csv");
    f << "x,y\n";
    for (size_t k = 0; k < log.val_x.size(); ++k)
      f << FormatDouble(log.val_x[k]) << "," << FormatDouble(log.val_y[k]) << "\n";
  }
  io::StoredParams sp;
  sp.params = testing::TypicalTruth();
  sp.length = 14.0;
  {
    std::ofstream f(dir / "params.json");
    f << io::ParamsToJson(sp, nullptr);
  }
  std::ostringstream msg;
  std::string reference;
  for (const auto& [threads, min_batch] :
       std::vector<std::pair<int, size_t>>{{1, SIZE_MAX}, {1, 1}, {2, 1}, {3, 1000}}) {
    CompensateCommand c;
    c.input = (dir / "val.csv").string();
    c.params = (dir / "params.json").string();
    c.output = (dir / ("out_" + std::to_string(threads) + "_" + std::to_string(min_batch) + ".csv"))
                   .string();
    c.threads = threads;
    c.batch_min_samples = min_batch;
    ASSERT_EQ(RunCompensate(c, msg), 0);
    const std::string text = Slurp(c.output);
    if (reference.empty()) {
      reference = text;  // the per-sample path
      EXPECT_GT(reference.size(), 500000u);
    } else {
      EXPECT_TRUE(text == reference) << "threads " << threads << ", min batch " << min_batch;
    }
  }
  fs::remove_all(dir);
}

// A held-out log that starts magnetized is rated from a warm state (compensator/held_out.h): the
// same selection of N and L, and within 1 point the same verification gain, whether the film
// arrived saturated up, saturated down or demagnetized; and that gain is within 1 point of the
// gain rated after the first period, where no start transient is left.
namespace held_out {

// A smooth 12-domain truth (a film-like density of lags) with noise.
cmp::LaggingDomainParams Truth() {
  cmp::LaggingDomainParams p;
  p.period = 360.0;
  for (int i = 1; i <= 12; ++i) {
    p.phi.push_back(3.3 * i);
    p.w.push_back(0.012 * std::exp(-i / 6.0));
  }
  return p;
}

std::vector<double> Noisy(std::vector<double> y, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 0.002);
  for (auto& v : y) v = cmp::WrapPositive(v + n(rng), 360.0);
  return y;
}

// The truth run over prefix + log from neutral; the prefix's output is dropped.
LogArrays HeldOut(const std::vector<double>& prefix, const std::vector<double>& log,
                  const std::string& name) {
  std::vector<double> all(prefix);
  all.insert(all.end(), log.begin(), log.end());
  const std::vector<double> y = Noisy(testing::Forward(Truth(), all), 99);
  LogArrays a;
  a.name = name;
  for (size_t k = prefix.size(); k < all.size(); ++k) {
    a.x.push_back(cmp::WrapPositive(all[k], 360.0));
    a.y.push_back(y[k]);
  }
  a.where = [name](size_t k) { return name + ": sample " + std::to_string(k); };
  return a;
}

// The calibration sweep of the truth, with its noise.
LogArrays Sweep() {
  const std::vector<double> xs = sim::CalibrationSweep(400, 700, 400, 0.2);
  LogArrays sweep;
  sweep.name = "sweep";
  const std::vector<double> ys = Noisy(testing::Forward(Truth(), xs), 7);
  for (size_t k = 0; k < xs.size(); ++k) {
    sweep.x.push_back(cmp::WrapPositive(xs[k], 360.0));
    sweep.y.push_back(ys[k]);
  }
  sweep.where = [](size_t k) { return "sweep: sample " + std::to_string(k); };
  return sweep;
}

}  // namespace held_out

// `calibrate` (and the Python module, which calls the same CalibrateLogs) hands out exactly what
// the one entry point of the selection policy (fitting/model_choice.h) chooses on the same
// sweep and held-out log, for the plain model with its veto and for the position model.
TEST(Commands, CalibrateHandsOutWhatTheOneEntryPointChooses) {
  using namespace held_out;
  const LogArrays sweep = Sweep();
  const LogArrays hold = HeldOut({}, sim::ValidationRun(1000, 2440, 0.2, 20, 40, 3), "hold.csv");
  for (const std::string model : {"plain", "position"}) {
    SCOPED_TRACE(model);
    CalibrateCommand c;
    c.input = "sweep";
    c.holdout = hold.name;
    c.model = model;
    const io::StoredParams cli =
        io::ParseParamsJson(CalibrateLogs(c, sweep, &hold).params_json, "p.json");
    fitting::ModelChoiceOptions o;
    o.calibration.num_domains = 0;  // the CLI's defaults: auto N, detected L, auto common mode
    o.calibration.common_mode_periods = 0;
    o.mode = cmp::CompensationMode::kFeedOutput;
    o.position = model == "position";
    const fitting::HeldOutLog h{"hold.csv", "the held-out log hold.csv", hold.x, hold.y, {}};
    const fitting::ModelChoice mc = fitting::ChooseModel(sweep.x, sweep.y, &h, o);
    EXPECT_EQ(cli.params.phi, mc.params.phi);
    EXPECT_EQ(cli.params.w, mc.params.w);
    EXPECT_EQ(cli.params.modulation, mc.params.modulation);
    EXPECT_TRUE(mc.compensates());
  }
}

TEST(Commands, HeldOutLogsThatStartMagnetizedAreRatedFromAWarmState) {
  using namespace held_out;
  const LogArrays sweep = Sweep();
  const std::vector<double> log = sim::ValidationRun(1000, 2440, 0.2, 20, 40, 3);
  const double x0 = log.front();
  std::vector<double> up, down, demag;
  for (double v = x0 - 200; v < x0; v += 0.2) up.push_back(v);
  for (double v = x0 + 200; v > x0; v -= 0.2) down.push_back(v);
  for (int c = 0; c < 40; ++c) {  // a decaying oscillation about x0: the demagnetizing sweep
    const double a = 200.0 * (1.0 - c / 40.0);
    for (double v = x0; v < x0 + a; v += 0.2) demag.push_back(v);
    for (double v = x0 + a; v > x0 - a; v -= 0.2) demag.push_back(v);
    for (double v = x0 - a; v < x0; v += 0.2) demag.push_back(v);
  }
  struct Out {
    double gain, gain_after_first_period, gain_cold;
    int n;
    double length;
  };
  auto run = [&](const LogArrays& hold, bool refine) {
    CalibrateCommand c;
    c.input = "sweep";
    c.holdout = hold.name;
    c.domains = 5;
    c.refine = refine;
    c.max_domains = refine ? 4 : 0;
    const CalibrationOutcome r = CalibrateLogs(c, sweep, &hold);
    const auto j = nlohmann::json::parse(r.params_json);
    const io::StoredParams sp = io::ParseParamsJson(r.params_json, "p.json");
    Out o{};
    if (refine) {
      o.n = j["refinement"]["domains"].get<int>();
      o.length = j["refinement"]["length"].get<double>();
    } else {
      o.gain = j["verification"]["gain"].get<double>();
      EXPECT_NE(j["verification"]["start"].get<std::string>().find("warm"), std::string::npos);
    }
    // The gain after the first period of travel: no trace of the start left.
    std::vector<double> yc(hold.y.size());
    cmp::CompensateLog(sp.params, sp.mode, hold.y, yc, {});
    const cmp::WarmStart one = cmp::FindWarmStart(hold.x, 360.0, 360.0);
    cmp::HmeOptions ho;
    o.gain_after_first_period = cmp::Gain(cmp::HmeFrom(hold.x, hold.y, one.first_rated, ho).hme,
                                          cmp::HmeFrom(hold.x, yc, one.first_rated, ho).hme);
    // Rated cold, the whole log from a neutral model state: what the start transient costs.
    o.gain_cold =
        cmp::Gain(cmp::ComputeHme(hold.x, hold.y, ho).hme, cmp::ComputeHme(hold.x, yc, ho).hme);
    return o;
  };
  const LogArrays logs[] = {HeldOut(up, log, "up.csv"), HeldOut(down, log, "down.csv"),
                            HeldOut(demag, log, "demag.csv")};
  std::vector<Out> plain, refined;
  for (const LogArrays& h : logs) {
    plain.push_back(run(h, false));
    refined.push_back(run(h, true));
    std::printf(
        "[ measured ] %s: verification gain %.2f %% (after the first period %.2f %%, "
        "rated cold %.2f %%); refine chose N = %d, L = %.4g\n",
        h.name.c_str(), 100 * plain.back().gain, 100 * plain.back().gain_after_first_period,
        100 * plain.back().gain_cold, refined.back().n, refined.back().length);
  }
  // The premise: rated cold, the magnetized starts read far lower than they are.
  EXPECT_LT(plain[0].gain_cold, plain[0].gain - 0.05);
  EXPECT_LT(plain[1].gain_cold, plain[1].gain - 0.05);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(plain[i].gain, plain[2].gain, 0.01) << logs[i].name;
    EXPECT_NEAR(plain[i].gain, plain[i].gain_after_first_period, 0.01) << logs[i].name;
    EXPECT_EQ(refined[i].n, refined[2].n) << logs[i].name;
    EXPECT_DOUBLE_EQ(refined[i].length, refined[2].length) << logs[i].name;
  }
}

// Hysteresis of other mechanisms than play operators, from generators written here: the
// product's path (calibrate with a held-out log, then compensate an independent log from its
// own start) never makes a log worse than uncompensated: it compensates, or it refuses.
namespace foreign {

using Generator = std::function<std::vector<double>(const std::vector<double>&)>;

// A Preisach model of relays at centre c and half-width r (up at x >= c + r, down at x <= c - r)
// with a density over (r, c); the output is x plus `gain` times the weighted mean of the relays.
Generator Preisach(std::function<double(double r, double c)> density, double gain) {
  return [=](const std::vector<double>& x) {
    struct Relay {
      double c, r, mu;
      double s;
    };
    std::vector<Relay> relays;
    double total = 0;
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 70; ++j) {
        const double r = 0.5 + i, c = -20 + 2.0 * j, mu = density(r, c);
        relays.push_back({c, r, mu, -1.0});
        total += mu;
      }
    std::vector<double> y(x.size());
    for (size_t k = 0; k < x.size(); ++k) {
      double p = 0;
      for (auto& h : relays) {
        if (x[k] >= h.c + h.r) h.s = 1.0;
        if (x[k] <= h.c - h.r) h.s = -1.0;
        p += h.mu * h.s;
      }
      y[k] = x[k] + gain * p / total;
    }
    return y;
  };
}

// Bouc-Wen (rate-independent, n = 1): dz = A dx - beta |dx| z - gamma dx |z|; y = x + z.
Generator BoucWen(double a, double beta, double gamma) {
  return [=](const std::vector<double>& x) {
    std::vector<double> y(x.size());
    double z = 0;
    for (size_t k = 0; k < x.size(); ++k) {
      if (k > 0) {
        const double dx = (x[k] - x[k - 1]) / 8.0;
        for (int i = 0; i < 8; ++i)
          z += a * dx - beta * std::abs(dx) * z - gamma * dx * std::abs(z);
      }
      y[k] = x[k] + z;
    }
    return y;
  };
}

// Jiles-Atherton on H = x - 50 (Ms 1, a 8, k 6, alpha 0.002, c 0.2), the standard guard that
// the irreversible part never moves against the field; y = x + 3 M.
Generator JilesAtherton() {
  return [](const std::vector<double>& x) {
    const double ms = 1, a = 8, k = 6, alpha = 0.002, c = 0.2;
    auto man = [&](double he) {
      const double t = he / a;
      return ms * (std::abs(t) < 1e-4 ? t / 3 : 1 / std::tanh(t) - 1 / t);
    };
    std::vector<double> y(x.size());
    double m = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      if (i > 0) {
        const int sub = 16;
        const double dh = (x[i] - x[i - 1]) / sub;
        for (int j = 0; j < sub; ++j) {
          const double h = x[i - 1] - 50 + j * dh, delta = dh > 0 ? 1 : -1;
          const double d = man(h + alpha * m) - m;
          double irr = d / (delta * k - alpha * d);
          if (irr * dh < 0 || d * delta < 0) irr = 0;
          const double dman = (man(h + 1e-3 + alpha * m) - man(h - 1e-3 + alpha * m)) / 2e-3;
          m += ((1 - c) * irr + c * dman) * dh;
        }
      }
      y[i] = x[i] + 3 * m;
    }
    return y;
  };
}

// Play operators with what real logs carry: noise, a slow drift of the output, stops (the
// reference at rest for a while) and minor loops in the motion.
Generator PlayWithNoiseDriftAndStops(uint64_t seed) {
  return [=](const std::vector<double>& x) {
    cmp::LaggingDomainParams p{{2, 5, 9, 14}, {0.05, 0.04, 0.03, 0.02}, 0.0, {}};
    std::vector<double> y = testing::Forward(p, x);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0.0, 0.01);
    for (size_t k = 0; k < y.size(); ++k)
      y[k] += n(rng) + 0.1 * static_cast<double>(k) / static_cast<double>(y.size());
    return y;
  };
}

// A motion with stops: every 500th sample held for 200 samples.
std::vector<double> WithStops(const std::vector<double>& x) {
  std::vector<double> out;
  for (size_t k = 0; k < x.size(); ++k) {
    out.push_back(x[k]);
    if (k % 500 == 499) out.insert(out.end(), 200, x[k]);
  }
  return out;
}

LogArrays Log(const std::string& name, const std::vector<double>& x, const Generator& g) {
  LogArrays a;
  a.name = name;
  a.x = x;
  a.y = g(x);
  a.where = [name](size_t k) { return name + ": sample " + std::to_string(k); };
  return a;
}

}  // namespace foreign

TEST(Commands, ForeignHysteresisIsCompensatedOrRefusedNeverMadeWorse) {
  using namespace foreign;
  auto gauss = [](double m, double s) {
    return [=](double v) { return std::exp(-0.5 * (v - m) * (v - m) / (s * s)); };
  };
  auto lorentz = [](double m, double g) {
    return [=](double v) { return 1.0 / (1.0 + (v - m) * (v - m) / (g * g)); };
  };
  const auto gr = gauss(6, 3), gc = gauss(50, 25);
  const auto lr = lorentz(6, 3), lc = lorentz(50, 20);
  struct Class {
    std::string name, key;  // key: the prefix of the numbers it records (docs/compensator.md)
    Generator g;
  };
  const std::vector<Class> classes = {
      {"Preisach, Gaussian density", "preisach_gaussian",
       Preisach([=](double r, double c) { return gr(r) * gc(c); }, 4)},
      {"Preisach, Lorentzian density", "preisach_lorentzian",
       Preisach([=](double r, double c) { return lr(r) * lc(c); }, 4)},
      {"Bouc-Wen", "bouc_wen", BoucWen(0.3, 0.08, 0.02)},
      {"Jiles-Atherton", "jiles_atherton", JilesAtherton()},
      {"play operators with noise, drift and stops", "play", PlayWithNoiseDriftAndStops(4)}};
  const std::vector<double> sweep_x = sim::CalibrationSweep(0, 100, 0, 0.05);
  // Held out and independent: random moves of 2-60 units, many of them minor loops.
  const std::vector<double> hold_x = WithStops(sim::ValidationRun(0, 100, 0.05, 2, 60, 21));
  const std::vector<double> test_x = WithStops(sim::ValidationRun(0, 100, 0.05, 2, 60, 22));
  for (const auto& [name, key, g] : classes) {
    const LogArrays sweep = Log("sweep", sweep_x, g), hold = Log("hold", hold_x, g),
                    test = Log("test", test_x, g);
    CalibrateCommand c;
    c.input = "sweep";
    c.holdout = "hold";
    c.format.unit = "none";
    CalibrationOutcome r;
    try {
      r = CalibrateLogs(c, sweep, &hold);
    } catch (const xmr::NotCalibratable& e) {  // refused outright: nothing handed out
      std::printf("[ measured ] %s: not calibratable (%s)\n", name.c_str(), e.what());
      testing::Measured(key + "_compensable", 0);
      continue;
    }
    const io::StoredParams sp = io::ParseParamsJson(r.params_json, "p.json");
    const auto pj = nlohmann::json::parse(r.params_json);
    testing::Measured(key + "_compensable", r.compensable ? 1 : 0);
    testing::Measured(key + "_leading", pj["calibration"].value("loop", "") == "leading" ? 1 : 0);
    if (pj["calibration"]["self_check"].is_object())
      testing::Measured(key + "_self_check_gain",
                        pj["calibration"]["self_check"]["gain"].get<double>());
    if (pj.contains("verification")) {
      testing::Measured(key + "_held_out_gain", pj["verification"]["gain"].get<double>());
      std::printf("[ measured ] %s: held-out verification gain %.1f %%, self-check %.1f %%\n",
                  name.c_str(), 100 * pj["verification"]["gain"].get<double>(),
                  pj["calibration"]["self_check"].is_object()
                      ? 100 * pj["calibration"]["self_check"]["gain"].get<double>()
                      : NAN);
    }
    // The independent log compensated from its own start, as `compensate` does by default.
    const cmp::InitialStateChoice start =
        cmp::InferInitialState(sp.params, sp.mode, test.x, test.y);
    std::vector<double> yc(test.y.size());
    cmp::CompensateLog(sp.params, sp.mode, test.y, yc, {}, start.state);
    const cmp::WarmStart warm =
        cmp::FindWarmStart(test.y, 0.0, cmp::ForgettingTravel(sp.params, sp.mode));
    cmp::HmeOptions ho;
    ho.period = 0;
    const double before = cmp::HmeFrom(test.x, test.y, warm.first_rated, ho).hme;
    const double after = cmp::HmeFrom(test.x, yc, warm.first_rated, ho).hme;
    const double whole_before = cmp::ComputeHme(test.x, test.y, ho).hme;
    const double whole_after = cmp::ComputeHme(test.x, yc, ho).hme;
    std::printf(
        "[ measured ] %s: %s, N = %d; independent log: gain %.1f %% warm, %.1f %% whole "
        "(HME %.4g -> %.4g)\n",
        name.c_str(), r.compensable ? "compensated" : ("refused: " + r.verdict).c_str(),
        sp.params.num_domains(), 100 * cmp::Gain(before, after),
        100 * cmp::Gain(whole_before, whole_after), whole_before, whole_after);
    testing::Measured(key + "_independent_gain", cmp::Gain(before, after));
    EXPECT_LE(after, before) << name;
    EXPECT_LE(whole_after, whole_before) << name;
  }
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

// A checkpoint line is one cell per field: a status with a comma or a control character (a
// hand-edited or foreign checkpoint) is refused on --resume, naming the file and line, and a
// status the sweep writes itself is made one printable cell first.
TEST(SweepCheckpoint, AStatusIsOnePrintableCell) {
  const std::vector<sim::SweepAxis> axes{{"scale.distance_mm", {1.0, 2.0}}};
  sim::SweepPoint p;
  p.status = "error: a, b\r\n\x1b[31m";
  const std::string line = PointLine(1, p);
  std::map<size_t, sim::SweepPoint> points;
  ParsePointLines(line, "ckpt.csv", 1, axes, 2, &points);
  ASSERT_EQ(points.count(1), 1u);
  EXPECT_EQ(points[1].status, "error: a; b;;?[31m");
  for (const std::string bad : {"ok,extra,cells", "ok\r", "oops"}) {
    sim::SweepPoint q;
    std::string l = PointLine(0, q);
    l = l.substr(0, l.rfind(',') + 1) + bad + "\n";
    try {
      ParsePointLines(l, "ckpt.csv", 1, axes, 2, &points);
      ADD_FAILURE() << "accepted status '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("ckpt.csv:2: status"), std::string::npos) << e.what();
    }
  }
}

// The definition hash covers what the sweep reads, by content: the same trajectory file name
// with other samples is another sweep.
TEST(SweepCheckpoint, TheDefinitionCoversTheTrajectorysContent) {
  sim::Scenario a = sim::DefaultScenario();
  a.validation.trajectory_deg = {0.0, 10.0, 20.0};
  sim::Scenario b = a;
  b.validation.trajectory_deg[2] = 20.5;
  const std::vector<sim::SweepAxis> axes{{"scale.distance_mm", {1.0, 2.0}}};
  EXPECT_NE(DefinitionHash(a, axes), DefinitionHash(b, axes));
  EXPECT_EQ(DefinitionHash(a, axes), DefinitionHash(a, axes));
}

}  // namespace
}  // namespace xmr::app
