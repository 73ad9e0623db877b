// Grain-steps per second of a 64-grain film following a rotating field for 10^4 steps:
// the quasi-static solver against LLG through CVODE, in the same run.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>

#include "tests/support/amr_sensor.h"
#include "xmrsim/common/constants.h"
#include "xmrsim/dynamics/film_dynamics.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"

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
// field at 1.3 mm (about 11 mT), quasi-static: the fast solver at each kernel level (range(0):
// 0 baseline, 1 AVX2, 2 AVX-512) and the reference solver it replaced.
Eigen::Vector2d SensorField(int k) {
  const double h = 11e-3 / kMu0, phi = 2 * M_PI * 10.0 * k / kSteps;
  return h * Eigen::Vector2d(std::cos(phi), std::sin(phi));
}

template <class Solver>
void RunSensorFilm(Solver& qs) {
  qs.Reset(0.0);
  for (int k = 0; k < kSteps; ++k) benchmark::DoNotOptimize(qs.Step(SensorField(k)));
}

void GrainRate(benchmark::State& state, int grains) {
  state.counters["grain_steps_per_s"] = benchmark::Counter(
      static_cast<double>(grains) * kSteps * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}

void BM_QuasiStaticAmrSensorFilm(benchmark::State& state) {
  const auto sensor = xmr::testing::TypicalAmrSensor();
  const sensor::SwFilm film(sensor.film);
  const auto level = static_cast<xmr::SimdLevel>(state.range(0));
  if (xmr::SupportedSimd(level) != level) {
    state.SkipWithError("kernel level not supported on this processor");
    return;
  }
  sensor::QuasiStaticSolver qs(film, level);
  for (auto _ : state) RunSensorFilm(qs);
  GrainRate(state, film.size());
}

void BM_ReferenceQuasiStaticAmrSensorFilm(benchmark::State& state) {
  const auto sensor = xmr::testing::TypicalAmrSensor();
  const sensor::SwFilm film(sensor.film);
  sensor::ReferenceQuasiStaticSolver qs(film);
  for (auto _ : state) RunSensorFilm(qs);
  GrainRate(state, film.size());
}

// A ratio robust to the drift of a shared machine: every iteration times the baseline and the
// candidate back to back; the iteration's time is the candidate's. Returns baseline / candidate.
template <class Baseline, class Candidate>
double BackToBack(benchmark::State& state, Baseline&& baseline, Candidate&& candidate) {
  using Clock = std::chrono::steady_clock;
  double t_base = 0, t_cand = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    baseline();
    const auto t1 = Clock::now();
    candidate();
    const auto t2 = Clock::now();
    t_base += std::chrono::duration<double>(t1 - t0).count();
    t_cand += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t1).count());
  }
  return t_base / t_cand;
}

// The reference and the fast solver (widest kernels, one core) on the same film and fields.
void BM_FastOverReference(benchmark::State& state) {
  const auto sensor = xmr::testing::TypicalAmrSensor();
  const sensor::SwFilm film(sensor.film);
  sensor::QuasiStaticSolver fast(film);
  sensor::ReferenceQuasiStaticSolver ref(film);
  state.counters["reference_over_fast"] = BackToBack(
      state, [&] { RunSensorFilm(ref); }, [&] { RunSensorFilm(fast); });
  state.counters["kernels"] = static_cast<double>(fast.level());
}

// The predicted warm start (sw_relax.h) against the plain one on the same film and fields:
// amr_edge_strip's film (20 um x 30 nm x 100 um permalloy strip, rounded ends, 64 x (3 x 3 + 16) =
// 1,600 edge-quadrature grains) in a 2 mT field turning 1 deg per sample, the calibration sweep's
// step at a 2 mm pole, three turns forwards and three back.
sensor::FilmOptions EdgeStripFilm() {
  sensor::FilmOptions o;
  o.ensemble = sensor::Ensemble::kEdgeQuadrature;
  o.ends = sensor::StripEnds::kRounded;
  o.hk_median_A_per_m = 0.5e-3 / kMu0;
  o.window_lo_A_per_m = 1.5e-3 / kMu0;  // the window of the field met (2 mT), with a margin
  o.window_hi_A_per_m = 5e-3 / kMu0;
  return o;
}

Eigen::Vector2d EdgeStripField(int k) {
  constexpr int kTurn = 360;
  const int j = k < 3 * kTurn ? k : 6 * kTurn - k;
  const double phi = 2 * M_PI * j / kTurn, h = 2e-3 / kMu0;
  return h * Eigen::Vector2d(std::cos(phi), std::sin(phi));
}

void BM_PredictedOverPlainStart(benchmark::State& state) {
  const sensor::SwFilm film(EdgeStripFilm());
  sensor::QuasiStaticSolver predicted(film), plain(film);
  plain.set_predicted_start(false);
  auto run = [](sensor::QuasiStaticSolver& qs) {
    qs.Reset(0.0);
    for (int k = 0; k < 6 * 360; ++k) benchmark::DoNotOptimize(qs.Step(EdgeStripField(k)));
  };
  state.counters["plain_over_predicted"] = BackToBack(
      state, [&] { run(plain); }, [&] { run(predicted); });
  state.counters["grains"] = film.size();
}

BENCHMARK(BM_QuasiStatic)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QuasiStaticAmrSensorFilm)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("kernels")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceQuasiStaticAmrSensorFilm)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_FastOverReference)->Unit(benchmark::kMillisecond)->Iterations(3)->UseManualTime();
BENCHMARK(BM_PredictedOverPlainStart)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5)
    ->UseManualTime();
BENCHMARK(BM_Llg)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
