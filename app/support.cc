#include "xmrsim/app/support.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <thread>

#include "xmrsim/common/errors.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/scenario_yaml.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;

double LogFormat::Period() const {
  double def;
  if (unit == "deg")
    def = 360.0;
  else if (unit == "rad")
    def = 2.0 * std::numbers::pi;
  else if (unit == "mm" || unit == "um" || unit == "m" || unit == "none")
    def = 0.0;
  else
    throw std::invalid_argument("--unit '" + Echo(unit) +
                                "'; expected deg, rad, mm, um, m or none (any linear quantity)");
  if (period == -1.0) return def;  // not given: the unit's
  if (!std::isfinite(period) || period < 0)
    throw std::invalid_argument("--period " + FormatDouble(period) +
                                "; expected a finite period >= 0 (0 = no wrapping), or none for "
                                "the unit's own");
  return period;
}

char LogFormat::Delimiter() const {
  if (delimiter == "\\t" || delimiter == "tab") return '\t';
  if (delimiter.size() != 1 || delimiter == "\"" || delimiter == "\n" || delimiter == "\r")
    throw std::invalid_argument("--delimiter '" + Echo(delimiter) +
                                "'; expected one character such as , ; or tab");
  return delimiter[0];
}

std::vector<double> LogColumn(const CsvTable& t, const std::string& column, const LogFormat& f) {
  std::vector<double> v = t.Numeric(column);
  const double period = f.Period();
  if (period <= 0 || v.size() < 8) return v;
  // The typical step between samples against the period: an encoder log steps by a small share
  // of it. A log in degrees read as radians steps by about 57 times as much; one read with the
  // wrong period alike.
  std::vector<double> steps;
  steps.reserve(v.size() - 1);
  for (size_t k = 1; k < v.size(); ++k)
    steps.push_back(std::abs(std::remainder(v[k] - v[k - 1], period)));
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double median = steps[steps.size() / 2];
  if (median > 0.25 * period)
    throw std::invalid_argument(
        t.path + ": column '" + column + "' steps by " + FormatDouble(median) + " " + f.unit +
        " between samples (median), " + FormatDouble(std::round(1000.0 * median / period) / 10.0) +
        "% of the period " + FormatDouble(period) + " " + f.unit +
        "; expected steps well below a quarter of the period: is the log in another unit than " +
        f.unit + "? (--unit, --period)");
  return v;
}

std::string LineOf(const CsvTable& t, size_t idx) {
  return idx < t.line.size() ? t.path + ":" + std::to_string(t.line[idx]) : t.path;
}

// A log as a table: a CSV file, or one segment of a simulator HDF5 dataset (columns time,
// position, x, y, and y_comp when the dataset was compensated).
CsvTable LoadTable(const std::string& path, const char* segment, const LogFormat& f) {
  if (!(f.max_samples >= 1) || !(f.max_samples <= 1e12))
    throw std::invalid_argument("--max-samples " + FormatDouble(f.max_samples) +
                                "; expected 1 to 1e12");
  if (!IsHdf5Path(path)) {
    const CsvTable t = ReadCsv(path, static_cast<size_t>(f.max_samples), f.Delimiter());
    // A unit in the header ("x [rad]") must be the one the command reads in.
    for (const std::string& col : {f.x_column, f.y_column})
      if (f.unit != "none" && t.HasColumn(col) && !t.Unit(col).empty() && t.Unit(col) != f.unit)
        throw std::invalid_argument(path + ": column '" + col + "' is in " + Echo(t.Unit(col)) +
                                    " (its header) but --unit is " + f.unit +
                                    "; expected the same unit");
    return t;
  }
  const Hdf5Log log = ReadHdf5Segment(path, segment);
  if (static_cast<double>(log.x.size()) > f.max_samples)
    throw std::invalid_argument(
        path + ":/" + segment + ": " + WholeNumber(static_cast<double>(log.x.size())) +
        " samples; the limit is " + WholeNumber(f.max_samples) + " (raise it with --max-samples)");
  const bool compensated = !log.y_comp.empty() && log.y_comp != log.y;  // `simulate` stores y
  CsvTable t;
  t.path = path + ":/" + segment;
  t.header = {"time", "position", "x", "y"};
  if (compensated) t.header.push_back("y_comp");
  const bool channels = !log.field_channel.empty() && !log.distance.empty();
  if (channels) t.header.insert(t.header.end(), {"field_channel", "distance"});
  // Every column with its unit, as the file's `units` attributes give them (the simulator's
  // datasets always carry one), so that a CSV written from it has one header convention.
  for (const std::string& col : t.header) {
    std::string u = log.UnitOf(col);
    if (u.empty())
      u = col == "time" ? "s" : col == "field_channel" ? "T" : col == "distance" ? "m" : "";
    t.units.push_back(u);
  }
  for (const std::string& col : {f.x_column, f.y_column})
    if (f.unit != "none" && t.HasColumn(col) && !t.Unit(col).empty() && t.Unit(col) != f.unit)
      throw std::invalid_argument(t.path + "/" + col + ": in " + Echo(t.Unit(col)) +
                                  " (its units attribute) but --unit is " + f.unit +
                                  "; expected the same unit");
  for (size_t k = 0; k < log.x.size(); ++k) {
    t.rows.push_back({FormatDouble(log.time.empty() ? 0.0 : log.time[k]),
                      FormatDouble(log.position.empty() ? 0.0 : log.position[k]),
                      FormatDouble(log.x[k]), FormatDouble(log.y[k])});
    if (compensated) t.rows.back().push_back(FormatDouble(log.y_comp[k]));
    if (channels)
      t.rows.back().insert(t.rows.back().end(),
                           {FormatDouble(log.field_channel[k]), FormatDouble(log.distance[k])});
    t.line.push_back(k + 1);  // sample number for messages
  }
  if (t.rows.empty()) throw std::invalid_argument(t.path + ": no samples");
  return t;
}

cmp::HmeOptions HmeOptionsFor(const LogFormat& f, double period) {
  cmp::HmeOptions o;
  o.period = period;
  o.period_length_m = f.period_length_mm * 1e-3;
  return o;
}

void PrintHme(std::ostream& out, const char* label, const cmp::HmeResult& r,
              const std::string& unit) {
  out << std::setprecision(6) << label << ": HME = " << r.hme << " " << unit;
  if (r.hme_um > 0) out << " (" << r.hme_um << " um)";
  out << ", mean reversal B = " << r.mean_reversal << " " << unit << " (" << r.up_passes << " up, "
      << r.down_passes << " down passes)\n";
}

json HmeJson(const cmp::HmeResult& r) {
  // Every key always present: the micrometre values are null without a period length.
  const bool um = r.hme_um > 0;
  return json{{"hme", r.hme},
              {"mean_reversal", r.mean_reversal},
              {"hme_position", r.hme_position},
              {"up_passes", r.up_passes},
              {"down_passes", r.down_passes},
              {"compared_points", r.compared_points},
              {"positions_thinned", r.thinned},
              {"hme_um", um ? json(r.hme_um) : json(nullptr)},
              {"mean_reversal_um", um ? json(r.mean_reversal_um) : json(nullptr)}};
}

json GainIntervalJson(const cmp::GainInterval& g) {
  json j{{"lo", g.valid ? json(g.lo) : json(nullptr)},
         {"hi", g.valid ? json(g.hi) : json(nullptr)},
         {"level", g.level},
         {"resamples", g.resamples},
         {"method", "bootstrap over the rated passes (compensator::BootstrapGain)"}};
  j["why"] = g.valid ? json() : json(g.message);
  return j;
}

json HmeReportJson(const std::vector<std::string>& columns,
                   const std::vector<cmp::HmeResult>& results, const std::string& unit,
                   const cmp::GainInterval& gain_interval) {
  json j;
  for (size_t i = 0; i < columns.size(); ++i) j[columns[i]] = HmeJson(results[i]);
  j["gain"] = results.size() == 2 ? json(cmp::Gain(results[0].hme, results[1].hme)) : json(nullptr);
  j["gain_interval"] = results.size() == 2 ? GainIntervalJson(gain_interval) : json(nullptr);
  j["schema_version"] = kReportSchemaVersion;
  j["unit"] = unit;
  return j;
}

std::function<void(size_t, size_t)> TerminalProgress(const std::string& label, bool enabled) {
  if (!enabled || !isatty(STDERR_FILENO)) return {};
  return [label](size_t d, size_t n) {
    const int w = 30, filled = n ? static_cast<int>(w * d / n) : w;
    std::cerr << "\r" << label << " [" << std::string(filled, '#') << std::string(w - filled, '.')
              << "] " << d << "/" << n << std::flush;
  };
}

void EndProgress(const std::function<void(size_t, size_t)>& progress) {
  if (progress) std::cerr << "\n";
}

void CheckThreads(int threads, const char* command) {
  const int most = 4 * std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (threads < 1 || threads > most)
    throw std::invalid_argument(std::string(command) + ": -j " + std::to_string(threads) +
                                "; expected 1 to " + std::to_string(most) +
                                " (4 x the hardware threads)");
}

sim::Scenario ScenarioOf(const std::string& file, const std::vector<std::string>& sets) {
  sim::Scenario s = file.empty() ? sim::DefaultScenario() : LoadScenario(file);
  for (const auto& set : sets) {
    const auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == set.size())
      throw std::invalid_argument("--set '" + Echo(set) +
                                  "'; expected KEY=VALUE, e.g. "
                                  "scale.distance_mm=1.5");
    const std::string key = set.substr(0, eq);
    sim::SetScenarioKey(&s, key, set.substr(eq + 1), "--set " + key);
  }
  if (!sets.empty()) sim::ValidateScenario(s, "--set");
  return s;
}

std::ostream& NullStream() {
  struct NullBuffer : std::streambuf {
    int overflow(int c) override { return c; }
  };
  static NullBuffer buffer;
  static std::ostream stream(&buffer);
  return stream;
}

bool MustEndWithoutCleanUp() { return Hdf5WriteFailed(); }

void WithContext(const std::string& where, const std::function<void()>& work) {
  try {
    work();
  } catch (const IoError&) {
    throw;  // names its file already
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    if (m.rfind(where, 0) == 0) throw;
    throw std::invalid_argument(where + ": " + m);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
}

std::string ToolsDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("XMRSIM_TOOLS_DIR"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& dir : {exe.parent_path().parent_path() / "share/xmrsim/tools",
                                exe.parent_path() / "share/xmrsim/tools"})
      if (fs::is_regular_file(dir / "plot_run.py", ec)) return dir.string();
  }
  return "";
}

void Plot(const std::string& script, const std::vector<std::string>& args,
          const std::string& out_dir, const std::vector<std::string>& outputs, bool force,
          const std::string& format) {
  namespace fs = std::filesystem;
  const std::string dir = ToolsDir();
  if (dir.empty()) {
    std::cerr << "xmrsim: warning: plots not written (no share/xmrsim/tools beside the binary; "
                 "set XMRSIM_TOOLS_DIR)\n";
    return;
  }
  // The script draws into a fresh folder beside the outputs; finished plots are renamed into
  // place, so that a failed or interrupted plot never leaves a partial PNG under its name.
  std::string tmpl = (fs::path(out_dir) / ".plots-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::cerr << "xmrsim: warning: plots not written (cannot create a folder in " << out_dir
              << ")\n";
    return;
  }
  // No shell: the arguments are passed as they are, whatever characters a path holds.
  std::vector<std::string> argv_s = {"/usr/bin/python3", dir + "/" + script};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  argv_s.push_back(tmpl);
  argv_s.push_back(format);
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  int status = 0;
  // A signal while the script runs ends it and removes its scratch folder (io/files.h): the
  // files it may have written there, then the folder.
  const int dir_slot = RegisterTempDir(tmpl);
  std::vector<int> file_slots;
  for (const auto& name : outputs)
    file_slots.push_back(RegisterTempFile((fs::path(tmpl) / name).string()));
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc == 0) SetChildProcess(pid);
  const bool ok =
      rc == 0 && waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  SetChildProcess(0);
  if (!ok) std::cerr << "xmrsim: warning: plots not written (" << script << " failed)\n";
  for (const auto& name : outputs) {
    const fs::path from = fs::path(tmpl) / name, to = fs::path(out_dir) / name;
    std::error_code ec;
    if (!ok || !fs::is_regular_file(from, ec)) continue;
    try {
      CheckOutputPath(to.string(), force);
      fs::rename(from, to, ec);
      if (ec) throw IoError(to.string(), "cannot rename the plot into place: " + ec.message());
    } catch (const std::exception& e) {
      std::cerr << "xmrsim: warning: plot not written: " << e.what() << "\n";
    }
  }
  for (int slot : file_slots) UnregisterTempFile(slot);
  std::error_code ec;
  fs::remove_all(tmpl, ec);
  UnregisterTempDir(dir_slot);
}

}  // namespace xmr::app
