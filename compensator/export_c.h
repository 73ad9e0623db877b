#pragma once
// The firmware header generator: a calibrated Lagging-domain model as C99 constants for the
// freestanding core (compensator/lagging_domain_core.h), in float or in fixed point (binary
// angles: q32 lags in 2^-32 of the period with Q31 weights, q16 in 2^-16 with Q15 weights).
// Standard library only, like the rest of the compensator.

#include <string>
#include <vector>

#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/schedule.h"

namespace xmr::compensator {

enum class CFormat { kFloat, kQ32, kQ16 };
// XMR_LD_MAX_DOMAINS of compensator/lagging_domain_core.h.
inline constexpr int kCoreMaxDomains = 16;
CFormat ParseCFormat(const std::string& s);  // "float" | "q32" | "q16"; throws otherwise
const char* ToString(CFormat f);

struct ExportCOptions {
  CFormat format = CFormat::kFloat;
  // C prefix of the arrays; its upper case prefixes the macros. Must be a C identifier.
  std::string name = "xmr_ld_params";
  // Provenance written into the header's comment.
  std::string generator = "xmrsim";  // program and version
  std::string params_file;           // the parameter file's name
  std::string source;                // the calibration log's name
  std::string unit = "deg";          // unit of phi, L and the period
  double length = 0.0;               // L [unit]
  ModelInput model_input = ModelInput::kOutput;
  CompensationMode mode = CompensationMode::kFeedOutput;
};

// Every identifier the firmware core (compensator/lagging_domain_core.h) defines, and every one a
// header named `name` defines: a name whose identifiers meet the core's is refused.
extern const char* const kCoreIdentifiers[39];
std::vector<std::string> GeneratedIdentifiers(const std::string& name);

// The header text. `feed_output_params` is the model the core runs (for the inverse mode, the
// caller passes InverseOf(params)). Every number is checked in its target type after rounding.
// Throws std::invalid_argument when the model does not fit the format: non-finite or
// out-of-range values, lags that round to 0, to equal values or (fixed point) to half the period
// or beyond, Q31 weights that round to 2^31, fixed point without a period or with sum |w| >= 1.9,
// N above the core's XMR_LD_MAX_DOMAINS, a name that is not a C identifier or whose identifiers
// meet the core's. Text (file names, unit) is reduced to printable ASCII without comment
// delimiters.
std::string ExportCHeader(const LaggingDomainParams& feed_output_params, const ExportCOptions& o);

// A scheduled model for the core's xmr_ld_sched_f32 / xmr_ld_sched_q32: K sets and their values,
// NAME_s[K], NAME_phi[K * N], NAME_w[K * N] (q32: NAME_s in 1e-6 of the variable's unit, as
// int32). The core interpolates linearly: a geometric schedule is passed Resampled(), with the
// resampling's weight error for the comment. Each set is checked as ExportCHeader checks a
// model; q16 is refused (the scheduled core runs float or q32), and so are values that do not
// ascend after rounding or leave the int32 range.
std::string ExportCScheduleHeader(const ScheduledParams& linear, const ExportCOptions& o,
                                  int resampled_per_interval = 1, double resample_error = 0.0);

}  // namespace xmr::compensator
