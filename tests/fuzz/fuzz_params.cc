// libFuzzer target: the parameters reader (io::ParseParamsJson) and what the commands do with
// a model it accepts: the firmware headers in all three formats, the exact inverse, and
// compensation of a short signal, whose every output must be finite. Every header is read by
// tests/fuzz/header_check.h, a C front end for the headers' subset of C99: a literal that does
// not fit its type, a non-finite float, a lag outside the core's half period or a name that meets
// the core's aborts, so the fuzzer finds such headers by itself.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/fuzz/header_check.h"
#include "xmrsim/compensator/export_c.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/schedule.h"
#include "xmrsim/io/params_json.h"

namespace cmp = xmr::compensator;

namespace {
void CheckHeader(const std::string& header) {
  const std::string wrong = xmr::testing::CheckGeneratedHeader(header);
  if (wrong.empty()) return;
  std::fprintf(stderr, "export-c wrote a wrong header: %s\n", wrong.c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  xmr::io::StoredParams p;
  try {
    p = xmr::io::ParseParamsJson(text, "fuzz.json");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  if (p.schedule) {  // a scheduled model: its firmware headers and a wandering schedule
    for (const auto f : {cmp::CFormat::kFloat, cmp::CFormat::kQ32, cmp::CFormat::kQ16}) {
      cmp::ExportCOptions o;
      o.format = f;
      try {  // resampling refuses more than kMaxSets sets
        CheckHeader(cmp::ExportCScheduleHeader(p.schedule->Resampled(2), o, 2, 0.0));
      } catch (const std::invalid_argument&) {
      }
    }
    std::vector<double> y(64), s(64), yc(64);
    const double lo = p.schedule->values.front(), hi = p.schedule->values.back();
    for (size_t k = 0; k < y.size(); ++k) {
      y[k] = 170.0 * std::sin(0.2 * static_cast<double>(k));
      s[k] = lo + (hi - lo) * (0.5 + 0.7 * std::sin(0.31 * static_cast<double>(k)));
    }
    if (p.params.period > 0)
      for (double& v : y) v = cmp::WrapPositive(v, p.params.period);
    try {  // a range too wide for doubles gives non-finite values of s, which are refused
      cmp::CompensateScheduledLog(*p.schedule, y, s, yc, {});
    } catch (const std::invalid_argument&) {
      return 0;
    }
    for (double v : yc)
      if (!std::isfinite(v)) std::abort();
    return 0;
  }
  for (const auto f : {cmp::CFormat::kFloat, cmp::CFormat::kQ32, cmp::CFormat::kQ16}) {
    cmp::ExportCOptions o;
    o.format = f;
    o.source = p.source;
    o.unit = p.unit;
    try {
      CheckHeader(cmp::ExportCHeader(p.params, o));
    } catch (const std::invalid_argument&) {
    }
  }
  try {
    const cmp::LaggingDomainParams inv = cmp::InverseOf(p.params);
    cmp::ExportCOptions o;
    o.mode = cmp::CompensationMode::kInverse;
    CheckHeader(cmp::ExportCHeader(inv, o));
  } catch (const std::invalid_argument&) {
  }
  std::vector<double> y(64), yc(64);
  for (size_t k = 0; k < y.size(); ++k) y[k] = 170.0 * std::sin(0.2 * static_cast<double>(k));
  if (p.params.period > 0)
    for (double& v : y) v = cmp::WrapPositive(v, p.params.period);
  try {
    cmp::CompensateLog(p.params, cmp::CompensationMode::kFeedOutput, y, yc, {});
  } catch (const std::invalid_argument&) {
    return 0;
  }
  for (double v : yc)
    if (!std::isfinite(v)) std::abort();  // an accepted model gave a non-finite output
  return 0;
}
