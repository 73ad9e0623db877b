#pragma once
// PARAMS.json: a calibrated Lagging-domain model as the commands write and read it.
//   {"format": "xmrsim-lagging-domain", "version": ..., "domains": N, "phi": [...], "w": [...],
//    "length": L, "period": P, "unit": "deg", "model_input": "output", "mode": "feed_output",
//    "calibration": {...summary...}}
// phi, length and period are in `unit`, the unit of the log's x and y columns.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "xmrsim/compensator/calibration.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/schedule.h"

namespace xmr::io {

// Limits of a parameters file: its size and the entries of phi, w and modulation.
inline constexpr size_t kMaxParamsBytes = 16 << 20;
inline constexpr size_t kMaxParamsEntries = 1 << 16;

struct StoredParams {
  compensator::LaggingDomainParams params;
  double length = 0.0;
  std::string unit = "deg";
  compensator::ModelInput model_input = compensator::ModelInput::kOutput;
  compensator::CompensationMode mode = compensator::CompensationMode::kFeedOutput;
  std::string source;  // the calibration file
  // A scheduled model (format "xmrsim-lagging-domain-schedule", compensator/schedule.h): its
  // sets, their saturation lengths and sources; `params` is then its first set. Commands that
  // run one fixed model refuse a schedule (RequireFixed).
  std::optional<compensator::ScheduledParams> schedule;
  std::vector<double> set_lengths;
  std::vector<std::string> set_sources;
};

// Throws std::invalid_argument naming `path` and `command` when p is a scheduled model.
void RequireFixed(const StoredParams& p, const std::string& path, const std::string& command);

std::string ParamsToJson(const StoredParams& p, const compensator::CalibrationSummary* summary);
// A scheduled model: {"format": "xmrsim-lagging-domain-schedule", "unit", "period", "domains",
// "model_input", "mode", "schedule": {"variable", "variable_unit", "interpolation",
// "sets": [{"value", "phi", "w", "length", "source", "calibration"}, ...]}}. `summaries` (one
// per set, or empty) add each set's calibration summary.
std::string ScheduleToJson(const StoredParams& p,
                           const std::vector<compensator::CalibrationSummary>& summaries);
// Throws std::invalid_argument naming the file and the key that is missing or wrong (JSON
// syntax errors name the line), or whose value the model cannot use (LaggingDomainParams::
// IsValid: finite, ascending lags, bounded weights), and for a unit other than deg, rad, mm, um,
// m or none.
StoredParams ReadParamsJson(const std::string& path);
// The same from text; `name` stands for the file in messages.
StoredParams ParseParamsJson(const std::string& text, const std::string& name);

}  // namespace xmr::io
