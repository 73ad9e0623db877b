#include "xmrsim/scale/read_head.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace xmr::scale {

bool ReadHeadOptions::IsValid(std::string* why) const {
  std::ostringstream m;
  auto finite = [](double v) { return std::isfinite(v); };
  if (!(distance_m > 0) || !finite(distance_m))
    m << "distance = " << distance_m << " m; expected a finite sensing distance > 0";
  else if (distance_m > 0.05)
    m << "distance = " << distance_m
      << " m; expected at most 50 mm (a sensing distance, not a position)";
  else if (!finite(lateral_offset_m) || !finite(yaw_rad) || !finite(runout_phase_rad))
    m << "lateral offset, yaw and runout phase must be finite";
  else if (!(std::abs(pitch_tilt_rad) < 0.5) || !(std::abs(roll_tilt_rad) < 0.5))
    m << "tilts must be finite and below 0.5 rad";
  else if (!(runout_amplitude_m >= 0) || !(runout_period_m >= 0) || !finite(runout_period_m))
    m << "runout amplitude and period must be >= 0";
  else if (runout_amplitude_m >= distance_m)
    m << "runout amplitude " << runout_amplitude_m << " m reaches the scale (distance "
      << distance_m << " m)";
  else if (element_offsets_m.cols() < 1)
    m << "the chip has no elements; expected at least one element offset";
  else {
    for (Eigen::Index e = 0; e < element_offsets_m.cols(); ++e) {
      const Eigen::Vector3d a = element_offsets_m.col(e);
      if (!a.allFinite() || a.head<2>().norm() > 10e-3) {
        m << "element " << e << " offset (" << a.transpose()
          << ") m; expected within 10 mm of the chip centre";
        break;
      }
      const double zmin = distance_m - runout_amplitude_m + a.z() -
                          std::abs(a.x() * std::tan(pitch_tilt_rad)) -
                          std::abs(a.y() * std::tan(roll_tilt_rad));
      if (!(zmin > 0)) {
        m << "element " << e << " would touch the scale (lowest height " << zmin
          << " m); expected > 0";
        break;
      }
    }
  }
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

ReadHead::ReadHead(const ReadHeadOptions& o) : o_(o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("read head: " + why);
}

double ReadHead::DistanceAt(double s) const {
  if (o_.runout_period_m <= 0 || o_.runout_amplitude_m == 0) return o_.distance_m;
  return o_.distance_m +
         o_.runout_amplitude_m *
             std::sin(2.0 * std::numbers::pi * s / o_.runout_period_m + o_.runout_phase_rad);
}

Points ReadHead::ElementPoints(double s) const {
  const double c = std::cos(o_.yaw_rad), sn = std::sin(o_.yaw_rad);
  const double tp = std::tan(o_.pitch_tilt_rad), tr = std::tan(o_.roll_tilt_rad);
  const double d = DistanceAt(s);
  Points p(3, o_.element_offsets_m.cols());
  for (Eigen::Index e = 0; e < p.cols(); ++e) {
    const double a = o_.element_offsets_m(0, e), b = o_.element_offsets_m(1, e),
                 h = o_.element_offsets_m(2, e);
    p(0, e) = s + a * c - b * sn;
    p(1, e) = o_.lateral_offset_m + a * sn + b * c;
    p(2, e) = d + h + a * tp + b * tr;
  }
  return p;
}

}  // namespace xmr::scale
