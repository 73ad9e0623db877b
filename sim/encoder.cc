#include "xmrsim/sim/encoder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "xmrsim/common/constants.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/dynamics/film_dynamics.h"
#include "xmrsim/scale/cuboid_scale.h"
#include "xmrsim/scale/multipole_scale.h"
#include "xmrsim/scale/read_head.h"
#include "xmrsim/sensor/bridge.h"
#include "xmrsim/sensor/electronics.h"
#include "xmrsim/sensor/film_state.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"

namespace xmr::sim {
namespace {

std::unique_ptr<scale::FieldSource> MakeScale(const Scenario& s) {
  if (s.scale_model == ScaleModel::kSeries && s.imperfections.pitch_sigma_m == 0 &&
      s.imperfections.magnetization_sigma == 0)
    return std::make_unique<scale::MultipoleSeries>(s.scale);
  const auto layout = scale::MakePoleLayout(s.scale, s.scale_poles, s.imperfections);
  if (s.scale_model == ScaleModel::kCuboids)
    return std::make_unique<scale::CuboidScale>(s.scale, layout, s.scale_width_m);
  return std::make_unique<scale::StripScale>(s.scale, layout);
}

// The read head's elements grouped by film: one film per distinct (location, bias). TMR free
// layers feel their junction's interlayer coupling along its reference direction.
struct FilmLayout {
  std::vector<Eigen::Vector3d> locations;  // distinct element offsets [m]
  std::vector<int> loc_of;                 // element -> location
  struct Group {
    int loc;
    Eigen::Vector2d bias;  // [A/m], film frame
    double orient = 0;     // the film's strip axis in the chip frame [rad]
  };
  std::vector<Group> groups;
  std::vector<int> group_of;  // element -> film
};

FilmLayout LayOutFilms(const Scenario& s, const sensor::Bridges& bridges) {
  FilmLayout f;
  const auto& el = bridges.elements();
  const sensor::BridgeOptions& bo = bridges.options();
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
    // An edge-domain film is a strip along its element (AMR: the element's orientation), so
    // its shape anisotropy turns with it; drawn-grain films share the chip's x axis.
    const double orient =
        s.film.ensemble == sensor::Ensemble::kEdgeQuadrature && s.sensor == sensor::BridgeKind::kAmr
            ? el[e].axis_rad
            : 0.0;
    size_t g = 0;
    while (g < f.groups.size() &&
           (f.groups[g].loc != f.loc_of[e] || (f.groups[g].bias - bias).norm() > 1e-9 ||
            std::abs(f.groups[g].orient - orient) > 1e-12))
      ++g;
    if (g == f.groups.size()) f.groups.push_back({f.loc_of[e], bias, orient});
    f.group_of[e] = static_cast<int>(g);
  }
  return f;
}

scale::ReadHeadOptions HeadOptions(const Scenario& s, const FilmLayout& layout) {
  scale::ReadHeadOptions ho = s.head;
  ho.element_offsets_m = scale::Points(3, static_cast<Eigen::Index>(layout.locations.size()));
  for (size_t l = 0; l < layout.locations.size(); ++l)
    ho.element_offsets_m.col(static_cast<Eigen::Index>(l)) = layout.locations[l];
  return ho;
}

// A Jiles-Atherton film's moments: a magnetized fraction r = |M|/Ms along M and an unmagnetized
// remainder of in-plane domains in all directions (<cos^2> = 1/2), so that a demagnetized film
// reads as an isotropic one and a saturated film as a single domain.
sensor::FilmMoments JilesAthertonMoments(const Eigen::Vector3d& mag, double ms) {
  sensor::FilmMoments f;
  const Eigen::Vector3d m = mag / ms;
  const double r = std::min(1.0, m.norm());
  f.mx = m.x();
  f.my = m.y();
  f.mz = m.z();
  const double ux = r > 0 ? m.x() / m.norm() : 0, uy = r > 0 ? m.y() / m.norm() : 0;
  f.mxx = r * ux * ux + 0.5 * (1 - r);
  f.myy = r * uy * uy + 0.5 * (1 - r);
  f.mxy = r * ux * uy;
  return f;
}

// A vector in the chip frame seen from a film turned by a: R(-a) v.
Eigen::Vector2d IntoFilm(const Eigen::Vector2d& v, double ca, double sa) {
  return {ca * v.x() + sa * v.y(), -sa * v.x() + ca * v.y()};
}
// A film's moments back in the chip frame: m -> R(a) m, S -> R(a) S R(a)^T.
sensor::FilmMoments OutOfFilm(const sensor::FilmMoments& f, double ca, double sa) {
  if (sa == 0.0 && ca == 1.0) return f;
  sensor::FilmMoments r = f;
  r.mx = ca * f.mx - sa * f.my;
  r.my = sa * f.mx + ca * f.my;
  r.mxx = ca * ca * f.mxx - 2 * ca * sa * f.mxy + sa * sa * f.myy;
  r.myy = sa * sa * f.mxx + 2 * ca * sa * f.mxy + ca * ca * f.myy;
  r.mxy = ca * sa * (f.mxx - f.myy) + (ca * ca - sa * sa) * f.mxy;
  return r;
}

// The reference solver's film moments.
sensor::FilmMoments RefMoments(const sensor::ReferenceQuasiStaticSolver& r,
                               const sensor::SwFilm& film) {
  sensor::FilmState f;
  for (int i = 0; i < film.size(); ++i) {
    const double th = r.theta()[static_cast<size_t>(i)];
    f.m.emplace_back(std::cos(th), std::sin(th), 0.0);
    f.weight.push_back(film.grains()[static_cast<size_t>(i)].weight);
  }
  return sensor::MomentsOf(f);
}

// Samples per chunk of StepMany: bounds the scratch memory.
constexpr size_t kChunk = 1024;

}  // namespace

// Whether the films' strips can share one set of end cells: a chip-frame easy axis (so that
// every strip's rounded ends, seen from the chip, are the same cells), at one location without
// bias, solved quasi-statically with no interaction among a film's cells (coupling and wall
// motion act on the whole film).
bool CanShareEnds(const Scenario& s, const FilmLayout& layout) {
  if (s.easy_axis_frame != EasyAxisFrame::kChip ||
      s.film.ensemble != sensor::Ensemble::kEdgeQuadrature ||
      s.film.ends != sensor::StripEnds::kRounded || s.sensor != sensor::BridgeKind::kAmr ||
      s.film_model != FilmModel::kStonerWohlfarth || s.solver != FilmSolver::kQuasiStatic ||
      s.film.coupling_A_per_m != 0 || s.film.wall_propagation_A_per_m != 0 ||
      layout.groups.size() < 2)
    return false;
  for (const auto& g : layout.groups)
    if (g.loc != layout.groups[0].loc || g.bias.norm() != 0) return false;
  return true;
}

struct EncoderModel::Impl {
  explicit Impl(const Scenario& sc, bool share_end_cells)
      : s(sc),
        bridges(sc.resolved_bridge()),
        layout(LayOutFilms(sc, bridges)),
        head(HeadOptions(sc, layout)),
        e_per_turn(sc.sensor == sensor::BridgeKind::kAmr ? 2 : 1) {
    if (layout.groups.size() > static_cast<size_t>(kMaxFilms))
      throw std::invalid_argument("scenario '" + s.name + "': more than 8 films");
    if (s.field_source == FieldSourceKind::kScale) field = MakeScale(s);
    linear_centre = 360.0 * (s.calibration.span_periods + 1.0) - 180.0 * s.calibration.span_periods;
    double lo = 0, hi = 0;
    // A linear sweep passes through zero field and does not rotate: it has no rotating-field
    // window, so its hard grains keep the whole lognormal's strata.
    if (s.film.ensemble == sensor::Ensemble::kEdgeQuadrature ||
        (s.film.hard_window && s.film.hard_fraction > 0 &&
         s.field_source != FieldSourceKind::kLinear))
      FieldRange(&lo, &hi);
    const bool share = share_end_cells && CanShareEnds(s, layout);
    auto options_of = [&](size_t g, double orient) {
      sensor::FilmOptions fo = s.film;
      fo.seed = s.seed * 1000003ull + g;
      // A chip-frame easy axis, and the rounded ends' tangents, seen from a strip turned by its
      // orientation.
      if (s.easy_axis_frame == EasyAxisFrame::kChip) {
        fo.easy_axis_mean_deg -= orient * kRadToDeg;
        fo.ends_tangent_offset_rad = -orient;
      }
      if (hi > 0) {  // the hysteretic window of every field met, with a margin
        fo.window_lo_A_per_m = lo / 1.25;
        fo.window_hi_A_per_m = 2.5 * hi;
      }
      return fo;
    };
    for (size_t g = 0; g < layout.groups.size(); ++g) {
      sensor::FilmOptions fo = options_of(g, layout.groups[g].orient);
      if (share) fo.edge_part = sensor::EdgePart::kSides;
      films.emplace_back(fo);
    }
    if (share) {  // the end cells of a strip along the chip's x: the chip frame itself
      sensor::FilmOptions fo = options_of(layout.groups.size(), 0.0);
      fo.edge_part = sensor::EdgePart::kEnds;
      shared_ends.emplace(fo);
    }
  }
  Scenario s;
  sensor::Bridges bridges;
  FilmLayout layout;
  scale::ReadHead head;
  int e_per_turn;
  std::vector<sensor::SwFilm> films;
  // The strips' shared end cells (CanShareEnds), in the chip frame at the films' location;
  // `films` then hold their sides only.
  std::optional<sensor::SwFilm> shared_ends;
  std::unique_ptr<scale::FieldSource> field;
  double linear_centre = 0;

  double PositionOf(double xel) const {
    if (s.field_source == FieldSourceKind::kScale)
      return (xel / e_per_turn + 90.0) / 180.0 * s.scale.pole_length_m;  // field angle = xel/e
    return xel / e_per_turn * kPi / 180.0;
  }
  // The smallest and largest in-plane field magnitude the films can meet [A/m]: the scale's
  // field over two pole pairs (and a whole runout period) at every film location.
  void FieldRange(double* lo, double* hi) const {
    *lo = HUGE_VAL;
    *hi = 0;
    const size_t nl = layout.locations.size();
    std::vector<Eigen::Vector2d> hl(nl);
    Eigen::Vector3d centre;
    const double span = std::max(4.0 * s.scale.pole_length_m, s.head.runout_period_m);
    const int n = 512;
    for (int k = 0; k < n; ++k) {
      const double pos = span * k / n;
      const double x = s.field_source == FieldSourceKind::kScale
                           ? ElectricalOf(pos)
                           : (s.field_source == FieldSourceKind::kLinear
                                  ? linear_centre + 180.0 * s.calibration.span_periods *
                                                        (2.0 * k / (n - 1) - 1.0)
                                  : 0.0);
      Fields(x, s.field_source == FieldSourceKind::kScale ? pos : PositionOf(x), hl.data(),
             &centre);
      for (const auto& h : hl) {
        *lo = std::min(*lo, h.norm());
        *hi = std::max(*hi, h.norm());
      }
    }
    *lo = std::max(*lo, 1e-3 * *hi);  // a linear sweep passes through zero
  }
  double ElectricalOf(double pos) const {
    if (s.field_source == FieldSourceKind::kScale)
      return (pos / s.scale.pole_length_m * 180.0 - 90.0) * e_per_turn;
    return pos * 180.0 / kPi * e_per_turn;
  }
  // The in-plane field at every film location (film frame: x along the travel, y = -z so that
  // the field angle grows with the position) and the 3D field at the chip centre.
  void Fields(double xel, double pos, Eigen::Vector2d* h_loc, Eigen::Vector3d* h_centre) const {
    const size_t nl = layout.locations.size();
    if (s.field_source == FieldSourceKind::kScale) {
      const scale::Points pts = head.ElementPoints(pos);
      scale::Points hh(3, pts.cols());
      field->Field(pts, hh);
      for (size_t l = 0; l < nl; ++l) h_loc[l] = {hh(0, l), -hh(2, l)};
      *h_centre = field->FieldAt(pts.col(0));
      return;
    }
    Eigen::Vector2d hv;
    if (s.field_source == FieldSourceKind::kStep) {
      hv = s.step_field_A_per_m *
           Eigen::Vector2d(std::cos(s.step_direction_rad), std::sin(s.step_direction_rad));
    } else if (s.field_source == FieldSourceKind::kRotating) {
      hv = s.rotating_field_A_per_m * Eigen::Vector2d(std::cos(pos), std::sin(pos));
    } else {  // linear: the motion coordinate sweeps the amplitude along the direction
      const double u = (xel - linear_centre) / (180.0 * s.calibration.span_periods);
      hv = s.linear_amplitude_A_per_m * u *
           Eigen::Vector2d(std::cos(s.linear_direction_rad), std::sin(s.linear_direction_rad));
    }
    for (size_t l = 0; l < nl; ++l) h_loc[l] = hv;
    *h_centre = {hv.x(), 0.0, -hv.y()};
  }
};

EncoderModel::EncoderModel(const Scenario& s, bool share_end_cells)
    : impl_(std::make_unique<Impl>(s, share_end_cells)) {}
EncoderModel::~EncoderModel() = default;
const Scenario& EncoderModel::scenario() const { return impl_->s; }
int EncoderModel::films() const { return static_cast<int>(impl_->films.size()); }
int EncoderModel::grains() const {
  int n = 0;
  for (const auto& f : impl_->films) n += f.size();
  return n + (impl_->shared_ends ? impl_->shared_ends->size() : 0);
}
bool EncoderModel::shares_end_cells() const { return impl_->shared_ends.has_value(); }
double EncoderModel::PositionOf(double x) const { return impl_->PositionOf(x); }
std::string EncoderModel::FilmDescription(int f) const {
  const Impl& m = *impl_;
  const auto& grp = m.layout.groups.at(static_cast<size_t>(f));
  std::string el;
  for (size_t e = 0; e < m.layout.group_of.size(); ++e)
    if (m.layout.group_of[e] == f) el += (el.empty() ? "" : ",") + std::to_string(e);
  const Eigen::Vector3d p = m.layout.locations[static_cast<size_t>(grp.loc)] * 1e6;
  char buf[200];
  std::snprintf(buf, sizeof buf, "film %d: elements %s at (%g, %g, %g) um, bias (%g, %g) A/m", f,
                el.c_str(), p.x(), p.y(), p.z(), grp.bias.x(), grp.bias.y());
  return buf;
}
double EncoderModel::ElectricalOf(double pos) const { return impl_->ElectricalOf(pos); }

struct EncoderState::Impl {
  Impl(const EncoderModel::Impl& model, const EncoderOptions& o)
      : m(model),
        opt(o),
        el(ElectronicsOf(model.s)),
        field_noise(model.s.seed * 7919ull + 23),
        nominal_V(model.s.electronics.gain * model.s.electronics.supply_V *
                  model.bridges.IdealAmplitude()) {}
  static sensor::ElectronicsOptions ElectronicsOf(const Scenario& s) {
    sensor::ElectronicsOptions eo = s.electronics;
    eo.seed = s.seed * 7919ull + 17;
    return eo;
  }
  const EncoderModel::Impl& m;
  EncoderOptions opt;
  std::vector<std::unique_ptr<sensor::QuasiStaticSolver>> qs;
  std::vector<std::unique_ptr<sensor::ReferenceQuasiStaticSolver>> ref;
  // The shared end cells' solver (one of the two), and their moments in the chip frame.
  std::unique_ptr<sensor::QuasiStaticSolver> qs_ends;
  std::unique_ptr<sensor::ReferenceQuasiStaticSolver> ref_ends;
  std::vector<sensor::FilmMoments> ends_moments;
  std::vector<dynamics::LlgStepper> llg;
  std::vector<dynamics::JilesAthertonStepper> ja;
  bool llg_started = false;  // the first sample is the start state (no integration)
  double llg_t = 0, t0 = 0, x0 = 0;
  sensor::Electronics el;
  GaussianSource field_noise;  // of the field-magnitude channel
  double nominal_V;            // the readings' amplitude for a saturated film [V]
  std::optional<sensor::EllipseCorrection> corr;
  // Scratch of one chunk: fields [sample * locations + l], films' moments [film][sample].
  std::vector<Eigen::Vector2d> h;
  std::vector<std::vector<sensor::FilmMoments>> moments;
  std::vector<Eigen::Vector2d> h_in;

  double Decode(const Eigen::Vector2d& v) const {
    const double ang = corr ? corr->Angle(v.x(), v.y()) : std::atan2(v.y(), v.x());
    return compensator::WrapPositive(ang * 180.0 / kPi, 360.0);
  }

  double AmplitudeRatio(Eigen::Vector2d v) const {
    if (corr) v -= Eigen::Vector2d(corr->offset_a, corr->offset_b);
    return v.norm() / nominal_V;
  }

  void Chunk(const double* x, const double* t, size_t n, EncoderSample* out);
};

void EncoderState::Impl::Chunk(const double* x, const double* t, size_t n, EncoderSample* out) {
  const size_t nl = m.layout.locations.size(), nf = m.films.size();
  h.resize(n * nl);
  for (size_t k = 0; k < n; ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(t[k]))
      throw std::invalid_argument("encoder step: the position and time must be finite");
    out[k].x_el_deg = x[k];
    out[k].time_s = t[k];
    out[k].position = m.PositionOf(x[k]);
    m.Fields(x[k], out[k].position, &h[k * nl], &out[k].field);
  }
  // LLG: strictly increasing times (a standstill sample gets a nanosecond); the first sample at
  // the start state is that state.
  std::vector<double> t_eff;
  std::vector<char> integrate;
  const bool llg_films = qs.empty() && ref.empty();  // LLG or Jiles-Atherton: time integration
  if (llg_films) {
    t_eff.resize(n);
    integrate.resize(n);
    for (size_t k = 0; k < n; ++k) {
      if (!llg_started && t[k] == t0 && x[k] == x0) {
        integrate[k] = 0;
        t_eff[k] = t0;
      } else {
        integrate[k] = 1;
        t_eff[k] = t[k] > llg_t ? t[k] : llg_t + 1e-9;
        llg_t = t_eff[k];
      }
      llg_started = true;
    }
  }
  moments.resize(nf);
  h_in.resize(n);
  if (m.shared_ends) {
    const size_t l = static_cast<size_t>(m.layout.groups[0].loc);
    for (size_t k = 0; k < n; ++k) h_in[k] = h[k * nl + l];
    ends_moments.resize(n);
    if (qs_ends) {
      qs_ends->Run(h_in.data(), n, ends_moments.data(), opt.threads);
    } else {
      for (size_t k = 0; k < n; ++k) {
        ref_ends->Step(h_in[k]);
        ends_moments[k] = RefMoments(*ref_ends, *m.shared_ends);
      }
    }
  }
  for (size_t g = 0; g < nf; ++g) {
    const size_t l = static_cast<size_t>(m.layout.groups[g].loc);
    const Eigen::Vector2d bias = m.layout.groups[g].bias;
    const double ca = std::cos(m.layout.groups[g].orient), sa = std::sin(m.layout.groups[g].orient);
    for (size_t k = 0; k < n; ++k) h_in[k] = IntoFilm(h[k * nl + l], ca, sa) + bias;
    moments[g].resize(n);
    if (!qs.empty() || !ref.empty()) {
      if (!qs.empty()) {
        qs[g]->Run(h_in.data(), n, moments[g].data(), opt.threads);
      } else {
        for (size_t k = 0; k < n; ++k) {
          ref[g]->Step(h_in[k]);
          moments[g][k] = RefMoments(*ref[g], m.films[g]);
        }
      }
      if (sa != 0.0)
        for (auto& mg : moments[g]) mg = OutOfFilm(mg, ca, sa);
      if (m.shared_ends)
        for (size_t k = 0; k < n; ++k) moments[g][k] += ends_moments[k];
      continue;
    }
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d h3(h_in[k].x(), h_in[k].y(), 0.0);
      if (!ja.empty()) {
        if (integrate[k]) ja[g].Advance(t_eff[k], h3);
        moments[g][k] = JilesAthertonMoments(ja[g].m_A_per_m(), m.s.jiles_atherton.ms_A_per_m);
        continue;
      }
      if (integrate[k]) llg[g].Advance(t_eff[k], h3);
      moments[g][k] = sensor::MomentsOf(sensor::StateOf(m.films[g], llg[g].m()));
    }
  }
  // Bridges, electronics and decoding, sample by sample (the noise stream is sequential).
  const size_t ne = m.bridges.elements().size();
  std::vector<const sensor::FilmMoments*> fe(ne);
  std::vector<const Eigen::Vector2d*> he(ne);
  for (size_t k = 0; k < n; ++k) {
    for (size_t e = 0; e < ne; ++e) {
      fe[e] = &moments[static_cast<size_t>(m.layout.group_of[e])][k];
      he[e] = &h[k * nl + static_cast<size_t>(m.layout.loc_of[e])];
    }
    out[k].signals_V = el.Process(m.bridges.Output(fe.data(), he.data()));
    out[k].y_deg = Decode(out[k].signals_V);
    out[k].amplitude_ratio = AmplitudeRatio(out[k].signals_V);
    double sat = HUGE_VAL;
    for (size_t g = 0; g < nf; ++g) {
      const sensor::FilmMoments& mg = moments[g][k];
      out[k].magnetization_deg[g] = std::atan2(mg.my, mg.mx) * 180.0 / kPi;
      sat = std::min(sat, std::sqrt(mg.mx * mg.mx + mg.my * mg.my + mg.mz * mg.mz));
    }
    out[k].film_saturation = sat;
    out[k].field_channel_T =
        kMu0 * out[k].field.norm() + m.s.field_channel_noise_T * field_noise.Next();
    out[k].distance_m =
        m.s.field_source == FieldSourceKind::kScale ? m.head.DistanceAt(out[k].position) : 0.0;
  }
}

EncoderState::EncoderState(const EncoderModel& model, double x0, double t0,
                           const EncoderOptions& options)
    : impl_(std::make_unique<Impl>(model.impl(), options)) {
  if (!std::isfinite(x0) || !std::isfinite(t0))
    throw std::invalid_argument("encoder state: the start position and time must be finite");
  if (options.threads < 1)
    throw std::invalid_argument("encoder state: threads = " + std::to_string(options.threads) +
                                "; expected >= 1");
  Impl& st = *impl_;
  const EncoderModel::Impl& m = model.impl();
  st.t0 = t0;
  st.x0 = x0;
  st.llg_t = t0;
  const size_t nl = m.layout.locations.size();
  std::vector<Eigen::Vector2d> h(nl);
  Eigen::Vector3d centre;
  m.Fields(x0, m.PositionOf(x0), h.data(), &centre);
  if (m.shared_ends) {  // the chip frame: starts along the field as every film does
    const Eigen::Vector2d h0 = h[static_cast<size_t>(m.layout.groups[0].loc)];
    const double th0 = m.s.field_source == FieldSourceKind::kStep ? m.s.step_initial_angle_rad
                                                                  : std::atan2(h0.y(), h0.x());
    if (options.reference_solver) {
      st.ref_ends = std::make_unique<sensor::ReferenceQuasiStaticSolver>(*m.shared_ends);
      st.ref_ends->Reset(th0);
    } else {
      st.qs_ends = std::make_unique<sensor::QuasiStaticSolver>(*m.shared_ends, options.kernels);
      st.qs_ends->Reset(th0);
    }
  }
  for (size_t g = 0; g < m.films.size(); ++g) {
    const double orient = m.layout.groups[g].orient;
    const Eigen::Vector2d h0 = IntoFilm(h[static_cast<size_t>(m.layout.groups[g].loc)],
                                        std::cos(orient), std::sin(orient)) +
                               m.layout.groups[g].bias;
    // Every film starts along the field, or for the step source along its initial angle.
    const double th0 = m.s.field_source == FieldSourceKind::kStep
                           ? m.s.step_initial_angle_rad - orient
                           : std::atan2(h0.y(), h0.x());
    if (m.s.film_model == FilmModel::kJilesAtherton) {
      // The film starts demagnetized (M = 0) in zero field and follows its virgin curve to the
      // first sample's field (the model is rate-independent: the ramp's duration is immaterial).
      dynamics::IntegratorOptions io;
      io.rtol = 1e-9;
      io.atol = 1e-3;  // [A/m]
      st.ja.emplace_back(m.s.jiles_atherton, io);
      st.ja.back().Reset(t0 - 1.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      st.ja.back().Advance(t0, Eigen::Vector3d(h0.x(), h0.y(), 0.0));
      continue;
    }
    if (m.s.solver == FilmSolver::kQuasiStatic && options.reference_solver) {
      st.ref.push_back(std::make_unique<sensor::ReferenceQuasiStaticSolver>(m.films[g]));
      st.ref.back()->Reset(th0);
      continue;
    }
    if (m.s.solver == FilmSolver::kQuasiStatic) {
      st.qs.push_back(std::make_unique<sensor::QuasiStaticSolver>(m.films[g], options.kernels));
      st.qs.back()->Reset(th0);
      continue;
    }
    dynamics::IntegratorOptions io;
    io.rtol = 1e-6;  // angles to ~1e-6 rad; the quasi-static comparison is 0.05 deg
    io.atol = 1e-8;
    io.max_step_s = 0;  // steps end at every sample (the stop time): no absolute bound
    io.max_order = 2;   // A-stable: steps of a sample over the ringing of hard grains
    dynamics::AdiabaticOptions ad;
    ad.max_relaxation_ratio = m.s.llg_adiabatic_ratio;
    st.llg.emplace_back(m.films[g], io, ad);
    st.llg.back().Reset(
        t0, Eigen::Vector3d(h0.x(), h0.y(), 0.0),
        std::vector<Eigen::Vector3d>(static_cast<size_t>(m.films[g].size()),
                                     Eigen::Vector3d(std::cos(th0), std::sin(th0), 0)));
  }
}

EncoderState::~EncoderState() = default;
EncoderState::EncoderState(EncoderState&&) noexcept = default;

EncoderSample EncoderState::StepElectrical(double x, double t) {
  EncoderSample s;
  impl_->Chunk(&x, &t, 1, &s);
  return s;
}

EncoderSample EncoderState::Step(double position, double t) {
  return StepElectrical(impl_->m.ElectricalOf(position), t);
}

void EncoderState::StepMany(const double* x, const double* t, size_t n, EncoderSample* out) {
  for (size_t k = 0; k < n; k += kChunk)
    impl_->Chunk(x + k, t + k, std::min(kChunk, n - k), out + k);
}

void EncoderState::SetCorrection(const sensor::EllipseCorrection& c) { impl_->corr = c; }
const std::optional<sensor::EllipseCorrection>& EncoderState::correction() const {
  return impl_->corr;
}
double EncoderState::Decode(const Eigen::Vector2d& v) const { return impl_->Decode(v); }
double EncoderState::AmplitudeRatio(const Eigen::Vector2d& v) const {
  return impl_->AmplitudeRatio(v);
}

}  // namespace xmr::sim
