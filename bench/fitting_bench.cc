// Refinement time for 10^5 samples (a sweep and a validation run of a known model with
// harmonics), N = 5 and N = 16, against one evaluation of the objective in the same run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/fitting/refine.h"
#include "xmrsim/sim/motion.h"

namespace {

using namespace xmr;

std::vector<fitting::Trace> Data() {
  compensator::LaggingDomainParams truth{{1.0, 2.5, 4.5, 7.0}, {0.05, 0.04, 0.03, 0.02}, 360.0, {}};
  std::vector<fitting::Trace> traces;
  for (const auto& xu : {sim::CalibrationSweep(1440, 720, 1440, 0.02),
                         sim::ValidationRun(720, 1440, 0.02, 10, 60, 5)}) {
    compensator::LaggingDomainModel<double> m(truth);
    fitting::Trace t;
    m.ResetNeutral(compensator::WrapPositive(xu[0], 360.0));
    for (size_t k = 0; k < xu.size() && t.x.size() < 50000; ++k) {
      const double x = compensator::WrapPositive(xu[k], 360.0);
      const double e = k ? m.Update(x) : 0.0;
      t.x.push_back(x);
      t.y.push_back(compensator::WrapPositive(x + e + 0.5 * std::sin(2 * x * M_PI / 180), 360.0));
    }
    traces.push_back(t);
  }
  return traces;
}

compensator::LaggingDomainParams Start(int n) {
  compensator::LaggingDomainParams p{{}, {}, 360.0, {}};
  for (int i = 1; i <= n; ++i) {
    p.phi.push_back(i * 16.0 / (2.0 * n));
    p.w.push_back(0.12 / n);
  }
  return p;
}

void BM_Refine(benchmark::State& state) {
  static const auto traces = Data();
  const auto start = Start(static_cast<int>(state.range(0)));
  fitting::RefineOptions o;
  o.input = compensator::ModelInput::kReference;
  int iterations = 0;
  for (auto _ : state) {
    const auto r = fitting::Refine(start, traces, o);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.final_cost);
  }
  state.counters["samples"] = static_cast<double>(traces[0].x.size() + traces[1].x.size());
  state.counters["ceres_iterations"] = iterations;
}

void BM_Objective(benchmark::State& state) {
  static const auto traces = Data();
  const auto start = Start(static_cast<int>(state.range(0)));
  fitting::RefineOptions o;
  o.input = compensator::ModelInput::kReference;
  for (auto _ : state) benchmark::DoNotOptimize(fitting::Objective(start, traces, o));
}

BENCHMARK(BM_Objective)->Arg(5)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine)->Arg(5)->Arg(16)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
