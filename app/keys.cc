#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::app {

int RunKeys(const KeysCommand& c, std::ostream& out) {
  std::vector<sim::ScenarioKeyInfo> keys = sim::ScenarioSchema();
  const bool of_scenario = !c.scenario.empty() || !c.sets.empty();
  if (of_scenario) {  // the values of this scenario beside the defaults
    const auto values = sim::ScenarioKeyValues(ScenarioOf(c.scenario, c.sets));
    for (size_t i = 0; i < keys.size(); ++i) keys[i].default_value = values[i].second;
  }
  const char* value_name = of_scenario ? "value" : "default";
  if (c.json) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const auto& k : keys) {
      nlohmann::ordered_json row;
      row["key"] = k.key;
      row["unit"] = k.unit.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(k.unit);
      row["accepts"] = k.accepts;
      row[value_name] = k.default_value;
      j.push_back(row);
    }
    std::cout << j.dump(1) << "\n";
    return 0;
  }
  size_t wk = 3, wu = 4, wa = 7;
  for (const auto& k : keys)
    wk = std::max(wk, k.key.size()), wu = std::max(wu, k.unit.size()),
    wa = std::max(wa, k.accepts.size());
  out << std::left << std::setw(static_cast<int>(wk + 2)) << "key"
      << std::setw(static_cast<int>(wu + 2)) << "unit" << std::setw(static_cast<int>(wa + 2))
      << "accepts" << value_name << "\n";
  for (const auto& k : keys)
    out << std::left << std::setw(static_cast<int>(wk + 2)) << k.key
        << std::setw(static_cast<int>(wu + 2)) << (k.unit.empty() ? "-" : k.unit)
        << std::setw(static_cast<int>(wa + 2)) << k.accepts << k.default_value << "\n";
  return 0;
}

// The command line: `xmrsim keys` and its options (main.cc dispatches).
Command AddKeysCommand(CLI::App& app) {
  auto keys = std::make_shared<KeysCommand>();
  auto* k = app.add_subcommand(
      "keys", "list the scenario keys: unit, accepted values and the built-in default");
  k->add_option("scenario", keys->scenario,
                "scenario YAML: list its resolved values instead of the defaults");
  AddScenarioSets(k, &keys->sets);
  k->add_flag("--json", keys->json, "print JSON (key, unit, accepts, default or value)");
  return {k, [keys](const GlobalFlags&, std::ostream& text) {
            return RunKeys(*keys, keys->json ? std::cout : text);
          }};
}

}  // namespace xmr::app
