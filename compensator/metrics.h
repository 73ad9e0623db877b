#pragma once
// Hysteresis metrics of an encoder log (reference x, output y, both [unit], period P).
//
// HME (Domajnko & Krizaj 2018): the largest difference between the error e = y - x measured at
// one position while moving up and the error measured at the same position while moving down,
// over all positions visited in both directions.
//
// Where the passes are compared: the log is split into monotonic passes, each linear between its
// samples. The comparison positions are the union of every sample position of the log; each
// pass is interpolated at those inside its own range, and HME is the largest over them of
//   max(max_up e - min_down e, max_down e - min_up e).
// The difference of two piecewise-linear passes peaks at a sample of one of them, so this is the
// exact supremum over every position both directions cover, however sparse or unevenly spaced
// the samples (a log of a few set points whose passes start and end at other x included).
// Bounded work: when the union needs more than max_grid_points positions or max_interpolations
// pass-position interpolations (a long log with many overlapping passes), it is thinned to
// positions at least delta apart, delta the smallest (doubling) that fits both; `thinned` says
// so. grid_step > 0 instead compares on a regular grid from the smallest position.
// Mean reversal value B (ISO 230-2 style): the mean of mean_up e - mean_down e over the positions
// both directions cover, weighted by the trapezoid rule.
// Gain = 1 - HME_after / HME_before.

#include <cstddef>
#include <span>
#include <string>

namespace xmr::compensator {

struct HmeOptions {
  double period = 360.0;         // [unit]; 0 = positions do not wrap
  double grid_step = 0.0;        // regular grid step [unit]; 0 = every sample position (exact)
  double period_length_m = 0.0;  // length of one period [m], for results in micrometres; 0 = none
  size_t max_grid_points = 2'000'000;  // comparison positions at most
  double max_interpolations = 6.4e7;   // pass-position interpolations at most
  bool IsValid(std::string* why) const;
};

struct HmeResult {
  bool valid = false;
  std::string message;
  double hme = 0.0;            // [unit]
  double hme_position = 0.0;   // reference position of the largest difference [unit, unwrapped]
  double mean_reversal = 0.0;  // B [unit], signed: up minus down
  double hme_um = 0.0;         // [um], when period_length_m > 0
  double mean_reversal_um = 0.0;
  size_t up_passes = 0, down_passes = 0, grid_points = 0, compared_points = 0;
  bool thinned = false;  // the sample positions were thinned to keep the work bounded
};

HmeResult ComputeHme(std::span<const double> x, std::span<const double> y,
                     const HmeOptions& options);

// 1 - after / before; 0 when before is 0.
double Gain(double hme_before, double hme_after);

// How much a gain moves with the movement that rated it: a bootstrap over the log's passes.
// Each of `resamples` draws takes as many up passes and down passes as the log has, each drawn
// with replacement from its direction (the same draw for y_before and y_after, which share x),
// and rates both on the log's comparison positions; the interval is the basic bootstrap one
// (the log's gain reflected about the draws' (1 - level)/2 and (1 + level)/2 quantiles). It
// says how much the gain moves with the rated movement alone, not with the calibration sweep's
// noise: between runs of other seeds a gain moves more (PredictionInterval). The draws come from a
// fixed-seed mt19937_64: the same log gives the same interval on every machine. Invalid (valid =
// false, message) for a log that ComputeHme cannot rate, or with fewer than 2 passes in a
// direction.
struct GainInterval {
  bool valid = false;
  std::string message;
  double lo = 0.0, hi = 0.0;  // gain quantiles (fractions)
  double level = 0.9;
  int resamples = 0;
};
// Where another equally valid run's gain lies, from the gains of k >= 2 such runs (other seeds
// of the noise and the moves): mean +- t(0.975, k-1) * sd * sqrt(1 + 1/k), level 0.95 (the
// normal prediction interval for one new value).
GainInterval PredictionInterval(std::span<const double> gains);
GainInterval BootstrapGain(std::span<const double> x, std::span<const double> y_before,
                           std::span<const double> y_after, const HmeOptions& options,
                           int resamples = 400, double level = 0.9, unsigned long long seed = 1);

// The paper's suitability test: on a straight up and down movement the difference of the two
// errors should be constant over the range once the hysteresis has settled.
struct SuitabilityOptions {
  double period = 360.0;       // [unit]
  double settle_length = 0.0;  // travel after the turn left out [unit]; 0 = detect (calibration)
  double max_relative_spread = 0.25;  // verdict threshold on std / |mean|
};

struct SuitabilityResult {
  bool valid = false;
  std::string message;
  double mean = 0.0;    // mean of e_up - e_down [unit]
  double spread = 0.0;  // standard deviation [unit]
  double range = 0.0;   // max - min [unit]
  double relative_spread = 0.0;
  double settle_length = 0.0;
  size_t points = 0;
  bool suitable = false;
  std::string verdict;
};

SuitabilityResult Suitability(std::span<const double> x, std::span<const double> y,
                              const SuitabilityOptions& options);

}  // namespace xmr::compensator
