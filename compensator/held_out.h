#pragma once
// Rating a model on a log it was not calibrated on, from a state consistent with the log's past.
//
// A log starts with the film in whatever state its earlier motion left, which no model can know:
// a held-out log that starts magnetized, rated from a neutral model state, is dominated by the
// start transient. A play operator of half-width phi forgets its initial state once its input
// has spanned 2 phi since the start (then some rise or fall of 2 phi has clamped every possible
// state to the same bound). So:
//   - the model runs over the whole log, as the encoder would;
//   - the log is rated only from the first sample at which the model input (the sensor output)
//     has spanned the warm-up travel since the start: 2 max phi over every model compared, so
//     that all of them are rated on the same samples. Before and after are rated on the same
//     samples, which leaves the film's own start transient out of both.
// The rating says how it started (WarmStart::Describe). A log that never spans the travel is
// rated whole from a neutral start, and says so.
//
// The same reasoning picks a log's initial state for `compensate` (InferInitialState).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/metrics.h"

namespace xmr::compensator {

struct WarmStart {
  double travel = 0.0;     // the warm-up travel asked for [unit]
  size_t first_rated = 0;  // the first sample rated
  bool warm = false;       // the input spanned `travel` before first_rated; false: rated cold
  size_t lead = 0;         // samples of lead the model ran over before the log (not rated)
  std::string Describe() const;
};

// The first sample at which u (unwrapped with `period`; 0 = no wrapping) has spanned `travel`
// since u[0]. travel <= 0: sample 0, warm.
WarmStart FindWarmStart(std::span<const double> u, double period, double travel);

// The same for a log preceded by a lead (output that came before it, e.g. a run's calibration
// sweep before its validation run): the span counts from lead_u[0]; first_rated indexes u.
WarmStart FindWarmStart(std::span<const double> lead_u, std::span<const double> u, double period,
                        double travel);

// The model's output over y (size y.size()) after it has run over lead_y from a neutral start.
std::vector<double> CompensateAfterLead(const LaggingDomainParams& params, CompensationMode mode,
                                        std::span<const double> lead_y, std::span<const double> y);

// 2 max phi of the model that runs in `mode` (the inverse's lags in inverse mode) [unit]: the
// input span after which its state no longer depends on how it started.
double ForgettingTravel(const LaggingDomainParams& params, CompensationMode mode);

// The largest forgetting travel of several models: the warm-up that rates them on equal terms.
double ForgettingTravel(std::span<const LaggingDomainParams> models, CompensationMode mode);

struct HeldOutRating {
  bool valid = false;
  std::string message;
  WarmStart start;
  HmeResult before, after;  // on samples [start.first_rated, n)
  double gain = 0.0;
};

// Compensates the whole log (x reference, y output) with `params` from a neutral start (run over
// lead_y first, when given) and rates it from `start.first_rated` on.
HeldOutRating RateHeldOut(std::span<const double> x, std::span<const double> y,
                          const LaggingDomainParams& params, CompensationMode mode,
                          const HmeOptions& hme, const WarmStart& start,
                          std::span<const double> lead_y = {});

// The HME of y_comp against x from sample `from` on (the warm part of a rating).
HmeResult HmeFrom(std::span<const double> x, std::span<const double> y, size_t from,
                  const HmeOptions& hme);

// The initial state for compensating a log that starts mid-motion.
//   Without a reference (x empty): neutral. The estimate then starts at 0 and approaches the
//   true lag as the input moves, so the first motion is compensated no worse than
//   uncompensated whatever the film's state; a saturated guess would double the error when
//   wrong.
//   With a reference: the state among neutral, up and down whose compensated error over the
//   warm-up (before the model has forgotten its start) lies closest to the error the log settles
//   to. Settled and compensated, what remains is the common-mode error (the same moving up and
//   down), estimated per position cell (256 over the period or the range) as the mean of the up-
//   and the down-moving errors after the warm-up; the start with the least mean square of the
//   warm-up's error less that common mode is taken. Ties (within 1e-12 relative) go to neutral;
//   a log that never spans the travel, or whose warm-up visits no cell covered both ways later,
//   starts neutral.
struct InitialStateChoice {
  InitialState state = InitialState::kNeutral;
  std::string reason;
};
InitialStateChoice InferInitialState(const LaggingDomainParams& params, CompensationMode mode,
                                     std::span<const double> x, std::span<const double> y);

// The model-family limit: how well the family of a calibrated model (N play operators with
// equidistant lags phi_i = i L / (2N), the same model input, w >= 0, with the same span of
// common-mode error) can do when it is fitted on the rated log itself, not on a calibration
// sweep: the whole-sweep fit (compensator/whole_sweep_fit.h) over the log, at L among
// `length` x {0.6, 0.8, 1, 1.25, 1.6} by least residual (below the period's half). What the
// rated gain falls short of the limit's is the calibration's; what the limit falls short of
// 100% is the model's. The plain family: a position model's modulation is not refitted.
struct FamilyFit {
  bool ok = false;
  std::string message;
  LaggingDomainParams params;  // the family's best fit on the log
  double length = 0.0;
  double rms = 0.0;  // fit residual [unit]
};
FamilyFit FitFamilyOnLog(std::span<const double> x, std::span<const double> y, int num_domains,
                         double length, ModelInput input, double period, int common_mode_periods);

}  // namespace xmr::compensator
