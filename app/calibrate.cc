#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/fitting/model_choice.h"
#include "xmrsim/fitting/refine.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/sim/sweep.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

namespace {

// The options of a calibrate command, checked (std::invalid_argument naming the option).
cmp::CalibrationOptions OptionsOf(const CalibrateCommand& c) {
  // The command line's ranges, here so that every caller (the Python module too) meets them.
  auto range = [](const char* option, long long v, long long lo, long long hi, const char* zero) {
    if (v < lo || v > hi)
      throw std::invalid_argument(std::string(option) + " " + std::to_string(v) + "; expected " +
                                  std::to_string(lo == 0 ? 1 : lo) + " to " + std::to_string(hi) +
                                  (lo == 0 ? std::string(", or 0 = ") + zero : std::string()));
  };
  range("--domains", c.domains, 0, 4096, "auto");
  range("--max-domains", c.max_domains, 0, 64, "--domains");
  range("--filter", c.filter_window, 0, 100000, "off");
  range("--modulation-order", c.modulation_order, 0, 16, "auto");
  range("--common-mode-period", c.common_mode_periods, 0, 16, "auto");
  if (!(c.length >= 0)) throw std::invalid_argument("--length must be > 0, or omitted to detect L");
  cmp::CalibrationOptions o;
  o.num_domains = c.domains;
  o.length = c.length;
  o.input = cmp::ParseModelInput(c.model_input);
  o.period = c.format.Period();
  o.filter_window = c.filter_window;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  o.mode = cmp::ParseMode(c.mode, o.input);
  o.method = cmp::ParseCalibrationMethod(c.method);
  o.common_mode_periods = c.common_mode_periods;  // 0: auto (compensator/calibration.h)
  o.min_self_check_gain = c.min_self_check_gain;
  if (!o.IsValid(&why)) throw std::invalid_argument("--min-self-check-gain: " + why);
  if (c.model == "position" && c.holdout.empty())
    throw std::invalid_argument(
        "--model position needs --holdout LOG: the position model is kept only when it beats "
        "the plain model on held-out data");
  if (c.model == "position" && c.refine)
    throw std::invalid_argument("--model position and --refine cannot be combined");
  return o;
}

}  // namespace

CalibrationOutcome CalibrateLogs(const CalibrateCommand& c, const LogArrays& sweep,
                                 const LogArrays* holdout) {
  std::ostringstream out;
  // Bounded work, as for a file (--max-samples): arrays from Python meet the same limit.
  for (const LogArrays* l : {&sweep, holdout})
    if (l && static_cast<double>(l->x.size()) > c.format.max_samples)
      throw std::invalid_argument(l->name + ": " + WholeNumber(static_cast<double>(l->x.size())) +
                                  " samples; the limit is " + WholeNumber(c.format.max_samples) +
                                  " (raise it with --max-samples)");
  fitting::ModelChoiceOptions mo;
  mo.calibration = OptionsOf(c);
  mo.mode = cmp::ParseMode(c.mode, mo.calibration.input);
  mo.position = c.model == "position";
  mo.modulation_order = c.modulation_order;
  mo.refine = c.refine;
  // The search over N: up to --max-domains, else --domains, else (auto) the first N an automatic
  // calibration starts from.
  mo.selection.max_domains =
      c.max_domains > 0 ? c.max_domains : (c.domains > 0 ? c.domains : cmp::kAutoFirstDomains);
  if (mo.position && !holdout) throw std::invalid_argument("--model position needs --holdout LOG");
  std::optional<fitting::HeldOutLog> h;
  if (holdout)
    h = fitting::HeldOutLog{holdout->name + " (--holdout)",
                            "the held-out log " + holdout->name,
                            holdout->x,
                            holdout->y,
                            {}};
  fitting::ModelChoice mc;
  try {
    mc = fitting::ChooseModel(sweep.x, sweep.y, h ? &*h : nullptr, mo);
  } catch (const fitting::RefinementFailed& e) {  // the sweep's fault
    throw std::invalid_argument(sweep.name + ": " + e.what());
  }
  cmp::CalibrationSummary& s = mc.calibration;
  if (!s.success) {  // the log was read; its content admits no model: status 3
    std::string hint;
    const double period = c.format.Period();
    if (period > 0 && !sweep.x.empty()) {
      // A reference read in the wrong unit: values beyond one period, or steps beyond half of
      // one (which unwrap the wrong way), are what a length read as an angle looks like.
      const auto [lo, hi] = std::minmax_element(sweep.x.begin(), sweep.x.end());
      double step = 0;
      for (size_t k = 1; k < sweep.x.size(); ++k)
        step = std::max(step, std::abs(sweep.x[k] - sweep.x[k - 1]));
      if (*lo < 0 || *hi >= period || step > 0.5 * period)
        hint = "; its x spans " + FormatDouble(*lo) + " to " + FormatDouble(*hi) +
               (step > 0.5 * period ? " in steps up to " + FormatDouble(step) : "") + ", read in " +
               c.format.unit + " with a period of " + FormatDouble(period) +
               ": if the log is in another unit, give it (--unit mm, um, m or rad, and --period)";
    }
    throw NotCalibratable(sweep.where(s.failure_index) + ": calibration failed: " + s.message +
                          hint);
  }
  StoredParams sp;
  sp.model_input = mo.calibration.input;
  sp.mode = mo.mode;
  sp.params = mc.params;
  sp.length = s.length;
  json refinement, model_selection;
  if (mo.position) {
    json lengths = json::array();
    for (const fitting::ModelCandidate& m : mc.candidates) {
      json l = {{"length", m.plain.length}, {"holdout_hme_plain", m.hme_plain}};
      if (std::isfinite(m.hme_position)) l["holdout_hme_position"] = m.hme_position;
      lengths.push_back(l);
    }
    const fitting::ModelCandidate& chosen = mc.candidates[mc.chosen_candidate];
    const bool keep = mc.model == "position";
    const double h_plain = mc.selection_hme_plain, h_pos = mc.selection_hme_position;
    model_selection = {
        {"holdout", holdout->name},
        {"holdout_hme_plain", h_plain},
        {"chose", mc.model},
        {"modulation_order", c.modulation_order},
        {"length", s.length},
        {"length_from", mc.chosen_candidate > 0 ? "a near tie of the sweep's residual, chosen on "
                                                  "the held-out log"
                                                : "the sweep's least residual"},
        {"lengths", lengths},
        {"chosen_by",
         mc.by_halves ? "the mean HME of the held-out log's two halves" : "the held-out log's HME"},
        {"holdout_start", mc.selection_start.Describe()},
        {"holdout_first_rated", mc.selection_start.first_rated}};
    if (std::isfinite(h_pos)) model_selection["holdout_hme_position"] = h_pos;
    if (!chosen.position_failed.empty())
      model_selection["position_failed"] = chosen.position_failed;
    out << "position model: held-out HME plain " << h_plain << ", position "
        << (std::isfinite(h_pos) ? std::to_string(h_pos) : std::string("(not fitted)"))
        << "; chose " << (keep ? "position" : "plain") << "\n";
  }
  json verification;
  if (mc.verified) {
    const cmp::HeldOutRating& v = mc.verification;
    verification = {{"holdout", holdout->name},    {"hme_before", v.before.hme},
                    {"hme_after", v.after.hme},    {"gain", v.gain},
                    {"start", v.start.Describe()}, {"first_rated", v.start.first_rated},
                    {"vetoed", mc.vetoed}};
    out << "held-out verification on " << holdout->name << ": HME " << v.before.hme << " -> "
        << v.after.hme << " (" << 100.0 * v.gain << "%; " << v.start.Describe() << ")\n";
  }
  if (mc.refined && holdout) {
    const fitting::SelectionSummary& sel = mc.selection;
    sp.length = sel.length;
    out << sel.BriefReport();
    refinement = {{"initial_objective", sel.refined.initial_cost},
                  {"refined_objective", sel.refined.final_cost},
                  {"domains", sel.domains},
                  {"length", sel.length},
                  {"holdout", holdout->name},
                  {"holdout_hme_before", sel.holdout_hme_before},
                  {"holdout_hme_paper", sel.holdout_hme_paper},
                  {"holdout_hme_refined", sel.holdout_hme_refined},
                  {"chose", fitting::ToString(sel.choice)}};
  } else if (mc.refined) {
    const fitting::RefineSummary& r = mc.refinement;
    out << r.BriefReport();
    refinement = {{"initial_objective", r.initial_cost},
                  {"refined_objective", r.final_cost},
                  {"domains", r.params.num_domains()}};
  }
  sp.unit = c.format.unit;
  sp.source = std::filesystem::path(sweep.name).filename().string();
  if (sp.mode == cmp::CompensationMode::kInverse) {
    try {
      cmp::InverseOf(sp.params);  // throws if impossible
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(sweep.name + ": --mode inverse: " + e.what() +
                                  "; try --mode feed_output");
    }
  }
  json pj = json::parse(ParamsToJson(sp, &s));
  if (!refinement.is_null()) pj["refinement"] = refinement;
  if (!model_selection.is_null()) pj["model_selection"] = model_selection;
  if (!verification.is_null()) pj["verification"] = verification;
  out << s.BriefReport();
  CalibrationOutcome r;
  r.params_json = pj.dump(2) + "\n";
  r.compensable = s.compensable;
  r.verdict = s.verdict;
  r.report = out.str();
  r.mode = cmp::ToString(sp.mode);
  return r;
}

namespace {

// FILE@VALUE: the value of a sweep's set given on the command line (when the text after the
// last '@' is a number and the whole text names no file).
struct SetInput {
  std::string path;
  double value = 0.0;
  bool given = false;
};
SetInput SplitSetInput(const std::string& spec) {
  const size_t at = spec.rfind('@');
  std::error_code ec;
  if (at == std::string::npos || at == 0 || std::filesystem::exists(spec, ec)) return {spec};
  const std::string v = spec.substr(at + 1);
  double value = 0;
  if (!ParseFinite(v, &value))
    throw std::invalid_argument(spec + ": '" + Echo(v) +
                                "' after '@' is not a finite number; expected FILE@VALUE");
  return {spec.substr(0, at), value, true};
}

// calibrate --schedule VAR SWEEP...: one set per sweep (the same options), ordered by value.
int RunCalibrateSchedule(const CalibrateCommand& c, std::ostream& json_out) {
  std::ostream& out = c.json ? NullStream() : json_out;
  OptionsOf(c);
  if (c.model != "plain" || c.refine)
    throw std::invalid_argument(
        "--schedule: a scheduled model is made of plain models; --model position and --refine "
        "cannot be scheduled");
  if (!c.holdout.empty())
    throw std::invalid_argument(
        "--schedule: --holdout is not used by a scheduled model (its sets are cross-checked by "
        "leaving one out); verify the schedule with `compensate --schedule-column` and `hme`");
  if (cmp::ParseMode(c.mode, cmp::ParseModelInput(c.model_input)) !=
      cmp::CompensationMode::kFeedOutput)
    throw std::invalid_argument(
        "--schedule: a scheduled model runs in feed_output mode; expected --input output (the "
        "default) or --mode feed_output");
  const size_t k = c.inputs.size();
  if (k < 2 || k > static_cast<size_t>(cmp::ScheduledParams::kMaxSets))
    throw std::invalid_argument(
        "--schedule " + c.schedule + ": " + std::to_string(k) + " sweeps; expected 2.." +
        std::to_string(cmp::ScheduledParams::kMaxSets) + ", one per set (FILE or FILE@VALUE)");
  const cmp::ScheduleInterpolation interp =
      cmp::ParseScheduleInterpolation(c.schedule_interpolation);
  if (!c.output.empty()) CheckOutputPath(c.output, c.force);
  struct Set {
    SetInput in;
    std::string unit;
    LogArrays sweep;
    StoredParams params;
    json calibration;
    bool compensable = true;
    std::string verdict;
  };
  std::vector<Set> sets;
  for (const std::string& spec : c.inputs) {
    Set s;
    s.in = SplitSetInput(spec);
    const auto t = std::make_shared<const CsvTable>(LoadTable(s.in.path, "calibration", c.format));
    if (!s.in.given) {
      s.in.value = sim::QuantilesOf(t->Numeric(c.schedule)).median;
      s.unit = t->Unit(c.schedule);
    }
    s.sweep = LogArrays{s.in.path, LogColumn(*t, c.format.x_column, c.format),
                        LogColumn(*t, c.format.y_column, c.format),
                        [t](size_t i) { return LineOf(*t, i); }};
    sets.push_back(std::move(s));
  }
  std::sort(sets.begin(), sets.end(),
            [](const Set& a, const Set& b) { return a.in.value < b.in.value; });
  for (size_t j = 1; j < k; ++j) {
    if (!(sets[j].in.value > sets[j - 1].in.value))
      throw std::invalid_argument(sets[j].in.path + " and " + sets[j - 1].in.path + ": both at " +
                                  c.schedule + " = " + FormatDouble(sets[j].in.value) +
                                  "; expected one sweep per value");
    if (sets[j].unit != sets[0].unit)
      throw std::invalid_argument(sets[j].in.path + ": column '" + c.schedule + "' is in '" +
                                  Echo(sets[j].unit) + "' but " + sets[0].in.path + "'s in '" +
                                  Echo(sets[0].unit) + "'; expected one unit");
  }
  cmp::ScheduledParams sched;
  sched.variable = c.schedule;
  sched.variable_unit = sets[0].unit;
  sched.interpolation = interp;
  StoredParams sp;
  std::ostringstream report;
  size_t refused = 0;
  // Every set has the same N (the schedule interpolates domain by domain): with --domains auto,
  // the middle set's sweep chooses it for all.
  int domains = c.domains;
  if (domains == 0) {
    const Set& mid = sets[k / 2];
    CalibrateCommand one = c;
    one.input = mid.in.path;
    domains = ParseParamsJson(CalibrateLogs(one, mid.sweep, nullptr).params_json, mid.in.path)
                  .params.num_domains();
    report << "N = " << domains << " for every set, chosen by the data on " << mid.in.path << "\n";
  }
  for (Set& s : sets) {
    CalibrateCommand one = c;
    one.domains = domains;
    one.input = s.in.path;
    const CalibrationOutcome r = CalibrateLogs(one, s.sweep, nullptr);
    s.params = ParseParamsJson(r.params_json, s.in.path);
    s.calibration = json::parse(r.params_json).value("calibration", json::object());
    s.compensable = r.compensable;
    s.verdict = r.verdict;
    refused += r.compensable ? 0 : 1;
    sched.values.push_back(s.in.value);
    sched.sets.push_back(s.params.params);
    sp.set_lengths.push_back(s.params.length);
    sp.set_sources.push_back(std::filesystem::path(s.in.path).filename().string());
    report << "set at " << c.schedule << " = " << s.in.value
           << (sched.variable_unit.empty() ? "" : " " + sched.variable_unit) << " (" << s.in.path
           << "): L = " << s.params.length << " " << c.format.unit
           << ", sum w = " << s.params.params.total_weight();
    if (s.calibration.value("self_check", json()).is_object())
      report << ", self-check gain " << std::setprecision(3)
             << 100.0 * s.calibration["self_check"].value("gain", 0.0) << "%"
             << std::setprecision(6);
    report << (s.compensable ? "" : "; not compensable: " + s.verdict) << "\n";
  }
  std::string why;
  if (!sched.IsValid(&why)) throw std::invalid_argument("--schedule: " + why);
  sp.schedule = sched;
  sp.params = sched.sets.front();
  sp.unit = c.format.unit;
  sp.model_input = cmp::ModelInput::kOutput;
  sp.mode = cmp::CompensationMode::kFeedOutput;
  json pj = json::parse(ScheduleToJson(sp, {}));
  // Leave one out: every inner set's sweep compensated by the schedule built without it, at its
  // value: how well the interpolation stands in for a calibration at that distance.
  json cross = json::array();
  const double period = c.format.Period();
  for (size_t j = 1; j + 1 < k; ++j) {
    cmp::ScheduledParams rest = sched;
    rest.values.erase(rest.values.begin() + static_cast<std::ptrdiff_t>(j));
    rest.sets.erase(rest.sets.begin() + static_cast<std::ptrdiff_t>(j));
    const double settle = period > 0 ? period : 2.0 * sp.set_lengths[j];
    const cmp::SelfCheck left =
        cmp::RateOnSweep(sets[j].sweep.x, sets[j].sweep.y, rest.At(sched.values[j]),
                         cmp::CompensationMode::kFeedOutput, period, settle);
    const cmp::SelfCheck own = cmp::RateOnSweep(sets[j].sweep.x, sets[j].sweep.y, sched.sets[j],
                                                cmp::CompensationMode::kFeedOutput, period, settle);
    if (!left.valid || !own.valid) continue;
    cross.push_back(
        {{"value", sched.values[j]}, {"gain_left_out", left.gain}, {"gain_own", own.gain}});
    report << "leave-one-out at " << c.schedule << " = " << sched.values[j]
           << ": the other sets' schedule gains " << std::setprecision(3) << 100.0 * left.gain
           << "% on its sweep, its own calibration " << 100.0 * own.gain << "%\n"
           << std::setprecision(6);
  }
  pj["schedule"]["cross_check"] = cross;
  for (size_t j = 0; j < k; ++j) pj["schedule"]["sets"][j]["calibration"] = sets[j].calibration;
  const std::string text = pj.dump(2) + "\n";
  if (!c.output.empty()) WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << text; });
  if (c.json) json_out << text;
  out << report.str() << (c.output.empty() ? "" : "wrote " + c.output + " ") << "(scheduled over "
      << c.schedule << ", " << k << " sets, " << cmp::ToString(interp) << " interpolation)\n";
  if (refused == k) {
    std::cerr << "xmrsim: no set is compensable: the schedule is the identity model\n";
    return kExitNotCompensable;
  }
  if (refused > 0)
    std::cerr << "xmrsim: warning: " << refused << " of " << k
              << " sets are not compensable (identity there; see the report)\n";
  return 0;
}

}  // namespace

int RunCalibrate(const CalibrateCommand& command, std::ostream& json_out) {
  CalibrateCommand c = command;
  if (!c.inputs.empty()) c.input = c.inputs.front();
  if (c.output.empty() && !c.json)  // somewhere for the parameters to go
    throw std::invalid_argument(
        "calibrate: -o PARAMS.json is required (or --json to print the "
        "parameters)");
  if (!c.schedule.empty()) return RunCalibrateSchedule(c, json_out);
  if (c.inputs.size() > 1)
    throw std::invalid_argument(std::to_string(c.inputs.size()) +
                                " sweeps given; expected one (or --schedule VARIABLE with one "
                                "sweep per set)");
  std::ostream& out = c.json ? NullStream() : json_out;  // --json: the parameters alone
  OptionsOf(c);                                          // the options' faults before any file's
  if (!c.output.empty()) CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  LogArrays sweep{c.input, LogColumn(t, c.format.x_column, c.format),
                  LogColumn(t, c.format.y_column, c.format),
                  [&t](size_t k) { return LineOf(t, k); }};
  std::optional<CsvTable> h;
  std::optional<LogArrays> hold;
  if (!c.holdout.empty()) {
    h = LoadTable(c.holdout, "validation", c.format);
    hold = LogArrays{c.holdout, LogColumn(*h, c.format.x_column, c.format),
                     LogColumn(*h, c.format.y_column, c.format),
                     [&h](size_t k) { return LineOf(*h, k); }};
  }
  const CalibrationOutcome r = CalibrateLogs(c, sweep, hold ? &*hold : nullptr);
  if (!c.output.empty())
    WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << r.params_json; });
  if (c.json) json_out << r.params_json;
  // The last line says what was written (after refinement and selection, whatever the lines
  // above said of the calibrations they compared).
  const json written = json::parse(r.params_json);
  out << r.report << (c.output.empty() ? "the model" : "wrote " + c.output)
      << ": N = " << written.value("domains", 0)
      << ", L = " << FormatDouble(written.value("length", 0.0)) << " " << c.format.unit << ", mode "
      << r.mode << (written.value("modulation", json()).is_array() ? ", with a position model" : "")
      << "\n";
  if (!r.compensable) {
    std::cerr << "xmrsim: " << c.input << ": " << r.verdict << "\n";
    return kExitNotCompensable;
  }
  return 0;
}

// The command line: `xmrsim calibrate` and its options (main.cc dispatches).
Command AddCalibrateCommand(CLI::App& app) {
  auto cal = std::make_shared<CalibrateCommand>();
  auto* c = app.add_subcommand("calibrate",
                               "calibrate the Lagging-domain model on one sweep (CSV: x, y)");
  c->add_option("sweep", cal->inputs,
                "calibration sweep (CSV, or HDF5 /calibration); with --schedule one per set, "
                "FILE or FILE@VALUE")
      ->required();
  c->add_option("--schedule", cal->schedule,
                "a scheduled model over this variable: a column of the sweeps (its median is "
                "each set's value, unless given as FILE@VALUE), e.g. field_channel or distance")
      ->check([](const std::string& v) {
        return v.empty() ? std::string("expected a variable name") : std::string();
      });
  c->add_option("--schedule-interpolation", cal->schedule_interpolation,
                "with --schedule: geometric (the weights' sum geometric, lags and shares "
                "linear) or linear")
      ->check(CLI::IsMember({"geometric", "linear"}))
      ->capture_default_str();
  c->add_option("-o,--output", cal->output, "PARAMS.json to write (optional with --json)");
  c->add_option("-N,--domains", cal->domains,
                "number of domains N, or auto: chosen by the sweep's fit residual, 1 to 16 "
                "(docs/compensator.md)")
      ->transform(AutoOrRange(1, 4096))
      ->default_str("auto");
  c->add_option("-L,--length", cal->length, "saturation length L in --unit (default: detected)")
      ->check(Finite(0, 1e12));
  c->add_option("--input", cal->model_input, "signal fed to the model: output or reference")
      ->check(CLI::IsMember({"output", "reference"}))
      ->capture_default_str();
  c->add_option("--mode", cal->mode, "compensation mode: auto, feed_output or inverse")
      ->check(CLI::IsMember({"auto", "feed_output", "inverse"}))
      ->capture_default_str();
  c->add_option("--filter", cal->filter_window, "Hamming smoothing window [samples], 0 = off")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  c->add_flag("--refine", cal->refine, "refine phi and w with Ceres after the paper's calibration");
  c->add_option("--max-domains", cal->max_domains,
                "with --holdout: search N = 1..max (default: --domains)")
      ->check(CLI::Range(0, 64));
  c->add_option("--holdout", cal->holdout,
                "held-out log (CSV or HDF5): scores the N and L search (--refine), chooses the "
                "model (--model position) and verifies it: a model that makes it worse is "
                "refused (identity, exit 3)");
  c->add_option("--method", cal->method,
                "whole_sweep (the whole sweep fitted, w >= 0) or paper (segment slopes)")
      ->check(CLI::IsMember({"whole_sweep", "paper"}))
      ->capture_default_str();
  c->add_option("--model", cal->model,
                "plain, or position (weights scaled by a Fourier series in the measured angle; "
                "kept only when it beats plain on --holdout)")
      ->check(CLI::IsMember({"plain", "position"}))
      ->capture_default_str();
  c->add_option("--modulation-order", cal->modulation_order,
                "with --model position: harmonics of the period in the weights' Fourier series, "
                "or auto (1 to 8, by the fit residual)")
      ->transform(AutoOrRange(1, 16))
      ->default_str("2");
  c->add_option("--common-mode-period", cal->common_mode_periods,
                "span of the common-mode error in periods (0 = auto: 1; 2 when it cuts the fit "
                "residual by over 10%, as an AMR log's pole-pair error does; the sweep's whole "
                "span when that cuts it by 10% again, as a scale's pitch errors do)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  c->add_option("--min-self-check-gain", cal->min_self_check_gain,
                "below this gain on its own sweep the model is refused: the identity model is "
                "written and the exit status is 3 (negative: never refuse)")
      ->check(Finite(-1e6, 1))
      ->capture_default_str();
  c->add_flag("--force", cal->force, "replace an existing output file");
  c->add_flag("--json", cal->json, "print the parameters written (JSON) instead of the report");
  AddLogFormatOptions(c, &cal->format);
  return {c, [cal](const GlobalFlags&, std::ostream& text) {
            return RunCalibrate(*cal, cal->json ? std::cout : text);
          }};
}

}  // namespace xmr::app
