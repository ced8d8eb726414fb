// The jamode command line.
//
// run_cli parses argv with CLI11, runs the subcommand and maps errors to exit
// codes (documented in `jamode --help` and README.md):
//   0  success
//   1  runtime failure (a computation that could not finish)
//   2  bad usage or bad input (an option out of range, a missing, corrupt or
//      foreign input file, an output path that cannot be written)
// It never calls exit(); main() returns its value.
#pragma once

#include <ostream>

namespace jamode {

class TaskDistributor;

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

/// The same command line with its --protocol ensemble spread over processes
/// by `distributor` (jamode-mpi). On a process that is not the writer only
/// --protocol is known: any other command is left to the writer (it returns
/// 2 here, silently if `err` is discarded), and --protocol computes the tasks
/// the writer sends.
int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
            TaskDistributor* distributor);

}  // namespace jamode
