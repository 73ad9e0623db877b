#include "xmrsim/scale/cuboid_scale.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace xmr::scale {
namespace {

// ln(a + R) without cancellation when a < 0: a + R = (R^2 - a^2) / (R - a).
double LogPlusR(double a, double b2_plus_c2, double big_r) {
  return a >= 0 ? std::log(a + big_r) : std::log(b2_plus_c2 / (big_r - a));
}

}  // namespace

Eigen::Vector3d RectangleField(double x1, double x2, double y1, double y2, double z0, double sigma,
                               const Eigen::Vector3d& r) {
  const double us[2] = {r.x() - x1, r.x() - x2};  // upper, lower limit in u
  const double vs[2] = {r.y() - y1, r.y() - y2};
  const double w = r.z() - z0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const double u = us[i], v = vs[j];
      const double sgn = (i == j) ? 1.0 : -1.0;
      const double big_r = std::sqrt(u * u + v * v + w * w);
      g.x() -= sgn * LogPlusR(v, u * u + w * w, big_r);
      g.y() -= sgn * LogPlusR(u, v * v + w * w, big_r);
      if (w != 0.0) g.z() += sgn * std::atan(u * v / (w * big_r));
    }
  }
  return sigma / (4.0 * std::numbers::pi) * g;
}

CuboidScale::CuboidScale(const MultipoleScaleOptions& o, PoleLayout layout, double width_m,
                         int substrips)
    : strips_(ChargeStrips(o, layout, substrips)), width_m_(width_m) {
  if (!(width_m > 0) || !std::isfinite(width_m))
    throw std::invalid_argument("scale width_m = " + std::to_string(width_m) +
                                "; expected a finite width > 0");
}

void CuboidScale::Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const {
  const double y1 = -0.5 * width_m_, y2 = 0.5 * width_m_;
  for (Eigen::Index k = 0; k < r.cols(); ++k) {
    if (!(r(2, k) > 0.0))
      throw std::invalid_argument("field point " + std::to_string(k) +
                                  " is not above the scale surface (z > 0)");
    const Eigen::Vector3d p = r.col(k);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& s : strips_) sum += RectangleField(s.x1, s.x2, y1, y2, s.z0, s.sigma, p);
    h.col(k) = sum;
  }
}

}  // namespace xmr::scale
