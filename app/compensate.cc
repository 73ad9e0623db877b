#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "app/commands.h"
#include "app/support.h"
#include "compensator/angle.h"
#include "compensator/batch/batch.h"
#include "compensator/lagging_domain.h"
#include "io/params_json.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

int RunCompensate(const CompensateCommand& c, std::ostream& out) {
  const StoredParams sp = ReadParamsJson(c.params);
  if (c.format.unit != sp.unit)
    throw std::invalid_argument("--unit " + c.format.unit + " but " + c.params +
                                " was calibrated in " + sp.unit);
  if (c.format.period >= 0 && c.format.period != sp.params.period)
    throw std::invalid_argument("--period differs from the calibrated period in " + c.params);
  CheckOutputPath(c.output, c.force);
  const CsvTable t = LoadTable(c.input, "validation", c.format);
  for (const char* col : {"y_comp", "e_hat"}) {
    if (t.HasColumn(col))
      throw std::invalid_argument(c.input + ": already has a column '" + col +
                                  "'; it would be overwritten");
  }
  const auto y = t.Numeric(c.format.y_column);
  if (c.threads < 0) throw std::invalid_argument("--threads must be >= 0 (0 = every core)");
  if (c.threads > 0) CheckThreads(c.threads, "compensate");
  const int threads = c.threads > 0
                          ? c.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<double> yc(y.size()), eh(y.size());
  cmp::CompensateLogAuto(sp.params, sp.mode, y, yc, threads, c.batch_min_samples);
  // e_hat is the correction applied, y - y_comp (within the period): the same bits whichever
  // path compensated; it differs from the model's sum w_i d_i by rounding only.
  const double period = sp.params.period;
  for (size_t k = 0; k < y.size(); ++k)
    eh[k] = period > 0 ? cmp::WrapSymmetric(y[k] - yc[k], period) : y[k] - yc[k];
  for (size_t k = 0; k < y.size(); ++k)  // never a non-finite value in an output
    if (!std::isfinite(yc[k]) || !std::isfinite(eh[k]))
      throw std::invalid_argument(
          LineOf(t, k) + ": the compensated value is not finite (y = " + FormatDouble(y[k]) +
          ", model " + c.params + "); nothing written");
  WriteAtomically(c.output, c.force, [&](std::ostream& os) {
    for (const auto& h : t.header) os << h << ",";
    os << "y_comp,e_hat\n";
    for (size_t r = 0; r < t.rows.size(); ++r) {
      for (const auto& cell : t.rows[r]) os << cell << ",";
      os << FormatDouble(yc[r]) << "," << FormatDouble(eh[r]) << "\n";
    }
  });
  out << "compensated " << y.size() << " samples (" << cmp::ToString(sp.mode)
      << ", N = " << sp.params.num_domains() << "); wrote " << c.output << "\n";
  return 0;
}

}  // namespace xmr::app
