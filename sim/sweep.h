#pragma once
// Parameter studies: a scenario run over a grid of key values (the sensing-distance study), each
// point simulated, calibrated, compensated and rated. Points are independent and run on worker
// threads; the result depends only on the grid, never on the thread count.

#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "sim/scenario.h"

namespace xmr::sim {

struct SweepAxis {
  std::string key;             // a scenario key, e.g. "scale.distance_mm"
  std::vector<double> values;  // in the key's unit
};

struct SweepPoint {
  std::vector<double> values;                            // one per axis
  double hme_before = NAN, hme_after = NAN, gain = NAN;  // [deg], [deg], [1]
  std::string status = "ok";  // or "not_compensated" (RunReport::status), or "error: ..."
};

// Points of the grid (the product of the axis sizes); throws std::invalid_argument if an axis
// is empty or the product overflows.
size_t SweepSize(const std::vector<SweepAxis>& axes);

// The most points a sweep may have by default.
constexpr double kDefaultMaxSweepPoints = 1e5;

struct SweepLimits {
  double max_points = kDefaultMaxSweepPoints;
  double max_samples = 1e7;       // per point (pipeline.h kDefaultMaxSamples)
  double max_grain_steps = 1e11;  // per point (pipeline.h kDefaultMaxGrainSteps)
};

// The grid's size and every point's samples against the limits (std::invalid_argument naming
// the point); cheap: nothing is simulated.
void CheckSweepLimits(const Scenario& base, const std::vector<SweepAxis>& axes,
                      const SweepLimits& limits);

// Runs every point (the last axis varies fastest) on `threads` threads. Before any work, the
// grid's size and every point's samples (EstimateSamples) are checked against `limits`
// (std::invalid_argument naming the point). A failing point records its error and the sweep
// goes on. progress(done, total) is called after each point, serialized.
std::vector<SweepPoint> RunSweep(const Scenario& base, const std::vector<SweepAxis>& axes,
                                 int threads,
                                 const std::function<void(size_t, size_t)>& progress = {},
                                 const SweepLimits& limits = {});

}  // namespace xmr::sim
