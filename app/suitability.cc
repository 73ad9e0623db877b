#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/compensator/calibration.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

json SuitabilityJson(const cmp::SuitabilityResult& r, const std::string& unit) {
  return json{{"mean", r.mean},
              {"spread", r.spread},
              {"range", r.range},
              {"relative_spread", r.relative_spread},
              {"settle_length", r.settle_length},
              {"points", r.points},
              {"suitable", r.suitable},
              {"verdict", r.verdict},
              {"unit", unit},
              {"schema_version", kReportSchemaVersion}};
}

json FamilyLimitOnSweepJson(std::span<const double> x, std::span<const double> y, double period) {
  cmp::CalibrationOptions o;
  o.num_domains = 0;  // the order the data support
  o.period = period;
  o.common_mode_periods = 0;          // auto, as calibrate's default
  o.min_self_check_gain = -HUGE_VAL;  // rated, never refused: this is a measurement
  const cmp::CalibrationSummary s = cmp::Calibrate(x, y, o);
  if (!s.success || !s.self_check.valid)
    return {
        {"gain", nullptr},
        {"why", s.success ? s.self_check.message : "the sweep cannot be calibrated: " + s.message}};
  return {{"gain", s.self_check.gain},
          {"domains", s.params.num_domains()},
          {"length", s.length},
          {"family", "plain Lagging-domain model, N chosen by the data"},
          {"rated", "fitted on this sweep and rated on it where the pre-turn branch has settled"}};
}

cmp::SuitabilityOptions SuitabilityOptionsOf(const SuitabilityCommand& c) {
  cmp::SuitabilityOptions o;
  o.period = c.format.Period();
  if (!(c.settle_length >= 0 && c.settle_length <= 1e12))
    throw std::invalid_argument("--settle " + FormatDouble(c.settle_length) +
                                "; expected a finite travel of 0 to 1e12 in --unit (0 = detected)");
  if (!(c.max_relative_spread >= 1e-9 && c.max_relative_spread <= 1e6))
    throw std::invalid_argument("--max-spread " + FormatDouble(c.max_relative_spread) +
                                "; expected a finite ratio of 1e-9 to 1e6");
  o.settle_length = c.settle_length;
  o.max_relative_spread = c.max_relative_spread;
  return o;
}

int RunSuitability(const SuitabilityCommand& c, std::ostream& out) {
  const cmp::SuitabilityOptions o = SuitabilityOptionsOf(c);
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  const auto x = LogColumn(t, c.format.x_column, c.format),
             y = LogColumn(t, c.format.y_column, c.format);
  const auto r = cmp::Suitability(x, y, o);
  if (!r.valid) throw std::invalid_argument(c.input + ": " + r.message);
  json j = SuitabilityJson(r, c.format.unit);
  j["model_family_limit"] = FamilyLimitOnSweepJson(x, y, o.period);
  if (c.json) {
    out << j.dump(2) << "\n";
  } else {
    out << r.verdict << "\n";
    const json& l = j["model_family_limit"];
    if (l["gain"].is_number())
      out << "model-family limit: " << std::setprecision(4) << 100.0 * l["gain"].get<double>()
          << " % (the plain model, N = " << l["domains"].get<int>()
          << ", fitted on this sweep and rated on its settled part)\n";
    else
      out << "model-family limit: none (" << l["why"].get<std::string>() << ")\n";
  }
  return r.suitable ? 0 : kExitNotSuitable;
}

// The command line: `xmrsim suitability` and its options (main.cc dispatches).
Command AddSuitabilityCommand(CLI::App& app) {
  auto suit = std::make_shared<SuitabilityCommand>();
  auto* s = app.add_subcommand("suitability",
                               "the paper's test: is the up-down error difference constant?");
  s->add_option("sweep", suit->input, "straight up-and-down movement CSV")->required();
  s->add_option("--settle", suit->settle_length,
                "travel after the turn to leave out in --unit (default: detected)")
      ->check(Finite(0, 1e12));
  s->add_option("--max-spread", suit->max_relative_spread, "largest std/|mean| still suitable")
      ->check(Finite(1e-9, 1e6))
      ->capture_default_str();
  s->add_flag("--json", suit->json, "print JSON");
  AddLogFormatOptions(s, &suit->format);
  return {s, [suit](const GlobalFlags&, std::ostream& text) {
            return RunSuitability(*suit, suit->json ? std::cout : text);
          }};
}

}  // namespace xmr::app
