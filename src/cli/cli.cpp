#include "jamode/cli/cli.hpp"

#include <CLI/CLI.hpp>

#include <string>

#include "commands.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/version.hpp"

namespace jamode {

namespace {

constexpr const char* kExitCodes =
    "Exit codes: 0 success; 1 runtime failure; 2 bad usage or bad input "
    "(option out of range, missing/corrupt/foreign input file, unwritable output).";

std::string joined_command_line(int argc, const char* const* argv) {
  std::string s;
  for (int k = 0; k < argc; ++k) {
    if (k) s += ' ';
    s += argv[k];
  }
  return s;
}

}  // namespace

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  return run_cli(argc, argv, out, err, nullptr);
}

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
            TaskDistributor* distributor) {
  CLI::App app{"jamode: mechanically stable packings of frictional disks in 2D\n"
               "(bidisperse disks, Lees-Edwards box, Cundall-Strack friction).\n"
               "Units: lengths in small-disk diameters, K = m = b_n = 1.",
               "jamode"};
  app.footer(kExitCodes);
  app.set_version_flag("--version", std::string("jamode ") + version);
  app.require_subcommand(0, 1);

  cli::Context context{joined_command_line(argc, argv), out, err, distributor};
  // A process that is not the writer must not run a command that reads or
  // writes files: it knows only --protocol, and computes.
  if (!distributor || distributor->is_writer()) {
    cli::add_generate_command(app, context);
    cli::add_info_command(app, context);
    cli::add_draw_command(app, context);
    cli::add_relax_command(app, context);
    cli::add_analyze_command(app, context);
    cli::add_compare_command(app, context);
    cli::add_nullspace_command(app, context);
  }
  cli::add_protocol_options(app, context);

  // Commands run inside parse() (CLI11 callbacks); their jamode errors pass
  // through it untouched and are told apart from parse errors here.
  try {
    app.parse(argc, argv);
    return 0;
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion&) {
    out << std::string("jamode ") + version << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    err << "jamode: " << e.what() << "\n"
        << "Run 'jamode --help' for usage.\n";
    return 2;
  } catch (const ConfigError& e) {
    err << "jamode: " << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    err << "jamode: " << e.what() << "\n";
    return 2;
  } catch (const OutputError& e) {
    err << "jamode: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "jamode: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace jamode
