#include "xmrsim/sim/pipeline.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/constants.h"
#include "xmrsim/common/format.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/fitting/model_choice.h"
#include "xmrsim/fitting/refine.h"
#include "xmrsim/sensor/decoder.h"
#include "xmrsim/sim/motion.h"
#include "xmrsim/sim/sweep.h"

namespace xmr::sim {
namespace {

namespace cmp = xmr::compensator;

// Electrical reference angles of the whole run (calibration sweep, then validation run) [deg,
// unwrapped], the paper's profiles.
void Motion(const Scenario& s, std::vector<double>* cal, std::vector<double>* val) {
  const double top = 360.0 * (s.calibration.span_periods + 1.0);
  *cal = CalibrationSweep(
      top,
      top - 360.0 * s.calibration.span_periods +
          (s.field_source == FieldSourceKind::kLinear ? 0.0 : s.calibration.turn_deg),
      top, s.calibration.step_deg);  // the linear source's sweep spans -A..+A
  const MotionSegment& v = s.validation;
  const double lo = top - 360.0 * v.span_periods, mid = 0.5 * (lo + top), step = v.step_deg;
  std::vector<double> run;
  switch (v.profile) {
    case MotionProfile::kRandom:
      run = ValidationRun(lo, top, step, v.min_move_deg, v.moves, s.seed + 7);
      break;
    case MotionProfile::kConstant:  // back and forth over the span at constant velocity
      run = {mid};
      for (int c = 0; c < v.cycles; ++c)
        for (const double target : {lo, top, mid}) AppendMove(&run, run.back(), target, step);
      break;
    case MotionProfile::kSinusoidal: {  // mid + A sin(phase), no step longer than step_deg
      const double amp = 0.5 * (top - lo);
      const int64_t n = std::max<int64_t>(8, StepsOver(2.0 * kPi * amp, step, "sinusoidal motion"));
      if (n > kMaxMotionSamples / v.cycles)
        throw std::invalid_argument("motion.validation: " + std::to_string(v.cycles) +
                                    " cycles of " + std::to_string(n) +
                                    " samples exceed 2^40 samples");
      for (int64_t k = 0; k <= n * v.cycles; ++k)
        run.push_back(mid +
                      amp * std::sin(2.0 * kPi * static_cast<double>(k) / static_cast<double>(n)));
      break;
    }
    case MotionProfile::kCsv: {
      run = v.trajectory_deg;  // loaded by the scenario reader
      if (run.size() < 3)
        throw std::invalid_argument("motion.validation.csv '" + v.csv +
                                    "': the trajectory has fewer than 3 samples");
      const double shift = 360.0 * std::round((mid - run.front()) / 360.0);  // keep the phase
      for (double& x : run) x += shift;
      break;
    }
  }
  // Start the validation run where the calibration ended: move there first.
  const double start = run.front();
  const int64_t n = StepsOver(start - top, step, "motion.validation");
  val->clear();
  for (int64_t k = 1; k < n; ++k)
    val->push_back(top + (start - top) * static_cast<double>(k) / static_cast<double>(n));
  val->insert(val->end(), run.begin(), run.end());
}

}  // namespace

double EstimateSamples(const Scenario& s) {
  if (s.field_source == FieldSourceKind::kStep) return s.step_samples;
  const double span_c = 360.0 * s.calibration.span_periods;
  const double cal = (2.0 * span_c + std::abs(s.calibration.turn_deg)) / s.calibration.step_deg + 3;
  const MotionSegment& v = s.validation;
  const double span = 360.0 * v.span_periods, approach = span / v.step_deg + 2;
  double val = 0;
  switch (v.profile) {
    case MotionProfile::kRandom:  // every move at most the span
      val = static_cast<double>(v.moves) * (span / v.step_deg + 1);
      break;
    case MotionProfile::kConstant:  // mid -> lo -> top -> mid: twice the span per cycle
      val = static_cast<double>(v.cycles) * (2.0 * span / v.step_deg + 3) + 1;
      break;
    case MotionProfile::kSinusoidal:
      val = static_cast<double>(v.cycles) * std::max(8.0, std::ceil(kPi * span / v.step_deg)) + 1;
      break;
    case MotionProfile::kCsv:
      val = static_cast<double>(v.trajectory_deg.size());
      break;
  }
  return cal + approach + val;
}

double EstimateGrainSteps(const Scenario& s) {
  const EncoderModel model(s);  // cheap next to the run: it builds the grains once
  const double cost = s.film_model == FilmModel::kJilesAtherton && s.jiles_atherton.ku_J_per_m3 > 0
                          ? kAnisotropicJaStepCost
                      : s.film_model == FilmModel::kJilesAtherton ? kJilesAthertonStepCost
                      : s.solver == FilmSolver::kLlg              ? kLlgStepCost
                                                                  : 1.0;
  // A Jiles-Atherton film is one magnetization vector, whatever its grain keys say.
  const int vectors =
      s.film_model == FilmModel::kJilesAtherton ? model.films() : std::max(1, model.grains());
  return EstimateSamples(s) * std::max(1, vectors) * cost;
}

void CheckSamples(const Scenario& s, double max_samples) {
  const double est = EstimateSamples(s);
  if (!(est <= max_samples))
    throw std::invalid_argument(
        "scenario '" + s.name + "': its motion asks for about " + WholeNumber(est) +
        " samples (keys motion.calibration.* and motion.validation.*: span, step, moves, "
        "cycles); the limit is " +
        WholeNumber(max_samples) + " (raise it with --max-samples)");
}

void CheckWork(const Scenario& s, double max_samples, double max_grain_steps) {
  CheckSamples(s, max_samples);
  const double steps = EstimateGrainSteps(s);
  if (!(steps <= max_grain_steps))
    throw std::invalid_argument(
        "scenario '" + s.name + "': about " + WholeNumber(steps) +
        " grain updates (samples x grains of keys film.grains, film.hard_grains, film.edge_nodes "
        "x hk_nodes x (axis_nodes + film.end_nodes); x" +
        WholeNumber(kLlgStepCost) + " for film.solver llg, x" +
        WholeNumber(kJilesAthertonStepCost) + " for film.model jiles_atherton, x" +
        WholeNumber(kAnisotropicJaStepCost) +
        " with film.jiles_atherton.ku_J_per_m3 > 0); the limit is " + WholeNumber(max_grain_steps) +
        " (raise it with --max-grain-steps)");
}

MotionSamples MotionOf(const Scenario& s, double max_samples) {
  CheckSamples(s, max_samples);
  MotionSamples m;
  if (s.field_source == FieldSourceKind::kStep) {  // no calibration sweep: a time series
    for (int k = 0; k < s.step_samples; ++k) {
      m.x_el_deg.push_back(0.0);
      m.time_s.push_back(s.step_duration_s * k / (s.step_samples - 1));
    }
    return m;
  }
  std::vector<double> val;
  Motion(s, &m.x_el_deg, &val);
  m.calibration = m.x_el_deg.size();
  m.x_el_deg.insert(m.x_el_deg.end(), val.begin(), val.end());
  const int e_per_turn = s.sensor == sensor::BridgeKind::kAmr ? 2 : 1;
  const double period_m = s.period_length_m();
  m.time_s.resize(m.x_el_deg.size());
  // Time = travel x (seconds per electrical degree), the travel summed with Neumaier's
  // compensation: sample k of a constant-speed move lands at k dt to the last bit, rather than
  // drifting by a rounding per sample (0.6002777777777776 for 0.6002777777777778).
  const double s_per_deg = s.field_source == FieldSourceKind::kScale
                               ? period_m / (360.0 * s.speed_m_per_s)
                               : 1.0 / (360.0 * e_per_turn * s.rotating_frequency_Hz);
  double travel = 0, carry = 0;
  for (size_t k = 0; k < m.x_el_deg.size(); ++k) {
    if (k > 0) {
      const double d_el = std::abs(m.x_el_deg[k] - m.x_el_deg[k - 1]);
      const double sum = travel + d_el;
      carry += std::abs(travel) >= d_el ? (travel - sum) + d_el : (d_el - sum) + travel;
      travel = sum;
    }
    m.time_s[k] = (travel + carry) * s_per_deg;
  }
  return m;
}

std::vector<std::string> FilmDescriptions(const Scenario& s) {
  const EncoderModel model(s);
  std::vector<std::string> d;
  for (int f = 0; f < model.films(); ++f) d.push_back(model.FilmDescription(f));
  return d;
}

void Simulate(const Scenario& s, SampleSink& sink, const SimulateOptions& o) {
  CheckWork(s, o.max_samples, o.max_grain_steps);  // refused before any work
  const MotionSamples motion = MotionOf(s, o.max_samples);
  const EncoderModel model(s, o.share_end_cells);
  const size_t n = motion.x_el_deg.size(), ncal = motion.calibration;
  if (n == 0) throw std::invalid_argument("scenario '" + s.name + "': the motion has no samples");
  EncoderState state(model, motion.x_el_deg[0], motion.time_s[0], o.encoder);
  // The calibration sweep: its readings fit the decoder's Lissajous correction, which then
  // decodes the sweep itself and everything after it.
  std::vector<EncoderSample> cal(ncal);
  state.StepMany(motion.x_el_deg.data(), motion.time_s.data(), ncal, cal.data());
  if (s.ellipse_correction && ncal > 0) {
    std::vector<double> a(ncal), b(ncal);
    for (size_t k = 0; k < ncal; ++k) {
      a[k] = cal[k].signals_V.x();
      b[k] = cal[k].signals_V.y();
    }
    bool fitted = true;
    try {
      state.SetCorrection(sensor::FitEllipse(a, b));
    } catch (const std::invalid_argument&) {
      // Beyond the working range the readings need not trace an ellipse at all (a field too
      // weak to turn the film). Where the sweep's own monitors flag the point, it runs on
      // uncorrected and is reported as field_too_weak (CalibrateAndCompensate), not as a
      // failure of this stage; inside the range the failure stands.
      double amplitude = HUGE_VAL, field = HUGE_VAL;
      for (const auto& c : cal) {
        amplitude = std::min(amplitude, c.amplitude_ratio);
        field = std::min(field, c.field_channel_T);
      }
      const bool monitored =
          s.field_source == FieldSourceKind::kScale || s.field_source == FieldSourceKind::kRotating;
      if (!(amplitude < s.min_amplitude_ratio) && !(monitored && field < s.min_field_T)) throw;
      fitted = false;
    }
    if (fitted)
      for (auto& c : cal) {
        c.y_deg = state.Decode(c.signals_V);
        c.amplitude_ratio = state.AmplitudeRatio(c.signals_V);
      }
  }
  sink.Append(Segment::kCalibration, cal.data(), ncal);
  if (o.progress) o.progress(ncal, n);
  if (o.calibration_only) return;
  const size_t chunk = std::max<size_t>(1, o.chunk);
  std::vector<EncoderSample> buf(std::min(chunk, n - ncal));
  for (size_t k = ncal; k < n; k += chunk) {
    const size_t m = std::min(chunk, n - k);
    state.StepMany(motion.x_el_deg.data() + k, motion.time_s.data() + k, m, buf.data());
    sink.Append(Segment::kValidation, buf.data(), m);
    if (o.progress) o.progress(k + m, n);
  }
}

namespace {
class MemorySink final : public SampleSink {
 public:
  explicit MemorySink(Simulation* sim) : sim_(sim) {}
  void Append(Segment seg, const EncoderSample* p, size_t n) override {
    SegmentData& d = seg == Segment::kCalibration ? sim_->calibration : sim_->validation;
    for (size_t k = 0; k < n; ++k) {
      d.time_s.push_back(p[k].time_s);
      d.position_m.push_back(p[k].position);
      d.x_deg.push_back(cmp::WrapPositive(p[k].x_el_deg, 360.0));
      d.y_deg.push_back(p[k].y_deg);
      d.field.push_back(p[k].field);
      for (int f = 0; f < d.films; ++f) d.magnetization_deg.push_back(p[k].magnetization_deg[f]);
      d.amplitude_ratio.push_back(p[k].amplitude_ratio);
      d.film_saturation.push_back(p[k].film_saturation);
      d.signals_V.push_back(p[k].signals_V);
      d.field_channel_T.push_back(p[k].field_channel_T);
      d.distance_m.push_back(p[k].distance_m);
    }
  }

 private:
  Simulation* sim_;
};
}  // namespace

Simulation Simulate(const Scenario& s, const SimulateOptions& o) {
  Simulation out;
  out.scenario = s;
  out.films = FilmDescriptions(s);
  out.calibration.films = out.validation.films = static_cast<int>(out.films.size());
  MemorySink sink(&out);
  Simulate(s, sink, o);
  return out;
}

compensator::HmeResult HmeBefore(const Simulation& sim) {
  cmp::HmeOptions ho;
  ho.period_length_m = sim.scenario.period_length_m();
  return cmp::ComputeHme(sim.validation.x_deg, sim.validation.y_deg, ho);
}

namespace {

// The type calibration at one distance: the scenario's calibration sweep there, without runout,
// calibrated as the run's own sweep is; `value` is the median of the scheduling variable on it.
struct TypeSet {
  cmp::CalibrationSummary summary;
  double value = 0;
};
TypeSet CalibrateAtDistance(const Scenario& s, double distance_m, const cmp::CalibrationOptions& co,
                            bool field_channel) {
  Scenario t = s;
  t.head.distance_m = distance_m;
  t.head.runout_amplitude_m = 0;
  t.schedule.sets = 0;
  SimulateOptions so;
  so.calibration_only = true;
  const Simulation sim = Simulate(t, so);
  TypeSet r;
  r.summary = cmp::Calibrate(sim.calibration.x_deg, sim.calibration.y_deg, co);
  if (!r.summary.success)
    throw std::runtime_error("scenario '" + s.name + "': the type calibration at " +
                             FormatDouble(distance_m * 1e3) + " mm failed: " + r.summary.message);
  r.value =
      QuantilesOf(field_channel ? sim.calibration.field_channel_T : sim.calibration.distance_m)
          .median;
  return r;
}

ScheduleReport RunSchedule(const Simulation& sim, const cmp::CalibrationOptions& co,
                           const std::vector<double>& y, size_t report_from,
                           std::vector<double>* y_scheduled) {
  const Scenario& s = sim.scenario;
  const ScheduleOptions& o = s.schedule;
  ScheduleReport r;
  r.enabled = true;
  const bool field = o.variable == "field_channel";
  r.variable = o.variable;
  r.variable_unit = field ? "T" : "m";
  r.params.variable = r.variable;
  r.params.variable_unit = r.variable_unit;
  r.params.interpolation = o.interpolation;
  r.nominal_distance_m = o.Nominal();
  // Every set has the same N (the schedule interpolates domain by domain): with N auto, the
  // nominal distance's sweep chooses it for all.
  cmp::CalibrationOptions co_sets = co;
  if (co_sets.num_domains == 0)
    co_sets.num_domains =
        CalibrateAtDistance(s, r.nominal_distance_m, co, field).summary.params.num_domains();
  cmp::LaggingDomainParams nominal;
  bool nominal_found = false;
  std::vector<std::pair<double, TypeSet>> sets;  // (distance, set), ordered by value below
  for (int k = 0; k < o.sets; ++k) {
    const double d = o.Distance(k);
    sets.emplace_back(d, CalibrateAtDistance(s, d, co_sets, field));
    if (std::abs(d - r.nominal_distance_m) <= 1e-12) {
      nominal = sets.back().second.summary.params;
      nominal_found = true;
    }
  }
  // The field weakens with distance: the schedule's values ascend in the variable, not in d.
  std::sort(sets.begin(), sets.end(),
            [](const auto& a, const auto& b) { return a.second.value < b.second.value; });
  for (const auto& [d, t] : sets) {
    r.distances_m.push_back(d);
    r.values.push_back(t.value);
    r.lengths_deg.push_back(t.summary.length);
    r.self_check_gains.push_back(t.summary.self_check.valid ? t.summary.self_check.gain : NAN);
    r.compensable.push_back(t.summary.compensable);
    r.params.values.push_back(t.value);
    r.params.sets.push_back(t.summary.params);
  }
  std::string why;
  if (!r.params.IsValid(&why))
    throw std::runtime_error("scenario '" + s.name + "': compensator.schedule: " + why);
  if (!nominal_found)
    nominal = CalibrateAtDistance(s, r.nominal_distance_m, co_sets, field).summary.params;
  // The scheduling signal of every sample, as the encoder reads it.
  std::vector<double> sv;
  for (const SegmentData* d : {&sim.calibration, &sim.validation})
    sv.insert(sv.end(), (field ? d->field_channel_T : d->distance_m).begin(),
              (field ? d->field_channel_T : d->distance_m).end());
  std::vector<double> ys(y.size()), yn(y.size());
  cmp::CompensateScheduledLog(r.params, y, sv, ys, {});
  *y_scheduled = ys;
  cmp::CompensateLog(nominal, cmp::CompensationMode::kFeedOutput, y, yn, {});
  const size_t from = sim.calibration.y_deg.size() + report_from;
  const std::vector<double> xr(
      sim.validation.x_deg.begin() + static_cast<std::ptrdiff_t>(report_from),
      sim.validation.x_deg.end());
  cmp::HmeOptions ho;
  ho.period_length_m = s.period_length_m();
  const std::vector<double> ysr(ys.begin() + static_cast<std::ptrdiff_t>(from), ys.end()),
      ynr(yn.begin() + static_cast<std::ptrdiff_t>(from), yn.end());
  r.after_scheduled = cmp::ComputeHme(xr, ysr, ho);
  r.after_nominal = cmp::ComputeHme(xr, ynr, ho);
  size_t outside = 0;
  for (size_t k = from; k < sv.size(); ++k) outside += r.params.InRange(sv[k]) ? 0 : 1;
  r.outside_share = sv.size() > from ? static_cast<double>(outside) / (sv.size() - from) : 0.0;
  return r;
}

}  // namespace

cmp::CalibrationOptions CalibrationOptionsOf(const Scenario& s) {
  cmp::CalibrationOptions co;
  co.num_domains = s.domains;
  co.length = s.length_deg;
  co.input = s.model_input;
  co.period = 360.0;
  co.filter_window = s.filter_window;
  co.method = s.calibration_method;
  // Auto unless the scenario fixes it: an AMR bridge's pole-pair span first, then the sweep's
  // whole span when it fits better (pitch errors).
  co.common_mode_periods = s.common_mode_periods;
  co.auto_common_mode_first = s.CommonModePeriods();
  co.mode = cmp::ParseMode(s.mode, s.model_input);
  return co;
}

RunReport CalibrateAndCompensate(Simulation* sim) {
  const Scenario& s = sim->scenario;
  if (s.field_source == FieldSourceKind::kStep)
    throw std::invalid_argument("scenario '" + s.name +
                                "': key 'field_source' = step is a film dynamics check with no "
                                "position to calibrate; expected `xmrsim simulate`");
  RunReport r;
  cmp::CalibrationOptions co = CalibrationOptionsOf(s);
  r.mode = *co.mode;
  const cmp::CalibrationOptions type_options = co;  // each type calibration chooses its own
  // The working-range monitor, before anything is calibrated.
  r.min_amplitude_ratio = HUGE_VAL;
  for (const SegmentData* d : {&sim->calibration, &sim->validation})
    for (double a : d->amplitude_ratio) r.min_amplitude_ratio = std::min(r.min_amplitude_ratio, a);
  // What an encoder IC that sets its gain at calibration checks: the vector length against its
  // median over the calibration sweep, lowest and highest over the run (reported only).
  if (!sim->calibration.amplitude_ratio.empty()) {
    std::vector<double> a = sim->calibration.amplitude_ratio;
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    const double median = a[a.size() / 2];
    if (median > 0) {  // a film with no signal at all has no calibrated amplitude to compare
      r.amplitude_over_calibrated_min = HUGE_VAL;
      r.amplitude_over_calibrated_max = 0;
      for (const SegmentData* d : {&sim->calibration, &sim->validation})
        for (double v : d->amplitude_ratio) {
          r.amplitude_over_calibrated_min = std::min(r.amplitude_over_calibrated_min, v / median);
          r.amplitude_over_calibrated_max = std::max(r.amplitude_over_calibrated_max, v / median);
        }
    }
  }
  r.min_field_T = HUGE_VAL;
  for (const SegmentData* d : {&sim->calibration, &sim->validation})
    for (double b : d->field_channel_T) r.min_field_T = std::min(r.min_field_T, b);
  r.field_monitored =
      s.field_source == FieldSourceKind::kScale || s.field_source == FieldSourceKind::kRotating;
  r.in_range = !(r.min_amplitude_ratio < s.min_amplitude_ratio) &&
               !(r.field_monitored && r.min_field_T < s.min_field_T);
  // The model: the policy of fitting/model_choice.h, with the first half of the validation run
  // held out (after the calibration sweep, which the model runs over first, as the encoder
  // would). The second half is then reported whenever the first chose or vetoed.
  const size_t half = sim->validation.x_deg.size() / 2;
  const std::span<const double> vx(sim->validation.x_deg), vy(sim->validation.y_deg);
  const fitting::HeldOutLog held_out{
      "scenario '" + s.name + "': the first half of the validation run",
      "held-out motion (the first half of the validation run; before and after are rated on the "
      "second half)",
      vx.first(half), vy.first(half), sim->calibration.y_deg};
  if (s.model == "position" && s.refine)
    throw std::invalid_argument("scenario '" + s.name +
                                "': keys 'compensator.model' = position and "
                                "'compensator.refine' = true cannot be combined");
  fitting::ModelChoiceOptions mo;
  mo.calibration = co;
  mo.mode = r.mode;
  mo.position = s.model == "position";
  mo.modulation_order = s.modulation_order;
  mo.refine = s.refine;
  mo.selection.max_domains = s.max_domains;
  mo.verify = s.schedule.sets == 0;  // a schedule compares its own models
  fitting::ModelChoice mc;
  try {
    mc = fitting::ChooseModel(sim->calibration.x_deg, sim->calibration.y_deg,
                              half > 0 ? &held_out : nullptr, mo);
  } catch (const fitting::RefinementFailed& e) {
    throw std::runtime_error("scenario '" + s.name + "': refinement failed: " + e.what());
  }
  r.calibration = mc.calibration;
  if (r.calibration.success) co.common_mode_periods = r.calibration.common_mode_periods;
  if (!r.calibration.success && !r.in_range) {
    // Out of range and not even calibratable: report the point as such, uncompensated.
    cmp::HmeOptions ho;
    ho.period_length_m = s.period_length_m();
    sim->calibration.y_comp_deg = sim->calibration.y_deg;
    sim->validation.y_comp_deg = sim->validation.y_deg;
    r.before = r.after = cmp::ComputeHme(sim->validation.x_deg, sim->validation.y_deg, ho);
    r.final_params = cmp::LaggingDomainParams{{1.0}, {0.0}, 360.0, {}};
    r.gain = 0;
    r.status = "field_too_weak";
    return r;
  }
  if (!r.calibration.success && s.schedule.sets > 0) {
    // A scheduled run compares models: an in-situ sweep that cannot be calibrated (runout
    // along it breaks the saturation the calibration looks for) leaves the identity in situ.
    r.calibration.compensable = false;
    r.calibration.verdict = "the in-situ calibration failed: " + r.calibration.message;
    r.calibration.params = cmp::LaggingDomainParams{{1.0}, {0.0}, 360.0, {}};
    mc.params = r.calibration.params;
  } else if (!r.calibration.success) {
    throw std::runtime_error("scenario '" + s.name +
                             "': calibration failed: " + r.calibration.message);
  }
  cmp::LaggingDomainParams params = mc.params;
  size_t report_from = 0;  // first validation sample rated
  if (mo.position) {
    for (const fitting::ModelCandidate& m : mc.candidates)
      r.length_candidates.push_back(
          {m.plain.length, m.plain, m.position, m.hme_plain, m.hme_position});
    r.length_chosen_held_out = mc.chosen_candidate > 0;
    r.selection_hme_plain = mc.selection_hme_plain;
    r.selection_hme_position = mc.selection_hme_position;
    r.model_chosen = mc.model;
    report_from = half;
  }
  if (mc.refined) {
    const fitting::SelectionSummary& sel = mc.selection;
    report_from = half;
    r.refined = true;
    r.refinement = sel.BriefReport();
    r.refinement_choice = fitting::ToString(sel.choice);
    r.refined_domains = sel.domains;
    r.refined_length = sel.length;
    r.initial_objective = sel.refined.initial_cost;
    r.refined_objective = sel.refined.final_cost;
  }
  if (mc.verified) {
    r.verified = true;
    r.vetoed = mc.vetoed;
    r.verification_hme_before = mc.verification.before.hme;
    r.verification_hme_after = mc.verification.after.hme;
    if (mc.vetoed) {
      r.model_chosen = "plain";
      report_from = half;
    }
  }
  // The identity ran (refused by the guard, or chosen on held-out data): nothing compensated.
  bool identity = true;
  for (double w : params.w) identity = identity && w == 0.0;
  if (identity) r.status = "not_compensated";
  r.final_params = params;
  // The compensator runs through the whole log, as it would in the encoder.
  std::vector<double> y = sim->calibration.y_deg;
  y.insert(y.end(), sim->validation.y_deg.begin(), sim->validation.y_deg.end());
  std::vector<double> yc(y.size());
  cmp::CompensateLog(params, r.mode, y, yc, {});
  const auto split = yc.begin() + static_cast<std::ptrdiff_t>(sim->calibration.y_deg.size());
  sim->calibration.y_comp_deg.assign(yc.begin(), split);
  sim->validation.y_comp_deg.assign(split, yc.end());
  cmp::HmeOptions ho;
  ho.period_length_m = s.period_length_m();
  const auto tail = [&](const std::vector<double>& v) {
    return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(report_from), v.end());
  };
  const std::vector<double> xr = tail(sim->validation.x_deg);
  r.before = cmp::ComputeHme(xr, tail(sim->validation.y_deg), ho);
  r.after = cmp::ComputeHme(xr, tail(sim->validation.y_comp_deg), ho);
  if (r.refined) {  // the paper's parameters on the same rated half, for comparison
    std::vector<double> yp(y.size());
    cmp::CompensateLog(r.calibration.params, r.mode, y, yp, {});
    std::vector<double> ypv(
        yp.begin() + static_cast<std::ptrdiff_t>(sim->calibration.y_deg.size() + report_from),
        yp.end());
    r.paper_after = cmp::ComputeHme(xr, ypv, ho);
  }
  if (!r.before.valid || !r.after.valid)
    throw std::runtime_error("HME: " + r.before.message + " / " + r.after.message);
  r.gain = cmp::Gain(r.before.hme, r.after.hme);
  r.gain_interval =
      cmp::BootstrapGain(xr, tail(sim->validation.y_deg), tail(sim->validation.y_comp_deg), ho);
  r.rated_from = report_from;
  // The model-family limit: the chosen family fitted on the rated samples themselves.
  if (r.calibration.success && r.calibration.length > 0) {
    const int n = std::max(1, r.final_params.num_domains());
    const cmp::FamilyFit fit =
        cmp::FitFamilyOnLog(xr, tail(sim->validation.y_deg), n, r.calibration.length,
                            r.calibration.input, 360.0, r.calibration.common_mode_periods);
    r.family_limit.message = fit.message;
    if (fit.ok) {
      std::vector<double> yl(y.size());
      cmp::CompensateLog(fit.params, r.mode, y, yl, {});
      const std::vector<double> ylv(
          yl.begin() + static_cast<std::ptrdiff_t>(sim->calibration.y_deg.size() + report_from),
          yl.end());
      r.family_limit.after = cmp::ComputeHme(xr, ylv, ho);
      r.family_limit.valid = r.family_limit.after.valid;
      r.family_limit.gain = cmp::Gain(r.before.hme, r.family_limit.after.hme);
      r.family_limit.length = fit.length;
      r.family_limit.domains = n;
    }
  }
  if (!r.in_range) r.status = "field_too_weak";
  if (s.schedule.sets > 0) {
    std::vector<double> ys;
    r.schedule = RunSchedule(*sim, type_options, y, report_from, &ys);
    const auto at = ys.begin() + static_cast<std::ptrdiff_t>(sim->calibration.y_deg.size());
    sim->calibration.y_comp_scheduled_deg.assign(ys.begin(), at);
    sim->validation.y_comp_scheduled_deg.assign(at, ys.end());
    if (!r.schedule.after_scheduled.valid || !r.schedule.after_nominal.valid)
      throw std::runtime_error("HME (schedule): " + r.schedule.after_scheduled.message + " / " +
                               r.schedule.after_nominal.message);
    r.schedule.gain_scheduled = cmp::Gain(r.before.hme, r.schedule.after_scheduled.hme);
    r.schedule.gain_nominal = cmp::Gain(r.before.hme, r.schedule.after_nominal.hme);
  }
  cmp::SuitabilityOptions so;
  so.settle_length = r.calibration.length;
  r.suitability = cmp::Suitability(sim->calibration.x_deg, sim->calibration.y_deg, so);
  return r;
}

}  // namespace xmr::sim
