#pragma once
// The phenomenological "hard fraction" film for the tests of its mechanism: a wide film of
// grains (1 mm x 2 mm, so no shape anisotropy) whose soft bulk follows the field while a
// declared share of hard grains (10%, median H_K 20 mT) does not. Nothing in a strip's geometry
// sets that share; it is the comparison film (scenarios/rotating_weak_field.yaml), not the
// built-in one. Tests of the grain machinery (SIMD lanes, streaming, LLG, thread counts,
// Jiles-Atherton) run on it because its grains are independent and cheap.

#include <string>
#include <utility>
#include <vector>

namespace xmr::testing {

// The scenario's film: block with the hard-fraction film, each (key, value) of `overrides`
// replacing the key of that name or added after the others (keys at the film's indentation;
// a value may be a nested block that starts on its own line).
inline std::string HardFractionFilm(
    const std::vector<std::pair<std::string, std::string>>& overrides = {}) {
  std::vector<std::pair<std::string, std::string>> keys = {
      {"ensemble", "grains"},   {"ends", "ignored"},     {"easy_axis_frame", "strip"},
      {"width_um", "1000"},     {"length_um", "2000"},   {"hard_fraction", "0.1"},
      {"hard_grains", "1024"},  {"hard_window", "true"}, {"hard_hk_median_mT", "20"},
      {"hard_hk_sigma", "0.7"},
  };
  for (const auto& [k, v] : overrides) {
    bool replaced = false;
    for (auto& kv : keys)
      if (kv.first == k) kv.second = v, replaced = true;
    if (!replaced) keys.emplace_back(k, v);
  }
  std::string out = "film:\n";
  for (const auto& [k, v] : keys)
    out += "  " + k + ":" + (v.empty() || v.front() == '\n' ? "" : " ") + v + "\n";
  return out;
}

}  // namespace xmr::testing

#include "xmrsim/sim/scenario.h"

namespace xmr::testing {

// The same film set on a scenario already read (a shipped one), key by key as a file would.
inline void UseHardFractionFilm(sim::Scenario* s) {
  const std::string block = HardFractionFilm();
  size_t at = block.find('\n') + 1;
  while (at < block.size()) {
    const size_t end = block.find('\n', at);
    const std::string line = block.substr(at + 2, end - at - 2);
    const size_t colon = line.find(':');
    sim::SetScenarioKey(s, "film." + line.substr(0, colon), line.substr(colon + 2),
                        "the hard-fraction film");
    at = end + 1;
  }
}

}  // namespace xmr::testing
