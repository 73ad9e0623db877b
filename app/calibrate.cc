#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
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

int RunCalibrate(const CalibrateCommand& c, std::ostream& json_out) {
  std::ostream& out = c.json ? NullStream() : json_out;  // --json: the parameters alone
  const double period = c.format.Period();
  if (c.domains < 1)
    throw std::invalid_argument("--domains " + std::to_string(c.domains) + "; expected N >= 1");
  if (!(c.length >= 0)) throw std::invalid_argument("--length must be > 0, or omitted to detect L");
  cmp::CalibrationOptions o;
  o.num_domains = c.domains;
  o.length = c.length;
  o.input = cmp::ParseModelInput(c.model_input);
  o.period = period;
  o.filter_window = c.filter_window;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  StoredParams sp;
  sp.model_input = o.input;
  sp.mode = cmp::ParseMode(c.mode, o.input);
  o.mode = sp.mode;
  o.method = cmp::ParseCalibrationMethod(c.method);
  o.common_mode_periods = c.common_mode_periods;  // 0: auto (compensator/calibration.h)
  o.min_self_check_gain = c.min_self_check_gain;
  if (!o.IsValid(&why)) throw std::invalid_argument("--min-self-check-gain: " + why);
  CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  const auto x = t.Numeric(c.format.x_column);
  const auto y = t.Numeric(c.format.y_column);
  cmp::CalibrationSummary s = cmp::Calibrate(x, y, o);
  if (s.success) o.common_mode_periods = s.common_mode_periods;  // what auto chose, for the rest
  if (!s.success)
    throw std::invalid_argument(LineOf(t, s.failure_index) + ": calibration failed: " + s.message);
  sp.params = s.params;
  sp.length = s.length;
  json refinement, model_selection;
  if (c.model == "position") {
    if (c.holdout.empty())
      throw std::invalid_argument(
          "--model position needs --holdout LOG: the position model is kept only when it beats "
          "the plain model on held-out data");
    if (c.refine) throw std::invalid_argument("--model position and --refine cannot be combined");
    cmp::CalibrationOptions op = o;
    op.position_model = true;
    op.modulation_order = c.modulation_order;
    const cmp::CalibrationSummary ps = cmp::Calibrate(x, y, op);
    const CsvTable h = LoadTable(c.holdout, "validation", c.format);
    const auto hx = h.Numeric(c.format.x_column), hy = h.Numeric(c.format.y_column);
    cmp::HmeOptions ho;
    ho.period = period;
    CheckHoldout(c.holdout, hx, hy, ho);
    auto hme_after = [&](const cmp::LaggingDomainParams& p) {
      std::vector<double> yc(hy.size());
      cmp::CompensateLog(p, sp.mode, hy, yc, {});
      const auto r = cmp::ComputeHme(hx, yc, ho);
      if (!r.valid) throw std::invalid_argument(c.holdout + ": " + r.message);
      return r.hme;
    };
    const double h_plain = hme_after(s.params);
    const double h_pos = ps.success && ps.compensable ? hme_after(ps.params) : HUGE_VAL;
    const bool keep = h_pos < h_plain;
    if (keep) sp.params = ps.params;
    model_selection = {{"holdout", c.holdout},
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
    if (!c.holdout.empty()) {
      const CsvTable h = LoadTable(c.holdout, "validation", c.format);
      const fitting::Trace hold{h.Numeric(c.format.x_column), h.Numeric(c.format.y_column)};
      cmp::HmeOptions ho;
      ho.period = period;
      CheckHoldout(c.holdout, hold.x, hold.y, ho);
      fitting::SelectionOptions so;
      so.max_domains = c.max_domains > 0 ? c.max_domains : c.domains;
      so.mode = sp.mode;
      so.refine = ro;
      const fitting::SelectionSummary sel = fitting::SelectAndRefine(cal, hold, o, so);
      if (!sel.success) throw std::invalid_argument(c.input + ": " + sel.message);
      sp.params = sel.chosen;
      sp.length = sel.length;
      out << sel.BriefReport();
      refinement = {{"initial_objective", sel.refined.initial_cost},
                    {"refined_objective", sel.refined.final_cost},
                    {"domains", sel.domains},
                    {"length", sel.length},
                    {"holdout", c.holdout},
                    {"holdout_hme_before", sel.holdout_hme_before},
                    {"holdout_hme_paper", sel.holdout_hme_paper},
                    {"holdout_hme_refined", sel.holdout_hme_refined},
                    {"chose", fitting::ToString(sel.choice)}};
    } else {
      const fitting::Trace traces[] = {cal};
      const fitting::RefineSummary r = fitting::Refine(s.params, traces, ro);
      if (!r.success) throw std::invalid_argument(c.input + ": " + r.message);
      sp.params = r.params;
      out << r.BriefReport();
      refinement = {{"initial_objective", r.initial_cost},
                    {"refined_objective", r.final_cost},
                    {"domains", r.params.num_domains()}};
    }
  }
  sp.unit = c.format.unit;
  sp.source = std::filesystem::path(c.input).filename().string();
  if (sp.mode == cmp::CompensationMode::kInverse) {
    try {
      cmp::InverseOf(sp.params);  // throws if impossible
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(c.input + ": --mode inverse: " + e.what() +
                                  "; try --mode feed_output");
    }
  }
  json pj = json::parse(ParamsToJson(sp, &s));
  if (!refinement.is_null()) pj["refinement"] = refinement;
  if (!model_selection.is_null()) pj["model_selection"] = model_selection;
  WriteAtomically(c.output, c.force, [&](std::ostream& os) { os << pj.dump(2) << "\n"; });
  if (c.json) json_out << pj.dump(2) << "\n";
  out << s.BriefReport() << "wrote " << c.output << " (mode " << cmp::ToString(sp.mode) << ")\n";
  if (!s.compensable) {
    std::cerr << "xmrsim: " << c.input << ": " << s.verdict << "\n";
    return kExitNotCompensable;
  }
  return 0;
}

}  // namespace xmr::app
