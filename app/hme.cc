#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"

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

// The command line: `xmrsim hme` and its options (main.cc dispatches).
Command AddHmeCommand(CLI::App& app) {
  auto hme = std::make_shared<HmeCommand>();
  auto* h = app.add_subcommand("hme", "hysteresis impact (HME), mean reversal B and gain of a log");
  h->add_option("log", hme->input, "log CSV")->required();
  h->add_option("--column", hme->column,
                "output column to rate (default: y, and y_comp when present)");
  h->add_option("--grid-step", hme->grid_step,
                "compare on a regular grid of this step in --unit (default: at every sample "
                "position, exact)")
      ->check(Finite(0, 1e12));
  h->add_option("--period-length-mm", hme->format.period_length_mm,
                "length of one period [mm], to report um")
      ->check(Finite(0, 1e6));
  h->add_flag("--json", hme->json, "print JSON");
  AddLogFormatOptions(h, &hme->format);
  return {h, [hme](const GlobalFlags&, std::ostream& text) {
            return RunHme(*hme, hme->json ? std::cout : text);
          }};
}

}  // namespace xmr::app
