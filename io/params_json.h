#pragma once
// PARAMS.json: a calibrated Lagging-domain model as the commands write and read it.
//   {"format": "xmrsim-lagging-domain", "version": ..., "domains": N, "phi": [...], "w": [...],
//    "length": L, "period": P, "unit": "deg", "model_input": "output", "mode": "feed_output",
//    "calibration": {...summary...}}
// phi, length and period are in `unit`, the unit of the log's x and y columns.

#include <cstddef>
#include <string>

#include "compensator/calibration.h"
#include "compensator/lagging_domain.h"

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
};

std::string ParamsToJson(const StoredParams& p, const compensator::CalibrationSummary* summary);
// Throws std::invalid_argument naming the file and the key that is missing or wrong (JSON
// syntax errors name the line), or whose value the model cannot use (LaggingDomainParams::
// IsValid: finite, ascending lags, bounded weights), and for a unit other than deg, rad, mm, um
// or m.
StoredParams ReadParamsJson(const std::string& path);
// The same from text; `name` stands for the file in messages.
StoredParams ParseParamsJson(const std::string& text, const std::string& name);

}  // namespace xmr::io
