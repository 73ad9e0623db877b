// Calibrates the installed compensator on a synthetic sweep and compensates it: exit 0 when the
// recovered model removes the hysteresis.
#include <xmrsim/common/version.h>
#include <xmrsim/compensator/calibration.h>
#include <xmrsim/compensator/lagging_domain.h>
#include <xmrsim/compensator/metrics.h>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  namespace cmp = xmr::compensator;
  const cmp::LaggingDomainParams truth{{1.0, 2.0, 3.0}, {0.05, 0.04, 0.03}, 360.0};
  std::vector<double> x;
  for (double v = 300; v >= 60; v -= 0.1) x.push_back(v);
  for (double v = 60; v <= 300; v += 0.1) x.push_back(v);
  cmp::LaggingDomainModel<double> m(truth);
  m.ResetNeutral(x.front());
  std::vector<double> y = cmp::ApplyForward(m, x);
  cmp::CalibrationOptions o;
  o.num_domains = 3;
  o.input = cmp::ModelInput::kReference;
  const cmp::CalibrationSummary s = cmp::Calibrate(x, y, o);
  if (!s.success) {
    std::printf("calibration failed: %s\n", s.message.c_str());
    return 1;
  }
  double worst = 0;
  for (int i = 0; i < 3; ++i) worst = std::fmax(worst, std::fabs(s.params.w[i] - truth.w[i]));
  std::printf("xmrsim %s: L = %.6f, worst weight error %.3g\n", xmr::kVersion, s.length, worst);
  return worst < 1e-4 ? 0 : 1;  // links and runs: precision is the unit tests'
}
