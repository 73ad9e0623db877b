#include "xmrsim/sensor/demag.h"

#include <cmath>
#include <stdexcept>

#include "xmrsim/common/constants.h"

namespace xmr::sensor {
namespace {

// Aharoni's D along c for half-edges a, b, c. The logarithms of the form ln((r - a)/(r + a)) are
// written as -2 asinh(a / sqrt(r^2 - a^2)), which stays accurate for thin films.
double AharoniDz(double a, double b, double c) {
  const double a2 = a * a, b2 = b * b, c2 = c * c, abc = a * b * c;
  const double r = std::sqrt(a2 + b2 + c2), rab = std::sqrt(a2 + b2), rbc = std::sqrt(b2 + c2),
               rac = std::sqrt(a2 + c2);
  double s = 0;
  s += (b2 - c2) / (2 * b * c) * (-2 * std::asinh(a / rbc));
  s += (a2 - c2) / (2 * a * c) * (-2 * std::asinh(b / rac));
  s += b / (2 * c) * (2 * std::asinh(a / b));
  s += a / (2 * c) * (2 * std::asinh(b / a));
  s += c / (2 * a) * (-2 * std::asinh(b / c));
  s += c / (2 * b) * (-2 * std::asinh(a / c));
  s += 2 * std::atan2(a * b, c * r);
  s += (a2 * a + b2 * b - 2 * c2 * c) / (3 * abc);
  s += (a2 + b2 - 2 * c2) / (3 * abc) * r;
  s += c / (a * b) * (rac + rbc);
  s -= (rab * rab * rab + rbc * rbc * rbc + rac * rac * rac) / (3 * abc);
  return s / kPi;
}

}  // namespace

Eigen::Vector3d PrismDemagFactors(double lx, double ly, double lz) {
  if (!(lx > 0) || !(ly > 0) || !(lz > 0) || !std::isfinite(lx + ly + lz))
    throw std::invalid_argument("prism demagnetizing factors: edge lengths must be finite and > 0");
  const double a = lx / 2, b = ly / 2, c = lz / 2;
  return {AharoniDz(b, c, a), AharoniDz(c, a, b), AharoniDz(a, b, c)};
}

}  // namespace xmr::sensor
