// End to end (simulate, calibrate, compensate, HME) on one core, in seconds and samples per
// second: amr_default (the built-in default: the AMR strips' edge-domain film), tmr_default,
// rotating_amr (the same film in a uniform rotating field) and amr_edge_strip (amr_default with
// the position model); the simulation alone with 1 and 2 grain threads; the
// ratios of the reference solver's end to end to the fast one and of amr_edge_strip's strips
// each solving their own end cells to sharing them, timed back to back in the same run; and
// the sweep's scaling from 1 to 2 threads on the same 4-point grid.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "tests/support/hard_fraction_film.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/encoder.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"

namespace {

using namespace xmr::sim;
using xmr::app::RunSweep;
using xmr::app::SweepCommand;

const char* kNames[] = {"amr_default", "tmr_default", "rotating_amr", "amr_edge_strip"};

Scenario Shipped(int i) {
  if (i == 0) return DefaultScenario();
  return xmr::io::LoadScenario(std::string(XMR_SOURCE_DIR) + "/scenarios/" + kNames[i] + ".yaml");
}

size_t RunOnce(const Scenario& s, const SimulateOptions& o) {
  Simulation sim = Simulate(s, o);
  const RunReport r = CalibrateAndCompensate(&sim);
  benchmark::DoNotOptimize(r.gain);
  return sim.calibration.x_deg.size() + sim.validation.x_deg.size();
}

void SampleRate(benchmark::State& state, size_t samples) {
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(samples * state.iterations()), benchmark::Counter::kIsRate);
}

void BM_EndToEnd(benchmark::State& state) {  // range(0): scenario
  const Scenario s = Shipped(static_cast<int>(state.range(0)));
  state.SetLabel(kNames[state.range(0)]);
  size_t samples = 0;
  for (auto _ : state) samples = RunOnce(s, {});
  SampleRate(state, samples);
}

void BM_SimulateOnly(benchmark::State& state) {  // amr_default; range(0): grain threads
  const Scenario s = DefaultScenario();
  SimulateOptions o;
  o.encoder.threads = static_cast<int>(state.range(0));
  size_t samples = 0;
  for (auto _ : state) {
    const Simulation sim = Simulate(s, o);
    samples = sim.calibration.x_deg.size() + sim.validation.x_deg.size();
    benchmark::DoNotOptimize(sim.validation.y_deg.data());
  }
  SampleRate(state, samples);
}

// End to end with `baseline` and then the default options, back to back in every iteration (a
// ratio robust to the drift of a shared machine); the iteration's time is the default's.
// Returns the baseline's total time over the default's, and the baseline's mean [s].
std::pair<double, double> BaselineOverDefault(benchmark::State& state, const Scenario& s,
                                              const SimulateOptions& baseline) {
  using Clock = std::chrono::steady_clock;
  double t_base = 0, t_default = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    RunOnce(s, baseline);
    const auto t1 = Clock::now();
    RunOnce(s, {});
    const auto t2 = Clock::now();
    t_base += std::chrono::duration<double>(t1 - t0).count();
    t_default += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t1).count());
  }
  return {t_base / t_default, t_base / static_cast<double>(state.iterations())};
}

void BM_ReferenceOverFast(benchmark::State& state) {  // amr_default end to end, one core
  SimulateOptions ref;
  ref.encoder.reference_solver = true;
  const auto [ratio, t_ref] = BaselineOverDefault(state, DefaultScenario(), ref);
  state.counters["reference_s"] = t_ref;
  state.counters["reference_over_fast"] = ratio;
}

// amr_edge_strip end to end, one core: each strip solving its own end cells against the four
// sharing one set (the same film; sim/encoder.h).
void BM_OwnOverSharedEndCells(benchmark::State& state) {
  SimulateOptions own;
  own.share_end_cells = false;
  const auto [ratio, t_own] = BaselineOverDefault(state, Shipped(3), own);
  state.counters["own_s"] = t_own;
  state.counters["own_over_shared"] = ratio;
}

void BM_Sweep(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "xmr_sweep_bench";
  fs::create_directories(dir);
  const std::string scenario = (dir / "s.yaml").string();
  { std::ofstream(scenario) << "name: bench\n"; }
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

// Film models per sample (issue 15), the simulation alone on one core, each against the
// quasi-static Stoner-Wohlfarth film of amr_default timed first in the same run: per sample and
// per grain-sample (the Jiles-Atherton film is one magnetization vector per film).
double g_qs_us_per_sample = 0, g_qs_us_per_grain_sample = 0;  // the baseline of this run
void BM_FilmModel(benchmark::State& state) {
  static const char* kLabels[] = {"stoner_wohlfarth quasi_static (amr_default's strips)",
                                  "stoner_wohlfarth llg (a film of 16 + 16 grains)",
                                  "jiles_atherton isotropic (amr_jiles_atherton, Ku = 0)",
                                  "jiles_atherton anisotropic (amr_jiles_atherton)",
                                  "stoner_wohlfarth llg, every grain-sample integrated "
                                  "(film.llg_adiabatic_ratio 0)",
                                  "stoner_wohlfarth quasi_static with wall motion (amr_default, "
                                  "film.wall_propagation_mT 0.056)"};
  const int which = static_cast<int>(state.range(0));
  Scenario s = which <= 1 || which >= 4
                   ? DefaultScenario()
                   : xmr::io::LoadScenario(std::string(XMR_SOURCE_DIR) +
                                           "/scenarios/amr_jiles_atherton.yaml");
  if (which == 1 || which == 4) {  // LLG integrates drawn grains: the hard-fraction film
    xmr::testing::UseHardFractionFilm(&s);
    SetScenarioValue(&s, "film.hard_grains", 16);
    SetScenarioValue(&s, "film.grains", 16);
    s.solver = FilmSolver::kLlg;
    if (which == 4) s.llg_adiabatic_ratio = 0;  // the baseline of the adiabatic shortcut
  }
  if (which == 2) SetScenarioValue(&s, "film.jiles_atherton.ku_J_per_m3", 0);
  if (which == 5) SetScenarioValue(&s, "film.wall_propagation_mT", 0.056);
  state.SetLabel(kLabels[which]);
  size_t samples = 0;
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const Simulation sim = Simulate(s, {});
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    seconds += dt;
    samples = sim.calibration.x_deg.size() + sim.validation.x_deg.size();
    benchmark::DoNotOptimize(sim.validation.y_deg.data());
  }
  const double per_sample = 1e6 * seconds / static_cast<double>(state.iterations() * samples);
  // Magnetization vectors per sample: the grains of every film (a Jiles-Atherton film is one).
  const double vectors = s.film_model == FilmModel::kJilesAtherton
                             ? static_cast<double>(EncoderModel(s).films())
                             : static_cast<double>(EncoderModel(s).grains());
  state.counters["vectors"] = vectors;
  const double per_grain = per_sample / vectors;
  if (which == 0) {
    g_qs_us_per_sample = per_sample;
    g_qs_us_per_grain_sample = per_grain;
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["us_per_sample"] = per_sample;
  state.counters["us_per_grain_sample"] = per_grain;
  if (g_qs_us_per_sample > 0) {
    state.counters["per_sample_over_qs"] = per_sample / g_qs_us_per_sample;
    state.counters["per_grain_sample_over_qs"] = per_grain / g_qs_us_per_grain_sample;
  }
}

BENCHMARK(BM_FilmModel)
    ->DenseRange(0, 5)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseManualTime();
BENCHMARK(BM_EndToEnd)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimulateOnly)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_ReferenceOverFast)->Unit(benchmark::kMillisecond)->Iterations(2)->UseManualTime();
BENCHMARK(BM_OwnOverSharedEndCells)->Unit(benchmark::kMillisecond)->Iterations(3)->UseManualTime();
BENCHMARK(BM_Sweep)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
