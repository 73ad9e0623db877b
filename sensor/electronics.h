#pragma once
// Readout electronics of the two bridge channels: supply, amplifier, channel errors, white
// noise and the ADC.
//   v = G Vcc (V_A, V_B)/Vcc;  B gets the gain mismatch and the quadrature error:
//   B' = (1 + dg) (B cos phi + A sin phi);  then the offsets, white noise of std
//   sigma = density sqrt(bandwidth) (seeded), and an ADC of `bits` over [-range, +range) with
//   rounding to the nearest level and clipping.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "xmrsim/common/random.h"

namespace xmr::sensor {

struct ElectronicsOptions {
  double supply_V = 5.0;                               // bridge supply Vcc [V], > 0
  double gain = 20.0;                                  // amplifier gain [V/V], > 0
  Eigen::Vector2d offset_V = Eigen::Vector2d::Zero();  // per-channel offset at the ADC input [V]
  double gain_mismatch = 0.0;                          // relative gain error of channel B [1]
  double phase_error_rad = 0.0;                        // quadrature error of channel B [rad]
  double noise_density_V_per_sqrtHz = 0.0;             // white noise at the ADC input [V/sqrt(Hz)]
  double bandwidth_Hz = 100e3;                         // noise bandwidth [Hz]
  int adc_bits = 16;                                   // 1..32
  double adc_range_V = 2.5;                            // full scale +-range [V]
  double sample_rate_Hz = 100e3;                       // sampling rate [Hz]
  uint64_t seed = 1;
  bool IsValid(std::string* why) const;
};

class Electronics {
 public:
  explicit Electronics(const ElectronicsOptions& options);  // throws on invalid options
  // (V_A, V_B)/Vcc from the bridges -> ADC readings [V] (quantized levels).
  Eigen::Vector2d Process(const Eigen::Vector2d& bridge_over_vcc);
  double Quantize(double v) const;
  double lsb_V() const { return lsb_; }
  double noise_sigma_V() const { return sigma_; }
  const ElectronicsOptions& options() const { return o_; }

 private:
  ElectronicsOptions o_;
  double lsb_, sigma_;
  GaussianSource noise_;
};

}  // namespace xmr::sensor
