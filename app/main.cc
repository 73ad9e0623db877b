// xmrsim command line: a dispatcher. Each subcommand registers its options beside its
// implementation (app/cli.h, kCommands); the ways out (the one error line, exit statuses) are
// app/cli.cc's.
#include <glog/logging.h>

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/git_revision.h"
#include "xmrsim/common/version.h"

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
  GlobalFlags flags;
  // -q and -v mean one thing wherever they stand, before or after the subcommand.
  auto add_global_flags = [&flags](CLI::App* on) {
    on->add_flag("-v,--verbose", flags.verbose,
                 "report the command's time and peak memory on stderr");
    on->add_flag("-q,--quiet", flags.quiet,
                 "no progress bars and no text on stdout (JSON asked for with --json still is)");
  };
  add_global_flags(&app);
  std::vector<Command> commands;
  for (auto add : kCommands) {
    commands.push_back(add(app));
    add_global_flags(commands.back().parser);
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
    return ReportParseError(app, e, argc, argv);
  }
  for (const Command& c : commands)
    if (*c.parser) return RunParsedCommand(c, flags, c.parser->get_name());
  return 0;
}
