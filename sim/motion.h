#pragma once
// Motion profiles: reference positions sampled along a trajectory [any length or angle unit].

#include <cstdint>
#include <vector>

#include "common/random.h"

namespace xmr::sim {

// The paper's calibration sweep: monotonic from `start` to `turn`, then back to `end`, in steps
// of `step` (> 0). The turn sample is included once.
std::vector<double> CalibrationSweep(double start, double turn, double end, double step);

// The paper's validation run: over [lo, hi] with occasional changes of direction. Each move goes
// to a random target (seeded) at least `min_move` away, in steps of `step`; `moves` moves.
std::vector<double> ValidationRun(double lo, double hi, double step, double min_move, int moves,
                                  uint64_t seed);

}  // namespace xmr::sim
