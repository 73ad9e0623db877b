#pragma once
// Refinement of the Lagging-domain parameters with Ceres (the only module that links it).
//
// Objective over calibration traces (reference x, output y [unit], period P):
//   r_k = wrap(y_k - x_k) - sum_i w_i d_i(k) - h(x_k),
//   h(x) = c_0 + sum_{m=1..M} a_m cos(2 pi m x / P) + b_m sin(2 pi m x / P),
// d_i the relative play states driven by the model input (y or x), from a neutral start per
// trace. h absorbs the errors common to both directions (scale harmonics), so they do not bias
// the lags. phi_i = sum_{j<=i} exp(u_j) keeps the lags positive and ordered; w >= 0 optional.
// The play output is piecewise linear in phi: d d_i/d phi_i = +-1 while clamped, else carried
// over from the previous sample, so the Jacobian is exact almost everywhere.

#include <span>
#include <string>
#include <vector>

#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::fitting {

struct Trace {
  std::vector<double> x, y;  // reference and output [unit]
};

struct RefineOptions {
  compensator::ModelInput input = compensator::ModelInput::kOutput;
  double period = 360.0;    // [unit]; 0 = no wrapping
  int harmonics = 8;        // M, harmonics of the period in h(x) (0 = an offset only)
  bool refine_lags = true;  // false: weights (and h) only
  bool nonnegative_weights = true;
  int max_iterations = 100;
};

struct RefineSummary {
  bool success = false;
  std::string message;
  double initial_cost = 0, final_cost = 0;  // 0.5 sum r^2 [unit^2]
  int iterations = 0;
  compensator::LaggingDomainParams params;
  std::vector<double> harmonic_coefficients;  // c_0, a_1, b_1, ...
  std::string BriefReport() const;
};

// Refines `initial` on the traces; never returns parameters worse than `initial` on the objective.
RefineSummary Refine(const compensator::LaggingDomainParams& initial, std::span<const Trace> traces,
                     const RefineOptions& options);

// The objective (0.5 sum r^2) of given parameters, with h fitted by linear least squares.
double Objective(const compensator::LaggingDomainParams& params, std::span<const Trace> traces,
                 const RefineOptions& options);

// Outer search: N = 1..max_domains and L around the detected one; each candidate starts from the
// paper's calibration and is refined on `calibration`; the pick is the lowest HME after
// compensating `holdout` (never the data a caller reports on).
struct SelectionOptions {
  int max_domains = 8;
  std::vector<double> length_factors = {0.6, 0.8, 1.0, 1.25, 1.6};
  compensator::CompensationMode mode = compensator::CompensationMode::kFeedOutput;
  RefineOptions refine;
};

// What the held-out data chose: the refined model, the paper's calibration, or no compensation
// (the identity model: the paper's lags with w = 0). Never a model worse on held-out data than
// the other two.
enum class Choice { kRefined, kPaper, kNone };
const char* ToString(Choice c);  // "refined" | "paper" | "none"

struct SelectionSummary {
  bool success = false;
  std::string message;
  Choice choice = Choice::kRefined;
  compensator::LaggingDomainParams chosen;  // the parameters to compensate with
  int domains = 0;                          // of the best refined candidate
  double length = 0;
  RefineSummary refined;                  // of the best refined candidate (N and L)
  compensator::CalibrationSummary paper;  // the paper's calibration (N and L as given)
  double holdout_hme_before = 0, holdout_hme_paper = 0, holdout_hme_refined = 0;
  double holdout_hme_chosen = 0;
  compensator::WarmStart holdout_start;  // the held-out log's rated part (compensator/held_out.h)
  int candidates = 0;
  std::string BriefReport() const;
};

SelectionSummary SelectAndRefine(const Trace& calibration, const Trace& holdout,
                                 const compensator::CalibrationOptions& paper_options,
                                 const SelectionOptions& options);

}  // namespace xmr::fitting
