#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "app/commands.h"
#include "app/support.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

json SuitabilityJson(const cmp::SuitabilityResult& r, const std::string& unit) {
  return json{{"mean", r.mean},
              {"spread", r.spread},
              {"range", r.range},
              {"relative_spread", r.relative_spread},
              {"settle_length", r.settle_length},
              {"points", r.points},
              {"suitable", r.suitable},
              {"verdict", r.verdict},
              {"unit", unit}};
}

int RunSuitability(const SuitabilityCommand& c, std::ostream& out) {
  cmp::SuitabilityOptions o;
  o.period = c.format.Period();
  o.settle_length = c.settle_length;
  o.max_relative_spread = c.max_relative_spread;
  const CsvTable t = LoadTable(c.input, "calibration", c.format);
  const auto r = cmp::Suitability(t.Numeric(c.format.x_column), t.Numeric(c.format.y_column), o);
  if (!r.valid) throw std::invalid_argument(c.input + ": " + r.message);
  if (c.json) {
    out << SuitabilityJson(r, c.format.unit).dump(2) << "\n";
  } else {
    out << r.verdict << "\n";
  }
  return r.suitable ? 0 : kExitNotSuitable;
}

}  // namespace xmr::app
