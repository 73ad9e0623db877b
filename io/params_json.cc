#include "xmrsim/io/params_json.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/common/version.h"
#include "xmrsim/io/files.h"

namespace xmr::io {

using nlohmann::json;
namespace cmp = xmr::compensator;

namespace {
json SummaryJson(const cmp::CalibrationSummary& summary) {
  const cmp::CalibrationSummary* s = &summary;
  json c;
  c["direction"] = s->direction < 0 ? "down-turn-up" : "up-turn-down";
  c["turn_index"] = s->turn_index;
  c["saturation_index"] = s->saturation_index;
  c["length_detected"] = s->length_detected;
  // Every key always present (null where it does not apply; docs/json.md).
  c["length_basis"] = s->length_detected ? json(compensator::ToString(s->length_basis)) : json();
  c["length_near_ties"] = s->length_candidates.empty() ? json() : json(s->length_candidates);
  c["slopes"] = s->slopes;
  c["segment_samples"] = s->segment_samples;
  c["fit_rms"] = s->fit_rms;
  c["warnings"] = s->warnings;
  c["method"] = cmp::ToString(s->method);
  c["common_mode_periods"] = s->common_mode_periods;
  c["compensable"] = s->compensable;
  c["loop"] = s->leading ? "leading" : "lagging";
  c["verdict"] = s->compensable ? json() : json(s->verdict);
  c["refused_w"] = s->compensable ? json() : json(s->fitted_w);
  auto scan_json = [](const std::vector<compensator::OrderCandidate>& scan) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& o : scan)
      if (o.fitted) a.push_back({{"order", o.order}, {"fit_rms", std::sqrt(o.mean_square)}});
    return a;
  };
  c["domains_auto"] = nullptr;
  if (s->domains_auto)
    c["domains_auto"] = {{"chosen", s->params.num_domains()},
                         {"scan", scan_json(s->domains_scan)},
                         {"rule",
                          "the smallest N whose mean squared fit residual lies within "
                          "sqrt(2/n) of the least, at the first calibration's L"}};
  c["modulation_order_auto"] = nullptr;
  if (!s->modulation_scan.empty())
    c["modulation_order_auto"] = {{"chosen", s->modulation_order},
                                  {"scan", scan_json(s->modulation_scan)}};
  c["self_check"] = nullptr;
  if (s->self_check.valid)
    c["self_check"] = {{"whole_sweep", nullptr},
                       {"hme_before", s->self_check.hme_before},
                       {"hme_after", s->self_check.hme_after},
                       {"gain", s->self_check.gain},
                       {"samples", s->self_check.samples},
                       {"rated", "where the pre-turn branch has settled"}};
  if (s->self_check.valid && s->self_check.whole_valid)
    c["self_check"]["whole_sweep"] = {{"hme_before", s->self_check.whole_hme_before},
                                      {"hme_after", s->self_check.whole_hme_after},
                                      {"gain", s->self_check.whole_gain},
                                      {"rated", "from the first sample, as compensate + hme"}};
  return c;
}
}  // namespace

std::string ParamsToJson(const StoredParams& p, const cmp::CalibrationSummary* s) {
  json j;
  j["format"] = "xmrsim-lagging-domain";
  j["version"] = kVersion;
  j["domains"] = p.params.num_domains();
  j["phi"] = p.params.phi;
  j["w"] = p.params.w;
  j["modulation"] = p.params.modulation.empty() ? json() : json(p.params.modulation);
  j["length"] = p.length;
  j["period"] = p.params.period;
  j["unit"] = p.unit;
  j["model_input"] = cmp::ToString(p.model_input);
  j["mode"] = cmp::ToString(p.mode);
  if (!p.source.empty()) j["source"] = p.source;
  if (s) j["calibration"] = SummaryJson(*s);
  return j.dump(2) + "\n";
}

std::string ScheduleToJson(const StoredParams& p,
                           const std::vector<cmp::CalibrationSummary>& summaries) {
  XMR_ASSERT(p.schedule.has_value());
  const cmp::ScheduledParams& sc = *p.schedule;
  json j;
  j["format"] = "xmrsim-lagging-domain-schedule";
  j["version"] = kVersion;
  j["domains"] = sc.num_domains();
  j["period"] = sc.period();
  j["unit"] = p.unit;
  j["model_input"] = cmp::ToString(p.model_input);
  j["mode"] = cmp::ToString(p.mode);
  json sets = json::array();
  for (size_t k = 0; k < sc.sets.size(); ++k) {
    json s = {{"value", sc.values[k]}, {"phi", sc.sets[k].phi}, {"w", sc.sets[k].w}};
    if (k < p.set_lengths.size()) s["length"] = p.set_lengths[k];
    if (k < p.set_sources.size()) s["source"] = p.set_sources[k];
    if (k < summaries.size()) s["calibration"] = SummaryJson(summaries[k]);
    sets.push_back(s);
  }
  j["schedule"] = {{"variable", sc.variable},
                   {"variable_unit", sc.variable_unit},
                   {"interpolation", cmp::ToString(sc.interpolation)},
                   {"sets", sets}};
  return j.dump(2) + "\n";
}

void RequireFixed(const StoredParams& p, const std::string& path, const std::string& command) {
  if (p.schedule)
    throw std::invalid_argument(path + ": a scheduled model (" +
                                std::to_string(p.schedule->num_sets()) + " sets over " +
                                p.schedule->variable + "); " + command +
                                " runs one fixed model (compensate takes a schedule with "
                                "--schedule-value or --schedule-column)");
}

StoredParams ReadParamsJson(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError(path, "is a folder; expected a parameters file (JSON)");
  RequireRegularInput(path, "a parameters file (JSON)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open for reading");
  std::string text(kMaxParamsBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw IoError(path, "read error");
  text.resize(static_cast<size_t>(in.gcount()));
  return ParseParamsJson(text, path);
}

StoredParams ParseParamsJson(const std::string& text, const std::string& path) {
  if (text.size() > kMaxParamsBytes)
    throw std::invalid_argument(path + ": larger than " + std::to_string(kMaxParamsBytes) +
                                " bytes; expected a parameters file from xmrsim calibrate");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    // The line of the byte where parsing stopped (nlohmann counts from 1); a number overflow
    // (out_of_range) carries no position: the line of its text then.
    size_t at = text.size();
    if (const auto* pe = dynamic_cast<const json::parse_error*>(&e))
      at = std::min(text.size(), pe->byte > 0 ? pe->byte - 1 : 0);
    else if (const std::string w = e.what(); w.find("parsing '") != std::string::npos) {
      const size_t q = w.find("parsing '") + 9;
      const std::string token = w.substr(q, w.find('\'', q) - q);
      if (const size_t f = text.find(token); !token.empty() && f != std::string::npos) at = f;
    }
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    std::string what = e.what();
    if (const auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw std::invalid_argument(path + ":" + std::to_string(line) +
                                ": not valid JSON: " + Echo(what));
  }
  if (!j.is_object())
    throw std::invalid_argument(path + ": expected a JSON object with keys format, phi, w, ...");
  // Every key read names itself in the message: "w: expected an array of numbers".
  auto need = [&](const char* key) -> const json& {
    if (!j.contains(key)) throw std::invalid_argument(path + ": missing key '" + key + "'");
    return j[key];
  };
  auto text_of = [&](const char* key, const json& v) {
    if (!v.is_string())
      throw std::invalid_argument(path + ": key '" + key + "': expected a string, found " +
                                  v.type_name());
    return v.get<std::string>();
  };
  auto number_of = [&](const char* key, const json& v) {
    if (!v.is_number())
      throw std::invalid_argument(path + ": key '" + key + "': expected a number, found " +
                                  v.type_name());
    return v.get<double>();
  };
  auto numbers_of = [&](const char* key, const json& v) {
    if (!v.is_array())
      throw std::invalid_argument(path + ": key '" + key +
                                  "': expected an array of numbers, found " + v.type_name());
    if (v.size() > kMaxParamsEntries)
      throw std::invalid_argument(path + ": key '" + key + "': " + std::to_string(v.size()) +
                                  " entries; the limit is " + std::to_string(kMaxParamsEntries));
    std::vector<double> out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number())
        throw std::invalid_argument(path + ": key '" + key + "'[" + std::to_string(i) +
                                    "]: expected a number, found " + v[i].type_name());
      out.push_back(v[i].get<double>());
    }
    return out;
  };
  StoredParams p;
  try {
    const std::string format = text_of("format", need("format"));
    const bool scheduled = format == "xmrsim-lagging-domain-schedule";
    if (format != "xmrsim-lagging-domain" && !scheduled)
      throw std::invalid_argument("key 'format' is '" + Echo(format) +
                                  "'; expected 'xmrsim-lagging-domain' or "
                                  "'xmrsim-lagging-domain-schedule'");
    if (scheduled) {
      const json& sc = need("schedule");
      if (!sc.is_object())
        throw std::invalid_argument(std::string("key 'schedule': expected an object, found ") +
                                    sc.type_name());
      auto in = [&](const char* key) -> const json& {
        if (!sc.contains(key))
          throw std::invalid_argument(std::string("missing key 'schedule.") + key + "'");
        return sc[key];
      };
      cmp::ScheduledParams s;
      s.variable = text_of("schedule.variable", in("variable"));
      s.variable_unit = sc.contains("variable_unit")
                            ? text_of("schedule.variable_unit", sc["variable_unit"])
                            : "";
      s.interpolation =
          cmp::ParseScheduleInterpolation(text_of("schedule.interpolation", in("interpolation")));
      const json& sets = in("sets");
      if (!sets.is_array() || sets.size() < 2 ||
          sets.size() > static_cast<size_t>(cmp::ScheduledParams::kMaxSets))
        throw std::invalid_argument("key 'schedule.sets': expected an array of 2.." +
                                    std::to_string(cmp::ScheduledParams::kMaxSets) +
                                    " sets, found " +
                                    (sets.is_array() ? std::to_string(sets.size()) + " entries"
                                                     : std::string(sets.type_name())));
      const double period = number_of("period", need("period"));
      for (size_t k = 0; k < sets.size(); ++k) {
        const std::string at = "schedule.sets[" + std::to_string(k) + "]";
        const json& e = sets[k];
        if (!e.is_object())
          throw std::invalid_argument("key '" + at + "': expected an object, found " +
                                      e.type_name());
        auto key = [&](const char* name) -> const json& {
          if (!e.contains(name))
            throw std::invalid_argument("missing key '" + at + "." + name + "'");
          return e[name];
        };
        for (const auto& [name, value] : e.items()) {  // a key the set cannot hold is no model
          (void)value;
          if (name == "modulation" || name == "modulation_order")
            throw std::invalid_argument("key '" + at + "." + name +
                                        "': a schedule's sets are plain models; a position model "
                                        "(modulation) cannot be scheduled; expected only value, "
                                        "phi, w, length, source and calibration");
          if (name != "value" && name != "phi" && name != "w" && name != "length" &&
              name != "source" && name != "calibration")
            throw std::invalid_argument("unknown key '" + at + "." + Echo(name) +
                                        "'; expected value, phi, w, length, source and "
                                        "calibration");
        }
        s.values.push_back(number_of((at + ".value").c_str(), key("value")));
        cmp::LaggingDomainParams set;
        set.phi = numbers_of((at + ".phi").c_str(), key("phi"));
        set.w = numbers_of((at + ".w").c_str(), key("w"));
        set.period = period;
        s.sets.push_back(set);
        p.set_lengths.push_back(
            e.contains("length") ? number_of((at + ".length").c_str(), e["length"]) : 0.0);
        p.set_sources.push_back(
            e.contains("source") ? text_of((at + ".source").c_str(), e["source"]) : "");
      }
      std::string why;
      if (!s.IsValid(&why)) throw std::invalid_argument(why);
      p.params = s.sets.front();
      p.length = p.set_lengths.front();
      p.schedule = s;
    } else {
      p.params.phi = numbers_of("phi", need("phi"));
      p.params.w = numbers_of("w", need("w"));
    }
    if (j.contains("modulation") && !j["modulation"].is_null() && !scheduled)
      p.params.modulation = numbers_of("modulation", j["modulation"]);
    p.params.period = number_of("period", need("period"));
    if (!scheduled) p.length = j.contains("length") ? number_of("length", j["length"]) : 0.0;
    p.unit = text_of("unit", need("unit"));
    if (p.unit != "deg" && p.unit != "rad" && p.unit != "mm" && p.unit != "um" && p.unit != "m" &&
        p.unit != "none")
      throw std::invalid_argument("key 'unit' is '" + Echo(p.unit) +
                                  "'; expected deg, rad, mm, um, m or none");
    p.model_input = cmp::ParseModelInput(text_of("model_input", need("model_input")));
    p.mode = cmp::ParseMode(text_of("mode", need("mode")), p.model_input);
    p.source = j.contains("source") ? text_of("source", j["source"]) : "";
    if (scheduled && p.mode != cmp::CompensationMode::kFeedOutput)
      throw std::invalid_argument("key 'mode' is '" + std::string(cmp::ToString(p.mode)) +
                                  "'; a scheduled model runs in 'feed_output' mode");
    const json& d = need("domains");
    if (!d.is_number_integer())
      throw std::invalid_argument(std::string("key 'domains': expected a whole number, found ") +
                                  d.type_name());
    if (d.get<long long>() != p.params.num_domains())
      throw std::invalid_argument("key 'domains' = " + std::to_string(d.get<long long>()) +
                                  " but 'phi' has " + std::to_string(p.params.num_domains()) +
                                  " entries");
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    throw std::invalid_argument(m.rfind(path, 0) == 0 ? m : path + ": " + m);
  }
  std::string why;
  if (!p.params.IsValid(&why)) throw std::invalid_argument(path + ": " + why);
  if (p.mode == cmp::CompensationMode::kInverse) {  // the model that runs is the exact inverse
    try {
      (void)cmp::InverseOf(p.params);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ": mode inverse: " + e.what());
    }
  }
  for (double length : p.schedule ? p.set_lengths : std::vector<double>{p.length})
    if (!std::isfinite(length) || length < 0)
      throw std::invalid_argument(path + ": key 'length' = " + FormatDouble(length) +
                                  "; expected a finite value >= 0");
  return p;
}

}  // namespace xmr::io
