#include "xmrsim/sim/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/mpi_world.h"
#include "xmrsim/app/support.h"
#include "xmrsim/app/sweep_checkpoint.h"
#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/scenario_yaml.h"

namespace xmr::app {

// One finished point as a line of a checkpoint (and of what a rank sends to rank 0): the index
// and the nine results as hexadecimal floats (exact), then the status (no comma or newline).
constexpr int kPointResults = 9;
std::string PointLine(size_t i, const sim::SweepPoint& p) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%zu,%a,%a,%a,%a,%a,%a,%a,%a,%a,", i, p.hme_before, p.hme_after,
                p.gain, p.gain_nominal, p.gain_scheduled, p.min_amplitude_ratio, p.min_field_T,
                p.gain_lo, p.gain_hi);
  std::string st = p.status;
  for (auto& ch : st) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == ',' || ch == '\n' || ch == '\r')
      ch = ';';
    else if (u < 0x20 || u == 0x7f)
      ch = '?';  // one printable cell
  }
  return buf + st + "\n";
}

// Parses the lines of `text` into points (values from the axes); a last line without its newline
// (a write cut short by a kill) is dropped. Throws std::invalid_argument naming where:line.
void ParsePointLines(const std::string& text, const std::string& where, size_t first_line,
                     const std::vector<sim::SweepAxis>& axes, size_t total,
                     std::map<size_t, sim::SweepPoint>* points) {
  size_t pos = 0, line = first_line;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // a partial last line
    const std::string l = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line;
    if (l.empty()) continue;
    size_t i = 0;
    double v[kPointResults];
    int used = 0;
    char* end = nullptr;
    const char* q = l.c_str();
    const unsigned long long idx = std::strtoull(q, &end, 10);
    bool ok = end != q && *end == ',';
    q = end + 1;
    for (int k = 0; ok && k < kPointResults; ++k) {
      v[k] = std::strtod(q, &end);
      ok = end != q && *end == ',';
      q = end + 1;
      ++used;
    }
    i = static_cast<size_t>(idx);
    if (!ok || used != kPointResults || !(idx < total))
      throw std::invalid_argument(
          where + ":" + std::to_string(line) + ": '" + io::Echo(l) +
          "'; expected INDEX,HME_BEFORE,HME_AFTER,GAIN,GAIN_NOMINAL,"
          "GAIN_SCHEDULED,MIN_AMPLITUDE_RATIO,MIN_FIELD_T,GAIN_LO,GAIN_HI,STATUS with "
          "an index below " +
          std::to_string(total));
    sim::SweepPoint pt;
    pt.values = sim::SweepPointValues(axes, i);
    pt.hme_before = v[0];
    pt.hme_after = v[1];
    pt.gain = v[2];
    pt.gain_nominal = v[3];
    pt.gain_scheduled = v[4];
    pt.min_amplitude_ratio = v[5];
    pt.min_field_T = v[6];
    pt.gain_lo = v[7];
    pt.gain_hi = v[8];
    pt.status = q;
    bool clean = pt.status == "ok" || pt.status == "not_compensated" ||
                 pt.status == "field_too_weak" || pt.status.rfind("error: ", 0) == 0;
    for (unsigned char ch : pt.status) clean = clean && ch >= 0x20 && ch != 0x7f && ch != ',';
    if (!clean)
      throw std::invalid_argument(where + ":" + std::to_string(line) + ": status '" +
                                  io::Echo(pt.status) +
                                  "'; expected ok, not_compensated, field_too_weak or 'error: "
                                  "...' without commas or control characters");
    (*points)[i] = std::move(pt);
  }
}

// FNV-1a of the sweep's definition: a checkpoint is resumed only by the same sweep.
std::string DefinitionHash(const sim::Scenario& base, const std::vector<sim::SweepAxis>& axes) {
  std::string text = io::ScenarioToYaml(base);
  // What the scenario reads, by content: a trajectory file changed under the same name is
  // another sweep.
  char hex[40];
  for (const sim::MotionSegment* m : {&base.calibration, &base.validation})
    for (double v : m->trajectory_deg) {
      std::snprintf(hex, sizeof hex, " %a", v);
      text += hex;
    }
  for (const auto& a : axes) {
    text += "\n" + a.key + (a.sampled ? " sampled" : " grid");
    char buf[40];
    for (double v : a.values) {
      std::snprintf(buf, sizeof buf, " %a", v);
      text += buf;
    }
  }
  uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  char out[24];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

using namespace xmr::io;

namespace {

// KEY=START:STOP:COUNT -> the axis; the key is checked against the base scenario.
sim::SweepAxis ParseSet(const std::string& set, const sim::Scenario& base, double max_points) {
  const auto eq = set.find('=');
  sim::SweepAxis a;
  a.key = set.substr(0, eq);
  double lo = 0, hi = 0, count = 0;
  char c1 = 0, c2 = 0, extra = 0;
  if (eq == std::string::npos ||
      std::sscanf(set.c_str() + eq + 1, "%lf%c%lf%c%lf%c", &lo, &c1, &hi, &c2, &count, &extra) !=
          5 ||
      c1 != ':' || c2 != ':' || !(count >= 1) || count != std::floor(count) || !std::isfinite(lo) ||
      !std::isfinite(hi))
    throw std::invalid_argument("--set '" + set +
                                "'; expected KEY=START:STOP:COUNT with finite START and STOP "
                                "and a whole COUNT >= 1");
  if (!(count <= max_points))  // before a value is allocated
    throw std::invalid_argument("--set '" + set + "': " + WholeNumber(count) +
                                " values; the limit is " + WholeNumber(max_points) +
                                " points (raise it with --max-points)");
  const int n = static_cast<int>(count);
  for (int i = 0; i < n; ++i) {
    const double v = n == 1 ? lo : lo + (hi - lo) * i / (n - 1);
    // As a person would type it: 2.8, not 2.8000000000000003 from the rounding of the step
    // (12 significant digits keep every grid of up to 10^5 points distinct).
    char text[32];
    std::snprintf(text, sizeof text, "%.12g", v);
    a.values.push_back(std::strtod(text, nullptr));
  }
  sim::Scenario probe = base;
  sim::SetScenarioValue(&probe, a.key, a.values.front());  // unknown keys fail before any work
  return a;
}

std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// What the sweep's points say, for its closing lines: the points by status and, along a single
// grid axis, where the working range ends. Points that ran (ok or not_compensated) are inside;
// field_too_weak is outside; errors are neither.
std::string StatusSummary(const std::vector<sim::SweepAxis>& axes,
                          const std::vector<sim::SweepPoint>& points, bool grid_only) {
  size_t ok = 0, refused = 0, weak = 0, errors = 0;
  const sim::SweepPoint *in_lo = nullptr, *in_hi = nullptr, *out_lo = nullptr, *out_hi = nullptr;
  for (const auto& p : points) {
    const bool inside = p.status == "ok" || p.status == "not_compensated";
    if (p.status == "ok")
      ++ok;
    else if (p.status == "not_compensated")
      ++refused;
    else if (p.status == "field_too_weak")
      ++weak;
    else
      ++errors;
    if (p.values.empty() || !(inside || p.status == "field_too_weak")) continue;
    const sim::SweepPoint*& lo = inside ? in_lo : out_lo;
    const sim::SweepPoint*& hi = inside ? in_hi : out_hi;
    if (lo == nullptr || p.values[0] < lo->values[0]) lo = &p;
    if (hi == nullptr || p.values[0] > hi->values[0]) hi = &p;
  }
  std::string s = "points: " + std::to_string(ok) + " ok, " + std::to_string(refused) +
                  " not_compensated, " + std::to_string(weak) + " field_too_weak, " +
                  std::to_string(errors) + " errors\n";
  if (!grid_only || axes.size() != 1 || (in_lo == nullptr && out_lo == nullptr)) return s;
  auto monitors = [](const sim::SweepPoint& p) {
    return "vector length " + Short(p.min_amplitude_ratio) + ", field " +
           Short(p.min_field_T * 1e3) + " mT";
  };
  s += "working range along " + axes[0].key + ": ";
  if (out_lo == nullptr)
    s += "every point inside";
  else if (in_lo == nullptr)
    s += "every point outside";
  else if (out_lo->values[0] > in_hi->values[0])
    s += "inside up to " + Short(in_hi->values[0]) + " (HME before " + Short(in_hi->hme_before) +
         " deg), flagged from " + Short(out_lo->values[0]) + " (" + monitors(*out_lo) + ")";
  else if (out_hi->values[0] < in_lo->values[0])
    s += "flagged up to " + Short(out_hi->values[0]) + " (" + monitors(*out_hi) +
         "), inside from " + Short(in_lo->values[0]) + " (HME before " + Short(in_lo->hme_before) +
         " deg)";
  else
    s += "flagged at " + std::to_string(weak) + " values that are not all on one side of the " +
         std::to_string(ok + refused) + " inside (sweep.csv lists them)";
  return s + "\n";
}

// The plot's file name part for a key, as tools/plot_sweep.py names it.
std::string PlotKeyName(std::string key) {
  for (auto& ch : key)
    if (ch == '.') ch = '_';
  return key;
}

constexpr const char* kCheckpointPrefix = "sweep_checkpoint_";

std::vector<std::filesystem::path> CheckpointFiles(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(kCheckpointPrefix, 0) == 0 && e.path().extension() == ".csv")
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string CheckpointHeader(const std::string& hash) {
  return "# xmrsim sweep checkpoint: finished points (index, HME before [deg], HME after [deg], "
         "gain [1], gains nominal and scheduled [1], lowest amplitude ratio [1], lowest field "
         "channel reading [T] as hexadecimal floats, status); definition " +
         hash + "\n";
}

// The finished points of an interrupted sweep (all ranks' checkpoints), checked against this
// sweep's definition.
std::map<size_t, sim::SweepPoint> ReadCheckpoints(const std::string& dir, const std::string& hash,
                                                  const std::vector<sim::SweepAxis>& axes,
                                                  size_t total) {
  std::map<size_t, sim::SweepPoint> done;
  for (const auto& f : CheckpointFiles(dir)) {
    // Bounded: a line per point of this sweep, each well under 4 KiB (the status is one line).
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(f, ec);
    const double limit = 4096.0 * (static_cast<double>(total) + 1);
    if (ec || static_cast<double>(bytes) > limit)
      throw std::invalid_argument(
          f.string() + ": " + (ec ? "cannot read its size" : std::to_string(bytes) + " bytes") +
          "; expected a checkpoint of this sweep's " + std::to_string(total) + " points (at most " +
          WholeNumber(limit) + " bytes)");
    std::ifstream in(f, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) throw xmr::IoError(f.string(), "cannot read the checkpoint");
    const std::string header = CheckpointHeader(hash);
    // Empty, or its header cut short: a checkpoint that never held a point (its first write
    // failed), nothing to resume from it.
    if (header.rfind(text, 0) == 0) continue;
    if (text.rfind(header, 0) != 0)
      throw std::invalid_argument(
          f.string() +
          ":1: the checkpoint belongs to another sweep (its definition differs) or to another "
          "version of xmrsim (its columns differ); "
          "expected the same scenario, --set, --sample, --count and --seed as the "
          "interrupted sweep, or --force to start over");
    ParsePointLines(text.substr(header.size()), f.string(), 1, axes, total, &done);
  }
  return done;
}

// Rank-exit codes as main gives them; ranks other than 0 end quietly with them (rank 0 reports).
int QuietExitCode(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::invalid_argument&) {
    return kExitBadInput;
  } catch (...) {
    return kExitRuntimeError;
  }
}

void WriteLotReport(const std::string& path, bool force, const SweepCommand& c, uint64_t seed,
                    const std::vector<sim::SweepAxis>& axes,
                    const std::vector<sim::SweepPoint>& points) {
  const sim::LotSummary l = sim::SummarizeLot(axes, points);
  auto q = [](const sim::Quantiles& x) {
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    return nlohmann::json{{"count", x.count},        {"p05", num(x.p05)}, {"p25", num(x.p25)},
                          {"median", num(x.median)}, {"p75", num(x.p75)}, {"p95", num(x.p95)},
                          {"mean", num(x.mean)}};
  };
  auto scaled = [](sim::Quantiles x, double k) {
    for (double* v : {&x.p05, &x.p25, &x.median, &x.p75, &x.p95, &x.mean}) *v *= k;
    return x;
  };
  const double n = static_cast<double>(std::max<size_t>(l.points, 1));
  nlohmann::json sens = nlohmann::json::array();
  for (size_t a = 0; a < axes.size(); ++a) {
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    sens.push_back({{"key", axes[a].key},
                    {"sampled", axes[a].sampled},
                    {"gain_rank_correlation", num(l.gain_sensitivity[a])},
                    {"hme_before_rank_correlation", num(l.hme_sensitivity[a])}});
  }
  nlohmann::json j = {
      {"format", "xmrsim-lot-report"},
      {"scenario", c.scenario.empty() ? "(built-in default)" : c.scenario},
      {"sets", c.sets},
      {"samples", c.samples},
      {"count", c.count},
      {"seed", seed},
      {"points", l.points},
      {"status",
       {{"ok", l.ok},
        {"not_compensated", l.not_compensated},
        {"field_too_weak", l.field_too_weak},
        {"errors", l.errors},
        {"share_not_compensated", static_cast<double>(l.not_compensated) / n},
        {"share_field_too_weak", static_cast<double>(l.field_too_weak) / n},
        {"share_errors", static_cast<double>(l.errors) / n}}},
      {"hme_before_deg", q(l.hme_before)},
      {"hme_after_deg", q(l.hme_after)},
      {"gain", q(l.gain)},
      {"min_amplitude_ratio", q(l.min_amplitude_ratio)},
      {"min_field_mT", q(scaled(l.min_field_T, 1e3))},
      {"sensitivity", sens},
      {"notes",
       "Quantiles over the points that ran (ok, not_compensated, field_too_weak; not errors), "
       "linear between order statistics; sensitivity: Spearman's rank correlation of the gain "
       "(and of HME before) with each key's values over those points."}};
  WriteAtomically(path, force, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

}  // namespace

int RunSweep(const SweepCommand& c, std::ostream& out) {
  namespace fs = std::filesystem;
  // --set KEY=VALUE (no ':') fixes a key of the base scenario, as on run and simulate; each
  // --set KEY=START:STOP:COUNT is an axis of the grid.
  std::vector<std::string> fixed, ranges;
  for (const auto& set : c.sets)
    (set.find(':') == std::string::npos ? fixed : ranges).push_back(set);
  const sim::Scenario base = ScenarioOf(c.scenario, fixed);
  if (ranges.empty() && c.samples.empty())
    throw std::invalid_argument(
        "sweep: give at least one --set KEY=START:STOP:COUNT or --sample KEY=DIST");
  CheckThreads(c.threads, "sweep");
  std::vector<sim::SweepAxis> axes;
  for (const auto& set : ranges) axes.push_back(ParseSet(set, base, c.max_points));
  // --sample KEY=DIST: a production lot's tolerances, `count` draws crossed with the grid.
  if (!c.samples.empty() && c.count < 1)
    throw std::invalid_argument("--sample needs --count N (the samples per grid point)");
  if (c.samples.empty() && c.count != 0)
    throw std::invalid_argument("--count without --sample; expected --sample KEY=DIST");
  if (!(static_cast<double>(c.count) <= c.max_points))
    throw std::invalid_argument("--count " + std::to_string(c.count) + "; the limit is " +
                                WholeNumber(c.max_points) + " points (raise it with --max-points)");
  const uint64_t seed = c.seed >= 0 ? static_cast<uint64_t>(c.seed) : base.seed;
  for (size_t j = 0; j < c.samples.size(); ++j) {
    const std::string& spec = c.samples[j];
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("--sample '" + Echo(spec) +
                                  "'; expected KEY=DIST, e.g. "
                                  "scale.distance_mm=normal(1.3,0.05)");
    sim::SweepAxis a;
    a.key = spec.substr(0, eq);
    a.sampled = true;
    a.values = sim::SampleDistribution::Parse(spec.substr(eq + 1), "--sample " + a.key)
                   .Draw(static_cast<size_t>(c.count), seed, j);
    sim::Scenario probe = base;
    sim::SetScenarioValue(&probe, a.key, a.values.front());  // unknown keys fail here
    axes.push_back(std::move(a));
  }
  sim::SweepLimits limits;
  limits.max_points = c.max_points;
  limits.max_samples = c.max_samples;
  limits.max_grain_steps = c.max_grain_steps;
  WithContext(c.scenario, [&] { sim::CheckSweepLimits(base, axes, limits); });  // before any folder
  const size_t total = sim::SweepSize(axes);
  const MpiWorld& world = MpiWorld::Get();
  const bool lot = !c.samples.empty();
  const std::string csv = (fs::path(c.output_dir) / "sweep.csv").string();
  const std::string resolved = (fs::path(c.output_dir) / "sweep_scenario.yaml").string();
  const std::string report = (fs::path(c.output_dir) / "report.json").string();
  // A grid (some --set axis) is drawn against its key; a lot without one only as a lot.
  const bool grid = std::any_of(axes.begin(), axes.end(), [](const auto& a) { return !a.sampled; });
  const std::string plot = "hme_vs_" + PlotKeyName(axes.front().key) + "." + c.plot_format;
  const std::string lot_plot = "lot_gain_vs_hme." + c.plot_format;
  const bool scheduled = base.schedule.sets > 0;
  const std::string schedule_plot = "schedule_gain." + c.plot_format;
  const std::string hash = DefinitionHash(base, axes);
  // Rank 0 checks and prepares the folder; every rank learns whether it may go on.
  std::unique_ptr<OutputFolder> folder;
  std::exception_ptr failed;
  if (world.rank() == 0) {
    try {
      folder = std::make_unique<OutputFolder>(c.output_dir);  // removed if made here and failed
      CheckOutputPath(csv, c.force);
      CheckOutputPath(resolved, c.force);
      if (grid) CheckOutputPath((fs::path(c.output_dir) / plot).string(), c.force);
      if (lot) {
        CheckOutputPath(report, c.force);
        CheckOutputPath((fs::path(c.output_dir) / lot_plot).string(), c.force);
      }
      if (scheduled) CheckOutputPath((fs::path(c.output_dir) / schedule_plot).string(), c.force);
      const auto old = CheckpointFiles(c.output_dir);
      if (!old.empty() && !c.resume) {
        if (!c.force)
          throw std::invalid_argument(
              old.front().string() +
              ": the checkpoint of an interrupted sweep; expected --resume to go on with it, "
              "or --force to start over (which deletes it)");
        for (const auto& f : old) fs::remove(f);
      }
    } catch (...) {
      failed = std::current_exception();
    }
  }
  if (!world.Broadcast(failed ? 0 : 1)) {
    if (failed) std::rethrow_exception(failed);
    return kExitBadInput;  // rank 0 reports it
  }
  // Every rank reads the finished points (the folder is shared) and runs its share of the rest.
  std::map<size_t, sim::SweepPoint> done;
  try {
    if (c.resume) done = ReadCheckpoints(c.output_dir, hash, axes, total);
  } catch (...) {
    failed = std::current_exception();
  }
  // The same files on every rank: all fail alike; rank 0 reports.
  if (failed) {
    if (world.rank() == 0) std::rethrow_exception(failed);
    return QuietExitCode(failed);
  }
  std::vector<size_t> mine;
  {
    size_t k = 0;
    for (size_t i = 0; i < total; ++i)
      if (!done.count(i) &&
          k++ % static_cast<size_t>(world.size()) == static_cast<size_t>(world.rank()))
        mine.push_back(i);
  }
  const std::string ckpt =
      (fs::path(c.output_dir) / (kCheckpointPrefix + std::to_string(world.rank()) + ".csv"))
          .string();
  std::string sent;  // this rank's points, as lines
  {
    std::FILE* f = nullptr;
    bool fresh = false, appended = false;  // a point reached the checkpoint
    // A sweep that fails before its first point reached a checkpoint it made leaves none (a
    // full disk left a 0-byte one that neither a rerun nor --resume accepted); the output
    // folder, then empty, goes too (OutputFolder).
    auto drop_fresh = [&] {
      if (f) std::fclose(f);
      f = nullptr;
      if (fresh && !appended) {
        std::error_code ec;
        fs::remove(ckpt, ec);
      }
    };
    try {
      if (!mine.empty()) {
        fresh = !fs::exists(ckpt);
        f = std::fopen(ckpt.c_str(), "ab");
        if (!f) throw xmr::IoError(ckpt, "cannot open the checkpoint for appending");
        if (fresh && (std::fputs(CheckpointHeader(hash).c_str(), f) < 0 || std::fflush(f) != 0))
          throw xmr::IoError(ckpt, "cannot write the checkpoint (disk full?)");
      }
      const auto progress = world.rank() == 0 ? TerminalProgress("sweep", c.progress)
                                              : std::function<void(size_t, size_t)>();
      size_t finished = 0;
      std::string write_error;
      sim::RunSweepPoints(
          base, axes, mine, c.threads,
          [&](size_t i, const sim::SweepPoint& p) {
            const std::string line = PointLine(i, p);
            sent += line;
            // Appended and flushed as each point finishes: a killed sweep loses at
            // most the points in flight.
            if (std::fputs(line.c_str(), f) < 0 || std::fflush(f) != 0)
              write_error = "cannot append to the checkpoint (disk full?)";
            else
              appended = true;
            ++finished;
            if (progress) progress(finished, mine.size());
          },
          limits);
      EndProgress(progress);
      if (f && std::fclose(f) != 0 && write_error.empty())
        write_error = "cannot close the checkpoint";
      f = nullptr;
      if (!write_error.empty()) throw xmr::IoError(ckpt, write_error);
    } catch (...) {
      drop_fresh();
      throw;
    }
  }
  const size_t resumed = done.size();
  const std::vector<std::string> gathered = world.Gather(sent);
  if (world.rank() != 0) return 0;  // rank 0 writes
  for (size_t r = 0; r < gathered.size(); ++r)
    ParsePointLines(gathered[r], "rank " + std::to_string(r), 0, axes, total, &done);
  if (done.size() != total)
    throw std::runtime_error("sweep: " + std::to_string(total - done.size()) + " of " +
                             std::to_string(total) + " points are missing after the gather");
  std::vector<sim::SweepPoint> points;
  points.reserve(total);
  for (auto& kv : done) points.push_back(std::move(kv.second));
  WriteAtomically(csv, c.force, [&](std::ostream& os) {
    // The swept keys as the scenario spells them (their unit in the name), then every column
    // with a unit carries it in brackets (ratios and the status have none).
    for (const auto& a : axes) os << a.key << ",";
    os << "hme_before [deg],hme_after [deg],gain,gain_lo,gain_hi,"
       << (scheduled ? "gain_nominal,gain_scheduled," : "")
       << "min_amplitude_ratio,min_field [mT],status\n";
    for (const auto& r : points) {
      for (double v : r.values) os << FormatDouble(v) << ",";
      os << FormatDouble(r.hme_before) << "," << FormatDouble(r.hme_after) << ","
         << FormatDouble(r.gain) << "," << FormatDouble(r.gain_lo) << "," << FormatDouble(r.gain_hi)
         << ",";
      if (scheduled)
        os << FormatDouble(r.gain_nominal) << "," << FormatDouble(r.gain_scheduled) << ",";
      os << FormatDouble(r.min_amplitude_ratio) << "," << FormatDouble(r.min_field_T * 1e3) << ","
         << r.status << "\n";  // no comma: PointLine replaced it
    }
  });
  WriteAtomically(resolved, c.force, [&](std::ostream& os) {
    os << "# the resolved base scenario of this sweep; swept:";
    for (const auto& set : c.sets) os << " --set " << set;
    for (const auto& spec : c.samples) os << " --sample " << spec;
    if (!c.samples.empty()) os << " --count " << c.count << " --seed " << seed;
    os << "\n" << ScenarioToYaml(base);
  });
  if (lot) WriteLotReport(report, c.force, c, seed, axes, points);
  // Everything is in sweep.csv now: the checkpoints go.
  for (const auto& f : CheckpointFiles(c.output_dir)) {
    std::error_code ec;
    fs::remove(f, ec);
  }
  folder->Keep();
  if (grid) Plot("plot_sweep.py", {csv, resolved}, c.output_dir, {plot}, c.force, c.plot_format);
  if (scheduled)  // the gains of the schedule, the nominal model and each distance's own
    Plot("plot_schedule.py", {csv, resolved}, c.output_dir, {schedule_plot}, c.force,
         c.plot_format);
  if (lot)
    Plot("plot_lot.py", {csv, report, ToolsDir() + "/data"}, c.output_dir, {lot_plot}, c.force,
         c.plot_format);
  out << "swept " << total << " points";
  if (c.resume) out << " (" << resumed << " from the checkpoint)";
  out << " with " << world.size() << " rank(s) x " << c.threads << " thread(s); wrote " << csv
      << (lot ? " and " + report : "") << "\n";
  out << StatusSummary(axes, points, !lot);
  return 0;
}

// The command line: `xmrsim sweep` and its options (main.cc dispatches).
Command AddSweepCommand(CLI::App& app) {
  auto sw = std::make_shared<SweepCommand>();
  auto* w = app.add_subcommand("sweep",
                               "run a scenario over a grid of key values (sweep.csv and a plot)");
  w->add_option("scenario", sw->scenario, "scenario YAML")->required();
  w->add_option("--set", sw->sets,
                "KEY=START:STOP:COUNT, an axis of the grid, e.g. scale.distance_mm=0.2:1.5:14; "
                "or KEY=VALUE, a fixed key (repeatable)");
  w->add_option("--sample", sw->samples,
                "KEY=DIST, a tolerance: normal(mean,sd), lognormal(median,sigma), uniform(lo,hi) "
                "or choice(a,b,...) (repeatable; zipped, crossed with the --set grid)");
  w->add_option("--count", sw->count, "samples per grid point (with --sample)")
      ->check(CLI::Range(1LL, 100000000LL));
  w->add_option("--seed", sw->seed, "seed of the samples (default: the scenario's seed)")
      ->check(CLI::NonNegativeNumber);
  w->add_option("-j,--threads", sw->threads, "worker threads")->capture_default_str();
  w->add_option("-o,--output-dir", sw->output_dir, "folder for sweep.csv and the plot")->required();
  w->add_flag("--resume", sw->resume,
              "go on from the checkpoint of an interrupted sweep in the output folder (the "
              "same command otherwise); finished points are not run again");
  w->add_flag("--force", sw->force, "replace existing output files");
  w->add_option("--plot-format", sw->plot_format, "png, svg or pdf")
      ->check(CLI::IsMember({"png", "svg", "pdf"}))
      ->capture_default_str();
  AddWorkLimits(w, &sw->max_samples, &sw->max_grain_steps);  // per point
  w->add_option("--max-points", sw->max_points, "refuse a grid of more points")
      ->check(Finite(1, 1e9))
      ->capture_default_str();
  return {w, [sw](const GlobalFlags& flags, std::ostream& text) {
            sw->progress = !flags.quiet;
            return RunSweep(*sw, text);
          }};
}

}  // namespace xmr::app
