#include <cmath>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <string>

#include "commands.hpp"
#include "jamode/core/error.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/minimize/minimizer.hpp"

namespace jamode::cli {

namespace {

struct RelaxArgs {
  std::string input;
  std::string out;
  BackendOptions backend;
  MinimizerOptions minimizer;
  std::string stop = "strict";
  ModelParams model;
  double atol = ArkodeOptions{}.atol;
  double rtol = ArkodeOptions{}.rtol;
  double dt = 0.0;  ///< 0: each fixed-step backend's own default
  bool compensated_drift = false;
  std::string klu_ordering = "amd";
  std::string newton_matrix = "condensed";
  double mu = 0.0;
  bool mu_given = false;  // otherwise each packing keeps its own
  bool overwrite = false;
};

void record_stats(PackingRecord& r, const MinimizeResult& m) {
  record_solver_stats(r, m.stats);
  const SolverStats& s = m.stats;
  r.scalars["wall_seconds"] = s.wall_seconds;
  r.scalars["t_end"] = m.t_end;
  r.labels["stop_rule"] = to_string(m.rule);
  r.labels["reason"] = m.reason;
}

void run_relax(RelaxArgs& a, Context& ctx) {
  if (a.stop != "strict" && a.stop != "paper")
    throw ConfigError("--stop must be strict or paper (got " + a.stop + ")");
  a.minimizer.rule = a.stop == "paper" ? StopRule::paper : StopRule::strict;
  a.minimizer.validate();
  a.backend.set_tolerances(a.atol, a.rtol);
  a.backend.set_sundials_roots(a.backend.arkode.sundials_roots);
  if (a.dt != 0.0) a.backend.set_time_step(a.dt);
  a.backend.set_compensated_drift(a.compensated_drift);
  a.backend.set_klu_ordering(a.klu_ordering);
  a.backend.set_newton_matrix(a.newton_matrix);
  a.backend.validate();
  if (!(a.model.mass > 0 && std::isfinite(a.model.mass)))
    throw ConfigError("--mass must be > 0 (got " + exact(a.model.mass) + ")");
  if (a.mu_given && !(a.mu >= 0 && std::isfinite(a.mu)))
    throw ConfigError("--mu must be finite and >= 0 (got " + exact(a.mu) + ")");
  // Read and check every input before any output exists.
  std::vector<PackingRecord> inputs = read_packings(a.input);
  check_output_path(a.out, a.overwrite);
  if (a.overwrite) std::filesystem::remove(a.out);

  FileHeader header;
  header.command_line = ctx.command_line;
  header.parameters["input"] = a.input;
  header.parameters["integrator"] = a.backend.name;
  header.parameters["stop"] = a.stop;
  header.parameters["atol"] = exact(a.atol);
  header.parameters["rtol"] = exact(a.rtol);
  header.parameters["klu_ordering"] = a.klu_ordering;
  header.parameters["newton_matrix"] = a.newton_matrix;
  header.parameters["table"] = a.backend.arkode.table;
  header.parameters["force_tol"] = exact(a.minimizer.force_tol);
  if (a.compensated_drift) header.parameters["drift"] = "compensated";
  // Append mode: each packing is flushed when done, so a killed run keeps
  // every finished packing.
  PackingWriter writer(a.out, header, WriteMode::append);
  const IntegratorFactory factory = make_integrator_factory(a.backend);
  const DiskSystemOptions system_options = system_options_for(a.backend);

  for (const PackingRecord& in : inputs) {
    Packing start = in.packing;
    if (a.mu_given) start.mu = a.mu;
    const MinimizeResult m =
        minimize(start, a.model, system_options, factory, a.minimizer);
    PackingRecord out;
    out.id = in.id;
    out.packing = m.packing;
    out.seed = in.seed;
    out.protocol = "relax";
    out.status = to_string(m.status);
    out.labels["integrator"] = a.backend.name;
    out.labels["source_protocol"] = in.protocol;
    out.labels["source_status"] = in.status;
    record_stats(out, m);
    writer.write(out, a.model);
    ctx.out << "packing " << in.id << ": " << out.status << " (" << m.reason << "), U/N "
            << std::setprecision(6) << m.residuals.energy_per_disk << ", rel. force residual "
            << m.residuals.rel_force << ", " << m.stats.steps << " steps, "
            << m.stats.rhs_evals << " RHS, " << m.stats.events.total() << " events, "
            << m.stats.wall_seconds << " s\n";
  }
  writer.commit();
}

}  // namespace

void add_relax_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<RelaxArgs>();
  auto* cmd = app.add_subcommand(
      "relax", "Relax every packing of a file to mechanical stability by following its "
               "overdamped (or, for verlet, damped inertial) dynamics.");
  cmd->add_option("--input", a->input, "jamode HDF5 file of packings")->required();
  cmd->add_option("--out", a->out, "output HDF5 file")->required();
  cmd->add_option("--integrator", a->backend.name, "backend")
      ->check(CLI::IsMember(backend_names()))
      ->capture_default_str();
  cmd->add_option("--atol", a->atol,
                  "absolute tolerance on positions and stretches (angles: 2 atol)")
      ->capture_default_str();
  cmd->add_option("--max-order", a->backend.cvode.max_order, "maximum BDF order (cvode-bdf, erk-bdf)")
      ->capture_default_str();
  cmd->add_flag("--sundials-roots", a->backend.arkode.sundials_roots,
                "locate events with SUNDIALS' root finder instead of jamode's (cross-check)");
  cmd->add_option("--rtol", a->rtol, "relative tolerance (every adaptive backend)")->capture_default_str();
  cmd->add_option("--klu-ordering", a->klu_ordering,
                  "KLU fill-reducing ordering (arkode-dirk, cvode-bdf, erk-bdf)")
      ->check(CLI::IsMember({"amd", "colamd", "natural"}))
      ->capture_default_str();
  cmd->add_option("--newton-matrix", a->newton_matrix,
                  "Newton systems (arkode-dirk, cvode-bdf, erk-bdf): condensed onto the disk "
                  "unknowns, or the full I - gamma J (cross-check)")
      ->check(CLI::IsMember({"condensed", "full"}))
      ->capture_default_str();
  cmd->add_option("--table", a->backend.arkode.table, "ARKODE explicit table (arkode-erk)")
      ->check(CLI::IsMember(arkode_erk_tables()))
      ->capture_default_str();
  cmd->add_option("--implicit-table", a->backend.arkode.implicit_table,
                  "ARKODE implicit table (arkode-dirk)")
      ->check(CLI::IsMember(arkode_dirk_tables()))
      ->capture_default_str();
  add_switch_options(*cmd, a->backend.hybrid, "Options");
  cmd->add_option("--dt", a->dt, "time step of the fixed-step backends (default: verlet 0.05, euler 0.1)");
  cmd->add_option("--mass", a->model.mass,
                  "disk mass m of the inertial model (verlet; the overdamped model is m -> 0)")
      ->capture_default_str();
  cmd->add_flag("--compensated-drift", a->compensated_drift,
                "verlet, euler: Kahan-compensated drift, so that moves below an ulp of a "
                "position are not lost (needed for the strict rule near jamming; the paper's "
                "method is plain)");
  cmd->add_option("--stop", a->stop,
                  "stopping rule: strict (relative force and torque balance) or paper "
                  "(K_max < 1e-20)")
      ->check(CLI::IsMember({"strict", "paper"}))
      ->capture_default_str();
  cmd->add_option("--force-tol", a->minimizer.force_tol,
                  "strict rule: max |F|/<f_n> and max |tau|/<f_n> below this")
      ->capture_default_str();
  auto* mu = cmd->add_option("--mu", a->mu,
                             "friction coefficient for every packing (default: its own)");
  cmd->add_option("--max-steps", a->minimizer.max_steps, "step cap per packing")
      ->capture_default_str();
  cmd->add_option("--max-wall", a->minimizer.max_wall_seconds,
                  "wall-time cap per packing in seconds (0: none)")
      ->capture_default_str();
  cmd->add_flag("--overwrite", a->overwrite, "replace the output file if it exists");
  cmd->callback([a, mu, &ctx] {
    a->mu_given = mu->count() > 0;
    run_relax(*a, ctx);
  });
}

}  // namespace jamode::cli
