#pragma once
// What the subcommands share: logs as tables (CSV or a simulator HDF5 segment), HME printing,
// and the plot scripts. Internal to the command line.

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "xmrsim/app/commands.h"
#include "xmrsim/compensator/held_out.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/compensator/schedule.h"
#include "xmrsim/io/files.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::app {

using io::CsvTable;

// "file:line" of row `idx` of a table, or the file alone.
// A numeric column of a log in the unit of `f`, refused naming the file when its median step
// between samples exceeds a quarter of the period (a log in another unit than --unit).
std::vector<double> LogColumn(const io::CsvTable& t, const std::string& column, const LogFormat& f);
std::string LineOf(const CsvTable& t, size_t idx);
// A log as a table: a CSV file, or one segment of a simulator HDF5 dataset (columns time,
// position, x, y, and y_comp when the dataset was compensated).
CsvTable LoadTable(const std::string& path, const char* segment, const LogFormat& f);
compensator::HmeOptions HmeOptionsFor(const LogFormat& f, double period);
void PrintHme(std::ostream& out, const char* label, const compensator::HmeResult& r,
              const std::string& unit);
nlohmann::json HmeJson(const compensator::HmeResult& r);
// A gain interval: {"lo", "hi", "level", "resamples", "method"}, or null lo/hi with "why".
nlohmann::json GainIntervalJson(const compensator::GainInterval& g);
// `hme --json`: one object per column rated, "gain" (the second column's against the first, or
// null) and "unit". The Python module's hme() returns the same.
nlohmann::json HmeReportJson(const std::vector<std::string>& columns,
                             const std::vector<compensator::HmeResult>& results,
                             const std::string& unit,
                             const compensator::GainInterval& gain_interval = {});

// A progress bar on stderr, "label [####......] done/total", when `enabled` and stderr is a
// terminal; otherwise an empty function (nothing printed, e.g. in logs and pipes).
std::function<void(size_t, size_t)> TerminalProgress(const std::string& label, bool enabled);
// Ends the bar's line when one was drawn.
void EndProgress(const std::function<void(size_t, size_t)>& progress);
// Refuses a thread count outside [1, hardware threads x 4] (a typo such as -j 30000).
void CheckThreads(int threads, const char* command);

// The folder of the plot scripts, found relative to the running binary: <bin>/../share/xmrsim/
// tools when installed, <build>/share/xmrsim/tools in the build tree; XMRSIM_TOOLS_DIR overrides.
std::string ToolsDir();

// The scenario of a run or simulate command: the file (or the built-in default) and then each
// --set KEY=VALUE (the value as it would be written in the file); throws naming the option.
sim::Scenario ScenarioOf(const std::string& file, const std::vector<std::string>& sets);
// Runs `work`; a library error from inside the simulation (an ellipse fit, CVODE) is rethrown
// with `where` (the scenario file) in front, so that every message names its input.
void WithContext(const std::string& where, const std::function<void()>& work);
// Runs a plot script with Debian's python3 (no shell), its last arguments a temporary folder in
// out_dir and the format (png, svg, pdf); then moves each of `outputs` (checked with
// CheckOutputPath(force)) into out_dir. A missing matplotlib is a warning, not an error.
void Plot(const std::string& script, const std::vector<std::string>& args,
          const std::string& out_dir, const std::vector<std::string>& outputs, bool force,
          const std::string& format);

// compensate's core on arrays (the CLI and the Python module): y_comp and e_hat = y - y_comp
// within the period, through the batch path from batch_min_samples on; an unwrapped y gives an
// unwrapped y_comp unless `wrap`. Returns the first sample whose result is not finite, or
// y.size().
// yc and eh hold y.size() values each (written in place: no copy of a long log).
size_t CompensateArrays(const compensator::LaggingDomainParams& params,
                        compensator::CompensationMode mode, std::span<const double> y, int threads,
                        size_t batch_min_samples, bool wrap, std::span<double> yc,
                        std::span<double> eh,
                        compensator::InitialState start = compensator::InitialState::kNeutral);

// `--initial-state` (CLI) and initial_state= (Python): "neutral", "up", "down", or "auto", which
// infers the state from the log's first motion when it has a reference x (may be empty)
// (compensator/held_out.h, InferInitialState). Throws std::invalid_argument naming the values.
compensator::InitialStateChoice ResolveInitialState(const std::string& choice,
                                                    const compensator::LaggingDomainParams& params,
                                                    compensator::CompensationMode mode,
                                                    std::span<const double> x,
                                                    std::span<const double> y);

// The same for a scheduled model: s holds one scheduling value per sample, or one for the log.
size_t CompensateScheduledArrays(const compensator::ScheduledParams& params,
                                 std::span<const double> y, std::span<const double> s, bool wrap,
                                 std::span<double> yc, std::span<double> eh);

// run's report.json of a simulation and its report; suitability's --json object.
nlohmann::json ReportJson(const sim::Simulation& sim, const sim::RunReport& r);
nlohmann::json SuitabilityJson(const compensator::SuitabilityResult& r, const std::string& unit);
// The model-family limit on a sweep (suitability): the plain model with N chosen by the data,
// fitted on the sweep and rated on its settled part (the self-check, never refusing).
nlohmann::json FamilyLimitOnSweepJson(std::span<const double> x, std::span<const double> y,
                                      double period);

}  // namespace xmr::app
