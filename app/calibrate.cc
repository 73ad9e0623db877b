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

#include "app/commands.h"
#include "app/support.h"
#include "common/errors.h"
#include "common/format.h"
#include "compensator/calibration.h"
#include "compensator/held_out.h"
#include "fitting/refine.h"
#include "io/files.h"
#include "io/params_json.h"
#include "sim/sweep.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

namespace {

// A held-out log must be rateable by itself; its faults are its own, not the sweep's.
void CheckHoldout(const std::string& path, const std::vector<double>& x,
                  const std::vector<double>& y, const cmp::HmeOptions& o) {
  const cmp::HmeResult r = cmp::ComputeHme(x, y, o);
  if (!r.valid) throw std::invalid_argument(path + " (--holdout): " + r.message);
}

}  // namespace

namespace {

// The options of a calibrate command, checked (std::invalid_argument naming the option).
cmp::CalibrationOptions OptionsOf(const CalibrateCommand& c) {
  if (c.domains < 0)
    throw std::invalid_argument("--domains " + std::to_string(c.domains) +
                                "; expected N >= 1, or auto");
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
  const double period = c.format.Period();
  cmp::CalibrationOptions o = OptionsOf(c);
  StoredParams sp;
  sp.model_input = o.input;
  sp.mode = cmp::ParseMode(c.mode, o.input);
  const std::vector<double>& x = sweep.x;
  const std::vector<double>& y = sweep.y;
  if (c.model == "position" && !holdout)
    throw std::invalid_argument("--model position needs --holdout LOG");
  cmp::CalibrationSummary s = cmp::Calibrate(x, y, o);
  if (s.success) o.common_mode_periods = s.common_mode_periods;  // what auto chose, for the rest
  if (!s.success)  // the log was read; its content admits no model: status 3
    throw NotCalibratable(sweep.where(s.failure_index) + ": calibration failed: " + s.message);
  sp.params = s.params;
  sp.length = s.length;
  json refinement, model_selection;
  if (c.model == "position") {
    // N is chosen once, on the sweep at its own L (--domains auto): the candidates below vary L
    // and the model only, so every one has the plain summary's N.
    cmp::CalibrationOptions plain_at_n = o;
    if (plain_at_n.num_domains == 0) plain_at_n.num_domains = s.params.num_domains();
    cmp::CalibrationOptions op = plain_at_n;
    op.position_model = true;
    op.modulation_order = c.modulation_order;
    const cmp::CalibrationSummary ps = cmp::Calibrate(x, y, op);
    const auto& hx = holdout->x;
    const auto& hy = holdout->y;
    cmp::HmeOptions ho;
    ho.period = period;
    CheckHoldout(holdout->name, hx, hy, ho);
    // Both models at the sweep's L and at each near tie of its residual
    // (CalibrationSummary::length_candidates): the held-out log chooses among them all.
    struct Rated {
      cmp::CalibrationSummary plain;
      cmp::LaggingDomainParams position;
      bool has_position;
      std::string position_failed;
      double h_plain = HUGE_VAL, h_pos = HUGE_VAL;
    };
    std::vector<Rated> rated{
        {s, ps.params, ps.success && ps.compensable, ps.success ? "" : ps.message}};
    if (s.compensable)
      for (double l : s.length_candidates) {
        cmp::CalibrationOptions at = plain_at_n;
        at.length = l;
        const cmp::CalibrationSummary pl = cmp::Calibrate(x, y, at);
        if (!pl.success || !pl.compensable) continue;
        at = op;
        at.length = l;
        const cmp::CalibrationSummary pp = cmp::Calibrate(x, y, at);
        rated.push_back(
            {pl, pp.params, pp.success && pp.compensable, pp.success ? "" : pp.message});
      }
    // Every candidate rated on the same warm part of the held-out log (compensator/held_out.h).
    std::vector<cmp::LaggingDomainParams> models;
    for (const Rated& r : rated) {
      models.push_back(r.plain.params);
      if (r.has_position) models.push_back(r.position);
    }
    const cmp::WarmStart warm =
        cmp::FindWarmStart(hy, period, cmp::ForgettingTravel(models, sp.mode));
    // The choosing statistic, as `run`'s (sim/pipeline.cc): the mean HME of the rated part's
    // two halves, which weighs one extreme pair of passes half as much as the whole part's HME
    // does; the whole part's where a half is not visited both ways.
    const size_t from = warm.first_rated, mid = from + (hx.size() - from) / 2;
    auto part_hme = [&](const std::vector<double>& y, size_t a, size_t b) {
      return cmp::ComputeHme(std::span<const double>(hx).subspan(a, b - a),
                             std::span<const double>(y).subspan(a, b - a), ho);
    };
    const bool by_halves =
        mid > from && part_hme(hy, from, mid).valid && part_hme(hy, mid, hx.size()).valid;
    auto hme_after = [&](const cmp::LaggingDomainParams& p) {
      std::vector<double> yc(hy.size());
      cmp::CompensateLog(p, sp.mode, hy, yc, {});
      if (by_halves) return 0.5 * (part_hme(yc, from, mid).hme + part_hme(yc, mid, hx.size()).hme);
      const auto r = cmp::HmeFrom(hx, yc, from, ho);
      if (!r.valid) throw std::invalid_argument(holdout->name + ": " + r.message);
      return r.hme;
    };
    for (Rated& r : rated) {
      r.h_plain = hme_after(r.plain.params);
      if (r.has_position) r.h_pos = hme_after(r.position);
    }
    size_t best = 0;
    bool keep = false;
    double best_hme = HUGE_VAL;
    json lengths = json::array();
    for (size_t i = 0; i < rated.size(); ++i) {
      if (rated[i].h_plain < best_hme) best = i, keep = false, best_hme = rated[i].h_plain;
      if (rated[i].h_pos < best_hme) best = i, keep = true, best_hme = rated[i].h_pos;
      json l = {{"length", rated[i].plain.length}, {"holdout_hme_plain", rated[i].h_plain}};
      if (std::isfinite(rated[i].h_pos)) l["holdout_hme_position"] = rated[i].h_pos;
      lengths.push_back(l);
    }
    const Rated& chosen = rated[best];
    if (best > 0) {  // the near tie's summary, which still records the sweep's near ties
      std::vector<double> ties = s.length_candidates;
      s = chosen.plain;
      s.length_detected = true;
      s.length_candidates = std::move(ties);
      sp.length = s.length;
    }
    sp.params = keep ? chosen.position : chosen.plain.params;
    const double h_plain = chosen.h_plain, h_pos = chosen.h_pos;
    model_selection = {{"holdout", holdout->name},
                       {"holdout_hme_plain", h_plain},
                       {"chose", keep ? "position" : "plain"},
                       {"modulation_order", c.modulation_order},
                       {"length", s.length},
                       {"length_from", best > 0 ? "a near tie of the sweep's residual, chosen on "
                                                  "the held-out log"
                                                : "the sweep's least residual"},
                       {"lengths", lengths},
                       {"chosen_by", by_halves ? "the mean HME of the held-out log's two halves"
                                               : "the held-out log's HME"},
                       {"holdout_start", warm.Describe()},
                       {"holdout_first_rated", warm.first_rated}};
    if (std::isfinite(h_pos)) model_selection["holdout_hme_position"] = h_pos;
    if (!chosen.position_failed.empty())
      model_selection["position_failed"] = chosen.position_failed;
    out << "position model: held-out HME plain " << h_plain << ", position "
        << (std::isfinite(h_pos) ? std::to_string(h_pos) : std::string("(not fitted)"))
        << "; chose " << (keep ? "position" : "plain") << "\n";
  }
  // Held-out verification (not with --refine, whose search already scores the identity on the
  // held-out log): a model that makes the held-out log worse than the identity is refused.
  json verification;
  bool has_weight = false;
  for (double w : sp.params.w) has_weight = has_weight || w != 0.0;
  if (holdout && !c.refine && s.compensable && has_weight) {
    cmp::HmeOptions ho;
    ho.period = period;
    CheckHoldout(holdout->name, holdout->x, holdout->y, ho);
    // From a warm state: rated once the model has forgotten how it started.
    const cmp::WarmStart warm =
        cmp::FindWarmStart(holdout->y, period, cmp::ForgettingTravel(sp.params, sp.mode));
    const cmp::HeldOutRating rating =
        cmp::RateHeldOut(holdout->x, holdout->y, sp.params, sp.mode, ho, warm);
    if (!rating.valid) throw std::invalid_argument(holdout->name + ": " + rating.message);
    const cmp::HmeResult& before = rating.before;
    const cmp::HmeResult& after = rating.after;
    const bool veto = cmp::VetoOnHeldOut(&s, sp.params.w, !sp.params.modulation.empty(),
                                         "the held-out log " + holdout->name, before.hme, after.hme,
                                         o.min_self_check_gain);
    verification = {{"holdout", holdout->name},
                    {"hme_before", before.hme},
                    {"hme_after", after.hme},
                    {"gain", cmp::Gain(before.hme, after.hme)},
                    {"start", warm.Describe()},
                    {"first_rated", warm.first_rated},
                    {"vetoed", veto}};
    out << "held-out verification on " << holdout->name << ": HME " << before.hme << " -> "
        << after.hme << " (" << 100.0 * cmp::Gain(before.hme, after.hme) << "%; " << warm.Describe()
        << ")\n";
    if (veto) {
      sp.params = s.params;  // the plain fit's lags, w = 0: the identity
    }
  }
  if (c.refine && s.compensable) {
    const fitting::Trace cal{x, y};
    fitting::RefineOptions ro;
    ro.input = o.input;
    ro.period = period;
    if (holdout) {
      const fitting::Trace hold{holdout->x, holdout->y};
      cmp::HmeOptions ho;
      ho.period = period;
      CheckHoldout(holdout->name, hold.x, hold.y, ho);
      fitting::SelectionOptions so;
      // The search over N: up to --max-domains, else --domains, else (auto) the first N an
      // automatic calibration starts from.
      so.max_domains =
          c.max_domains > 0 ? c.max_domains : (c.domains > 0 ? c.domains : cmp::kAutoFirstDomains);
      so.mode = sp.mode;
      so.refine = ro;
      const fitting::SelectionSummary sel = fitting::SelectAndRefine(cal, hold, o, so);
      if (!sel.success) throw std::invalid_argument(sweep.name + ": " + sel.message);
      sp.params = sel.chosen;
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
    } else {
      const fitting::Trace traces[] = {cal};
      const fitting::RefineSummary r = fitting::Refine(s.params, traces, ro);
      if (!r.success) throw std::invalid_argument(sweep.name + ": " + r.message);
      sp.params = r.params;
      out << r.BriefReport();
      refinement = {{"initial_objective", r.initial_cost},
                    {"refined_objective", r.final_cost},
                    {"domains", r.params.num_domains()}};
    }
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
  CheckOutputPath(c.output, c.force);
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
    s.sweep = LogArrays{s.in.path, t->Numeric(c.format.x_column), t->Numeric(c.format.y_column),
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
    if (s.calibration.contains("self_check"))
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
  WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << text; });
  if (c.json) json_out << text;
  out << report.str() << "wrote " << c.output << " (scheduled over " << c.schedule << ", " << k
      << " sets, " << cmp::ToString(interp) << " interpolation)\n";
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
  if (!c.schedule.empty()) return RunCalibrateSchedule(c, json_out);
  if (c.inputs.size() > 1)
    throw std::invalid_argument(std::to_string(c.inputs.size()) +
                                " sweeps given; expected one (or --schedule VARIABLE with one "
                                "sweep per set)");
  std::ostream& out = c.json ? NullStream() : json_out;  // --json: the parameters alone
  OptionsOf(c);                                          // the options' faults before any file's
  CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  LogArrays sweep{c.input, t.Numeric(c.format.x_column), t.Numeric(c.format.y_column),
                  [&t](size_t k) { return LineOf(t, k); }};
  std::optional<CsvTable> h;
  std::optional<LogArrays> hold;
  if (!c.holdout.empty()) {
    h = LoadTable(c.holdout, "validation", c.format);
    hold = LogArrays{c.holdout, h->Numeric(c.format.x_column), h->Numeric(c.format.y_column),
                     [&h](size_t k) { return LineOf(*h, k); }};
  }
  const CalibrationOutcome r = CalibrateLogs(c, sweep, hold ? &*hold : nullptr);
  WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << r.params_json; });
  if (c.json) json_out << r.params_json;
  out << r.report << "wrote " << c.output << " (mode " << r.mode << ")\n";
  if (!r.compensable) {
    std::cerr << "xmrsim: " << c.input << ": " << r.verdict << "\n";
    return kExitNotCompensable;
  }
  return 0;
}

}  // namespace xmr::app
