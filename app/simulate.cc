#include <iostream>

#include "app/commands.h"
#include "app/support.h"
#include "io/files.h"
#include "io/hdf5_dataset.h"
#include "io/scenario_yaml.h"
#include "sim/pipeline.h"

namespace xmr::app {
using namespace xmr::io;
using namespace xmr::sim;

int RunSimulate(const SimulateCommand& c, std::ostream& out) {
  const Scenario sc = ScenarioOf(c.scenario, c.sets);
  CheckOutputPath(c.output, c.force);
  CheckThreads(c.threads, "simulate");
  SimulateOptions o;
  o.encoder.threads = c.threads;
  o.max_samples = c.max_samples;
  o.max_grain_steps = c.max_grain_steps;
  WithContext(c.scenario, [&] { CheckWork(sc, c.max_samples, c.max_grain_steps); });
  o.progress = TerminalProgress("simulate", c.progress);
  const MotionSamples motion = MotionOf(sc, c.max_samples);
  // The dataset streams into the file as the encoder runs (no y_comp: nothing is compensated).
  WithContext(c.scenario, [&] { SimulateToHdf5(c.output, sc, c.force, o); });
  EndProgress(o.progress);
  out << "simulated " << motion.calibration << " + " << motion.x_el_deg.size() - motion.calibration
      << " samples of " << sc.name << "; wrote " << c.output << "\n";
  return 0;
}

}  // namespace xmr::app
