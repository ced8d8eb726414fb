// The file of one packing's checkpoint (<out>.checkpoints/<id>.ckpt), as
// `jamode --protocol` writes and reads it and `jamode info` shows it (private
// to src/cli; layout in docs/FORMAT.md):
//   "JMCF" str:id u64:seed u64:n {str:key str:value}^n (the run's parameters)
//   str:checkpoint (protocols/checkpoint.hpp's bytes)
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "jamode/io/packing_file.hpp"
#include "jamode/protocols/checkpoint.hpp"

namespace jamode::cli {

struct CheckpointFile {
  std::string id;
  std::uint64_t seed = 0;
  std::map<std::string, std::string> parameters;
  ProtocolCheckpoint checkpoint;
};

std::string checkpoint_file_bytes(const CheckpointFile& file);

/// Throws InputError naming `path` if it cannot be read as a checkpoint file.
CheckpointFile read_checkpoint_file(const std::string& path);

/// True if `path` is a regular file starting with the tag "JMCF" (never throws).
bool is_checkpoint_file(const std::string& path);

/// The checkpoint as a record for `jamode info`: status "in_progress", the
/// accepted state it holds, and where the run stands (stage, control, next
/// step, counts, wall time) as labels and scalars.
PackingRecord record_of(const CheckpointFile& file);

}  // namespace jamode::cli
