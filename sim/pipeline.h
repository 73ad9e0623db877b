#pragma once
// The virtual encoder end to end:
//   motion -> field at each element -> film -> bridges -> electronics -> decoded y
// then calibrate on the calibration segment, compensate the validation segment, HME and gain.

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/sim/encoder.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::sim {

struct SegmentData {
  std::vector<double> time_s;      // [s]
  std::vector<double> position_m;  // head position [m] (field angle [rad] for uniform fields)
  std::vector<double> x_deg;       // reference electrical angle [deg], [0, 360)
  std::vector<double> y_deg;       // decoded output [deg], [0, 360)
  std::vector<double> y_comp_deg;  // compensated output [deg] (after Run)
  std::vector<double> y_comp_scheduled_deg;  // by the distance schedule [deg] (scheduled runs)
  std::vector<Eigen::Vector3d> field;        // applied field at the chip centre [A/m]
  int films = 1;                             // films on the chip (EncoderModel::films)
  std::vector<double> magnetization_deg;     // [sample * films + film] mean magnetization angle,
                                             // film frame [deg]
  std::vector<double> amplitude_ratio;       // readings' vector length / saturated amplitude [1]
  std::vector<double> film_saturation;       // smallest |<m>| over the films [1]
  std::vector<Eigen::Vector2d> signals_V;    // ADC readings of channels A and B [V]
  std::vector<double> field_channel_T;       // the read head's field-magnitude channel [T]
  std::vector<double> distance_m;            // true sensing distance [m]
};

struct Simulation {
  Scenario scenario;
  std::vector<std::string> films;  // EncoderModel::FilmDescription of each film
  SegmentData calibration, validation;
};

enum class Segment { kCalibration, kValidation };

// Where Simulate puts the samples, chunk by chunk in order: the whole calibration sweep first
// (its decoder correction is fitted on it), then the validation run in chunks.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void Append(Segment segment, const EncoderSample* samples, size_t n) = 0;
};

// The most samples a run may ask for by default (calibration sweep + validation run): 10^7
// samples take about 5 minutes per 1,000 grains on one core and 1.2 GB in `run`.
constexpr double kDefaultMaxSamples = 1e7;

// An upper bound of the samples the scenario's motion asks for, computed from its keys without
// generating it (so that a typo such as a 1e-9 deg step is refused at once).
double EstimateSamples(const Scenario& scenario);

// The most grain updates a run may ask for by default: samples x grains over all films, an LLG
// grain-sample counted as kLlgStepCost quasi-static ones and a Jiles-Atherton sample as
// kJilesAthertonStepCost. 10^11 is about half an hour on one core at the measured 59 M
// grain-steps/s (bench/film_bench).
constexpr double kDefaultMaxGrainSteps = 1e11;
// bench/pipeline_bench BM_FilmModel, per grain-sample against the quasi-static film: LLG 167
// with the adiabatic shortcut and 570 without it (amr_default as LLG: 350, 118 s vs 0.34 s);
// isotropic Jiles-Atherton 1,385.
constexpr double kLlgStepCost = 600;
constexpr double kJilesAthertonStepCost = 1400;
// A Jiles-Atherton film with anisotropy (its anhysteretic a quadrature): 35,800 quasi-static
// grain-steps per sample in bench/pipeline_bench BM_FilmModel.
constexpr double kAnisotropicJaStepCost = 36000;

// samples x grains (x the step cost of a time-integrated film), from the keys.
double EstimateGrainSteps(const Scenario& scenario);
// Throws std::invalid_argument naming the keys, the estimate and the limit (and the option
// that raises it) when the scenario asks for more samples or grain updates than allowed.
void CheckWork(const Scenario& scenario, double max_samples, double max_grain_steps);

struct SimulateOptions {
  EncoderOptions encoder;  // threads and kernels: the same bits for any choice
  // EncoderModel's: chip-frame strips solve their shared end cells once (false: each its own
  // copy, the same film; a benchmark's baseline).
  bool share_end_cells = true;
  double max_samples = kDefaultMaxSamples;  // refused beyond (std::invalid_argument)
  double max_grain_steps = kDefaultMaxGrainSteps;
  size_t chunk = 4096;  // validation samples per Append
  // Only the calibration sweep (a type calibration at another distance): Append is called for
  // the calibration segment alone.
  bool calibration_only = false;
  // Called after every chunk with the samples done and the total (progress reports).
  std::function<void(size_t done, size_t total)> progress;
};

// The samples of the scenario's motion: the reference electrical angle [deg, unwrapped] and the
// time [s] of every sample of the calibration sweep and of the validation run.
struct MotionSamples {
  std::vector<double> x_el_deg, time_s;
  size_t calibration = 0;  // the first `calibration` samples are the sweep
};
// Throws std::invalid_argument when EstimateSamples exceeds max_samples.
MotionSamples MotionOf(const Scenario& scenario, double max_samples = kDefaultMaxSamples);
// Throws std::invalid_argument (naming the keys, the estimate and the limit) when
// EstimateSamples exceeds max_samples.
void CheckSamples(const Scenario& scenario, double max_samples);
// EncoderModel::FilmDescription of every film of the scenario's chip.
std::vector<std::string> FilmDescriptions(const Scenario& scenario);

// Deterministic: the same scenario (and seed) gives the same bits, whatever the options.
// Memory: O(grains + calibration sweep + chunk) besides what the sink keeps.
void Simulate(const Scenario& scenario, SampleSink& sink, const SimulateOptions& options = {});
// Into memory.
Simulation Simulate(const Scenario& scenario, const SimulateOptions& options = {});

// Distance-scheduled compensation of a run (scenario.schedule, compensator/schedule.h): the type
// calibration's sets, and the validation run compensated by the schedule (per sample) and by
// the nominal model, rated on the same samples as RunReport::after.
struct ScheduleReport {
  bool enabled = false;
  std::string variable, variable_unit;  // "field_channel" [T] or "distance" [m]
  std::vector<double> distances_m, values, lengths_deg, self_check_gains;
  std::vector<bool> compensable;
  double nominal_distance_m = 0;
  compensator::HmeResult after_scheduled, after_nominal;
  double gain_scheduled = 0, gain_nominal = 0;
  // Share of the rated samples whose scheduling value lay outside the calibrated range.
  double outside_share = 0;
  compensator::ScheduledParams params;
};

// One L rated on held-out data (RunReport::length_candidates).
struct LengthCandidate {
  double length = 0;                                 // L [deg]
  compensator::CalibrationSummary plain;             // the plain model's calibration at L
  compensator::LaggingDomainParams position_params;  // the position model's at L
  double hme_plain = 0, hme_position = 0;  // selection HME, first half of the validation [deg]
};

// The model-family limit on the rated samples (compensator/held_out.h, FitFamilyOnLog): the
// chosen model's family fitted on the reported validation samples themselves, then run over the
// whole log as the chosen model is and rated on the same samples.
struct FamilyLimit {
  bool valid = false;
  std::string message;
  compensator::HmeResult after;
  double gain = 0.0;
  double length = 0.0;
  int domains = 0;
};

struct RunReport {
  compensator::CalibrationSummary calibration;
  FamilyLimit family_limit;
  compensator::CompensationMode mode = compensator::CompensationMode::kFeedOutput;
  compensator::HmeResult before, after;
  // The gain's bootstrap interval over the rated passes (compensator::BootstrapGain).
  compensator::GainInterval gain_interval;
  double gain = 0.0;
  size_t rated_from =
      0;  // the first validation sample rated (half of it when the first half chose)
  // "ok"; "not_compensated": the calibration refused its model (it would not reduce the
  // hysteresis of its own sweep, or it made held-out motion worse: `verified` below), the
  // identity model ran, so after == before and gain == 0;
  // "field_too_weak": the working-range monitor tripped (the readings' vector length fell below
  // scenario.min_amplitude_ratio of a saturated film's): the point is outside the encoder's
  // working range, whatever the compensation did (identity when the calibration failed).
  std::string status = "ok";
  double min_amplitude_ratio = 0;  // over the whole run (calibration sweep and validation)
  double min_field_T = 0;          // the field channel's lowest reading over the whole run [T]
  // The readings' vector length against its median over the calibration sweep, lowest and
  // highest over the whole run: what an encoder IC that sets its gain at calibration watches
  // (the iC-TW28 flags outside 60-120% of its calibrated value). Reported, not in the status.
  double amplitude_over_calibrated_min = 0, amplitude_over_calibrated_max = 0;
  bool in_range = true;
  bool field_monitored = false;  // the field-strength monitor applies (scale, rotating sources)
  // The paper's suitability test on the calibration sweep: how constant the hysteresis is.
  compensator::SuitabilityResult suitability;
  // With scenario.refine: before/after are rated on the second half of the validation run;
  // paper_after is the paper's calibration on the same half; `refinement` describes the pick.
  bool refined = false;
  compensator::LaggingDomainParams final_params;  // the parameters that compensated
  compensator::HmeResult paper_after;
  std::string refinement;
  std::string refinement_choice;
  // With compensator.model: position: the model kept ("plain" or "position") and both
  // candidates' selection HME on the first half of the validation run, which chose (the mean
  // HME of its two quarters; the whole half's where a quarter is not visited both ways).
  std::string model_chosen = "plain";
  double selection_hme_plain = 0,
         selection_hme_position = 0;  // "refined" | "paper" | "none", picked on held-out data
  // Also with compensator.model: position: every L rated, the sweep's own first and then its
  // near ties (CalibrationSummary::length_candidates), each with both models' selection HME
  // (HUGE_VAL: the position model was not fitted). length_chosen_held_out: a near tie won, and
  // `calibration` is its summary.
  std::vector<LengthCandidate> length_candidates;
  bool length_chosen_held_out = false;
  // Held-out verification (every run but refine and schedule ones, whose model has weight):
  // HME of the first half of the validation run without and with the chosen model. When the
  // model makes it worse, the identity is handed out (status "not_compensated", the
  // calibration's verdict says why) and before/after are rated on the second half.
  bool verified = false, vetoed = false;
  double verification_hme_before = 0, verification_hme_after = 0;
  int refined_domains = 0;
  double refined_length = 0;
  double initial_objective = 0, refined_objective = 0;
  ScheduleReport schedule;
};

// HME of the uncompensated validation run (needs no calibration).
compensator::HmeResult HmeBefore(const Simulation& sim);

// The calibration options a scenario's compensator keys give (angles in degrees, period 360).
compensator::CalibrationOptions CalibrationOptionsOf(const Scenario& scenario);

// Calibrates on sim->calibration and chooses the model (fitting/model_choice.h, the first half of
// the validation run held out), compensates both segments (fills y_comp_deg), rates validation.
RunReport CalibrateAndCompensate(Simulation* sim);

}  // namespace xmr::sim
