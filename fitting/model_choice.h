#pragma once
// The model-selection policy: one entry point from a calibration sweep (and, when there is one, a
// held-out log) to the model that is handed out. `calibrate` (CLI and Python) and `run`/`sweep`
// call it; what they add is presentation.
//
// The steps, in order:
//   1. The paper's calibration on the sweep (compensator/calibration.h): N (auto: the smallest
//      order within the residual's scatter of the best), L, the weights, and the self-check that
//      refuses a model that would not reduce the sweep's own hysteresis.
//   2. The position model (options.position, needs a held-out log): the plain and the position
//      model at the sweep's L and at each near tie of its residual, all at the plain summary's N,
//      rated on the warm part of the held-out log by the mean HME of its two halves (the whole
//      rated part's where a half is not visited both ways); the least wins, the sweep's own L
//      and the plain model on ties.
//   3. Refinement (options.refine): with a held-out log, Ceres refines every N up to
//      selection.max_domains at five L and the held-out log picks among the refined model, the
//      paper's and the identity (fitting/refine.h, SelectAndRefine); without one, the paper's
//      model is refined on the sweep.
//   4. The held-out veto (not after refinement, whose pick already rated the identity): a model
//      that makes the held-out log worse than the identity, or, when the sweep was too short to
//      self-check, gains less than the self-check's bar on it, is replaced by the identity.
// Every rating on held-out data starts warm (compensator/held_out.h): the model runs over the
// held-out log's lead (what preceded it, e.g. a run's calibration sweep) and the log itself and is
// rated once its input has spanned 2 phi_max of all the models compared.

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/fitting/refine.h"

namespace xmr::fitting {

// A log the sweep's models are rated on and never fitted to.
struct HeldOutLog {
  std::string name;                // how errors name it ("h.csv (--holdout)")
  std::string where;               // how verdicts name it ("the held-out log h.csv")
  std::span<const double> x, y;    // reference and output [unit]
  std::span<const double> lead_y;  // output that preceded it: compensated first, never rated
};

struct ModelChoiceOptions {
  compensator::CalibrationOptions calibration;  // the paper's calibration (N 0 = auto)
  compensator::CompensationMode mode = compensator::CompensationMode::kFeedOutput;
  bool position = false;     // step 2; needs a held-out log
  int modulation_order = 2;  // the position model's (0 = auto)
  bool refine = false;       // step 3
  SelectionOptions selection;
  bool verify = true;  // step 4 (when there is a held-out log)
};

// One L of step 2 with both models' selection HME (HUGE_VAL: not fitted).
struct ModelCandidate {
  compensator::CalibrationSummary plain;  // the plain model at this L
  compensator::LaggingDomainParams position;
  bool has_position = false;
  std::string position_failed;  // why the position model could not be fitted, if it could not
  double hme_plain = 0.0, hme_position = 0.0;
};

struct ModelChoice {
  // The plain calibration the model comes from (a near tie's when one won step 2); its verdict
  // says why a model was refused. !calibration.success: nothing else below is set.
  compensator::CalibrationSummary calibration;
  compensator::LaggingDomainParams params;  // what is handed out
  std::string model = "plain";              // "plain" | "position"
  // Step 2.
  std::vector<ModelCandidate> candidates;  // the sweep's L first, then its near ties
  size_t chosen_candidate = 0;
  bool by_halves = false;  // the statistic: the mean of the rated part's halves (else the whole)
  compensator::WarmStart selection_start;
  double selection_hme_plain = 0.0, selection_hme_position = 0.0;  // the chosen candidate's
  // Step 3.
  bool refined = false;
  SelectionSummary selection;  // with a held-out log
  RefineSummary refinement;    // the refined model (the search's best, or the sweep's own)
  // Step 4.
  bool verified = false, vetoed = false;
  compensator::HeldOutRating verification;
  bool compensates() const;  // some weight is non-zero
};

// A refinement that found no candidate it could calibrate and refine (its message says why).
class RefinementFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// std::invalid_argument for a position model without a held-out log, position with refine, or a
// held-out log that cannot be rated (naming held_out->name); RefinementFailed.
ModelChoice ChooseModel(std::span<const double> x, std::span<const double> y,
                        const HeldOutLog* held_out, const ModelChoiceOptions& options);

}  // namespace xmr::fitting
