#pragma once
// Scenario files: YAML onto the Scenario struct through the schema of sim/scenario.h, and the
// resolved scenario back to YAML (stored in every output). Files a scenario names (a validation
// trajectory) are read here, relative to the scenario, so that the simulator itself reads none.

#include <cstddef>
#include <string>

#include "xmrsim/sim/scenario.h"

namespace xmr::io {

// Limits of a scenario file (documented in scenarios/README.md): its size, the number of YAML
// values and the nesting depth. Anchors, aliases and more than one document are refused.
inline constexpr size_t kMaxScenarioBytes = 1 << 20;
inline constexpr long kMaxScenarioNodes = 10000;
inline constexpr int kMaxScenarioDepth = 8;

// Parses a scenario file; throws std::invalid_argument naming file, line and key, and
// xmr::IoError when the file cannot be read.
sim::Scenario LoadScenario(const std::string& path);
// The same from text; `source_name` starts every message, relative file names are taken from
// the working folder.
sim::Scenario ParseScenario(const std::string& yaml_text, const std::string& source_name);
// The resolved scenario as YAML (every key, with its value).
std::string ScenarioToYaml(const sim::Scenario& s);

}  // namespace xmr::io
