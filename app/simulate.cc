#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "app/commands.h"
#include "io/files.h"
#include "io/hdf5_dataset.h"
#include "io/scenario_yaml.h"
#include "sim/pipeline.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;
using namespace xmr::sim;

int RunSimulate(const SimulateCommand& c, std::ostream& out) {
  const Scenario sc = LoadScenario(c.scenario);
  CheckOutputPath(c.output, c.force);
  Simulation sim = Simulate(sc);
  for (SegmentData* d : {&sim.calibration, &sim.validation})
    d->y_comp_deg = d->y_deg;  // not compensated
  WriteSimulationHdf5(c.output, sim, c.force);
  out << "simulated " << sim.calibration.x_deg.size() << " + " << sim.validation.x_deg.size()
      << " samples of " << sc.name << "; wrote " << c.output << "\n";
  return 0;
}

}  // namespace xmr::app
