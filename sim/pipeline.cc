#include "sim/pipeline.h"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "common/constants.h"
#include "compensator/angle.h"
#include "dynamics/film_dynamics.h"
#include "fitting/refine.h"
#include "scale/cuboid_scale.h"
#include "scale/multipole_scale.h"
#include "scale/read_head.h"
#include "sensor/bridge.h"
#include "sensor/decoder.h"
#include "sensor/electronics.h"
#include "sensor/film_state.h"
#include "sensor/stoner_wohlfarth.h"
#include "sim/motion.h"

namespace xmr::sim {
namespace {

namespace cmp = xmr::compensator;

std::unique_ptr<scale::FieldSource> MakeScale(const Scenario& s) {
  if (s.scale_model == ScaleModel::kSeries && s.imperfections.pitch_sigma_m == 0 &&
      s.imperfections.magnetization_sigma == 0)
    return std::make_unique<scale::MultipoleSeries>(s.scale);
  const auto layout = scale::MakePoleLayout(s.scale, s.scale_poles, s.imperfections);
  if (s.scale_model == ScaleModel::kCuboids)
    return std::make_unique<scale::CuboidScale>(s.scale, layout, s.scale_width_m);
  return std::make_unique<scale::StripScale>(s.scale, layout);
}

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
      for (int c = 0; c < v.cycles; ++c) {
        for (const double target : {lo, top, mid}) {
          const double from = run.back();
          const int n = std::max(1, static_cast<int>(std::ceil(std::abs(target - from) / step)));
          for (int k = 1; k <= n; ++k) run.push_back(from + (target - from) * k / n);
        }
      }
      break;
    case MotionProfile::kSinusoidal: {  // mid + A sin(phase), no step longer than step_deg
      const double amp = 0.5 * (top - lo);
      const int n = std::max(8, static_cast<int>(std::ceil(2.0 * kPi * amp / step)));
      for (int k = 0; k <= n * v.cycles; ++k)
        run.push_back(mid + amp * std::sin(2.0 * kPi * k / n));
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
  const int n = std::max(1, static_cast<int>(std::ceil(std::abs(start - top) / step)));
  val->clear();
  for (int k = 1; k < n; ++k) val->push_back(top + (start - top) * k / n);
  val->insert(val->end(), run.begin(), run.end());
}

}  // namespace

namespace {

// The read head's elements grouped by film: one film per distinct (location, bias). TMR free
// layers feel their junction's interlayer coupling along its reference direction.
struct FilmLayout {
  std::vector<Eigen::Vector3d> locations;  // distinct element offsets [m]
  std::vector<int> loc_of;                 // element -> location
  struct Group {
    int loc;
    Eigen::Vector2d bias;  // [A/m], film frame
  };
  std::vector<Group> groups;
  std::vector<int> group_of;  // element -> film
};

FilmLayout LayOutFilms(const Scenario& s, const sensor::Bridges& bridges,
                       const sensor::BridgeOptions& bo) {
  FilmLayout f;
  const auto& el = bridges.elements();
  f.loc_of.resize(el.size());
  f.group_of.resize(el.size());
  for (size_t e = 0; e < el.size(); ++e) {
    const Eigen::Vector3d off = el[e].offset_m;
    size_t l = 0;
    while (l < f.locations.size() && (f.locations[l] - off).norm() > 1e-12) ++l;
    if (l == f.locations.size()) f.locations.push_back(off);
    f.loc_of[e] = static_cast<int>(l);
  }
  for (size_t e = 0; e < el.size(); ++e) {
    Eigen::Vector2d bias = Eigen::Vector2d::Zero();
    if (s.sensor == sensor::BridgeKind::kTmr && bo.free_layer_coupling_A_per_m != 0) {
      const double a = el[e].axis_rad;
      bias = bo.free_layer_coupling_A_per_m * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    size_t g = 0;
    while (g < f.groups.size() &&
           (f.groups[g].loc != f.loc_of[e] || (f.groups[g].bias - bias).norm() > 1e-9))
      ++g;
    if (g == f.groups.size()) f.groups.push_back({f.loc_of[e], bias});
    f.group_of[e] = static_cast<int>(g);
  }
  return f;
}

// The applied field along the run: head position (or field angle), time, the in-plane field at
// every element location (film frame: x along the travel, y = -z so that the field angle grows
// with the position) and the 3D field at the chip centre.
struct FieldHistory {
  std::vector<double> pos, t;
  std::vector<std::vector<Eigen::Vector2d>> h;  // [location][sample] [A/m]
  std::vector<Eigen::Vector3d> h_centre;        // [sample] [A/m]
};

FieldHistory FieldsAlongRun(const Scenario& s, const FilmLayout& layout,
                            const std::vector<double>& all) {
  const int e_per_turn = s.sensor == sensor::BridgeKind::kAmr ? 2 : 1;
  const size_t n = all.size();
  scale::ReadHeadOptions ho = s.head;
  ho.element_offsets_m = scale::Points(3, static_cast<Eigen::Index>(layout.locations.size()));
  for (size_t l = 0; l < layout.locations.size(); ++l)
    ho.element_offsets_m.col(static_cast<Eigen::Index>(l)) = layout.locations[l];
  const scale::ReadHead head(ho);
  std::unique_ptr<scale::FieldSource> field;
  if (s.field_source == FieldSourceKind::kScale) field = MakeScale(s);
  const double p = s.scale.pole_length_m;
  const double period_m = s.period_length_m();
  FieldHistory f;
  f.pos.resize(n);
  f.t.resize(n);
  f.h.assign(layout.locations.size(), std::vector<Eigen::Vector2d>(n));
  f.h_centre.resize(n);
  double time = 0;
  for (size_t k = 0; k < n; ++k) {
    const double xel = all[k];
    if (k > 0) {
      const double d_el = std::abs(xel - all[k - 1]);
      time += s.field_source == FieldSourceKind::kScale
                  ? d_el / 360.0 * period_m / s.speed_m_per_s
                  : d_el / (360.0 * e_per_turn) / s.rotating_frequency_Hz;
    }
    f.t[k] = time;
    if (s.field_source == FieldSourceKind::kScale) {
      f.pos[k] = (xel / e_per_turn + 90.0) / 180.0 * p;  // field angle k x - 90 deg = xel / e
      const scale::Points pts = head.ElementPoints(f.pos[k]);
      scale::Points hh(3, pts.cols());
      field->Field(pts, hh);
      for (size_t l = 0; l < layout.locations.size(); ++l) f.h[l][k] = {hh(0, l), -hh(2, l)};
      f.h_centre[k] = field->FieldAt(head.ElementPoints(f.pos[k]).col(0));
    } else {
      const double phi = xel / e_per_turn * kPi / 180.0;
      f.pos[k] = phi;
      Eigen::Vector2d hv;
      if (s.field_source == FieldSourceKind::kRotating) {
        hv = s.rotating_field_A_per_m * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      } else {  // linear: the motion coordinate sweeps the amplitude along the direction
        const double centre =
            360.0 * (s.calibration.span_periods + 1.0) - 180.0 * s.calibration.span_periods;
        const double u = (xel - centre) / (180.0 * s.calibration.span_periods);
        hv = s.linear_amplitude_A_per_m * u *
             Eigen::Vector2d(std::cos(s.linear_direction_rad), std::sin(s.linear_direction_rad));
      }
      for (auto& hl : f.h) hl[k] = hv;
      f.h_centre[k] = {hv.x(), 0.0, -hv.y()};
    }
  }
  return f;
}

// The film states along the run, quasi-static or by LLG time integration.
std::vector<std::vector<sensor::FilmState>> FilmStatesAlongRun(
    const Scenario& s, const FilmLayout& layout, const std::vector<sensor::SwFilm>& films,
    const FieldHistory& f) {
  const size_t n = f.t.size();
  std::vector<std::vector<sensor::FilmState>> states(layout.groups.size());
  for (size_t g = 0; g < layout.groups.size(); ++g) {
    const size_t l = layout.groups[g].loc;
    const Eigen::Vector2d bias = layout.groups[g].bias;
    states[g].reserve(n);
    const Eigen::Vector2d h0 = f.h[l][0] + bias;
    const double th0 = std::atan2(h0.y(), h0.x());
    if (s.solver == FilmSolver::kQuasiStatic) {
      sensor::QuasiStaticSolver qs(films[g]);
      qs.Reset(th0);
      for (size_t k = 0; k < n; ++k) {
        qs.Step(f.h[l][k] + bias);
        states[g].push_back(sensor::StateOf(qs));
      }
      continue;
    }
    dynamics::FieldSchedule fs;
    fs.t_s = f.t;
    // Strictly increasing times: a standstill sample gets a nanosecond.
    for (size_t k = 1; k < n; ++k)
      if (!(fs.t_s[k] > fs.t_s[k - 1])) fs.t_s[k] = fs.t_s[k - 1] + 1e-9;
    for (size_t k = 0; k < n; ++k)
      fs.h_A_per_m.emplace_back(f.h[l][k].x() + bias.x(), f.h[l][k].y() + bias.y(), 0.0);
    const std::vector<Eigen::Vector3d> m0(films[g].size(),
                                          Eigen::Vector3d(std::cos(th0), std::sin(th0), 0));
    dynamics::IntegratorOptions io;
    io.rtol = 1e-6;  // angles to ~1e-6 rad; the quasi-static comparison is 0.05 deg
    io.atol = 1e-8;
    io.max_step_s = 1e-6;  // catches the onset of a switching event between samples
    const auto tr = dynamics::IntegrateLlg(films[g], fs, m0, io);
    for (size_t k = 0; k < n; ++k) states[g].push_back(sensor::StateOf(films[g], tr.m[k]));
  }
  return states;
}

// Bridges and electronics: the ADC readings of channels A and B [V] at every sample.
std::vector<Eigen::Vector2d> ReadOut(const Scenario& s, const sensor::Bridges& bridges,
                                     const FilmLayout& layout,
                                     const std::vector<std::vector<sensor::FilmState>>& states,
                                     const FieldHistory& f) {
  sensor::ElectronicsOptions eo = s.electronics;
  eo.seed = s.seed * 7919ull + 17;
  sensor::Electronics el(eo);
  const size_t n = f.t.size();
  std::vector<Eigen::Vector2d> sig(n);
  std::vector<sensor::FilmState> fe(bridges.elements().size());
  std::vector<Eigen::Vector2d> he(bridges.elements().size());
  for (size_t k = 0; k < n; ++k) {
    for (size_t e = 0; e < fe.size(); ++e) {
      fe[e] = states[layout.group_of[e]][k];
      he[e] = f.h[layout.loc_of[e]][k];
    }
    sig[k] = el.Process(bridges.Output(fe, he));
  }
  return sig;
}

}  // namespace

Simulation Simulate(const Scenario& s) {
  Simulation out;
  out.scenario = s;
  sensor::BridgeOptions bo = s.bridge;
  bo.kind = s.sensor;
  const sensor::Bridges bridges(bo);
  const FilmLayout layout = LayOutFilms(s, bridges, bo);
  std::vector<sensor::SwFilm> films;
  for (size_t g = 0; g < layout.groups.size(); ++g) {
    sensor::FilmOptions fo = s.film;
    fo.seed = s.seed * 1000003ull + g;
    films.emplace_back(fo);
  }
  // Motion: the calibration sweep, then the validation run [electrical deg, unwrapped].
  std::vector<double> cal, val;
  Motion(s, &cal, &val);
  const size_t ncal = cal.size();
  std::vector<double> all = cal;
  all.insert(all.end(), val.begin(), val.end());
  const size_t n = all.size();
  const FieldHistory f = FieldsAlongRun(s, layout, all);
  const auto states = FilmStatesAlongRun(s, layout, films, f);
  const std::vector<Eigen::Vector2d> sig = ReadOut(s, bridges, layout, states, f);
  // Decoding, with the Lissajous correction fitted on the calibration sweep.
  sensor::EllipseCorrection corr;
  const bool use_corr = s.ellipse_correction;
  if (use_corr) {
    std::vector<double> a(ncal), b(ncal);
    for (size_t k = 0; k < ncal; ++k) {
      a[k] = sig[k].x();
      b[k] = sig[k].y();
    }
    corr = sensor::FitEllipse(a, b);
  }
  auto fill = [&](SegmentData& d, size_t from, size_t to) {
    for (size_t k = from; k < to; ++k) {
      const double ang =
          use_corr ? corr.Angle(sig[k].x(), sig[k].y()) : std::atan2(sig[k].y(), sig[k].x());
      d.time_s.push_back(f.t[k]);
      d.position_m.push_back(f.pos[k]);
      d.x_deg.push_back(cmp::WrapPositive(all[k], 360.0));
      d.y_deg.push_back(cmp::WrapPositive(ang * 180.0 / kPi, 360.0));
      d.field.push_back(f.h_centre[k]);
      const Eigen::Vector3d m = states[0][k].Mean();
      d.magnetization_deg.push_back(std::atan2(m.y(), m.x()) * 180.0 / kPi);
      d.signals_V.push_back(sig[k]);
    }
  };
  fill(out.calibration, 0, ncal);
  fill(out.validation, ncal, n);
  return out;
}

compensator::HmeResult HmeBefore(const Simulation& sim) {
  cmp::HmeOptions ho;
  ho.period_length_m = sim.scenario.period_length_m();
  return cmp::ComputeHme(sim.validation.x_deg, sim.validation.y_deg, ho);
}

RunReport CalibrateAndCompensate(Simulation* sim) {
  const Scenario& s = sim->scenario;
  RunReport r;
  cmp::CalibrationOptions co;
  co.num_domains = s.domains;
  co.length = s.length_deg;
  co.input = s.model_input;
  co.period = 360.0;
  co.filter_window = s.filter_window;
  co.method = s.calibration_method;
  co.common_mode_periods = s.CommonModePeriods();
  r.mode = cmp::ParseMode(s.mode, s.model_input);
  co.mode = r.mode;
  r.calibration = cmp::Calibrate(sim->calibration.x_deg, sim->calibration.y_deg, co);
  if (!r.calibration.success)
    throw std::runtime_error("scenario '" + s.name +
                             "': calibration failed: " + r.calibration.message);
  cmp::LaggingDomainParams params = r.calibration.params;
  size_t report_from = 0;  // first validation sample rated
  if (s.model == "position") {
    if (s.refine)
      throw std::invalid_argument("scenario '" + s.name +
                                  "': keys 'compensator.model' = position and "
                                  "'compensator.refine' = true cannot be combined");
    cmp::CalibrationOptions cp = co;
    cp.position_model = true;
    const cmp::CalibrationSummary pos =
        cmp::Calibrate(sim->calibration.x_deg, sim->calibration.y_deg, cp);
    // Both candidates compensate the whole log, as the encoder would; the first half of the
    // validation run chooses, the second half is reported.
    const size_t ncal = sim->calibration.y_deg.size(), half = sim->validation.x_deg.size() / 2;
    std::vector<double> yall = sim->calibration.y_deg;
    yall.insert(yall.end(), sim->validation.y_deg.begin(), sim->validation.y_deg.end());
    const std::vector<double> xsel(sim->validation.x_deg.begin(),
                                   sim->validation.x_deg.begin() + half);
    cmp::HmeOptions hs;
    auto hme_first_half = [&](const cmp::LaggingDomainParams& p) {
      std::vector<double> yc(yall.size());
      cmp::CompensateLog(p, r.mode, yall, yc, {});
      const std::vector<double> ysel(yc.begin() + ncal, yc.begin() + ncal + half);
      return cmp::ComputeHme(xsel, ysel, hs).hme;
    };
    r.selection_hme_plain = hme_first_half(params);
    r.selection_hme_position =
        pos.success && pos.compensable ? hme_first_half(pos.params) : HUGE_VAL;
    if (r.selection_hme_position < r.selection_hme_plain) {
      params = pos.params;
      r.model_chosen = "position";
    }
    report_from = half;
  }
  if (s.refine && r.calibration.compensable) {
    const size_t half = sim->validation.x_deg.size() / 2;
    auto part = [&](size_t a, size_t b) {
      return fitting::Trace{{sim->validation.x_deg.begin() + a, sim->validation.x_deg.begin() + b},
                            {sim->validation.y_deg.begin() + a, sim->validation.y_deg.begin() + b}};
    };
    fitting::SelectionOptions so;
    so.max_domains = s.max_domains;
    so.mode = r.mode;
    const fitting::SelectionSummary sel = fitting::SelectAndRefine(
        {sim->calibration.x_deg, sim->calibration.y_deg}, part(0, half), co, so);
    if (!sel.success)
      throw std::runtime_error("scenario '" + s.name + "': refinement failed: " + sel.message);
    params = sel.chosen;
    report_from = half;
    r.refined = true;
    r.refinement = sel.BriefReport();
    r.refinement_choice = fitting::ToString(sel.choice);
    r.refined_domains = sel.domains;
    r.refined_length = sel.length;
    r.initial_objective = sel.refined.initial_cost;
    r.refined_objective = sel.refined.final_cost;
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
  cmp::SuitabilityOptions so;
  so.settle_length = r.calibration.length;
  r.suitability = cmp::Suitability(sim->calibration.x_deg, sim->calibration.y_deg, so);
  return r;
}

}  // namespace xmr::sim
