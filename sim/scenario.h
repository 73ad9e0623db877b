#pragma once
// A scenario: one YAML file mapped onto one Scenario struct composed of each module's options.
// Every key, unit and default is documented in docs/reference/scenario_keys.md (`xmrsim keys`).
// Keys carry their units.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/schedule.h"
#include "xmrsim/scale/multipole_scale.h"
#include "xmrsim/scale/read_head.h"
#include "xmrsim/sensor/bridge.h"
#include "xmrsim/sensor/electronics.h"
#include "xmrsim/sensor/jiles_atherton.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"

namespace xmr::sim {

// kStep: a uniform field switched on at t = 0 on a film magnetized along step.initial_angle_deg,
// sampled every step.duration_ns / step.samples: the ringdown of precession (film dynamics
// checks; `simulate` only, there is no position to calibrate).
enum class FieldSourceKind { kScale, kRotating, kLinear, kStep };
enum class ScaleModel { kSeries, kStrips, kCuboids };
enum class FilmSolver { kQuasiStatic, kLlg };
// The film's magnetization model: the Stoner-Wohlfarth grain ensemble (solved by `solver`) or
// vector Jiles-Atherton (integrated with CVODE; sensor/jiles_atherton.h).
enum class FilmModel { kStonerWohlfarth, kJilesAtherton };
// The frame of film.easy_axis_mean_deg for an AMR edge-domain film, whose strips lie along their
// elements (0, 45, 90, 135 deg): kStrip, each strip's length; kChip, one chip axis for every
// strip, as an anisotropy induced by one field across the wafer (docs/film.md). Drawn-grain
// films share the chip's x axis, so there the two are the same.
enum class EasyAxisFrame { kStrip, kChip };

// Validation motion: the paper's random run, back and forth at constant velocity, a sinusoid,
// or a trajectory from a CSV file (column x_deg, the reference electrical angle).
enum class MotionProfile { kRandom, kConstant, kSinusoidal, kCsv };

struct MotionSegment {
  double span_periods = 3.0;   // travel of one leg [electrical periods]
  double step_deg = 1.0;       // sampling step [electrical deg]
  int moves = 20;              // validation (random): number of moves
  double min_move_deg = 30.0;  // validation (random): shortest move [electrical deg]
  MotionProfile profile = MotionProfile::kRandom;
  int cycles = 3;   // validation (constant, sinusoidal): back-and-forth cycles
  std::string csv;  // validation (csv): trajectory file, relative to the scenario
  // validation (csv): the file's x_deg column, loaded by the scenario reader [electrical deg]
  std::vector<double> trajectory_deg;
  // calibration: electrical angle of the sweep's turn [deg, 0..360). Not 0 by default: the
  // simulated hysteresis is smallest at 0 mod 360, so a turn there shows the calibration the
  // least of it. The linear field source ignores it: its sweep spans the whole amplitude.
  double turn_deg = 90.0;
};

// Distance-scheduled compensation in `run` and `sweep`: a type calibration of `sets` sweeps at
// distances evenly spaced over [from, to] (each the scenario's calibration sweep with the
// distance set and no runout), scheduled on `variable` (the field-magnitude channel, per
// sample, or the true distance); compared with the "nominal" model, calibrated the same way at
// nominal_m, and with the in-situ calibration of the run itself. sets = 0: off.
struct ScheduleOptions {
  int sets = 0;
  double from_m = 0.0, to_m = 0.0;
  double nominal_m = 0.0;  // 0 = the middle of [from, to]
  std::string variable = "field_channel";
  compensator::ScheduleInterpolation interpolation = compensator::ScheduleInterpolation::kGeometric;
  double Nominal() const { return nominal_m > 0 ? nominal_m : 0.5 * (from_m + to_m); }
  double Distance(int k) const { return from_m + (to_m - from_m) * k / (sets - 1); }
};

struct Scenario {
  std::string name = "builtin";
  uint64_t seed = 1;
  sensor::BridgeKind sensor = sensor::BridgeKind::kAmr;
  FieldSourceKind field_source = FieldSourceKind::kScale;
  // Scale (SI inside; the YAML keys are in mm, um, T).
  scale::MultipoleScaleOptions scale;
  ScaleModel scale_model = ScaleModel::kSeries;
  double scale_width_m = 10e-3;
  int scale_poles = 201;
  scale::ScaleImperfections imperfections;
  scale::ReadHeadOptions head;
  // Uniform fields.
  double rotating_field_A_per_m = 16e3;
  double rotating_frequency_Hz = 10.0;  // field turns per second (time axis only)
  double linear_direction_rad = 0.0;
  double step_field_A_per_m = 10e-3 / 1.25663706212e-6;  // step.field_mT
  double step_direction_rad = 0.0;                       // step.direction_deg
  double step_initial_angle_rad = 0.5235987755982988;    // step.initial_angle_deg (30 deg)
  double step_duration_s = 50e-9;                        // step.duration_ns
  int step_samples = 2000;                               // step.samples
  double linear_amplitude_A_per_m = 4e3;
  // Film, bridges, electronics.
  sensor::FilmOptions film;
  FilmSolver solver = FilmSolver::kQuasiStatic;
  // LLG: the adiabatic shortcut (dynamics/film_dynamics.h AdiabaticOptions): a grain at rest
  // whose relaxation time is below this share of the sample's duration follows its minimum
  // without integration until it switches. 0 = integrate every grain-sample. Key
  // film.llg_adiabatic_ratio.
  double llg_adiabatic_ratio = 1e-3;
  FilmModel film_model = FilmModel::kStonerWohlfarth;
  EasyAxisFrame easy_axis_frame = EasyAxisFrame::kStrip;  // film.easy_axis_frame
  sensor::JilesAthertonParams jiles_atherton;  // film.jiles_atherton.* (the 1986 benchmark)
  sensor::BridgeOptions bridge;
  sensor::ElectronicsOptions electronics;
  bool ellipse_correction = true;
  // The working-range monitor (what an encoder IC watches): the readings' vector length over a
  // saturated film's amplitude must stay above this on the whole run, else the run's status is
  // "field_too_weak" (electronics.min_amplitude_ratio; 0 = no monitor).
  double min_amplitude_ratio = 0.5;
  // White noise of the read head's field-magnitude channel (EncoderSample::field_channel_T)
  // [T rms]; key electronics.field_channel_noise_mT.
  double field_channel_noise_T = 0.05e-3;
  // The working range's field-strength monitor (what an IC with a field channel watches: a
  // datasheet's minimum field): the field channel must read at least this on the whole run,
  // else the status is "field_too_weak" [T]; key electronics.min_field_mT, 0 = no monitor. The
  // default, 1 mT, is twice the default film's bulk H_K (0.5 mT): below it the bulk itself turns
  // hysteretic. Scale and rotating sources (a linear sweep passes through zero field).
  double min_field_T = 1e-3;
  // Motion.
  double speed_m_per_s = 0.01;  // [m/s] for the scale; [electrical periods/s] x period otherwise
  MotionSegment calibration{3.0, 1.0, 0, 0, MotionProfile::kRandom, 3, "", {}};
  MotionSegment validation{4.0, 1.0, 20, 30.0, MotionProfile::kRandom, 3, "", {}};
  // Compensator.
  int domains = 0;  // compensator.domains; 0 = auto (chosen by the calibration sweep, 1 to 16)
  double length_deg = 0.0;
  compensator::ModelInput model_input = compensator::ModelInput::kOutput;
  std::string mode = "auto";
  int filter_window = 0;
  // Calibration method; the whole-sweep fit's common-mode span in electrical periods (0 = 2 for
  // AMR, whose bridge error repeats every pole pair, 1 otherwise).
  compensator::CalibrationMethod calibration_method = compensator::CalibrationMethod::kWholeSweep;
  int common_mode_periods = 0;
  // "plain", or "position": the position model as a candidate, kept when it beats the plain
  // model on the first half of the validation run (HME is then reported on the second half).
  std::string model = "plain";
  int modulation_order = 2;  // the position model's Fourier order (harmonics of the period)
  int CommonModePeriods() const;
  // Ceres refinement: N (1..max_domains) and L chosen on the first half of the validation run,
  // HME reported on the second half only (for both the paper's and the refined parameters).
  bool refine = false;
  int max_domains = 6;
  ScheduleOptions schedule;

  // Length of one electrical period along the travel [m] (scale), or 0 for uniform fields.
  double period_length_m() const;
  // The bridges' options as the encoder builds them: `bridge` with the sensor's kind and, for
  // bridge.layout: position, channel B's offset of a quarter of the electrical period.
  sensor::BridgeOptions resolved_bridge() const;
};

// The built-in default (amr_default).
Scenario DefaultScenario();

// The scenario schema: every key ("scale.distance_mm"), its unit conversion and limits. Readers
// of scenario files (io/scenario_yaml.h) and `--set` go through it, so that a key means the same
// wherever it is typed.
// Sets one key from its text as written in a scenario file; `where` (file:line, or the option)
// starts every message. Throws std::invalid_argument for an unknown key or a bad value.
void SetScenarioKey(Scenario* s, const std::string& path, const std::string& text,
                    const std::string& where);
bool IsScenarioKey(const std::string& path);
// True when `path` ("film", "film.jiles_atherton") is the prefix of some key.
bool IsScenarioGroup(const std::string& path);
// One key of the schema as the reference lists it: its unit (from the key's name: "_mm" is mm;
// "" for a plain number, a choice or text), what it accepts, and the built-in default's value.
struct ScenarioKeyInfo {
  std::string key, unit, accepts, default_value;
};
// Every key, in the documented order (`xmrsim keys`, docs/reference/scenario_keys.md).
std::vector<ScenarioKeyInfo> ScenarioSchema();
// Every key with its value as scenario text, in the documented order.
std::vector<std::pair<std::string, std::string>> ScenarioKeyValues(const Scenario& s);
// Cross-key checks (module options, ADC headroom, motion); throws naming `source`.
void ValidateScenario(const Scenario& s, const std::string& source);
// Sets one key to a number, as `sweep --set` does; throws on unknown keys.
void SetScenarioValue(Scenario* s, const std::string& key, double value);

}  // namespace xmr::sim
