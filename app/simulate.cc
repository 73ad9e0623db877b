#include <iostream>
#include <memory>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/pipeline.h"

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

// The command line: `xmrsim simulate` and its options (main.cc dispatches).
Command AddSimulateCommand(CLI::App& app) {
  auto simc = std::make_shared<SimulateCommand>();
  auto* m = app.add_subcommand("simulate", "simulate a scenario into an HDF5 dataset");
  m->add_option("scenario", simc->scenario, "scenario YAML")->required();
  AddScenarioSets(m, &simc->sets);
  m->add_option("-o,--output", simc->output, "HDF5 file to write")->required();
  m->add_flag("--force", simc->force, "replace an existing output file");
  m->add_option("-j,--threads", simc->threads,
                "threads across the film's grains (the same dataset for any count)")
      ->capture_default_str();
  AddWorkLimits(m, &simc->max_samples, &simc->max_grain_steps);
  return {m, [simc](const GlobalFlags& flags, std::ostream& text) {
            simc->progress = !flags.quiet;
            return RunSimulate(*simc, text);
          }};
}

}  // namespace xmr::app
