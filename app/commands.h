#pragma once
// The xmrsim subcommands, free of the command-line parser so that tests call them directly.
// Each throws std::invalid_argument with one clear line (file, line or option, expected value)
// on bad input, before any output file is created.

#include <cstdint>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "xmrsim/compensator/metrics.h"

namespace xmr::app {

// Exit statuses (one `xmrsim: error:` line for 1 and 2): 0 ok; 1 a runtime failure (a file
// that cannot be read or written, a full disk, out of memory, the HDF5 library failing on a
// file); 2 bad input (a command-line option, a scenario key, a log's or parameter file's
// content, a limit); 3 the log is not suitable (suitability) or not compensable (calibrate: the
// identity model was written, see its verdict); 4 a `run` expectation not met.
inline constexpr int kExitRuntimeError = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitNotSuitable = 3;
inline constexpr int kExitNotCompensable = 3;
// 4: `run` ran, but a --expect-gain / --expect-hme-after / --expect-status expectation failed
// (the message names the measured value, its interval and the limit): a regression gate.
inline constexpr int kExitExpectationFailed = 4;

// How a log's columns are read.
struct LogFormat {
  std::string unit = "deg";       // deg | rad | mm | um | m
  double period = -1.0;           // [unit]; < 0 = from the unit (360, 2 pi, 0 = no wrapping)
  std::string x_column = "x";     // reference
  std::string y_column = "y";     // sensor output
  double period_length_mm = 0.0;  // one period's length [mm], to report micrometres; 0 = none
  double max_samples = 1e7;       // refuse a log of more rows (bounded work)
  std::string delimiter = ",";    // of CSV cells (one character; ";" for many Excel exports)
  double Period() const;          // validated; throws on an unknown unit
  char Delimiter() const;         // validated; "tab" or "\t" for a tab
};

struct CalibrateCommand {
  std::string input, output;
  // The command line's sweeps: one, or with `schedule` one per set (FILE or FILE@VALUE).
  std::vector<std::string> inputs;
  std::string schedule;  // the scheduling variable ("" = one model)
  std::string schedule_interpolation = "geometric";
  int domains = 0;      // 0 = auto (compensator/calibration.h, kMaxAutoDomains)
  double length = 0.0;  // [unit]; 0 = detect
  std::string model_input = "output";
  std::string mode = "auto";  // auto | feed_output | inverse
  int filter_window = 0;
  bool refine = false;  // Ceres refinement of phi and w after the paper's calibration
  int max_domains = 0;  // with a holdout: search N = 1..max_domains (0 = --domains)
  std::string holdout;  // held-out log scoring the N/L search (CSV or HDF5 /validation)
  std::string method = "whole_sweep";  // whole_sweep | paper
  std::string model = "plain";         // plain | position (needs a holdout)
  int modulation_order = 2;            // position model: Fourier order of g(u); 0 = auto
  int common_mode_periods = 0;         // whole sweep: span of the common mode [periods]; 0 = auto
  double min_self_check_gain = 0.15;   // below it on the sweep: "not compensable", identity model
  bool json = false;                   // print the written parameters (JSON) instead of text
  bool force = false;
  LogFormat format;
};

struct CompensateCommand {
  std::string input, params, output;  // output: CSV, or HDF5 when it ends in .h5 / .hdf5
  // A scheduled model: at one value (NaN = none), or per sample from a column of the log.
  double schedule_value = std::numeric_limits<double>::quiet_NaN();
  std::string schedule_column;
  bool force = false;            // also replaces the input's own y_comp / e_hat columns
  bool wrap = false;             // y_comp within [0, period) even when y is unwrapped
  bool units_in_header = false;  // "y_comp [deg]" (input columns keep theirs either way)
  LogFormat format;
  int threads = 1;                             // as every command's -j; 0 = every core
  size_t batch_min_samples = size_t{1} << 16;  // the blocked path from here on (same bits)
  std::string initial_state = "auto";          // auto | neutral | up | down
};

struct HmeCommand {
  std::string input;
  std::string column;  // "" = y, and y_comp too when present
  bool json = false;
  double grid_step = 0.0;
  LogFormat format;
};

struct SuitabilityCommand {
  std::string input;
  double settle_length = 0.0;
  double max_relative_spread = 0.25;
  bool json = false;
  LogFormat format;
};

struct ExportCCommand {
  std::string params, output;
  std::string format = "float";  // float | q32 | q16
  // Prefix of the arrays (its upper case prefixes the macros); "" = per format, so that two
  // formats' headers do not collide in one firmware: xmr_ld_params, xmr_ld_params_q32, _q16.
  std::string name;
  int resample = 4;  // a geometric schedule: linear sets per interval
  bool force = false;
};

struct RunCommand {
  std::string scenario;             // "" = the built-in default (amr_default)
  std::vector<std::string> sets;    // KEY=VALUE, applied after the file
  std::string output_dir;           // "" = print only
  std::string plot_format = "png";  // png | svg | pdf
  bool json = false;                // print the report (JSON, as report.json) instead of text
  bool force = false;
  int threads = 1;       // across grain blocks; the same bits for any count
  bool progress = true;  // on a terminal only
  double max_samples = 1e7, max_grain_steps = 1e11;
  // Repeats with other seeds (seed + 1 .. seed + repeats) for the gain's prediction interval;
  // 0 = the bootstrap over the rated passes only.
  int repeats = 0;
  // The gate: NaN / "" = not asked.
  double expect_gain = std::numeric_limits<double>::quiet_NaN();       // the least gain [%]
  double expect_hme_after = std::numeric_limits<double>::quiet_NaN();  // the largest HME [deg]
  std::string expect_status;
};
inline constexpr int kMaxRunRepeats = 100;
// The version of the JSON layouts of `run` (report.json), `hme --json` and `suitability --json`:
// raised when a key changes meaning or goes away (docs/json.md).
inline constexpr int kReportSchemaVersion = 1;

struct SimulateCommand {
  std::string scenario, output;
  std::vector<std::string> sets;  // KEY=VALUE, applied after the file
  bool force = false;
  int threads = 1;
  bool progress = true;
  double max_samples = 1e7, max_grain_steps = 1e11;
};

// `xmrsim keys`: the scenario schema (unit, accepted values, the built-in default), or a
// scenario's resolved values.
struct KeysCommand {
  std::string scenario;           // "" = the defaults
  std::vector<std::string> sets;  // KEY=VALUE, applied after the file
  bool json = false;
};

struct SweepCommand {
  std::string scenario, output_dir;
  std::string plot_format = "png";   // png | svg | pdf
  std::vector<std::string> sets;     // KEY=START:STOP:COUNT, or KEY=VALUE (fixed)
  std::vector<std::string> samples;  // KEY=DIST: normal(m,sd), lognormal(med,s), uniform, choice
  long long count = 0;               // samples per grid point (with --sample)
  long long seed = -1;               // of the samples; < 0: the scenario's seed
  int threads = 1;
  bool resume = false;  // go on from the checkpoint of an interrupted sweep in output_dir
  bool force = false;
  bool progress = true;
  double max_samples = 1e7, max_points = 1e5, max_grain_steps = 1e11;
};

// A stream that drops what it is given (text output under --json or -q).
std::ostream& NullStream();

// True after an HDF5 write failed: HDF5's clean-up at exit would crash, so main reports the
// error and ends with _Exit.
bool MustEndWithoutCleanUp();

// A log in memory: its name (for messages), its columns, and where(k), naming sample k in
// messages ("FILE:LINE" for a file, "x[k]" for an array).
struct LogArrays {
  std::string name;
  std::vector<double> x, y;
  std::function<std::string(size_t)> where;
};
struct CalibrationOutcome {
  std::string params_json;  // what calibrate writes
  bool compensable = true;
  std::string verdict, report, mode;  // report: the text calibrate prints
};
// calibrate's core on arrays (the CLI after reading its files, the Python module): the same bits.
// holdout: the --holdout log (needed with --model position; scores --refine's search).
CalibrationOutcome CalibrateLogs(const CalibrateCommand& c, const LogArrays& sweep,
                                 const LogArrays* holdout);

int RunCalibrate(const CalibrateCommand& c, std::ostream& out);
int RunCompensate(const CompensateCommand& c, std::ostream& out);
int RunHme(const HmeCommand& c, std::ostream& out);
int RunSuitability(const SuitabilityCommand& c, std::ostream& out);
// The test's options from the command's, each checked as the command line checks it (--unit,
// --period, --settle 0..1e12, --max-spread 1e-9..1e6); the Python module calls it too.
compensator::SuitabilityOptions SuitabilityOptionsOf(const SuitabilityCommand& c);
int RunExportC(const ExportCCommand& c, std::ostream& out);
int RunScenario(const RunCommand& c, std::ostream& out);
int RunSimulate(const SimulateCommand& c, std::ostream& out);
int RunSweep(const SweepCommand& c, std::ostream& out);
int RunKeys(const KeysCommand& c, std::ostream& out);

}  // namespace xmr::app
