#pragma once
// Self-describing HDF5 datasets of a simulation: a group per segment (/calibration,
// /validation) with time, position, x, y, y_comp, field (n x 3), magnetization_angle and
// signals (n x 2), each with `units` and `description` attributes; root attributes `scenario`
// (the resolved YAML), `seed` and `version`. Written atomically and without object timestamps,
// so that the same scenario and seed give a bit-identical file.

#include <string>
#include <vector>

#include "sim/pipeline.h"

namespace xmr::io {

void WriteSimulationHdf5(const std::string& path, const sim::Simulation& sim, bool overwrite);

// Reads one segment's reference x and output y (and y_comp when present) [deg].
struct Hdf5Log {
  std::vector<double> x, y, y_comp, time, position;
};
Hdf5Log ReadHdf5Segment(const std::string& path, const std::string& segment);
bool IsHdf5Path(const std::string& path);

}  // namespace xmr::io
