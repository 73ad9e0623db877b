#include "xmrsim/io/scenario_yaml.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "xmrsim/common/errors.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/io/files.h"

namespace xmr::io {
namespace {

std::string Where(const std::string& src, const YAML::Node& n) {
  return src + ":" + std::to_string(n.Mark().line + 1);
}

// Screens the text before it becomes a tree: one document, no anchors or aliases (an alias bomb
// of ten lines expands to 10^9 nodes under a tree walk), at most kMaxScenarioDepth levels and
// kMaxScenarioNodes nodes. A scenario is a plain map of keys, so none of this loses a feature.
class Screen : public YAML::EventHandler {
 public:
  explicit Screen(const std::string& src) : src_(src) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t a) override { Node(m, a); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { Refuse(m, "an alias (*name)"); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t a,
                const std::string&) override {
    Node(m, a);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a,
                       YAML::EmitterStyle::value) override {
    Open(m, a);
  }
  void OnSequenceEnd() override { --depth_; }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a,
                  YAML::EmitterStyle::value) override {
    Open(m, a);
  }
  void OnMapEnd() override { --depth_; }
  void OnAnchor(const YAML::Mark& m, const std::string&) override {
    Refuse(m, "an anchor (&name)");
  }

 private:
  [[noreturn]] void Refuse(const YAML::Mark& m, const std::string& what) const {
    throw std::invalid_argument(src_ + ":" + std::to_string(m.line + 1) + ": " + what +
                                " is not accepted in a scenario; expected each key written out");
  }
  void Node(const YAML::Mark& m, YAML::anchor_t a) {
    if (a != YAML::NullAnchor) Refuse(m, "an anchor (&name)");
    if (++nodes_ > kMaxScenarioNodes)
      throw std::invalid_argument(src_ + ":" + std::to_string(m.line + 1) + ": more than " +
                                  std::to_string(kMaxScenarioNodes) +
                                  " values; a scenario has one per key (see scenarios/README.md)");
  }
  void Open(const YAML::Mark& m, YAML::anchor_t a) {
    Node(m, a);
    if (++depth_ > kMaxScenarioDepth)
      throw std::invalid_argument(src_ + ":" + std::to_string(m.line + 1) +
                                  ": nested deeper than " + std::to_string(kMaxScenarioDepth) +
                                  " levels; scenario keys have at most 4 (e.g. "
                                  "film.jiles_atherton.ms_kA_per_m)");
  }
  const std::string& src_;
  int depth_ = 0;
  long nodes_ = 0;
};

void ScreenYaml(const std::string& text, const std::string& src) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  Screen screen(src);
  try {
    parser.HandleNextDocument(screen);
    if (parser.HandleNextDocument(screen))
      throw std::invalid_argument(src +
                                  ": more than one YAML document ('---'); expected one scenario");
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(src + ":" + std::to_string(e.mark.line + 1) +
                                ": not valid YAML: " + e.msg);
  }
}

void Walk(sim::Scenario& s, const YAML::Node& node, const std::string& prefix,
          const std::string& src) {
  if (!node.IsMap())
    throw std::invalid_argument(Where(src, node) + ": expected a map of keys" +
                                (prefix.empty() ? "" : " under '" + prefix + "'"));
  std::map<std::string, int> seen;  // key -> its line: a key given twice is refused
  for (const auto& kv : node) {
    if (!kv.first.IsScalar())
      throw std::invalid_argument(Where(src, kv.first) + ": expected a key name" +
                                  (prefix.empty() ? "" : " under '" + prefix + "'"));
    const std::string key = kv.first.Scalar();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (const auto [at, fresh] = seen.emplace(key, kv.first.Mark().line + 1); !fresh)
      throw std::invalid_argument(Where(src, kv.first) + ": key '" + path +
                                  "' given twice (first at line " + std::to_string(at->second) +
                                  "); expected each key once (the later would silently win)");
    const YAML::Node& v = kv.second;
    if (v.IsMap()) {
      // A group of keys ("scale:"); anything else, even an empty map, is an unknown key.
      if (!sim::IsScenarioGroup(path)) sim::SetScenarioKey(&s, path, "", Where(src, kv.first));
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
  if (text.size() > kMaxScenarioBytes)
    throw std::invalid_argument(src + ": " + std::to_string(text.size()) +
                                " bytes; a scenario is a few kB, the limit is " +
                                std::to_string(kMaxScenarioBytes) + " bytes");
  ScreenYaml(text, src);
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
  try {
    Walk(s, root, "", src);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(src + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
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
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError(path, "is a folder; expected a scenario file (YAML)");
  RequireRegularInput(path, "a scenario file (YAML)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open the scenario for reading");
  // Read at most one byte beyond the limit, so that /dev/zero or a wrong 10 GB file is refused
  // after 1 MiB rather than read whole.
  std::string text(kMaxScenarioBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw IoError(path, "read error");
  text.resize(static_cast<size_t>(in.gcount()));
  // A trajectory file is named relative to the scenario that names it.
  return Parse(text, path, std::filesystem::path(path).parent_path());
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
