#include "xmrsim/compensator/export_c.h"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/common/format.h"
#include "xmrsim/common/version.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/params_json.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

int RunExportC(const ExportCCommand& c, std::ostream& out) {
  const StoredParams sp = ReadParamsJson(c.params);
  if (c.resample < 1 || c.resample > cmp::ScheduledParams::kMaxSets)
    throw std::invalid_argument("--resample " + std::to_string(c.resample) + "; expected 1.." +
                                std::to_string(cmp::ScheduledParams::kMaxSets));
  cmp::ExportCOptions o;
  o.format = cmp::ParseCFormat(c.format);
  o.name = !c.name.empty()                    ? c.name
           : o.format == cmp::CFormat::kFloat ? std::string("xmr_ld_params")
                                              : "xmr_ld_params_" + c.format;
  o.generator = std::string("xmrsim ") + kVersion;
  o.params_file = std::filesystem::path(c.params).filename().string();
  o.source = sp.source;
  o.unit = sp.unit;
  o.length = sp.length;
  o.model_input = sp.model_input;
  o.mode = sp.mode;
  if (sp.schedule) {  // the core interpolates linearly: a geometric schedule is resampled
    const bool geometric = sp.schedule->interpolation == cmp::ScheduleInterpolation::kGeometric;
    double err = 0;
    cmp::ScheduledParams lin;
    try {
      lin = geometric ? sp.schedule->Resampled(c.resample, &err) : *sp.schedule;
    } catch (const std::invalid_argument& e) {  // too many sets for the core
      throw std::invalid_argument(
          c.params + ": its geometric schedule of " + std::to_string(sp.schedule->num_sets()) +
          " sets, resampled into linear ones at --resample " + std::to_string(c.resample) +
          " per interval: " + e.what() +
          " (the core's XMR_LD_MAX_SETS); expected fewer sets per interval (--resample 1 keeps "
          "the calibrated sets) or fewer calibrated sets");
    }
    CheckOutputPath(c.output, c.force);
    const std::string header = cmp::ExportCScheduleHeader(lin, o, geometric ? c.resample : 1, err);
    WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << header; });
    out << "wrote " << c.output << " (" << c.format << ", scheduled over " << sp.schedule->variable
        << ", " << lin.num_sets() << " sets of N = " << lin.num_domains()
        << (geometric
                ? ", resampled from the geometric schedule, sum |w| within " + FormatDouble(err)
                : std::string())
        << ")\n";
    return 0;
  }
  // The firmware core runs the feed-output kernel; the inverse mode's model is exported as such.
  cmp::LaggingDomainParams p = sp.params;
  if (sp.mode == cmp::CompensationMode::kInverse) {
    try {
      p = cmp::InverseOf(sp.params);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(c.params + ": mode inverse: " + e.what());
    }
  }
  CheckOutputPath(c.output, c.force);
  const std::string header = cmp::ExportCHeader(p, o);
  WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << header; });
  out << "wrote " << c.output << " (" << c.format << ", N = " << p.num_domains() << ")\n";
  return 0;
}

// The command line: `xmrsim export-c` and its options (main.cc dispatches).
Command AddExportCCommand(CLI::App& app) {
  auto ex = std::make_shared<ExportCCommand>();
  auto* x =
      app.add_subcommand("export-c", "write calibrated parameters as a C header for firmware");
  x->add_option("params", ex->params, "PARAMS.json from calibrate")->required();
  x->add_option("-o,--output", ex->output, "header to write, e.g. lagging_domain_params.h")
      ->required();
  x->add_option("--format", ex->format, "float, q32 (binary angles, period 2^32) or q16")
      ->check(CLI::IsMember({"float", "q32", "q16"}))
      ->capture_default_str();
  x->add_option("--name", ex->name,
                "C prefix of the arrays, macros in upper case (default: xmr_ld_params for float, "
                "xmr_ld_params_q32 and xmr_ld_params_q16 for the fixed-point formats)");
  x->add_option("--resample", ex->resample,
                "a geometric schedule: linear sets per calibrated interval for the firmware")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  x->add_flag("--force", ex->force, "replace an existing output file");
  return {x, [ex](const GlobalFlags&, std::ostream& text) { return RunExportC(*ex, text); }};
}

}  // namespace xmr::app
