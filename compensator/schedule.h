#pragma once
// Distance-scheduled Lagging-domain compensation (the extension that Domajnko & Krizaj 2018 name
// as future work: a field magnitude that changes after calibration).
//
// A schedule holds K >= 2 calibrated models ("sets") of the same N and period, each at a value
// s_k of a scheduling variable (the sensing distance, or a field-magnitude reading of the read
// head), s_0 < s_1 < ... < s_{K-1}. Between neighbours, at t = (s - s_k) / (s_{k+1} - s_k):
//   phi_i(s) = (1 - t) phi_i,k + t phi_i,k+1                                   (lags: linear)
//   linear:    w_i(s) = (1 - t) w_i,k + t w_i,k+1
//   geometric: W(s) = W_k^(1-t) W_k+1^t,  w_i(s) = W(s) ((1 - t) w_i,k / W_k + t w_i,k+1 / W_k+1)
// with W = sum_i w_i. The geometric rule follows the physics of a periodic scale: its field
// decays exponentially with distance and the hysteresis grows by about a constant factor per
// unit distance (docs/compensator.md); an interval where either end has W = 0 (a set refused by
// the do-no-harm guard) is interpolated linearly. Outside [s_0, s_{K-1}] the end set is used
// (no extrapolation): the model there is the nearest calibrated one, not a guess.
//
// When s changes while the compensator runs, the play-operator states carry over: each relative
// lag d_i is clamped to its new +-phi_i(s). The output then moves by what the model predicts,
// sum_i (w_i(s') clamp(d_i, phi_i(s')) - w_i(s) d_i), which is Lipschitz in s.
// Standard library only, like the rest of the core.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::compensator {

enum class ScheduleInterpolation { kLinear, kGeometric };
const char* ToString(ScheduleInterpolation v);
// "linear" | "geometric"; throws std::invalid_argument naming the expected values.
ScheduleInterpolation ParseScheduleInterpolation(const std::string& s);

struct ScheduledParams {
  std::string variable;        // what s is: a log's column name ("distance", "field_channel")
  std::string variable_unit;   // its unit ("m", "T", "mm", "mT"), for messages and files
  std::vector<double> values;  // s_k, strictly ascending, finite; size K
  std::vector<LaggingDomainParams> sets;  // size K: same N, same period, no position model
  ScheduleInterpolation interpolation = ScheduleInterpolation::kGeometric;

  static constexpr int kMaxSets = 64;
  int num_sets() const { return static_cast<int>(sets.size()); }
  int num_domains() const { return sets.empty() ? 0 : sets.front().num_domains(); }
  double period() const { return sets.empty() ? 0.0 : sets.front().period; }
  // True when usable; otherwise *why names the set or value that is wrong and what is expected.
  bool IsValid(std::string* why) const;
  // The model at s (clamped to the calibrated range). Needs IsValid().
  LaggingDomainParams At(double s) const;
  bool InRange(double s) const { return s >= values.front() && s <= values.back(); }
  // The same schedule resampled for firmware: `per_interval` sets per calibrated interval, with
  // linear interpolation between them (exact for a linear schedule; for a geometric one the
  // weights then differ from the geometric rule by *max_weight_error at most, sum over i).
  ScheduledParams Resampled(int per_interval, double* max_weight_error = nullptr) const;
};

// The schedule in the form the interpolation uses, in T: s_k, the sets' phi and w
// ([k * N + i]), each set's weight sum W_k and, per interval, log(W_k+1 / W_k) (0 where either
// sum is 0: that interval is linear).
template <typename T>
struct ScheduleTables {
  explicit ScheduleTables(const ScheduledParams& p);  // needs p.IsValid()
  ScheduleInterpolation interpolation;
  size_t n = 0;
  std::vector<T> values, phi, w, sums, log_ratio;
};

// The model at s (clamped to the range) into phi and w (N each): the one definition that the
// streaming compensator, At() and the tests share. Every operation in T; the linear rule in the
// order of the freestanding core's xmr_ld_sched_f32_set, so that float runs give its bits.
template <typename T>
void InterpolateSchedule(const ScheduleTables<T>& t, T s, T* phi, T* w);

// Streaming compensator with a scheduling input (feed-output mode: y_comp = y - e_hat(y)).
// Allocates in its constructor only; Compensate() is allocation-free.
template <typename T>
class ScheduledCompensator {
 public:
  // Throws std::invalid_argument when params.IsValid() is false.
  explicit ScheduledCompensator(const ScheduledParams& params);
  // Neutral start at output y0 with the scheduling variable at s0.
  void ResetNeutral(T y0, double s0);
  // Moves the schedule to s (the lags are clamped to the new phi_i when it changed), then
  // compensates y. *e_hat, if given, receives the subtracted estimate. s must be finite
  // (CompensateScheduledLog refuses other values; here a NaN takes the lowest set).
  T Compensate(T y, double s, T* e_hat = nullptr);
  // Moves the schedule to s without a new sample.
  void SetSchedule(double s);
  double schedule_value() const { return s_now_; }
  const LaggingDomainCoefficients<T>& coefficients() const { return c_; }
  std::span<const T> lags() const { return lags_.d; }

 private:
  ScheduleTables<T> tables_;
  LaggingDomainCoefficients<T> c_;
  LaggingDomainLags<T> lags_;
  double s_now_ = 0.0;
  bool set_ = false;
};

extern template class ScheduledCompensator<float>;
extern template class ScheduledCompensator<double>;

// Compensates a whole log with per-sample scheduling values s (one per y; a single value = a
// fixed install). The compensator starts neutral at y[0], s[0]. Throws std::invalid_argument for
// a non-finite s (naming the sample).
void CompensateScheduledLog(const ScheduledParams& params, std::span<const double> y,
                            std::span<const double> s, std::span<double> y_comp,
                            std::span<double> e_hat);

}  // namespace xmr::compensator
