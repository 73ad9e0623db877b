#pragma once
// The checkpoint of a sweep (app/sweep.cc): one line per finished point, resumed with --resume
// only by the same sweep (DefinitionHash). Declared here so that tests can read and write lines.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "xmrsim/sim/sweep.h"

namespace xmr::app {

// One finished point as a line: the index and the results as hexadecimal floats (exact), then
// the status (commas and line breaks replaced: a status is one cell).
std::string PointLine(size_t i, const sim::SweepPoint& p);

// Parses the lines of `text` into points (values from the axes); a last line without its newline
// (a write cut short by a kill) is dropped. A status must be one the sweep writes (ok,
// not_compensated, field_too_weak, or "error: ..." without commas or control characters).
// Throws std::invalid_argument naming where:line.
void ParsePointLines(const std::string& text, const std::string& where, size_t first_line,
                     const std::vector<sim::SweepAxis>& axes, size_t total,
                     std::map<size_t, sim::SweepPoint>* points);

// FNV-1a of the sweep's definition: the resolved scenario, the content of what it reads (the
// validation trajectory's samples) and the axes.
std::string DefinitionHash(const sim::Scenario& base, const std::vector<sim::SweepAxis>& axes);

}  // namespace xmr::app
