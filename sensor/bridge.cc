#include "xmrsim/sensor/bridge.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/constants.h"

namespace xmr::sensor {

bool BridgeOptions::IsValid(std::string* why) const {
  std::ostringstream m;
  if (kind == BridgeKind::kAmr) {
    if (!(r0_ohm > 0) || !std::isfinite(r0_ohm))
      m << "bridge r0_ohm = " << r0_ohm << "; expected R0 > 0";
    else if (!(dr_over_r0 >= 0) || !std::isfinite(dr_over_r0))
      m << "bridge dr_over_r0 = " << dr_over_r0 << "; expected dR/R0 >= 0";
  } else {
    if (!(rp_ohm > 0) || !std::isfinite(rp_ohm))
      m << "bridge rp_ohm = " << rp_ohm << "; expected Rp > 0";
    else if (!(tmr_ratio > 0) || !std::isfinite(tmr_ratio))
      m << "bridge tmr_ratio = " << tmr_ratio << "; expected TMR ratio > 0";
    else if (!(exchange_bias_A_per_m >= 0) || !std::isfinite(exchange_bias_A_per_m))
      m << "bridge exchange_bias_A_per_m = " << exchange_bias_A_per_m
        << "; expected >= 0 (0 = rigid reference)";
    else if (!std::isfinite(free_layer_coupling_A_per_m))
      m << "bridge free_layer_coupling_A_per_m must be finite";
  }
  if (m.str().empty() && !element_offsets_m.empty() && element_offsets_m.size() != 8)
    m << "bridge element_offsets_m has " << element_offsets_m.size()
      << " entries; expected 8 (or none)";
  for (size_t e = 0; m.str().empty() && e < element_offsets_m.size(); ++e)
    if (!element_offsets_m[e].allFinite() || element_offsets_m[e].norm() > 10e-3)
      m << "bridge element " << e << " offset is not within 10 mm of the chip centre";
  if (m.str().empty() && layout == BridgeLayout::kPosition &&
      !(quarter_period_m > 0 && quarter_period_m <= 10e-3))
    m << "bridge quarter_period_m = " << quarter_period_m
      << "; expected a quarter of the electrical period, > 0 and <= 10 mm, for the position "
         "layout";
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

Bridges::Bridges(const BridgeOptions& o) : o_(o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const double d = kPi / 180.0;
  // Angles per slot (top-left, bottom-left, top-right, bottom-right) for channels A and B.
  double ang[2][4];
  if (o.kind == BridgeKind::kAmr) {
    const double a[2][4] = {{90, 0, 0, 90}, {135, 45, 45, 135}};
    for (int c = 0; c < 2; ++c)
      for (int s = 0; s < 4; ++s) ang[c][s] = a[c][s] * d;
  } else {
    const double a[2][4] = {{0, 180, 180, 0}, {90, 270, 270, 90}};
    for (int c = 0; c < 2; ++c)
      for (int s = 0; s < 4; ++s) ang[c][s] = a[c][s] * d;
  }
  if (o.layout == BridgeLayout::kPosition)  // channel B built like channel A
    for (int s = 0; s < 4; ++s) ang[1][s] = ang[0][s];
  for (int c = 0; c < 2; ++c) {
    for (int s = 0; s < 4; ++s) {
      BridgeElement e;
      e.channel = c;
      e.slot = s;
      if (o.kind == BridgeKind::kAmr && o.barber_poles) {
        // Strips along x (the shape-anisotropy axis), or along 45 deg for the other channel's
        // pair; the barber poles turn the current by +-45 deg to the wanted direction.
        const double want = ang[c][s];
        const double barber = std::fmod(want + 2 * kPi, kPi / 2) < 1e-9 ? kPi / 4 : -kPi / 4;
        e.barber_rad = barber;
        e.axis_rad = want - barber;
      } else {
        e.axis_rad = ang[c][s];
      }
      if (!o.element_offsets_m.empty()) e.offset_m = o.element_offsets_m[elements_.size()];
      // A quarter period behind channel A, where the field angle is a quarter period less:
      // channel A reads cos, channel B then reads cos(x - 90 deg) = sin (x the electrical angle).
      if (o.layout == BridgeLayout::kPosition && c == 1) e.offset_m.x() -= o.quarter_period_m;
      elements_.push_back(e);
      const double dir = o.kind == BridgeKind::kAmr ? e.axis_rad + e.barber_rad : e.axis_rad;
      read_dir_.emplace_back(std::cos(dir), std::sin(dir));
    }
  }
}

double Bridges::Resistance(int idx, const FilmMoments& f, const Eigen::Vector2d& h) const {
  const Eigen::Vector2d& d = read_dir_[idx];
  if (o_.kind == BridgeKind::kAmr) {  // <(m.i)^2> = i_x^2 <mx^2> + 2 i_x i_y <mx my> + i_y^2 <my^2>
    const double c2 = d.x() * d.x() * f.mxx + 2.0 * (d.x() * d.y()) * f.mxy + d.y() * d.y() * f.myy;
    return o_.r0_ohm * (1.0 + o_.dr_over_r0 * c2);
  }
  Eigen::Vector2d r = d;
  if (o_.exchange_bias_A_per_m > 0) {
    const Eigen::Vector2d tot = o_.exchange_bias_A_per_m * r + h;
    if (tot.norm() > 0) r = tot.normalized();
  }
  const double cosine = r.x() * f.mx + r.y() * f.my;
  const double gap = 1.0 / (o_.rp_ohm * (1.0 + o_.tmr_ratio));  // Rap = Rp (1 + TMR)
  const double gp = 1.0 / o_.rp_ohm;
  return 1.0 / (0.5 * (gp + gap) + 0.5 * (gp - gap) * cosine);
}

double Bridges::Resistance(int idx, const FilmState& film, const Eigen::Vector2d& h) const {
  return Resistance(idx, MomentsOf(film), h);
}

Eigen::Vector2d Bridges::Output(const FilmMoments* const* films,
                                const Eigen::Vector2d* const* fields) const {
  double r[2][4];
  for (size_t e = 0; e < elements_.size(); ++e)
    r[elements_[e].channel][elements_[e].slot] =
        Resistance(static_cast<int>(e), *films[e], *fields[e]);
  Eigen::Vector2d v;
  for (int c = 0; c < 2; ++c) v(c) = r[c][1] / (r[c][0] + r[c][1]) - r[c][3] / (r[c][2] + r[c][3]);
  return v;
}

Eigen::Vector2d Bridges::Output(const std::vector<FilmState>& films,
                                const std::vector<Eigen::Vector2d>& fields) const {
  if (films.size() != elements_.size() || fields.size() != elements_.size())
    throw std::invalid_argument("bridges: one film state and one field per element expected (8)");
  std::vector<FilmMoments> m(films.size());
  std::vector<const FilmMoments*> pm(films.size());
  std::vector<const Eigen::Vector2d*> ph(films.size());
  for (size_t e = 0; e < films.size(); ++e) {
    m[e] = MomentsOf(films[e]);
    pm[e] = &m[e];
    ph[e] = &fields[e];
  }
  return Output(pm.data(), ph.data());
}

double Bridges::IdealAmplitude() const {
  if (o_.kind == BridgeKind::kAmr) return o_.dr_over_r0 / (2.0 + o_.dr_over_r0);
  return o_.tmr_ratio / (2.0 + o_.tmr_ratio);
}

FilmState SaturatedFilm(double theta) {
  return FilmState{{Eigen::Vector3d(std::cos(theta), std::sin(theta), 0)}, {1.0}};
}

}  // namespace xmr::sensor
