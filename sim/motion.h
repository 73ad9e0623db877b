#pragma once
// Motion profiles: reference positions sampled along a trajectory [any length or angle unit].

#include <cstdint>
#include <vector>

#include "xmrsim/common/random.h"

namespace xmr::sim {

// The most samples one move or one motion may hold (2^40); more is refused before anything is
// allocated. Commands set lower limits (--max-samples); this one guards the arithmetic.
inline constexpr int64_t kMaxMotionSamples = int64_t{1} << 40;

// The steps of at most `step` that cover `length` (>= 1), in checked 64-bit arithmetic; throws
// std::invalid_argument naming `what` when the count is not finite or exceeds kMaxMotionSamples.
int64_t StepsOver(double length, double step, const char* what);
// Appends the samples of a straight move from `from` (excluded) to `to` (included) in steps of at
// most `step`.
void AppendMove(std::vector<double>* v, double from, double to, double step);

// The paper's calibration sweep: monotonic from `start` to `turn`, then back to `end`, in steps
// of `step` (> 0). The turn sample is included once.
std::vector<double> CalibrationSweep(double start, double turn, double end, double step);

// The paper's validation run: over [lo, hi] with occasional changes of direction. Each move goes
// to a random target (seeded) at least `min_move` away, in steps of `step`; `moves` moves.
std::vector<double> ValidationRun(double lo, double hi, double step, double min_move, int moves,
                                  uint64_t seed);

}  // namespace xmr::sim
