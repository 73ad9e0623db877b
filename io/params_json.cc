#include "io/params_json.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/errors.h"
#include "common/version.h"

namespace xmr::io {

using nlohmann::json;
namespace cmp = xmr::compensator;

std::string ParamsToJson(const StoredParams& p, const cmp::CalibrationSummary* s) {
  json j;
  j["format"] = "xmrsim-lagging-domain";
  j["version"] = kVersion;
  j["domains"] = p.params.num_domains();
  j["phi"] = p.params.phi;
  j["w"] = p.params.w;
  if (!p.params.modulation.empty()) j["modulation"] = p.params.modulation;
  j["length"] = p.length;
  j["period"] = p.params.period;
  j["unit"] = p.unit;
  j["model_input"] = cmp::ToString(p.model_input);
  j["mode"] = cmp::ToString(p.mode);
  if (!p.source.empty()) j["source"] = p.source;
  if (s) {
    json c;
    c["direction"] = s->direction < 0 ? "down-turn-up" : "up-turn-down";
    c["turn_index"] = s->turn_index;
    c["saturation_index"] = s->saturation_index;
    c["length_detected"] = s->length_detected;
    c["slopes"] = s->slopes;
    c["segment_samples"] = s->segment_samples;
    c["fit_rms"] = s->fit_rms;
    c["warnings"] = s->warnings;
    c["method"] = cmp::ToString(s->method);
    c["common_mode_periods"] = s->common_mode_periods;
    c["compensable"] = s->compensable;
    if (!s->compensable) {
      c["verdict"] = s->verdict;
      c["refused_w"] = s->fitted_w;
    }
    if (s->self_check.valid)
      c["self_check"] = {{"hme_before", s->self_check.hme_before},
                         {"hme_after", s->self_check.hme_after},
                         {"gain", s->self_check.gain},
                         {"samples", s->self_check.samples}};
    j["calibration"] = c;
  }
  return j.dump(2) + "\n";
}

StoredParams ReadParamsJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path, "cannot open for reading");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
  auto need = [&](const char* key) -> const json& {
    if (!j.is_object() || !j.contains(key))
      throw std::invalid_argument(path + ": missing key '" + key + "'");
    return j[key];
  };
  StoredParams p;
  try {
    if (need("format").get<std::string>() != "xmrsim-lagging-domain")
      throw std::invalid_argument("key 'format' is '" + j["format"].get<std::string>() +
                                  "'; expected 'xmrsim-lagging-domain'");
    p.params.phi = need("phi").get<std::vector<double>>();
    p.params.w = need("w").get<std::vector<double>>();
    if (j.contains("modulation")) p.params.modulation = j["modulation"].get<std::vector<double>>();
    p.params.period = need("period").get<double>();
    p.length = j.value("length", 0.0);
    p.unit = need("unit").get<std::string>();
    p.model_input = cmp::ParseModelInput(need("model_input").get<std::string>());
    p.mode = cmp::ParseMode(need("mode").get<std::string>(), p.model_input);
    p.source = j.value("source", "");
    if (need("domains").get<int>() != p.params.num_domains())
      throw std::invalid_argument("key 'domains' = " + std::to_string(j["domains"].get<int>()) +
                                  " but 'phi' has " + std::to_string(p.params.num_domains()) +
                                  " entries");
  } catch (const json::exception& e) {
    throw std::invalid_argument(path + ": wrong type: " + e.what());
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    throw std::invalid_argument(m.rfind(path, 0) == 0 ? m : path + ": " + m);
  }
  std::string why;
  if (!p.params.IsValid(&why)) throw std::invalid_argument(path + ": " + why);
  return p;
}

}  // namespace xmr::io
