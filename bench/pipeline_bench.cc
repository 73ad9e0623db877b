// End to end: amr_default (simulate, calibrate, compensate, HME) in seconds and samples per
// second; and the sweep's scaling from 1 to 2 threads on the same 4-point grid, same run.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/commands.h"
#include "sim/pipeline.h"
#include "sim/scenario.h"

namespace {

using namespace xmr::sim;
using xmr::app::RunSweep;
using xmr::app::SweepCommand;

void BM_AmrDefaultEndToEnd(benchmark::State& state) {
  const Scenario s = DefaultScenario();
  size_t samples = 0;
  for (auto _ : state) {
    Simulation sim = Simulate(s);
    const RunReport r = CalibrateAndCompensate(&sim);
    benchmark::DoNotOptimize(r.gain);
    samples = sim.calibration.x_deg.size() + sim.validation.x_deg.size();
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(samples * state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Sweep(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "xmr_sweep_bench";
  fs::create_directories(dir);
  const std::string scenario = (dir / "s.yaml").string();
  { std::ofstream(scenario) << "name: bench\nfilm:\n  hard_grains: 512\n"; }
  for (auto _ : state) {
    SweepCommand c;
    c.scenario = scenario;
    c.sets = {"scale.distance_mm=0.8:1.4:4"};
    c.threads = static_cast<int>(state.range(0));
    c.output_dir = (dir / ("out" + std::to_string(c.threads))).string();
    c.force = true;
    c.progress = false;
    std::ostringstream out;
    RunSweep(c, out);
  }
  state.counters["points_per_s"] = benchmark::Counter(4.0 * static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
}

BENCHMARK(BM_AmrDefaultEndToEnd)->Unit(benchmark::kSecond)->Iterations(3);
BENCHMARK(BM_Sweep)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
