#pragma once
// The command line's shared parts. Each subcommand's file registers its own options beside its
// implementation (AddCalibrateCommand in calibrate.cc, ...); main.cc walks kCommands, parses and
// dispatches. Included only by the files that register options: CLI11's header is slow to
// compile, and the subcommands themselves (app/commands.h) are free of it for tests and Python.

#include <CLI/CLI.hpp>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "xmrsim/app/commands.h"

namespace xmr::app {

// The global flags: one meaning wherever they stand, before or after the subcommand.
struct GlobalFlags {
  bool quiet = false;    // -q: no progress bars and no text on stdout (--json output still is)
  bool verbose = false;  // -v: the command's time and peak memory on stderr
};

// A registered subcommand: its parser, and how it runs once parsed (text: stdout, or a null
// stream under -q; what --json asks for goes to std::cout either way).
struct Command {
  CLI::App* parser = nullptr;
  std::function<int(const GlobalFlags& flags, std::ostream& text)> run;
};

// Each adds its subcommand to `app` with its options and returns it (in its own file).
Command AddCalibrateCommand(CLI::App& app);
Command AddCompensateCommand(CLI::App& app);
Command AddHmeCommand(CLI::App& app);
Command AddSuitabilityCommand(CLI::App& app);
Command AddExportCCommand(CLI::App& app);
Command AddRunCommand(CLI::App& app);
Command AddSimulateCommand(CLI::App& app);
Command AddSweepCommand(CLI::App& app);
Command AddKeysCommand(CLI::App& app);

// Every subcommand, in the order `xmrsim --help` lists them.
inline constexpr Command (*const kCommands[])(CLI::App&) = {
    AddCalibrateCommand,   AddCompensateCommand, AddHmeCommand,
    AddSuitabilityCommand, AddExportCCommand,    AddRunCommand,
    AddSimulateCommand,    AddSweepCommand,      AddKeysCommand};

// Option checks and groups shared by several subcommands.
// A finite number within [lo, hi]; CLI11 puts the option's name before the message.
CLI::Validator Finite(double lo, double hi);
// A model order: "auto" (stored as 0) or a whole number in [lo, hi].
CLI::Validator AutoOrRange(int lo, int hi);
// --unit, --period, --x-column (with_x), --y-column, --delimiter, --max-samples of a log.
void AddLogFormatOptions(CLI::App* app, LogFormat* f, bool with_x = true);
// --set KEY=VALUE, applied after the scenario file (run, simulate, keys).
void AddScenarioSets(CLI::App* app, std::vector<std::string>* sets);
// The bounded-work options of the commands that simulate (README, "Limits").
void AddWorkLimits(CLI::App* app, double* max_samples, double* max_grain_steps);

// The program's ways out.
// A message on one line: control characters escaped, so that the one error line can neither
// break nor drive the terminal.
std::string OneLine(const char* what);
// A parse error as the one `xmrsim: error:` line (with "did you mean" for a typo of a command
// or an option) and the exit status of bad input.
int ReportParseError(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv);
// Runs a parsed command with the global flags (-q: text to a null stream; -v: the time and peak
// memory on stderr on every way out); an exception becomes the one error line and its exit
// status (kExitBadInput, kExitNotCompensable, kExitRuntimeError; commands.h).
int RunParsedCommand(const Command& command, const GlobalFlags& flags, const std::string& name);

}  // namespace xmr::app
