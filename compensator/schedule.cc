#include "xmrsim/compensator/schedule.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/errors.h"
#include "xmrsim/compensator/angle.h"

namespace xmr::compensator {

const char* ToString(ScheduleInterpolation v) {
  return v == ScheduleInterpolation::kLinear ? "linear" : "geometric";
}

ScheduleInterpolation ParseScheduleInterpolation(const std::string& s) {
  if (s == "linear") return ScheduleInterpolation::kLinear;
  if (s == "geometric") return ScheduleInterpolation::kGeometric;
  throw std::invalid_argument("schedule interpolation '" + s +
                              "'; expected 'linear' or 'geometric'");
}

bool ScheduledParams::IsValid(std::string* why) const {
  std::ostringstream m;
  const size_t k = sets.size();
  if (k < 2 || k > static_cast<size_t>(kMaxSets)) {
    m << "the schedule has " << k << " sets; expected 2.." << kMaxSets;
  } else if (values.size() != k) {
    m << "the schedule has " << values.size() << " values for " << k << " sets; expected equal";
  } else {
    for (size_t j = 0; j < k && m.str().empty(); ++j) {
      std::string w;
      if (!std::isfinite(values[j]))
        m << "schedule value " << j << " = " << values[j] << "; expected a finite value";
      else if (j > 0 && !(values[j] > values[j - 1]))
        m << "schedule value " << j << " (" << variable << " = " << values[j]
          << ") is not above value " << j - 1 << " (" << values[j - 1]
          << "); expected strictly ascending values, one set per value";
      else if (!sets[j].IsValid(&w))
        m << "set " << j << " (" << variable << " = " << values[j] << "): " << w;
      else if (sets[j].num_domains() != sets[0].num_domains())
        m << "set " << j << " has N = " << sets[j].num_domains()
          << " but set 0 has N = " << sets[0].num_domains() << "; expected the same N in every set";
      else if (sets[j].period != sets[0].period)
        m << "set " << j << " has period " << sets[j].period << " but set 0 has " << sets[0].period
          << "; expected one period";
      else if (!sets[j].modulation.empty())
        m << "set " << j << " is a position model; a schedule takes plain models only";
      else
        for (double wi : sets[j].w)
          if (wi < 0.0 && interpolation == ScheduleInterpolation::kGeometric) {
            m << "set " << j << " has a negative weight " << wi
              << "; the geometric interpolation needs w_i >= 0 (use linear)";
            break;
          }
    }
  }
  if (why) *why = m.str();
  return m.str().empty();
}

namespace {
void Check(const ScheduledParams& p) {
  std::string why;
  if (!p.IsValid(&why)) throw std::invalid_argument("scheduled parameters: " + why);
}
}  // namespace

template <typename T>
ScheduleTables<T>::ScheduleTables(const ScheduledParams& p)
    : interpolation((Check(p), p.interpolation)), n(static_cast<size_t>(p.num_domains())) {
  values.assign(p.values.begin(), p.values.end());
  for (const auto& set : p.sets) {
    phi.insert(phi.end(), set.phi.begin(), set.phi.end());
    w.insert(w.end(), set.w.begin(), set.w.end());
    T sum = T(0);
    for (double wi : set.w) sum += static_cast<T>(wi);
    sums.push_back(sum);
  }
  for (size_t j = 0; j + 1 < sums.size(); ++j)
    log_ratio.push_back(sums[j] > T(0) && sums[j + 1] > T(0) ? std::log(sums[j + 1] / sums[j])
                                                             : T(0));
}

template struct ScheduleTables<float>;
template struct ScheduleTables<double>;

template <typename T>
void InterpolateSchedule(const ScheduleTables<T>& tb, T s, T* phi, T* w) {
  const size_t n = tb.n, k = tb.values.size();
  auto copy = [&](size_t j) {
    for (size_t i = 0; i < n; ++i) {
      phi[i] = tb.phi[j * n + i];
      w[i] = tb.w[j * n + i];
    }
  };
  if (!(s > tb.values[0])) return copy(0);  // below the range (or NaN: the caller checks)
  if (!(s < tb.values[k - 1])) return copy(k - 1);
  size_t j = 0;
  while (!(s < tb.values[j + 1])) ++j;
  const T t = (s - tb.values[j]) / (tb.values[j + 1] - tb.values[j]);
  const T* pa = &tb.phi[j * n];
  const T* pb = &tb.phi[(j + 1) * n];
  const T* wa = &tb.w[j * n];
  const T* wb = &tb.w[(j + 1) * n];
  for (size_t i = 0; i < n; ++i) phi[i] = pa[i] + t * (pb[i] - pa[i]);
  const T sum_a = tb.sums[j], sum_b = tb.sums[j + 1];
  if (tb.interpolation == ScheduleInterpolation::kLinear || !(sum_a > T(0)) || !(sum_b > T(0))) {
    for (size_t i = 0; i < n; ++i) w[i] = wa[i] + t * (wb[i] - wa[i]);
    return;
  }
  const T total = sum_a * std::exp(t * tb.log_ratio[j]);  // W_a^(1-t) W_b^t
  for (size_t i = 0; i < n; ++i)
    w[i] = total * ((T(1) - t) * (wa[i] / sum_a) + t * (wb[i] / sum_b));
}

template void InterpolateSchedule<float>(const ScheduleTables<float>&, float, float*, float*);
template void InterpolateSchedule<double>(const ScheduleTables<double>&, double, double*, double*);

LaggingDomainParams ScheduledParams::At(double s) const {
  const ScheduleTables<double> tables(*this);
  LaggingDomainParams out;
  out.period = period();
  out.phi.resize(static_cast<size_t>(num_domains()));
  out.w.resize(out.phi.size());
  InterpolateSchedule<double>(tables, s, out.phi.data(), out.w.data());
  return out;
}

ScheduledParams ScheduledParams::Resampled(int per_interval, double* max_weight_error) const {
  Check(*this);
  if (per_interval < 1 || per_interval > kMaxSets)
    throw std::invalid_argument("schedule resampling: " + std::to_string(per_interval) +
                                " sets per interval; expected 1.." + std::to_string(kMaxSets));
  const size_t intervals = values.size() - 1;
  if (intervals * static_cast<size_t>(per_interval) + 1 > static_cast<size_t>(kMaxSets))
    throw std::invalid_argument(
        "schedule resampling: " + std::to_string(intervals * per_interval + 1) +
        " sets; expected at most " + std::to_string(kMaxSets));
  ScheduledParams r = *this;
  r.interpolation = ScheduleInterpolation::kLinear;
  r.values.clear();
  r.sets.clear();
  for (size_t j = 0; j < intervals; ++j)
    for (int q = 0; q < per_interval; ++q)
      r.values.push_back(values[j] + (values[j + 1] - values[j]) * q / per_interval);
  r.values.push_back(values.back());
  for (double s : r.values) r.sets.push_back(At(s));
  if (max_weight_error) {  // the resampled linear rule against this one, between the new nodes
    double worst = 0;
    for (size_t j = 0; j + 1 < r.values.size(); ++j)
      for (int q = 1; q < 8; ++q) {
        const double s = r.values[j] + (r.values[j + 1] - r.values[j]) * q / 8.0;
        const LaggingDomainParams a = At(s), b = r.At(s);
        double e = 0;
        for (size_t i = 0; i < a.w.size(); ++i) e += std::abs(a.w[i] - b.w[i]);
        worst = std::max(worst, e);
      }
    *max_weight_error = worst;
  }
  return r;
}

template <typename T>
ScheduledCompensator<T>::ScheduledCompensator(const ScheduledParams& p)
    : tables_(p), c_(p.sets.front()) {
  lags_.d.assign(c_.size(), T(0));
}

template <typename T>
void ScheduledCompensator<T>::SetSchedule(double s) {
  if (set_ && s == s_now_) return;
  InterpolateSchedule<T>(tables_, static_cast<T>(s), c_.phi.data(), c_.w.data());
  for (size_t i = 0; i < lags_.d.size(); ++i)
    lags_.d[i] = std::min(std::max(lags_.d[i], -c_.phi[i]), c_.phi[i]);
  s_now_ = s;
  set_ = true;
}

template <typename T>
void ScheduledCompensator<T>::ResetNeutral(T y0, double s0) {
  for (auto& d : lags_.d) d = T(0);
  lags_.u_prev = y0;
  set_ = false;
  SetSchedule(s0);
}

template <typename T>
T ScheduledCompensator<T>::Compensate(T y, double s, T* e_hat) {
  SetSchedule(s);
  const T e = UpdateLags(c_, lags_, y);
  if (e_hat) *e_hat = e;
  T out = y - e;
  if (c_.period > T(0) && (out < T(0) || out >= c_.period)) out = WrapPositive(out, c_.period);
  return out;
}

template class ScheduledCompensator<float>;
template class ScheduledCompensator<double>;

void CompensateScheduledLog(const ScheduledParams& params, std::span<const double> y,
                            std::span<const double> s, std::span<double> y_comp,
                            std::span<double> e_hat) {
  XMR_ASSERT(y_comp.empty() || y_comp.size() == y.size());
  XMR_ASSERT(e_hat.empty() || e_hat.size() == y.size());
  if (s.size() != 1 && s.size() != y.size())
    throw std::invalid_argument("scheduled compensation: " + std::to_string(s.size()) +
                                " scheduling values for " + std::to_string(y.size()) +
                                " samples; expected one per sample, or one for the whole log");
  for (size_t k = 0; k < s.size(); ++k)
    if (!std::isfinite(s[k]))
      throw std::invalid_argument("scheduled compensation: the scheduling value of sample " +
                                  std::to_string(k) + " is not finite");
  if (y.empty()) return;
  ScheduledCompensator<double> comp(params);
  comp.ResetNeutral(y[0], s[0]);
  for (size_t k = 0; k < y.size(); ++k) {
    double e;
    const double out = comp.Compensate(y[k], s.size() == 1 ? s[0] : s[k], &e);
    if (!y_comp.empty()) y_comp[k] = out;
    if (!e_hat.empty()) e_hat[k] = e;
  }
}

}  // namespace xmr::compensator
