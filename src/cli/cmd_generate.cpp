#include <iomanip>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/packing/generate.hpp"

namespace jamode::cli {

namespace {

struct GenerateArgs {
  GenerateOptions options;
  std::string placement = "random";
  std::string out;
  bool overwrite = false;
};

void run_generate(GenerateArgs& a, Context& ctx) {
  a.options.placement = a.placement == "rsa" ? Placement::rsa : Placement::random;
  a.options.validate();
  check_output_path(a.out, a.overwrite);
  PackingRecord record;
  record.packing = generate_packing(a.options);
  record.seed = a.options.seed;
  record.protocol = "generate";
  record.status = "generated";
  record.labels["placement"] = a.placement;

  FileHeader header;
  header.command_line = ctx.command_line;
  header.parameters["N"] = std::to_string(a.options.n_disks);
  header.parameters["phi"] = exact(a.options.phi);
  header.parameters["seed"] = std::to_string(a.options.seed);
  header.parameters["mu"] = exact(a.options.mu);
  header.parameters["gamma"] = exact(a.options.gamma);
  header.parameters["placement"] = a.placement;

  PackingWriter writer(a.out, header, WriteMode::atomic);
  writer.write(record);
  writer.commit();
  ctx.out << "wrote " << a.out << ": N = " << a.options.n_disks << ", phi = " << a.options.phi
          << ", L = " << std::setprecision(10) << record.packing.box.L << ", "
          << record.packing.contacts.size() << " contacts\n";
}

}  // namespace

void add_generate_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<GenerateArgs>();
  auto* cmd = app.add_subcommand(
      "generate", "Generate a bidisperse packing (N/2 disks of diameter 1, N/2 of 1.4).");
  cmd->add_option("--N", a->options.n_disks, "number of disks (even, >= 2)")->required();
  cmd->add_option("--phi", a->options.phi, "packing fraction, in (0, 1)")->required();
  cmd->add_option("--seed", a->options.seed, "random seed (portable generator)")->required();
  cmd->add_option("--mu", a->options.mu, "friction coefficient, >= 0")->capture_default_str();
  cmd->add_option("--gamma", a->options.gamma, "Lees-Edwards shear strain")
      ->capture_default_str();
  cmd->add_option("--placement", a->placement,
                  "random: uniform positions, overlaps allowed; rsa: random sequential "
                  "addition without overlaps (phi <= 0.7)")
      ->check(CLI::IsMember({"random", "rsa"}))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "output HDF5 file")->required();
  cmd->add_flag("--overwrite", a->overwrite, "replace the output file if it exists");
  cmd->callback([a, &ctx] { run_generate(*a, ctx); });
}

}  // namespace jamode::cli
