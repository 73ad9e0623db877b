#include "tests/support/example_log.h"

#include <cmath>
#include <numbers>
#include <random>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/sim/motion.h"

namespace xmr::testing {
using sim::CalibrationSweep;
using sim::ValidationRun;

namespace {

void Synthesize(const ExampleLogOptions& o, const std::vector<double>& xu, GaussianSource& noise,
                std::vector<double>* x, std::vector<double>* y) {
  using compensator::WrapPositive;
  constexpr double kDeg = std::numbers::pi / 180.0;
  compensator::LaggingDomainModel<double> model(o.truth);
  const double period = o.truth.period;
  model.ResetNeutral(WrapPositive(xu[0], period));
  x->resize(xu.size());
  y->resize(xu.size());
  for (size_t k = 0; k < xu.size(); ++k) {
    const double xk = WrapPositive(xu[k], period);
    const double e = k == 0 ? model.Estimate() : model.Update(xk);
    const double h =
        o.harmonic2_deg * std::sin(2 * xk * kDeg) + o.harmonic4_deg * std::sin(4 * xk * kDeg + 0.3);
    (*x)[k] = xk;
    (*y)[k] = WrapPositive(xk + e + h + o.noise_deg * noise.Next(), period);
  }
}

}  // namespace

ExampleLog MakeExampleLog(const ExampleLogOptions& o) {
  ExampleLog log;
  log.options = o;
  GaussianSource noise(o.seed);
  const double top = 2.0 * o.sweep_span_deg;
  const auto sweep = CalibrationSweep(top, top - o.sweep_span_deg, top, o.step_deg);
  Synthesize(o, sweep, noise, &log.cal_x, &log.cal_y);
  const auto run =
      ValidationRun(top - o.sweep_span_deg, top, o.step_deg, 20.0, o.validation_moves, o.seed + 1);
  Synthesize(o, run, noise, &log.val_x, &log.val_y);
  return log;
}

}  // namespace xmr::testing
