#pragma once
// Calibration of the Lagging-domain model from one sweep (Domajnko & Krizaj 2018, section 2.1).
//
// The sensor moves monotonically one way, turns at t1 and moves back. After the turn the domain
// of lag phi_i stays put until the input has travelled 2 phi_i, so with phi_i = i L / (2N) the
// error after the turn is piecewise linear in the model input u with N segments of length L/N
// and slopes
//   k_j = de/du = -sum_{i>=j} w_i   =>   w_N = -k_N,  w_j = k_{j+1} - k_j,
// the same for down-turn-up and up-turn-down sweeps. The error stops changing at the saturation
// point t2, where the input has travelled L. Errors common to both directions (scale harmonics,
// pitch errors) are removed first by subtracting the pre-turn branch's error at the same
// reference position, so they do not leak into the slopes.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::compensator {

// kWholeSweep (default): the whole sweep fitted at once, e = h(x) + sum w_i d_i(u) with w >= 0
//   and the common mode h a periodic spline (compensator/whole_sweep_fit.h); L by least residual.
// kPaper: the paper's segment-wise line fit of the post-turn error (section 2.1, above).
enum class CalibrationMethod { kWholeSweep, kPaper };
const char* ToString(CalibrationMethod m);
CalibrationMethod ParseCalibrationMethod(const std::string& s);  // "whole_sweep" | "paper"

// The common mode's longest span [periods], and the residual cut that a longer one must bring.
inline constexpr int kMaxCommonModePeriods = 16;
inline constexpr double kCommonModeGain = 0.1;

// Automatic model order (num_domains = 0, modulation_order = 0): the orders tried, and the first
// calibration's N, whose L the scan shares. 16 is the firmware core's XMR_LD_MAX_DOMAINS, so
// every automatic model runs on the core as built by default.
inline constexpr int kMaxAutoDomains = 16;
inline constexpr int kAutoFirstDomains = 5;
inline constexpr int kMaxAutoModulationOrder = 8;

// One order tried by the automatic search: its fit's mean squared residual over `samples`.
struct OrderCandidate {
  int order = 0;
  bool fitted = false;
  double mean_square = 0.0;
  size_t samples = 0;
};

enum class LengthBasis { kPlateau, kShortPlateau, kTurnBack };
const char* ToString(LengthBasis b);  // "plateau" | "short_plateau" | "turn_back"

struct CalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kWholeSweep;
  // Whole sweep: the common mode's span in periods (an AMR bridge's repeats every pole pair: 2),
  // 1 to kMaxCommonModePeriods; 0 = auto: 1, then 2, then the sweep's whole span (pitch errors),
  // each kept when it cuts the fit residual by over kCommonModeGain.
  int common_mode_periods = 1;
  // Auto: the span tried first (2 for an AMR log, whose pole-pair error is known: one is then
  // not tried).
  int auto_common_mode_first = 1;
  // Whole sweep: the position model, the weights scaled by a Fourier series of this order in the
  // model input u mod period (the measured angle), tabulated in `modulation_cells` cells
  // (LaggingDomainParams::modulation). Feed-output mode only. Fragile from one sweep: callers
  // keep it only when it beats the plain model on held-out data.
  bool position_model = false;
  int modulation_order = 2;  // 0 = auto, up to kMaxAutoModulationOrder
  int modulation_cells = 64;
  // Number of domains N (>= 1); 0 = auto: chosen by the sweep's fit residual up to
  // kMaxAutoDomains (CalibrationSummary::domains_scan).
  int num_domains = 5;
  // Saturation length L [input unit]; 0 = detect it from the sweep.
  double length = 0.0;
  // Signal fed to the model: the sensor output (the paper's choice) or the reference.
  ModelInput input = ModelInput::kOutput;
  // Input period [input unit]; 0 = positions do not wrap.
  double period = 360.0;
  // Non-causal Hamming smoothing of the post-turn error [samples, odd]; 0 or 1 = off.
  int filter_window = 0;
  // Subtract the pre-turn branch's error at the same position (removes common-mode errors).
  bool remove_common_mode = true;
  // A segment with fewer samples than this gets a warning; fewer than 3 fails the calibration.
  int min_samples_per_segment = 10;
  // Backward reference steps up to this size [input unit] do not count as a reversal of the
  // sweep; < 0 = 1e-9 of the sweep's span.
  double monotonic_tolerance = -1.0;
  // Do no harm: the calibrated model compensates its own sweep; where the gain on it falls below
  // this, the calibration hands out the identity model (w = 0) with the verdict "not
  // compensable". Negative: never refuse (the rating is still reported).
  double min_self_check_gain = 0.15;
  // false: no self-check at all (a raw fit that only its residual will judge: the automatic
  // order's scan). The model is then handed out unrated.
  bool rate_model = true;
  // When the lagging fit finds no weight, try the loop as a leading one (weights <= 0).
  bool allow_leading = true;
  // How the model will compensate (the self-check compensates the same way); default: the mode
  // that matches `input` (DefaultMode).
  std::optional<CompensationMode> mode;

  bool IsValid(std::string* why) const;
};

// The calibrated model rated on its own sweep: the sweep compensated from its start, as the
// encoder would run it, and HME before and after compared where the pre-turn branch has
// travelled at least one period (or 2 L without a period), past its start transient.
struct SelfCheck {
  bool valid = false;  // false: too little of the sweep is settled to rate it (no verdict)
  std::string message;
  double hme_before = 0.0, hme_after = 0.0;  // [unit]
  double gain = 0.0;                         // 1 - after / before
  size_t samples = 0;                        // samples rated
  // The whole sweep, compensated from a neutral start and rated from its first sample: what
  // `compensate` + `hme` measure on the same file. It includes the start transients of the film
  // and of the model, which the self-check leaves out; it decides nothing.
  double whole_hme_before = 0.0, whole_hme_after = 0.0, whole_gain = 0.0;
  bool whole_valid = false;
};

struct CalibrationSummary {
  bool success = false;
  std::string message;                // why it failed, or "ok"
  std::vector<std::string> warnings;  // non-fatal findings (negative weights, short segments, ...)
  // Sample index of a failure's cause, when there is one (else npos); the CLI maps it to a line.
  size_t failure_index = static_cast<size_t>(-1);

  CalibrationMethod method = CalibrationMethod::kWholeSweep;
  int common_mode_periods = 1;
  // Position model: g(u) = 1 + sum (a_k cos + b_k sin) after c0 was folded into w.
  std::vector<double> modulation_coefficients;  // a_1, b_1, ..., relative to c0
  int direction = 0;                            // -1: down-turn-up, +1: up-turn-down (first pass)
  size_t turn_index = 0;                        // t1
  size_t saturation_index = 0;                  // t2, first post-turn sample with travel >= L
  double length = 0.0;                          // L [input unit]
  bool length_detected = false;                 // L found automatically
  // What placed a detected L (whole-sweep method): a plateau at least as long as L; a shorter
  // plateau (the sweep turns back before 2 L); or none (L is where the sweep turned back).
  LengthBasis length_basis = LengthBasis::kPlateau;
  // With L found automatically (whole-sweep method): up to 4 other L, spread over those whose
  // fit residual lies within its own statistical scatter (sqrt(2 / n) of the mean square) of
  // the best; the sweep cannot tell them from the chosen L, a held-out log can (sim/pipeline).
  std::vector<double> length_candidates;
  double pre_turn_travel = 0.0;   // reference travel before the turn [input unit]
  double post_turn_travel = 0.0;  // model-input travel after the turn [input unit]
  std::vector<double> slopes;     // k_j, j = 1..N [1]
  std::vector<size_t> segment_samples;
  double fit_rms = 0.0;    // RMS residual of the piecewise fit incl. the plateau [unit]
  size_t fit_samples = 0;  // the samples that residual is over
  // Automatic order: every N (or position-model order) tried, at the first calibration's L. The
  // chosen one is the smallest whose mean square lies within sqrt(2 / n) of the least.
  bool domains_auto = false;
  std::vector<OrderCandidate> domains_scan;
  std::vector<OrderCandidate> modulation_scan;
  int modulation_order = 0;    // the position model's order (0: no position model)
  LaggingDomainParams params;  // phi, w, period
  ModelInput input = ModelInput::kOutput;
  // Do no harm. compensable = false: params carry the fitted lags with w = 0 (the identity),
  // fitted_w the weights that were refused, verdict says why.
  SelfCheck self_check;
  bool compensable = true;
  std::string verdict;
  std::vector<double> fitted_w;
  bool no_lag_found = false;  // the lagging fit's weights were all 0
  bool leading = false;       // fitted as a leading loop (weights <= 0)

  std::string BriefReport() const;
};

// Refuses a summary's model: `refused_w` (the weights of the model that was chosen) are kept in
// fitted_w, params become the identity (w = 0), compensable = false, verdict set.
void RefuseModel(CalibrationSummary* summary, std::vector<double> refused_w, std::string verdict);

// Held-out verification: when the chosen model makes held-out data worse (hme_after >
// hme_before), refuses it (RefuseModel) with a verdict naming `where`, both HMEs and the sweep's
// own self-check gain, and returns true. When the self-check could not rate the model (a sweep
// too short to settle), the held-out log stands in for it with its bar: a gain below
// `min_gain_without_self_check` (CalibrationOptions::min_self_check_gain) is refused too.
bool VetoOnHeldOut(CalibrationSummary* summary, const std::vector<double>& chosen_w,
                   bool position_model, const std::string& where, double hme_before,
                   double hme_after, double min_gain_without_self_check);

// x: reference [unit], y: sensor output [unit], one sample each, one sweep.
CalibrationSummary Calibrate(std::span<const double> x, std::span<const double> y,
                             const CalibrationOptions& options);

// Rates `params` on the sweep (x, y) as Calibrate's self-check does; `settle_travel` [unit] is
// how far the pre-turn branch must have travelled at a rated sample.
SelfCheck RateOnSweep(std::span<const double> x, std::span<const double> y,
                      const LaggingDomainParams& params, CompensationMode mode, double period,
                      double settle_travel);

// Non-causal Hamming-window smoothing (window normalized; shortened and renormalized at the ends).
std::vector<double> HammingSmooth(std::span<const double> v, int window);

}  // namespace xmr::compensator
