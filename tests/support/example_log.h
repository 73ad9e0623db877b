#pragma once
// A synthetic encoder log with known hysteresis: the built-in example of `xmrsim run` until the
// end-to-end simulator replaces it, and a fixture for tests and benchmarks.
//
// y = wrap(x + e_LD(x) + h(x) + n), with e_LD a Lagging-domain forward model (the truth), h the
// common-mode error h(x) = a2 sin(2x) + a4 sin(4x + 0.3) of an AMR bridge (x electrical) and n
// white Gaussian noise. Angles in electrical degrees, period 360, wrapped into [0, 360).

#include <cstdint>
#include <vector>

#include "xmrsim/common/random.h"
#include "xmrsim/compensator/lagging_domain.h"

namespace xmr::testing {

struct ExampleLogOptions {
  compensator::LaggingDomainParams truth{{1.0, 2.5, 4.5, 7.0}, {0.05, 0.04, 0.03, 0.02}, 360.0, {}};
  double harmonic2_deg = 0.0;   // a2 [deg]
  double harmonic4_deg = 0.0;   // a4 [deg]
  double noise_deg = 0.0;       // sigma of n [deg]
  double step_deg = 0.05;       // sampling step of the reference [deg]
  double sweep_span_deg = 720;  // one leg of the calibration sweep [deg]
  int validation_moves = 40;
  uint64_t seed = 1;
};

struct ExampleLog {
  std::vector<double> cal_x, cal_y;  // calibration sweep (down-turn-up) [deg]
  std::vector<double> val_x, val_y;  // validation run [deg]
  ExampleLogOptions options;
};

ExampleLog MakeExampleLog(const ExampleLogOptions& options);

using xmr::GaussianSource;  // seeded, platform-independent normal deviates

}  // namespace xmr::testing
