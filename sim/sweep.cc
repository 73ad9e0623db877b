#include "xmrsim/sim/sweep.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>

#include "xmrsim/common/format.h"
#include "xmrsim/common/parallel.h"
#include "xmrsim/common/random.h"
#include "xmrsim/sim/pipeline.h"

namespace xmr::sim {

size_t SweepSize(const std::vector<SweepAxis>& axes) {
  size_t total = 1, samples = 0;
  for (const auto& a : axes) {
    if (a.values.empty()) throw std::invalid_argument("sweep axis '" + a.key + "' has no values");
    if (a.sampled) {
      if (samples != 0 && samples != a.values.size())
        throw std::invalid_argument("sweep: the sampled keys hold different counts");
      samples = a.values.size();
      continue;
    }
    if (total > std::numeric_limits<size_t>::max() / a.values.size())
      throw std::invalid_argument("sweep: the grid has more points than can be counted");
    total *= a.values.size();
  }
  if (samples > 0 && total > std::numeric_limits<size_t>::max() / samples)
    throw std::invalid_argument("sweep: the grid has more points than can be counted");
  return samples > 0 ? total * samples : total;
}

std::vector<double> SweepPointValues(const std::vector<SweepAxis>& axes, size_t i) {
  std::vector<double> v(axes.size());
  size_t samples = 0;
  for (const auto& a : axes)
    if (a.sampled) samples = a.values.size();
  const size_t sample = samples > 0 ? i % samples : 0;
  size_t rem = samples > 0 ? i / samples : i;
  for (size_t a = axes.size(); a-- > 0;) {
    if (axes[a].sampled) {
      v[a] = axes[a].values[sample];
      continue;
    }
    v[a] = axes[a].values[rem % axes[a].values.size()];
    rem /= axes[a].values.size();
  }
  return v;
}

SampleDistribution SampleDistribution::Parse(const std::string& text, const std::string& where) {
  const auto open = text.find('(');
  const std::string name = text.substr(0, open);
  SampleDistribution d;
  size_t want = 2;
  if (name == "normal")
    d.kind = Kind::kNormal;
  else if (name == "lognormal")
    d.kind = Kind::kLognormal;
  else if (name == "uniform")
    d.kind = Kind::kUniform;
  else if (name == "choice")
    d.kind = Kind::kChoice, want = 0;
  else
    throw std::invalid_argument(where + ": '" + text +
                                "'; expected normal(mean,sd), lognormal(median,sigma), "
                                "uniform(lo,hi) or choice(a,b,...)");
  if (open == std::string::npos || text.back() != ')')
    throw std::invalid_argument(where + ": '" + text + "'; expected " + name + "(...)");
  std::string inner = text.substr(open + 1, text.size() - open - 2);
  size_t pos = 0;
  while (pos <= inner.size()) {
    const size_t comma = std::min(inner.find(',', pos), inner.size());
    const std::string cell = inner.substr(pos, comma - pos);
    char* end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || end != cell.c_str() + cell.size() || !std::isfinite(v))
      throw std::invalid_argument(where + ": '" + cell + "' in '" + text +
                                  "' is not a finite number");
    d.params.push_back(v);
    pos = comma + 1;
  }
  if ((want > 0 && d.params.size() != want) || d.params.empty() || d.params.size() > 1000)
    throw std::invalid_argument(where + ": '" + text + "' has " + std::to_string(d.params.size()) +
                                " numbers; expected " +
                                (want > 0 ? std::to_string(want) : std::string("1 to 1000")));
  if ((d.kind == Kind::kNormal || d.kind == Kind::kLognormal) && !(d.params[1] >= 0))
    throw std::invalid_argument(where + ": '" + text + "': the spread must be >= 0");
  if (d.kind == Kind::kLognormal && !(d.params[0] > 0))
    throw std::invalid_argument(where + ": '" + text + "': the median must be > 0");
  if (d.kind == Kind::kUniform && !(d.params[1] >= d.params[0]))
    throw std::invalid_argument(where + ": '" + text + "': expected lo <= hi");
  return d;
}

std::vector<double> SampleDistribution::Draw(size_t count, uint64_t seed, uint64_t stream) const {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(stream), 0x5a4d504cu};
  std::mt19937_64 rng(seq);
  std::vector<double> v(count);
  for (auto& x : v) {
    switch (kind) {
      case Kind::kNormal:
        x = params[0] + params[1] * StandardNormal(rng);
        break;
      case Kind::kLognormal:
        x = params[0] * std::exp(params[1] * StandardNormal(rng));
        break;
      case Kind::kUniform:
        x = params[0] + (params[1] - params[0]) * UnitFromBits(rng());
        break;
      case Kind::kChoice:
        x = params[std::min(
            params.size() - 1,
            static_cast<size_t>(UnitFromBits(rng()) * static_cast<double>(params.size())))];
        break;
    }
  }
  return v;
}

void CheckSweepLimits(const Scenario& base, const std::vector<SweepAxis>& axes,
                      const SweepLimits& limits) {
  const size_t total = SweepSize(axes);
  if (!(static_cast<double>(total) <= limits.max_points))
    throw std::invalid_argument("sweep: the grid has " + std::to_string(total) +
                                " points; the limit is " + WholeNumber(limits.max_points) +
                                " (raise it with --max-points)");
  // Every point's work, estimated before any is done.
  for (size_t i = 0; i < total; ++i) {
    Scenario s = base;
    const std::vector<double> values = SweepPointValues(axes, i);
    std::string where;
    for (size_t a = 0; a < axes.size(); ++a) {
      SetScenarioValue(&s, axes[a].key, values[a]);
      where += (where.empty() ? "" : ", ") + axes[a].key + "=" + FormatDouble(values[a]);
    }
    try {
      CheckWork(s, limits.max_samples, limits.max_grain_steps);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("sweep: the point " + where + ": " + e.what());
    }
  }
}

SweepPoint RunSweepPoint(const Scenario& base, const std::vector<SweepAxis>& axes, size_t i,
                         const SweepLimits& limits) {
  SweepPoint pt;
  pt.values = SweepPointValues(axes, i);
  try {
    Scenario s = base;
    for (size_t a = 0; a < axes.size(); ++a) SetScenarioValue(&s, axes[a].key, pt.values[a]);
    SimulateOptions so;
    so.max_samples = limits.max_samples;
    so.max_grain_steps = limits.max_grain_steps;
    Simulation sim = Simulate(s, so);
    pt.hme_before = HmeBefore(sim).hme;  // reported even when the calibration fails
    const RunReport r = CalibrateAndCompensate(&sim);
    pt.hme_before = r.before.hme;  // rated on the same samples as hme_after and the gain
    pt.hme_after = r.after.hme;
    pt.gain = r.gain;
    pt.status = r.status;
    pt.min_amplitude_ratio = r.min_amplitude_ratio;
    pt.min_field_T = r.min_field_T;
    if (r.gain_interval.valid) {
      pt.gain_lo = r.gain_interval.lo;
      pt.gain_hi = r.gain_interval.hi;
    }
    if (r.schedule.enabled) {
      pt.gain_nominal = r.schedule.gain_nominal;
      pt.gain_scheduled = r.schedule.gain_scheduled;
    }
  } catch (const std::exception& e) {
    pt.status = std::string("error: ") + e.what();
  }
  return pt;
}

std::vector<SweepPoint> RunSweepPoints(
    const Scenario& base, const std::vector<SweepAxis>& axes, const std::vector<size_t>& indices,
    int threads, const std::function<void(size_t, const SweepPoint&)>& finished,
    const SweepLimits& limits) {
  std::vector<SweepPoint> points(indices.size());
  std::mutex m;
  ParallelForEach(indices.size(), threads, [&](size_t k) {
    points[k] = RunSweepPoint(base, axes, indices[k], limits);
    std::lock_guard<std::mutex> lock(m);
    if (finished) finished(indices[k], points[k]);
  });
  return points;
}

std::vector<SweepPoint> RunSweep(const Scenario& base, const std::vector<SweepAxis>& axes,
                                 int threads, const std::function<void(size_t, size_t)>& progress,
                                 const SweepLimits& limits) {
  CheckSweepLimits(base, axes, limits);
  const size_t total = SweepSize(axes);
  std::vector<size_t> all(total);
  for (size_t i = 0; i < total; ++i) all[i] = i;
  size_t done = 0;
  return RunSweepPoints(
      base, axes, all, threads,
      [&](size_t, const SweepPoint&) {
        ++done;
        if (progress) progress(done, total);
      },
      limits);
}

Quantiles QuantilesOf(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Quantiles q;
  q.count = v.size();
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  auto at = [&](double p) {
    const double h = p * static_cast<double>(v.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(h));
    const size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  q.p05 = at(0.05);
  q.p25 = at(0.25);
  q.median = at(0.5);
  q.p75 = at(0.75);
  q.p95 = at(0.95);
  double s = 0;
  for (double x : v) s += x;
  q.mean = s / static_cast<double>(v.size());
  return q;
}

namespace {
// Average ranks (1-based) of v, ties sharing the mean of their positions.
std::vector<double> Ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  for (size_t i = 0; i < v.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) r[order[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}
}  // namespace

double SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> x, y;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) {
      x.push_back(a[i]);
      y.push_back(b[i]);
    }
  if (x.size() < 3) return NAN;
  const std::vector<double> rx = Ranks(x), ry = Ranks(y);
  const double n = static_cast<double>(x.size()), mean = (n + 1) / 2;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mean) * (ry[i] - mean);
    sxx += (rx[i] - mean) * (rx[i] - mean);
    syy += (ry[i] - mean) * (ry[i] - mean);
  }
  if (!(sxx > 0 && syy > 0)) return NAN;
  return sxy / std::sqrt(sxx * syy);
}

LotSummary SummarizeLot(const std::vector<SweepAxis>& axes, const std::vector<SweepPoint>& points) {
  LotSummary l;
  l.points = points.size();
  std::vector<double> before, after, gain, amplitude, field;
  std::vector<std::vector<double>> values(axes.size());
  for (const SweepPoint& p : points) {
    if (p.status == "ok")
      ++l.ok;
    else if (p.status == "not_compensated")
      ++l.not_compensated;
    else if (p.status == "field_too_weak")
      ++l.field_too_weak;
    else {
      ++l.errors;
      continue;
    }
    before.push_back(p.hme_before);
    after.push_back(p.hme_after);
    gain.push_back(p.gain);
    amplitude.push_back(p.min_amplitude_ratio);
    field.push_back(p.min_field_T);
    for (size_t a = 0; a < axes.size() && a < p.values.size(); ++a)
      values[a].push_back(p.values[a]);
  }
  l.hme_before = QuantilesOf(before);
  l.hme_after = QuantilesOf(after);
  l.gain = QuantilesOf(gain);
  l.min_amplitude_ratio = QuantilesOf(amplitude);
  l.min_field_T = QuantilesOf(field);
  for (size_t a = 0; a < axes.size(); ++a) {
    l.gain_sensitivity.push_back(SpearmanCorrelation(values[a], gain));
    l.hme_sensitivity.push_back(SpearmanCorrelation(values[a], before));
  }
  return l;
}

}  // namespace xmr::sim
