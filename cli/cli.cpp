#include "cli.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <thread>

#include <pthread.h>
#include <unistd.h>

#include "common.h"
#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "furnigraph/version.h"

namespace fg::cli {
namespace {

/// Set by the signal thread before it removes anything: an error the run meets from then on (its
/// temporary file gone) is the signal's doing, and the run waits for the exit instead of printing it.
std::atomic<bool> cancelling{false};

/// SIGINT, SIGTERM and SIGHUP end the run with exit code 130 and leave nothing behind: they are
/// blocked in every thread (threads made later inherit the mask), and one thread waits for them,
/// removes the temporary files and the new folders of the outputs not yet in place
/// (removeUnfinishedOutputs, which waits for a commit in progress and keeps every other thread from
/// making anything afterwards), prints one line and exits. A signal that arrives after the commit
/// finds the outputs complete and says so.
void handleSignalsByCleaningUp() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&set, sig);
  if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) return;
  std::thread([set] {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) return;
    cancelling = true;
    const bool placed = removeUnfinishedOutputs();
    const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "SIGHUP";
    char line[128];
    const int n = std::snprintf(line, sizeof line, "furnigraph-cli: cancelled (%s); %s\n", name,
                                placed ? "its outputs were already in place" : "nothing was written");
    if (n > 0) (void)!::write(2, line, std::size_t(n));
    ::_exit(kCancelled);
  }).detach();
}

}  // namespace

int run(int argc, char** argv) {
  handleSignalsByCleaningUp();
  setImageThreads(1);  // the image steps are too small for a thread pool (docs/PERFORMANCE.md)
  GlobalOptions g;
  CLI::App app{"furnigraph-cli: author and check graph models of furniture from RGB-D point clouds", "furnigraph-cli"};
  app.set_version_flag("--version", std::string("furnigraph-cli ") + FURNIGRAPH_VERSION);
  app.add_flag("--quiet,-q", g.quiet, "print nothing but errors");
  app.add_flag("--progress", g.progress, "show the progress line even when stderr is not a terminal");
  app.require_subcommand(1);
  app.fallthrough();
  auto fail = [](const std::string& msg, int code) {
    while (cancelling) ::pause();  // the signal thread prints the one line and exits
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
    // Whatever was printed must have reached standard output (a full disk, a closed pipe).
    std::cout.flush();
    if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
      throw OutputError("standard output", std::string("cannot write: ") + std::strerror(errno ? errno : EIO));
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
