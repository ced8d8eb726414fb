// Input of the ensemble commands (analyze, compare), private to src/cli.
#pragma once

#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/io/packing_file.hpp"

namespace jamode::cli {

/// The statuses of a jammed packing written by a protocol run: certified, or
/// not checked (--no-certify). false_jam and jammed_before_phi_t are not
/// among them (the certification failed; the shear never started).
inline std::vector<std::string> jammed_statuses() { return {"jammed_certified", "jammed_uncertified"}; }

inline bool is_jammed(const std::string& status) {
  for (const auto& s : jammed_statuses())
    if (s == status) return true;
  return false;
}

/// Every packing of `path`; a file without any is an InputError naming it.
inline std::vector<PackingRecord> read_nonempty(const std::string& path) {
  std::vector<PackingRecord> records = read_packings(path);
  if (records.empty()) throw InputError("'" + path + "' holds no packings");
  return records;
}

}  // namespace jamode::cli
