#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/common/format.h"
#include "xmrsim/common/version.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/batch/batch.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/schedule.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/params_json.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

namespace {
// e_hat is the correction applied, y - y_comp (within the period): the same bits whichever path
// compensated; it differs from the model's sum w_i d_i by rounding only. The output keeps the
// input's convention: an unwrapped y gives an unwrapped y_comp (unless wrap), a y within
// [0, period) a wrapped one. Returns the first sample whose result is not finite, or y.size().
// One pass over the samples for e_hat, the finiteness check and whether y is wrapped; a second
// only for an unwrapped y. A difference already within [-P/2, P/2) is its own WrapSymmetric (the
// same bits), so the floor is taken only for the rare sample beyond.
size_t FinishCorrection(double period, std::span<const double> y, bool wrap, std::span<double> yc,
                        std::span<double> eh) {
  const size_t n = y.size();
  bool finite = true, unwrapped_in = false;
  if (period > 0) {
    const double h = 0.5 * period;
    for (size_t k = 0; k < n; ++k) {
      double e = y[k] - yc[k];
      if (!(e >= -h && e < h)) e = cmp::WrapSymmetric(e, period);
      eh[k] = e;
      unwrapped_in |= !(y[k] >= 0) | !(y[k] < period);
      finite &= std::isfinite(yc[k]) & std::isfinite(e);
    }
  } else {
    for (size_t k = 0; k < n; ++k) {
      eh[k] = y[k] - yc[k];
      finite &= std::isfinite(yc[k]) & std::isfinite(eh[k]);
    }
  }
  // A NaN y counts as unwrapped above; it makes yc and e_hat NaN either way.
  if (unwrapped_in && !wrap) {
    finite = true;
    for (size_t k = 0; k < n; ++k) {
      yc[k] = y[k] - eh[k];
      finite &= std::isfinite(yc[k]) & std::isfinite(eh[k]);
    }
  }
  if (finite) return n;
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(yc[k]) || !std::isfinite(eh[k])) return k;
  return n;
}
}  // namespace

size_t CompensateArrays(const cmp::LaggingDomainParams& params, cmp::CompensationMode mode,
                        std::span<const double> y, int threads, size_t batch_min_samples, bool wrap,
                        std::span<double> yc, std::span<double> eh, cmp::InitialState start) {
  if (yc.size() != y.size() || eh.size() != y.size())
    throw std::invalid_argument("compensate: the outputs must hold as many values as y");
  cmp::CompensateLogAuto(params, mode, y, yc, threads, batch_min_samples, start);
  return FinishCorrection(params.period, y, wrap, yc, eh);
}

cmp::InitialStateChoice ResolveInitialState(const std::string& choice,
                                            const cmp::LaggingDomainParams& params,
                                            cmp::CompensationMode mode, std::span<const double> x,
                                            std::span<const double> y) {
  if (choice == "auto") return cmp::InferInitialState(params, mode, x, y);
  if (choice != "neutral" && choice != "up" && choice != "down")
    throw std::invalid_argument("--initial-state '" + Echo(choice) +
                                "'; expected auto, neutral, up or down");
  return {cmp::ParseInitialState(choice), "as asked"};
}

size_t CompensateScheduledArrays(const cmp::ScheduledParams& params, std::span<const double> y,
                                 std::span<const double> s, bool wrap, std::span<double> yc,
                                 std::span<double> eh) {
  if (yc.size() != y.size() || eh.size() != y.size())
    throw std::invalid_argument("compensate: the outputs must hold as many values as y");
  cmp::CompensateScheduledLog(params, y, s, yc, {});
  return FinishCorrection(params.period(), y, wrap, yc, eh);
}

int RunCompensate(const CompensateCommand& c, std::ostream& out) {
  const StoredParams sp = ReadParamsJson(c.params);
  const bool value_given = !std::isnan(c.schedule_value), column_given = !c.schedule_column.empty();
  if (sp.schedule && value_given == column_given)
    throw std::invalid_argument(c.params + " is a scheduled model (over " + sp.schedule->variable +
                                "); expected exactly one of --schedule-value VALUE (a fixed "
                                "install) and --schedule-column COLUMN (per sample)");
  if (!sp.schedule && (value_given || column_given))
    throw std::invalid_argument(
        std::string(value_given ? "--schedule-value" : "--schedule-column") + ": " + c.params +
        " is one fixed model, not a schedule (calibrate --schedule makes one)");
  if (c.format.unit != sp.unit)
    throw std::invalid_argument("--unit " + c.format.unit + " but " + c.params +
                                " was calibrated in " + sp.unit);
  if (c.format.period >= 0 && c.format.period != sp.params.period)
    throw std::invalid_argument("--period differs from the calibrated period in " + c.params);
  CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "validation", c.format);
  // A log compensated before (a `run` dataset, an earlier output): the new output holds this
  // model's y_comp and e_hat instead of the input's (the input is never changed; --force is only
  // for replacing an existing output).
  std::vector<bool> keep(t.header.size(), true);
  std::string replaced;
  for (size_t i = 0; i < t.header.size(); ++i) {
    if (t.header[i] != "y_comp" && t.header[i] != "e_hat") continue;
    keep[i] = false;
    replaced += (replaced.empty() ? "" : " and ") + t.header[i];
  }
  const auto y = LogColumn(t, c.format.y_column, c.format);
  if (c.threads < 0) throw std::invalid_argument("--threads must be >= 0 (0 = every core)");
  if (c.threads > 0) CheckThreads(c.threads, "compensate");
  const int threads = c.threads > 0
                          ? c.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<double> yc(y.size()), eh(y.size());
  size_t bad = y.size();
  std::string schedule_note;
  cmp::InitialStateChoice start{cmp::InitialState::kNeutral, "neutral (a scheduled model)"};
  if (sp.schedule && c.initial_state != "auto" && c.initial_state != "neutral")
    throw std::invalid_argument("--initial-state " + Echo(c.initial_state) +
                                ": a scheduled model starts neutral; expected auto or neutral");
  if (sp.schedule) {
    const cmp::ScheduledParams& sc = *sp.schedule;
    std::vector<double> s;
    if (!c.schedule_column.empty()) {
      const std::string unit = t.Unit(c.schedule_column);
      if (!unit.empty() && !sc.variable_unit.empty() && unit != sc.variable_unit)
        throw std::invalid_argument(c.input + ": column '" + c.schedule_column + "' is in '" +
                                    Echo(unit) + "' but " + c.params + " is scheduled in '" +
                                    Echo(sc.variable_unit) + "'; expected the same unit");
      s = t.Numeric(c.schedule_column);
    } else {
      s = {c.schedule_value};
    }
    size_t outside = 0;
    for (double v : s) outside += sc.InRange(v) ? 0 : 1;
    bad = CompensateScheduledArrays(sc, y, s, c.wrap, yc, eh);
    std::ostringstream note;
    note << "scheduled over " << sc.variable << " ("
         << (c.schedule_column.empty() ? "at " + FormatDouble(c.schedule_value)
                                       : "column " + c.schedule_column)
         << ")";
    schedule_note = note.str();
    if (outside > 0)
      std::cerr << "xmrsim: warning: " << (s.size() == 1 ? y.size() : outside) << " of " << y.size()
                << " samples have " << sc.variable << " outside the calibrated range ["
                << FormatDouble(sc.values.front()) << ", " << FormatDouble(sc.values.back()) << "] "
                << sc.variable_unit << ": the nearest end set compensated them\n";
  } else {
    const bool has_x = t.HasColumn(c.format.x_column);
    const std::vector<double> x = has_x ? t.Numeric(c.format.x_column) : std::vector<double>{};
    start = ResolveInitialState(c.initial_state, sp.params, sp.mode, x, y);
    bad = CompensateArrays(sp.params, sp.mode, y, threads, c.batch_min_samples, c.wrap, yc, eh,
                           start.state);
  }
  if (bad < y.size())  // never a non-finite value in an output
    throw std::invalid_argument(
        LineOf(t, bad) + ": the compensated value is not finite (y = " + FormatDouble(y[bad]) +
        ", model " + c.params + "); nothing written");
  const std::string how = "xmrsim " + std::string(kVersion) + " compensate: " + c.input + " with " +
                          c.params + " (" + cmp::ToString(sp.mode) +
                          ", N = " + std::to_string(sp.params.num_domains()) +
                          (schedule_note.empty() ? "" : ", " + schedule_note) + ")";
  if (IsHdf5Path(c.output) && IsHdf5Path(c.input)) {
    // HDF5 to HDF5: the input file whole, with its datasets, units and root attributes.
    WriteCompensatedCopyHdf5(c.output, c.force, c.input, "validation", yc, eh, sp.unit, how);
  } else if (IsHdf5Path(c.output)) {
    // Every kept column (numbers only) and the two new ones, with the log's units where its
    // header gave them, else the parameters' for x and y.
    std::vector<std::pair<std::string, std::vector<double>>> cols;
    std::vector<std::pair<std::string, std::string>> units;
    for (size_t i = 0; i < t.header.size(); ++i) {
      if (!keep[i]) continue;
      cols.emplace_back(t.header[i], t.Numeric(t.header[i]));
      if (i < t.units.size() && !t.units[i].empty()) units.emplace_back(t.header[i], t.units[i]);
    }
    cols.emplace_back("y_comp", yc);
    cols.emplace_back("e_hat", eh);
    for (const auto& [k, v] :
         std::vector<std::pair<std::string, std::string>>{{c.format.x_column, sp.unit},
                                                          {c.format.y_column, sp.unit},
                                                          {"y_comp", sp.unit},
                                                          {"e_hat", sp.unit},
                                                          {"time", "s"},
                                                          {"time_s", "s"}})
      units.emplace_back(k, v);  // after the header's: the first match wins
    WriteLogHdf5(c.output, c.force, "validation", cols, units, how);
  } else {
    // The input's delimiter, its columns (quoted again where needed, units as it gave them),
    // then y_comp and e_hat, with units when asked or when the input's y had one.
    const char d = c.format.Delimiter();
    const bool units = c.units_in_header || !t.Unit(c.format.y_column).empty();
    WriteAtomically(c.output, c.force, [&](std::ostream& os) {
      for (size_t i = 0; i < t.header.size(); ++i)
        if (keep[i])
          os << CsvCell(
                    t.header[i] +
                        (i < t.units.size() && !t.units[i].empty() ? " [" + t.units[i] + "]" : ""),
                    d)
             << d;
      const std::string u = units ? " [" + sp.unit + "]" : "";
      os << "y_comp" << u << d << "e_hat" << u << "\n";
      for (size_t r = 0; r < t.rows.size(); ++r) {
        for (size_t i = 0; i < t.rows[r].size(); ++i)
          if (keep[i]) os << CsvCell(t.rows[r][i], d) << d;
        os << FormatDouble(yc[r]) << d << FormatDouble(eh[r]) << "\n";
      }
    });
  }
  out << "compensated " << y.size() << " samples (" << cmp::ToString(sp.mode)
      << ", N = " << sp.params.num_domains() << (schedule_note.empty() ? "" : ", " + schedule_note)
      << "); wrote " << c.output << "\n";
  out << "initial state: " << cmp::ToString(start.state) << " (" << start.reason << ")\n";
  if (!replaced.empty())
    out << "the input's " << replaced
        << (replaced.find(" and ") == std::string::npos ? " is" : " are") << " this model's in "
        << c.output << " (" << c.input << " is unchanged)\n";
  return 0;
}

// The command line: `xmrsim compensate` and its options (main.cc dispatches).
Command AddCompensateCommand(CLI::App& app) {
  auto comp = std::make_shared<CompensateCommand>();
  auto* p =
      app.add_subcommand("compensate", "compensate a log (CSV with y) with calibrated parameters");
  p->add_option("log", comp->input, "log CSV")->required();
  p->add_option("--params", comp->params, "PARAMS.json from calibrate")->required();
  p->add_option("-o,--output", comp->output,
                "CSV (or HDF5 for .h5) to write: the input columns plus y_comp and e_hat")
      ->required();
  p->add_flag("--force", comp->force,
              "replace an existing output file, and the log's own y_comp and e_hat columns");
  p->add_flag("--units-in-header", comp->units_in_header,
              "write the unit into the new columns' headers, e.g. y_comp [deg]");
  p->add_flag("--wrap", comp->wrap,
              "y_comp within [0, period) even for an unwrapped y (default: as the input)");
  p->add_option("--schedule-value", comp->schedule_value,
                "a scheduled model at this value of its variable (a fixed install)")
      ->check(Finite(-1e300, 1e300));
  p->add_option("--schedule-column", comp->schedule_column,
                "a scheduled model driven per sample by this column of the log, e.g. "
                "field_channel");
  p->add_option("--initial-state", comp->initial_state,
                "the model's state at the log's start: auto (from the first motion, with the "
                "log's x; else neutral), neutral, up or down (arrived moving up / down)")
      ->capture_default_str();
  p->add_option("-j,--threads", comp->threads,
                "threads of the batch path for long logs (default 1, as every command; 0 = every "
                "core; the same result for any)")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  AddLogFormatOptions(p, &comp->format, false);
  return {p, [comp](const GlobalFlags&, std::ostream& text) { return RunCompensate(*comp, text); }};
}

}  // namespace xmr::app
