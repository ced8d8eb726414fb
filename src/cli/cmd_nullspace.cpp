// jamode nullspace FILE: the force indeterminacy of each packing (SPEC 7,
// analysis/nullspace.hpp): the balance matrix of the non-rattler network, its
// rank and null space, and the distribution of Sigma_hat_xy over forces
// sampled uniformly from the polytope of balanced, Coulomb-admissible forces
// at the packing's own pressure, with the DEM value's place in it.
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "jamode/analysis/nullspace.hpp"
#include "jamode/core/error.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"

namespace jamode::cli {

namespace {

struct NullspaceArgs {
  std::string file;
  std::string id;
  std::string csv_dir;
  bool json = false;
  bool overwrite = false;
  NullspaceOptions options;
};

struct Row {
  const PackingRecord* record;
  NullspaceResult result;
  double wall_seconds;
};

struct Field {
  std::string name;
  double value;
  bool integer;
};

std::vector<Field> result_fields(const PackingRecord& rec, const NullspaceResult& r) {
  return {
      {"N", static_cast<double>(rec.packing.size()), true},
      {"mu", rec.packing.mu, false},
      {"N_prime", static_cast<double>(r.n_nonrattlers), true},
      {"N_c", static_cast<double>(r.n_contacts), true},
      {"rows", static_cast<double>(r.rows), true},
      {"unknowns", static_cast<double>(r.unknowns), true},
      {"rank", static_cast<double>(r.rank), true},
      {"nullity", static_cast<double>(r.nullity), true},
      {"affine_dimension", static_cast<double>(r.affine_dimension), true},
      {"implicit_equalities", static_cast<double>(r.implicit_equalities), true},
      {"dimension", static_cast<double>(r.dimension), true},
      {"sigma_max", r.sigma_max, false},
      {"rank_tolerance", r.rank_tolerance, false},
      {"smallest_kept_sv", r.smallest_kept, false},
      {"largest_dropped_sv", r.largest_dropped, false},
      {"pressure", r.pressure, false},
      {"dem_residual", r.dem_residual, false},
      {"dem_projection_shift", r.dem_projection_shift, false},
      {"dem_min_slack", r.dem_min_slack, false},
      {"n_sliding", static_cast<double>(r.n_sliding), true},
      {"dem_violated", static_cast<double>(r.dem_violated), true},
      {"nudge", r.nudge, false},
      {"infeasibility", r.infeasibility, false},
      {"samples", static_cast<double>(r.n_samples), true},
      {"steps", static_cast<double>(r.steps), true},
      {"split_rhat", r.split_rhat, false},
      {"ess", r.ess, false},
      {"mc_standard_error", r.standard_error, false},
      {"mean_sigma_hat_xy", r.mean, false},
      {"sd_sigma_hat_xy", r.sd, false},
      {"min_sigma_hat_xy", r.min, false},
      {"max_sigma_hat_xy", r.max, false},
      {"dem_sigma_hat_xy", r.dem_sigma_hat_xy, false},
      {"dem_percentile", r.dem_percentile, false},
      {"dem_z", r.dem_z, false},
      {"max_sample_residual", r.max_sample_residual, false},
      {"max_sample_excess", r.max_sample_excess, false},
  };
}

std::string number_text(const Field& f) {
  std::ostringstream s;
  if (f.integer)
    s << static_cast<long long>(f.value);
  else
    s << std::setprecision(6) << f.value;
  return s.str();
}

void print_text(const std::string& file, std::size_t n_records, const std::vector<Row>& rows,
                std::ostream& out) {
  out << file << ": " << n_records << (n_records == 1 ? " packing" : " packings");
  if (rows.size() != n_records) out << " (" << rows.size() << " analysed)";
  out << "\n";
  for (const Row& row : rows) {
    const PackingRecord& rec = *row.record;
    const NullspaceResult& r = row.result;
    out << "\npacking " << rec.id << "  (seed " << rec.seed << ", protocol " << rec.protocol
        << ", status " << rec.status << ")\n";
    out << "  " << std::left << std::setw(22) << "nullspace_status" << std::right << r.status
        << "\n";
    for (const auto& f : result_fields(rec, r))
      out << "  " << std::left << std::setw(22) << f.name << std::right << number_text(f) << "\n";
    out << "  " << std::left << std::setw(22) << "wall_s" << std::right << std::setprecision(3)
        << row.wall_seconds << "\n";
    if (r.status == "empty")
      out << "  note: no forces balance the network at this pressure inside every cone; the "
             "least violation is "
          << std::setprecision(3) << r.infeasibility
          << " <f_n> (the packing's forces are not balanced finely enough, or it is not jammed)\n";
    else if (r.dem_violated > 0)
      out << "  note: F_DEM projected onto the equalities violates " << r.dem_violated
          << " inequalities (smallest slack " << std::setprecision(3) << r.dem_min_slack
          << " <f_n>); the start was nudged " << r.nudge << " of the way to the analytic centre\n";
    if (r.status == "sampled" && !(r.split_rhat < 1.01))
      out << "  warning: split R-hat " << std::setprecision(4) << r.split_rhat
          << " >= 1.01: the chains have not converged; raise --samples or --burn-in\n";
    if (!r.histogram.counts.empty() && r.n_samples > 0) {
      out << "  histogram of sigma_hat_xy, " << r.histogram.counts.size() << " bins over ["
          << std::setprecision(6) << r.histogram.lo << ", " << r.histogram.hi << "]:";
      for (long long c : r.histogram.counts) out << " " << c;
      out << "\n";
    }
  }
}

void print_json(const std::string& file, const std::vector<Row>& rows, std::ostream& out) {
  out << "[";
  bool first = true;
  for (const Row& row : rows) {
    const PackingRecord& rec = *row.record;
    const NullspaceResult& r = row.result;
    out << (first ? "\n" : ",\n") << "  {\"file\": " << json_string(file)
        << ", \"id\": " << json_string(rec.id) << ", \"seed\": " << rec.seed
        << ", \"protocol\": " << json_string(rec.protocol)
        << ", \"status\": " << json_string(rec.status)
        << ", \"nullspace_status\": " << json_string(r.status);
    for (const auto& f : result_fields(rec, r))
      out << ", " << json_string(f.name) << ": " << json_number(f.value);
    out << ", \"wall_s\": " << json_number(row.wall_seconds);
    out << ", \"histogram\": {\"lo\": " << json_number(r.histogram.lo)
        << ", \"hi\": " << json_number(r.histogram.hi) << ", \"counts\": [";
    for (std::size_t b = 0; b < r.histogram.counts.size(); ++b)
      out << (b ? ", " : "") << r.histogram.counts[b];
    out << "]}}";
    first = false;
  }
  out << "\n]\n";
}

void write_csv(const std::string& dir, const std::string& file, const std::vector<Row>& rows,
               std::ostream& out) {
  const std::string results = (std::filesystem::path(dir) / "nullspace.csv").string();
  const std::string samples = (std::filesystem::path(dir) / "nullspace_samples.csv").string();
  write_file_atomically(results, [&](std::ostream& s) {
    s << "file,id,seed,protocol,status,nullspace_status";
    if (!rows.empty())
      for (const auto& f : result_fields(*rows.front().record, rows.front().result))
        s << "," << f.name;
    s << "\n";
    for (const Row& row : rows) {
      s << file << "," << row.record->id << "," << row.record->seed << "," << row.record->protocol
        << "," << row.record->status << "," << row.result.status;
      for (const auto& f : result_fields(*row.record, row.result))
        s << "," << (f.integer ? number_text(f) : exact(f.value));
      s << "\n";
    }
  });
  write_file_atomically(samples, [&](std::ostream& s) {
    s << "id,chain,index,sigma_hat_xy\n";
    for (const Row& row : rows)
      for (std::size_t c = 0; c < row.result.chains.size(); ++c)
        for (std::size_t k = 0; k < row.result.chains[c].size(); ++k)
          s << row.record->id << "," << c << "," << k << "," << exact(row.result.chains[c][k])
            << "\n";
  });
  out << "wrote " << results << " and " << samples << "\n";
}

void run_nullspace(const NullspaceArgs& a, std::ostream& out, std::ostream& err) {
  a.options.validate();
  // Read and check everything before any output.
  const std::vector<PackingRecord> records = read_packings(a.file);
  if (records.empty()) throw InputError("'" + a.file + "' holds no packings");
  std::vector<const PackingRecord*> chosen;
  for (const auto& r : records)
    if (a.id.empty() || r.id == a.id) chosen.push_back(&r);
  if (chosen.empty()) throw ConfigError("--id: no packing '" + a.id + "' in '" + a.file + "'");
  if (!a.csv_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.csv_dir, ec);
    if (!std::filesystem::is_directory(a.csv_dir))
      throw OutputError("--csv: cannot create folder '" + a.csv_dir + "'");
    for (const char* name : {"nullspace.csv", "nullspace_samples.csv"})
      check_output_path((std::filesystem::path(a.csv_dir) / name).string(), a.overwrite);
  }

  std::vector<Row> rows;
  for (const PackingRecord* rec : chosen) {
    const auto t0 = std::chrono::steady_clock::now();
    NullspaceResult r = nullspace_ensemble(rec->packing, a.options);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rows.push_back({rec, std::move(r), wall});
  }

  if (a.json)
    print_json(a.file, rows, out);
  else
    print_text(a.file, records.size(), rows, out);
  if (!a.csv_dir.empty()) write_csv(a.csv_dir, a.file, rows, a.json ? err : out);
}

}  // namespace

void add_nullspace_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<NullspaceArgs>();
  auto* cmd = app.add_subcommand(
      "nullspace",
      "Force indeterminacy: rank and null space of the force and torque balance matrix of "
      "each packing's non-rattler contact network, and Sigma_hat_xy over forces sampled "
      "uniformly (hit-and-run) from the polytope A F = 0, P = P_DEM, f_n >= 0, "
      "|f_t| <= mu f_n, with the DEM value's percentile.");
  cmd->add_option("file", a->file, "jamode HDF5 file")->required();
  cmd->add_option("--id", a->id, "analyse only this packing (default: all)");
  cmd->add_option("--samples", a->options.samples, "recorded samples per packing, all chains")
      ->capture_default_str();
  cmd->add_option("--chains", a->options.chains, "independent hit-and-run chains")
      ->capture_default_str();
  cmd->add_option("--burn-in", a->options.burn_in_sweeps,
                  "sweeps (of `dimension` steps) discarded per chain")
      ->capture_default_str();
  cmd->add_option("--thin", a->options.thin_sweeps, "sweeps between recorded samples")
      ->capture_default_str();
  cmd->add_option("--seed", a->options.seed, "seed of the sampler")->capture_default_str();
  cmd->add_option("--histogram-bins", a->options.histogram_bins, "bins of the printed histogram")
      ->capture_default_str();
  cmd->add_option("--csv", a->csv_dir,
                  "write DIR/nullspace.csv (one row per packing) and "
                  "DIR/nullspace_samples.csv (every sample's sigma_hat_xy)");
  cmd->add_flag("--overwrite", a->overwrite, "replace existing CSV files");
  cmd->add_flag("--json", a->json, "print JSON for scripts");
  cmd->callback([a, &ctx] { run_nullspace(*a, ctx.out, ctx.err); });
}

}  // namespace jamode::cli
