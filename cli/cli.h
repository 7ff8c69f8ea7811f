// furnigraph-cli: the command-line front end over core (app/furnigraph-cli.cpp calls run()).
#pragma once

namespace fg::cli {

/// Exit codes (docs/ARCHITECTURE.md "Errors").
enum ExitCode : int { kOk = 0, kInternal = 1, kBadInput = 2, kOutputFailed = 3, kCancelled = 130 };

/// Runs furnigraph-cli with the given arguments; returns the process exit code. Never throws.
int run(int argc, char** argv);

}  // namespace fg::cli
