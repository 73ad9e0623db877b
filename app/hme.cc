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

int RunHme(const HmeCommand& c, std::ostream& out) {
  const double period = c.format.Period();
  const CsvTable t = LoadTable(c.input, "validation", c.format);
  const auto x = LogColumn(t, c.format.x_column, c.format);
  std::vector<std::string> cols;
  if (!c.column.empty())
    cols.push_back(c.column);
  else {
    cols.push_back(c.format.y_column);
    if (t.HasColumn("y_comp")) cols.push_back("y_comp");
  }
  cmp::HmeOptions o = HmeOptionsFor(c.format, period);
  o.grid_step = c.grid_step;
  std::vector<cmp::HmeResult> res;
  std::vector<std::vector<double>> ys;  // parsed once, for HME and the bootstrap
  for (const auto& col : cols) {
    const auto& y = ys.emplace_back(t.Numeric(col));
    const auto r = cmp::ComputeHme(x, y, o);
    if (!r.valid) throw std::invalid_argument(c.input + ": column '" + col + "': " + r.message);
    res.push_back(r);
  }
  cmp::GainInterval interval;
  if (res.size() == 2) interval = cmp::BootstrapGain(x, ys[0], ys[1], o);
  if (c.json) {
    out << HmeReportJson(cols, res, c.format.unit, interval).dump(2) << "\n";
  } else {
    for (size_t i = 0; i < cols.size(); ++i) PrintHme(out, cols[i].c_str(), res[i], c.format.unit);
    if (res.size() == 2) {
      out << "gain = " << 100.0 * cmp::Gain(res[0].hme, res[1].hme) << " %";
      if (interval.valid)
        out << " (" << 100 * interval.level << "% bootstrap over the passes: " << 100 * interval.lo
            << " to " << 100 * interval.hi << " %)";
      out << "\n";
    }
  }
  return 0;
}

}  // namespace xmr::app
