#include "sim/sweep.h"

#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "common/format.h"
#include "common/parallel.h"
#include "sim/pipeline.h"

namespace xmr::sim {

size_t SweepSize(const std::vector<SweepAxis>& axes) {
  size_t total = 1;
  for (const auto& a : axes) {
    if (a.values.empty()) throw std::invalid_argument("sweep axis '" + a.key + "' has no values");
    if (total > std::numeric_limits<size_t>::max() / a.values.size())
      throw std::invalid_argument("sweep: the grid has more points than can be counted");
    total *= a.values.size();
  }
  return total;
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
    size_t rem = i;
    std::string where;
    for (size_t a = axes.size(); a-- > 0;) {
      const double v = axes[a].values[rem % axes[a].values.size()];
      rem /= axes[a].values.size();
      SetScenarioValue(&s, axes[a].key, v);
      where = axes[a].key + "=" + FormatDouble(v) + (where.empty() ? "" : ", ") + where;
    }
    try {
      CheckWork(s, limits.max_samples, limits.max_grain_steps);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("sweep: the point " + where + ": " + e.what());
    }
  }
}

std::vector<SweepPoint> RunSweep(const Scenario& base, const std::vector<SweepAxis>& axes,
                                 int threads, const std::function<void(size_t, size_t)>& progress,
                                 const SweepLimits& limits) {
  CheckSweepLimits(base, axes, limits);
  const size_t total = SweepSize(axes);
  std::vector<SweepPoint> points(total);
  std::mutex m;
  size_t done = 0;
  ParallelForEach(total, threads, [&](size_t i) {
    SweepPoint& pt = points[i];
    pt.values.resize(axes.size());
    size_t rem = i;
    for (size_t a = axes.size(); a-- > 0;) {
      pt.values[a] = axes[a].values[rem % axes[a].values.size()];
      rem /= axes[a].values.size();
    }
    try {
      Scenario s = base;
      for (size_t a = 0; a < axes.size(); ++a) SetScenarioValue(&s, axes[a].key, pt.values[a]);
      SimulateOptions so;
      so.max_samples = limits.max_samples;
      so.max_grain_steps = limits.max_grain_steps;
      Simulation sim = Simulate(s, so);
      pt.hme_before = HmeBefore(sim).hme;  // reported even when the calibration fails
      const RunReport r = CalibrateAndCompensate(&sim);
      pt.hme_after = r.after.hme;
      pt.gain = r.gain;
      pt.status = r.status;
    } catch (const std::exception& e) {
      pt.status = std::string("error: ") + e.what();
    }
    std::lock_guard<std::mutex> lock(m);
    ++done;
    if (progress) progress(done, total);
  });
  return points;
}

}  // namespace xmr::sim
