#include <cmath>
#include <memory>
#include <string>

#include "commands.hpp"
#include "jamode/core/error.hpp"
#include "jamode/draw/svg.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"

namespace jamode::cli {

namespace {

struct DrawArgs {
  std::string file;
  std::string out;
  std::string packing;
  double scale = 20.0;
  bool no_images = false;
  std::string colour = "stick-slip";
  bool mobility = false;  ///< shorthand for --colour mobility
  double log_min = 1e-4;
  bool overwrite = false;
};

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
  const std::string colour = a.mobility ? "mobility" : a.colour;
  if (colour == "stick-slip")
    options.contact_colour = ContactColour::stick_slip;
  else if (colour == "mobility")
    options.contact_colour = ContactColour::mobility;
  else if (colour == "log-mobility")
    options.contact_colour = ContactColour::log_mobility;
  else
    throw ConfigError("--colour must be stick-slip, mobility or log-mobility (got '" + colour +
                      "')");
  if (!(a.log_min > 0.0 && a.log_min < 1.0))
    throw ConfigError("--log-min must lie in (0, 1) (got " + std::to_string(a.log_min) + ")");
  options.log_mobility_min = a.log_min;
  options.title = a.file + " / " + chosen->id + " (" + chosen->protocol + ", " + chosen->status +
                  ")";
  write_file_atomically(a.out, [&](std::ostream& s) { write_svg(s, chosen->packing, options); });
  out << "wrote " << a.out << " (packing " << chosen->id << " of " << records.size() << ")\n";
}

}  // namespace

void add_draw_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<DrawArgs>();
  auto* cmd = app.add_subcommand(
      "draw",
      "Draw a packing as SVG: disks shaded by size, force chains with width ~ f_n, "
      "sliding contacts marked, the box and its Lees-Edwards images.");
  cmd->add_option("file", a->file, "jamode HDF5 file")->required();
  cmd->add_option("--out", a->out, "output SVG file")->required();
  cmd->add_option("--packing", a->packing, "id of the packing to draw (default: first)");
  cmd->add_option("--scale", a->scale, "pixels per small diameter")->capture_default_str();
  cmd->add_flag("--no-images", a->no_images, "do not draw periodic images");
  auto* colour = cmd->add_option("--colour", a->colour,
                                 "colour of the contact lines: stick-slip (sliding in blue), "
                                 "mobility Kt|xi|/(mu f_n) on a linear bar, or log-mobility on a "
                                 "log bar from --log-min (both ring the sliding contacts)")
                      ->capture_default_str();
  cmd->add_flag("--mobility", a->mobility, "the same as --colour mobility")->excludes(colour);
  cmd->add_option("--log-min", a->log_min,
                  "log-mobility: bottom of the colour bar (lower mobilities get its colour)")
      ->capture_default_str();
  cmd->add_flag("--overwrite", a->overwrite, "replace the output file if it exists");
  cmd->callback([a, &ctx] { run_draw(*a, ctx.out); });
}

}  // namespace jamode::cli
