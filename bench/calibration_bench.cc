// Calibration time: the whole-sweep fit (the default) against the paper's segment method in the
// same run, for sweeps of 10^4 and 10^5 samples and N = 4 and 8, L detected. The sweep is a
// known Lagging-domain model with common-mode harmonics of one and two periods and noise.
// BM_AutoDomains: the automatic choice of N against the fixed N it starts from.
#include <benchmark/benchmark.h>

#include <cmath>

#include "xmrsim/common/constants.h"
#include "xmrsim/common/random.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/calibration.h"
#include "xmrsim/sim/motion.h"

namespace {

using namespace xmr;
namespace cmp = xmr::compensator;

struct Sweep {
  std::vector<double> x, y;
};

// Six periods down, turn, six up; `samples` in all.
Sweep MakeSweep(size_t samples) {
  const double span = 6 * 360.0, step = 2 * span / static_cast<double>(samples - 1);
  const std::vector<double> xu = sim::CalibrationSweep(7 * 360.0, 360.0, 7 * 360.0, step);
  const cmp::LaggingDomainParams truth{{3, 6, 9, 12}, {0.05, 0.04, 0.03, 0.02}, 360.0, {}};
  cmp::LaggingDomainModel<double> m(truth);
  m.ResetNeutral(xu.front());
  const std::vector<double> f = cmp::ApplyForward(m, xu);
  GaussianSource noise(3);
  Sweep s;
  for (size_t k = 0; k < xu.size(); ++k) {
    const double r = xu[k] * kDegToRad;
    s.x.push_back(cmp::WrapPositive(xu[k], 360.0));
    s.y.push_back(cmp::WrapPositive(
        f[k] + 0.5 * std::sin(2 * r) + 0.5 * std::sin(0.5 * r) + 0.002 * noise.Next(), 360.0));
  }
  return s;
}

void Calibrate(benchmark::State& state, cmp::CalibrationMethod method) {
  const Sweep s = MakeSweep(static_cast<size_t>(state.range(0)));
  cmp::CalibrationOptions o;
  o.method = method;
  o.num_domains = static_cast<int>(state.range(1));
  o.input = cmp::ModelInput::kReference;
  o.common_mode_periods = 2;
  o.min_self_check_gain = -1e9;
  double length = 0;
  bool ok = false;
  for (auto _ : state) {
    const auto c = cmp::Calibrate(s.x, s.y, o);
    ok = c.success;
    length = c.length;
    benchmark::DoNotOptimize(c.params.w.data());
  }
  state.counters["samples"] = static_cast<double>(s.x.size());
  state.counters["L_deg"] = length;
  state.counters["ok"] = ok;
}

// N chosen by the data (num_domains = 0) against the fixed N = 5 it starts from, on the same
// sweep in the same run: the ratio of the two is the cost of the automatic order.
void BM_AutoDomains(benchmark::State& state) {
  const Sweep s = MakeSweep(static_cast<size_t>(state.range(0)));
  cmp::CalibrationOptions o;
  o.num_domains = static_cast<int>(state.range(1));
  o.input = cmp::ModelInput::kReference;
  o.common_mode_periods = 2;
  o.min_self_check_gain = -1e9;
  int chosen = 0;
  for (auto _ : state) {
    const auto c = cmp::Calibrate(s.x, s.y, o);
    chosen = c.params.num_domains();
    benchmark::DoNotOptimize(c.params.w.data());
  }
  state.counters["N"] = chosen;
}

void BM_WholeSweep(benchmark::State& state) {
  Calibrate(state, cmp::CalibrationMethod::kWholeSweep);
}
void BM_Paper(benchmark::State& state) { Calibrate(state, cmp::CalibrationMethod::kPaper); }

BENCHMARK(BM_WholeSweep)->ArgsProduct({{10000, 100000}, {4, 8}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Paper)->ArgsProduct({{10000, 100000}, {4, 8}})->Unit(benchmark::kMillisecond);
// {samples, N}: N = 0 is auto, 5 the fixed N it starts from.
BENCHMARK(BM_AutoDomains)->ArgsProduct({{100000}, {5, 0}})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
