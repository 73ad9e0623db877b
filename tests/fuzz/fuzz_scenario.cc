// libFuzzer target: the scenario reader (io::ParseScenario: YAML screen, schema, cross-key
// checks) and what a command does next with a scenario before any simulation (the work
// estimate, the resolved YAML). Any input must end in a scenario or a std::invalid_argument
// (an xmr::IoError when it names a trajectory file that cannot be read).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "xmrsim/common/errors.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/pipeline.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const xmr::sim::Scenario s = xmr::io::ParseScenario(text, "fuzz.yaml");
    (void)xmr::sim::EstimateSamples(s);
    (void)xmr::io::ScenarioToYaml(s);
  } catch (const std::invalid_argument&) {
  } catch (const xmr::IoError&) {
  }
  return 0;
}
