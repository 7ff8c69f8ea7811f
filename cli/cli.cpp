#include "cli.h"

#include <cstdio>
#include <iostream>

#include "common.h"
#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "furnigraph/version.h"

namespace fg::cli {

int run(int argc, char** argv) {
  setImageThreads(1);  // the image steps are too small for a thread pool (docs/PERFORMANCE.md)
  GlobalOptions g;
  CLI::App app{"furnigraph-cli: author and check graph models of furniture from RGB-D point clouds",
               "furnigraph-cli"};
  app.set_version_flag("--version", std::string("furnigraph-cli ") + FURNIGRAPH_VERSION);
  app.add_flag("--quiet,-q", g.quiet, "print nothing but errors");
  app.add_flag("--progress", g.progress, "show the progress line even when stderr is not a terminal");
  app.require_subcommand(1);
  app.fallthrough();
  auto fail = [](const std::string& msg, int code) {
    std::fprintf(stderr, "furnigraph-cli: %s\n", msg.c_str());
    return code;
  };
  try {
    addInfoCommand(app, g);
    addLevelCommand(app, g);
    addExtractCommand(app, g);
    addModelCommand(app, g);
    addAuthorCommands(app, g);
    addDetectCommands(app, g);
    addSimulateCommand(app, g);
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), kInternal);
  }
  // An unknown command is an error even with --help after it (CLI11 would print the top help).
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.empty() || a[0] == '-') continue;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->check_name(a);
    if (!known) return fail("unknown command '" + a + "' (see --help)", kBadInput);
    break;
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
    return fail(std::string(e.what()) + " (see --help)", kBadInput);
  } catch (const CancelledError&) {
    return fail("cancelled", kCancelled);
  } catch (const InputError& e) {
    return fail(e.what(), kBadInput);
  } catch (const OutputError& e) {
    return fail(e.what(), kOutputFailed);
  } catch (const std::bad_alloc&) {
    return fail("out of memory", kInternal);
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), kInternal);
  }
  return kOk;
}

}  // namespace fg::cli
