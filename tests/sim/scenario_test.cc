// Scenario files: every bad input names the file, line and key; simulations are deterministic
// and their HDF5 datasets readable by Debian's h5py.
#include "xmrsim/sim/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "tests/support/amr_sensor.h"
#include "tests/support/hard_fraction_film.h"
#include "xmrsim/common/errors.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/motion.h"
#include "xmrsim/sim/pipeline.h"

namespace xmr::sim {
using namespace xmr::io;
namespace {

std::string Error(const std::string& yaml) {
  try {
    ParseScenario(yaml, "s.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

// Suggestions search every section, by the edit distance of the whole key or of its last part:
// a key under the wrong section and a dropped character find their key; a name nothing is close
// to gets no guess.
TEST(Scenario, SuggestionsSearchEverySection) {
  EXPECT_EQ(Error("film:\n  distance_mm: 1.0\n"),
            "s.yaml:2: unknown key 'film.distance_mm' (did you mean 'scale.distance_mm'?)");
  // A key given twice, at any level, is refused with both lines: YAML would let the later win.
  EXPECT_EQ(Error("scale:\n  distance_mm: 1\nfilm:\n  width_um: 20\nscale:\n  distance_mm: 2\n"),
            "s.yaml:5: key 'scale' given twice (first at line 1); expected each key once (the "
            "later would silently win)");
  EXPECT_EQ(Error("film:\n  width_um: 20\n  width_um: 30\n"),
            "s.yaml:3: key 'film.width_um' given twice (first at line 2); expected each key once "
            "(the later would silently win)");
  EXPECT_EQ(Error("film:\n  hardgrains: 8\n"),
            "s.yaml:2: unknown key 'film.hardgrains' (did you mean 'film.hard_grains'?)");
  EXPECT_EQ(Error("compensator:\n  domain: 4\n"),
            "s.yaml:2: unknown key 'compensator.domain' (did you mean 'compensator.domains'?)");
  EXPECT_EQ(Error("scale:\n  nope: 1\n"), "s.yaml:2: unknown key 'scale.nope'");
}

// The schema holds the calibration's own limits: compensator.filter 100001 is refused as the
// key it is (status 2), not later as a failed calibration (status 1).
TEST(Scenario, TheSchemaHoldsTheCalibrationsLimits) {
  EXPECT_EQ(Error("compensator:\n  filter: 100001\n"),
            "s.yaml:2: key 'compensator.filter' = 100001; expected a whole number from 0 to "
            "100000");
}

TEST(Scenario, BadInputNamesFileLineAndKey) {
  EXPECT_EQ(Error("scale:\n  distance_m: 0.5\n"),
            "s.yaml:2: unknown key 'scale.distance_m' (did you mean 'scale.distance_mm'?)");
  EXPECT_EQ(Error("scale:\n  distance_mm: -0.5\n"),
            "s.yaml:2: key 'scale.distance_mm' = -0.5; expected > 0 and <= 50");
  EXPECT_EQ(Error("film:\n  grains: many\n"),
            "s.yaml:2: key 'film.grains': 'many' is not a finite number");
  EXPECT_EQ(Error("sensor: gmr\n"), "s.yaml:1: key 'sensor' = gmr; expected one of amr, tmr");
  EXPECT_EQ(
      Error("motion:\n  validation:\n    moves: 0\n"),
      "s.yaml:3: key 'motion.validation.moves' = 0; expected a whole number from 1 to 100000");
  EXPECT_EQ(Error(""), "s.yaml: empty scenario; expected a map of keys (see scenarios/README.md)");
  EXPECT_NE(Error("scale: [1, 2\n").find("s.yaml:"), std::string::npos);
}

// Motion arithmetic is checked 64-bit: counts that do not fit are refused, not wrapped (an int
// overflow segfaulted; a float-to-int cast gave 4 samples of 10 m jumps with exit 0).
TEST(Motion, CountsThatDoNotFitAreRefused) {
  EXPECT_THROW(CalibrationSweep(0, 1e6, 0, 1e-9), std::invalid_argument);  // 2e15 > 2^40
  EXPECT_THROW(ValidationRun(0, 1e6, 1e-300, 1.0, 3, 1), std::invalid_argument);
  EXPECT_EQ(StepsOver(10.0, 1.0, "t"), 10);
  EXPECT_EQ(StepsOver(0.0, 1.0, "t"), 1);
  EXPECT_THROW(StepsOver(1.0, 0.0, "t"), std::invalid_argument);  // inf steps
  Scenario s = DefaultScenario();
  s.validation.profile = MotionProfile::kConstant;
  s.validation.step_deg = 1e-300;
  EXPECT_THROW(MotionOf(s, HUGE_VAL), std::invalid_argument);
  s.validation.profile = MotionProfile::kSinusoidal;
  s.validation.step_deg = 1e-6;
  s.validation.cycles = 100000;
  EXPECT_THROW(MotionOf(s, HUGE_VAL), std::invalid_argument);
}

// Time is the travel times seconds per degree, summed without drift: along the first leg of the
// calibration sweep, t_k = |x_k - x_0| s/deg to a few ulps (a plain running sum drifts by one
// rounding per sample).
TEST(Motion, TimeDoesNotDriftAlongAMove) {
  Scenario s = DefaultScenario();
  s.calibration.step_deg = 360.0 / 7001.0;  // 43k steps that are not binary fractions
  const MotionSamples m = MotionOf(s);
  const double s_per_deg = s.period_length_m() / (360.0 * s.speed_m_per_s);
  double worst = 0;
  for (size_t k = 1; k < m.calibration / 2; ++k) {
    const double exact = std::abs(m.x_el_deg[k] - m.x_el_deg[0]) * s_per_deg;
    worst = std::max(worst, std::abs(m.time_s[k] - exact) / exact);
  }
  EXPECT_LT(worst, 1e-15);
}

TEST(Scenario, ResolvedYamlRoundTrips) {
  Scenario s = ParseScenario("scale:\n  distance_mm: 1.25\nfilm:\n  grains: 12\n", "s.yaml");
  EXPECT_DOUBLE_EQ(s.head.distance_m, 1.25e-3);
  const Scenario t = ParseScenario(ScenarioToYaml(s), "resolved");
  EXPECT_EQ(ScenarioToYaml(t), ScenarioToYaml(s));
  SetScenarioValue(&s, "scale.distance_mm", 0.4);
  EXPECT_DOUBLE_EQ(s.head.distance_m, 0.4e-3);
  EXPECT_THROW(SetScenarioValue(&s, "scale.nope", 1), std::invalid_argument);
}

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Simulation, SameScenarioAndSeedGiveABitIdenticalFile) {
  const Scenario s =
      ParseScenario(testing::HardFractionFilm({{"grains", "8"}}) +
                        "motion:\n  calibration:\n    span_periods: 1\n    step_deg: 6\n"
                        "  validation:\n    span_periods: 1\n    step_deg: 6\n    moves: 3\n    "
                        "min_move_deg: 30\n",
                    "small.yaml");
  const auto dir =
      std::filesystem::temp_directory_path() / ("xmr_h5_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string a = (dir / "a.h5").string(), b = (dir / "b.h5").string();
  WriteSimulationHdf5(a, Simulate(s), false);
  // A second later: HDF5 object timestamps (whole seconds) would show up as a difference.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteSimulationHdf5(b, Simulate(s), false);
  const std::string fa = Slurp(a), fb = Slurp(b);
  ASSERT_EQ(fa.size(), fb.size());
  size_t first = 0;
  while (first < fa.size() && fa[first] == fb[first]) ++first;
  EXPECT_EQ(first, fa.size()) << "the files first differ at byte " << first << " of " << fa.size();
  EXPECT_THROW(WriteSimulationHdf5(a, Simulate(s), false), std::invalid_argument);  // exists: kept
  const Hdf5Log log = ReadHdf5Segment(a, "validation");
  EXPECT_GT(log.x.size(), 10u);
  // A truncated copy is refused with an error naming it.
  const std::string cut = (dir / "cut.h5").string();
  std::ofstream(cut, std::ios::binary).write(fa.data(), 100);
  EXPECT_THROW(ReadHdf5Segment(cut, "validation"), IoError);
  // Streamed into the file chunk by chunk, on any number of threads: the same file.
  const std::string c = (dir / "c.h5").string(), d = (dir / "d.h5").string();
  SimulateOptions one, two;
  one.chunk = 7;
  two.encoder.threads = 2;
  SimulateToHdf5(c, s, false, one);
  SimulateToHdf5(d, s, false, two);
  EXPECT_EQ(Slurp(c), Slurp(d));
  EXPECT_EQ(ReadHdf5Segment(c, "validation").y, Simulate(s).validation.y_deg);
  EXPECT_TRUE(ReadHdf5Segment(c, "validation").y_comp.empty());  // nothing compensated
  // Debian's h5py reads it, with units on every dataset.
  if (std::filesystem::exists("/usr/bin/python3")) {
    const std::string cmd =
        "/usr/bin/python3 -c \"import h5py,sys; f=h5py.File(sys.argv[1],'r'); "
        "g=f['validation']; assert g['x'].attrs['units']=='deg'; "
        "assert isinstance(f.attrs['scenario'], str) and int(f.attrs['seed'])==1; "
        "assert f.attrs['seed'].dtype.kind=='u'; "
        "assert g['y'].compression=='gzip' and g['y'].shuffle and g['y'].chunks; "
        "assert [list(d.keys()) for d in g['y'].dims]==[['time']]; "
        "assert g['position'].attrs['units']=='m'; "
        "assert g['field'].shape[1]==3 and g['signals'].shape[1]==2; "
        "assert g['magnetization_angle'].shape==(g['x'].shape[0],1); "
        "assert 'film 0: elements 0,1,2,3,4,5,6,7' in "
        "str(g['magnetization_angle'].attrs['films']); "
        "assert 0.5<g['amplitude_ratio'][0]<1.01 and 0<g['film_saturation'][0]<=1; "
        "assert 'scenario' in f.attrs and 'seed' in f.attrs\" " +
        a;
    const int rc = std::system(cmd.c_str());
    if (rc != 0 && std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0)
      GTEST_SKIP() << "no h5py";
    EXPECT_EQ(rc, 0);
    // h5dump (hdf5-tools) shows the chunking and the filters.
    if (std::system("command -v h5dump >/dev/null") == 0) {
      const std::string dump = (dir / "dump.txt").string();
      ASSERT_EQ(std::system(("h5dump -p -H -d /validation/y " + a + " > " + dump).c_str()), 0);
      const std::string header = Slurp(dump);
      EXPECT_NE(header.find("CHUNKED"), std::string::npos) << header;
      EXPECT_NE(header.find("DEFLATE"), std::string::npos) << header;
      EXPECT_NE(header.find("SHUFFLE"), std::string::npos) << header;
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xmr::sim

namespace xmr::sim {
using namespace xmr::io;
namespace {

// One period of sweep that covers the whole period (turn at 0): the film and field checks below
// need every field angle, and the linear source its whole amplitude range.
const std::string kSmall =
    testing::HardFractionFilm({{"grains", "4"}, {"hard_grains", "16"}, {"damping", "0.5"}}) +
    "motion:\n  speed_mm_per_s: 100\n  "
    "calibration:\n    span_periods: 1\n    turn_deg: 0\n"
    "    step_deg: 6\n  validation:\n    span_periods: 1\n    step_deg: 6\n    moves: 2\n    "
    "min_move_deg: 30\n";

TEST(Simulation, LlgAtLowSpeedAgreesWithTheQuasiStaticFilm) {
  Scenario qs = ParseScenario(kSmall, "small.yaml");
  Scenario llg = qs;
  llg.solver = FilmSolver::kLlg;
  const Simulation a = Simulate(qs), b = Simulate(llg);
  ASSERT_EQ(a.validation.y_deg.size(), b.validation.y_deg.size());
  double worst = 0;
  for (size_t k = 0; k < a.validation.y_deg.size(); ++k)
    worst = std::max(worst, std::abs(compensator::WrapSymmetric(
                                a.validation.y_deg[k] - b.validation.y_deg[k], 360.0)));
  std::printf("[ measured ] LLG vs quasi-static decoded angle at 100 mm/s: worst %.4g deg\n",
              worst);
  EXPECT_LT(worst, 0.1);  // switching events land a little later in the dynamic film
}

TEST(Simulation, UniformFieldSources) {
  Scenario rot = ParseScenario(
      std::string(kSmall) + "field_source: rotating\nrotating:\n  field_mT: 20\n", "r.yaml");
  rot.film.hard_fraction = 0;  // a soft film (mu0 H_K 0.5 mT) in 20 mT
  const Simulation r = Simulate(rot);
  // The soft film follows the strong rotating field: a uniaxial grain lags by at most
  // |theta - phi| <= H_K / (2 H) (first order in 1/h), so the AMR reading by at most H_K / H.
  double hk_max = 0;
  const sensor::SwFilm film(rot.film);
  for (const auto& g : film.grains()) hk_max = std::max(hk_max, g.hk_A_per_m);
  const double bound_deg = (hk_max / rot.rotating_field_A_per_m) * 180.0 / 3.14159265358979;
  double worst = 0;
  for (size_t k = 0; k < r.validation.x_deg.size(); ++k)
    worst = std::max(worst, std::abs(compensator::WrapSymmetric(
                                r.validation.y_deg[k] - r.validation.x_deg[k], 360.0)));
  EXPECT_LT(worst, bound_deg);
  EXPECT_GT(worst, 0.05 * bound_deg);  // and the anisotropy does show
  // In the dataset, a uniform source's `position` is the field angle, in rad.
  const auto dir =
      std::filesystem::temp_directory_path() / ("xmr_rot_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string h5 = (dir / "r.h5").string();
  WriteSimulationHdf5(h5, r, true);
  const std::string cmd =
      "/usr/bin/python3 -c \"import h5py,sys,numpy as np; "
      "g=h5py.File(sys.argv[1],'r')['validation']; "
      "assert g['position'].attrs['units']=='rad'; "
      "assert np.all(np.abs(g['position'][()])<1e3)\" " +
      h5 + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") == 0) {
    EXPECT_EQ(rc, 0);
  }
  std::filesystem::remove_all(dir);
  Scenario lin = ParseScenario(
      std::string(kSmall) + "field_source: linear\nlinear:\n  amplitude_mT: 10\n", "l.yaml");
  const Simulation l = Simulate(lin);
  // A field swept along x from -10 mT to +10 mT and back: the magnetization ends along +x.
  double hmin = 0, hmax = 0;
  for (const auto& h : l.calibration.field) {
    hmin = std::min(hmin, h.x());
    hmax = std::max(hmax, h.x());
  }
  EXPECT_NEAR(hmax, -hmin, 1e-9 * hmax);
  EXPECT_NEAR(hmax * 1.25663706212e-6, 10e-3, 1e-9);
  EXPECT_NEAR(l.calibration.magnetization_deg.back(), 0.0, 5.0);
}

}  // namespace
}  // namespace xmr::sim

namespace xmr::sim {
namespace {

// The shared fixture, the built-in default and the shipped file are one sensor.
TEST(Scenario, ShippedAmrDefaultIsTheTypicalAmrSensor) {
  const Scenario file =
      io::LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/amr_default.yaml");
  EXPECT_EQ(io::ScenarioToYaml(file), io::ScenarioToYaml(DefaultScenario()));
  const auto sensor = testing::TypicalAmrSensor();
  EXPECT_EQ(file.scale.pole_length_m, sensor.scale.pole_length_m);
  EXPECT_EQ(file.head.distance_m, sensor.head.distance_m);
  EXPECT_EQ(file.film.ensemble, sensor.film.ensemble);
  EXPECT_EQ(file.film.width_m, sensor.film.width_m);
  EXPECT_EQ(sensor.scale.pole_length_m, 2e-3);
  // The grounded film: 20 um x 30 nm x 100 um strips with rounded ends, no hard fraction.
  EXPECT_EQ(sensor.film.ensemble, sensor::Ensemble::kEdgeQuadrature);
  EXPECT_EQ(sensor.film.ends, sensor::StripEnds::kRounded);
  EXPECT_EQ(sensor.film.hard_fraction, 0.0);
  EXPECT_EQ(io::ScenarioToYaml(DefaultScenario()).find("hard_fraction: 0.1"), std::string::npos);
}

}  // namespace
}  // namespace xmr::sim

namespace xmr::sim {
namespace {

// docs/reference/scenario_keys.md's table gives each key's default: the built-in default's
// value, to the three significant digits it prints (tools/docs_reference.py writes the column).
// A row may list several keys (`a.b`, `.c` for a sibling) with their defaults in the same order.
TEST(Scenario, TheReferenceDefaultsAreTheBuiltInDefault) {
  std::ifstream in(std::string(XMR_SOURCE_DIR) + "/docs/reference/scenario_keys.md");
  ASSERT_TRUE(in.good());
  std::map<std::string, std::string> documented;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    for (std::string c; std::getline(ss, c, '|');) cells.push_back(c);
    if (cells.size() < 5) continue;  // key | unit | accepts | default | meaning
    std::vector<std::string> keys, defaults;
    std::string parent;
    for (size_t at = cells[0].find('`'); at != std::string::npos;
         at = cells[0].find('`', cells[0].find('`', at + 1) + 1)) {
      const size_t end = cells[0].find('`', at + 1);
      std::string k = cells[0].substr(at + 1, end - at - 1);
      if (!k.empty() && k[0] == '.') k = parent + k;
      parent = k.substr(0, k.rfind('.'));
      keys.push_back(k);
    }
    std::stringstream ds(cells[3]);
    for (std::string d; std::getline(ds, d, ',');) {
      d.erase(0, d.find_first_not_of(' '));
      defaults.push_back(d.substr(0, d.find(' ')));
    }
    if (keys.size() != defaults.size()) continue;  // a row whose defaults are prose
    for (size_t i = 0; i < keys.size(); ++i) documented[keys[i]] = defaults[i];
  }
  int checked = 0;
  for (const auto& [key, value] : ScenarioKeyValues(DefaultScenario())) {
    const auto it = documented.find(key);
    if (it == documented.end()) continue;
    ++checked;
    const std::string& doc = it->second;
    if (doc == "-" || doc == "auto") continue;
    char* end = nullptr;
    const double d = std::strtod(doc.c_str(), &end);
    if (end != doc.c_str() && *end == '\0') {
      const double v = std::stod(value);
      EXPECT_NEAR(d, v, 0.005 * std::abs(v) + 1e-12)
          << key << ": the reference " << doc << ", built in " << value;
    } else {
      std::string v = value;
      if (v.size() >= 2 && v.front() == '\'') v = v.substr(1, v.size() - 2);
      EXPECT_EQ(doc, v) << key;
    }
  }
  EXPECT_GT(checked, 80);
}

}  // namespace
}  // namespace xmr::sim
