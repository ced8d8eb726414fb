// Commands of the jamode command line, one file each (private to src/cli).
#pragma once

#include <CLI/CLI.hpp>

#include <map>
#include <ostream>
#include <string>

#include "jamode/integrate/hybrid_integrator.hpp"
#include "jamode/integrate/integrator.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/protocols/ensemble.hpp"

namespace jamode::cli {

/// What every command needs besides its own options.
struct Context {
  std::string command_line;  ///< argv joined, stored in output files
  std::ostream& out;
  std::ostream& err;
  /// Spreads a --protocol ensemble over processes (jamode-mpi); null: threads
  /// of this process only.
  TaskDistributor* distributor = nullptr;
};

void add_generate_command(CLI::App& app, Context& context);
void add_info_command(CLI::App& app, Context& context);
void add_draw_command(CLI::App& app, Context& context);
void add_relax_command(CLI::App& app, Context& context);
void add_analyze_command(CLI::App& app, Context& context);
void add_compare_command(CLI::App& app, Context& context);
void add_nullspace_command(CLI::App& app, Context& context);
/// The main job: --protocol and its options on the top-level app.
void add_protocol_options(CLI::App& app, Context& context);
/// The run parameters (the keys of a protocol file's header) of `jamode
/// --protocol P` with no other option; empty for an unknown protocol.
std::map<std::string, std::string> default_run_parameters(const std::string& protocol);
/// erk-bdf's switch-rule options (--switch-window ... --return-window) in group `g`.
void add_switch_options(CLI::App& app, HybridOptions& hybrid, const std::string& g);

/// JSON text of a string and of a number (null for non-finite values).
std::string json_string(const std::string& s);
std::string json_number(double v);

/// Solver statistics as record scalars (solver_*, events_*; wall time not included).
void record_solver_stats(PackingRecord& record, const SolverStats& stats);

/// Text of a double that reads back to the same bits.
std::string exact(double v);

}  // namespace jamode::cli
