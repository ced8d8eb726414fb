#include "jamode/cli/cli.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/version.hpp"
#include "jamode/draw/svg.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/packing/generate.hpp"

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

struct GenerateArgs {
  GenerateOptions options;
  std::string placement = "random";
  std::string out;
  bool overwrite = false;
};

struct InfoArgs {
  std::vector<std::string> files;
  bool json = false;
};

struct DrawArgs {
  std::string file;
  std::string out;
  std::string packing;
  double scale = 20.0;
  bool no_images = false;
  bool overwrite = false;
};

// ---------------------------------------------------------------- generate

void run_generate(GenerateArgs& a, const std::string& command_line, std::ostream& out) {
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
  header.command_line = command_line;
  header.parameters["N"] = std::to_string(a.options.n_disks);
  std::ostringstream phi;
  phi << std::setprecision(17) << a.options.phi;
  header.parameters["phi"] = phi.str();
  header.parameters["seed"] = std::to_string(a.options.seed);
  std::ostringstream mu;
  mu << std::setprecision(17) << a.options.mu;
  header.parameters["mu"] = mu.str();
  std::ostringstream gamma;
  gamma << std::setprecision(17) << a.options.gamma;
  header.parameters["gamma"] = gamma.str();
  header.parameters["placement"] = a.placement;

  PackingWriter writer(a.out, header, WriteMode::atomic);
  writer.write(record);
  writer.commit();
  out << "wrote " << a.out << ": N = " << a.options.n_disks << ", phi = " << a.options.phi
      << ", L = " << std::setprecision(10) << record.packing.box.L << ", "
      << record.packing.contacts.size() << " contacts\n";
}

// -------------------------------------------------------------------- info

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

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

void run_info(const InfoArgs& a, std::ostream& out) {
  // Read everything first: a bad file is reported before any output.
  std::vector<std::pair<std::string, std::vector<PackingRecord>>> files;
  for (const auto& f : a.files) files.emplace_back(f, read_packings(f));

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
      for (const auto& fld : measurement_fields(r, m)) {
        out << "  " << std::left << std::setw(22) << fld.name << std::right;
        if (fld.integer)
          out << static_cast<long long>(fld.value);
        else
          out << std::setprecision(10) << fld.value;
        out << "\n";
      }
      for (const auto& [k, v] : r.scalars)
        out << "  " << std::left << std::setw(22) << k << std::right << std::setprecision(10) << v
            << "\n";
      for (const auto& [k, v] : r.labels)
        out << "  " << std::left << std::setw(22) << k << std::right << v << "\n";
    }
  }
}

// -------------------------------------------------------------------- draw

void run_draw(const DrawArgs& a, std::ostream& out) {
  if (!(a.scale > 0 && std::isfinite(a.scale)))
    throw ConfigError("--scale must be > 0 (got " + std::to_string(a.scale) + ")");
  const std::vector<PackingRecord> records = read_packings(a.file);
  if (records.empty()) throw InputError("'" + a.file + "' holds no packings");
  const PackingRecord* chosen = &records.front();
  if (!a.packing.empty()) {
    chosen = nullptr;
    for (const auto& r : records)
      if (r.id == a.packing) chosen = &r;
    if (!chosen)
      throw ConfigError("--packing: no packing '" + a.packing + "' in '" + a.file + "'");
  }
  check_output_path(a.out, a.overwrite);
  DrawOptions options;
  options.pixels_per_unit = a.scale;
  options.show_images = !a.no_images;
  options.title = a.file + " / " + chosen->id + " (" + chosen->protocol + ", " + chosen->status +
                  ")";
  write_file_atomically(a.out, [&](std::ostream& s) { write_svg(s, chosen->packing, options); });
  out << "wrote " << a.out << " (packing " << chosen->id << " of " << records.size() << ")\n";
}

}  // namespace

int run_cli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"jamode: mechanically stable packings of frictional disks in 2D\n"
               "(bidisperse disks, Lees-Edwards box, Cundall-Strack friction).\n"
               "Units: lengths in small-disk diameters, K = m = b_n = 1.",
               "jamode"};
  app.footer(kExitCodes);
  app.set_version_flag("--version", std::string("jamode ") + version);
  app.require_subcommand(1);

  GenerateArgs gen;
  auto* generate = app.add_subcommand(
      "generate", "Generate a bidisperse packing (N/2 disks of diameter 1, N/2 of 1.4).");
  generate->add_option("--N", gen.options.n_disks, "number of disks (even, >= 2)")->required();
  generate->add_option("--phi", gen.options.phi, "packing fraction, in (0, 1)")->required();
  generate->add_option("--seed", gen.options.seed, "random seed (portable generator)")
      ->required();
  generate->add_option("--mu", gen.options.mu, "friction coefficient, >= 0")
      ->capture_default_str();
  generate->add_option("--gamma", gen.options.gamma, "Lees-Edwards shear strain")
      ->capture_default_str();
  generate
      ->add_option("--placement", gen.placement,
                   "random: uniform positions, overlaps allowed; rsa: random sequential "
                   "addition without overlaps (phi <= 0.7)")
      ->check(CLI::IsMember({"random", "rsa"}))
      ->capture_default_str();
  generate->add_option("--out", gen.out, "output HDF5 file")->required();
  generate->add_flag("--overwrite", gen.overwrite, "replace the output file if it exists");

  InfoArgs info;
  auto* info_cmd = app.add_subcommand("info", "Print each packing's measurements.");
  info_cmd->add_option("files", info.files, "jamode HDF5 files")->required();
  info_cmd->add_flag("--json", info.json, "print JSON for scripts");

  DrawArgs draw;
  auto* draw_cmd = app.add_subcommand(
      "draw",
      "Draw a packing as SVG: disks shaded by size, force chains with width ~ f_n, "
      "sliding contacts marked, the box and its Lees-Edwards images.");
  draw_cmd->add_option("file", draw.file, "jamode HDF5 file")->required();
  draw_cmd->add_option("--out", draw.out, "output SVG file")->required();
  draw_cmd->add_option("--packing", draw.packing, "id of the packing to draw (default: first)");
  draw_cmd->add_option("--scale", draw.scale, "pixels per small diameter")->capture_default_str();
  draw_cmd->add_flag("--no-images", draw.no_images, "do not draw periodic images");
  draw_cmd->add_flag("--overwrite", draw.overwrite, "replace the output file if it exists");

  try {
    app.parse(argc, argv);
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
    err << "jamode: " << e.what() << "\n" << "Run 'jamode --help' for usage.\n";
    return 2;
  }

  const std::string command_line = joined_command_line(argc, argv);
  try {
    if (generate->parsed())
      run_generate(gen, command_line, out);
    else if (info_cmd->parsed())
      run_info(info, out);
    else if (draw_cmd->parsed())
      run_draw(draw, out);
    return 0;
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
