#include "xmrsim/compensator/calibration.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/compensator/whole_sweep_fit.h"

namespace xmr::compensator {
namespace {

constexpr size_t kNpos = static_cast<size_t>(-1);

// Piecewise fit of the post-turn error for one L: N lines over [0, L) in travel s, a constant
// after L. Lines are fitted independently (the paper's segment-wise least squares).
struct PiecewiseFit {
  double sse = 0.0;
  size_t used = 0;
  std::vector<double> slope_s;  // d(diff)/ds per segment
  std::vector<double> level;    // fitted value at the segment centre
  std::vector<double> centre;   // segment centre [s]
  std::vector<size_t> count;
  size_t plateau_count = 0;
  double plateau_level = 0.0;
  double plateau_slope = 0.0;  // d(diff)/ds after L; ~0 when the sweep has saturated
  // Standard error of plateau_slope from the plateau's own scatter about its line (0 with
  // fewer than 3 plateau samples): what noise alone makes the slope.
  double plateau_slope_se = 0.0;
  double mse() const { return used > 0 ? sse / static_cast<double>(used) : HUGE_VAL; }
};

// pre_travel[k]: how far the pre-turn branch had travelled when it passed sample k's position.
// Samples where that is below L are left out: there the pre-turn branch had not settled, so
// subtracting it would add its transient instead of removing the common-mode error.
PiecewiseFit FitSegments(std::span<const double> s, std::span<const double> d,
                         std::span<const double> pre_travel, int n_dom, double length) {
  const size_t nseg = static_cast<size_t>(n_dom);
  PiecewiseFit f;
  f.slope_s.assign(nseg, 0.0);
  f.level.assign(nseg, 0.0);
  f.centre.resize(nseg);
  f.count.assign(nseg, 0);
  const double h = length / n_dom;
  for (size_t j = 0; j < nseg; ++j) f.centre[j] = (static_cast<double>(j) + 0.5) * h;
  // Centred sums per segment: n, sum x, sum y, sum xx, sum xy, sum yy with x = s - centre.
  std::vector<double> sx(nseg, 0), sy(nseg, 0), sxx(nseg, 0), sxy(nseg, 0), syy(nseg, 0);
  double pn = 0, px = 0, py = 0, pxx = 0, pxy = 0, pyy = 0;
  const double y0 = d.empty() ? 0.0 : d[0];
  for (size_t k = 0; k < s.size(); ++k) {
    if (!pre_travel.empty() && pre_travel[k] < length) continue;
    f.used += 1;
    const double dy = d[k] - y0;
    if (s[k] >= length) {
      const double x = s[k] - length;
      pn += 1;
      px += x;
      py += dy;
      pxx += x * x;
      pxy += x * dy;
      pyy += dy * dy;
      continue;
    }
    size_t j = s[k] <= 0.0 ? 0 : static_cast<size_t>(s[k] / h);
    if (j >= nseg) j = nseg - 1;
    const double x = s[k] - f.centre[j];
    f.count[j] += 1;
    sx[j] += x;
    sy[j] += dy;
    sxx[j] += x * x;
    sxy[j] += x * dy;
    syy[j] += dy * dy;
  }
  for (size_t j = 0; j < nseg; ++j) {
    const double n = static_cast<double>(f.count[j]);
    if (f.count[j] < 2) {
      f.sse = HUGE_VAL;
      continue;
    }
    const double vxx = sxx[j] - sx[j] * sx[j] / n;
    const double vxy = sxy[j] - sx[j] * sy[j] / n;
    const double vyy = syy[j] - sy[j] * sy[j] / n;
    const double b = vxx > 0.0 ? vxy / vxx : 0.0;
    f.slope_s[j] = b;
    f.level[j] = y0 + (sy[j] - b * sx[j]) / n;
    f.sse += std::max(0.0, vyy - b * vxy);
  }
  f.plateau_count = static_cast<size_t>(pn);
  if (pn > 0) {
    f.plateau_level = y0 + py / pn;
    f.sse += std::max(0.0, pyy - py * py / pn);
    const double vxx = pxx - px * px / pn;
    const double vxy = pxy - px * py / pn, vyy = pyy - py * py / pn;
    f.plateau_slope = vxx > 0 ? vxy / vxx : 0.0;
    if (vxx > 0 && pn > 2)
      f.plateau_slope_se = std::sqrt(std::max(0.0, vyy - f.plateau_slope * vxy) / (pn - 2) / vxx);
  }
  return f;
}

// Kink positions where neighbouring fitted lines meet give L a continuous estimate:
// kink_j = j L / N, least squares weighted by the slope change.
double LengthFromKinks(const PiecewiseFit& f, int n_dom) {
  double num = 0.0, den = 0.0;
  for (int j = 0; j < n_dom; ++j) {
    const double b0 = f.slope_s[j];
    const double a0 = f.level[j] - b0 * f.centre[j];
    double b1, a1;
    if (j + 1 < n_dom) {
      b1 = f.slope_s[j + 1];
      a1 = f.level[j + 1] - b1 * f.centre[j + 1];
    } else {
      b1 = 0.0;
      a1 = f.plateau_level;
    }
    const double db = b0 - b1;
    if (std::abs(db) < 1e-12) continue;
    const double kink = (a1 - a0) / db;
    const double idx = (j + 1.0) / n_dom;  // kink = idx * L
    const double wgt = db * db;
    num += wgt * idx * kink;
    den += wgt * idx * idx;
  }
  return den > 0.0 ? num / den : 0.0;
}

std::string Num(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

}  // namespace

bool CalibrationOptions::IsValid(std::string* why) const {
  std::string m;
  if (num_domains < 0)
    m = "domains N = " + std::to_string(num_domains) + "; expected N >= 1, or 0 (auto)";
  else if (num_domains > 4096)
    m = "domains N = " + std::to_string(num_domains) + "; expected N <= 4096";
  else if (!std::isfinite(length) || length < 0)
    m = "length L = " + Num(length) + "; expected L > 0, or 0 to detect it";
  else if (!std::isfinite(period) || period < 0)
    m = "period = " + Num(period) + "; expected >= 0";
  else if (filter_window < 0 || filter_window > 100000)
    m = "filter window = " + std::to_string(filter_window) + "; expected 0 to 100000 samples";
  else if (min_samples_per_segment < 3)
    m = "min samples per segment = " + std::to_string(min_samples_per_segment) + "; expected >= 3";
  else if (position_model && (modulation_order < 0 || modulation_order > 16))
    m = "modulation order = " + std::to_string(modulation_order) +
        "; expected 1 to 16, or 0 (auto)";
  else if (position_model && (modulation_cells < 2 || modulation_cells > 4096 ||
                              (modulation_cells & (modulation_cells - 1)) != 0))
    m = "modulation cells = " + std::to_string(modulation_cells) +
        "; expected a power of two, 2..4096";
  else if (position_model && method != CalibrationMethod::kWholeSweep)
    m = "the position model needs the whole-sweep method";
  else if (common_mode_periods < 0 || common_mode_periods > kMaxCommonModePeriods)
    m = "common-mode periods = " + std::to_string(common_mode_periods) + "; expected 0 (auto) to " +
        std::to_string(kMaxCommonModePeriods);
  else if (std::isnan(min_self_check_gain) || min_self_check_gain >= 1.0)
    m = "min self-check gain = " + Num(min_self_check_gain) + "; expected below 1";
  else if (period > 0 && length >= period / 1.0)
    m = "length L = " + Num(length) + " is not below the period " + Num(period);
  if (why) *why = m;
  return m.empty();
}

std::vector<double> HammingSmooth(std::span<const double> v, int window) {
  std::vector<double> out(v.begin(), v.end());
  if (window <= 1 || v.size() < 2) return out;
  const int m = window | 1;  // odd
  const int half = m / 2;
  std::vector<double> h(static_cast<size_t>(m));
  for (int k = 0; k < m; ++k) h[k] = 0.54 - 0.46 * std::cos(2.0 * std::numbers::pi * k / (m - 1));
  const long n = static_cast<long>(v.size());
  for (long i = 0; i < n; ++i) {
    double acc = 0.0, norm = 0.0;
    for (int k = 0; k < m; ++k) {
      const long j = i - half + k;
      if (j < 0 || j >= n) continue;
      acc += h[k] * v[j];
      norm += h[k];
    }
    out[i] = acc / norm;
  }
  return out;
}

const char* ToString(CalibrationMethod m) {
  return m == CalibrationMethod::kWholeSweep ? "whole_sweep" : "paper";
}

CalibrationMethod ParseCalibrationMethod(const std::string& s) {
  if (s == "whole_sweep" || s == "whole-sweep") return CalibrationMethod::kWholeSweep;
  if (s == "paper") return CalibrationMethod::kPaper;
  throw std::invalid_argument("method '" + s + "'; expected 'whole_sweep' or 'paper'");
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream o;
  o.precision(6);
  if (!success) {
    o << "calibration failed: " << message << "\n";
    return o.str();
  }
  o << "calibration: " << (direction < 0 ? "down-turn-up" : "up-turn-down")
    << " sweep, turn t1 = " << turn_index << ", saturation t2 = " << saturation_index
    << ", L = " << length << (length_detected ? " (detected)" : " (given)") << ", model input "
    << ToString(input) << ", method " << ToString(method) << ", fit rms " << fit_rms << "\n";
  for (int i = 0; i < params.num_domains(); ++i) {
    o << "  domain " << i + 1 << ": phi = " << params.phi[i] << ", w = " << params.w[i]
      << ", slope k = " << slopes[i] << " (" << segment_samples[i] << " samples)\n";
  }
  if (self_check.valid) {
    o << "  self-check on the sweep: HME " << self_check.hme_before << " -> "
      << self_check.hme_after << " (" << 100.0 * self_check.gain
      << "%), rated where the pre-turn branch has settled";
    if (self_check.whole_valid)
      o << "; the whole sweep from its first sample, as compensate + hme measure it: "
        << self_check.whole_hme_before << " -> " << self_check.whole_hme_after << " ("
        << 100.0 * self_check.whole_gain << "%, with the start transients)";
    o << "\n";
  }
  auto scan_text = [&](const char* what, const std::vector<OrderCandidate>& scan, int chosen) {
    o << "  " << what << " " << chosen << " chosen by the data (the smallest whose fit residual "
      << "lies within its scatter of the least; rms by order:";
    for (const auto& c : scan)
      if (c.fitted) o << " " << c.order << ": " << std::sqrt(c.mean_square);
    o << ")\n";
  };
  if (domains_auto) scan_text("N =", domains_scan, params.num_domains());
  if (!modulation_scan.empty())
    scan_text("position-model order", modulation_scan, modulation_order);
  if (!compensable) o << "  " << verdict << "\n";
  for (const auto& w : warnings) o << "  warning: " << w << "\n";
  return o.str();
}

namespace {

// The calibration's numbers, each with its reason.
// L search: a coarse grid between the shortest and longest admissible L, then golden-section
// refinement between the best grid point's neighbours.
constexpr int kLengthGridPoints = 240;
// The whole-sweep residual is smooth in L (every sample moves with it), so a coarser grid does.
constexpr int kWholeSweepGridPoints = 60;
// Each of its evaluations fits the whole sweep: L to 1e-6 of its range is finer than any sweep
// resolves (a micro-degree on a 360-degree period).
constexpr double kWholeSweepGoldenTolerance = 1e-6;
constexpr int kGoldenSectionIterations = 80;
constexpr double kGoldenSectionTolerance = 1e-12;  // of l_max

// The minimum of f over [lo, hi]: the best of `points` evenly spaced grid points, refined by a
// golden-section search in the bracket around it (to tol * hi, at most kGoldenSectionIterations
// steps); the grid point is kept when the refinement does not beat it.
struct GridMinimum {
  double x, f;    // the minimizer and its value
  double grid_f;  // the best grid value (HUGE_VAL: f was nowhere finite on the grid)
  std::vector<double> grid, value;  // every grid point and its value
};
template <class F>
GridMinimum MinimizeOnGrid(F&& f, double lo_x, double hi_x, int points, double tol) {
  std::vector<double> grid(points), value(points);
  size_t best = 0;
  for (int g = 0; g < points; ++g) {
    grid[g] = lo_x + (hi_x - lo_x) * g / (points - 1);
    value[g] = f(grid[g]);
    if (value[g] < value[best]) best = g;
  }
  double lo = grid[best > 0 ? best - 1 : 0];
  double hi = grid[best + 1 < static_cast<size_t>(points) ? best + 1 : best];
  const double gr = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = hi - gr * (hi - lo), d = lo + gr * (hi - lo);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < kGoldenSectionIterations && (hi - lo) > tol * hi_x; ++it) {
    if (fc <= fd) {
      hi = d, d = c, fd = fc;
      c = hi - gr * (hi - lo);
      fc = f(c);
    } else {
      lo = c, c = d, fc = fd;
      d = lo + gr * (hi - lo);
      fd = f(d);
    }
  }
  GridMinimum m{fc <= fd ? c : d, std::min({fc, fd, value[best]}), value[best], grid, value};
  if (value[best] < std::min(fc, fd)) m.x = grid[best];
  return m;
}
// At most this many near-tie L are offered to a held-out choice (CalibrationSummary), spread
// evenly over them.
constexpr size_t kLengthCandidates = 4;
// The shortest L gives each of the N segments this many median sampling steps.
constexpr double kSamplesPerSegmentAtShortestL = 3.0;
// The model needs L below the period (a lag range of a whole period means no hysteresis).
constexpr double kLongestLOfPeriod = 0.999;
// The kink estimate of L replaces the grid's when its fit is no worse than this (relative).
constexpr double kKinkFitTolerance = 1e-6;
// A segment line needs at least this many samples; "saturated" needs a plateau of at least
// kMinPlateauSamples; fewer than kFewPlateauSamples earns a warning.
constexpr size_t kMinSegmentSamples = 3;
constexpr size_t kMinPlateauSamples = 5;
constexpr size_t kFewPlateauSamples = 10;
// Saturated means flat: over a further L the plateau drifts less than this share of the loop,
// beyond what the plateau's own noise makes its slope (kPlateauNoiseSigmas standard errors).
constexpr double kMaxPlateauDrift = 0.1;
constexpr double kPlateauNoiseSigmas = 3.0;
// A sweep that turns back before 2 L: the shortest plateau that places L, as a share of L.
constexpr double kShortPlateauOfL = 0.25;

// The plateau drifts over `extent` by less than kMaxPlateauDrift of `drop` (the loop), allowing
// for the slope that the plateau's noise alone makes. Without that allowance a sweep whose
// hysteresis is at the noise floor failed as "too short to saturate" at some distances and not
// at others, by the draw of its noise, instead of reaching the verdict that it gains nothing.
bool PlateauFlat(const PiecewiseFit& f, double extent, double drop) {
  const double drift =
      std::max(0.0, std::abs(f.plateau_slope) - kPlateauNoiseSigmas * f.plateau_slope_se);
  return drift * extent <= kMaxPlateauDrift * drop + 1e-12;
}

bool Fail(CalibrationSummary& s, std::string m, size_t idx = kNpos) {
  s.success = false;
  s.message = std::move(m);
  s.failure_index = idx;
  return false;
}

// Step 1: the sweep's samples are usable (sizes, finite values, enough of them).
bool CheckSamples(std::span<const double> x, std::span<const double> y, CalibrationSummary& s) {
  const size_t n = x.size();
  if (y.size() != n)
    return Fail(s, "x has " + std::to_string(n) + " samples but y has " + std::to_string(y.size()));
  if (n < 4)
    return Fail(s, "the sweep has " + std::to_string(n) +
                       " samples; expected a sweep with a turn (>= 4 samples)");
  for (size_t k = 0; k < n; ++k) {
    if (!std::isfinite(x[k])) return Fail(s, "reference x is not finite (" + Num(x[k]) + ")", k);
    if (!std::isfinite(y[k])) return Fail(s, "output y is not finite (" + Num(y[k]) + ")", k);
  }
  return true;
}

// Step 2: the turn t1 and the sweep's direction; one way to the turn and back, nothing else.
bool FindTurn(const std::vector<double>& xu, double monotonic_tolerance, CalibrationSummary& s,
              double* tol_out) {
  const size_t n = xu.size();
  const auto [mn, mx] = std::minmax_element(xu.begin(), xu.end());
  const double span = *mx - *mn;
  if (!(span > 0.0))
    return Fail(s, "the reference does not move; expected a sweep one way, a turn and back");
  const double tol = monotonic_tolerance >= 0 ? monotonic_tolerance : 1e-9 * span;
  size_t k0 = 1;
  while (k0 < n && std::abs(xu[k0] - xu[0]) <= tol) ++k0;
  const int dir = xu[k0 < n ? k0 : n - 1] > xu[0] ? +1 : -1;
  s.direction = dir;
  const size_t t1 = static_cast<size_t>((dir < 0 ? mn : mx) - xu.begin());
  if (t1 + 2 >= n)
    return Fail(s, "no turning point: the reference moves monotonically " +
                       std::string(dir < 0 ? "down" : "up") +
                       " to the end; expected a sweep one way, a turn and back");
  for (size_t k = 1; k <= t1; ++k)
    if ((xu[k] - xu[k - 1]) * dir < -tol)
      return Fail(s,
                  "the sweep is not monotonic: the reference reverses before the turn at sample " +
                      std::to_string(t1) + "; expected one turn only",
                  k);
  for (size_t k = t1 + 1; k < n; ++k)
    if ((xu[k] - xu[k - 1]) * dir > tol)
      return Fail(
          s,
          "the sweep is not monotonic: the reference reverses again after the turn at sample " +
              std::to_string(t1) + "; expected one turn only",
          k);
  s.turn_index = t1;
  s.pre_turn_travel = std::abs(xu[t1] - xu[0]);
  *tol_out = tol;
  return true;
}

// The post-turn branch: travel s of the model input since the turn, the error d (less the
// common mode), how far the pre-turn branch had travelled at the same position, sample indices.
struct PostTurnBranch {
  std::vector<double> s, d, pre_travel;
  std::vector<size_t> index;
  double s_max = 0.0;
  std::string limit_note;  // why the branch stops early, for messages
};

// Step 3: the post-turn error, less the pre-turn branch's error at the same reference position
// (errors common to both directions: scale harmonics, pitch errors).
bool RemoveCommonMode(const std::vector<double>& xu, const std::vector<double>& e,
                      const std::vector<double>& u, double tol, const CalibrationOptions& opt,
                      CalibrationSummary& s, PostTurnBranch* b) {
  const size_t n = xu.size(), t1 = s.turn_index;
  const int dir = s.direction;
  std::vector<double> px, pe;  // pre branch, ascending in x
  for (size_t k = 0; k <= t1; ++k) {
    px.push_back(xu[k]);
    pe.push_back(e[k]);
  }
  if (dir < 0) {
    std::reverse(px.begin(), px.end());
    std::reverse(pe.begin(), pe.end());
  }
  size_t p = 0;
  for (size_t k = t1; k < n; ++k) {
    double d = e[k];
    if (opt.remove_common_mode) {
      const double xq = xu[k];
      if (xq < px.front() - tol || xq > px.back() + tol) break;  // beyond the pre branch
      // Post branch runs away from the turn: ascending x for a down-turn-up sweep.
      if (dir < 0) {
        while (p + 2 < px.size() && px[p + 1] < xq) ++p;
      } else {
        if (k == t1) p = px.size() >= 2 ? px.size() - 2 : 0;
        while (p > 0 && px[p] > xq) --p;
      }
      const double dx = px[p + 1] - px[p];
      const double t = dx > 0 ? std::clamp((xq - px[p]) / dx, 0.0, 1.0) : 0.0;
      d -= pe[p] + t * (pe[p + 1] - pe[p]);
    }
    b->index.push_back(k);
    b->d.push_back(d);
    b->pre_travel.push_back(opt.remove_common_mode ? std::abs(xu[k] - xu[0]) : HUGE_VAL);
  }
  if (b->d.size() < 3)
    return Fail(s,
                "the sweep is too short to saturate: after the turn only " +
                    std::to_string(b->d.size()) +
                    " samples lie within the range the pre-turn branch covered",
                t1);
  b->d = HammingSmooth(b->d, opt.filter_window);
  const double sdir = -dir, u_turn = u[t1];
  b->s.resize(b->index.size());
  for (size_t k = 0; k < b->index.size(); ++k) b->s[k] = (u[b->index[k]] - u_turn) * sdir;
  b->s_max = *std::max_element(b->s.begin(), b->s.end());
  s.post_turn_travel = b->s_max;
  b->limit_note = opt.remove_common_mode && b->index.back() + 1 < n
                      ? " (limited to where the pre-turn branch reaches)"
                      : "";
  return true;
}

// Step 4: L, when it is not given: the least mean squared residual of the piecewise fit over a
// grid, refined by golden sections, then placed finer by the kinks of the fitted lines.
bool DetectLength(const PostTurnBranch& b, int n_dom, double period, CalibrationSummary& s,
                  double* length, PiecewiseFit* fit) {
  auto mse = [&](double l) { return FitSegments(b.s, b.d, b.pre_travel, n_dom, l).mse(); };
  std::vector<double> steps;
  for (size_t k = 1; k < b.s.size(); ++k) {
    const double ds = std::abs(b.s[k] - b.s[k - 1]);
    if (ds > 0) steps.push_back(ds);
  }
  if (steps.empty()) return Fail(s, "the model input does not move after the turn", s.turn_index);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double step = steps[steps.size() / 2];
  const double l_min = kSamplesPerSegmentAtShortestL * n_dom * step;
  // Saturated means a plateau at least as long as L; and the model needs L below the period.
  const double l_max =
      period > 0 ? std::min(b.s_max / 2.0, kLongestLOfPeriod * period) : b.s_max / 2.0;
  if (!(l_max > l_min))
    return Fail(s,
                "N = " + std::to_string(n_dom) + " is too large for this sweep: " +
                    std::to_string(n_dom) + " segments of " + Num(kSamplesPerSegmentAtShortestL) +
                    " samples and a plateau as long need a travel above " + Num(2.0 * l_min) +
                    " after the turn (and L below " + Num(kLongestLOfPeriod) +
                    " of the period), the model input travels " + Num(b.s_max) + b.limit_note,
                b.index.back());
  const GridMinimum m =
      MinimizeOnGrid(mse, l_min, l_max, kLengthGridPoints, kGoldenSectionTolerance);
  double l = m.x;
  const double best_sse = m.f;
  *fit = FitSegments(b.s, b.d, b.pre_travel, n_dom, l);
  // The SSE is flat between sample positions; the kinks of the fitted lines place L finer.
  const double l_kink = LengthFromKinks(*fit, n_dom);
  if (l_kink > l_min && l_kink < l_max) {
    PiecewiseFit fk = FitSegments(b.s, b.d, b.pre_travel, n_dom, l_kink);
    if (fk.mse() <= best_sse * (1.0 + kKinkFitTolerance) + 1e-300) {
      l = l_kink;
      *fit = fk;
    }
  }
  if (fit->plateau_count < kMinPlateauSamples)
    return Fail(s,
                "the sweep is too short to saturate: no plateau after the detected L = " + Num(l) +
                    " (post-turn travel " + Num(b.s_max) + b.limit_note + ")",
                b.index.back());
  *length = l;
  return true;
}

// Saturated at L: a plateau of at least kMinPlateauSamples after L that drifts less than
// kMaxPlateauDrift of the loop over the whole plateau the sweep shows (and at least over a
// further L, the test of CheckPlateau). Over the whole plateau, because a short L would
// otherwise pass on a sweep that is still changing.
bool Saturates(const PostTurnBranch& b, int n_dom, double length) {
  const PiecewiseFit f = FitSegments(b.s, b.d, b.pre_travel, n_dom, length);
  if (f.plateau_count < kMinPlateauSamples) return false;
  const double drop = std::abs(f.plateau_level - b.d.front());
  const double extent = std::max(length, b.s_max - length);
  return PlateauFlat(f, extent, drop);
}

// The samples after the turn in each of the N segments of L/N of the model input's travel (the
// rest are saturated: the first of them at *saturation_index, or n - 1 if none).
std::vector<size_t> SegmentSamples(const std::vector<double>& u, size_t t1, int n_dom,
                                   double length, size_t* saturation_index) {
  std::vector<size_t> count(n_dom, 0);
  const size_t n = u.size();
  if (saturation_index) *saturation_index = n - 1;
  bool saturated = false;
  for (size_t k = t1; k < n; ++k) {
    const double travel = std::abs(u[k] - u[t1]);
    if (travel >= length) {
      if (!saturated && saturation_index) *saturation_index = k;
      saturated = true;
      continue;
    }
    count[std::min<size_t>(n_dom - 1, static_cast<size_t>(travel / (length / n_dom)))] += 1;
  }
  return count;
}

bool SegmentsFilled(const std::vector<size_t>& count) {
  for (size_t c : count)
    if (c < kMinSegmentSamples) return false;
  return true;
}

// Step 3-6 of the whole-sweep method: L by the least residual of the whole-sweep fit over a grid
// and golden sections (or L as given), then lags, weights and the summary.
bool FitWholeSweepModel(const std::vector<double>& xu, const std::vector<double>& e,
                        const std::vector<double>& u, const PostTurnBranch& branch,
                        const CalibrationOptions& opt, CalibrationSummary& s) {
  const size_t n = xu.size(), t1 = s.turn_index;
  const int n_dom = opt.num_domains;
  WholeSweepFitOptions fo;
  fo.num_domains = n_dom;
  fo.period = opt.remove_common_mode ? opt.period : 0.0;
  fo.common_mode_periods = opt.common_mode_periods;
  if (opt.remove_common_mode && !(opt.period > 0)) {
    // No period (a magnet's current, a piezo's voltage): the common mode is the log's own
    // single-valued curve (an anhysteretic or saturation curve), a spline over twice the sweep's
    // span, so that its wrap-around leaves the visited range free.
    const auto [lo, hi] = std::minmax_element(xu.begin(), xu.end());
    fo.common_mode_span = 2.0 * (*hi - *lo);
  }
  // Travel of the model input after the turn, and its median step.
  double s_max = 0;
  std::vector<double> steps;
  for (size_t k = t1 + 1; k < n; ++k) {
    s_max = std::max(s_max, std::abs(u[k] - u[t1]));
    const double ds = std::abs(u[k] - u[k - 1]);
    if (ds > 0) steps.push_back(ds);
  }
  s.post_turn_travel = s_max;
  if (steps.empty()) return Fail(s, "the model input does not move after the turn", t1);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double step = steps[steps.size() / 2];
  auto fit_at = [&](double l) { return FitWholeSweepAtLength(xu, e, u, l, fo); };
  double length = opt.length;
  WholeSweepFit fit;
  if (length > 0) {
    if (s_max < length * (1.0 - 1e-9))
      return Fail(s,
                  "the sweep is too short to saturate: after the turn the model input travels " +
                      Num(s_max) + ", less than L = " + Num(length),
                  n - 1);
    fit = fit_at(length);
  } else {
    s.length_detected = true;
    const double l_min = kSamplesPerSegmentAtShortestL * n_dom * step;
    const double l_cap = opt.period > 0 ? kLongestLOfPeriod * opt.period : HUGE_VAL;
    const double l_max = std::min(s_max / 2.0, l_cap);
    // A sweep that turns back sooner still shows L up to its whole post-turn travel.
    const double l_short = std::min(s_max * (1.0 - 1e-9), l_cap);
    if (!(l_short > l_min))
      return Fail(s,
                  "N = " + std::to_string(n_dom) +
                      " is too large for this sweep: " + std::to_string(n_dom) + " segments of " +
                      Num(kSamplesPerSegmentAtShortestL) + " samples need a travel above " +
                      Num(l_min) + " after the turn (and L below " + Num(kLongestLOfPeriod) +
                      " of the period), the model input travels " + Num(s_max),
                  n - 1);
    // An L after which the post-turn error is not flat does not saturate the sweep: such L are
    // not candidates (a long L can lower the residual by following the ripple of a hysteresis
    // width that varies over the period). Nor is an L with a segment too short for a line: the
    // median step gives l_min three samples per segment, but the sweep's steps vary.
    auto sse = [&](double l) {
      if (!Saturates(branch, n_dom, l)) return HUGE_VAL;
      if (!SegmentsFilled(SegmentSamples(u, t1, n_dom, l, nullptr))) return HUGE_VAL;
      const WholeSweepFit f = fit_at(l);
      return f.ok && f.used > 0 ? f.sse / static_cast<double>(f.used) : HUGE_VAL;
    };
    // A sweep that turns back before 2 L: an L whose plateau is shorter than itself.
    auto sse_short = [&](double l) {
      const PiecewiseFit f = FitSegments(branch.s, branch.d, branch.pre_travel, n_dom, l);
      if (f.plateau_count < kMinPlateauSamples || s_max - l < kShortPlateauOfL * l) return HUGE_VAL;
      const double drop = std::abs(f.plateau_level - branch.d.front());
      if (!PlateauFlat(f, l, drop)) return HUGE_VAL;
      if (!SegmentsFilled(SegmentSamples(u, t1, n_dom, l, nullptr))) return HUGE_VAL;
      const WholeSweepFit wf = fit_at(l);
      return wf.ok && wf.used > 0 ? wf.sse / static_cast<double>(wf.used) : HUGE_VAL;
    };
    GridMinimum m{};
    m.grid_f = HUGE_VAL;
    if (l_max > l_min)
      m = MinimizeOnGrid(sse, l_min, l_max, kWholeSweepGridPoints, kWholeSweepGoldenTolerance);
    if (!(m.grid_f < HUGE_VAL)) {
      // No L with a plateau as long as itself: the sweep turns back before the error has been
      // seen flat for a further L. What the plateau allows, in order:
      //   1. an L after which the sweep shows a plateau of at least kShortPlateauOfL L (and
      //      kMinPlateauSamples) as flat as a saturated one: its slope would drift less than
      //      kMaxPlateauDrift of the loop over a further L;
      //   2. no plateau at all: L is the post-turn travel itself, where the model assumes the
      //      loop saturates. Loops within the sweep's amplitude are what it was fitted on; a
      //      larger motion is compensated as if the loop saturated there (a warning says so).
      const double lo = std::max(l_min, l_max);
      GridMinimum ms{};
      ms.grid_f = HUGE_VAL;
      if (l_short > lo)
        ms = MinimizeOnGrid(sse_short, lo, l_short, kWholeSweepGridPoints,
                            kWholeSweepGoldenTolerance);
      if (ms.grid_f < HUGE_VAL) {
        length = ms.x;
        s.length_basis = LengthBasis::kShortPlateau;
        s.warnings.push_back("the sweep turns back " + Num(s_max) +
                             " after the turn, less than 2L = " + Num(2.0 * length) +
                             ": L is placed by a plateau shorter than itself");
      } else if (s_max * (1.0 - 1e-9) < l_cap &&  // turned back, not stopped by the period
                 SegmentsFilled(SegmentSamples(u, t1, n_dom, l_short, nullptr)) &&
                 fit_at(l_short).ok) {
        length = l_short;
        s.length_basis = LengthBasis::kTurnBack;
        s.warnings.push_back(
            "the error is still changing where the sweep turns back (post-turn travel " +
            Num(s_max) + branch.limit_note +
            "): L is set to that travel, where the model assumes the loop saturates; motion "
            "of a larger amplitude is compensated as if it saturated there");
      } else if (!(s_max * (1.0 - 1e-9) < l_cap)) {
        return Fail(s,
                    "the sweep does not saturate: for no L up to " + Num(l_short) +
                        " is the error flat after L (post-turn travel " + Num(branch.s_max) +
                        branch.limit_note + ", beyond the period's L limit)",
                    n - 1);
      } else {
        return Fail(s,
                    "the sweep is too short to estimate L: after the turn the model input "
                    "travels " +
                        Num(s_max) + branch.limit_note + ", too little for " +
                        std::to_string(n_dom) + " segments of " +
                        std::to_string(kMinSegmentSamples) +
                        " samples each; expected a longer or denser return leg",
                    n - 1);
      }
      fit = fit_at(length);
    } else {
      length = m.x;
      // The least residual at the top of the range, where a plateau as long as L ends it: the
      // sweep may turn back before 2 L. A longer L on a shorter plateau (as above) that fits
      // better is taken instead.
      const double spacing = (l_max - l_min) / (kWholeSweepGridPoints - 1);
      if (l_short > l_max && length > l_max - 1.5 * spacing) {
        const GridMinimum ms = MinimizeOnGrid(sse_short, l_max, l_short, kWholeSweepGridPoints,
                                              kWholeSweepGoldenTolerance);
        if (ms.grid_f < HUGE_VAL && ms.f < m.f) {
          length = ms.x;
          s.length_basis = LengthBasis::kShortPlateau;
          s.warnings.push_back("the sweep turns back " + Num(s_max) +
                               " after the turn, less than 2L = " + Num(2.0 * length) +
                               ": L is placed by a plateau shorter than itself");
        }
      }
      fit = fit_at(length);
      // The near ties: grid L whose residual lies within the mean square's own scatter,
      // sqrt(2 / n) of it, of the best, away from the chosen L. The residual cannot tell them
      // apart (on a chip-frame strip film it stays within 0.7% over L = 120-260 deg, while the
      // validation gain is 79-82% below 180 and 70% above 220), so a held-out log may choose.
      if (fit.ok && fit.used > 0) {
        const double bound = m.f * (1.0 + std::sqrt(2.0 / static_cast<double>(fit.used)));
        const double spacing = (l_max - l_min) / (kWholeSweepGridPoints - 1);
        std::vector<double> near;
        // The grid's ends are where the admissible range cuts the search off (the longest L
        // spans nearly the whole period, where issue 13 found the weights to be differences of
        // noisy slopes), not fits of their own: not offered.
        for (size_t g = 1; g + 1 < m.grid.size(); ++g)
          if (m.value[g] <= bound && std::abs(m.grid[g] - length) > 1.5 * spacing)
            near.push_back(m.grid[g]);
        const size_t k = std::min(near.size(), kLengthCandidates);
        for (size_t i = 0; i < k; ++i)
          s.length_candidates.push_back(
              near[k == 1 ? near.size() / 2 : i * (near.size() - 1) / (k - 1)]);
      }
    }
  }
  if (!fit.ok)
    return Fail(s, "the whole-sweep fit failed at L = " + Num(length) +
                       ": too few samples beyond the first L of travel");
  s.length = length;
  s.params.period = opt.period;
  s.params.phi.resize(n_dom);
  s.params.w = fit.w;
  for (int i = 0; i < n_dom; ++i) s.params.phi[i] = (i + 1) * length / (2.0 * n_dom);
  // Slopes of the post-turn error the weights imply (the paper's k_j), and the samples of each
  // segment of the post-turn travel.
  s.slopes.assign(n_dom, 0.0);
  for (int j = n_dom; j-- > 0;) s.slopes[j] = (j + 1 < n_dom ? s.slopes[j + 1] : 0.0) - fit.w[j];
  s.segment_samples = SegmentSamples(u, t1, n_dom, length, &s.saturation_index);
  for (int j = 0; j < n_dom; ++j)
    if (s.segment_samples[j] < kMinSegmentSamples)
      return Fail(s, "N = " + std::to_string(n_dom) + " is too large for this sweep: segment " +
                         std::to_string(j + 1) + " of L/N = " + Num(length / n_dom) + " has " +
                         std::to_string(s.segment_samples[j]) +
                         " samples (expected >= " + std::to_string(kMinSegmentSamples) +
                         "); use fewer domains or a denser sweep");
  s.fit_rms = std::sqrt(fit.sse / static_cast<double>(std::max<size_t>(1, fit.used)));
  s.fit_samples = fit.used;
  if (s.pre_turn_travel < 2.0 * length)
    s.warnings.push_back("the sweep travels " + Num(s.pre_turn_travel) +
                         " before the turn, less than 2L = " + Num(2.0 * length) +
                         ": little of it is fitted");
  if (!(s.params.total_weight() < 1.0))
    s.warnings.push_back("total weight " + Num(s.params.total_weight()) +
                         " >= 1: the exact inverse does not exist");
  return true;
}

// The position model on the plain whole-sweep fit: g(u) fitted with h, c0 folded into the
// weights, g / c0 tabulated at the cell centres.
bool FitPositionModel(const std::vector<double>& xu, const std::vector<double>& e,
                      const std::vector<double>& u, const CalibrationOptions& opt,
                      CalibrationSummary& s) {
  if (!(opt.period > 0)) return Fail(s, "the position model needs a period");
  if (opt.mode.value_or(DefaultMode(opt.input)) != CompensationMode::kFeedOutput)
    return Fail(s, "the position model runs in feed_output mode only (it has no exact inverse)");
  WholeSweepFitOptions fo;
  fo.num_domains = opt.num_domains;
  fo.period = opt.period;
  fo.common_mode_periods = opt.common_mode_periods;
  const ModulationFit mf =
      FitModulationAtLength(xu, e, u, s.length, s.params.w, opt.modulation_order, fo);
  if (!mf.ok || !(mf.coefficients[0] > 0))
    return Fail(s, "the position model could not be fitted (c0 = " +
                       Num(mf.ok ? mf.coefficients[0] : NAN) + "; expected > 0)");
  const double c0 = mf.coefficients[0];
  for (double& w : s.params.w) w *= c0;
  s.modulation_coefficients.assign(mf.coefficients.begin() + 1, mf.coefficients.end());
  for (double& c : s.modulation_coefficients) c /= c0;
  const size_t m = static_cast<size_t>(opt.modulation_cells);
  s.params.modulation.resize(m);
  for (size_t j = 0; j < m; ++j) {
    const double th = 2.0 * std::numbers::pi * (static_cast<double>(j) + 0.5) / m;
    double g = 1.0;
    for (int k = 1; k <= opt.modulation_order; ++k)
      g += s.modulation_coefficients[2 * k - 2] * std::cos(k * th) +
           s.modulation_coefficients[2 * k - 1] * std::sin(k * th);
    s.params.modulation[j] = std::clamp(g, 0.0, 16.0);
  }
  s.fit_rms = std::sqrt(mf.sse / static_cast<double>(std::max<size_t>(1, mf.used)));
  s.fit_samples = mf.used;
  s.modulation_order = opt.modulation_order;
  return true;
}

// Step 5: the error has stopped changing after L (the sweep saturated).
bool CheckPlateau(const PostTurnBranch& b, const PiecewiseFit& fit, double length,
                  CalibrationSummary& s) {
  const double drop = std::abs(fit.plateau_level - b.d.front());
  if (fit.plateau_count >= kMinPlateauSamples && !PlateauFlat(fit, length, drop))
    return Fail(s,
                "the sweep is too short to saturate: after the turn the error is still changing "
                "at L = " +
                    Num(length) + " (post-turn travel " + Num(b.s_max) + b.limit_note +
                    "); expected a flat plateau",
                b.index.back());
  return true;
}

// Step 6: lags and weights from the segment slopes: phi_i = i L / (2N), w_N = -k_N,
// w_j = k_{j+1} - k_j.
bool FitWeights(const PostTurnBranch& b, const PiecewiseFit& fit, int n_dom, double length,
                double period, CalibrationSummary& s) {
  for (int j = 0; j < n_dom; ++j)
    if (fit.count[j] < kMinSegmentSamples)
      return Fail(s, "N = " + std::to_string(n_dom) + " is too large for this sweep: segment " +
                         std::to_string(j + 1) + " of L/N = " + Num(length / n_dom) + " has " +
                         std::to_string(fit.count[j]) +
                         " samples (expected >= " + std::to_string(kMinSegmentSamples) +
                         "); use fewer domains or a denser sweep");
  const double sdir = -s.direction;
  s.length = length;
  s.segment_samples = fit.count;
  s.slopes.resize(n_dom);
  for (int j = 0; j < n_dom; ++j) s.slopes[j] = sdir * fit.slope_s[j];
  s.params.period = period;
  s.params.phi.resize(n_dom);
  s.params.w.resize(n_dom);
  for (int i = 0; i < n_dom; ++i) {
    s.params.phi[i] = (i + 1) * length / (2.0 * n_dom);
    s.params.w[i] = i + 1 < n_dom ? s.slopes[i + 1] - s.slopes[i] : -s.slopes[i];
  }
  s.fit_rms = std::sqrt(fit.sse / static_cast<double>(std::max<size_t>(1, fit.used)));
  s.fit_samples = fit.used;
  s.saturation_index = b.index.back();
  for (size_t k = 0; k < b.s.size(); ++k)
    if (b.s[k] >= length) {
      s.saturation_index = b.index[k];
      break;
    }
  return true;
}

// Positions the self-check needs in both directions to judge.
constexpr size_t kMinSelfCheckPositions = 10;

// Step 7: the findings a user must see, not silent garbage.
void CollectWarnings(const PiecewiseFit& fit, int n_dom, const CalibrationOptions& opt,
                     CalibrationSummary& s) {
  for (int j = 0; j < n_dom; ++j)
    if (fit.count[j] < static_cast<size_t>(opt.min_samples_per_segment))
      s.warnings.push_back("segment " + std::to_string(j + 1) + " has only " +
                           std::to_string(fit.count[j]) +
                           " samples; its slope is poorly determined");
  std::string neg;
  for (int i = 0; i < n_dom; ++i)
    if (s.params.w[i] < 0) neg += (neg.empty() ? "" : ", ") + std::to_string(i + 1);
  if (!neg.empty())
    s.warnings.push_back(
        "negative weights at domains " + neg +
        " (noise, or a sweep that does not follow the model); consider fewer domains or a filter");
  if (s.pre_turn_travel < 2.0 * s.length)
    s.warnings.push_back("the sweep travels " + Num(s.pre_turn_travel) +
                         " before the turn, less than 2L = " + Num(2.0 * s.length) +
                         ": the pre-turn branch may not have settled");
  if (fit.plateau_count < kFewPlateauSamples)
    s.warnings.push_back("only " + std::to_string(fit.plateau_count) +
                         " samples after saturation: the sweep barely settles after the turn");
  if (!(s.params.total_weight() < 1.0))
    s.warnings.push_back("total weight " + Num(s.params.total_weight()) +
                         " >= 1: the exact inverse does not exist");
}

}  // namespace

namespace {

// Step 8: do no harm. The model compensates its own sweep; below the threshold it is refused.
void GuardAgainstHarm(std::span<const double> x, std::span<const double> y,
                      const CalibrationOptions& opt, CalibrationSummary& s) {
  if (!opt.rate_model) return;  // a raw fit, compared by its residual alone
  bool any_weight = false;
  for (double w : s.params.w) any_weight = any_weight || w != 0.0;
  if (!any_weight && s.params.modulation.empty()) {
    // The identity is what would be handed out anyway; the verdict must say so.
    s.no_lag_found = true;
    RefuseModel(&s, s.params.w,
                "not compensable: the fit found no hysteresis that the model represents (every "
                "weight is 0: the error does not lag the input as play operators do, or never "
                "settles within the sweep); the identity model (w = 0) is handed out");
    return;
  }
  const CompensationMode mode = opt.mode.value_or(DefaultMode(opt.input));
  const double settle = opt.period > 0 ? opt.period : 2.0 * s.length;
  try {
    s.self_check = RateOnSweep(x, y, s.params, mode, opt.period, settle);
  } catch (const std::invalid_argument& e) {  // the model cannot run in this mode
    RefuseModel(&s, s.params.w,
                std::string("not compensable: the model cannot compensate in mode ") +
                    ToString(mode) + " (" + e.what() +
                    "); the identity model (w = 0) is handed out");
    return;
  }
  if (!s.self_check.valid) {
    s.warnings.push_back("self-check skipped: " + s.self_check.message);
    return;
  }
  if (s.self_check.gain >= opt.min_self_check_gain) return;
  std::ostringstream v;
  v.precision(3);
  v << "not compensable: on its own sweep the model changes HME from " << s.self_check.hme_before
    << " to " << s.self_check.hme_after << " (gain " << 100.0 * s.self_check.gain << "%, below the "
    << 100.0 * opt.min_self_check_gain
    << "% required); the identity model (w = 0) is handed out instead";
  RefuseModel(&s, s.params.w, v.str());
}

}  // namespace

const char* ToString(LengthBasis b) {
  switch (b) {
    case LengthBasis::kPlateau:
      return "plateau";
    case LengthBasis::kShortPlateau:
      return "short_plateau";
    case LengthBasis::kTurnBack:
      return "turn_back";
  }
  return "?";
}

void RefuseModel(CalibrationSummary* s, std::vector<double> refused_w, std::string verdict) {
  s->compensable = false;
  s->verdict = std::move(verdict);
  s->fitted_w = std::move(refused_w);
  std::fill(s->params.w.begin(), s->params.w.end(), 0.0);
}

bool VetoOnHeldOut(CalibrationSummary* s, const std::vector<double>& chosen_w, bool position,
                   const std::string& where, double hme_before, double hme_after,
                   double min_gain_without_self_check) {
  const double gain = Gain(hme_before, hme_after);
  // The held-out log stands in for a self-check that could not rate the model: the same bar.
  const bool stand_in = !s->self_check.valid;
  const double bar = stand_in ? min_gain_without_self_check : 0.0;
  if (!(hme_after > hme_before) && !(stand_in && gain < bar)) return false;
  std::ostringstream v;
  v.precision(3);
  v << "not compensable: on " << where << " the " << (position ? "position" : "plain")
    << " model changes HME from " << hme_before << " to " << hme_after << " (gain " << 100.0 * gain
    << "%)";
  if (stand_in)
    v << "; its sweep was too short to rate it, so the held-out log must show the " << 100.0 * bar
      << "% a self-check requires";
  else
    v << " although its own sweep gained " << 100.0 * s->self_check.gain << "%";
  v << "; the identity model (w = 0) is handed out instead";
  RefuseModel(s, chosen_w, v.str());
  return true;
}

namespace {

// The order chosen by the data: among the orders whose fit succeeded, the smallest whose mean
// squared residual lies within its own statistical scatter, sqrt(2 / n), of the least (n: the
// samples fitted). More order than that fits the sweep's noise, not its hysteresis.
int SmallestWithinScatter(const std::vector<OrderCandidate>& scan) {
  double best = HUGE_VAL;
  size_t n = 1;
  for (const auto& c : scan)
    if (c.fitted && c.mean_square < best) best = c.mean_square, n = std::max<size_t>(1, c.samples);
  const double limit = best * (1.0 + std::sqrt(2.0 / static_cast<double>(n)));
  for (const auto& c : scan)
    if (c.fitted && c.mean_square <= limit) return c.order;
  return 0;
}

// N = 0 (auto): L and the common mode from a first calibration at kAutoFirstDomains; then every
// N from 1 to kMaxAutoDomains fitted at that L (each fit is linear there: cheap); the order by
// SmallestWithinScatter; last, the calibration at that N as asked (L detected again unless given).
CalibrationSummary CalibrateAutoDomains(std::span<const double> x, std::span<const double> y,
                                        const CalibrationOptions& opt) {
  CalibrationOptions o = opt;
  o.num_domains = kAutoFirstDomains;
  CalibrationSummary first = Calibrate(x, y, o);
  if (!first.success) return first;
  CalibrationOptions f = o;
  f.length = first.length;
  f.common_mode_periods = first.common_mode_periods;
  f.min_self_check_gain = -HUGE_VAL;  // a raw fit: only its residual is compared
  f.rate_model = false;
  std::vector<OrderCandidate> scan;
  for (int n = 1; n <= kMaxAutoDomains; ++n) {
    f.num_domains = n;
    const CalibrationSummary c =
        n == kAutoFirstDomains && opt.length <= 0 ? first : Calibrate(x, y, f);
    scan.push_back({n, c.success, c.fit_rms * c.fit_rms, c.fit_samples});
  }
  const int chosen = SmallestWithinScatter(scan);
  CalibrationSummary s = first;
  if (chosen != kAutoFirstDomains && chosen > 0) {
    o.num_domains = chosen;
    CalibrationSummary c = Calibrate(x, y, o);
    if (c.success) s = std::move(c);
  }
  s.domains_scan = std::move(scan);
  s.domains_auto = true;
  return s;
}

// modulation_order = 0 (auto) for the position model: every order from 1 to
// kMaxAutoModulationOrder at the plain fit's L, the smallest within the scatter of the best.
CalibrationSummary CalibrateAutoModulation(std::span<const double> x, std::span<const double> y,
                                           const CalibrationOptions& opt) {
  CalibrationOptions o = opt;
  o.modulation_order = 1;
  CalibrationSummary first = Calibrate(x, y, o);
  if (!first.success) return first;
  o.length = first.length;
  o.common_mode_periods = first.common_mode_periods;
  std::vector<OrderCandidate> scan;
  std::vector<CalibrationSummary> fits;
  for (int k = 1; k <= kMaxAutoModulationOrder; ++k) {
    o.modulation_order = k;
    fits.push_back(k == 1 ? first : Calibrate(x, y, o));
    scan.push_back({k, fits.back().success, fits.back().fit_rms * fits.back().fit_rms,
                    fits.back().fit_samples});
  }
  const int chosen = SmallestWithinScatter(scan);
  CalibrationSummary s = chosen > 0 ? fits[static_cast<size_t>(chosen - 1)] : first;
  s.length_detected = first.length_detected;
  s.length_candidates = first.length_candidates;
  s.modulation_scan = std::move(scan);
  s.modulation_order = chosen > 0 ? chosen : 1;
  return s;
}

// A loop whose up branch lies above its down branch (the output leads the input, as some
// actuators' and magnets' loops do) has no lagging fit: every weight comes out 0. Its mirror
// image, the log with its error negated (y' = x - e), lags; its fit, with the weights negated
// (w <= 0), is the leading loop's model, rated on the original sweep by the same guard.
CalibrationSummary TryLeadingLoop(std::span<const double> x, std::span<const double> y,
                                  const CalibrationOptions& opt, CalibrationSummary lagging) {
  if (!lagging.success || lagging.compensable || !lagging.no_lag_found || opt.position_model)
    return lagging;
  std::vector<double> mirrored(y.size());
  for (size_t k = 0; k < y.size(); ++k)
    mirrored[k] = WrapPositive(x[k] - WrapSymmetric(y[k] - x[k], opt.period), opt.period);
  CalibrationSummary m = Calibrate(x, mirrored, opt);
  if (!m.success || !m.compensable) return lagging;
  for (double& w : m.params.w) w = -w;
  m.leading = true;
  m.self_check = SelfCheck{};
  m.warnings.push_back(
      "the error leads the input (the up branch above the down branch): fitted as a leading "
      "loop, with weights <= 0");
  std::string why;
  if (!m.params.IsValid(&why)) return lagging;
  GuardAgainstHarm(x, y, opt, m);
  return m.compensable ? m : lagging;
}

}  // namespace

CalibrationSummary Calibrate(std::span<const double> x, std::span<const double> y,
                             const CalibrationOptions& opt) {
  if (opt.allow_leading && opt.IsValid(nullptr)) {
    CalibrationOptions o = opt;
    o.allow_leading = false;
    return TryLeadingLoop(x, y, o, Calibrate(x, y, o));
  }
  if (opt.num_domains == 0 && opt.IsValid(nullptr)) return CalibrateAutoDomains(x, y, opt);
  if (opt.position_model && opt.modulation_order == 0 && opt.IsValid(nullptr))
    return CalibrateAutoModulation(x, y, opt);
  if (opt.common_mode_periods == 0 && opt.IsValid(nullptr)) {
    // Auto: one period; two when they cut the fit residual by over a tenth (an AMR bridge's
    // error repeats every pole pair); the whole sweep's span when that cuts it by over a tenth
    // again (a scale's pitch errors differ from pole to pole and repeat nowhere).
    CalibrationOptions o = opt;
    o.common_mode_periods = std::clamp(opt.auto_common_mode_first, 1, kMaxCommonModePeriods);
    CalibrationSummary best = Calibrate(x, y, o);
    if (!best.success || opt.method != CalibrationMethod::kWholeSweep || !(opt.period > 0))
      return best;
    const std::vector<double> xu = Unwrap(x, opt.period);
    const auto [lo, hi] = std::minmax_element(xu.begin(), xu.end());
    const int span = static_cast<int>(
        std::min<double>(kMaxCommonModePeriods, std::ceil((*hi - *lo) / opt.period) + 1));
    for (int k : {2, span}) {
      if (k <= best.common_mode_periods) continue;
      o.common_mode_periods = k;
      CalibrationSummary c = Calibrate(x, y, o);
      if (c.success && c.fit_rms < (1.0 - kCommonModeGain) * best.fit_rms) best = std::move(c);
    }
    return best;
  }
  CalibrationSummary s;
  s.input = opt.input;
  std::string why;
  if (!opt.IsValid(&why)) {
    Fail(s, why);
    return s;
  }
  if (!CheckSamples(x, y, s)) return s;
  const int n_dom = opt.num_domains;
  const size_t n = x.size();
  const double period = opt.period;
  // Reference unwrapped, error e = y - x within the period, model input u.
  const std::vector<double> xu = Unwrap(x, period);
  std::vector<double> e(n), u(n);
  for (size_t k = 0; k < n; ++k) {
    e[k] = WrapSymmetric(y[k] - x[k], period);
    u[k] = opt.input == ModelInput::kReference ? xu[k] : xu[k] + e[k];
  }
  double tol = 0.0;
  if (!FindTurn(xu, opt.monotonic_tolerance, s, &tol)) return s;
  s.method = opt.method;
  s.common_mode_periods = opt.common_mode_periods;
  if (opt.method == CalibrationMethod::kWholeSweep) {
    // Saturated means flat: the same evidence as the paper's method asks for, on the post-turn
    // error less the pre-turn branch's, after L.
    PostTurnBranch branch;
    if (!RemoveCommonMode(xu, e, u, tol, opt, s, &branch)) return s;
    if (!FitWholeSweepModel(xu, e, u, branch, opt, s)) return s;
    const PiecewiseFit flat =
        FitSegments(branch.s, branch.d, branch.pre_travel, opt.num_domains, s.length);
    if (!s.length_detected) {  // a given L: what the sweep shows of the plateau after it
      if (flat.plateau_count < kMinPlateauSamples) {
        s.length_basis = LengthBasis::kTurnBack;
        s.warnings.push_back("no plateau after the given L = " + Num(s.length) +
                             " (post-turn travel " + Num(branch.s_max) + branch.limit_note +
                             "): motion of a larger amplitude is compensated as if the loop "
                             "saturated at L");
      } else if (2.0 * s.length > branch.s_max) {
        s.length_basis = LengthBasis::kShortPlateau;
      }
    }
    // Saturated means flat after L (a slope that drifts less than kMaxPlateauDrift of the loop
    // over a further L), on whatever plateau the sweep shows; nothing to check when it turns back
    // at L.
    if (s.length_basis == LengthBasis::kPlateau && flat.plateau_count < kMinPlateauSamples) {
      Fail(s,
           "the sweep is too short to saturate: no plateau after L = " + Num(s.length) +
               " (post-turn travel " + Num(branch.s_max) + branch.limit_note + ")",
           branch.index.back());
      return s;
    }
    if (s.length_basis != LengthBasis::kTurnBack && !CheckPlateau(branch, flat, s.length, s))
      return s;
    if (opt.position_model && !FitPositionModel(xu, e, u, opt, s)) return s;
    if (!s.params.IsValid(&why)) {
      Fail(s, "calibrated parameters are unusable: " + why);
      return s;
    }
    s.success = true;
    s.message = "ok";
    GuardAgainstHarm(x, y, opt, s);
    return s;
  }
  PostTurnBranch branch;
  if (!RemoveCommonMode(xu, e, u, tol, opt, s, &branch)) return s;
  double length = opt.length;
  PiecewiseFit fit;
  if (length > 0.0) {
    if (branch.s_max < length * (1.0 - 1e-9)) {
      Fail(s,
           "the sweep is too short to saturate: after the turn the model input travels " +
               Num(branch.s_max) + branch.limit_note + ", less than L = " + Num(length),
           branch.index.back());
      return s;
    }
    fit = FitSegments(branch.s, branch.d, branch.pre_travel, n_dom, length);
  } else {
    s.length_detected = true;
    if (!DetectLength(branch, n_dom, period, s, &length, &fit)) return s;
  }
  if (!CheckPlateau(branch, fit, length, s)) return s;
  if (!FitWeights(branch, fit, n_dom, length, period, s)) return s;
  CollectWarnings(fit, n_dom, opt, s);
  if (!s.params.IsValid(&why)) {
    Fail(s, "calibrated parameters are unusable: " + why);
    return s;
  }
  s.success = true;
  s.message = "ok";
  GuardAgainstHarm(x, y, opt, s);
  return s;
}

SelfCheck RateOnSweep(std::span<const double> x, std::span<const double> y,
                      const LaggingDomainParams& params, CompensationMode mode, double period,
                      double settle_travel) {
  SelfCheck c;
  const std::vector<double> xu = Unwrap(x, period);
  std::vector<double> yc(y.size());
  CompensateLog(params, mode, y, yc, {});
  std::vector<double> xs, ys, ycs;
  for (size_t k = 0; k < xu.size(); ++k) {
    if (std::abs(xu[k] - xu[0]) < settle_travel) continue;
    xs.push_back(x[k]);
    ys.push_back(y[k]);
    ycs.push_back(yc[k]);
  }
  c.samples = xs.size();
  HmeOptions ho;
  ho.period = period;
  const HmeResult before = ComputeHme(xs, ys, ho), after = ComputeHme(xs, ycs, ho);
  if (!before.valid || !after.valid || before.compared_points < kMinSelfCheckPositions) {
    c.message = "too little of the sweep is settled to rate the model (" +
                std::to_string(xs.size()) + " samples beyond a travel of " + Num(settle_travel) +
                ")";
    return c;
  }
  c.valid = true;
  c.message = "ok";
  c.hme_before = before.hme;
  c.hme_after = after.hme;
  c.gain = Gain(before.hme, after.hme);
  const HmeResult wb = ComputeHme(x, y, ho), wa = ComputeHme(x, yc, ho);
  if (wb.valid && wa.valid) {
    c.whole_valid = true;
    c.whole_hme_before = wb.hme;
    c.whole_hme_after = wa.hme;
    c.whole_gain = Gain(wb.hme, wa.hme);
  }
  return c;
}

}  // namespace xmr::compensator
