// Grain-steps per second of a 64-grain film following a rotating field for 10^4 steps:
// the quasi-static solver against LLG through CVODE, in the same run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "common/constants.h"
#include "dynamics/film_dynamics.h"
#include "sensor/stoner_wohlfarth.h"
#include "tests/support/amr_sensor.h"

namespace {

using namespace xmr;

constexpr int kSteps = 10000;

sensor::FilmOptions Film() {
  sensor::FilmOptions o;
  o.grains = 64;
  o.hk_median_A_per_m = 400;
  return o;
}

Eigen::Vector2d Field(int k) {  // 2 H_K rotating, 10 turns over the run
  const double phi = 2 * M_PI * 10.0 * k / kSteps;
  return 800.0 * Eigen::Vector2d(std::cos(phi), std::sin(phi));
}

void BM_QuasiStatic(benchmark::State& state) {
  const sensor::SwFilm film(Film());
  sensor::QuasiStaticSolver qs(film);
  for (auto _ : state) {
    qs.Reset(0.0);
    for (int k = 0; k < kSteps; ++k) benchmark::DoNotOptimize(qs.Step(Field(k)));
  }
  state.counters["grain_steps_per_s"] = benchmark::Counter(
      64.0 * kSteps * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Llg(benchmark::State& state) {
  const sensor::SwFilm film(Film());
  xmr::dynamics::FieldSchedule s;
  // 10 turns in 1 ms: a 10 kHz field rotation, a fast encoder.
  for (int k = 0; k <= kSteps; ++k) {
    s.t_s.push_back(1e-3 * k / kSteps);
    const auto h = Field(k);
    s.h_A_per_m.emplace_back(h.x(), h.y(), 0.0);
  }
  const std::vector<Eigen::Vector3d> m0(64, Eigen::Vector3d(1, 0, 0));
  long steps = 0;
  for (auto _ : state) {
    auto tr = xmr::dynamics::IntegrateLlg(film, s, m0);
    steps = tr.stats.steps;
    benchmark::DoNotOptimize(tr.m.data());
  }
  state.counters["grain_steps_per_s"] = benchmark::Counter(
      64.0 * kSteps * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["cvode_steps"] = static_cast<double>(steps);
}

// The typical AMR sensor's film (amr_default: 16 soft grains and 1024 hard ones) in the scale's
// field at 1.3 mm (about 11 mT), quasi-static.
void BM_QuasiStaticAmrSensorFilm(benchmark::State& state) {
  const auto sensor = xmr::testing::TypicalAmrSensor();
  const sensor::SwFilm film(sensor.film);
  sensor::QuasiStaticSolver qs(film);
  const double h = 11e-3 / kMu0;
  for (auto _ : state) {
    qs.Reset(0.0);
    for (int k = 0; k < kSteps; ++k) {
      const double phi = 2 * M_PI * 10.0 * k / kSteps;
      benchmark::DoNotOptimize(qs.Step(h * Eigen::Vector2d(std::cos(phi), std::sin(phi))));
    }
  }
  state.counters["grain_steps_per_s"] = benchmark::Counter(
      static_cast<double>(film.size()) * kSteps * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}

BENCHMARK(BM_QuasiStatic)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QuasiStaticAmrSensorFilm)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Llg)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
