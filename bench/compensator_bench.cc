// Nanoseconds per sample of the streaming compensator (N = 1, 5, 16, 64; float and double) on
// 10^7 samples, against a plain loop of the paper's equations (absolute form, eq. 1-2) in the same
// run; and of the scheduled compensator, its schedule held or moving every sample. BM_Hme: the
// HME of a compensated log (its passes compared at every sample position) against compensating
// the same log (BM_CompensateLog), at 10^5 and 10^6 samples: the ratio, and its scaling.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/compensator/schedule.h"

namespace {

using xmr::compensator::CompensationMode;
using xmr::compensator::Compensator;
using xmr::compensator::LaggingDomainParams;

constexpr size_t kSamples = 10'000'000;

LaggingDomainParams Params(int n) {
  LaggingDomainParams p;
  p.period = 360.0;
  for (int i = 1; i <= n; ++i) {
    p.phi.push_back(i * 14.0 / (2.0 * n));
    p.w.push_back(0.2 / n);
  }
  return p;
}

template <typename T>
const std::vector<T>& Input() {
  static const std::vector<T> v = [] {
    std::vector<T> y(kSamples);
    double pos = 0, dir = 1;
    for (size_t k = 0; k < kSamples; ++k) {
      if (k % 4000 == 0) dir = -dir;
      pos += dir * 0.05 * (1.0 + 0.5 * std::sin(0.001 * k));
      y[k] = static_cast<T>(pos - 360.0 * std::floor(pos / 360.0));
    }
    return y;
  }();
  return v;
}

template <typename T>
void BM_Compensator(benchmark::State& state) {
  const auto p = Params(static_cast<int>(state.range(0)));
  const auto& y = Input<T>();
  std::vector<T> out(kSamples);
  for (auto _ : state) {
    Compensator<T> c(p, CompensationMode::kFeedOutput);
    c.ResetNeutral(y[0]);
    for (size_t k = 0; k < kSamples; ++k) out[k] = c.Compensate(y[k]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(kSamples) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Baseline: the paper's equations in absolute form with explicit wrap handling (all domains move
// by one period when the input wraps), written plainly.
template <typename T>
void BM_PaperLoop(benchmark::State& state) {
  const auto p = Params(static_cast<int>(state.range(0)));
  const auto& y = Input<T>();
  const size_t n = p.phi.size();
  std::vector<T> phi(p.phi.begin(), p.phi.end()), w(p.w.begin(), p.w.end()), D(n);
  std::vector<T> out(kSamples);
  const T period = 360;
  for (auto _ : state) {
    std::fill(D.begin(), D.end(), y[0]);
    T prev = y[0];
    for (size_t k = 0; k < kSamples; ++k) {
      const T u = y[k];
      if (u - prev > period / 2)
        for (auto& d : D) d += period;
      else if (u - prev < -period / 2)
        for (auto& d : D) d -= period;
      prev = u;
      T e = 0;
      for (size_t i = 0; i < n; ++i) {
        D[i] = std::max(u - phi[i], std::min(u + phi[i], D[i]));
        e += w[i] * (D[i] - u);
      }
      T c = u - e;
      if (c < 0)
        c += period;
      else if (c >= period)
        c -= period;
      out[k] = c;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(kSamples) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The scheduled compensator (compensator/schedule.h, 3 sets, geometric): with the schedule held
// (a fixed install: no interpolation after the first sample) and moving every sample (a field
// channel under runout: interpolation and clamp each sample), against BM_Compensator.
template <typename T>
void BM_ScheduledCompensator(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool moving = state.range(1) != 0;
  xmr::compensator::ScheduledParams p;
  p.variable = "distance";
  p.values = {0.4, 0.8, 1.2};
  for (double f : {0.5, 1.0, 2.0}) {
    LaggingDomainParams s = Params(n);
    for (auto& w : s.w) w *= f;
    for (auto& phi : s.phi) phi *= 0.8 + 0.2 * f;
    p.sets.push_back(s);
  }
  const auto& y = Input<T>();
  std::vector<double> s(kSamples);
  for (size_t k = 0; k < kSamples; ++k) s[k] = moving ? 0.8 + 0.3 * std::sin(1e-4 * k) : 0.7;
  std::vector<T> out(kSamples);
  for (auto _ : state) {
    xmr::compensator::ScheduledCompensator<T> c(p);
    c.ResetNeutral(y[0], s[0]);
    for (size_t k = 0; k < kSamples; ++k) out[k] = c.Compensate(y[k], s[k]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(kSamples) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// A log of n samples with a reversal every 4000 (the reference and a lagging output).
struct HmeLog {
  std::vector<double> x, y;
};
const HmeLog& LogOf(size_t n) {
  static std::vector<std::pair<size_t, HmeLog>> cache;
  for (const auto& [m, l] : cache)
    if (m == n) return l;
  HmeLog l;
  const auto& in = Input<double>();
  l.x.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
  l.y.resize(n);
  xmr::compensator::CompensateLog(Params(5), CompensationMode::kFeedOutput, l.x, l.y, {});
  cache.emplace_back(n, std::move(l));
  return cache.back().second;
}

void BM_Hme(benchmark::State& state) {
  const HmeLog& l = LogOf(static_cast<size_t>(state.range(0)));
  for (auto _ : state) {
    const auto r = xmr::compensator::ComputeHme(l.x, l.y, {});
    benchmark::DoNotOptimize(r.hme);
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(l.x.size()) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_CompensateLog(benchmark::State& state) {
  const HmeLog& l = LogOf(static_cast<size_t>(state.range(0)));
  std::vector<double> out(l.x.size());
  for (auto _ : state) {
    xmr::compensator::CompensateLog(Params(5), CompensationMode::kFeedOutput, l.y, out, {});
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(l.x.size()) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Hme)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CompensateLog)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

#define XMR_ARGS ->Arg(1)->Arg(5)->Arg(16)->Arg(64)->Unit(benchmark::kMillisecond)->MinTime(0.5)
BENCHMARK(BM_PaperLoop<double>) XMR_ARGS;
BENCHMARK(BM_Compensator<double>) XMR_ARGS;
BENCHMARK(BM_PaperLoop<float>) XMR_ARGS;
BENCHMARK(BM_Compensator<float>) XMR_ARGS;
BENCHMARK(BM_ScheduledCompensator<double>)
    ->Args({5, 0})
    ->Args({5, 1})
    ->Args({16, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK(BM_ScheduledCompensator<float>)
    ->Args({5, 0})
    ->Args({5, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
