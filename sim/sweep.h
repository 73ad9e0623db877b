#pragma once
// Parameter studies: a scenario run over a grid of key values (the sensing-distance study), each
// point simulated, calibrated, compensated and rated. Points are independent and run on worker
// threads; the result depends only on the grid, never on the thread count.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "xmrsim/sim/scenario.h"

namespace xmr::sim {

struct SweepAxis {
  std::string key;             // a scenario key, e.g. "scale.distance_mm"
  std::vector<double> values;  // in the key's unit
  // A sampled key (a production lot's tolerance): the sampled axes are not crossed with each
  // other but zipped (sample j takes value j of each), and the samples are crossed with the grid.
  bool sampled = false;
};

// A tolerance distribution of a sampled key: normal(mean, sd), lognormal(median, sigma),
// uniform(lo, hi) or choice(a, b, ...).
struct SampleDistribution {
  enum class Kind { kNormal, kLognormal, kUniform, kChoice } kind = Kind::kNormal;
  std::vector<double> params;
  // Parses "normal(1.3,0.1)"; throws std::invalid_argument naming `where`.
  static SampleDistribution Parse(const std::string& text, const std::string& where);
  // `count` draws from the stream `stream` of `seed` (one stream per sampled key): the same
  // values on every machine (mt19937_64, UnitFromBits, StandardNormal of common/random.h).
  std::vector<double> Draw(size_t count, uint64_t seed, uint64_t stream) const;
};

// The values of every axis at point i (the last grid axis varies fastest, then the sample).
std::vector<double> SweepPointValues(const std::vector<SweepAxis>& axes, size_t i);

struct SweepPoint {
  std::vector<double> values;                            // one per axis
  double hme_before = NAN, hme_after = NAN, gain = NAN;  // [deg], [deg], [1]
  // With compensator.schedule: the gains of the nominal model and of the schedule [1].
  double gain_nominal = NAN, gain_scheduled = NAN;
  // The working-range monitors over the run (RunReport::min_amplitude_ratio, min_field_T):
  // the readings' lowest vector length over a saturated film's [1], the field channel's lowest
  // reading [T].
  double min_amplitude_ratio = NAN, min_field_T = NAN;
  // The gain's bootstrap interval over the rated passes (RunReport::gain_interval) [1].
  double gain_lo = NAN, gain_hi = NAN;
  std::string status = "ok";  // or "not_compensated" (RunReport::status), or "error: ..."
};

// Points of the grid (the product of the grid axes' sizes, times the samples when there are
// sampled axes, which must all hold the same count); throws std::invalid_argument if an axis
// is empty, the sampled counts differ or the product overflows.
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

// One point of the grid, simulated and rated (an error is recorded in its status, not thrown).
SweepPoint RunSweepPoint(const Scenario& base, const std::vector<SweepAxis>& axes, size_t i,
                         const SweepLimits& limits = {});

// The points `indices` of the grid on `threads` threads (no limit check: the caller made it).
// finished(i, point) is called for each as it completes, serialized (a checkpoint appends it
// there). Returns the points in the order of `indices`.
std::vector<SweepPoint> RunSweepPoints(
    const Scenario& base, const std::vector<SweepAxis>& axes, const std::vector<size_t>& indices,
    int threads, const std::function<void(size_t, const SweepPoint&)>& finished = {},
    const SweepLimits& limits = {});

// A production lot's statistics over a sweep's points.
struct Quantiles {
  size_t count = 0;  // finite values summarized
  double p05 = NAN, p25 = NAN, median = NAN, p75 = NAN, p95 = NAN, mean = NAN;
};
// Linear interpolation between order statistics (type 7 of Hyndman and Fan); NaNs are skipped.
Quantiles QuantilesOf(std::vector<double> values);
// Spearman's rank correlation (ties take their average rank), over the pairs where both values
// are finite; NaN with fewer than 3 pairs or a constant variable.
double SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b);

struct LotSummary {
  size_t points = 0;
  size_t ok = 0, not_compensated = 0, field_too_weak = 0, errors = 0;  // by status
  // Over the points that ran (ok, not_compensated and field_too_weak: not errors).
  Quantiles hme_before, hme_after, gain;
  // The working-range monitors' readings over the same points: how close a lot runs to the
  // flag (SweepPoint::min_amplitude_ratio [1], min_field_T [T]).
  Quantiles min_amplitude_ratio, min_field_T;
  // Per axis: the rank correlation of gain, and of HME before, with the axis's values.
  std::vector<double> gain_sensitivity, hme_sensitivity;
};
LotSummary SummarizeLot(const std::vector<SweepAxis>& axes, const std::vector<SweepPoint>& points);

}  // namespace xmr::sim
