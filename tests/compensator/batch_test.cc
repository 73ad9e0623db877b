// Batch paths against the plain per-sample path (CompensateLog): the same bits.
#include "xmrsim/compensator/batch/batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "tests/support/fixtures.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/sim/motion.h"

namespace xmr::compensator {
namespace {

std::vector<double> Log(uint64_t seed, double span = 3600) {
  auto x = sim::ValidationRun(0, span, 0.9, 3, 300, seed);
  for (auto& v : x) v = WrapPositive(v, 360.0);
  return x;
}

double WorstDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double w = 0;
  for (size_t k = 0; k < a.size(); ++k)
    w = std::max(w, std::abs(WrapSymmetric(a[k] - b[k], 360.0)));
  return w;
}

// A long random walk: runs of random length and speed in either direction, wrapped when the
// period is > 0. `travel` scales the runs: with small values the input covers 2 phi only slowly,
// so the windows grow and some blocks chain their predecessor's whole map. travel == 0 gives a
// vibration of +-2 about 100 instead, whose range never lets the play forget its start (2 phi > 4
// for every lag but the smallest): every block then depends on all before it.
std::vector<double> RandomWalk(size_t n, double period, double travel, uint64_t seed) {
  std::mt19937_64 rng(seed);
  if (travel == 0) {
    std::uniform_real_distribution<double> jitter(-0.01, 0.01);
    std::vector<double> y(n);
    for (size_t k = 0; k < n; ++k)
      y[k] = 100 + 1.99 * std::sin(0.003 * static_cast<double>(k) + static_cast<double>(seed)) +
             jitter(rng);
    return y;
  }
  std::uniform_real_distribution<double> speed(0.01, 0.3), run(0.2, 1.0);
  std::vector<double> y(n);
  double pos = 100, dir = 1;
  size_t left = 0;
  double v = 0;
  for (size_t k = 0; k < n; ++k) {
    if (left == 0) {
      dir = -dir;
      v = speed(rng);
      left = static_cast<size_t>(travel * run(rng) / v) + 1;
    }
    --left;
    pos += dir * v;
    y[k] = period > 0 ? WrapPositive(pos, period) : pos;
  }
  return y;
}

LaggingDomainParams Domains(size_t n, double period) {  // ascending lags, sum of weights 0.3
  LaggingDomainParams p;
  p.period = period;
  for (size_t i = 1; i <= n; ++i) {
    p.phi.push_back(1.5 * static_cast<double>(i));
    p.w.push_back(0.3 / static_cast<double>(n));
  }
  return p;
}

constexpr LaneKernels kKernels[] = {LaneKernels::kBaseline, LaneKernels::kAvx2,
                                    LaneKernels::kAvx512};

TEST(Batch, KernelsResolveToWhatTheProcessorHas) {
  EXPECT_EQ(SupportedLaneKernels(LaneKernels::kBaseline), LaneKernels::kBaseline);
  const auto widest = SupportedLaneKernels(LaneKernels::kAvx512);
  EXPECT_LE(static_cast<int>(SupportedLaneKernels(LaneKernels::kAvx2)), static_cast<int>(widest));
#if XMR_X86_KERNELS  // GCC on x86-64 (common/simd.h); clang 14 knows no "x86-64-v4" here
  EXPECT_EQ(widest == LaneKernels::kAvx512, __builtin_cpu_supports("x86-64-v4") != 0);
#endif
  std::cout << "lane kernels here: " << static_cast<int>(widest)
            << " (0 baseline, 1 AVX2, 2 AVX-512)\n";
}

TEST(Batch, BlockedLogAgreesWithThePerSamplePath) {
  const auto p = testing::TypicalTruth();
  const auto y = Log(1);
  std::vector<double> ref(y.size()), out(y.size());
  for (auto mode : {CompensationMode::kFeedOutput, CompensationMode::kInverse}) {
    CompensateLog(p, mode, y, ref, {});
    for (int threads : {1, 2, 3}) {
      for (size_t block :
           {size_t{0}, size_t{1}, size_t{7}, size_t{1000}, size_t{8192}, y.size() + 5}) {
        CompensateLogBlocked(p, mode, y, out, threads, block);
        EXPECT_EQ(WorstDiff(out, ref), 0.0) << "threads " << threads << ", block " << block;
      }
    }
  }
}

// Long logs through the 8-lane kernels: the unrolled domain counts and the generic one, with and
// without wrapping, long one-way runs (windows collapse) and short ones (block maps chained).
TEST(Batch, BlockedLongLogsAgreeWithThePerSamplePath) {
  for (const double period : {360.0, 0.0}) {
    for (const size_t nd : {size_t{1}, size_t{5}, size_t{11}}) {
      const auto p = Domains(nd, period);
      for (const double travel : {60.0, 4.0, 0.0}) {
        const auto y = RandomWalk(300'007, period, travel, 7 + nd);
        std::vector<double> ref(y.size()), out(y.size());
        for (auto mode : {CompensationMode::kFeedOutput, CompensationMode::kInverse}) {
          CompensateLog(p, mode, y, ref, {});
          for (int threads : {1, 2, 3}) {
            for (size_t block : {size_t{0}, size_t{4097}}) {
              std::vector<double> first;
              for (auto kernels : kKernels) {
                std::fill(out.begin(), out.end(), -1.0);
                CompensateLogBlocked(p, mode, y, out, threads, block, kernels);
                EXPECT_EQ(WorstDiff(out, ref), 0.0)
                    << "period " << period << ", N " << nd << ", travel " << travel << ", threads "
                    << threads << ", block " << block << ", kernels " << static_cast<int>(kernels);
                // Every instruction set: the same bits.
                if (first.empty()) first = out;
                EXPECT_TRUE(out == first) << "kernels " << static_cast<int>(kernels);
              }
            }
          }
        }
      }
    }
  }
}

// A start moving up or down (InitialState): the blocked path gives the per-sample path's bits,
// including the blocks whose state chains from the first one (travel 0: never forgotten).
TEST(Batch, BlockedLogStartsInTheGivenStateAsThePerSamplePath) {
  const auto p = Domains(5, 360.0);
  for (const double travel : {60.0, 0.0}) {
    const auto y = RandomWalk(200'003, 360.0, travel, 31);
    for (auto start : {InitialState::kUp, InitialState::kDown, InitialState::kNeutral}) {
      for (auto mode : {CompensationMode::kFeedOutput, CompensationMode::kInverse}) {
        std::vector<double> ref(y.size()), out(y.size()), neutral(y.size());
        CompensateLog(p, mode, y, ref, {}, start);
        CompensateLog(p, mode, y, neutral, {});
        CompensateLogBlocked(p, mode, y, out, 2, 0, LaneKernels::kAvx512, start);
        EXPECT_EQ(WorstDiff(out, ref), 0.0) << ToString(start) << " travel " << travel;
        if (start != InitialState::kNeutral) {
          // The start matters: the first output differs from a neutral start's by the loop.
          EXPECT_GT(std::abs(WrapSymmetric(ref[0] - neutral[0], 360.0)), 0.1);
        }
      }
    }
  }
}

TEST(Batch, MoreDomainsThanTheKernelsHoldRunPerSample) {
  const auto p = Domains(70, 360.0);
  const auto y = RandomWalk(20'011, 360.0, 300.0, 5);
  std::vector<double> ref(y.size()), out(y.size());
  CompensateLog(p, CompensationMode::kFeedOutput, y, ref, {});
  CompensateLogBlocked(p, CompensationMode::kFeedOutput, y, out, 2, 1000);
  EXPECT_EQ(WorstDiff(out, ref), 0.0);
  std::vector<double> two(2 * y.size()), two_out(2 * y.size());
  for (size_t k = 0; k < y.size(); ++k) two[2 * k] = two[2 * k + 1] = y[k];
  CompensateChannels(p, CompensationMode::kFeedOutput, two, 2, two_out, 2);
  for (size_t k = 0; k < y.size(); ++k) out[k] = two_out[2 * k + 1];
  EXPECT_EQ(WorstDiff(out, ref), 0.0);
}

TEST(Batch, OneChannelIsOneLog) {
  const auto p = Domains(5, 360.0);
  const auto y = RandomWalk(100'003, 360.0, 60.0, 9);
  std::vector<double> ref(y.size()), out(y.size(), -1.0);
  CompensateLog(p, CompensationMode::kInverse, y, ref, {});
  CompensateChannels(p, CompensationMode::kInverse, y, 1, out, 2);
  EXPECT_EQ(WorstDiff(out, ref), 0.0);
}

TEST(Batch, ManyChannelsAgreeWithEachChannelAlone) {  // 13 = 8 + 4 + 1 lanes
  const size_t channels = 13, n = 50'003;
  for (const size_t nd : {size_t{5}, size_t{9}}) {
    const auto p = Domains(nd, 360.0);
    std::vector<double> y(n * channels), out(n * channels);
    std::vector<std::vector<double>> refs;
    for (size_t c = 0; c < channels; ++c) {
      const auto one = RandomWalk(n, 360.0, c % 3 == 0 ? 60.0 : (c % 3 == 1 ? 4.0 : 0.0), 100 + c);
      for (size_t k = 0; k < n; ++k) y[k * channels + c] = one[k];
      refs.emplace_back(n);
      CompensateLog(p, CompensationMode::kFeedOutput, one, refs.back(), {});
    }
    for (int threads : {1, 2, 3}) {
      for (auto kernels : kKernels) {
        std::fill(out.begin(), out.end(), -1.0);
        CompensateChannels(p, CompensationMode::kFeedOutput, y, channels, out, threads, kernels);
        for (size_t c = 0; c < channels; ++c) {
          std::vector<double> got(n);
          for (size_t k = 0; k < n; ++k) got[k] = out[k * channels + c];
          EXPECT_EQ(WorstDiff(got, refs[c]), 0.0)
              << "N " << nd << ", channel " << c << ", threads " << threads << ", kernels "
              << static_cast<int>(kernels);
        }
      }
    }
  }
}

TEST(Batch, ChannelsAgreeWithEachChannelAlone) {
  const auto p = testing::TypicalTruth();
  const size_t channels = 7;
  std::vector<std::vector<double>> logs;
  size_t n = SIZE_MAX;
  for (size_t c = 0; c < channels; ++c) {
    logs.push_back(Log(10 + c));
    n = std::min(n, logs.back().size());
  }
  std::vector<double> y(n * channels), out(n * channels);
  for (size_t k = 0; k < n; ++k)
    for (size_t c = 0; c < channels; ++c) y[k * channels + c] = logs[c][k];
  for (int threads : {1, 2, 4}) {
    CompensateChannels(p, CompensationMode::kFeedOutput, y, channels, out, threads);
    for (size_t c = 0; c < channels; ++c) {
      std::vector<double> one(logs[c].begin(), logs[c].begin() + n), ref(n), got(n);
      CompensateLog(p, CompensationMode::kFeedOutput, one, ref, {});
      for (size_t k = 0; k < n; ++k) got[k] = out[k * channels + c];
      EXPECT_EQ(WorstDiff(got, ref), 0.0) << "channel " << c << ", threads " << threads;
    }
  }
  EXPECT_THROW(
      CompensateChannels(p, CompensationMode::kFeedOutput, std::vector<double>(10), 3, out, 1),
      std::invalid_argument);
}

}  // namespace
}  // namespace xmr::compensator
