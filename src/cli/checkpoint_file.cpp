#include "checkpoint_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string_view>

#include "jamode/core/error.hpp"
#include "jamode/io/record_bytes.hpp"

namespace jamode::cli {

namespace {

constexpr std::string_view k_tag = "JMCF";

}  // namespace

std::string checkpoint_file_bytes(const CheckpointFile& file) {
  ByteWriter w;
  w.tag(k_tag);
  w.str(file.id);
  w.u64(file.seed);
  w.u64(file.parameters.size());
  for (const auto& [key, value] : file.parameters) {
    w.str(key);
    w.str(value);
  }
  w.str(checkpoint_to_bytes(file.checkpoint));
  return w.take();
}

CheckpointFile read_checkpoint_file(const std::string& path) {
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot be opened");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError("cannot be read");
    ByteReader r(bytes);
    r.expect_tag(k_tag, "checkpoint file");
    CheckpointFile file;
    file.id = r.str();
    file.seed = r.u64();
    for (std::uint64_t n = r.u64(), k = 0; k < n; ++k) {
      std::string key = r.str();
      file.parameters[key] = r.str();
    }
    file.checkpoint = checkpoint_from_bytes(r.str());
    r.expect_end();
    return file;
  } catch (const InputError& e) {
    throw InputError("checkpoint " + path + ": " + e.what());
  }
}

bool is_checkpoint_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  char head[4] = {};
  return in.read(head, 4) && std::string_view(head, 4) == k_tag;
}

PackingRecord record_of(const CheckpointFile& file) {
  const ProtocolCheckpoint& c = file.checkpoint;
  PackingRecord r;
  r.id = file.id;
  r.seed = file.seed;
  r.protocol = c.protocol;
  r.status = "in_progress";
  r.packing = c.run.state;
  r.labels["stage"] = c.stage;
  r.scalars["control"] = c.run.control;  // phi, or gamma in stage shear
  r.scalars["next_step"] = c.run.step;
  r.scalars["limit"] = c.limit;
  r.scalars["minimizations"] =
      static_cast<double>(c.counts_before.minimizations + c.run.counts.trials);
  r.scalars["accepted_steps"] =
      static_cast<double>(c.counts_before.accepted_steps + c.run.counts.accepted);
  r.scalars["bisection_halvings"] =
      static_cast<double>(c.counts_before.halvings + c.run.counts.halvings);
  r.scalars["solver_rhs_evals"] = static_cast<double>(c.stats_before.rhs_evals + c.stats.rhs_evals);
  r.scalars["wall_seconds"] = c.wall_seconds;
  r.scalars["window_states"] = static_cast<double>(c.window.size());
  if (std::isfinite(c.phi_t)) r.scalars["phi_t"] = c.phi_t;
  if (std::isfinite(c.phi_J_compression)) r.scalars["phi_J_compression"] = c.phi_J_compression;
  return r;
}

}  // namespace jamode::cli
