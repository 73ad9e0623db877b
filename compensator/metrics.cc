#include "xmrsim/compensator/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/calibration.h"

namespace xmr::compensator {
namespace {

// One monotonic pass: samples [start, end] of the unwrapped reference, moving in direction dir.
struct Pass {
  size_t start = 0, end = 0;
  int dir = 1;
  double lo = 0, hi = 0;  // the positions it covers
};

// Splits the log into monotonic passes. Zero reference steps continue the current pass; a log
// that starts at rest joins its first moving pass.
std::vector<Pass> SplitPasses(std::span<const double> xu) {
  std::vector<Pass> passes;
  const size_t n = xu.size();
  size_t start = 0;
  while (start + 1 < n) {
    size_t k = start + 1;
    while (k < n && xu[k] == xu[start]) ++k;
    if (k >= n) break;
    const int dir = xu[k] > xu[start] ? 1 : -1;
    size_t end = k;
    while (end + 1 < n && (xu[end + 1] - xu[end]) * dir >= 0) ++end;
    passes.push_back({start, end, dir, std::min(xu[start], xu[end]), std::max(xu[start], xu[end])});
    start = end;
  }
  return passes;
}

// The positions at which the passes are compared, and each pass's interpolated error there.
struct GridStats {
  std::vector<double> pos;  // ascending
  std::vector<double> up_max, up_min, up_sum, dn_max, dn_min, dn_sum;
  std::vector<unsigned> up_n, dn_n;
  size_t up_passes = 0, down_passes = 0;
  bool thinned = false;
};

// Interpolations the comparison makes: each pass at every position inside its range.
double Work(const std::vector<Pass>& passes, const std::vector<double>& pos) {
  double w = 0;
  for (const auto& p : passes) {
    const auto a = std::lower_bound(pos.begin(), pos.end(), p.lo);
    const auto b = std::upper_bound(pos.begin(), pos.end(), p.hi);
    w += static_cast<double>(b - a);
  }
  return w;
}

// Keeps positions at least delta apart, in ascending order from the first.
std::vector<double> Thin(const std::vector<double>& pos, double delta) {
  std::vector<double> out;
  for (double v : pos)
    if (out.empty() || v - out.back() >= delta) out.push_back(v);
  return out;
}

// The comparison positions. With an explicit step: a regular grid over the span, from its
// smallest position. Otherwise the union of every sample position: each pass is piecewise
// linear between its samples, so the largest difference between an up and a down pass lies at
// a sample of one of them, and the union finds it exactly wherever both passes were measured.
// When the union would take more than max_points positions or max_work interpolations (a long
// log with many passes), it is thinned to positions at least delta apart, delta doubled from
// the smallest spacing that can fit until both bounds hold.
std::string Positions(std::span<const double> xu, const std::vector<Pass>& passes, double step,
                      const HmeOptions& opt, GridStats* g) {
  const auto [mn, mx] = std::minmax_element(xu.begin(), xu.end());
  const double span = *mx - *mn;
  if (!(span > 0.0)) return "the reference does not move";
  if (step > 0) {
    const double points = std::floor(span / step) + 1;
    if (points > static_cast<double>(opt.max_grid_points)) {
      std::ostringstream m;
      m << "the grid step " << step << " gives " << points << " points over the span " << span
        << "; expected at most " << opt.max_grid_points << " (give a coarser grid step)";
      return m.str();
    }
    const size_t np = static_cast<size_t>(points);
    g->pos.resize(np);
    for (size_t i = 0; i < np; ++i) g->pos[i] = *mn + static_cast<double>(i) * step;
    return "";
  }
  std::vector<double> pos(xu.begin(), xu.end());
  std::sort(pos.begin(), pos.end());
  pos.erase(std::unique(pos.begin(), pos.end()), pos.end());
  const double max_points = static_cast<double>(std::max<size_t>(opt.max_grid_points, 2));
  const double max_work = std::max(opt.max_interpolations, 2.0 * max_points);
  if (static_cast<double>(pos.size()) > max_points || Work(passes, pos) > max_work) {
    double travel = 0;
    for (const auto& p : passes) travel += p.hi - p.lo;
    double delta = std::max(span / max_points, travel / max_work);
    std::vector<double> thin = Thin(pos, delta);
    while (static_cast<double>(thin.size()) > max_points || Work(passes, thin) > max_work) {
      delta *= 2;
      thin = Thin(pos, delta);
    }
    pos.swap(thin);
    g->thinned = true;
  }
  g->pos.swap(pos);
  return "";
}

// Interpolates each pass's error at the comparison positions inside it.
void Accumulate(std::span<const double> xu, std::span<const double> e,
                const std::vector<Pass>& passes, GridStats* g) {
  const size_t np = g->pos.size();
  const double inf = std::numeric_limits<double>::infinity();
  g->up_max.assign(np, -inf);
  g->up_min.assign(np, inf);
  g->up_sum.assign(np, 0);
  g->dn_max.assign(np, -inf);
  g->dn_min.assign(np, inf);
  g->dn_sum.assign(np, 0);
  g->up_n.assign(np, 0);
  g->dn_n.assign(np, 0);
  for (const auto& p : passes) {
    size_t gi =
        static_cast<size_t>(std::lower_bound(g->pos.begin(), g->pos.end(), p.lo) - g->pos.begin());
    const bool up = p.dir > 0;
    auto& mxv = up ? g->up_max : g->dn_max;
    auto& mnv = up ? g->up_min : g->dn_min;
    auto& sum = up ? g->up_sum : g->dn_sum;
    auto& cnt = up ? g->up_n : g->dn_n;
    (up ? g->up_passes : g->down_passes) += 1;
    // Walk the pass so that x ascends: forwards when it goes up, backwards when it goes down.
    const long step = up ? 1 : -1;
    const long first = static_cast<long>(up ? p.start : p.end);
    const long last = static_cast<long>(up ? p.end : p.start);
    long j = first;
    for (; gi < np && g->pos[gi] <= p.hi; ++gi) {
      const double xg = g->pos[gi];
      while (j + step != last && xu[j + step] < xg) j += step;
      const double x0 = xu[j], x1 = xu[j + step];
      const double dx = x1 - x0;
      const double t = dx > 0 ? std::clamp((xg - x0) / dx, 0.0, 1.0) : 0.0;
      const double v = e[j] + t * (e[j + step] - e[j]);
      mxv[gi] = std::max(mxv[gi], v);
      mnv[gi] = std::min(mnv[gi], v);
      sum[gi] += v;
      cnt[gi] += 1;
    }
  }
}

std::string Prepare(std::span<const double> x, std::span<const double> y, double period,
                    std::vector<double>* xu, std::vector<double>* e) {
  if (x.size() != y.size()) return "x and y differ in length";
  if (x.size() < 3) return "the log has " + std::to_string(x.size()) + " samples; expected >= 3";
  for (size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(y[k]))
      return "sample " + std::to_string(k) + " is not finite";
  }
  *xu = Unwrap(x, period);
  e->resize(x.size());
  for (size_t k = 0; k < x.size(); ++k) (*e)[k] = WrapSymmetric(y[k] - x[k], period);
  return "";
}

}  // namespace

bool HmeOptions::IsValid(std::string* why) const {
  std::string m;
  if (!std::isfinite(period) || period < 0)
    m = "period must be >= 0";
  else if (!std::isfinite(grid_step) || grid_step < 0)
    m = "grid step must be >= 0 (0 = automatic)";
  else if (!std::isfinite(period_length_m) || period_length_m < 0)
    m = "period length must be >= 0 m";
  if (why) *why = m;
  return m.empty();
}

namespace {

// Builds the comparison positions of a log and each pass's error at them.
std::string Compare(std::span<const double> xu, std::span<const double> e, double grid_step,
                    const HmeOptions& opt, GridStats* g) {
  const std::vector<Pass> passes = SplitPasses(xu);
  if (passes.empty()) return "the reference does not move";
  const std::string m = Positions(xu, passes, grid_step, opt, g);
  if (!m.empty()) return m;
  Accumulate(xu, e, passes, g);
  return "";
}

// The weight of compared position i in B: half the distance to each neighbour that is compared
// too (the trapezoid rule over the stretches both directions cover).
double TrapezoidWeight(const GridStats& g, size_t i) {
  auto both = [&](size_t k) { return g.up_n[k] > 0 && g.dn_n[k] > 0; };
  double w = 0;
  if (i > 0 && both(i - 1)) w += 0.5 * (g.pos[i] - g.pos[i - 1]);
  if (i + 1 < g.pos.size() && both(i + 1)) w += 0.5 * (g.pos[i + 1] - g.pos[i]);
  return w;
}

}  // namespace

HmeResult ComputeHme(std::span<const double> x, std::span<const double> y, const HmeOptions& opt) {
  HmeResult r;
  if (!opt.IsValid(&r.message)) return r;
  std::vector<double> xu, e;
  r.message = Prepare(x, y, opt.period, &xu, &e);
  if (!r.message.empty()) return r;
  GridStats g;
  r.message = Compare(xu, e, opt.grid_step, opt, &g);
  if (!r.message.empty()) return r;
  r.up_passes = g.up_passes;
  r.down_passes = g.down_passes;
  r.grid_points = g.pos.size();
  r.thinned = g.thinned;
  double best = -1, bsum = 0, wsum = 0, usum = 0;
  for (size_t i = 0; i < g.pos.size(); ++i) {
    if (g.up_n[i] == 0 || g.dn_n[i] == 0) continue;
    const double d = std::max(g.up_max[i] - g.dn_min[i], g.dn_max[i] - g.up_min[i]);
    if (d > best) {
      best = d;
      r.hme_position = g.pos[i];
    }
    const double b = g.up_sum[i] / g.up_n[i] - g.dn_sum[i] / g.dn_n[i];
    const double w = TrapezoidWeight(g, i);
    bsum += w * b;
    wsum += w;
    usum += b;
    r.compared_points += 1;
  }
  if (r.compared_points == 0) {
    r.message = "no position was visited in both directions; HME needs movement up and down";
    return r;
  }
  r.hme = best;
  // Isolated compared positions (no stretch covered both ways) fall back to the plain mean.
  r.mean_reversal = wsum > 0 ? bsum / wsum : usum / static_cast<double>(r.compared_points);
  if (opt.period_length_m > 0 && opt.period > 0) {
    const double um = opt.period_length_m * 1e6 / opt.period;
    r.hme_um = r.hme * um;
    r.mean_reversal_um = r.mean_reversal * um;
  }
  r.valid = true;
  r.message = "ok";
  return r;
}

double Gain(double before, double after) { return before > 0 ? 1.0 - after / before : 0.0; }

GainInterval PredictionInterval(std::span<const double> gains) {
  GainInterval r;
  r.level = 0.95;
  const size_t k = gains.size();
  if (k < 2) {
    r.message = "a prediction interval needs at least 2 gains";
    return r;
  }
  double mean = 0;
  for (double g : gains) mean += g;
  mean /= static_cast<double>(k);
  double ss = 0;
  for (double g : gains) ss += (g - mean) * (g - mean);
  const double sd = std::sqrt(ss / static_cast<double>(k - 1));
  // Student's t, 97.5% quantile, by degrees of freedom (beyond 30: z + (z^3 + z) / (4 df)).
  static const double kT975[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                 2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                 2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                 2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  const size_t df = k - 1;
  const double t = df <= 30 ? kT975[df - 1] : 1.959964 + 2.3723 / static_cast<double>(df);
  const double half = t * sd * std::sqrt(1.0 + 1.0 / static_cast<double>(k));
  r.lo = mean - half;
  r.hi = mean + half;
  r.resamples = static_cast<int>(k);
  r.valid = true;
  r.message = "ok";
  return r;
}

namespace {
// HME of accumulated pass errors on their positions (the largest up/down difference), or -1
// when no position is covered both ways.
double HmeOf(const GridStats& g) {
  double best = -1;
  for (size_t i = 0; i < g.pos.size(); ++i)
    if (g.up_n[i] > 0 && g.dn_n[i] > 0)
      best = std::max(best, std::max(g.up_max[i] - g.dn_min[i], g.dn_max[i] - g.up_min[i]));
  return best;
}
}  // namespace

GainInterval BootstrapGain(std::span<const double> x, std::span<const double> y_before,
                           std::span<const double> y_after, const HmeOptions& opt, int resamples,
                           double level, unsigned long long seed) {
  GainInterval r;
  r.level = level;
  if (!opt.IsValid(&r.message)) return r;
  if (!(resamples >= 10 && resamples <= 100000) || !(level > 0 && level < 1)) {
    r.message = "bootstrap: expected 10 to 100000 resamples and a level in (0, 1)";
    return r;
  }
  std::vector<double> xu, eb, ea;
  r.message = Prepare(x, y_before, opt.period, &xu, &eb);
  if (r.message.empty()) r.message = Prepare(x, y_after, opt.period, &xu, &ea);
  if (!r.message.empty()) return r;
  const std::vector<Pass> passes = SplitPasses(xu);
  std::vector<Pass> up, down;
  for (const Pass& p : passes) (p.dir > 0 ? up : down).push_back(p);
  if (up.size() < 2 || down.size() < 2) {
    r.message = "bootstrap: " + std::to_string(up.size()) + " up and " +
                std::to_string(down.size()) + " down passes; expected at least 2 each to resample";
    return r;
  }
  GridStats g;
  r.message = Positions(xu, passes, opt.grid_step, opt, &g);
  if (!r.message.empty()) return r;
  Accumulate(xu, eb, passes, &g);
  const double full_before = HmeOf(g);
  Accumulate(xu, ea, passes, &g);
  const double full_after = HmeOf(g);
  if (!(full_before > 0) || !(full_after >= 0)) {
    r.message = "bootstrap: no position covered both ways";
    return r;
  }
  const double gain = Gain(full_before, full_after);
  std::mt19937_64 rng(seed);
  // A draw in [0, n) from the top 32 bits: the same on every standard library.
  auto pick = [&](size_t n) { return static_cast<size_t>(((rng() >> 32) * n) >> 32); };
  std::vector<double> gains;
  std::vector<Pass> draw(passes.size());
  for (int b = 0; b < resamples; ++b) {
    size_t k = 0;
    for (size_t i = 0; i < up.size(); ++i) draw[k++] = up[pick(up.size())];
    for (size_t i = 0; i < down.size(); ++i) draw[k++] = down[pick(down.size())];
    Accumulate(xu, eb, draw, &g);
    const double before = HmeOf(g);
    Accumulate(xu, ea, draw, &g);
    const double after = HmeOf(g);
    if (before > 0 && after >= 0) gains.push_back(Gain(before, after));
  }
  if (gains.size() < static_cast<size_t>(resamples) / 2) {
    r.message = "bootstrap: most draws cover no position both ways";
    return r;
  }
  std::sort(gains.begin(), gains.end());
  auto quantile = [&](double q) {  // linear between order statistics
    const double h = q * static_cast<double>(gains.size() - 1);
    const size_t i = static_cast<size_t>(h);
    const double f = h - static_cast<double>(i);
    return i + 1 < gains.size() ? gains[i] + f * (gains[i + 1] - gains[i]) : gains[i];
  };
  // The basic (pivotal) interval: a draw's gain deviates from the log's as the log's from the
  // truth. A draw repeats some passes and drops others, which narrows HME's max-min range, so
  // the draws' gains lean to one side of the log's; the pivot turns that lean round.
  r.lo = 2 * gain - quantile(0.5 * (1 + level));
  r.hi = 2 * gain - quantile(0.5 * (1 - level));
  r.resamples = static_cast<int>(gains.size());
  r.valid = true;
  r.message = "ok";
  return r;
}

namespace {

// The suitability test's numbers.
// Cells of the common grid at most (bounds the work on a very fine or very long sweep).
constexpr size_t kMaxSuitabilityCells = 2'000'000;
// Settled: within this share of the far half's median ...
constexpr double kSettledRelative = 0.005;
// ... or within this many robust sigmas (1.4826 MAD) of its noise, whichever is larger.
constexpr double kSettledSigmas = 3.0;
constexpr double kMadToSigma = 1.4826;
// The detected settling travel never exceeds this share of the range visited.
constexpr double kLongestSettleOfRange = 0.5;
// Positions needed to detect the settling travel, and to judge the spread.
constexpr size_t kMinPositionsToDetectSettling = 8;
constexpr size_t kMinPositionsToJudge = 3;

// e_up - e_down at each position visited both ways, ordered by distance from the turn.
std::vector<std::pair<double, double>> DifferenceByDistanceFromTurn(const std::vector<double>& xu,
                                                                    const GridStats& g,
                                                                    double* turn) {
  const auto [mn, mx] = std::minmax_element(xu.begin(), xu.end());
  size_t k1 = 1;
  while (k1 + 1 < xu.size() && xu[k1] == xu[0]) ++k1;
  *turn = xu[k1] > xu[0] ? *mx : *mn;  // first pass up: the turn is at the top
  std::vector<std::pair<double, double>> by_dist;
  for (size_t i = 0; i < g.pos.size(); ++i) {
    if (g.up_n[i] == 0 || g.dn_n[i] == 0) continue;
    by_dist.emplace_back(std::abs(g.pos[i] - *turn),
                         g.up_sum[i] / g.up_n[i] - g.dn_sum[i] / g.dn_n[i]);
  }
  std::sort(by_dist.begin(), by_dist.end());
  return by_dist;
}

// The travel after the turn over which the difference is still settling: beyond it, every
// point lies within the far half's median by the larger of a relative and a noise tolerance.
double DetectSettling(const std::vector<std::pair<double, double>>& by_dist) {
  std::vector<double> far;
  for (size_t i = by_dist.size() / 2; i < by_dist.size(); ++i) far.push_back(by_dist[i].second);
  std::nth_element(far.begin(), far.begin() + far.size() / 2, far.end());
  const double ref = far[far.size() / 2];
  std::vector<double> dev;
  for (size_t i = by_dist.size() / 2; i < by_dist.size(); ++i)
    dev.push_back(std::abs(by_dist[i].second - ref));
  std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
  const double tol = std::max(kSettledRelative * std::abs(ref),
                              kSettledSigmas * kMadToSigma * dev[dev.size() / 2]);
  double settle = 0;
  for (const auto& [dist, v] : by_dist) {
    if (dist > by_dist.back().first * kLongestSettleOfRange) break;
    if (std::abs(v - ref) > tol) settle = dist;
  }
  return settle;
}

// Mean, spread and range of the settled differences, and the verdict.
void Judge(const std::vector<double>& diff, const SuitabilityOptions& opt, SuitabilityResult* r) {
  double sum = 0, sq = 0;
  for (double d : diff) sum += d;
  r->mean = sum / diff.size();
  for (double d : diff) sq += (d - r->mean) * (d - r->mean);
  r->spread = std::sqrt(sq / diff.size());
  const auto [dmn, dmx] = std::minmax_element(diff.begin(), diff.end());
  r->range = *dmx - *dmn;
  r->points = diff.size();
  r->relative_spread = std::abs(r->mean) > 0 ? r->spread / std::abs(r->mean) : HUGE_VAL;
  r->suitable = r->relative_spread <= opt.max_relative_spread;
  std::ostringstream v;
  v.precision(3);
  if (std::abs(r->mean) > 0) {
    v << (r->suitable ? "suitable" : "not suitable") << ": the up-down difference " << r->mean
      << " varies by " << r->spread << " (std), " << 100 * r->relative_spread << "% of its mean"
      << (r->suitable ? " (<= " : " (> ") << 100 * opt.max_relative_spread << "%)";
  } else {  // y = x: nothing to compensate, and no ratio to state
    v << "not suitable: the up-down difference is 0 everywhere (spread " << r->spread
      << "); the log shows no hysteresis to compensate";
  }
  if (!r->suitable)
    v << "; the hysteresis is not constant over the range, so the Lagging-domain model fits poorly";
  r->verdict = v.str();
}

}  // namespace

SuitabilityResult Suitability(std::span<const double> x, std::span<const double> y,
                              const SuitabilityOptions& opt) {
  SuitabilityResult r;
  std::vector<double> xu, e;
  r.message = Prepare(x, y, opt.period, &xu, &e);
  if (!r.message.empty()) return r;
  GridStats g;
  HmeOptions grid;
  grid.max_grid_points = kMaxSuitabilityCells;
  r.message = Compare(xu, e, 0.0, grid, &g);
  if (!r.message.empty()) return r;
  if (g.up_passes != 1 || g.down_passes != 1) {
    r.message = "expected one straight movement up and one down; found " +
                std::to_string(g.up_passes) + " up and " + std::to_string(g.down_passes) +
                " down passes";
    return r;
  }
  double turn_x = 0;
  const auto by_dist = DifferenceByDistanceFromTurn(xu, g, &turn_x);
  double settle = opt.settle_length;
  if (!(settle > 0) && by_dist.size() >= kMinPositionsToDetectSettling)
    settle = DetectSettling(by_dist);
  r.settle_length = settle;
  // The first pass's own start is a transient too (the film starts in an unknown state).
  std::vector<double> diff;
  const double start_dist = std::abs(xu[0] - turn_x);
  for (const auto& [dist, v] : by_dist)
    if (dist > settle && dist < start_dist - settle) diff.push_back(v);
  if (diff.size() < kMinPositionsToJudge) {
    r.message = "fewer than 3 positions beyond the settling length " + std::to_string(settle) +
                " were visited in both directions; the movement is too short";
    return r;
  }
  Judge(diff, opt, &r);
  r.valid = true;
  r.message = "ok";
  return r;
}

}  // namespace xmr::compensator
