#pragma once
// Shared fixtures: a typical Lagging-domain truth and logs generated from it.

#include <vector>

#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/sim/motion.h"

namespace xmr::testing {

// A typical AMR-like truth in electrical degrees: N = 4, L = 2 phi_N = 14 deg, HME = 2 sum w phi.
inline compensator::LaggingDomainParams TypicalTruth(double period = 360.0) {
  return {{1.0, 2.5, 4.5, 7.0}, {0.05, 0.04, 0.03, 0.02}, period, {}};
}

// Equidistant truth, phi_i = i L / (2N), the calibration's own placement.
inline compensator::LaggingDomainParams EquidistantTruth(int n, double length,
                                                         double period = 0.0) {
  compensator::LaggingDomainParams p;
  p.period = period;
  for (int i = 1; i <= n; ++i) {
    p.phi.push_back(i * length / (2.0 * n));
    p.w.push_back(0.02 + 0.01 * ((i * 7) % 5));
  }
  return p;
}

// y = forward(x) from a neutral start at x[0].
inline std::vector<double> Forward(const compensator::LaggingDomainParams& p,
                                   const std::vector<double>& x) {
  compensator::LaggingDomainModel<double> m(p);
  m.ResetNeutral(x.front());
  return compensator::ApplyForward(m, x);
}

}  // namespace xmr::testing
