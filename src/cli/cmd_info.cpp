#include <algorithm>
#include <iomanip>
#include <memory>
#include <string>
#include <vector>

#include "checkpoint_file.hpp"
#include "commands.hpp"
#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/protocols/protocol.hpp"

namespace jamode::cli {

namespace {

struct InfoArgs {
  std::vector<std::string> files;
  bool json = false;
};

struct Field {
  std::string name;
  double value;
  bool integer;
};

std::vector<Field> measurement_fields(const PackingRecord& r, const Measurements& m) {
  const Packing& p = r.packing;
  return {
      {"N", static_cast<double>(p.size()), true},
      {"L", p.box.L, false},
      {"gamma", p.box.gamma, false},
      {"mu", p.mu, false},
      {"phi", m.phi, false},
      {"U", m.energy, false},
      {"U_per_N", m.energy_per_disk, false},
      {"U_n", m.energy_normal, false},
      {"U_t", m.energy_tangential, false},
      {"N_prime", static_cast<double>(m.n_nonrattlers), true},
      {"N_c", static_cast<double>(m.n_contacts), true},
      {"N_c_total", static_cast<double>(m.n_contacts_total), true},
      {"z", m.z, false},
      // z of the network compare and certification resolve (analyze's z_resolved).
      {"z_resolved",
       measure(resolved_contacts(p, ModelParams{}, JammingOptions{}.network_resolution,
                                 m.mean_normal_force))
           .z,
       false},
      {"pressure", m.pressure, false},
      {"sigma_xx", m.stress.xx, false},
      {"sigma_xy", m.stress.xy, false},
      {"sigma_yx", m.stress.yx, false},
      {"sigma_yy", m.stress.yy, false},
      {"sigma_hat_xy", m.sigma_hat_xy, false},
      {"n_sliding", static_cast<double>(m.n_sliding), true},
      {"mean_fn", m.mean_normal_force, false},
      {"max_force_residual", m.max_force_residual, false},
      {"max_torque_residual", m.max_torque_residual, false},
      {"rel_force_residual", m.rel_force_residual, false},
      {"rel_torque_residual", m.rel_torque_residual, false},
      {"max_coulomb_excess", m.max_coulomb_excess, false},
      {"K_max", m.max_kinetic, false},
  };
}

void run_info(const InfoArgs& a, std::ostream& out) {
  // Read everything first: a bad file is reported before any output.
  std::vector<std::pair<std::string, std::vector<PackingRecord>>> files;
  // A checkpoint of a packing in progress shows as that packing, status
  // in_progress, with where its run stands.
  for (const auto& f : a.files)
    files.emplace_back(f, is_checkpoint_file(f)
                              ? std::vector<PackingRecord>{record_of(read_checkpoint_file(f))}
                              : read_packings(f));

  if (a.json) {
    out << "[";
    bool first = true;
    for (const auto& [file, records] : files)
      for (const auto& r : records) {
        const Measurements m = measure(r.packing);
        out << (first ? "\n" : ",\n") << "  {\"file\": " << json_string(file)
            << ", \"id\": " << json_string(r.id) << ", \"seed\": " << r.seed
            << ", \"protocol\": " << json_string(r.protocol)
            << ", \"status\": " << json_string(r.status);
        for (const auto& fld : measurement_fields(r, m))
          out << ", " << json_string(fld.name) << ": " << json_number(fld.value);
        for (const auto& [k, v] : r.scalars) out << ", " << json_string(k) << ": " << json_number(v);
        for (const auto& [k, v] : r.labels) out << ", " << json_string(k) << ": " << json_string(v);
        out << "}";
        first = false;
      }
    out << "\n]\n";
    return;
  }
  for (const auto& [file, records] : files) {
    out << file << ": " << records.size() << (records.size() == 1 ? " packing\n" : " packings\n");
    for (const auto& r : records) {
      const Measurements m = measure(r.packing);
      out << "\npacking " << r.id << "  (seed " << r.seed << ", protocol " << r.protocol
          << ", status " << r.status << ")\n";
      const std::vector<Field> fields = measurement_fields(r, m);
      // The name column fits the longest name of the record, so a name never
      // runs into its value ("certification_energy_ratio0.0366" before).
      std::size_t width = 22;
      for (const auto& fld : fields) width = std::max(width, fld.name.size() + 1);
      for (const auto& kv : r.scalars) width = std::max(width, kv.first.size() + 1);
      for (const auto& kv : r.labels) width = std::max(width, kv.first.size() + 1);
      const int w = static_cast<int>(width);
      for (const auto& fld : fields) {
        out << "  " << std::left << std::setw(w) << fld.name << std::right;
        if (fld.integer)
          out << static_cast<long long>(fld.value);
        else
          out << std::setprecision(10) << fld.value;
        out << "\n";
      }
      for (const auto& [k, v] : r.scalars)
        out << "  " << std::left << std::setw(w) << k << std::right << std::setprecision(10) << v
            << "\n";
      for (const auto& [k, v] : r.labels)
        out << "  " << std::left << std::setw(w) << k << std::right << v << "\n";
    }
  }
}

}  // namespace

void add_info_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "Print each packing's measurements.");
  cmd->add_option("files", a->files,
                  "jamode HDF5 files, or checkpoints of packings in progress "
                  "(<out>.checkpoints/<id>.ckpt)")
      ->required();
  cmd->add_flag("--json", a->json, "print JSON for scripts");
  cmd->callback([a, &ctx] { run_info(*a, ctx.out); });
}

}  // namespace jamode::cli
