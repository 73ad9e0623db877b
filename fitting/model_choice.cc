#include "xmrsim/fitting/model_choice.h"

#include <cmath>

namespace xmr::fitting {
namespace cmp = xmr::compensator;

bool ModelChoice::compensates() const {
  for (double w : params.w)
    if (w != 0.0) return true;
  return false;
}

namespace {

cmp::HmeOptions HmeOptionsFor(double period) {
  cmp::HmeOptions o;
  o.period = period;
  return o;
}

// Step 2: the plain and the position model at the sweep's L and at each near tie, rated on the
// held-out log's warm part.
void ChoosePositionModel(std::span<const double> x, std::span<const double> y, const HeldOutLog& h,
                         const ModelChoiceOptions& o, const cmp::CalibrationOptions& co,
                         ModelChoice* c) {
  // N is chosen once, on the sweep at its own L: the candidates vary L and the model only.
  cmp::CalibrationOptions plain_at_n = co;
  if (plain_at_n.num_domains == 0) plain_at_n.num_domains = c->calibration.params.num_domains();
  cmp::CalibrationOptions op = plain_at_n;
  op.position_model = true;
  op.modulation_order = o.modulation_order;
  auto candidate = [&](const cmp::CalibrationSummary& plain, bool given_length) {
    cmp::CalibrationOptions at = op;
    if (given_length) at.length = plain.length;
    const cmp::CalibrationSummary ps = cmp::Calibrate(x, y, at);
    ModelCandidate m;
    m.plain = plain;
    m.position = ps.params;
    m.has_position = ps.success && ps.compensable;
    if (!ps.success) m.position_failed = ps.message;
    return m;
  };
  c->candidates.push_back(candidate(c->calibration, false));
  if (c->calibration.compensable)
    for (double l : c->calibration.length_candidates) {
      cmp::CalibrationOptions at = plain_at_n;
      at.length = l;
      const cmp::CalibrationSummary plain = cmp::Calibrate(x, y, at);
      if (plain.success && plain.compensable) c->candidates.push_back(candidate(plain, true));
    }
  // Every candidate on the same warm part of the held-out log.
  std::vector<cmp::LaggingDomainParams> models;
  for (const ModelCandidate& m : c->candidates) {
    models.push_back(m.plain.params);
    if (m.has_position) models.push_back(m.position);
  }
  const double period = co.period;
  const cmp::HmeOptions ho = HmeOptionsFor(period);
  c->selection_start =
      cmp::FindWarmStart(h.lead_y, h.y, period, cmp::ForgettingTravel(models, o.mode));
  // The statistic: the mean HME of the rated part's two halves. HME is a maximum over passes and
  // grows with the motion rated, so one extreme pair of passes decides a whole part's ranking;
  // the halves' mean halves its weight (docs/compensator.md). Where a half is not visited both
  // ways, the whole rated part's HME.
  const size_t n = h.x.size(), from = c->selection_start.first_rated, mid = from + (n - from) / 2;
  auto part_hme = [&](std::span<const double> v, size_t a, size_t b) {
    return cmp::ComputeHme(h.x.subspan(a, b - a), v.subspan(a, b - a), ho);
  };
  c->by_halves = mid > from && part_hme(h.y, from, mid).valid && part_hme(h.y, mid, n).valid;
  auto rate = [&](const cmp::LaggingDomainParams& p) {
    const std::vector<double> yc = cmp::CompensateAfterLead(p, o.mode, h.lead_y, h.y);
    if (c->by_halves) return 0.5 * (part_hme(yc, from, mid).hme + part_hme(yc, mid, n).hme);
    const cmp::HmeResult r = cmp::HmeFrom(h.x, yc, from, ho);
    if (!r.valid) throw std::invalid_argument(h.name + ": " + r.message);
    return r.hme;
  };
  size_t best = 0;
  bool position = false;
  double best_hme = HUGE_VAL;
  for (size_t i = 0; i < c->candidates.size(); ++i) {
    ModelCandidate& m = c->candidates[i];
    m.hme_plain = rate(m.plain.params);
    m.hme_position = m.has_position ? rate(m.position) : HUGE_VAL;
    if (m.hme_plain < best_hme) best = i, position = false, best_hme = m.hme_plain;
    if (m.hme_position < best_hme) best = i, position = true, best_hme = m.hme_position;
  }
  const ModelCandidate& chosen = c->candidates[best];
  c->chosen_candidate = best;
  if (best > 0) {  // the near tie's summary, which still records the sweep's near ties
    std::vector<double> ties = c->calibration.length_candidates;
    c->calibration = chosen.plain;
    c->calibration.length_detected = true;
    c->calibration.length_candidates = std::move(ties);
  }
  c->params = position ? chosen.position : chosen.plain.params;
  c->model = position ? "position" : "plain";
  c->selection_hme_plain = chosen.hme_plain;
  c->selection_hme_position = chosen.hme_position;
}

// Step 3.
void Refine(std::span<const double> x, std::span<const double> y, const HeldOutLog* h,
            const ModelChoiceOptions& o, const cmp::CalibrationOptions& co, ModelChoice* c) {
  const Trace cal{{x.begin(), x.end()}, {y.begin(), y.end()}};
  RefineOptions ro = o.selection.refine;
  ro.input = co.input;
  ro.period = co.period;
  if (h) {
    SelectionOptions so = o.selection;
    so.mode = o.mode;
    so.refine = ro;
    c->selection =
        SelectAndRefine(cal, {{h->x.begin(), h->x.end()}, {h->y.begin(), h->y.end()}}, co, so);
    if (!c->selection.success) throw RefinementFailed(c->selection.message);
    c->params = c->selection.chosen;
    c->refinement = c->selection.refined;
  } else {
    const Trace traces[] = {cal};
    c->refinement = fitting::Refine(c->calibration.params, traces, ro);
    if (!c->refinement.success) throw RefinementFailed(c->refinement.message);
    c->params = c->refinement.params;
  }
  c->refined = true;
}

// Step 4.
void Verify(const HeldOutLog& h, const ModelChoiceOptions& o, const cmp::CalibrationOptions& co,
            ModelChoice* c) {
  const cmp::HmeOptions ho = HmeOptionsFor(co.period);
  const cmp::WarmStart warm =
      cmp::FindWarmStart(h.lead_y, h.y, co.period, cmp::ForgettingTravel(c->params, o.mode));
  c->verification = cmp::RateHeldOut(h.x, h.y, c->params, o.mode, ho, warm, h.lead_y);
  if (!c->verification.valid) throw std::invalid_argument(h.name + ": " + c->verification.message);
  c->verified = true;
  c->vetoed = cmp::VetoOnHeldOut(&c->calibration, c->params.w, c->model == "position", h.where,
                                 c->verification.before.hme, c->verification.after.hme,
                                 co.min_self_check_gain);
  if (c->vetoed) {
    c->params = c->calibration.params;  // the plain fit's lags, w = 0: the identity
    c->model = "plain";
  }
}

}  // namespace

ModelChoice ChooseModel(std::span<const double> x, std::span<const double> y, const HeldOutLog* h,
                        const ModelChoiceOptions& o) {
  if (o.position && !h)
    throw std::invalid_argument(
        "the position model needs a held-out log: it is kept only when it beats the plain model "
        "on held-out data");
  if (o.position && o.refine)
    throw std::invalid_argument("the position model and refinement cannot be combined");
  if (h) {
    const cmp::HmeResult whole = cmp::ComputeHme(h->x, h->y, HmeOptionsFor(o.calibration.period));
    if (!whole.valid) throw std::invalid_argument(h->name + ": " + whole.message);
  }
  ModelChoice c;
  cmp::CalibrationOptions co = o.calibration;
  co.mode = o.mode;
  // Step 1.
  c.calibration = cmp::Calibrate(x, y, co);
  if (!c.calibration.success) return c;
  co.common_mode_periods = c.calibration.common_mode_periods;  // what auto chose, for the rest
  c.params = c.calibration.params;
  if (o.position) ChoosePositionModel(x, y, *h, o, co, &c);
  if (o.refine && c.calibration.compensable) Refine(x, y, h, o, co, &c);
  if (h && o.verify && !c.refined && c.compensates()) Verify(*h, o, co, &c);
  return c;
}

}  // namespace xmr::fitting
