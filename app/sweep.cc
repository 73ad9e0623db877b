#include "sim/sweep.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "app/commands.h"
#include "app/support.h"
#include "common/format.h"
#include "io/scenario_yaml.h"

namespace xmr::app {
using namespace xmr::io;

namespace {

// KEY=START:STOP:COUNT -> the axis; the key is checked against the base scenario.
sim::SweepAxis ParseSet(const std::string& set, const sim::Scenario& base, double max_points) {
  const auto eq = set.find('=');
  sim::SweepAxis a;
  a.key = set.substr(0, eq);
  double lo = 0, hi = 0, count = 0;
  char c1 = 0, c2 = 0, extra = 0;
  if (eq == std::string::npos ||
      std::sscanf(set.c_str() + eq + 1, "%lf%c%lf%c%lf%c", &lo, &c1, &hi, &c2, &count, &extra) !=
          5 ||
      c1 != ':' || c2 != ':' || !(count >= 1) || count != std::floor(count) || !std::isfinite(lo) ||
      !std::isfinite(hi))
    throw std::invalid_argument("--set '" + set +
                                "'; expected KEY=START:STOP:COUNT with finite START and STOP "
                                "and a whole COUNT >= 1");
  if (!(count <= max_points))  // before a value is allocated
    throw std::invalid_argument("--set '" + set + "': " + WholeNumber(count) +
                                " values; the limit is " + WholeNumber(max_points) +
                                " points (raise it with --max-points)");
  const int n = static_cast<int>(count);
  for (int i = 0; i < n; ++i) a.values.push_back(n == 1 ? lo : lo + (hi - lo) * i / (n - 1));
  sim::Scenario probe = base;
  sim::SetScenarioValue(&probe, a.key, a.values.front());  // unknown keys fail before any work
  return a;
}

// The plot's file name part for a key, as tools/plot_sweep.py names it.
std::string PlotKeyName(std::string key) {
  for (auto& ch : key)
    if (ch == '.') ch = '_';
  return key;
}

}  // namespace

int RunSweep(const SweepCommand& c, std::ostream& out) {
  namespace fs = std::filesystem;
  // --set KEY=VALUE (no ':') fixes a key of the base scenario, as on run and simulate; each
  // --set KEY=START:STOP:COUNT is an axis of the grid.
  std::vector<std::string> fixed, ranges;
  for (const auto& set : c.sets)
    (set.find(':') == std::string::npos ? fixed : ranges).push_back(set);
  const sim::Scenario base = ScenarioOf(c.scenario, fixed);
  if (ranges.empty() && c.samples.empty())
    throw std::invalid_argument(
        "sweep: give at least one --set KEY=START:STOP:COUNT or --sample KEY=DIST");
  CheckThreads(c.threads, "sweep");
  std::vector<sim::SweepAxis> axes;
  for (const auto& set : ranges) axes.push_back(ParseSet(set, base, c.max_points));
  // --sample KEY=DIST: a production lot's tolerances, `count` draws crossed with the grid.
  if (!c.samples.empty() && c.count < 1)
    throw std::invalid_argument("--sample needs --count N (the samples per grid point)");
  if (c.samples.empty() && c.count != 0)
    throw std::invalid_argument("--count without --sample; expected --sample KEY=DIST");
  if (!(static_cast<double>(c.count) <= c.max_points))
    throw std::invalid_argument("--count " + std::to_string(c.count) + "; the limit is " +
                                WholeNumber(c.max_points) + " points (raise it with --max-points)");
  const uint64_t seed = c.seed >= 0 ? static_cast<uint64_t>(c.seed) : base.seed;
  for (size_t j = 0; j < c.samples.size(); ++j) {
    const std::string& spec = c.samples[j];
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("--sample '" + Echo(spec) +
                                  "'; expected KEY=DIST, e.g. "
                                  "scale.distance_mm=normal(1.3,0.05)");
    sim::SweepAxis a;
    a.key = spec.substr(0, eq);
    a.sampled = true;
    a.values = sim::SampleDistribution::Parse(spec.substr(eq + 1), "--sample " + a.key)
                   .Draw(static_cast<size_t>(c.count), seed, j);
    sim::Scenario probe = base;
    sim::SetScenarioValue(&probe, a.key, a.values.front());  // unknown keys fail here
    axes.push_back(std::move(a));
  }
  sim::SweepLimits limits;
  limits.max_points = c.max_points;
  limits.max_samples = c.max_samples;
  limits.max_grain_steps = c.max_grain_steps;
  WithContext(c.scenario, [&] { sim::CheckSweepLimits(base, axes, limits); });  // before any folder
  const size_t total = sim::SweepSize(axes);
  OutputFolder folder(c.output_dir);  // removed again if this sweep made it and fails
  const std::string csv = (fs::path(c.output_dir) / "sweep.csv").string();
  const std::string resolved = (fs::path(c.output_dir) / "sweep_scenario.yaml").string();
  const std::string plot = "hme_vs_" + PlotKeyName(axes.front().key) + "." + c.plot_format;
  CheckOutputPath(csv, c.force);
  CheckOutputPath(resolved, c.force);
  CheckOutputPath((fs::path(c.output_dir) / plot).string(), c.force);
  const auto progress = TerminalProgress("sweep", c.progress);
  const auto points = sim::RunSweep(base, axes, c.threads, progress, limits);
  EndProgress(progress);
  WriteAtomically(csv, c.force, [&](std::ostream& os) {
    for (const auto& a : axes) os << a.key << ",";
    os << "hme_before,hme_after,gain,status\n";
    for (const auto& r : points) {
      for (double v : r.values) os << FormatDouble(v) << ",";
      std::string st = r.status;
      for (auto& ch : st)
        if (ch == ',' || ch == '\n') ch = ';';
      os << FormatDouble(r.hme_before) << "," << FormatDouble(r.hme_after) << ","
         << FormatDouble(r.gain) << "," << st << "\n";
    }
  });
  WriteAtomically(resolved, c.force, [&](std::ostream& os) {
    os << "# the resolved base scenario of this sweep; swept:";
    for (const auto& set : c.sets) os << " --set " << set;
    for (const auto& spec : c.samples) os << " --sample " << spec;
    if (!c.samples.empty()) os << " --count " << c.count << " --seed " << seed;
    os << "\n" << ScenarioToYaml(base);
  });
  folder.Keep();
  Plot("plot_sweep.py", {csv}, c.output_dir, {plot}, c.force, c.plot_format);
  out << "swept " << total << " points with " << c.threads << " thread(s); wrote " << csv << "\n";
  return 0;
}

}  // namespace xmr::app
