#include "xmrsim/compensator/lagging_domain.h"

#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/errors.h"
#include "xmrsim/common/random.h"
#include "xmrsim/compensator/angle.h"

namespace xmr::compensator {

const char* ToString(ModelInput v) { return v == ModelInput::kOutput ? "output" : "reference"; }
const char* ToString(CompensationMode v) {
  return v == CompensationMode::kFeedOutput ? "feed_output" : "inverse";
}

ModelInput ParseModelInput(const std::string& s) {
  if (s == "output") return ModelInput::kOutput;
  if (s == "reference") return ModelInput::kReference;
  throw std::invalid_argument("model input '" + s + "'; expected 'output' or 'reference'");
}

CompensationMode DefaultMode(ModelInput input) {
  return input == ModelInput::kReference ? CompensationMode::kInverse
                                         : CompensationMode::kFeedOutput;
}

CompensationMode ParseMode(const std::string& s, ModelInput input) {
  if (s == "auto") return DefaultMode(input);
  if (s == "feed_output" || s == "feed-output") return CompensationMode::kFeedOutput;
  if (s == "inverse") return CompensationMode::kInverse;
  throw std::invalid_argument("mode '" + s + "'; expected 'auto', 'feed_output' or 'inverse'");
}

double LaggingDomainParams::total_weight() const {
  double s = 0.0;
  for (double wi : w) s += wi;
  return s;
}

double LaggingDomainParams::loop_width() const {
  double s = 0.0;
  for (size_t i = 0; i < w.size() && i < phi.size(); ++i) s += 2.0 * w[i] * phi[i];
  return s;
}

bool LaggingDomainParams::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (phi.empty()) {
    msg << "the model has no domains (N = 0); expected N >= 1";
  } else if (phi.size() != w.size()) {
    msg << "phi has " << phi.size() << " entries but w has " << w.size() << "; expected equal";
  } else if (!std::isfinite(period) || period < 0.0) {
    msg << "period = " << period << "; expected a finite value >= 0 (0 = no wrapping)";
  } else {
    for (size_t i = 0; i < phi.size(); ++i) {
      if (!std::isfinite(phi[i]) || !(phi[i] > 0.0)) {
        msg << "phi[" << i << "] = " << phi[i] << "; expected a finite lag > 0";
        break;
      }
      if (i > 0 && !(phi[i] > phi[i - 1])) {
        msg << "phi[" << i << "] = " << phi[i] << " is not above phi[" << i - 1
            << "] = " << phi[i - 1] << "; expected strictly ascending lags";
        break;
      }
      if (!std::isfinite(w[i])) {
        msg << "w[" << i << "] = " << w[i] << "; expected a finite weight";
        break;
      }
      if (phi[i] > kMaxLag) {
        msg << "phi[" << i << "] = " << phi[i] << "; expected a lag <= " << kMaxLag;
        break;
      }
      if (period > 0.0 && 2.0 * phi[i] >= period) {
        msg << "phi[" << i << "] = " << phi[i] << " spans half the period " << period
            << " or more; expected phi < period / 2";
        break;
      }
    }
    double abs_sum = 0;
    for (double v : w) abs_sum += std::abs(v);
    if (msg.str().empty() && phi.size() > static_cast<size_t>(kMaxDomains))
      msg << "the model has " << phi.size() << " domains; expected N <= " << kMaxDomains;
    else if (msg.str().empty() && !(abs_sum <= kMaxTotalWeight))
      msg << "sum |w_i| = " << abs_sum << "; expected <= " << kMaxTotalWeight
          << " (a film's weights sum to less than 1)";
    const size_t m = modulation.size();
    if (msg.str().empty() && m > 0) {
      if (!(period > 0.0))
        msg << "a position model (modulation table) needs a period; this model has period 0";
      else if (m < 2 || m > 4096 || (m & (m - 1)) != 0)
        msg << "the modulation table has " << m << " cells; expected a power of two, 2..4096";
      else
        for (size_t j = 0; j < m; ++j)
          if (!std::isfinite(modulation[j]) || !(modulation[j] >= 0.0) || modulation[j] > 16.0) {
            msg << "modulation[" << j << "] = " << modulation[j] << "; expected 0..16";
            break;
          }
    }
  }
  const std::string s = msg.str();
  if (why) *why = s;
  return s.empty();
}

LaggingDomainParams InverseOf(const LaggingDomainParams& f) {
  std::string why;
  if (!f.IsValid(&why)) throw std::invalid_argument("InverseOf: " + why);
  if (!f.modulation.empty())
    throw std::invalid_argument(
        "InverseOf: a position model (modulation table) has no exact inverse; use feed_output");
  const size_t n = f.phi.size();
  // S[i] = p0 + sum_{j<=i} w_j with p0 = 1 - W; S[0..n], S[n] = 1.
  std::vector<double> s(n + 1);
  s[0] = 1.0 - f.total_weight();
  for (size_t i = 0; i < n; ++i) s[i + 1] = s[i] + f.w[i];
  for (size_t i = 0; i <= n; ++i) {
    if (!(s[i] > 0.0)) {
      std::ostringstream m;
      m << "InverseOf: the forward model is not invertible: 1 - sum_{j>" << i << "} w_j = " << s[i]
        << "; expected > 0 (total weight " << f.total_weight() << " must stay below 1)";
      throw std::invalid_argument(m.str());
    }
  }
  LaggingDomainParams inv;
  inv.period = f.period;
  inv.phi.resize(n);
  inv.w.resize(n);
  for (size_t i = 0; i < n; ++i) {
    double r = s[0] * f.phi[i];
    for (size_t j = 0; j < i; ++j) r += f.w[j] * (f.phi[i] - f.phi[j]);
    inv.phi[i] = r;
    inv.w[i] = f.w[i] / (s[i + 1] * s[i]);
  }
  // Weights that sum to nearly 1 have an inverse whose weights are huge: refused as the inverse's
  // own fault, quoting the forward model's sum that caused it.
  if (!inv.IsValid(&why)) {
    std::ostringstream m;
    m << std::setprecision(10) << "InverseOf: the exact inverse of this model (total weight "
      << f.total_weight() << ") is not a usable model: " << why
      << "; expected a total weight further below 1, or mode feed_output";
    throw std::invalid_argument(m.str());
  }
  return inv;
}

std::vector<double> InverseState(const LaggingDomainParams& f, std::span<const double> d) {
  const size_t n = f.phi.size();
  if (d.size() != n) throw std::invalid_argument("InverseState: state size differs from N");
  std::vector<double> out(n);
  double s = 1.0 - f.total_weight();
  double acc = 0.0;
  for (size_t i = 0; i < n; ++i) {
    s += f.w[i];
    acc += f.w[i] * d[i];
    out[i] = s * d[i] - acc;
  }
  return out;
}

template <typename T>
LaggingDomainCoefficients<T>::LaggingDomainCoefficients(const LaggingDomainParams& p) {
  std::string why;
  if (!p.IsValid(&why)) throw std::invalid_argument("Lagging-domain parameters: " + why);
  phi.assign(p.phi.begin(), p.phi.end());
  w.assign(p.w.begin(), p.w.end());
  period = static_cast<T>(p.period > 0 ? p.period : 0.0);
  wrap_hi = p.period > 0 ? period / T(2) : std::numeric_limits<T>::infinity();
  wrap_lo = p.period > 0 ? -(period / T(2)) : -std::numeric_limits<T>::infinity();
  modulation.assign(p.modulation.begin(), p.modulation.end());
  cells = static_cast<T>(modulation.size());
}

template struct LaggingDomainCoefficients<float>;
template struct LaggingDomainCoefficients<double>;

template <typename T>
LaggingDomainModel<T>::LaggingDomainModel(const LaggingDomainParams& p) : c_(p) {
  s_.d.assign(c_.size(), T(0));
}

template <typename T>
void LaggingDomainModel<T>::ResetNeutral(T u0) {
  for (auto& d : s_.d) d = T(0);
  s_.u_prev = u0;
}

template <typename T>
void LaggingDomainModel<T>::ResetState(std::span<const double> d, T u0) {
  const std::vector<T>& phi = c_.phi;
  if (d.size() != s_.d.size()) {
    throw std::invalid_argument("initial state has " + std::to_string(d.size()) +
                                " lags; expected N = " + std::to_string(s_.d.size()));
  }
  for (size_t i = 0; i < s_.d.size(); ++i) {
    const T di = static_cast<T>(d[i]);
    if (!(std::abs(di) <= phi[i] * T(1 + 1e-6))) {
      throw std::invalid_argument("initial lag d[" + std::to_string(i) +
                                  "] = " + std::to_string(d[i]) + " exceeds phi[" +
                                  std::to_string(i) + "]; expected |d_i| <= phi_i");
    }
    s_.d[i] = di > phi[i] ? phi[i] : (di < -phi[i] ? -phi[i] : di);
  }
  s_.u_prev = u0;
}

template <typename T>
void LaggingDomainModel<T>::ResetDemagnetized(T u0, uint64_t seed) {
  std::mt19937_64 rng(seed);  // the engine's sequence is fixed by the standard
  for (size_t i = 0; i < s_.d.size(); ++i) {
    const double unit = UnitFromBits(rng());  // [0, 1)
    s_.d[i] = static_cast<T>((2.0 * unit - 1.0) * static_cast<double>(c_.phi[i]));
  }
  s_.u_prev = u0;
}

template <typename T>
T LaggingDomainModel<T>::Estimate() const {
  T e = T(0);
  for (size_t i = 0; i < s_.d.size(); ++i) e += c_.w[i] * s_.d[i];
  return e;
}

template class LaggingDomainModel<float>;
template class LaggingDomainModel<double>;

template <typename T>
LaggingDomainParams Compensator<T>::ModelParams(const LaggingDomainParams& p,
                                                CompensationMode mode) {
  return mode == CompensationMode::kInverse ? InverseOf(p) : p;
}

template <typename T>
Compensator<T>::Compensator(const LaggingDomainParams& p, CompensationMode mode)
    : model_(ModelParams(p, mode)), period_(static_cast<T>(p.period)) {}

template <typename T>
void Compensator<T>::Reset(T y0, InitialState start) {
  if (start == InitialState::kNeutral) return model_.ResetNeutral(y0);
  const auto& phi = model_.coefficients().phi;
  const std::vector<double> p(phi.begin(), phi.end());
  model_.ResetState(InitialLags(p, start), y0);
}

template class Compensator<float>;
template class Compensator<double>;

std::vector<double> ApplyForward(LaggingDomainModel<double>& model, std::span<const double> x) {
  std::vector<double> y(x.size());
  const double period = model.period();
  for (size_t k = 0; k < x.size(); ++k) {
    const double e = k == 0 ? model.Estimate() : model.Update(x[k]);
    y[k] = WrapPositive(x[k] + e, period);
  }
  return y;
}

LaggingDomainParams MergeEqualLags(const LaggingDomainParams& p, double relative) {
  LaggingDomainParams out = p;
  out.phi.clear();
  out.w.clear();
  for (size_t i = 0; i < p.phi.size() && i < p.w.size(); ++i) {
    if (!out.phi.empty() &&
        std::abs(p.phi[i] - out.phi.back()) <= relative * std::max(std::abs(p.phi[i]), 1e-300)) {
      out.w.back() += p.w[i];
      continue;
    }
    out.phi.push_back(p.phi[i]);
    out.w.push_back(p.w[i]);
  }
  return out;
}

const char* ToString(InitialState s) {
  switch (s) {
    case InitialState::kNeutral:
      return "neutral";
    case InitialState::kUp:
      return "up";
    case InitialState::kDown:
      return "down";
  }
  return "?";
}

InitialState ParseInitialState(const std::string& s) {
  if (s == "neutral") return InitialState::kNeutral;
  if (s == "up") return InitialState::kUp;
  if (s == "down") return InitialState::kDown;
  throw std::invalid_argument("initial state '" + s + "'; expected neutral, up or down");
}

std::vector<double> InitialLags(std::span<const double> phi, InitialState start) {
  std::vector<double> d(phi.size(), 0.0);
  const double sign = start == InitialState::kUp ? -1.0 : (start == InitialState::kDown ? 1.0 : 0);
  for (size_t i = 0; i < phi.size(); ++i) d[i] = sign * phi[i];
  return d;
}

void CompensateLog(const LaggingDomainParams& params, CompensationMode mode,
                   std::span<const double> y, std::span<double> y_comp, std::span<double> e_hat,
                   InitialState start) {
  // The caller sizes the outputs: a mismatch is a programmer error, not a user's.
  XMR_ASSERT(y_comp.empty() || y_comp.size() == y.size());
  XMR_ASSERT(e_hat.empty() || e_hat.size() == y.size());
  if (y.empty()) return;
  Compensator<double> comp(params, mode);
  comp.Reset(y[0], start);
  for (size_t k = 0; k < y.size(); ++k) {
    double e;
    const double out = comp.Compensate(y[k], &e);
    if (!y_comp.empty()) y_comp[k] = out;
    if (!e_hat.empty()) e_hat[k] = e;
  }
}

}  // namespace xmr::compensator
