#include "xmrsim/app/cli.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/io/files.h"

namespace xmr::app {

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

CLI::Validator Finite(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        std::ostringstream m;
        m << "'" << io::Echo(text) << "'; expected a finite number from " << lo << " to " << hi;
        if (!ParseFinite(text, &v) || v < lo || v > hi) return m.str();
        return "";
      },
      "NUMBER", "finite");
}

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

void AddLogFormatOptions(CLI::App* app, LogFormat* f, bool with_x) {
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

void AddScenarioSets(CLI::App* app, std::vector<std::string>* sets) {
  app->add_option("--set", *sets,
                  "KEY=VALUE after the scenario file, e.g. scale.distance_mm=1.5 (repeatable)");
}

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

namespace {

// "did you mean": for a first word that is no command, the nearest command; for an option the
// command does not know, the nearest of its options (a typo of up to a third of the name).
// Returns (the message, when it replaces CLI11's; the suggestion to append).
std::pair<std::string, std::string> Suggestion(const CLI::App& app, const CLI::App& in, int argc,
                                               char** argv) {
  auto nearest = [](const std::string& typed, const std::vector<std::string>& known) {
    std::string best;
    size_t best_d = SIZE_MAX;
    for (const auto& k : known) {
      const size_t d = EditDistance(typed, k);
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

// -v: the command's time and peak memory, on every way out of it.
struct VerboseReport {
  bool on;
  std::string name;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  ~VerboseReport() {
    if (!on) return;
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "xmrsim: %s took %.3g s, peak memory %.1f MB\n", name.c_str(), s,
                 static_cast<double>(u.ru_maxrss) / 1024.0);
  }
};

int ErrorLine(const char* what, int status) {
  std::cerr << "xmrsim: error: " << OneLine(what) << "\n";
  return status;
}

}  // namespace

int ReportParseError(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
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

int RunParsedCommand(const Command& command, const GlobalFlags& flags, const std::string& name) {
  io::RemoveTemporaryFilesOnSignals();
  const VerboseReport report{flags.verbose, name};
  try {
    return command.run(flags, flags.quiet ? NullStream() : std::cout);
  } catch (const NotCalibratable& e) {  // a readable log that no model can be fitted to
    return ErrorLine(e.what(), kExitNotCompensable);
  } catch (const std::invalid_argument& e) {  // bad input: a file's content, a key, an option
    return ErrorLine(e.what(), kExitBadInput);
  } catch (const std::bad_alloc&) {
    return ErrorLine(
        "out of memory: the input or scenario asks for more memory than this machine has (see "
        "the limits in README.md)",
        kExitRuntimeError);
  } catch (const std::length_error& e) {
    return ErrorLine(("an input asks for an array too large to hold (" + OneLine(e.what()) +
                      "; see the limits in README.md)")
                         .c_str(),
                     kExitBadInput);
  } catch (const std::exception& e) {  // a file that cannot be read or written, a full disk
    ErrorLine(e.what(), kExitRuntimeError);
    if (MustEndWithoutCleanUp()) {  // HDF5's own clean-up at exit would crash (see there)
      std::cout.flush();
      std::cerr.flush();
      std::_Exit(kExitRuntimeError);
    }
    return kExitRuntimeError;
  }
}

}  // namespace xmr::app
