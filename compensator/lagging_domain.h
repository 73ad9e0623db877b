#pragma once
// Lagging-domain hysteresis model (Domajnko & Krizaj, Sensors 18(7):2281, 2018, eq. 1-2).
//
// N domains, each a play operator of half-width phi_i [input unit] with state D_i:
//   D_i(t) = max(u(t) - phi_i, min(u(t) + phi_i, D_i(t-1)))                         (eq. 1)
// and the hysteretic error is the weighted lag of the domains behind the input:
//   e_hat(t) = sum_i w_i (D_i(t) - u(t))                                              (eq. 2)
// Fed with the reference x this is the forward model y = x + e_hat(x): a Prandtl-Ishlinskii
// operator with linear gain 1 - sum w, which has an exact inverse (Kuhnen 2003), see InverseOf.
//
// The state is kept as the relative lag d_i = D_i - u, for which eq. 1 reads
//   d_i(t) = clamp(d_i(t-1) - (u(t) - u(t-1)), -phi_i, +phi_i),
// so a multi-turn wrap (every domain moves by one period, paper section 3) is the input step
// taken modulo the period and nothing else; e_hat = sum_i w_i d_i. This is algebraically
// identical to eq. 1-2 in absolute form and keeps float precision independent of the turn count.

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "xmrsim/compensator/angle.h"

namespace xmr::compensator {

// Which signal fed the model during calibration and so feeds it during compensation.
enum class ModelInput { kOutput, kReference };

// kFeedOutput: the paper's method, y_comp = y - e_hat(y).
// kInverse: the exact inverse of the forward model y = x + e_hat(x) (needs reference-fed params);
//           it runs the same kernel with the parameters of InverseOf().
enum class CompensationMode { kFeedOutput, kInverse };

const char* ToString(ModelInput v);
const char* ToString(CompensationMode v);
// "output" | "reference"; throws std::invalid_argument naming the expected values.
ModelInput ParseModelInput(const std::string& s);
// The mode that matches a model input: the exact inverse for reference-fed parameters, the
// paper's feed-output method for output-fed ones. The one rule behind every "auto".
CompensationMode DefaultMode(ModelInput input);
// "auto" (DefaultMode(input)) | "feed_output" | "inverse"; throws on anything else.
CompensationMode ParseMode(const std::string& s, ModelInput input);

// The state of the model when a log starts. The film's state at that moment is unknown: it
// depends on how the sensor moved before the log began.
//   kNeutral: every lag 0 (D_i = u0). The estimate starts at 0 and grows towards the true one as
//             the input moves, so the first motion is compensated no worse than uncompensated.
//   kUp:      the sensor arrived moving up: every lag saturated at -phi_i (a long rise).
//   kDown:    the sensor arrived moving down: every lag at +phi_i.
// The lags forget the start once the input has spanned 2 phi_i (compensator/held_out.h).
enum class InitialState { kNeutral, kUp, kDown };
const char* ToString(InitialState s);
// "neutral" | "up" | "down"; throws std::invalid_argument naming the expected values.
InitialState ParseInitialState(const std::string& s);

// Parameters of one Lagging-domain model. Host side, double precision.
struct LaggingDomainParams {
  std::vector<double> phi;  // lags [input unit], strictly ascending, > 0; size N
  std::vector<double> w;    // weights [1]; size N
  double period = 360.0;    // input period [input unit]; 0 = the input does not wrap
  // Position model (optional): the estimate is scaled by g(u), a table of M cells over the
  // period (M a power of two, 2..4096; cell j covers [j, j+1) P / M), e = g[cell(u)] sum w_i d_i.
  // Empty: g = 1, the paper's model. Needs a period.
  std::vector<double> modulation;

  int num_domains() const { return static_cast<int>(phi.size()); }
  double total_weight() const;
  // Hysteresis width of the saturated loop, 2 sum_i w_i phi_i [input unit].
  double loop_width() const;
  // True when the parameters describe a usable model; otherwise *why says what is wrong:
  // finite values, lags strictly ascending in (0, min(period / 2, kMaxLag)], sum |w_i| <=
  // kMaxTotalWeight (a calibrated film model has sum |w| < 1; more would amplify the lag and is
  // no hysteresis model), N <= kMaxDomains.
  bool IsValid(std::string* why) const;
  static constexpr double kMaxTotalWeight = 16.0;
  static constexpr double kMaxLag = 1e12;
  static constexpr int kMaxDomains = 4096;
};

// The same model with lags that coincide within `relative` (of the larger) merged into one
// domain whose weight is their sum: play operators of equal width are one operator, so the
// estimate is unchanged. Keeps the modulation table.
LaggingDomainParams MergeEqualLags(const LaggingDomainParams& p, double relative = 1e-12);

// Parameters of the exact inverse of the forward model y = x + sum w_i (P_phi_i[x] - x), in the
// same Lagging-domain form x = y - sum w'_i (P_phi'_i[y] - y). With S_i = 1 - sum_{j>i} w_j:
//   phi'_i = (1 - W) phi_i + sum_{j<=i} w_j (phi_i - phi_j),   w'_i = w_i / (S_i S_{i-1}).
// Requires every S_i > 0 (in particular sum w < 1); throws std::invalid_argument otherwise.
LaggingDomainParams InverseOf(const LaggingDomainParams& forward);

// Relative lags of the inverse model that match a forward state d (same time instant):
//   d'_i = S_i d_i - sum_{j<=i} w_j d_j.
std::vector<double> InverseState(const LaggingDomainParams& forward, std::span<const double> d);

// The Model/Data split of the recursion (as EncoderModel/EncoderState on the simulator side):
// LaggingDomainCoefficients are the parameters in the form the recursion uses, built once and
// shared; LaggingDomainLags are what changes sample by sample. The streaming model below and the
// batch paths (compensator/batch) both run on these, so there is one definition of the input
// step and of the modulation cell.
template <typename T>
struct LaggingDomainCoefficients {
  // Throws std::invalid_argument when params.IsValid() is false.
  explicit LaggingDomainCoefficients(const LaggingDomainParams& params);
  std::vector<T> phi, w, modulation;
  T period = T(0);  // 0 = the input does not wrap
  // The step is taken as its shortest equivalent beyond these (+-period/2, or +-infinity
  // without wrapping), so that the selects below never fire without a period.
  T wrap_hi = T(0), wrap_lo = T(0);
  T cells = T(0);  // modulation cells M (0 = none)

  size_t size() const { return phi.size(); }
  // The input step from prev to u.
  T Step(T prev, T u) const {
    const T dl = u - prev;
    return dl >= wrap_hi ? dl - period : (dl < wrap_lo ? dl + period : dl);
  }
  // The modulation cell of input u: floor(u / period * M) within [0, M). The same float
  // expression as the freestanding core's, so that host and firmware pick the same cell.
  size_t ModulationCell(T u) const {
    const T t = u / period * cells;
    long j = static_cast<long>(t);
    if (t < T(0) && static_cast<T>(j) != t) --j;  // floor
    const long m = static_cast<long>(modulation.size());
    j %= m;
    return static_cast<size_t>(j < 0 ? j + m : j);
  }
};

template <typename T>
struct LaggingDomainLags {
  std::vector<T> d;  // relative lags d_i = D_i - u [input unit]
  T u_prev = T(0);   // the last input
};

// One sample: advances the lags to input u and returns e_hat(u) [input unit]. Allocation-free.
template <typename T>
inline T UpdateLags(const LaggingDomainCoefficients<T>& c, LaggingDomainLags<T>& s, T u) {
  const T delta = c.Step(s.u_prev, u);
  s.u_prev = u;
  // Local restrict pointers: the lags never alias the parameters, so the clamp loop vectorizes.
  T* __restrict d = s.d.data();
  const T* __restrict phi = c.phi.data();
  const T* __restrict w = c.w.data();
  const size_t n = s.d.size();
  T e = T(0);
  for (size_t i = 0; i < n; ++i) {
    const T di = std::min(std::max(d[i] - delta, -phi[i]), phi[i]);
    d[i] = di;
    e += w[i] * di;
  }
  if (!c.modulation.empty()) e *= c.modulation[c.ModulationCell(u)];
  return e;
}

extern template struct LaggingDomainCoefficients<float>;
extern template struct LaggingDomainCoefficients<double>;

// Streaming model: coefficients and lags together. Allocates in its constructor only; Update()
// is allocation-free.
template <typename T>
class LaggingDomainModel {
 public:
  // Throws std::invalid_argument when params.IsValid() is false.
  explicit LaggingDomainModel(const LaggingDomainParams& params);

  // Initial states (paper section 2): neutral (D_i = u0), given relative lags d (|d_i| <= phi_i),
  // or random "demagnetized" (d_i uniform in [-phi_i, phi_i], reproducible from seed).
  void ResetNeutral(T u0);
  void ResetState(std::span<const double> d, T u0);
  void ResetDemagnetized(T u0, uint64_t seed);

  // Advances to input u [input unit] and returns e_hat(u) [input unit].
  T Update(T u) { return UpdateLags(c_, s_, u); }
  size_t ModulationCell(T u) const { return c_.ModulationCell(u); }

  // Current error estimate sum_i w_i d_i [input unit].
  T Estimate() const;
  // Relative lags d_i = D_i - u [input unit].
  std::span<const T> lags() const { return s_.d; }
  int num_domains() const { return static_cast<int>(s_.d.size()); }
  T period() const { return c_.period; }
  const LaggingDomainCoefficients<T>& coefficients() const { return c_; }

 private:
  LaggingDomainCoefficients<T> c_;
  LaggingDomainLags<T> s_;
};

extern template class LaggingDomainModel<float>;
extern template class LaggingDomainModel<double>;

// Real-time compensator: feeds the sensor output y through the model of the chosen mode and
// returns y_comp = y - e_hat(y), wrapped into [0, period) when the input wraps.
template <typename T>
class Compensator {
 public:
  Compensator(const LaggingDomainParams& params, CompensationMode mode);
  void ResetNeutral(T y0) { model_.ResetNeutral(y0); }
  // A start of the given kind at output y0 (the lags of the model that runs: the inverse's in
  // inverse mode).
  void Reset(T y0, InitialState start);
  void ResetDemagnetized(T y0, uint64_t seed) { model_.ResetDemagnetized(y0, seed); }
  // Returns y_comp; *e_hat, if given, receives the subtracted estimate.
  T Compensate(T y, T* e_hat = nullptr) {
    const T e = model_.Update(y);
    if (e_hat) *e_hat = e;
    T out = y - e;
    if (period_ > T(0) && (out < T(0) || out >= period_)) out = WrapPositive(out, period_);
    return out;
  }
  const LaggingDomainModel<T>& model() const { return model_; }

 private:
  static LaggingDomainParams ModelParams(const LaggingDomainParams& p, CompensationMode mode);
  LaggingDomainModel<T> model_;
  T period_;
};

extern template class Compensator<float>;
extern template class Compensator<double>;

// Runs the forward model y = x + e_hat(x) over a whole reference log (test data, simulation).
// The model starts from *model's current state; its first sample sets no step.
std::vector<double> ApplyForward(LaggingDomainModel<double>& model, std::span<const double> x);

// The relative lags of a start of the given kind for a model of lags phi (the model that runs).
std::vector<double> InitialLags(std::span<const double> phi, InitialState start);

// Compensates a whole log; y_comp and e_hat (either may be empty) receive one value per sample.
// The compensator starts at y[0] in the given state (neutral by default).
void CompensateLog(const LaggingDomainParams& params, CompensationMode mode,
                   std::span<const double> y, std::span<double> y_comp, std::span<double> e_hat,
                   InitialState start = InitialState::kNeutral);

}  // namespace xmr::compensator
