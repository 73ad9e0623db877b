// N = 5, double, 10^7 samples, same run: a plain stream that only reads the input and writes the
// output (the memory bound; on 1 and 2 threads), the paper's per-sample loop, the streaming
// compensator, the blocked (time-parallel) path on 1 and 2 threads with each kernel set, the
// blocked path's ratios to the stream and to the paper's loop timed back to back
// (BM_RatioToStream), and channels x threads (1, 4, 8 and 16 interleaved channels sharing the
// 10^7 samples, on 1 and 2 threads).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "xmrsim/common/parallel.h"
#include "xmrsim/compensator/batch/batch.h"
#include "xmrsim/compensator/lagging_domain.h"

namespace {

using namespace xmr::compensator;
constexpr size_t kSamples = 10'000'000;

LaggingDomainParams Params() {
  return {{1.4, 2.8, 4.2, 5.6, 7.0}, {0.04, 0.04, 0.04, 0.04, 0.04}, 360.0, {}};
}

const std::vector<double>& Input() {
  static const std::vector<double> v = [] {
    std::vector<double> y(kSamples);
    double pos = 0, dir = 1;
    for (size_t k = 0; k < kSamples; ++k) {
      if (k % 4000 == 0) dir = -dir;
      pos += dir * 0.05 * (1.0 + 0.5 * std::sin(0.001 * static_cast<double>(k)));
      y[k] = pos - 360.0 * std::floor(pos / 360.0);
    }
    return y;
  }();
  return v;
}

void Rate(benchmark::State& state) {
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(kSamples) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void StreamRange(const double* y, double* out, size_t k0, size_t k1) {
  for (size_t k = k0; k < k1; ++k) out[k] = y[k] + 1.0;
}

void BM_StreamOnly(benchmark::State& state) {  // reads y, writes out: the memory bound
  const auto& y = Input();
  std::vector<double> out(kSamples);
  const auto threads = static_cast<size_t>(state.range(0));
  for (auto _ : state) {
    xmr::ParallelFor(kSamples, static_cast<int>(threads),
                     [&](size_t a, size_t b) { StreamRange(y.data(), out.data(), a, b); });
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  Rate(state);
}

void PaperLoop(const std::vector<double>& y, std::vector<double>& out) {  // 1 thread, as published
  const auto p = Params();
  std::vector<double> D(p.phi.size(), y[0]);
  double prev = y[0];
  for (size_t k = 0; k < y.size(); ++k) {
    const double u = y[k];
    if (u - prev > 180)
      for (auto& d : D) d += 360;
    else if (u - prev < -180)
      for (auto& d : D) d -= 360;
    prev = u;
    double e = 0;
    for (size_t i = 0; i < D.size(); ++i) {
      D[i] = std::max(u - p.phi[i], std::min(u + p.phi[i], D[i]));
      e += p.w[i] * (D[i] - u);
    }
    double c = u - e;
    out[k] = c < 0 ? c + 360 : (c >= 360 ? c - 360 : c);
  }
}

void BM_PaperLoop(benchmark::State& state) {
  const auto& y = Input();
  std::vector<double> out(kSamples);
  for (auto _ : state) {
    PaperLoop(y, out);
    benchmark::DoNotOptimize(out.data());
  }
  Rate(state);
}

void BM_Streaming(benchmark::State& state) {
  const auto& y = Input();
  std::vector<double> out(kSamples);
  for (auto _ : state) {
    CompensateLog(Params(), CompensationMode::kFeedOutput, y, out, {});
    benchmark::DoNotOptimize(out.data());
  }
  Rate(state);
}

void BM_Blocked(benchmark::State& state) {  // range(1): LaneKernels (0 baseline, 1 AVX2, 2 AVX-512)
  const auto& y = Input();
  std::vector<double> out(kSamples);
  const auto want = static_cast<LaneKernels>(state.range(1));
  if (SupportedLaneKernels(want) != want) {
    state.SkipWithError("this processor lacks that instruction set");
    return;
  }
  for (auto _ : state) {
    CompensateLogBlocked(Params(), CompensationMode::kFeedOutput, y, out,
                         static_cast<int>(state.range(0)), 0, want);
    benchmark::DoNotOptimize(out.data());
  }
  Rate(state);
}

void BM_Channels(benchmark::State& state) {  // range(0) channels x 10^7 / range(0) samples
  const auto& y = Input();
  std::vector<double> out(kSamples);
  for (auto _ : state) {
    CompensateChannels(Params(), CompensationMode::kFeedOutput, y,
                       static_cast<size_t>(state.range(0)), out, static_cast<int>(state.range(1)));
    benchmark::DoNotOptimize(out.data());
  }
  Rate(state);
}

// The ratio itself, robust to the drift of a shared machine: every iteration times the plain
// stream, the blocked path and the paper's loop back to back on the same threads, and the
// counters are the ratios of the summed times.

void BM_RatioToStream(benchmark::State& state) {
  const auto& y = Input();
  std::vector<double> out(kSamples);
  const auto threads = static_cast<size_t>(state.range(0));
  using Clock = std::chrono::steady_clock;
  double t_stream = 0, t_blocked = 0, t_paper = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    xmr::ParallelFor(kSamples, static_cast<int>(threads),
                     [&](size_t a, size_t b) { StreamRange(y.data(), out.data(), a, b); });
    benchmark::ClobberMemory();
    auto t1 = Clock::now();
    CompensateLogBlocked(Params(), CompensationMode::kFeedOutput, y, out,
                         static_cast<int>(threads));
    benchmark::ClobberMemory();
    auto t2 = Clock::now();
    PaperLoop(y, out);
    benchmark::ClobberMemory();
    auto t3 = Clock::now();
    t_stream += std::chrono::duration<double>(t1 - t0).count();
    t_blocked += std::chrono::duration<double>(t2 - t1).count();
    t_paper += std::chrono::duration<double>(t3 - t2).count();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t1).count());
  }
  state.counters["blocked_over_stream"] = t_blocked / t_stream;
  state.counters["paper_over_blocked"] = t_paper / t_blocked;
  Rate(state);
}

BENCHMARK(BM_StreamOnly)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PaperLoop)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Streaming)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Blocked)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->ArgNames({"threads", "kernels"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RatioToStream)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();
BENCHMARK(BM_Channels)
    ->ArgsProduct({{1, 4, 8, 16}, {1, 2}})
    ->ArgNames({"channels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
