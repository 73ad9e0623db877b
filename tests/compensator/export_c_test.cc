// The firmware header generator as a library function (export-c calls it).
#include "xmrsim/compensator/export_c.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "tests/fuzz/header_check.h"
#include "tests/support/fixtures.h"
#include "xmrsim/compensator/schedule.h"

namespace xmr::compensator {
namespace {

TEST(ExportC, FloatHeaderListsTheModel) {
  ExportCOptions o;
  o.params_file = "p.json";
  o.source = "sweep.csv";
  o.length = 14;
  const std::string h = ExportCHeader(testing::TypicalTruth(), o);
  EXPECT_NE(h.find("#define XMR_LD_PARAMS_N 4\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#define XMR_LD_PARAMS_PERIOD 360.0f"), std::string::npos) << h;
  EXPECT_NE(h.find("xmr_ld_params_phi[4] = {1.0f, 2.5f, 4.5f, 7.0f};"), std::string::npos) << h;
  EXPECT_NE(h.find("Calibration: sweep.csv, N = 4, L = 14 deg"), std::string::npos) << h;
}

TEST(ExportC, FixedPointScalesLagsToBinaryAngles) {
  ExportCOptions o;
  o.format = CFormat::kQ32;
  o.name = "fw";
  const std::string h = ExportCHeader(testing::TypicalTruth(), o);
  // phi = 1 deg of 360 -> 2^32 / 360 = 11930464.7 -> 11930465; w = 0.05 -> 0.05 * 2^31.
  EXPECT_NE(h.find("fw_phi[4] = {11930465, "), std::string::npos) << h;
  EXPECT_NE(h.find("fw_w_q31[4] = {107374182, "), std::string::npos) << h;
}

TEST(ExportC, RefusesWhatTheFormatCannotHold) {
  ExportCOptions o;
  o.format = CFormat::kQ16;
  LaggingDomainParams no_period = testing::TypicalTruth(0.0);
  EXPECT_THROW(ExportCHeader(no_period, o), std::invalid_argument);
  LaggingDomainParams heavy = testing::TypicalTruth();
  heavy.w = {0.5, 0.5, 0.5, 0.5};
  EXPECT_THROW(ExportCHeader(heavy, o), std::invalid_argument);
  o.format = CFormat::kFloat;
  o.name = "9lives";
  EXPECT_THROW(ExportCHeader(testing::TypicalTruth(), o), std::invalid_argument);
  EXPECT_THROW(ParseCFormat("q8"), std::invalid_argument);
  // A position model: its table in float and q32; q16 has no room for it and refuses.
  LaggingDomainParams pos = testing::TypicalTruth();
  pos.modulation.assign(64, 1.25);
  const std::string hf = ExportCHeader(pos, ExportCOptions{});
  EXPECT_NE(hf.find("#define XMR_LD_PARAMS_MOD_CELLS 64\n"), std::string::npos) << hf;
  EXPECT_NE(hf.find("xmr_ld_params_mod[64] = {1.25f, "), std::string::npos) << hf;
  ExportCOptions q32;
  q32.format = CFormat::kQ32;
  EXPECT_NE(ExportCHeader(pos, q32).find("xmr_ld_params_mod_q27[64] = {167772160, "),
            std::string::npos);  // 1.25 * 2^27
  ExportCOptions q16;
  q16.format = CFormat::kQ16;
  EXPECT_THROW(ExportCHeader(pos, q16), std::invalid_argument);
}

// The error message of a header the generator refuses ("" when it writes one).
template <class F>
std::string Refusal(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Every number is checked in its target type after rounding: a lag just below half the period
// rounds to 2^31 in q32 (the core's int32 lag would read -2^31), a weight just below 1 rounds
// to 2^31 in Q31 (it would wrap to -1), a float schedule value beyond the float range would be
// written as inf. Each is refused with its limit; the largest values that fit are written.
TEST(ExportC, EveryNumberIsCheckedInItsTargetTypeAfterRounding) {
  ExportCOptions q32;
  q32.format = CFormat::kQ32;
  LaggingDomainParams p = testing::TypicalTruth();
  p.phi.back() = std::nextafter(180.0, 0.0);
  std::string e = Refusal([&] { ExportCHeader(p, q32); });
  EXPECT_NE(e.find("beyond the largest lag 2147483647"), std::string::npos) << e;
  p.phi.back() = 2147483647.0 * 360.0 / 4294967296.0;  // the largest lag: written
  EXPECT_NE(ExportCHeader(p, q32).find(", 2147483647};"), std::string::npos);
  ExportCOptions q16;
  q16.format = CFormat::kQ16;
  p.phi.back() = std::nextafter(180.0, 0.0);
  e = Refusal([&] { ExportCHeader(p, q16); });
  EXPECT_NE(e.find("beyond the largest lag 32767"), std::string::npos) << e;

  LaggingDomainParams w = testing::TypicalTruth();
  w.w = {0.9999999999, 0.0, 0.0, 0.0};
  e = Refusal([&] { ExportCHeader(w, q32); });
  EXPECT_NE(e.find("does not fit Q31 after rounding (w 2^31 = 2147483648)"), std::string::npos)
      << e;
  w.w[0] = 1.0 - std::ldexp(1.0, -31);  // the largest Q31 weight: written
  EXPECT_NE(ExportCHeader(w, q32).find("_w_q31[4] = {2147483647, "), std::string::npos);

  ScheduledParams s;
  s.variable = "field_channel";
  s.variable_unit = "T";
  s.interpolation = ScheduleInterpolation::kLinear;
  s.values = {0.01, 1e300};
  s.sets = {testing::TypicalTruth(), testing::TypicalTruth()};
  e = Refusal([&] { ExportCScheduleHeader(s, ExportCOptions{}); });
  EXPECT_NE(e.find("exceeds the float range"), std::string::npos) << e;
  s.values[1] = 1e6;
  s.sets[1].w = {0.9999999999, 0.0, 0.0, 0.0};
  e = Refusal([&] { ExportCScheduleHeader(s, q32); });
  EXPECT_NE(e.find("set 1"), std::string::npos) << e;
  EXPECT_NE(e.find("does not fit Q31 after rounding (w 2^31 = 2147483648)"), std::string::npos)
      << e;
}

// A name whose generated identifiers meet the core's (its include guard first of all) is
// refused; kCoreIdentifiers lists every identifier the core header defines.
TEST(ExportC, NamesThatCollideWithTheCoreAreRefused) {
  ExportCOptions o;
  o.name = "xmr_lagging_domain_core";
  const std::string e = Refusal([&] { ExportCHeader(testing::TypicalTruth(), o); });
  EXPECT_NE(e.find("XMR_LAGGING_DOMAIN_CORE_H_"), std::string::npos) << e;
  std::ifstream f(std::string(XMR_SOURCE_DIR) + "/compensator/lagging_domain_core.h");
  std::stringstream text;
  text << f.rdbuf();
  const std::string core = text.str();
  ASSERT_FALSE(core.empty());
  std::set<std::string> defined;
  const std::regex id(R"(\b(xmr_[a-z0-9_]+|XMR_[A-Z0-9_]+)\b)");
  for (auto it = std::sregex_iterator(core.begin(), core.end(), id); it != std::sregex_iterator();
       ++it)
    defined.insert(it->str());
  const std::set<std::string> listed(std::begin(kCoreIdentifiers), std::end(kCoreIdentifiers));
  EXPECT_EQ(defined, listed);
}

// The boundary headers compile beside the core with gcc and clang in strict C99.
TEST(ExportC, BoundaryHeadersCompileWithGccAndClang) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("xmr_export_c_" + std::to_string(getpid()));
  fs::create_directories(dir);
  LaggingDomainParams p = testing::TypicalTruth();
  p.phi.back() = 2147483647.0 * 360.0 / 4294967296.0;
  p.w = {1.0 - std::ldexp(1.0, -31), 0.0, 0.0, 0.0};
  LaggingDomainParams f = testing::TypicalTruth();
  f.modulation.assign(64, 1.25);
  ScheduledParams s;
  s.variable = "d";
  s.variable_unit = "mm";
  s.interpolation = ScheduleInterpolation::kLinear;
  s.values = {-3.0e38, 3.0e38};
  s.sets = {testing::TypicalTruth(), testing::TypicalTruth()};
  ExportCOptions q32, fl, sq;
  q32.format = CFormat::kQ32;
  q32.name = "edge_q32";
  fl.name = "edge_f32";
  sq.name = "edge_sched";
  std::ofstream(dir / "edge_q32.h") << ExportCHeader(p, q32);
  std::ofstream(dir / "edge_f32.h") << ExportCHeader(f, fl);
  std::ofstream(dir / "edge_sched.h") << ExportCScheduleHeader(s, sq);
  std::ofstream(dir / "main.c")
      << "#include \"xmrsim/compensator/lagging_domain_core.h\"\n#include \"edge_q32.h\"\n"
         "#include \"edge_f32.h\"\n#include \"edge_sched.h\"\n"
         "int main(void) {\n  xmr_ld_q32 q;\n  xmr_ld_f32 m;\n  xmr_ld_sched_f32 s;\n"
         "  int ok = xmr_ld_q32_init(&q, EDGE_Q32_N, edge_q32_phi, edge_q32_w_q31);\n"
         "  ok += xmr_ld_f32_init(&m, EDGE_F32_N, edge_f32_phi, edge_f32_w, EDGE_F32_PERIOD);\n"
         "  ok += xmr_ld_f32_set_modulation(&m, edge_f32_mod, EDGE_F32_MOD_CELLS);\n"
         "  ok += xmr_ld_sched_f32_init(&s, EDGE_SCHED_N, EDGE_SCHED_K, edge_sched_s, "
         "edge_sched_phi, edge_sched_w, EDGE_SCHED_PERIOD);\n"
         "  return ok == 0 ? 1 : 0;\n}\n";
  int compiled = 0;
  for (const char* cc : {"gcc", "clang"}) {
    if (std::system((std::string("command -v ") + cc + " >/dev/null 2>&1").c_str()) != 0) {
      ADD_FAILURE() << cc << " is not installed (.ci/install-deps installs it)";
      continue;
    }
    const std::string cmd =
        std::string(cc) + " -std=c99 -Wall -Wextra -Werror -pedantic -fsyntax-only -I " +
        XMR_INCLUDE_ROOT + " -I " + dir.string() + " " + (dir / "main.c").string() + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    ++compiled;
  }
  EXPECT_EQ(compiled, 2);
  fs::remove_all(dir);
}

// The params fuzzer's C front end (tests/fuzz/header_check.h) passes what gcc and clang compile
// above, and fails each class of wrong header export-c once wrote: a Q31 literal of 2^31, a
// non-finite float, the core's own include guard, an unclosed comment, a count that is not the
// array's, Q15 weights beyond the core's sum.
TEST(ExportC, TheFuzzersHeaderCheckPassesGoodHeadersAndFailsEachWrongOne) {
  LaggingDomainParams p = testing::TypicalTruth();
  p.phi.back() = 2147483647.0 * 360.0 / 4294967296.0;
  p.w = {1.0 - std::ldexp(1.0, -31), 0.0, 0.0, 0.0};
  ExportCOptions q32, q16, fl;
  q32.format = CFormat::kQ32;
  q16.format = CFormat::kQ16;
  const std::string hq = ExportCHeader(p, q32);
  const std::string hf = ExportCHeader(testing::TypicalTruth(), fl);
  const std::string h16 = ExportCHeader(testing::TypicalTruth(), q16);
  EXPECT_EQ(xmr::testing::CheckGeneratedHeader(hq), "");
  EXPECT_EQ(xmr::testing::CheckGeneratedHeader(hf), "");
  EXPECT_EQ(xmr::testing::CheckGeneratedHeader(h16), "");
  auto edit = [](std::string h, const std::string& from, const std::string& to) {
    const size_t at = h.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? h : h.replace(at, from.size(), to);
  };
  const std::string w31 = std::to_string(2147483647);  // the largest Q31 weight, as written
  ASSERT_NE(hq.find(w31), std::string::npos) << hq;
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(hq, w31, "2147483648")), "");
  const size_t brace = hf.find("_phi[4] = {");
  ASSERT_NE(brace, std::string::npos) << hf;
  const std::string first = hf.substr(brace + 11, hf.find(',', brace) - brace - 11);
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(hf, first, "inf.0f")), "");
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(hf, first, "1f")), "");
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(
                edit(hf, "XMR_LD_PARAMS_H_", "XMR_LAGGING_DOMAIN_CORE_H_")),
            "");
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(hf, "*/", "")), "");
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(hf, "_phi[4]", "_phi[5]")), "");
  EXPECT_NE(xmr::testing::CheckGeneratedHeader(edit(h16, "_w_q15[4] = {", "_w_q15[4] = {70000")),
            "");
}

}  // namespace
}  // namespace xmr::compensator
