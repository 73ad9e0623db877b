// The xmrsim command line end to end on small CSV files, and one clear error per bad input.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tests/app/cli_fixture.h"
#include "tests/support/example_log.h"
#include "tests/support/hard_fraction_film.h"
#include "tests/support/paper_tables.h"
#include "xmrsim/common/format.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/hdf5_dataset.h"

namespace xmr::app {
using namespace xmr::io;
using testing::ExampleLogOptions;
using testing::MakeExampleLog;
namespace {

using cli_testing::Cli;
using cli_testing::Result;
using cli_testing::Slurp;
namespace fs = std::filesystem;

TEST_F(Cli, CalibrateCompensateHmeEndToEnd) {
  auto r = Run("calibrate " + P("cal.csv") + " --domains 5 -o " + P("params.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("down-turn-up"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "params.json"));
  EXPECT_EQ(j["domains"], 5);
  EXPECT_EQ(j["model_input"], "output");
  EXPECT_EQ(j["mode"], "feed_output");
  EXPECT_EQ(j["unit"], "deg");
  EXPECT_EQ(j["period"], 360.0);
  EXPECT_TRUE(j.contains("version"));
  r = Run("compensate " + P("val.csv") + " --params " + P("params.json") + " -o " + P("out.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto t = ReadCsv(P("out.csv"));
  ASSERT_EQ(t.header, (std::vector<std::string>{"time_s", "x", "y", "y_comp", "e_hat"}));
  EXPECT_EQ(t.rows.size(), ReadCsv(P("val.csv")).rows.size());
  r = Run("hme " + P("out.csv") + " --json --period-length-mm 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto h = nlohmann::json::parse(r.out);
  EXPECT_GT(h["gain"].get<double>(), 0.85) << r.out;
  EXPECT_GT(h["y"]["hme"].get<double>(), 0.5);
  EXPECT_NEAR(h["y"]["hme_um"].get<double>(), h["y"]["hme"].get<double>() * 2000 / 360, 1e-9);
  r = Run("hme " + P("out.csv") + " --column y_comp");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("y_comp: HME = "), std::string::npos) << r.out;
  // The exact-inverse mode on reference-fed parameters.
  r = Run("calibrate " + P("cal.csv") + " --input reference -o " + P("ref.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "ref.json"))["mode"], "inverse");
  r = Run("compensate " + P("val.csv") + " --params " + P("ref.json") + " -o " + P("out2.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
}

// compensate --initial-state: the start is explicit and printed; up and down start saturated,
// auto infers it from the log's x; a scheduled model refuses a saturated start; bad values name
// the option and the choices.
TEST_F(Cli, CompensateStartsInTheStateAsked) {
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  std::map<std::string, std::vector<double>> out;
  for (const char* s : {"auto", "neutral", "up", "down"}) {
    const std::string f = P(std::string(s) + ".csv");
    const auto r = Run("compensate " + P("val.csv") + " --params " + P("p.json") +
                       " --initial-state " + s + " -o " + f);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("initial state: "), std::string::npos) << r.out;
    out[s] = ReadCsv(f).Numeric("y_comp");
  }
  // The example log's validation run starts where its calibration sweep left the film.
  const double loop = compensator::WrapSymmetric(out["up"][0] - out["down"][0], 360.0);
  EXPECT_GT(std::abs(loop), 0.1);
  EXPECT_NEAR(compensator::WrapSymmetric(out["neutral"][0] - out["down"][0], 360.0), 0.5 * loop,
              1e-9);
  EXPECT_TRUE(out["auto"] == out["up"] || out["auto"] == out["down"] ||
              out["auto"] == out["neutral"]);
  // Without an x column, auto is neutral.
  {
    const auto t = ReadCsv(P("val.csv"));
    std::ofstream f(dir_ / "y_only.csv");
    f << "y\n";
    for (double v : t.Numeric("y")) f << FormatDouble(v) << "\n";
  }
  const auto r =
      Run("compensate " + P("y_only.csv") + " --params " + P("p.json") + " -o " + P("yo.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("initial state: neutral (neutral: no reference"), std::string::npos)
      << r.out;
  EXPECT_TRUE(ReadCsv(P("yo.csv")).Numeric("y_comp") == out["neutral"]);
  ExpectError("compensate " + P("val.csv") + " --params " + P("p.json") +
                  " --initial-state sideways -o " + P("bad.csv"),
              "--initial-state 'sideways'; expected auto, neutral, up or down", P("bad.csv"));
}

// A log in any linear unit (amperes here): --unit none, no wrapping, any unit in its header.
TEST_F(Cli, LogsInAnyLinearUnitNeedOnlyUnitNone) {
  {
    const auto cal = ReadCsv(P("cal.csv")), val = ReadCsv(P("val.csv"));
    std::ofstream c(dir_ / "amps.csv"), v(dir_ / "amps_val.csv"), m(dir_ / "mm.csv");
    c << "x [A],y [A]\n";
    m << "x,y\n";
    v << "x [A],y [A]\n";
    // The example log wraps at 360 deg; a current does not.
    const auto cx = compensator::Unwrap(cal.Numeric("x"), 360.0),
               cy = compensator::Unwrap(cal.Numeric("y"), 360.0);
    for (size_t k = 0; k < cx.size(); ++k) {
      c << FormatDouble(cx[k] / 10) << "," << FormatDouble(cy[k] / 10) << "\n";
      m << FormatDouble(cx[k] / 10) << "," << FormatDouble(cy[k] / 10) << "\n";
    }
    const auto vx = compensator::Unwrap(val.Numeric("x"), 360.0),
               vy = compensator::Unwrap(val.Numeric("y"), 360.0);
    for (size_t k = 0; k < vx.size(); ++k)
      v << FormatDouble(vx[k] / 10) << "," << FormatDouble(vy[k] / 10) << "\n";
  }
  auto r = Run("calibrate " + P("amps.csv") + " --unit none -o " + P("a.json"));
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "a.json"));
  EXPECT_EQ(j["unit"], "none");
  EXPECT_EQ(j["period"], 0.0);
  r = Run("compensate " + P("amps_val.csv") + " --unit none --params " + P("a.json") + " -o " +
          P("ac.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("hme " + P("ac.csv") + " --unit none --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(nlohmann::json::parse(r.out)["gain"].get<double>(), 0.0) << r.out;
  // The same numbers in another linear unit give the same model, bit for bit.
  r = Run("calibrate " + P("mm.csv") + " --unit mm -o " + P("m.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto jm = nlohmann::json::parse(Slurp(dir_ / "m.json"));
  EXPECT_EQ(j["phi"], jm["phi"]);
  EXPECT_EQ(j["w"], jm["w"]);
  ExpectError("calibrate " + P("amps.csv") + " --unit parsec -o " + P("b.json"),
              "--unit 'parsec'; expected deg, rad, mm, um, m or none", P("b.json"));
}

// A readable log whose content admits no model ends with status 3 (not compensable), not 2;
// a malformed one still with 2.
TEST_F(Cli, ALogThatCannotBeCalibratedExitsThree) {
  {
    std::ofstream f(dir_ / "mono.csv");
    f << "x,y\n";
    for (int i = 0; i < 500; ++i) f << i * 0.1 << "," << i * 0.1 << "\n";
  }
  auto r = Run("calibrate " + P("mono.csv") + " -o " + P("m.json"));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("no turning point"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(P("m.json")));
  std::ofstream(dir_ / "nan.csv") << "x,y\n1,2\n2,NaN\n";
  EXPECT_EQ(Run("calibrate " + P("nan.csv") + " -o " + P("n.json")).code, 2);
}

// The self-check's number, and beside it the one compensate + hme measure on the same sweep.
TEST_F(Cli, SelfCheckNamesWhatCompensateAndHmeMeasureOnTheSweep) {
  auto r = Run("calibrate " + P("cal.csv") + " -o " + P("p.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("as compensate + hme measure it"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "p.json"));
  const auto& whole = j["calibration"]["self_check"]["whole_sweep"];
  r = Run("compensate " + P("cal.csv") + " --params " + P("p.json") +
          " --initial-state neutral -o " + P("cc.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("hme " + P("cc.csv") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto h = nlohmann::json::parse(r.out);
  EXPECT_NEAR(whole["hme_before"].get<double>(), h["y"]["hme"].get<double>(), 1e-9);
  EXPECT_NEAR(whole["hme_after"].get<double>(), h["y_comp"]["hme"].get<double>(), 1e-6);
  EXPECT_NEAR(whole["gain"].get<double>(), h["gain"].get<double>(), 1e-6);
}

TEST_F(Cli, NotCompensableWritesTheIdentityAndExitsThree) {
  ExampleLogOptions o;
  o.truth.w = {0.0, 0.0, 0.0, 0.0};  // no hysteresis: common mode and noise only
  o.harmonic2_deg = 0.05;
  o.noise_deg = 0.003;
  const auto log = MakeExampleLog(o);
  WriteLog("flat.csv", log.cal_x, log.cal_y);
  const auto r = Run("calibrate " + P("flat.csv") + " --domains 4 --length 14 -o " + P("id.json"));
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("not compensable: "), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "id.json"));
  for (const auto& w : j["w"]) EXPECT_EQ(w.get<double>(), 0.0);
  EXPECT_FALSE(j["calibration"]["compensable"].get<bool>());
  EXPECT_EQ(j["calibration"]["refused_w"].size(), 4u);
  EXPECT_LT(j["calibration"]["self_check"]["gain"].get<double>(), 0.15);
  // The same sweep with the guard off: the fitted model, exit 0.
  const auto k = Run("calibrate " + P("flat.csv") +
                     " --domains 4 --length 14 --min-self-check-gain -1 -o " + P("kept.json"));
  EXPECT_EQ(k.code, 0) << k.err;
  // The real sweep of the fixture passes the self-check.
  const auto ok = Run("calibrate " + P("cal.csv") + " --domains 5 -o " + P("p.json"));
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("self-check on the sweep: HME"), std::string::npos) << ok.out;
}

// --holdout verifies a plain model too: a 50 um x 20 nm edge-domain strip at 0.2 mm gains 27%
// on its own sweep (the sweep's guard passes it) but makes its validation run worse, so with the
// validation run held out the identity is written and the exit status is 3.
TEST_F(Cli, HoldoutVetoesAModelThatMakesItWorse) {
  std::ofstream(dir_ / "w50.yaml") << "name: w50\nfilm:\n  ensemble: edge_quadrature\n"
                                      "  hard_fraction: 0\n  width_um: 50\n  thickness_nm: 20\n"
                                      "  length_um: 100\n  ends: ignored\n  hk_nodes: 3\n"
                                      "  axis_nodes: 3\n  easy_axis_frame: strip\n"
                                      "scale:\n  distance_mm: 0.2\n"
                                      "compensator:\n  domains: 4\n";
  auto r = Run("simulate " + P("w50.yaml") + " -q -j 2 -o " + P("w50.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("calibrate " + P("w50.h5") + " -N 4 -o " + P("sweep_only.json"));
  ASSERT_EQ(r.code, 0) << r.err;  // the sweep alone hands the model out
  r = Run("calibrate " + P("w50.h5") + " -N 4 --holdout " + P("w50.h5") + " -o " + P("v.json"));
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("on the held-out log"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("held-out verification on"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "v.json"));
  for (const auto& w : j["w"]) EXPECT_EQ(w.get<double>(), 0.0);
  EXPECT_FALSE(j["calibration"]["compensable"].get<bool>());
  EXPECT_TRUE(j["verification"]["vetoed"].get<bool>());
  EXPECT_GT(j["verification"]["hme_after"].get<double>(),
            j["verification"]["hme_before"].get<double>());
  EXPECT_GE(j["calibration"]["self_check"]["gain"].get<double>(), 0.15);
  double refused = 0;
  for (const auto& w : j["calibration"]["refused_w"]) refused += std::abs(w.get<double>());
  EXPECT_GT(refused, 0.0);
  // A model that helps passes and is written as fitted.
  r = Run("calibrate " + P("cal.csv") + " --holdout " + P("val.csv") + " -o " + P("ok.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto k = nlohmann::json::parse(Slurp(dir_ / "ok.json"));
  EXPECT_FALSE(k["verification"]["vetoed"].get<bool>());
  EXPECT_GT(k["verification"]["gain"].get<double>(), 0.5);
  EXPECT_TRUE(k["calibration"]["compensable"].get<bool>());
  // A scheduled model takes no held-out log (refused, not ignored).
  ExpectError("calibrate --schedule distance --holdout " + P("val.csv") + " " + P("cal.csv") +
                  "@1 " + P("cal.csv") + "@2 -o " + P("s.json"),
              "--holdout is not used by a scheduled model", P("s.json"));
}

TEST_F(Cli, PositionModelIsKeptOnlyOnHeldOutEvidence) {
  ExpectError("calibrate " + P("cal.csv") + " --model position -o " + P("pm.json"),
              "--model position needs --holdout", P("pm.json"));
  const auto r = Run("calibrate " + P("cal.csv") + " --model position --holdout " + P("val.csv") +
                     " -o " + P("pm.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("position model: held-out HME plain"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "pm.json"));
  const std::string chose = j["model_selection"]["chose"];
  // The fixture's hysteresis has a constant width: whichever wins, the file says which, and a
  // position model carries its table.
  EXPECT_EQ(j.value("modulation", nlohmann::json()).is_array(), chose == "position") << chose;
  const double plain = j["model_selection"]["holdout_hme_plain"];
  const double position = j["model_selection"].value("holdout_hme_position", HUGE_VAL);
  EXPECT_EQ(chose == "position", position < plain) << plain << " vs " << position;
  EXPECT_EQ(j["model_selection"]["modulation_order"], 2);
  // Every L rated is listed, the sweep's own first; the chosen one is the file's L and has the
  // least held-out HME of them all.
  const auto& lengths = j["model_selection"]["lengths"];
  ASSERT_GE(lengths.size(), 1u);
  double least = HUGE_VAL;
  bool listed = false;
  for (const auto& l : lengths) {
    least = std::min(
        {least, l["holdout_hme_plain"].get<double>(), l.value("holdout_hme_position", HUGE_VAL)});
    listed = listed || l["length"].get<double>() == j["model_selection"]["length"].get<double>();
  }
  EXPECT_TRUE(listed);
  EXPECT_EQ(std::min(plain, position), least);
  EXPECT_EQ(j["model_selection"]["length"].get<double>(), j["length"].get<double>());
  // N is chosen once on the sweep (--domains auto): the written model has the summary's N.
  EXPECT_EQ(j["phi"].size(), j["domains"].get<size_t>());
  EXPECT_EQ(j["calibration"]["domains_auto"]["chosen"], j["domains"]);
  // The fixture's held-out log runs both ways in each half: its halves' mean HME chose.
  EXPECT_EQ(j["model_selection"]["chosen_by"], "the mean HME of the held-out log's two halves");
  // The order is settable (1..16) and recorded.
  const auto r4 = Run("calibrate " + P("cal.csv") + " --model position --modulation-order 4 " +
                      "--holdout " + P("val.csv") + " -o " + P("pm4.json"));
  ASSERT_EQ(r4.code, 0) << r4.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "pm4.json"))["model_selection"]["modulation_order"],
            4);
  ExpectError("calibrate " + P("cal.csv") + " --model position --modulation-order 17 --holdout " +
                  P("val.csv") + " -o " + P("pm17.json"),
              "--modulation-order", P("pm17.json"));
}

TEST_F(Cli, CommonModePeriodAutoTakesTwoForAPolePairError) {
  // The fixture's common mode repeats every period: one period.
  auto r = Run("calibrate " + P("cal.csv") + " --domains 4 -o " + P("one.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "one.json"))["calibration"]["common_mode_periods"],
            1);
  // An error that repeats every two periods (an AMR bridge over a pole pair): two.
  ExampleLogOptions o;
  o.harmonic2_deg = 0.0;
  o.noise_deg = 0.001;
  o.step_deg = 0.1;
  const auto log = MakeExampleLog(o);
  std::vector<double> y = log.cal_y;
  const std::vector<double> xu = compensator::Unwrap(log.cal_x, 360.0);
  for (size_t k = 0; k < y.size(); ++k)
    y[k] = compensator::WrapPositive(y[k] + 0.4 * std::sin(0.5 * xu[k] * 3.14159265358979 / 180),
                                     360.0);
  WriteLog("pair.csv", log.cal_x, y);
  r = Run("calibrate " + P("pair.csv") + " --domains 4 -o " + P("two.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "two.json"))["calibration"]["common_mode_periods"],
            2);
}

TEST_F(Cli, SuitabilityAndRun) {
  auto r = Run("suitability " + P("cal.csv"));
  EXPECT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("suitable"), std::string::npos);
  EXPECT_NE(r.out.find("model-family limit: "), std::string::npos) << r.out;
  // The limit on the sweep is the calibration's own self-check, never refused.
  r = Run("suitability " + P("cal.csv") + " --json");
  const auto sj = nlohmann::json::parse(r.out);
  r = Run("calibrate " + P("cal.csv") + " -o " + P("p.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto pj = nlohmann::json::parse(Slurp(dir_ / "p.json"));
  EXPECT_DOUBLE_EQ(sj["model_family_limit"]["gain"].get<double>(),
                   pj["calibration"]["self_check"]["gain"].get<double>());
  EXPECT_EQ(sj["model_family_limit"]["domains"], pj["domains"]);
  r = Run("run -o " + P("job"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("gain = "), std::string::npos);
  EXPECT_NE(r.out.find("model-family limit: "), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "job" / "report.json"));
  // The built-in default gains at least what the paper's AMR samples gain at its hysteresis,
  // less one standard deviation of their scatter (Table A1: 0.53 +- 0.10 at 0.1 deg).
  const auto paper = testing::PaperGainVersusHme(XMR_SOURCE_DIR, "amr");
  EXPECT_GT(j["gain"].get<double>(), paper.At(j["hme_before"].get<double>()) - paper.sd);
  // The family fitted on the rated samples: a least-squares fit, so near the gain, not above it
  // by construction; on the built-in default the calibration comes within a point of it.
  EXPECT_NEAR(j["model_family_limit"]["gain"].get<double>(), j["gain"].get<double>(), 0.01);
  r = Run("run -o " + P("job"));  // the report exists: not overwritten silently
  EXPECT_NE(r.code, 0);
}

// Excel-style logs: a byte-order mark, CRLF line ends, ';' cells, quoted cells holding the
// delimiter and quotes, units in the header. Read as written; the output keeps the convention.
TEST_F(Cli, ExcelStyleCsvLogsRoundTrip) {
  const CsvTable cal = ReadCsv(P("cal.csv")), val = ReadCsv(P("val.csv"));
  auto excel = [&](const CsvTable& t, const std::string& name) {
    std::ofstream f(dir_ / name, std::ios::binary);
    f << "\xEF\xBB\xBF\"x [deg]\";\"y [deg]\";note\r\n";
    for (size_t r = 0; r < t.rows.size(); ++r)
      f << t.rows[r][1] << ";\"" << t.rows[r][2] << "\";\"a; \"\"quoted\"\" note\"\r\n";
  };
  excel(cal, "cal_excel.csv");
  excel(val, "val_excel.csv");
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  auto r = Run("calibrate " + P("cal_excel.csv") + " --delimiter ';' -o " + P("pe.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto a = nlohmann::json::parse(Slurp(dir_ / "p.json")),
             b = nlohmann::json::parse(Slurp(dir_ / "pe.json"));
  EXPECT_EQ(a["w"], b["w"]);  // the same numbers, whatever the file's dialect
  r = Run("compensate " + P("val_excel.csv") + " --delimiter ';' --params " + P("pe.json") +
          " -o " + P("out.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const CsvTable out = ReadCsv(P("out.csv"), kMaxCsvRows, ';');
  EXPECT_EQ(out.header, (std::vector<std::string>{"x", "y", "note", "y_comp", "e_hat"}));
  EXPECT_EQ(out.Unit("y_comp"), "deg");  // the input's y had a unit: so do the new columns
  EXPECT_EQ(out.rows[0][2], "a; \"quoted\" note");
  ExpectError("hme " + P("val_excel.csv") + " --delimiter ';' --unit rad",
              "column 'x' is in deg (its header) but --unit is rad", "");
  ExpectError("hme " + P("val_excel.csv") + " --delimiter ';;'", "--delimiter ';;'", "");
  std::ofstream(dir_ / "open.csv") << "x,y\n\"1,2\n";
  ExpectError("hme " + P("open.csv"), "open.csv:2: a quoted cell does not end on its line", "");
}

// Every documented exit status (app/commands.h, README): 0 ok, 1 runtime failure, 2 bad
// input, 3 not suitable; and -q, -v, --json.
TEST_F(Cli, ExitStatusesQuietVerboseAndJson) {
  EXPECT_EQ(Run("hme " + P("val.csv")).code, 0);
  const auto unreadable = Run("hme " + P("missing.csv"));
  EXPECT_EQ(unreadable.code, 1) << unreadable.err;  // the file cannot be read
  EXPECT_EQ(unreadable.err.rfind("xmrsim: error: ", 0), 0u);
  EXPECT_EQ(Run("hme " + P("val.csv") + " --grid-step -1").code, 2);  // an option
  EXPECT_EQ(Run("hme").code, 2);                                      // CLI11: missing argument
  EXPECT_EQ(Run("nosuchcommand").code, 2);
  std::ofstream(dir_ / "bad.csv") << "x,y\n1,a\n";
  EXPECT_EQ(Run("hme " + P("bad.csv")).code, 2);  // a log's content
  EXPECT_EQ(Run("suitability " + P("cal.csv") + " --max-spread 1e-6").code, 3);
  // -q: nothing on stdout; -v: time and memory on stderr; --json: JSON only, even with -q.
  auto r = Run("-q calibrate " + P("cal.csv") + " -o " + P("q.json"));
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
  r = Run("-v hme " + P("val.csv"));
  EXPECT_NE(r.err.find("xmrsim: hme took "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("peak memory"), std::string::npos) << r.err;
  r = Run("-q calibrate " + P("cal.csv") + " --json --force -o " + P("q.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::parse(Slurp(dir_ / "q.json")));
}

// -q and -v mean the same before and after the subcommand, and every subcommand takes them.
TEST_F(Cli, QuietAndVerboseMeanOneThingWhereverTheyStand) {
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  const std::vector<std::string> commands = {
      "calibrate " + P("cal.csv") + " --force -o " + P("p2.json"),
      "compensate " + P("val.csv") + " --params " + P("p.json") + " --force -o " + P("c.csv"),
      "hme " + P("val.csv"),
      "suitability " + P("cal.csv") + " --max-spread 10",
      "export-c " + P("p.json") + " --force -o " + P("p.h"),
      "simulate " + std::string(XMR_SOURCE_DIR) +
          "/scenarios/tmr_default.yaml --set motion.validation.moves=2 --force -o " + P("s.h5"),
      "run --set motion.validation.moves=4"};
  for (const auto& cmd : commands) {
    for (const std::string& form : {"-q " + cmd, cmd + " -q", cmd + " --quiet"}) {
      const Result r = Run(form);
      EXPECT_EQ(r.code, 0) << form << "\n" << r.err;
      EXPECT_TRUE(r.out.empty()) << form << ": " << r.out;
    }
    const Result v = Run(cmd + " -v");
    EXPECT_EQ(v.code, 0) << cmd << "\n" << v.err;
    EXPECT_NE(v.err.find(" took "), std::string::npos) << cmd << ": " << v.err;
    EXPECT_FALSE(v.out.empty()) << cmd;
  }
}

TEST_F(Cli, HelpForEverySubcommand) {
  for (const char* sub : {"calibrate", "compensate", "hme", "suitability", "run"}) {
    const auto r = Run(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub << ": " << r.out;
  }
}

TEST_F(Cli, BadInputGivesOneClearErrorAndNoFile) {
  const std::string out = P("p.json");
  std::ofstream(dir_ / "nocol.csv") << "x,z\n1,2\n2,3\n";
  ExpectError("calibrate " + P("nocol.csv") + " -o " + out, P("nocol.csv") + ": missing column 'y'",
              out);
  std::ofstream(dir_ / "nan.csv") << "x,y\n1,2\n2,NaN\n";
  ExpectError("calibrate " + P("nan.csv") + " -o " + out,
              P("nan.csv") + ":3: column 'y': 'NaN' is not finite", out);
  std::ofstream(dir_ / "text.csv") << "x,y\n1,2\n2,two\n";
  ExpectError("calibrate " + P("text.csv") + " -o " + out,
              P("text.csv") + ":3: column 'y': 'two' is not a number", out);
  std::ofstream(dir_ / "empty.csv") << "";
  ExpectError("calibrate " + P("empty.csv") + " -o " + out, "empty file", out);
  {
    std::ofstream f(dir_ / "mono.csv");
    f << "x,y\n";
    for (int i = 0; i < 500; ++i) f << i * 0.1 << "," << i * 0.1 << "\n";
  }
  ExpectError("calibrate " + P("mono.csv") + " -o " + out, "no turning point", out);
  {
    std::ofstream f(dir_ / "short.csv");
    f << "x,y\n";
    for (int i = 0; i <= 300; ++i) f << 100 - i * 0.1 << "," << 100 - i * 0.1 + 0.2 << "\n";
    for (int i = 1; i <= 20; ++i) f << 70 + i * 0.1 << "," << 70 + i * 0.1 + 0.2 - 0.01 * i << "\n";
  }
  ExpectError("calibrate " + P("short.csv") + " -L 5 -o " + out, "too short to saturate", out);
  ExpectError("calibrate " + P("cal.csv") + " --domains 0 -o " + out,
              "--domains: Value 0 not in range 1 to 4096", out);
  ExpectError("calibrate " + P("cal.csv") + " --domains 4000 -o " + out, "too large for this sweep",
              out);
  {
    std::ofstream f(dir_ / "back.csv");
    f << "x,y\n";
    for (int i = 0; i <= 300; ++i)
      f << 100 - i * 0.1 + (i == 150 ? 1.0 : 0.0) << "," << 100 - i * 0.1 << "\n";
    for (int i = 1; i <= 300; ++i) f << 70 + i * 0.1 << "," << 70 + i * 0.1 << "\n";
  }
  ExpectError("calibrate " + P("back.csv") + " -o " + out,
              P("back.csv") + ":152: calibration failed: the sweep is not monotonic", out);
  ExpectError("calibrate " + P("missing.csv") + " -o " + out,
              P("missing.csv") + ": cannot open for reading", out);
  ExpectError("calibrate " + P("cal.csv") + " -o " + P("no/such/dir.json"), "does not exist",
              P("no/such/dir.json"));
  ExpectError("calibrate " + P("cal.csv") + " -o " + dir_.string(), "is a folder", "");
  // Existing output: kept unless --force; read-only output never replaced.
  std::ofstream(dir_ / "keep.json") << "precious\n";
  ExpectError("calibrate " + P("cal.csv") + " -o " + P("keep.json"), "exists; not overwritten", "");
  EXPECT_EQ(Slurp(dir_ / "keep.json"), "precious\n");
  ::chmod(P("keep.json").c_str(), 0444);
  ExpectError("calibrate " + P("cal.csv") + " --force -o " + P("keep.json"), "read-only", "");
  EXPECT_EQ(Slurp(dir_ / "keep.json"), "precious\n");
  // compensate: parameters file problems name the file and key.
  std::ofstream(dir_ / "bad.json") << "{\"format\": \"xmrsim-lagging-domain\", \"phi\": [1]}";
  ExpectError("compensate " + P("val.csv") + " --params " + P("bad.json") + " -o " + P("o.csv"),
              P("bad.json") + ": missing key 'w'", P("o.csv"));
  ExpectError("hme " + P("mono.csv"), "both directions", "");
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
using namespace xmr::io;
using testing::ExampleLogOptions;
using testing::MakeExampleLog;
namespace {

class SimCli : public Cli {
 protected:
  std::string Small(const std::string& extra = "") {
    const std::string p = P("small.yaml");
    std::ofstream(p)
        << "name: small\n"
        << testing::HardFractionFilm({{"grains", "8"}, {"hard_grains", "64"}})
        << "motion:\n  calibration:\n"
           "    span_periods: 2\n    step_deg: 4\n  validation:\n    span_periods: 2\n    "
           "step_deg: 4\n"
           "    moves: 6\n    min_move_deg: 120\n"
        << extra;
    return p;
  }
};

TEST_F(SimCli, SimulateThenTheCompensatorCommandsOnTheDataset) {
  const std::string sc = Small();
  auto r = Run("simulate " + sc + " -o " + P("out.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("simulate " + sc + " -o " + P("out.h5"));
  EXPECT_NE(r.code, 0);  // exists: kept
  EXPECT_NE(r.err.find("exists; not overwritten"), std::string::npos) << r.err;
  ASSERT_EQ(Run("calibrate " + P("out.h5") + " -N 3 -L 90 -o " + P("p.json")).code, 0);
  r = Run("compensate " + P("out.h5") + " --params " + P("p.json") + " -o " + P("c.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The dataset's scheduling signals come along, with their units (compensate --schedule-column).
  const auto table = ReadCsv(P("c.csv"));
  EXPECT_EQ(table.header, (std::vector<std::string>{"time", "position", "x", "y", "field_channel",
                                                    "distance", "y_comp", "e_hat"}));
  EXPECT_EQ(table.Unit("field_channel"), "T");
  EXPECT_EQ(table.Unit("distance"), "m");
  r = Run("hme " + P("c.csv") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at("gain").is_number());
  EXPECT_EQ(Run("suitability " + P("out.h5") + " --max-spread 10").code, 0);
}

// The compensator commands take the simulator's and their own outputs: a `run` dataset (already
// compensated: the new output holds this model's y_comp, no --force needed, which only replaces
// an existing output), HDF5 out carrying the whole input, and the input's convention.
TEST_F(SimCli, CompensateTakesRunOutputsAndKeepsTheInputsConvention) {
  ASSERT_EQ(Run("run " + Small() + " -o " + P("res") + " --quiet").code, 0);
  const std::string h5 = P("res/dataset.h5");
  ASSERT_EQ(Run("calibrate " + h5 + " -N 3 -L 90 -o " + P("p.json")).code, 0);
  auto r = Run("compensate " + h5 + " --params " + P("p.json") + " -o " + P("c.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("the input's y_comp is this model's in"), std::string::npos) << r.out;
  r = Run("compensate " + h5 + " --params " + P("p.json") + " -o " + P("c.h5"));
  EXPECT_EQ(r.code, 2);  // an existing output is kept without --force
  EXPECT_NE(r.err.find("exists; not overwritten (pass --force"), std::string::npos) << r.err;
  r = Run("compensate " + h5 + " --params " + P("p.json") + " -o " + P("c.h5") + " --force");
  ASSERT_EQ(r.code, 0) << r.err;
  {  // Everything of the input is there, with its units; y_comp and e_hat are the new model's.
    H5::H5File in(h5, H5F_ACC_RDONLY), out(P("c.h5"), H5F_ACC_RDONLY);
    for (const char* a : {"scenario", "seed", "version"})
      EXPECT_TRUE(out.openGroup("/").attrExists(a)) << a;
    EXPECT_TRUE(out.openGroup("/").attrExists("compensated"));
    for (const char* g : {"calibration", "validation"}) {
      const H5::Group gi = in.openGroup(g), go = out.openGroup(g);
      for (hsize_t i = 0; i < gi.getNumObjs(); ++i) {
        const std::string name = gi.getObjnameByIdx(i);
        ASSERT_TRUE(go.nameExists(name)) << g << "/" << name;
        if (gi.childObjType(name) != H5O_TYPE_DATASET || !gi.openDataSet(name).attrExists("units"))
          continue;
        std::string ui, uo;
        gi.openDataSet(name).openAttribute("units").read(
            gi.openDataSet(name).openAttribute("units").getStrType(), ui);
        go.openDataSet(name).openAttribute("units").read(
            go.openDataSet(name).openAttribute("units").getStrType(), uo);
        EXPECT_EQ(ui, uo) << g << "/" << name;
      }
    }
    const auto vi = ReadHdf5Segment(h5, "validation"),
               vo = ReadHdf5Segment(P("c.h5"), "validation");
    EXPECT_EQ(vi.y, vo.y);
    EXPECT_NE(vi.y_comp, vo.y_comp);  // -N 3 -L 90 is not the run's model
  }
  r = Run("hme " + P("c.h5") + " --json");  // its own output, read back: y and y_comp
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at("gain").is_number()) << r.out;
  // An unwrapped log gives an unwrapped y_comp; --wrap wraps it.
  const CsvTable val = ReadCsv(P("val.csv"));
  {
    std::ofstream f(dir_ / "unwrapped.csv");
    f << "x,y\n";
    const auto x = val.Numeric("x"), y = val.Numeric("y");
    const auto xu = compensator::Unwrap(x, 360.0), yu = compensator::Unwrap(y, 360.0);
    for (size_t k = 0; k < xu.size(); ++k)
      f << FormatDouble(xu[k] + 720.0) << "," << FormatDouble(yu[k] + 720.0) << "\n";
  }
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("q.json")).code, 0);
  ASSERT_EQ(
      Run("compensate " + P("unwrapped.csv") + " --params " + P("q.json") + " -o " + P("u.csv"))
          .code,
      0);
  ASSERT_EQ(Run("compensate " + P("unwrapped.csv") + " --params " + P("q.json") + " --wrap -o " +
                P("w.csv"))
                .code,
            0);
  const CsvTable u = ReadCsv(P("u.csv")), w = ReadCsv(P("w.csv"));
  const auto uy = u.Numeric("y"), uc = u.Numeric("y_comp"), wc = w.Numeric("y_comp");
  double worst = 0, outside = 0;
  for (size_t k = 0; k < uy.size(); ++k) {
    worst = std::max(worst, std::abs(uc[k] - uy[k]));  // the correction only, no 360 jumps
    outside = std::max(outside, std::max(-wc[k], wc[k] - 360.0));
    EXPECT_NEAR(compensator::WrapPositive(uc[k], 360.0), wc[k], 1e-9);
  }
  EXPECT_LT(worst, 5.0);
  EXPECT_LE(outside, 0.0);
}

// --set KEY=VALUE on run and simulate: the value as the scenario file would write it.
// Issue 20 through the command line: a type calibration of three datasets scheduled on their
// field channel; the schedule at a set's own value is that set's model, per-sample scheduling
// runs, export-c writes the firmware tables, and every misuse gets one clear error.
TEST_F(SimCli, ScheduledModelCalibratesCompensatesAndExports) {
  const std::string sc = Small();
  for (const char* d : {"0.6", "0.9", "1.2"})
    ASSERT_EQ(
        Run("simulate " + sc + " --set scale.distance_mm=" + d + " -o " + P(std::string(d) + ".h5"))
            .code,
        0);
  const std::string opts = " -N 3 -L 60 --min-self-check-gain -1";
  auto r = Run("calibrate --schedule field_channel " + P("1.2.h5") + " " + P("0.6.h5") + " " +
               P("0.9.h5") + opts + " -o " + P("s.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("leave-one-out"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(std::ifstream(P("s.json")));
  EXPECT_EQ(j["format"], "xmrsim-lagging-domain-schedule");
  const auto& sets = j["schedule"]["sets"];
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(j["schedule"]["variable_unit"], "T");
  // The field weakens with distance: the sets ascend in field, 1.2 mm first.
  EXPECT_LT(sets[0]["value"].get<double>(), sets[1]["value"].get<double>());
  EXPECT_EQ(sets[0]["source"], "1.2.h5");
  EXPECT_EQ(j["schedule"]["cross_check"].size(), 1u);
  // At the 0.9 mm set's value, the schedule is the model calibrated on 0.9.h5 alone.
  ASSERT_EQ(Run("calibrate " + P("0.9.h5") + opts + " -o " + P("one.json")).code, 0);
  const std::string s09 = FormatDouble(sets[1]["value"].get<double>());
  r = Run("compensate " + P("0.9.h5") + " --params " + P("s.json") + " --schedule-value " + s09 +
          " -o " + P("a.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(Run("compensate " + P("0.9.h5") + " --params " + P("one.json") +
                " --initial-state neutral -o " + P("b.csv"))
                .code,
            0);  // a scheduled model starts neutral: the same start for the one model
  const auto a = ReadCsv(P("a.csv")).Numeric("y_comp"), b = ReadCsv(P("b.csv")).Numeric("y_comp");
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) ASSERT_NEAR(a[k], b[k], 1e-9) << k;
  r = Run("compensate " + P("0.9.h5") + " --params " + P("s.json") +
          " --schedule-column field_channel -o " + P("c.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("scheduled over field_channel"), std::string::npos) << r.out;
  // Outside the calibrated range: the end set, with a warning.
  r = Run("compensate " + P("0.9.h5") + " --params " + P("s.json") + " --schedule-value 5 -o " +
          P("far.csv"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("outside the calibrated range"), std::string::npos) << r.err;
  // Firmware tables: a geometric schedule resampled (4 per interval: 9 sets).
  ASSERT_EQ(Run("export-c " + P("s.json") + " -o " + P("s.h")).code, 0);
  std::stringstream h;
  h << std::ifstream(P("s.h")).rdbuf();
  EXPECT_NE(h.str().find("#define XMR_LD_PARAMS_K 9"), std::string::npos) << h.str();
  EXPECT_NE(h.str().find("xmr_ld_sched_f32_init"), std::string::npos);
  ASSERT_EQ(Run("export-c " + P("s.json") + " --format q32 -o " + P("q.h")).code, 0);
  ExpectError("export-c " + P("s.json") + " --format q16 -o " + P("q16.h"), "no scheduled core",
              P("q16.h"));
  // Misuse.
  ExpectError("compensate " + P("0.9.h5") + " --params " + P("s.json") + " -o " + P("x.csv"),
              "expected exactly one of --schedule-value", P("x.csv"));
  ExpectError("compensate " + P("0.9.h5") + " --params " + P("s.json") +
                  " --schedule-value 0.03 --schedule-column field_channel -o " + P("x.csv"),
              "expected exactly one of --schedule-value", P("x.csv"));
  ExpectError("compensate " + P("0.9.h5") + " --params " + P("one.json") +
                  " --schedule-value 0.03 -o " + P("x.csv"),
              "is one fixed model, not a schedule", P("x.csv"));
  ExpectError("compensate " + P("0.9.h5") + " --params " + P("s.json") +
                  " --schedule-column nothing -o " + P("x.csv"),
              "nothing", P("x.csv"));
  ExpectError("calibrate --schedule field_channel " + P("0.9.h5") + opts + " -o " + P("x.json"),
              "expected 2..64, one per set", P("x.json"));
  ExpectError("calibrate " + P("0.6.h5") + " " + P("0.9.h5") + opts + " -o " + P("x.json"),
              "expected one (or --schedule VARIABLE", P("x.json"));
  ExpectError("calibrate --schedule distance " + P("0.6.h5") + "@1 " + P("0.9.h5") + "@1" + opts +
                  " -o " + P("x.json"),
              "expected one sweep per value", P("x.json"));
  ExpectError("calibrate --schedule distance " + P("0.6.h5") + "@x " + P("0.9.h5") + "@1" + opts +
                  " -o " + P("x.json"),
              "is not a finite number; expected FILE@VALUE", P("x.json"));
  ExpectError("calibrate --schedule distance --model position --holdout " + P("0.9.h5") + " " +
                  P("0.6.h5") + " " + P("0.9.h5") + opts + " -o " + P("x.json"),
              "cannot be scheduled", P("x.json"));
  // FILE@VALUE for logs without the column: the values as given.
  r = Run("calibrate --schedule distance_mm " + P("0.6.h5") + "@0.6 " + P("1.2.h5") + "@1.2" +
          opts + " -o " + P("d.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto d = nlohmann::json::parse(std::ifstream(P("d.json")));
  EXPECT_EQ(d["schedule"]["sets"][1]["value"].get<double>(), 1.2);
}

TEST_F(SimCli, RunAndSimulateTakeSet) {
  // Not -q: its text is read below.
  auto r = Run("run " + Small() + " --set scale.distance_mm=0.9 --set seed=7 -o " + P("s"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("distance 0.9 mm, seed 7"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "s" / "report.json"));
  EXPECT_NE(j["resolved_scenario"].get<std::string>().find("distance_mm: 0.9"), std::string::npos);
  r = Run("simulate " + Small() + " --set motion.validation.profile=constant -o " + P("c.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectError("run " + Small() + " --set scale.distance_mm=abc", "--set scale.distance_mm", "");
  ExpectError("simulate " + Small() + " --set nokey=1 -o " + P("n.h5"), "--set nokey: unknown key",
              P("n.h5"));
  ExpectError("run --set distance", "expected KEY=VALUE", "");
  r = Run("run " + Small() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at("gain").is_number())
      << r.out;  // JSON alone on stdout
  // --version names the revision and the dependencies.
  r = Run("--version");
  EXPECT_EQ(r.code, 0);
  for (const char* dep : {"Eigen", "SUNDIALS", "Ceres", "HDF5", "yaml-cpp", "CLI11"})
    EXPECT_NE(r.out.find(dep), std::string::npos) << r.out;
}

TEST_F(SimCli, RunWritesReportDatasetAndPlots) {
  const auto r = Run("run " + Small() + " -o " + P("res"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "res" / "report.json"));
  for (const char* k :
       {"hme_before", "hme_after", "gain", "params", "resolved_scenario", "suitability"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(fs::exists(dir_ / "res" / "dataset.h5"));
  if (std::system("/usr/bin/python3 -c 'import matplotlib, h5py' 2>/dev/null") == 0) {
    EXPECT_TRUE(fs::exists(dir_ / "res" / "error_vs_position.png"));
    EXPECT_TRUE(fs::exists(dir_ / "res" / "calibration.png"));
    ASSERT_EQ(Run("run " + Small() + " -o " + P("pdf") + " --plot-format pdf --quiet").code, 0);
    EXPECT_EQ(Slurp(dir_ / "pdf" / "calibration.pdf").substr(0, 5), "%PDF-");
    EXPECT_FALSE(fs::exists(dir_ / "pdf" / "calibration.png"));
  }
}

// The default run holds O(grains + samples x channels), not a film state per grain and sample
// (656 MB before the streaming encoder). ctest runs each test in its own process, so the
// children measured here are this test's.
TEST_F(SimCli, DefaultRunStaysInSmallMemory) {
#if defined(__SANITIZE_ADDRESS__)  // GCC
  GTEST_SKIP() << "the address sanitizer's shadow memory is not the program's";
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "the address sanitizer's shadow memory is not the program's";
#endif
#endif
  // wait4 gives this one child's peak (RUSAGE_CHILDREN would be the largest of every child the
  // test program has run so far).
  const std::string cmd = "cd '" + dir_.string() + "' && exec " XMRSIM_BINARY " run > /dev/null";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage u{};
  ASSERT_EQ(wait4(pid, &status, 0, &u), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  const double mb = static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kB
  std::printf("[ measured ] xmrsim run (amr_default) peak resident memory %.1f MB\n", mb);
  EXPECT_LT(mb, 64.0);
}

// The working-range monitor: at 4 mm the scale's field (0.4 mT) no longer saturates the film;
// the readings' vector length collapses and the point is flagged rather than rated "ok".
// The CSV files the CLI writes share one header convention: a column with a unit carries it in
// brackets ("hme_before [deg]"), ratios and labels none; sweep keys are the shortest decimals
// (0.3, not 0.30000000000000004 from the grid's step).
TEST_F(SimCli, CsvOutputsHaveOneHeaderConvention) {
  const std::string sc = Small();
  auto r = Run("sweep " + sc + " --set scale.distance_mm=0.1:0.7:7 -o " + P("keys") + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const CsvTable t = ReadCsv(P("keys/sweep.csv"));
  std::vector<std::string> keys;
  for (const auto& row : t.rows) keys.push_back(row[0]);
  EXPECT_EQ(keys, (std::vector<std::string>{"0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"}));
  EXPECT_EQ(t.Unit("hme_before"), "deg");
  EXPECT_EQ(t.Unit("hme_after"), "deg");
  EXPECT_EQ(t.Unit("min_field"), "mT");
  EXPECT_EQ(t.Unit("gain"), "");
  // From an HDF5 log, every column of a compensate output has its unit.
  ASSERT_EQ(Run("simulate " + sc + " -o " + P("s.h5") + " -q").code, 0);
  ASSERT_EQ(Run("calibrate " + P("s.h5") + " -o " + P("p.json")).code, 0);
  ASSERT_EQ(Run("compensate " + P("s.h5") + " --params " + P("p.json") + " -o " + P("c.csv")).code,
            0);
  const CsvTable c = ReadCsv(P("c.csv"));
  for (const auto& name : c.header) EXPECT_FALSE(c.Unit(name).empty()) << name;
  EXPECT_EQ(c.Unit("x"), "deg");
  EXPECT_EQ(c.Unit("y_comp"), "deg");
  EXPECT_EQ(c.Unit("time"), "s");
}

TEST_F(SimCli, PointsOutsideTheWorkingRangeAreFlagged) {
  const std::string sc = Small();
  auto r = Run("sweep " + sc + " --set scale.distance_mm=1.3:4.0:2 -o " + P("wr"));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = Slurp(dir_ / "wr" / "sweep.csv");
  EXPECT_NE(csv.find("\n1.3,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",field_too_weak\n"), std::string::npos) << csv;
  const size_t line13 = csv.find("\n1.3,");
  EXPECT_EQ(csv.substr(line13, csv.find('\n', line13 + 1) - line13).find("field_too_weak"),
            std::string::npos)
      << csv;
  // The sweep's closing lines say the same: the points by status, and where along its one axis
  // the working range ends, with the monitors' readings at the first flagged point.
  EXPECT_NE(r.out.find(" 1 field_too_weak, 0 errors\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("working range along scale.distance_mm: inside up to 1.3 (HME before "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(" deg), flagged from 4 (vector length 0."), std::string::npos) << r.out;
  // Flagged at the low end of the axis instead: a scale magnetized fifty times weaker (0.3 mT
  // at 1.3 mm).
  r = Run("sweep " + sc + " --set scale.remanence_T=0.005:0.25:2 -o " + P("wr_low"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("working range along scale.remanence_T: flagged up to 0.005 (vector "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("), inside from 0.25 (HME before "), std::string::npos) << r.out;
  std::ofstream(P("far.yaml")) << "scale:\n  distance_mm: 4\n";
  auto run = Run("run " + P("far.yaml") + " -o " + P("far"));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("warning: outside the working range"), std::string::npos) << run.err;
  EXPECT_NE(run.out.find("status: field_too_weak"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("working range: lowest vector length"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(" mT): outside\n"), std::string::npos) << run.out;
  const auto rep = nlohmann::json::parse(Slurp(dir_ / "far" / "report.json"));
  EXPECT_EQ(rep["status"], "field_too_weak");
  EXPECT_FALSE(rep["working_range"]["in_range"].get<bool>());
  EXPECT_LT(rep["working_range"]["min_amplitude_ratio"].get<double>(), 0.5);
  // Inside the working range the same line says so, with the margins.
  auto near = Run("run");
  ASSERT_EQ(near.code, 0) << near.err;
  EXPECT_NE(near.out.find(" mT): inside\n"), std::string::npos) << near.out;
}

// Issue 15 through the command line: over a sweep of the sensing distance from 0.2 mm, HME
// before rises monotonically (a drop of 3% allowed for scatter) as long as the point is inside
// the working range, starts at or below 0.1 deg and rises 10x or more, and every point from the
// first flagged one on is flagged too. The monitors' readings in sweep.csv explain each flag
// (the default limits: a vector length of 0.5, a field of 1 mT). Returns the largest in-range
// HME [deg].
namespace {
double ExpectHmeRisesUntilTheWorkingRangeEnds(const std::string& sweep_csv, size_t min_inside) {
  const io::CsvTable t = io::ReadCsv(sweep_csv);
  const size_t st = t.Column("status"), hb = t.Column("hme_before");
  const size_t amp = t.Column("min_amplitude_ratio"), field = t.Column("min_field");
  size_t inside = 0;
  bool flagged = false;
  double first = 0, last = 0;
  for (const auto& row : t.rows) {
    const double hme = std::stod(row[hb]), a = std::stod(row[amp]), b = std::stod(row[field]);
    std::printf("[ measured ] %s mm: HME before %.4f deg, vector length %.3f, field %.3f mT, %s\n",
                row[0].c_str(), hme, a, b, row[st].c_str());
    EXPECT_GT(a, 0.0) << row[0] << " mm";
    EXPECT_LT(a, 1.05) << row[0] << " mm";
    EXPECT_GT(b, 0.0) << row[0] << " mm";
    EXPECT_EQ(row[st] == "field_too_weak", a < 0.5 || b < 1.0) << row[0] << " mm";
    if (row[st] == "field_too_weak") {
      flagged = true;
      continue;
    }
    EXPECT_FALSE(flagged) << "an in-range point beyond a flagged one at " << row[0] << " mm";
    EXPECT_EQ(row[st], "ok") << row[0] << " mm";
    if (inside == 0) first = hme;
    EXPECT_GE(hme, 0.97 * last) << row[0] << " mm";
    last = hme;
    ++inside;
  }
  EXPECT_GE(inside, min_inside);
  EXPECT_TRUE(flagged) << "the sweep reaches beyond the working range";
  EXPECT_LE(first, 0.1);
  EXPECT_GE(last, 10 * first) << "the in-range HME spans a factor 10 or more";
  return last;
}
}  // namespace

// TMR (tmr_default: a 10 um disc free layer whose rim reverses by wall motion at the 0.5 mT
// bound a patent sets for a free layer's coercivity). Measured: 0.010 deg at 0.225 mm, 0.090 at
// 0.425, 1.4 at 0.625 and 8.0 deg at 0.725 mm (vector length 0.58), flagged from 0.75 mm: the
// issue's span of 0.1-5 deg before the flag.
TEST_F(SimCli, TmrHysteresisRisesWithDistanceAndIsFlaggedBeyondTheWorkingRange) {
  auto r = Run("sweep " + std::string(XMR_SOURCE_DIR) +
               "/scenarios/tmr_default.yaml --set scale.distance_mm=0.225:0.775:12 -j 2 -o " +
               P("tmr_d"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GE(ExpectHmeRisesUntilTheWorkingRangeEnds(P("tmr_d/sweep.csv"), 8), 5.0);
}

// AMR with realistic strips (amr_edge_strip: 20 um x 30 nm x 100 um, rounded ends, one chip
// easy axis). Measured on this grid: 0.048 deg at 0.2 mm to 1.77 deg at 2.6 mm, flagged at
// 3.0 mm (in range up to 2.75 mm, 3.0 deg). The AMR default's hard-fraction film does not rise
// monotonically (docs/film.md), and 5 deg before the flag is not reached either.
TEST_F(SimCli, AmrEdgeStripHysteresisRisesWithDistanceAndIsFlaggedBeyondTheWorkingRange) {
  auto r = Run("sweep " + std::string(XMR_SOURCE_DIR) +
               "/scenarios/amr_edge_strip.yaml --set scale.distance_mm=0.2:3.0:8 -j 2 -o " +
               P("edge_d"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(ExpectHmeRisesUntilTheWorkingRangeEnds(P("edge_d/sweep.csv"), 6), 1.5);
}

// Beyond the working range every point ends as field_too_weak, up to 5 mm, for TMR and AMR: the
// decoder's ellipse fit, which has nothing to fit there, is not what ends it (exit 0).
TEST_F(SimCli, EveryPointBeyondTheWorkingRangeEndsAsFieldTooWeak) {
  const std::pair<const char*, std::vector<double>> cases[] = {
      {"tmr_default", {0.8, 1.0, 2.0, 3.0, 5.0}}, {"amr_default", {3.0, 4.0, 5.0}}};
  for (const auto& [name, distances] : cases)
    for (double d : distances) {
      const auto r = Run("run " + std::string(XMR_SOURCE_DIR) + "/scenarios/" + name +
                         ".yaml --set scale.distance_mm=" + FormatDouble(d) + " --json");
      ASSERT_EQ(r.code, 0) << name << " at " << d << " mm: " << r.err;
      EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "field_too_weak")
          << name << " at " << d << " mm";
    }
}

// The field-strength monitor: at 3.2 mm the readings keep most of their amplitude while the
// film's soft bulk turns hysteretic. The field channel reads 0.66 mT, below the 1 mT minimum
// field, and the point is flagged; without the monitor it would not be.
TEST_F(SimCli, AFieldBelowTheMinimumFieldIsFlaggedWhileTheAmplitudeHolds) {
  const std::string sc = Small();
  auto r = Run("run " + sc + " --set scale.distance_mm=3.2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  auto rep = nlohmann::json::parse(r.out);
  EXPECT_EQ(rep["status"], "field_too_weak");
  EXPECT_GT(rep["working_range"]["min_amplitude_ratio"].get<double>(), 0.5);
  EXPECT_LT(rep["working_range"]["min_field_mT"].get<double>(), 1.0);
  EXPECT_NE(r.err.find("the field channel read"), std::string::npos) << r.err;
  // Nor would an IC that checks the vector length against its calibrated value (iC-TW28:
  // 60-120%): the film still holds its amplitude, only the field monitor sees the weak field.
  const auto& cal = rep["working_range"]["amplitude_over_calibrated"];
  EXPECT_GT(cal["min"].get<double>(), 0.6);
  EXPECT_LT(cal["max"].get<double>(), 1.2);
  EXPECT_LE(cal["min"].get<double>(), 1.0);
  EXPECT_GE(cal["max"].get<double>(), 1.0);
  // Without the monitor nothing flags it: the calibration sweep's post-turn error scatters far
  // more than its loop (the bulk switches at random), so the model gains nothing on its own
  // sweep and is refused, and the point, with degrees of HME, passes as in range and merely
  // not compensated.
  r = Run("run " + sc + " --set scale.distance_mm=3.2 --set electronics.min_field_mT=0 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  rep = nlohmann::json::parse(r.out);
  EXPECT_EQ(rep["status"], "not_compensated");
  EXPECT_TRUE(rep["working_range"]["in_range"].get<bool>());
  EXPECT_GT(rep["hme_before"].get<double>(), 1.0);
  // At 1.3 mm (22 mT) the point is inside both monitors.
  r = Run("run " + sc + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["working_range"]["in_range"].get<bool>());
  r = Run("run " + sc);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("vector length against its calibrated median: "), std::string::npos)
      << r.out;
}

// An HDF5 log whose optional datasets are shorter than x (a colleague's export) was read past
// their end; now the reader names the dataset, its length and the expected one.
TEST_F(SimCli, ShortOptionalHdf5DatasetsAreRefused) {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "no h5py";
  const std::string bad = P("short.h5");
  const std::string make =
      "/usr/bin/python3 -c \"import h5py, numpy as np; f = h5py.File('" + bad +
      "', 'w'); g = f.create_group('validation'); x = np.linspace(0, 720, 200) % 360; "
      "g['x'] = x; g['y'] = x; g['time'] = np.arange(50.0)\"";
  ASSERT_EQ(std::system(make.c_str()), 0);
  auto r = Run("hme " + bad);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find("'/validation/time' has 50 samples; expected 200"), std::string::npos)
      << r.err;
  // Small files that declare 2^28 samples (beyond the limit) or 2^26 (within it, but chunked
  // with nothing written) are refused before anything is allocated.
  for (const int bits : {28, 26}) {
    const std::string huge = P("huge" + std::to_string(bits) + ".h5");
    const std::string make_huge = "/usr/bin/python3 -c \"import h5py; f = h5py.File('" + huge +
                                  "', 'w'); g = f.create_group('validation'); "
                                  "g.create_dataset('x', shape=(2**" +
                                  std::to_string(bits) +
                                  ",), chunks=(1024,), "
                                  "dtype='f8'); g.create_dataset('y', shape=(2**" +
                                  std::to_string(bits) + ",), chunks=(1024,), dtype='f8')\"";
    ASSERT_EQ(std::system(make_huge.c_str()), 0);
    ASSERT_LT(fs::file_size(huge), 100000u);
    auto h = Run("hme " + huge);
    EXPECT_EQ(h.code, 2);
    EXPECT_NE(h.err.find(bits == 28 ? "declares 268435456 samples; the limit is 100000000"
                                    : "declares 67108864 samples but stores 0 bytes"),
              std::string::npos)
        << h.err;
  }
}

// Bounded work: a typo that asks for 10^12 samples or 10^9 sweep points is refused at once,
// with what was asked, the limit and the flag that raises it, and no output.
TEST_F(SimCli, HugeRunsAndSweepsAreRefusedUpFront) {
  std::ofstream(P("tiny.yaml")) << "motion:\n  calibration:\n    step_deg: 1e-9\n";
  auto r = Run("simulate " + P("tiny.yaml") + " -o " + P("tiny.h5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("samples (keys motion.calibration.*"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the limit is 10000000 (raise it with --max-samples)"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "tiny.h5"));
  auto run = Run("run " + P("tiny.yaml") + " -o " + P("tinyrun"));
  EXPECT_EQ(run.code, 2);
  EXPECT_FALSE(fs::exists(dir_ / "tinyrun"));  // no folder left behind
  const std::string sc = Small();
  auto low = Run("simulate " + sc + " --max-samples 100 -o " + P("low.h5"));
  EXPECT_EQ(low.code, 2);
  EXPECT_NE(low.err.find("the limit is 100 "), std::string::npos) << low.err;
  auto points = Run("sweep " + sc + " --set scale.distance_mm=0.2:1.5:1000000000 -o " + P("sw"));
  EXPECT_EQ(points.code, 2);
  EXPECT_NE(points.err.find("1000000000 values; the limit is 100000 points"), std::string::npos)
      << points.err;
  auto grid = Run("sweep " + sc +
                  " --set scale.distance_mm=0.2:1.5:1000 --set film.grains=1:8:1000 -o " + P("sw"));
  EXPECT_EQ(grid.code, 2);
  EXPECT_NE(grid.err.find("the grid has 1000000 points; the limit is 100000"), std::string::npos)
      << grid.err;
  auto step = Run("sweep " + sc + " --set motion.validation.step_deg=1e-9:1:2 -o " + P("sw"));
  EXPECT_EQ(step.code, 2);
  EXPECT_NE(step.err.find("the point motion.validation.step_deg=1e-09: scenario"),
            std::string::npos)
      << step.err;
  EXPECT_FALSE(fs::exists(dir_ / "sw"));
}

TEST_F(SimCli, SimulateStreamsTheSameFileOnAnyThreadCount) {
  const std::string sc = Small();
  auto r1 = Run("simulate " + sc + " -o " + P("one.h5"));
  ASSERT_EQ(r1.code, 0) << r1.err;
  auto r2 = Run("simulate " + sc + " -j 2 -o " + P("two.h5"));
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(Slurp(dir_ / "one.h5"), Slurp(dir_ / "two.h5"));
  EXPECT_EQ(r1.err, "");  // not a terminal: no progress bar
  auto bad = Run("simulate " + sc + " -j 100000 -o " + P("bad.h5"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("-j 100000; expected 1 to"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad.h5"));
  auto run0 = Run("run " + sc + " -j 0");
  EXPECT_EQ(run0.code, 2);
  EXPECT_NE(run0.err.find("run: -j 0"), std::string::npos) << run0.err;
}

TEST_F(SimCli, SweepIsIdenticalForAnyThreadCount) {
  const std::string sc = Small();
  const std::string set = " --set scale.distance_mm=0.9:1.5:3 --set film.hard_fraction=0.1:0.2:2";
  auto r1 = Run("sweep " + sc + set + " -j 1 -o " + P("s1"));
  ASSERT_EQ(r1.code, 0) << r1.err;
  // stderr is a pipe here, not a terminal: no progress bar in logs.
  EXPECT_EQ(r1.err.find("sweep ["), std::string::npos) << r1.err;
  auto r2 = Run("sweep " + sc + set + " -j 2 --quiet -o " + P("s2"));
  ASSERT_EQ(r2.code, 0) << r2.err;
  const std::string a = Slurp(dir_ / "s1" / "sweep.csv");
  EXPECT_EQ(a, Slurp(dir_ / "s2" / "sweep.csv"));
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 7);  // header + 3 x 2 points
  EXPECT_TRUE(fs::exists(dir_ / "s1" / "sweep_scenario.yaml"));
  // Sampled keys (a lot): grid x count rows, the same for any thread count, values as drawn.
  const std::string lot =
      " --set scale.distance_mm=0.9:1.5:2 --sample "
      "'film.hard_fraction=uniform(0.05,0.15)' --count 3 --seed 11 --quiet";
  ASSERT_EQ(Run("sweep " + sc + lot + " -j 1 -o " + P("l1")).code, 0);
  auto l2 = Run("sweep " + sc + lot + " -j 2 -o " + P("l2"));
  ASSERT_EQ(l2.code, 0) << l2.err;
  const std::string l = Slurp(dir_ / "l1" / "sweep.csv");
  EXPECT_EQ(l, Slurp(dir_ / "l2" / "sweep.csv"));
  EXPECT_EQ(std::count(l.begin(), l.end(), '\n'), 7);  // header + 2 x 3
  const CsvTable lt = ReadCsv(P("l1/sweep.csv"));
  for (double v : lt.Numeric("film.hard_fraction")) {
    EXPECT_GE(v, 0.05);
    EXPECT_LT(v, 0.15);
  }
  EXPECT_NE(Slurp(dir_ / "l1" / "sweep_scenario.yaml").find("--count 3 --seed 11"),
            std::string::npos);
  // The lot report: statuses, quantiles and the rank sensitivity of each key, from the rows.
  const auto rep = nlohmann::json::parse(Slurp(dir_ / "l1" / "report.json"));
  EXPECT_EQ(rep["format"], "xmrsim-lot-report");
  EXPECT_EQ(rep["points"], 6);
  const auto& st = rep["status"];
  EXPECT_EQ(st["ok"].get<int>() + st["not_compensated"].get<int>() +
                st["field_too_weak"].get<int>() + st["errors"].get<int>(),
            6);
  EXPECT_DOUBLE_EQ(st["share_errors"].get<double>(), st["errors"].get<double>() / 6);
  // The median of the summarized rows' gains (not errors, which carry nan), from sweep.csv.
  std::vector<double> gains;
  {
    std::istringstream rows(l);
    std::string row;
    std::getline(rows, row);  // header: the gain column by name
    auto cells = [](const std::string& r) {
      std::vector<std::string> c;
      std::istringstream in(r);
      for (std::string v; std::getline(in, v, ',');) c.push_back(v);
      return c;
    };
    const auto head = cells(row);
    const auto gain_col = std::find(head.begin(), head.end(), "gain") - head.begin();
    ASSERT_LT(gain_col, static_cast<std::ptrdiff_t>(head.size())) << row;
    while (std::getline(rows, row)) {
      const auto status = row.substr(row.rfind(',') + 1);
      if (status.rfind("error", 0) == 0) continue;
      gains.push_back(std::stod(cells(row).at(gain_col)));
    }
  }
  ASSERT_EQ(gains.size(), 6 - st["errors"].get<size_t>());
  std::sort(gains.begin(), gains.end());
  if (gains.size() == 6) {
    EXPECT_NEAR(rep["gain"]["median"].get<double>(), 0.5 * (gains[2] + gains[3]), 1e-12);
  } else if (!gains.empty()) {
    EXPECT_GE(rep["gain"]["median"].get<double>(), gains.front());
  }
  // The monitors' readings over the same points: every point that ran has both.
  EXPECT_EQ(rep["min_amplitude_ratio"]["count"].get<size_t>(), gains.size());
  EXPECT_EQ(rep["min_field_mT"]["count"].get<size_t>(), gains.size());
  if (!gains.empty()) {
    EXPECT_GT(rep["min_amplitude_ratio"]["median"].get<double>(), 0.0);
    EXPECT_LT(rep["min_amplitude_ratio"]["median"].get<double>(), 1.05);
    EXPECT_GT(rep["min_field_mT"]["p05"].get<double>(), 0.0);
  }
  ASSERT_EQ(rep["sensitivity"].size(), 2u);
  EXPECT_EQ(rep["sensitivity"][0]["key"], "scale.distance_mm");
  EXPECT_EQ(rep["sensitivity"][1]["sampled"], true);
  const double rho = rep["sensitivity"][1]["gain_rank_correlation"].get<double>();
  EXPECT_GE(rho, -1.0);
  EXPECT_LE(rho, 1.0);
  // A grid without samples writes no lot report.
  EXPECT_FALSE(fs::exists(dir_ / "s1" / "report.json"));
  // A lot without a grid is drawn as a lot only: no plot against a key, no warning.
  auto pure = Run("sweep " + sc + " --sample 'film.hard_fraction=uniform(0.05,0.15)' --count 2 " +
                  "--quiet -o " + P("l4"));
  ASSERT_EQ(pure.code, 0) << pure.err;
  EXPECT_EQ(pure.err.find("plots not written"), std::string::npos) << pure.err;
  for (const auto& e : fs::directory_iterator(dir_ / "l4"))
    EXPECT_NE(e.path().filename().string().rfind("hme_vs_", 0), 0u) << e.path();
  ExpectError("sweep " + sc + " --sample 'film.hard_fraction=uniform(0,1)' -o " + P("l3"),
              "--sample needs --count", P("l3"));
  ExpectError("sweep " + sc + " --sample 'film.hard_fraction=gauss(0,1)' --count 2 -o " + P("l3"),
              "--sample film.hard_fraction: 'gauss(0,1)'", P("l3"));
  // A fixed --set KEY=VALUE changes the base, not the grid.
  auto r3 = Run("sweep " + sc + " --set scale.distance_mm=0.9:1.5:3 --set film.hard_fraction=0.2" +
                " --quiet -o " + P("s3"));
  ASSERT_EQ(r3.code, 0) << r3.err;
  const std::string c3 = Slurp(dir_ / "s3" / "sweep.csv");
  EXPECT_EQ(std::count(c3.begin(), c3.end(), '\n'), 4);  // header + 3 points
  EXPECT_NE(Slurp(dir_ / "s3" / "sweep_scenario.yaml").find("hard_fraction: 0.2"),
            std::string::npos);
}

TEST_F(SimCli, BadScenariosGiveOneClearErrorAndNoFile) {
  const std::string out = P("bad.h5");
  auto bad = [&](const std::string& yaml, const std::string& expect) {
    std::ofstream(dir_ / "bad.yaml") << yaml;
    ExpectError("simulate " + P("bad.yaml") + " -o " + out, expect, out);
  };
  bad("scale:\n  distance_mm: 1\n  distanc_mm: 2\n",
      P("bad.yaml") + ":3: unknown key 'scale.distanc_mm'");
  bad("scale:\n  distance_m: 0.001\n",
      "unknown key 'scale.distance_m' (did you mean 'scale.distance_mm'?)");
  bad("film:\n  grains: lots\n",
      P("bad.yaml") + ":2: key 'film.grains': 'lots' is not a finite number");
  bad("scale:\n  distance_mm: -0.3\n",
      P("bad.yaml") + ":2: key 'scale.distance_mm' = -0.3; expected > 0");
  std::ofstream(dir_ / "empty.csv") << "";
  bad("motion:\n  validation:\n    profile: csv\n    csv: empty.csv\n",
      P("empty.csv") + ": empty file");
  // A trajectory that is a FIFO is refused before it is opened (it blocked forever).
  ASSERT_EQ(::mkfifo(P("pipe.csv").c_str(), 0600), 0);
  bad("motion:\n  validation:\n    profile: csv\n    csv: pipe.csv\n",
      P("pipe.csv") + ": is not a regular file (a FIFO, device or socket); expected a CSV file");
  fs::remove(P("pipe.csv"));
  bad("motion:\n  validation:\n    moves: 0\n", "key 'motion.validation.moves' = 0");
  bad("electronics:\n  gain: 500\n", "exceeds the ADC range");
  ExpectError("simulate " + Small() + " -o " + P("nowhere/out.h5"), "does not exist",
              P("nowhere/out.h5"));
  ExpectError("sweep " + Small() + " --set scale.nope=1:2:2 -o " + P("sw"),
              "--set: unknown key 'scale.nope'", "");
  ExpectError("run " + P("missing.yaml"),
              P("missing.yaml") + ": cannot open the scenario for reading", "");
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
using namespace xmr::io;
using testing::ExampleLogOptions;
using testing::MakeExampleLog;
namespace {

TEST_F(Cli, CalibrateRefineWithAndWithoutHoldout) {
  auto r = Run("calibrate " + P("cal.csv") + " --refine -N 3 -o " + P("r1.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("refinement: "), std::string::npos) << r.out;
  auto j = nlohmann::json::parse(Slurp(dir_ / "r1.json"));
  ASSERT_TRUE(j.contains("refinement"));
  EXPECT_LE(j["refinement"]["refined_objective"].get<double>(),
            j["refinement"]["initial_objective"].get<double>());
  r = Run("calibrate " + P("cal.csv") + " --refine -N 2 --max-domains 3 --holdout " + P("val.csv") +
          " -o " + P("r2.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("held-out HME"), std::string::npos) << r.out;
  j = nlohmann::json::parse(Slurp(dir_ / "r2.json"));
  EXPECT_LE(j["refinement"]["domains"].get<int>(), 3);
  EXPECT_EQ(j["domains"].get<int>(), j["refinement"]["domains"].get<int>());
  ExpectError(
      "calibrate " + P("cal.csv") + " --refine --holdout " + P("nope.csv") + " -o " + P("r3.json"),
      P("nope.csv") + ": cannot open for reading", P("r3.json"));
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

// A typo of a command or an option gets the nearest known name, in the one error line.
TEST_F(Cli, TyposOfCommandsAndOptionsGetTheNearestName) {
  const std::pair<std::string, std::string> cases[] = {
      {"calibrat " + P("cal.csv"), "unknown command 'calibrat' (did you mean 'xmrsim calibrate'?)"},
      {"version", "unknown command 'version' (did you mean 'xmrsim --version'?)"},
      {"frobnicate", "unknown command 'frobnicate'; expected one of calibrate, compensate"},
      {"run --jsn", "--jsn (did you mean '--json'?)"},
      {"hme " + P("val.csv") + " --grid-stpe 1", "(did you mean '--grid-step'?)"},
      {"calibrate " + P("cal.csv") + " --holdot " + P("val.csv") + " -o " + P("p.json"),
       "(did you mean '--holdout'?)"},
  };
  for (const auto& [args, expect] : cases) {
    const Result r = Run(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_NE(r.err.find(expect), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "p.json"));
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

// export-c's default prefixes differ per format, so the three headers of one model compile side
// by side in one firmware unit, with the core.
TEST_F(Cli, ExportCDefaultPrefixesDoNotCollideAcrossFormats) {
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  for (const char* f : {"float", "q32", "q16"})
    ASSERT_EQ(
        Run("export-c " + P("p.json") + " --format " + f + " -o " + P(std::string("m_") + f + ".h"))
            .code,
        0)
        << f;
  EXPECT_NE(Slurp(dir_ / "m_q32.h").find("xmr_ld_params_q32_phi"), std::string::npos);
  EXPECT_NE(Slurp(dir_ / "m_q16.h").find("XMR_LD_PARAMS_Q16_N"), std::string::npos);
  std::ofstream(dir_ / "unit.c")
      << "#include \"xmrsim/compensator/lagging_domain_core.h\"\n"
         "#include \"m_float.h\"\n#include \"m_q32.h\"\n#include \"m_q16.h\"\n"
         "int main(void) {\n  xmr_ld_f32 a;\n  xmr_ld_q32 b;\n"
         "  xmr_ld_q16 c;\n"
         "  return xmr_ld_f32_init(&a, XMR_LD_PARAMS_N, xmr_ld_params_phi, "
         "xmr_ld_params_w, XMR_LD_PARAMS_PERIOD) + "
         "xmr_ld_q32_init(&b, XMR_LD_PARAMS_Q32_N, "
         "xmr_ld_params_q32_phi, xmr_ld_params_q32_w_q31) + "
         "xmr_ld_q16_init(&c, XMR_LD_PARAMS_Q16_N, "
         "xmr_ld_params_q16_phi, xmr_ld_params_q16_w_q15);\n}\n";
  const std::string cmd = "gcc -std=c99 -Wall -Wextra -Werror -pedantic -fsyntax-only -iquote " +
                          dir_.string() + " -I " + std::string(XMR_INCLUDE_ROOT) + " " +
                          P("unit.c") + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

// calibrate --json needs no file: the parameters go to stdout, and nothing is written.
TEST_F(Cli, CalibrateJsonNeedsNoOutputFile) {
  const Result r = Run("calibrate " + P("cal.csv") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "xmrsim-lagging-domain");
  const Result with_file = Run("calibrate " + P("cal.csv") + " -o " + P("p.json"));
  ASSERT_EQ(with_file.code, 0) << with_file.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "p.json")), j);  // the same parameters
  ExpectError("calibrate " + P("cal.csv"), "-o PARAMS.json is required (or --json", "");
}

namespace {
double GoldenGain(const std::string& scenario) {
  std::ifstream in(std::string(XMR_SOURCE_DIR) + "/tests/regression/golden.json");
  return nlohmann::json::parse(in)["scenarios"][scenario]["gain"].get<double>();
}
}  // namespace

// The regression gate: `run --expect-gain MIN` passes at the golden gain minus its interval's
// width and fails ten points above the golden gain with status 4, naming the measured gain,
// its interval and the limit; --expect-hme-after and --expect-status likewise.
TEST_F(SimCli, TheGainGatePassesBelowTheGoldenAndFailsTenPointsAbove) {
  const double golden = GoldenGain("amr_default");
  auto r = Run("run --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double lo = j["gain_interval"]["lo"].get<double>(), hi = j["gain_interval"]["hi"];
  ASSERT_LT(lo, hi);
  EXPECT_LE(lo, j["gain"].get<double>());
  EXPECT_GE(hi, j["gain"].get<double>());
  const std::string pass = FormatDouble(100 * (golden - (hi - lo)));
  r = Run("run -q --expect-gain " + pass + " --expect-status ok --expect-hme-after 1");
  EXPECT_EQ(r.code, 0) << r.err;
  const std::string fail = FormatDouble(100 * golden + 10);
  r = Run("run -q --expect-gain " + fail);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("expectation failed: gain "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(interval "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is below --expect-gain " + fail + " %"), std::string::npos) << r.err;
  r = Run("run -q --expect-status field_too_weak --expect-hme-after 0.001");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("status ok is not --expect-status field_too_weak"), std::string::npos);
  EXPECT_NE(r.err.find("is above --expect-hme-after 0.001 deg"), std::string::npos) << r.err;
  EXPECT_EQ(Run("run --expect-status great").code, 2);
  EXPECT_EQ(Run("run --repeats 1").code, 2);
  EXPECT_EQ(Run("run --repeats 101").code, 2);
}

// `run --repeats 10`: the 95% prediction interval from ten other seeds covers the gains of at
// least 9 of 10 further seeds (the noise and the random moves drawn anew).
class RepeatsCli : public SimCli {
 protected:
  void ExpectRepeatsIntervalCovers(const std::string& scenario) {
    const std::string path = std::string(XMR_SOURCE_DIR) + "/scenarios/" + scenario + ".yaml";
    auto r = Run("run " + path + " --repeats 10 --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const auto& g = j["gain_interval"];
    ASSERT_EQ(j["repeats"]["gains"].size(), 10u);
    const double lo = g["lo"].get<double>(), hi = g["hi"].get<double>();
    const uint64_t seed = j["seed"].get<uint64_t>();
    int inside = 0;
    std::string gains;
    for (uint64_t s = seed + 11; s <= seed + 20; ++s) {
      r = Run("run " + path + " --set seed=" + std::to_string(s) + " --json");
      ASSERT_EQ(r.code, 0) << r.err;
      const double gain = nlohmann::json::parse(r.out)["gain"].get<double>();
      inside += gain >= lo && gain <= hi;
      gains += " " + FormatDouble(gain);
    }
    std::printf("[ measured ] %s: interval %.4f..%.4f, other seeds' gains%s: %d of 10 inside\n",
                scenario.c_str(), lo, hi, gains.c_str(), inside);
    EXPECT_GE(inside, 9) << scenario;
  }
};
TEST_F(RepeatsCli, TheIntervalCoversOtherSeedsOfAmrDefault) {
  ExpectRepeatsIntervalCovers("amr_default");
}
TEST_F(RepeatsCli, TheIntervalCoversOtherSeedsOfTmrDefault) {
  ExpectRepeatsIntervalCovers("tmr_default");
}

// A log in another unit read as degrees: the failure says what the reference looks like and
// which option gives the unit; calibrate's last line names the model it wrote (after --refine's
// choice), with the N and L of the file.
TEST_F(Cli, AWrongUnitGetsAHintAndTheLastLineIsWhatWasWritten) {
  {
    std::ofstream f(dir_ / "um.csv");
    f << "x,y\n";
    for (int k = 0; k <= 100; ++k) f << 400 * k << "," << 400 * k + 50 << "\n";
    for (int k = 99; k >= 0; --k) f << 400 * k << "," << 400 * k - 50 << "\n";
  }
  const Result r = Run("calibrate " + P("um.csv") + " -o " + P("um.json"));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("its x spans 0 to 40000 in steps up to 400, read in deg with a period of "
                       "360: if the log is in another unit, give it (--unit mm, um, m or rad"),
            std::string::npos)
      << r.err;
  const Result ok = Run("calibrate " + P("cal.csv") + " --refine --holdout " + P("val.csv") +
                        " --max-domains 4 -o " + P("ref.json"));
  ASSERT_EQ(ok.code, 0) << ok.err;
  const auto j = nlohmann::json::parse(Slurp(dir_ / "ref.json"));
  const std::string last = ok.out.substr(ok.out.rfind('\n', ok.out.size() - 2) + 1);
  EXPECT_EQ(
      last.rfind("wrote " + P("ref.json") + ": N = " + std::to_string(j["domains"].get<int>()) +
                     ", L = " + FormatDouble(j["length"].get<double>()) + " deg",
                 0),
      0u)
      << last;
}

// docs/json.md's tables, by section ("report.json", "Parameters file", "calibration", "hme",
// "suitability"): the keys of each table's first column.
std::map<std::string, std::set<std::string>> DocumentedJsonKeys() {
  std::ifstream in(std::string(XMR_SOURCE_DIR) + "/docs/json.md");
  std::map<std::string, std::set<std::string>> keys;
  std::string section;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0) section = line.substr(3, line.find(' ', 3) - 3);
    if (line == "`calibration`:") section = "calibration";
    if (line.rfind("| `", 0) != 0) continue;
    std::string cell = line.substr(2, line.find(" |", 2) - 2);
    cell = cell.substr(0, cell.find(" ("));
    for (size_t a = cell.find('`'); a != std::string::npos; a = cell.find('`', a + 1)) {
      const size_t b = cell.find('`', a + 1);
      keys[section].insert(cell.substr(a + 1, b - a - 1));
      a = b;
    }
  }
  return keys;
}

std::set<std::string> KeysOf(const nlohmann::json& j) {
  std::set<std::string> k;
  for (const auto& [name, value] : j.items()) k.insert(name);
  return k;
}

// Every key of the JSON outputs is in docs/json.md's tables, and every key there is in every
// output: the same keys whatever the scenario (a position model, a schedule, a refinement).
TEST_F(SimCli, JsonEveryKeyIsInTheTablesAndAlwaysThere) {
  const auto doc = DocumentedJsonKeys();
  ASSERT_EQ(doc.size(), 5u);
  for (const char* sc : {"amr_default", "tmr_position", "amr_schedule", "tmr_refined"}) {
    const Result r = Run("run " + std::string(XMR_SOURCE_DIR) + "/scenarios/" + sc +
                         ".yaml --set motion.validation.moves=6 --json");
    ASSERT_EQ(r.code, 0) << sc << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(KeysOf(j), doc.at("report.json")) << sc;
    EXPECT_EQ(KeysOf(j["params"]), doc.at("Parameters")) << sc;
    EXPECT_EQ(KeysOf(j["params"]["calibration"]), doc.at("calibration")) << sc;
    EXPECT_EQ(j["schema_version"], 1);
  }
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  ASSERT_EQ(
      Run("compensate " + P("val.csv") + " --params " + P("p.json") + " -o " + P("c.csv")).code, 0);
  Result r = Run("hme " + P("c.csv") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(KeysOf(nlohmann::json::parse(r.out)), doc.at("`hme"));
  r = Run("hme " + P("val.csv") + " --json");  // one column: the same keys but y_comp
  std::set<std::string> one = doc.at("`hme");
  one.erase("y_comp");
  EXPECT_EQ(KeysOf(nlohmann::json::parse(r.out)), one);
  EXPECT_TRUE(nlohmann::json::parse(r.out)["gain"].is_null());
  r = Run("suitability " + P("cal.csv") + " --max-spread 10 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(KeysOf(nlohmann::json::parse(r.out)), doc.at("`suitability"));
}

}  // namespace
}  // namespace xmr::app
