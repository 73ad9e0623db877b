// xmrsim command line. The only translation unit that includes CLI11 (its header is slow).
#include <glog/logging.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>

#include "app/commands.h"
#include "app/git_revision.h"
#include "common/errors.h"
#include "common/format.h"
#include "common/version.h"
#include "io/files.h"

namespace {

// A message on one line: control characters (a newline or ESC from a file name, a unit or a CSV
// cell) escaped, so that the one error line can neither break nor drive the terminal.
std::string OneLine(const char* what) {
  std::string out;
  for (const char* p = what; *p; ++p) {
    const unsigned char ch = static_cast<unsigned char>(*p);
    if (ch >= 0x20 && ch != 0x7f) {
      out += *p;
    } else {
      static const char* const hex = "0123456789abcdef";
      out += ch == '\n'   ? std::string("\\n")
             : ch == '\r' ? std::string("\\r")
             : ch == '\t' ? std::string("\\t")
                          : std::string("\\x") + hex[ch >> 4] + hex[ch & 15];
    }
  }
  return out;
}

// A finite number within [lo, hi]; CLI11 puts the option's name before the message.
CLI::Validator Finite(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        std::ostringstream m;
        m << "'" << xmr::io::Echo(text) << "'; expected a finite number from " << lo << " to "
          << hi;
        if (!xmr::ParseFinite(text, &v) || v < lo || v > hi) return m.str();
        return "";
      },
      "NUMBER", "finite");
}

// The bounded-work options of the commands that simulate (README, "Limits").
void AddWorkLimits(CLI::App* app, double* max_samples, double* max_grain_steps) {
  app->add_option("--max-samples", *max_samples,
                  "refuse a motion of more samples (about 1.2 GB per 10^7 samples in memory)")
      ->check(Finite(1, 1e12))
      ->capture_default_str();
  app->add_option("--max-grain-steps", *max_grain_steps,
                  "refuse more grain updates (samples x grains; 10^11 is about 30 min on a core)")
      ->check(Finite(1, 1e18))
      ->capture_default_str();
}

// A model order: "auto" (stored as 0) or a whole number in [lo, hi].
CLI::Validator AutoOrRange(int lo, int hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        if (v == "auto") {
          v = "0";
          return "";
        }
        char* end = nullptr;
        const long n = std::strtol(v.c_str(), &end, 10);
        if (end == v.c_str() || *end != '\0' || n < lo || n > hi)
          return "Value " + v + " not in range " + std::to_string(lo) + " to " +
                 std::to_string(hi) + ", nor auto";
        return "";
      },
      "auto|" + std::to_string(lo) + ".." + std::to_string(hi));
}

void AddFormat(CLI::App* app, xmr::app::LogFormat* f, bool with_x = true) {
  app->add_option("--unit", f->unit,
                  "unit of the x and y columns: deg, rad, mm, um, m, or none (any linear quantity: "
                  "A, V, T, ...; no wrapping)")
      ->capture_default_str();
  app->add_option("--period", f->period,
                  "period of x and y in --unit (0 = no wrapping; default from --unit)")
      ->check(Finite(0, 1e12));
  if (with_x) app->add_option("--x-column", f->x_column, "reference column")->capture_default_str();
  app->add_option("--y-column", f->y_column, "sensor-output column")->capture_default_str();
  app->add_option("--delimiter", f->delimiter, "CSV cell delimiter: one character, or tab")
      ->capture_default_str();
  app->add_option("--max-samples", f->max_samples, "refuse a log of more rows (bounded memory)")
      ->check(Finite(1, 1e12))
      ->capture_default_str();
}

}  // namespace

// "did you mean": for a first word that is no command, the nearest command; for an option the
// command does not know, the nearest of its options (a typo of up to a third of the name).
// Returns (the message, when it replaces CLI11's; the suggestion to append).
std::pair<std::string, std::string> Suggestion(const CLI::App& app, const CLI::App& in, int argc,
                                               char** argv) {
  auto nearest = [](const std::string& typed, const std::vector<std::string>& known) {
    std::string best;
    size_t best_d = SIZE_MAX;
    for (const auto& k : known) {
      const size_t d = xmr::EditDistance(typed, k);
      if (d < best_d) best = k, best_d = d;
    }
    return best_d <= std::max<size_t>(1, typed.size() / 3) ? best : std::string();
  };
  if (in.get_name() == app.get_name()) {  // no command was recognized
    std::vector<std::string> commands;
    for (const auto* c : app.get_subcommands({})) commands.push_back(c->get_name());
    for (int i = 1; i < argc; ++i) {
      const std::string word = argv[i];
      if (word.empty() || word[0] == '-') continue;
      const std::string what = "unknown command '" + OneLine(word.substr(0, 64).c_str()) + "'";
      if (word == "version" || word == "help")
        return {what, " (did you mean 'xmrsim --" + word + "'?)"};
      const std::string best = word.size() <= 64 ? nearest(word, commands) : "";
      if (!best.empty()) return {what, " (did you mean 'xmrsim " + best + "'?)"};
      std::string list;
      for (const auto& c : commands) list += (list.empty() ? "" : ", ") + c;
      return {what, "; expected one of " + list};
    }
    return {"", ""};
  }
  std::vector<std::string> options;
  for (const auto* o : in.get_options())
    for (const auto& n : o->get_lnames()) options.push_back("--" + n);
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (word.rfind("--", 0) != 0) continue;
    word = word.substr(0, word.find('='));
    if (std::find(options.begin(), options.end(), word) != options.end()) continue;
    const std::string best = word.size() <= 64 ? nearest(word, options) : "";
    if (!best.empty()) return {"", " (did you mean '" + best + "'?)"};
  }
  return {"", ""};
}

int main(int argc, char** argv) {
  using namespace xmr::app;
  // Ceres reports through glog even when its own logging is silent; a failed fit is reported once,
  // by the command. The program (not the fitting library) keeps glog on stderr and quiet.
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = 3;
  CLI::App app{
      "xmrsim: virtual magnetoresistive encoder and Lagging-domain hysteresis compensator"};
  app.set_version_flag("--version", std::string("xmrsim ") + xmr::kVersion + " (" +
                                        XMR_GIT_REVISION + ")\nbuilt with " XMR_DEPENDENCIES);
  app.require_subcommand(1);
  bool quiet_all = false, verbose = false;
  app.add_flag("-v,--verbose", verbose, "report the command's time and peak memory on stderr");
  app.add_flag("-q,--quiet", quiet_all,
               "no progress bars and no text on stdout (JSON asked for with --json still is)");

  CalibrateCommand cal;
  auto* c = app.add_subcommand("calibrate",
                               "calibrate the Lagging-domain model on one sweep (CSV: x, y)");
  c->add_option("sweep", cal.inputs,
                "calibration sweep (CSV, or HDF5 /calibration); with --schedule one per set, "
                "FILE or FILE@VALUE")
      ->required();
  c->add_option("--schedule", cal.schedule,
                "a scheduled model over this variable: a column of the sweeps (its median is "
                "each set's value, unless given as FILE@VALUE), e.g. field_channel or distance")
      ->check([](const std::string& v) {
        return v.empty() ? std::string("expected a variable name") : std::string();
      });
  c->add_option("--schedule-interpolation", cal.schedule_interpolation,
                "with --schedule: geometric (the weights' sum geometric, lags and shares "
                "linear) or linear")
      ->check(CLI::IsMember({"geometric", "linear"}))
      ->capture_default_str();
  c->add_option("-o,--output", cal.output, "PARAMS.json to write (optional with --json)");
  c->add_option("-N,--domains", cal.domains,
                "number of domains N, or auto: chosen by the sweep's fit residual, 1 to 16 "
                "(docs/compensator.md)")
      ->transform(AutoOrRange(1, 4096))
      ->default_str("auto");
  c->add_option("-L,--length", cal.length, "saturation length L in --unit (default: detected)")
      ->check(Finite(0, 1e12));
  c->add_option("--input", cal.model_input, "signal fed to the model: output or reference")
      ->check(CLI::IsMember({"output", "reference"}))
      ->capture_default_str();
  c->add_option("--mode", cal.mode, "compensation mode: auto, feed_output or inverse")
      ->check(CLI::IsMember({"auto", "feed_output", "inverse"}))
      ->capture_default_str();
  c->add_option("--filter", cal.filter_window, "Hamming smoothing window [samples], 0 = off")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  c->add_flag("--refine", cal.refine, "refine phi and w with Ceres after the paper's calibration");
  c->add_option("--max-domains", cal.max_domains,
                "with --holdout: search N = 1..max (default: --domains)")
      ->check(CLI::Range(0, 64));
  c->add_option("--holdout", cal.holdout,
                "held-out log (CSV or HDF5): scores the N and L search (--refine), chooses the "
                "model (--model position) and verifies it: a model that makes it worse is "
                "refused (identity, exit 3)");
  c->add_option("--method", cal.method,
                "whole_sweep (the whole sweep fitted, w >= 0) or paper (segment slopes)")
      ->check(CLI::IsMember({"whole_sweep", "paper"}))
      ->capture_default_str();
  c->add_option("--model", cal.model,
                "plain, or position (weights scaled by a Fourier series in the measured angle; "
                "kept only when it beats plain on --holdout)")
      ->check(CLI::IsMember({"plain", "position"}))
      ->capture_default_str();
  c->add_option("--modulation-order", cal.modulation_order,
                "with --model position: harmonics of the period in the weights' Fourier series, "
                "or auto (1 to 8, by the fit residual)")
      ->transform(AutoOrRange(1, 16))
      ->default_str("2");
  c->add_option("--common-mode-period", cal.common_mode_periods,
                "span of the common-mode error in periods (0 = auto: 1; 2 when it cuts the fit "
                "residual by over 10%, as an AMR log's pole-pair error does; the sweep's whole "
                "span when that cuts it by 10% again, as a scale's pitch errors do)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  c->add_option("--min-self-check-gain", cal.min_self_check_gain,
                "below this gain on its own sweep the model is refused: the identity model is "
                "written and the exit status is 3 (negative: never refuse)")
      ->check(Finite(-1e6, 1))
      ->capture_default_str();
  c->add_flag("--force", cal.force, "replace an existing output file");
  c->add_flag("--json", cal.json, "print the parameters written (JSON) instead of the report");
  AddFormat(c, &cal.format);

  CompensateCommand comp;
  auto* p =
      app.add_subcommand("compensate", "compensate a log (CSV with y) with calibrated parameters");
  p->add_option("log", comp.input, "log CSV")->required();
  p->add_option("--params", comp.params, "PARAMS.json from calibrate")->required();
  p->add_option("-o,--output", comp.output,
                "CSV (or HDF5 for .h5) to write: the input columns plus y_comp and e_hat")
      ->required();
  p->add_flag("--force", comp.force,
              "replace an existing output file, and the log's own y_comp and e_hat columns");
  p->add_flag("--units-in-header", comp.units_in_header,
              "write the unit into the new columns' headers, e.g. y_comp [deg]");
  p->add_flag("--wrap", comp.wrap,
              "y_comp within [0, period) even for an unwrapped y (default: as the input)");
  p->add_option("--schedule-value", comp.schedule_value,
                "a scheduled model at this value of its variable (a fixed install)")
      ->check(Finite(-1e300, 1e300));
  p->add_option("--schedule-column", comp.schedule_column,
                "a scheduled model driven per sample by this column of the log, e.g. "
                "field_channel");
  p->add_option("--initial-state", comp.initial_state,
                "the model's state at the log's start: auto (from the first motion, with the "
                "log's x; else neutral), neutral, up or down (arrived moving up / down)")
      ->capture_default_str();
  p->add_option("-j,--threads", comp.threads,
                "threads of the batch path for long logs (default 1, as every command; 0 = every "
                "core; the same result for any)")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  AddFormat(p, &comp.format, false);

  HmeCommand hme;
  auto* h = app.add_subcommand("hme", "hysteresis impact (HME), mean reversal B and gain of a log");
  h->add_option("log", hme.input, "log CSV")->required();
  h->add_option("--column", hme.column,
                "output column to rate (default: y, and y_comp when present)");
  h->add_option("--grid-step", hme.grid_step,
                "compare on a regular grid of this step in --unit (default: at every sample "
                "position, exact)")
      ->check(Finite(0, 1e12));
  h->add_option("--period-length-mm", hme.format.period_length_mm,
                "length of one period [mm], to report um")
      ->check(Finite(0, 1e6));
  h->add_flag("--json", hme.json, "print JSON");
  AddFormat(h, &hme.format);

  SuitabilityCommand suit;
  auto* s = app.add_subcommand("suitability",
                               "the paper's test: is the up-down error difference constant?");
  s->add_option("sweep", suit.input, "straight up-and-down movement CSV")->required();
  s->add_option("--settle", suit.settle_length,
                "travel after the turn to leave out in --unit (default: detected)")
      ->check(Finite(0, 1e12));
  s->add_option("--max-spread", suit.max_relative_spread, "largest std/|mean| still suitable")
      ->check(Finite(1e-9, 1e6))
      ->capture_default_str();
  s->add_flag("--json", suit.json, "print JSON");
  AddFormat(s, &suit.format);

  ExportCCommand ex;
  auto* x =
      app.add_subcommand("export-c", "write calibrated parameters as a C header for firmware");
  x->add_option("params", ex.params, "PARAMS.json from calibrate")->required();
  x->add_option("-o,--output", ex.output, "header to write, e.g. lagging_domain_params.h")
      ->required();
  x->add_option("--format", ex.format, "float, q32 (binary angles, period 2^32) or q16")
      ->check(CLI::IsMember({"float", "q32", "q16"}))
      ->capture_default_str();
  x->add_option("--name", ex.name,
                "C prefix of the arrays, macros in upper case (default: xmr_ld_params for float, "
                "xmr_ld_params_q32 and xmr_ld_params_q16 for the fixed-point formats)");
  x->add_option("--resample", ex.resample,
                "a geometric schedule: linear sets per calibrated interval for the firmware")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  x->add_flag("--force", ex.force, "replace an existing output file");

  RunCommand run;
  auto* r = app.add_subcommand(
      "run",
      "simulate, calibrate, compensate and rate a scenario (default: the built-in amr_default)");
  r->add_option("scenario", run.scenario, "scenario YAML (default: the built-in amr_default)");
  r->add_option("--set", run.sets,
                "KEY=VALUE after the scenario file, e.g. scale.distance_mm=1.5 (repeatable)");
  r->add_option("-o,--output-dir", run.output_dir,
                "folder for dataset.h5, report.json and plots (default: print only)");
  r->add_flag("--force", run.force, "replace existing output files");
  r->add_flag("--json", run.json, "print the report (JSON, as report.json) instead of text");
  r->add_option("--plot-format", run.plot_format, "png, svg or pdf")
      ->check(CLI::IsMember({"png", "svg", "pdf"}))
      ->capture_default_str();
  r->add_option("-j,--threads", run.threads,
                "threads across the film's grains (the same dataset for any count)")
      ->capture_default_str();
  AddWorkLimits(r, &run.max_samples, &run.max_grain_steps);
  r->add_option("--repeats", run.repeats,
                "also run K other seeds (seed+1..seed+K) for the gain's 95% prediction interval "
                "(0: a bootstrap over the rated passes)")
      ->capture_default_str();
  r->add_option("--expect-gain", run.expect_gain,
                "gate: exit 4 when the gain [%] is below this (the message names the interval)");
  r->add_option("--expect-hme-after", run.expect_hme_after,
                "gate: exit 4 when the HME after compensation [deg] is above this");
  r->add_option("--expect-status", run.expect_status,
                "gate: exit 4 unless the status is this (ok, not_compensated, field_too_weak)");

  SimulateCommand simc;
  auto* m = app.add_subcommand("simulate", "simulate a scenario into an HDF5 dataset");
  m->add_option("scenario", simc.scenario, "scenario YAML")->required();
  m->add_option("--set", simc.sets,
                "KEY=VALUE after the scenario file, e.g. scale.distance_mm=1.5 (repeatable)");
  m->add_option("-o,--output", simc.output, "HDF5 file to write")->required();
  m->add_flag("--force", simc.force, "replace an existing output file");
  m->add_option("-j,--threads", simc.threads,
                "threads across the film's grains (the same dataset for any count)")
      ->capture_default_str();
  AddWorkLimits(m, &simc.max_samples, &simc.max_grain_steps);

  SweepCommand sw;
  auto* w = app.add_subcommand("sweep",
                               "run a scenario over a grid of key values (sweep.csv and a plot)");
  w->add_option("scenario", sw.scenario, "scenario YAML")->required();
  w->add_option("--set", sw.sets,
                "KEY=START:STOP:COUNT, an axis of the grid, e.g. scale.distance_mm=0.2:1.5:14; "
                "or KEY=VALUE, a fixed key (repeatable)");
  w->add_option("--sample", sw.samples,
                "KEY=DIST, a tolerance: normal(mean,sd), lognormal(median,sigma), uniform(lo,hi) "
                "or choice(a,b,...) (repeatable; zipped, crossed with the --set grid)");
  w->add_option("--count", sw.count, "samples per grid point (with --sample)")
      ->check(CLI::Range(1LL, 100000000LL));
  w->add_option("--seed", sw.seed, "seed of the samples (default: the scenario's seed)")
      ->check(CLI::NonNegativeNumber);
  w->add_option("-j,--threads", sw.threads, "worker threads")->capture_default_str();
  w->add_option("-o,--output-dir", sw.output_dir, "folder for sweep.csv and the plot")->required();
  w->add_flag("--resume", sw.resume,
              "go on from the checkpoint of an interrupted sweep in the output folder (the "
              "same command otherwise); finished points are not run again");
  w->add_flag("--force", sw.force, "replace existing output files");
  w->add_option("--plot-format", sw.plot_format, "png, svg or pdf")
      ->check(CLI::IsMember({"png", "svg", "pdf"}))
      ->capture_default_str();
  AddWorkLimits(w, &sw.max_samples, &sw.max_grain_steps);  // per point
  w->add_option("--max-points", sw.max_points, "refuse a grid of more points")
      ->check(Finite(1, 1e9))
      ->capture_default_str();

  // -q and -v mean one thing wherever they stand, before or after the subcommand.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->add_flag("-v,--verbose", verbose, "report the command's time and peak memory on stderr");
    sub->add_flag("-q,--quiet", quiet_all,
                  "no progress bars and no text on stdout (JSON asked for with --json still is)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line in the project's form (CLI11 names the option), and the one exit status of bad
    // input (2) instead of CLI11's own codes; a typo of a command or an option gets the nearest
    // known name.
    std::string sub;
    const CLI::App* in = &app;
    for (const auto* cmd : app.get_subcommands()) sub = " " + cmd->get_name(), in = cmd;
    const auto [what, hint] = Suggestion(app, *in, argc, argv);
    std::cerr << "xmrsim: error: " << (what.empty() ? OneLine(e.what()) : what) << hint
              << " (see xmrsim" << sub << " --help)\n";
    return kExitBadInput;
  }
  xmr::io::RemoveTemporaryFilesOnSignals();
  // -q: text output goes nowhere; what --json asked for still goes to stdout.
  std::ostream& text = quiet_all ? NullStream() : std::cout;
  const auto start = std::chrono::steady_clock::now();
  struct Report {  // -v: on every way out of the command
    bool on;
    std::chrono::steady_clock::time_point t0;
    std::string name;
    ~Report() {
      if (!on) return;
      rusage u{};
      getrusage(RUSAGE_SELF, &u);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "xmrsim: %s took %.3g s, peak memory %.1f MB\n", name.c_str(), s,
                   static_cast<double>(u.ru_maxrss) / 1024.0);
    }
  } report{verbose, start,
           app.get_subcommands().empty() ? "" : app.get_subcommands()[0]->get_name()};
  try {
    if (*c) return RunCalibrate(cal, cal.json ? std::cout : text);
    if (*p) return RunCompensate(comp, text);
    if (*h) return RunHme(hme, hme.json ? std::cout : text);
    if (*s) return RunSuitability(suit, suit.json ? std::cout : text);
    if (*x) return RunExportC(ex, text);
    if (*r) {
      run.progress = !quiet_all;
      return RunScenario(run, run.json ? std::cout : text);
    }
    if (*m) {
      simc.progress = !quiet_all;
      return RunSimulate(simc, text);
    }
    if (*w) {
      sw.progress = !quiet_all;
      return RunSweep(sw, text);
    }
  } catch (const xmr::NotCalibratable& e) {  // a readable log that no model can be fitted to
    std::cerr << "xmrsim: error: " << OneLine(e.what()) << "\n";
    return kExitNotCompensable;
  } catch (const std::invalid_argument& e) {  // bad input: a file's content, a key, an option
    std::cerr << "xmrsim: error: " << OneLine(e.what()) << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "xmrsim: error: out of memory: the input or scenario asks for more memory than "
                 "this machine has (see the limits in README.md)\n";
    return kExitRuntimeError;
  } catch (const std::length_error& e) {
    std::cerr << "xmrsim: error: an input asks for an array too large to hold ("
              << OneLine(e.what()) << "; see the limits in README.md)\n";
    return kExitBadInput;
  } catch (const std::exception& e) {  // a file that cannot be read or written, a full disk
    std::cerr << "xmrsim: error: " << OneLine(e.what()) << "\n";
    if (MustEndWithoutCleanUp()) {  // HDF5's own clean-up at exit would crash (see there)
      std::cout.flush();
      std::cerr.flush();
      std::_Exit(kExitRuntimeError);
    }
    return kExitRuntimeError;
  }
  return 0;
}
