#include "xmrsim/sim/motion.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace xmr::sim {
int64_t StepsOver(double length, double step, const char* what) {
  const double n = std::ceil(std::abs(length) / step - 1e-9);
  if (!(n <= static_cast<double>(kMaxMotionSamples)))
    throw std::invalid_argument(std::string(what) + ": a move of " + std::to_string(length) +
                                " in steps of " + std::to_string(step) +
                                " takes more than 2^40 samples; expected a larger step");
  return std::max<int64_t>(1, static_cast<int64_t>(n));
}

void AppendMove(std::vector<double>* v, double from, double to, double step) {
  const int64_t n = StepsOver(to - from, step, "motion");
  for (int64_t k = 1; k <= n; ++k)
    v->push_back(from + (to - from) * static_cast<double>(k) / static_cast<double>(n));
}

std::vector<double> CalibrationSweep(double start, double turn, double end, double step) {
  if (!(step > 0) || !std::isfinite(start) || !std::isfinite(turn) || !std::isfinite(end))
    throw std::invalid_argument("calibration sweep: step must be > 0 and positions finite");
  if ((turn - start) * (end - turn) >= 0)
    throw std::invalid_argument("calibration sweep: the turn must lie beyond both start and end");
  std::vector<double> v{start};
  AppendMove(&v, start, turn, step);
  AppendMove(&v, turn, end, step);
  return v;
}

std::vector<double> ValidationRun(double lo, double hi, double step, double min_move, int moves,
                                  uint64_t seed) {
  if (!(hi > lo) || !(step > 0) || moves < 1 || !(min_move >= 0) || min_move > (hi - lo) / 2)
    throw std::invalid_argument(
        "validation run: expected lo < hi, step > 0, moves >= 1, 0 <= min_move <= (hi-lo)/2");
  std::mt19937_64 rng(seed);
  double pos = lo + 0.5 * (hi - lo);
  std::vector<double> v{pos};
  for (int m = 0; m < moves; ++m) {
    double target = pos;
    for (int tries = 0; tries < 1000 && std::abs(target - pos) < min_move; ++tries)
      target = lo + (hi - lo) * UnitFromBits(rng());
    if (std::abs(target - pos) < min_move) target = pos - lo > hi - pos ? lo : hi;
    AppendMove(&v, pos, target, step);
    pos = target;
  }
  return v;
}

}  // namespace xmr::sim
