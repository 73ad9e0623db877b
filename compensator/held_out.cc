#include "xmrsim/compensator/held_out.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/whole_sweep_fit.h"

namespace xmr::compensator {

std::string WarmStart::Describe() const {
  std::ostringstream s;
  s.precision(6);
  if (travel <= 0)
    s << "rated from the start";
  else if (warm)
    s << "warm: the model ran from a neutral start"
      << (lead > 0 ? " over " + std::to_string(lead) + " samples of lead" : std::string())
      << " and was rated from sample " << first_rated << ", once the input had spanned " << travel
      << " (2 phi_max), where its start is forgotten";
  else
    s << "cold: the input never spans " << travel << " (2 phi_max), so the whole log is rated from "
      << (lead > 0 ? "the state its lead left" : "a neutral start");
  return s.str();
}

WarmStart FindWarmStart(std::span<const double> u, double period, double travel) {
  WarmStart w;
  w.travel = travel;
  if (!(travel > 0) || u.empty()) {
    w.warm = true;
    return w;
  }
  const std::vector<double> uu = Unwrap(u, period);
  double lo = uu[0], hi = uu[0];
  for (size_t k = 0; k < uu.size(); ++k) {
    lo = std::min(lo, uu[k]);
    hi = std::max(hi, uu[k]);
    if (hi - lo >= travel) {
      w.first_rated = k;
      w.warm = true;
      return w;
    }
  }
  return w;  // never spanned: cold, from sample 0
}

WarmStart FindWarmStart(std::span<const double> lead_u, std::span<const double> u, double period,
                        double travel) {
  if (lead_u.empty()) return FindWarmStart(u, period, travel);
  std::vector<double> all(lead_u.begin(), lead_u.end());
  all.insert(all.end(), u.begin(), u.end());
  WarmStart w = FindWarmStart(all, period, travel);
  w.first_rated = w.first_rated > lead_u.size() ? w.first_rated - lead_u.size() : 0;
  w.lead = lead_u.size();
  return w;
}

std::vector<double> CompensateAfterLead(const LaggingDomainParams& params, CompensationMode mode,
                                        std::span<const double> lead_y, std::span<const double> y) {
  std::vector<double> all(lead_y.begin(), lead_y.end());
  all.insert(all.end(), y.begin(), y.end());
  std::vector<double> out(all.size());
  CompensateLog(params, mode, all, out, {});
  out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(lead_y.size()));
  return out;
}

double ForgettingTravel(const LaggingDomainParams& params, CompensationMode mode) {
  const LaggingDomainParams run = mode == CompensationMode::kInverse ? InverseOf(params) : params;
  double m = 0;
  for (double p : run.phi) m = std::max(m, p);
  return 2 * m;
}

double ForgettingTravel(std::span<const LaggingDomainParams> models, CompensationMode mode) {
  double t = 0;
  for (const auto& p : models) t = std::max(t, ForgettingTravel(p, mode));
  return t;
}

HmeResult HmeFrom(std::span<const double> x, std::span<const double> y, size_t from,
                  const HmeOptions& hme) {
  from = std::min(from, x.size());
  return ComputeHme(x.subspan(from), y.subspan(from), hme);
}

HeldOutRating RateHeldOut(std::span<const double> x, std::span<const double> y,
                          const LaggingDomainParams& params, CompensationMode mode,
                          const HmeOptions& hme, const WarmStart& start,
                          std::span<const double> lead_y) {
  HeldOutRating r;
  r.start = start;
  const std::vector<double> yc = CompensateAfterLead(params, mode, lead_y, y);
  r.before = HmeFrom(x, y, start.first_rated, hme);
  r.after = HmeFrom(x, yc, start.first_rated, hme);
  if (!r.before.valid || !r.after.valid) {
    r.message = "the held-out log from sample " + std::to_string(start.first_rated) + ": " +
                (r.before.valid ? r.after.message : r.before.message);
    return r;
  }
  r.valid = true;
  r.message = "ok";
  r.gain = Gain(r.before.hme, r.after.hme);
  return r;
}

namespace {

// The common-mode error by position, from samples [from, n) of a log: in each of `bins` cells of
// the position (within the period, or over the range without one), the mean of the errors
// measured moving up and the mean of those moving down, averaged. NaN where a cell was not
// visited both ways.
struct CommonMode {
  double lo = 0, width = 1, period = 0;
  std::vector<double> h;
  double At(double x) const {
    const double v = period > 0 ? WrapPositive(x, period) : x;
    const long i = static_cast<long>(std::floor((v - lo) / width));
    return i >= 0 && i < static_cast<long>(h.size()) ? h[static_cast<size_t>(i)] : NAN;
  }
};

CommonMode CommonModeByPosition(std::span<const double> x, std::span<const double> e, size_t from,
                                double period, size_t bins) {
  CommonMode c;
  c.period = period;
  if (period > 0) {
    c.lo = 0;
    c.width = period / static_cast<double>(bins);
  } else {
    const auto [mn, mx] = std::minmax_element(x.begin(), x.end());
    c.lo = *mn;
    c.width = std::max(*mx - *mn, 1e-300) / static_cast<double>(bins) * (1 + 1e-12);
  }
  std::vector<double> su(bins, 0), sd(bins, 0);
  std::vector<size_t> nu(bins, 0), nd(bins, 0);
  for (size_t k = std::max<size_t>(from, 1); k < x.size(); ++k) {
    const double step = period > 0 ? WrapSymmetric(x[k] - x[k - 1], period) : x[k] - x[k - 1];
    if (step == 0) continue;
    const double v = period > 0 ? WrapPositive(x[k], period) : x[k];
    const long i = static_cast<long>(std::floor((v - c.lo) / c.width));
    if (i < 0 || i >= static_cast<long>(bins)) continue;
    (step > 0 ? su : sd)[static_cast<size_t>(i)] += e[k];
    (step > 0 ? nu : nd)[static_cast<size_t>(i)] += 1;
  }
  c.h.assign(bins, NAN);
  for (size_t i = 0; i < bins; ++i)
    if (nu[i] > 0 && nd[i] > 0) c.h[i] = 0.5 * (su[i] / nu[i] + sd[i] / nd[i]);
  return c;
}

// Cells of the common mode that the initial-state choice compares against.
constexpr size_t kCommonModeCells = 256;

}  // namespace

InitialStateChoice InferInitialState(const LaggingDomainParams& params, CompensationMode mode,
                                     std::span<const double> x, std::span<const double> y) {
  InitialStateChoice c;
  if (x.empty() || x.size() != y.size() || y.size() < 3) {
    c.reason =
        "neutral: no reference to tell the film's state at the start (the estimate starts "
        "at 0, no worse than uncompensated)";
    return c;
  }
  const WarmStart w = FindWarmStart(y, params.period, ForgettingTravel(params, mode));
  if (!w.warm || w.first_rated < 2 || w.first_rated + 2 >= y.size()) {
    c.reason = "neutral: the log does not span 2 phi_max, so its settled error is unknown";
    return c;
  }
  const double period = params.period;
  // Past the warm-up every start gives the same output, so the settled error (and its common
  // mode) comes from one full run; the other starts need only the warm-up itself.
  std::vector<double> yc(y.size());
  CompensateLog(params, mode, y, yc, {}, InitialState::kNeutral);
  std::vector<double> e(y.size());
  for (size_t k = 0; k < y.size(); ++k) e[k] = WrapSymmetric(yc[k] - x[k], period);
  const CommonMode h = CommonModeByPosition(x, e, w.first_rated, period, kCommonModeCells);
  const size_t m = w.first_rated;
  double best = HUGE_VAL;
  for (InitialState s : {InitialState::kNeutral, InitialState::kUp, InitialState::kDown}) {
    std::vector<double> wc(m);
    CompensateLog(params, mode, y.first(m), wc, {}, s);
    // Compensated and settled, the error is the common mode alone: the start that makes the
    // warm-up's error closest to it is the one consistent with what follows.
    double ss = 0;
    size_t n = 0;
    for (size_t k = 0; k < m; ++k) {
      const double hk = h.At(x[k]);
      if (std::isnan(hk)) continue;
      const double d = WrapSymmetric(wc[k] - x[k], period) - hk;
      ss += d * d;
      ++n;
    }
    if (n == 0) {
      c.state = InitialState::kNeutral;
      c.reason = "neutral: the warm-up visits no position the rest of the log covers both ways";
      return c;
    }
    ss /= static_cast<double>(n);
    if (ss < best * (1 - 1e-12)) {
      best = ss;
      c.state = s;
    }
  }
  std::ostringstream r;
  r.precision(4);
  r << ToString(c.state) << ": of neutral, up and down, its compensated error over the first "
    << w.first_rated << " samples (before the model forgets its start) lies closest to the "
    << "settled common-mode error at the same positions (rms " << std::sqrt(best) << ")";
  c.reason = r.str();
  return c;
}

FamilyFit FitFamilyOnLog(std::span<const double> x, std::span<const double> y, int num_domains,
                         double length, ModelInput input, double period, int common_mode_periods) {
  FamilyFit f;
  if (x.size() != y.size() || x.size() < 8 || num_domains < 1 || !(length > 0)) {
    f.message = "no model to take the family from";
    return f;
  }
  const std::vector<double> xu = Unwrap(x, period);
  std::vector<double> e(x.size()), u(x.size());
  for (size_t k = 0; k < x.size(); ++k) {
    e[k] = WrapSymmetric(y[k] - x[k], period);
    u[k] = input == ModelInput::kReference ? xu[k] : xu[k] + e[k];
  }
  WholeSweepFitOptions o;
  o.num_domains = num_domains;
  o.period = period;
  o.common_mode_periods = std::max(1, common_mode_periods);
  if (!(period > 0)) {
    const auto [lo, hi] = std::minmax_element(xu.begin(), xu.end());
    o.common_mode_span = 2.0 * (*hi - *lo);  // as the calibration's (compensator/calibration.cc)
  }
  double best = HUGE_VAL;
  for (double factor : {0.6, 0.8, 1.0, 1.25, 1.6}) {
    const double l = length * factor;
    if (period > 0 && l >= period) continue;
    const WholeSweepFit w = FitWholeSweepAtLength(xu, e, u, l, o);
    if (!w.ok || w.used == 0) continue;
    const double ms = w.sse / static_cast<double>(w.used);
    if (ms < best) {
      best = ms;
      f.length = l;
      f.params.phi.clear();
      for (int i = 1; i <= num_domains; ++i) f.params.phi.push_back(i * l / (2.0 * num_domains));
      f.params.w = w.w;
      f.params.period = period;
    }
  }
  if (!std::isfinite(best)) {
    f.message = "the family could not be fitted on the log";
    return f;
  }
  std::string why;
  if (!f.params.IsValid(&why)) {
    f.message = "the family's fit is unusable: " + why;
    return f;
  }
  f.ok = true;
  f.message = "ok";
  f.rms = std::sqrt(best);
  return f;
}

}  // namespace xmr::compensator
