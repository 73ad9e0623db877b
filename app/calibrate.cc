#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "app/commands.h"
#include "app/support.h"
#include "compensator/calibration.h"
#include "fitting/refine.h"
#include "io/params_json.h"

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
  if (c.domains < 1)
    throw std::invalid_argument("--domains " + std::to_string(c.domains) + "; expected N >= 1");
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
  if (!s.success)
    throw std::invalid_argument(sweep.where(s.failure_index) +
                                ": calibration failed: " + s.message);
  sp.params = s.params;
  sp.length = s.length;
  json refinement, model_selection;
  if (c.model == "position") {
    cmp::CalibrationOptions op = o;
    op.position_model = true;
    op.modulation_order = c.modulation_order;
    const cmp::CalibrationSummary ps = cmp::Calibrate(x, y, op);
    const auto& hx = holdout->x;
    const auto& hy = holdout->y;
    cmp::HmeOptions ho;
    ho.period = period;
    CheckHoldout(holdout->name, hx, hy, ho);
    auto hme_after = [&](const cmp::LaggingDomainParams& p) {
      std::vector<double> yc(hy.size());
      cmp::CompensateLog(p, sp.mode, hy, yc, {});
      const auto r = cmp::ComputeHme(hx, yc, ho);
      if (!r.valid) throw std::invalid_argument(holdout->name + ": " + r.message);
      return r.hme;
    };
    const double h_plain = hme_after(s.params);
    const double h_pos = ps.success && ps.compensable ? hme_after(ps.params) : HUGE_VAL;
    const bool keep = h_pos < h_plain;
    if (keep) sp.params = ps.params;
    model_selection = {{"holdout", holdout->name},
                       {"holdout_hme_plain", h_plain},
                       {"chose", keep ? "position" : "plain"},
                       {"modulation_order", c.modulation_order}};
    if (std::isfinite(h_pos)) model_selection["holdout_hme_position"] = h_pos;
    if (!ps.success) model_selection["position_failed"] = ps.message;
    out << "position model: held-out HME plain " << h_plain << ", position "
        << (std::isfinite(h_pos) ? std::to_string(h_pos) : std::string("(not fitted)"))
        << "; chose " << (keep ? "position" : "plain") << "\n";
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
      so.max_domains = c.max_domains > 0 ? c.max_domains : c.domains;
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
  out << s.BriefReport();
  CalibrationOutcome r;
  r.params_json = pj.dump(2) + "\n";
  r.compensable = s.compensable;
  r.verdict = s.verdict;
  r.report = out.str();
  r.mode = cmp::ToString(sp.mode);
  return r;
}

int RunCalibrate(const CalibrateCommand& c, std::ostream& json_out) {
  std::ostream& out = c.json ? NullStream() : json_out;  // --json: the parameters alone
  OptionsOf(c);                                          // the options' faults before any file's
  CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  LogArrays sweep{c.input, t.Numeric(c.format.x_column), t.Numeric(c.format.y_column),
                  [&t](size_t k) { return LineOf(t, k); }};
  std::optional<CsvTable> h;
  std::optional<LogArrays> hold;
  if (!c.holdout.empty() && (c.model == "position" || c.refine)) {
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
