#pragma once
// PARAMS.json: a calibrated Lagging-domain model as the commands write and read it.
//   {"format": "xmrsim-lagging-domain", "version": ..., "domains": N, "phi": [...], "w": [...],
//    "length": L, "period": P, "unit": "deg", "model_input": "output", "mode": "feed_output",
//    "calibration": {...summary...}}
// phi, length and period are in `unit`, the unit of the log's x and y columns.

#include <string>

#include "compensator/calibration.h"
#include "compensator/lagging_domain.h"

namespace xmr::io {

struct StoredParams {
  compensator::LaggingDomainParams params;
  double length = 0.0;
  std::string unit = "deg";
  compensator::ModelInput model_input = compensator::ModelInput::kOutput;
  compensator::CompensationMode mode = compensator::CompensationMode::kFeedOutput;
  std::string source;  // the calibration file
};

std::string ParamsToJson(const StoredParams& p, const compensator::CalibrationSummary* summary);
// Throws std::invalid_argument naming the file and the key that is missing or wrong.
StoredParams ReadParamsJson(const std::string& path);

}  // namespace xmr::io
