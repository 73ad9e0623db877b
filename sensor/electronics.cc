#include "xmrsim/sensor/electronics.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/constants.h"

namespace xmr::sensor {

bool ElectronicsOptions::IsValid(std::string* why) const {
  std::ostringstream m;
  if (!(supply_V > 0) || !std::isfinite(supply_V))
    m << "electronics supply_V = " << supply_V << "; expected > 0";
  else if (!(gain > 0) || !std::isfinite(gain))
    m << "electronics gain = " << gain << "; expected > 0";
  else if (!offset_V.allFinite())
    m << "electronics offsets must be finite";
  else if (!(gain_mismatch > -1) || !std::isfinite(gain_mismatch))
    m << "electronics gain_mismatch must be > -1";
  else if (!(std::abs(phase_error_rad) < kPi / 4))
    m << "electronics phase_error_rad must be below pi/4";
  else if (!(noise_density_V_per_sqrtHz >= 0) || !(bandwidth_Hz > 0))
    m << "electronics noise density must be >= 0 and the bandwidth > 0";
  else if (adc_bits < 1 || adc_bits > 32)
    m << "electronics adc_bits = " << adc_bits << "; expected 1..32";
  else if (!(adc_range_V > 0) || !std::isfinite(adc_range_V))
    m << "electronics adc_range_V must be > 0";
  else if (!(sample_rate_Hz > 0) || !std::isfinite(sample_rate_Hz))
    m << "electronics sample_rate_Hz must be > 0";
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

Electronics::Electronics(const ElectronicsOptions& o) : o_(o), noise_(o.seed) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  lsb_ = 2.0 * o.adc_range_V / std::ldexp(1.0, o.adc_bits);
  sigma_ = o.noise_density_V_per_sqrtHz * std::sqrt(o.bandwidth_Hz);
}

double Electronics::Quantize(double v) const {
  const double levels = std::ldexp(1.0, o_.adc_bits);
  double code = std::floor(v / lsb_ + 0.5);  // nearest level
  code = std::min(std::max(code, -levels / 2), levels / 2 - 1);
  return code * lsb_;
}

Eigen::Vector2d Electronics::Process(const Eigen::Vector2d& b) {
  const double k = o_.gain * o_.supply_V;
  const double a = k * b.x();
  const double bb = k * (1.0 + o_.gain_mismatch) *
                    (b.y() * std::cos(o_.phase_error_rad) + b.x() * std::sin(o_.phase_error_rad));
  Eigen::Vector2d v(a, bb);
  v += o_.offset_V;
  if (sigma_ > 0) {
    v.x() += sigma_ * noise_.Next();
    v.y() += sigma_ * noise_.Next();
  }
  return {Quantize(v.x()), Quantize(v.y())};
}

}  // namespace xmr::sensor
