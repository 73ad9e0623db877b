// The firmware header generator as a library function (export-c calls it).
#include "compensator/export_c.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/support/fixtures.h"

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

}  // namespace
}  // namespace xmr::compensator
