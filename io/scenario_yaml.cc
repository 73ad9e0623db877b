#include "io/scenario_yaml.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/errors.h"
#include "compensator/angle.h"
#include "io/files.h"

namespace xmr::io {
namespace {

std::string Where(const std::string& src, const YAML::Node& n) {
  return src + ":" + std::to_string(n.Mark().line + 1);
}

void Walk(sim::Scenario& s, const YAML::Node& node, const std::string& prefix,
          const std::string& src) {
  if (!node.IsMap())
    throw std::invalid_argument(Where(src, node) + ": expected a map of keys" +
                                (prefix.empty() ? "" : " under '" + prefix + "'"));
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const YAML::Node& v = kv.second;
    if (v.IsMap()) {
      Walk(s, v, path, src);
      continue;
    }
    const bool known = sim::IsScenarioKey(path);  // an unknown key throws below, with a hint
    if (known && !v.IsScalar())
      throw std::invalid_argument(Where(src, v) + ": key '" + path + "': expected a single value");
    sim::SetScenarioKey(&s, path, known ? v.Scalar() : "", Where(src, known ? v : kv.first));
  }
}

// The validation trajectory of a csv profile: column x_deg, unwrapped.
void LoadTrajectory(sim::Scenario* s) {
  sim::MotionSegment& v = s->validation;
  if (v.profile != sim::MotionProfile::kCsv || v.csv.empty() || !v.trajectory_deg.empty()) return;
  const CsvTable t = ReadCsv(v.csv);
  v.trajectory_deg = compensator::Unwrap(t.Numeric("x_deg"), 360.0);
  if (v.trajectory_deg.size() < 3)
    throw std::invalid_argument(v.csv + ": the trajectory has fewer than 3 samples");
}

}  // namespace

namespace {

// Parses the text; files it names are taken relative to `base` (empty: the working folder).
sim::Scenario Parse(const std::string& text, const std::string& src,
                    const std::filesystem::path& base) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(src + ":" + std::to_string(e.mark.line + 1) +
                                ": not valid YAML: " + e.msg);
  }
  sim::Scenario s = sim::DefaultScenario();
  if (root.IsNull())
    throw std::invalid_argument(
        src + ": empty scenario; expected a map of keys (see scenarios/README.md)");
  Walk(s, root, "", src);
  sim::ValidateScenario(s, src);
  if (!s.validation.csv.empty() && std::filesystem::path(s.validation.csv).is_relative())
    s.validation.csv = (base / s.validation.csv).string();
  LoadTrajectory(&s);
  return s;
}

}  // namespace

sim::Scenario ParseScenario(const std::string& text, const std::string& src) {
  return Parse(text, src, std::filesystem::path());
}

sim::Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path, "cannot open the scenario for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  // A trajectory file is named relative to the scenario that names it.
  return Parse(ss.str(), path, std::filesystem::path(path).parent_path());
}

std::string ScenarioToYaml(const sim::Scenario& s) {
  std::ostringstream o;
  std::string last_group;
  for (const auto& [path, value] : sim::ScenarioKeyValues(s)) {
    const auto dot = path.rfind('.');
    const std::string group = dot == std::string::npos ? "" : path.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
    if (group != last_group) {
      // Open the nested maps that differ from the previous key's.
      size_t common = 0;
      const auto split = [](const std::string& g) {
        std::vector<std::string> parts;
        std::stringstream ss(g);
        std::string p;
        while (std::getline(ss, p, '.')) parts.push_back(p);
        return parts;
      };
      const auto a = split(last_group), b = split(group);
      while (common < a.size() && common < b.size() && a[common] == b[common]) ++common;
      for (size_t i = common; i < b.size(); ++i) o << std::string(2 * i, ' ') << b[i] << ":\n";
      last_group = group;
    }
    const size_t depth = group.empty() ? 0 : std::count(group.begin(), group.end(), '.') + 1;
    o << std::string(2 * depth, ' ') << leaf << ": " << value << "\n";
  }
  return o.str();
}

}  // namespace xmr::io
