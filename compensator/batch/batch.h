#pragma once
// Host batch paths of the compensator (feed-output kernel; the inverse mode runs InverseOf).
//
// The play recursion d <- clamp(d - delta, -phi, phi) is a composition of clamps, and clamps
// compose into clamps: clamp(clamp(d + a, lo, hi) - delta, -phi, phi)
//   = clamp(d + (a - delta), clamp(lo - delta, -phi, phi), clamp(hi - delta, -phi, phi)).
// So a long log splits into blocks: each block's composite map is found independently (in
// parallel), the block start states follow in one cheap sequential pass, and then every block
// runs from its known start (in parallel). Many channels run side by side, vectorized across
// channels. Both give CompensateLog's outputs bit for bit (tested), whatever the threads, blocks
// and kernel set.

#include <cstddef>
#include <span>

#include "xmrsim/common/simd.h"
#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::compensator {

// The instruction set of the SIMD lane kernels (common/simd.h): every choice gives bit-identical
// results; the narrower ones exist for comparison and tests.
using LaneKernels = SimdLevel;

// What `want` resolves to on this processor.
LaneKernels SupportedLaneKernels(LaneKernels want);

// One long log, time-parallel over `threads` (>= 1) with blocks of `block` samples (0: about
// 32768, their count a multiple of 8 lanes x threads). Blocks run 8 at a time in SIMD lanes. The
// compensator starts at y[0] in `start`, as CompensateLog does.
void CompensateLogBlocked(const LaggingDomainParams& params, CompensationMode mode,
                          std::span<const double> y, std::span<double> y_comp, int threads = 1,
                          size_t block = 0, LaneKernels kernels = LaneKernels::kAvx512,
                          InitialState start = InitialState::kNeutral);

// The product's entry point for one log: the per-sample path (CompensateLog) below
// `min_batch_samples`, the blocked path from there on. Both give the same bits; e_hat is not
// produced (see CompensateLog for the model's estimate).
void CompensateLogAuto(const LaggingDomainParams& params, CompensationMode mode,
                       std::span<const double> y, std::span<double> y_comp, int threads = 1,
                       size_t min_batch_samples = size_t{1} << 16,
                       InitialState start = InitialState::kNeutral);

// `channels` independent logs interleaved sample by sample (y[k * channels + c]), each starting
// neutral at its first sample. Adjacent channels run in SIMD lanes, 8 or 4 at a time (a rest of
// 1-3 channels per sample; a single channel takes the blocked path); `threads` split the time
// axis (not the channels, which share cache lines), each range starting from states found as
// above.
void CompensateChannels(const LaggingDomainParams& params, CompensationMode mode,
                        std::span<const double> y, size_t channels, std::span<double> y_comp,
                        int threads = 1, LaneKernels kernels = LaneKernels::kAvx512);

}  // namespace xmr::compensator
