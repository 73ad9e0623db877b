#include "xmrsim/sensor/decoder.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

#include "xmrsim/common/constants.h"

namespace xmr::sensor {

double EllipseCorrection::Angle(double a, double b) const {
  const double u = (a - offset_a) / amp_a, v = (b - offset_b) / amp_b;
  return std::atan2((v - u * std::sin(phase_rad)) / std::cos(phase_rad), u);
}

EllipseCorrection FitEllipse(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.size() < 5)
    throw std::invalid_argument("ellipse fit: expected >= 5 readings of both channels");
  // Centre the data first for conditioning; fit in the shifted frame.
  double ma = 0, mb = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    ma += a[k];
    mb += b[k];
  }
  ma /= static_cast<double>(a.size());
  mb /= static_cast<double>(b.size());
  double sc = 0;
  for (size_t k = 0; k < a.size(); ++k)
    sc = std::max({sc, std::abs(a[k] - ma), std::abs(b[k] - mb)});
  if (!(sc > 0)) throw std::invalid_argument("ellipse fit: the readings do not move");
  Eigen::MatrixXd m(a.size(), 5);
  Eigen::VectorXd one = Eigen::VectorXd::Ones(a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    const double x = (a[k] - ma) / sc, y = (b[k] - mb) / sc;
    m.row(k) << x * x, y * y, x * y, x, y;
  }
  const Eigen::VectorXd c = m.colPivHouseholderQr().solve(one);
  const double ca = c(0), cb = c(1), cc = c(2), cd = c(3), ce = c(4);
  const double det = 4 * ca * cb - cc * cc;
  if (!(ca > 0) || !(cb > 0) || !(det > 0))
    throw std::invalid_argument("ellipse fit: the readings do not lie on an ellipse");
  // Centre: 2a p + c q + d = 0, c p + 2b q + e = 0.
  const double p = (cc * ce - 2 * cb * cd) / det, q = (cc * cd - 2 * ca * ce) / det;
  const double k = 1 + ca * p * p + cb * q * q + cc * p * q;
  const double sphi = -cc / (2 * std::sqrt(ca * cb));
  const double cphi = std::sqrt(1 - sphi * sphi);
  EllipseCorrection e;
  e.phase_rad = std::asin(sphi);
  e.amp_a = sc / (cphi * std::sqrt(ca / k));
  e.amp_b = sc / (cphi * std::sqrt(cb / k));
  e.offset_a = ma + sc * p;
  e.offset_b = mb + sc * q;
  return e;
}

PositionDecoder::PositionDecoder(double period_m) : period_m_(period_m) {
  if (!(period_m > 0) || !std::isfinite(period_m))
    throw std::invalid_argument("position decoder: period must be > 0 m");
}

void PositionDecoder::Reset(double electrical, double position) {
  last_ = electrical;
  unwrapped_ = electrical;
  origin_rad_ = electrical;
  origin_m_ = position;
}

double PositionDecoder::Update(double electrical) {
  unwrapped_ += std::remainder(electrical - last_, 2 * kPi);
  last_ = electrical;
  return origin_m_ + (unwrapped_ - origin_rad_) / (2 * kPi) * period_m_;
}

}  // namespace xmr::sensor
