// HDF5 packing files (schema: docs/FORMAT.md).
//
// One file per run. Root attributes: format = "jamode", format_version,
// jamode_version, command_line, plus the run's parameters. One group per
// packing under /packings/<id> holding the state (positions, diameters,
// angles, contacts with xi and stick/slip state), the forces evaluated from it
// and its measurements as attributes; a /summary table with one row per
// packing. Lengths are in units of the small diameter, energies in K sigma_s,
// stresses in K / sigma_s; the attributes say so.
//
// Writing and reading back gives the same bits for every stored double.
// HDF5 headers stay in the .cpp files of this module.
//
// Errors: a file that cannot be read as a jamode file (missing, empty,
// truncated, not HDF5, wrong schema, NaN in the state) is an InputError whose
// message names the file, the packing id and the field; a file that cannot be
// written is an OutputError.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/packing/packing.hpp"

namespace jamode {

/// One packing with what is known about how it was made.
struct PackingRecord {
  std::string id;  ///< group name under /packings ("000000", ...)
  Packing packing;
  std::uint64_t seed = 0;
  std::string protocol = "generate";
  std::string status = "generated";
  std::map<std::string, double> scalars;      ///< further numeric attributes
  std::map<std::string, std::string> labels;  ///< further string attributes
};

/// Root-level information of a file. The writer always writes format =
/// "jamode", jamode::format_version and jamode::version (the file is made by
/// this build), whatever these fields hold; the reader fills them from the file.
struct FileHeader {
  std::string format = "jamode";
  int format_version = 0;
  std::string jamode_version;
  std::string command_line;
  std::map<std::string, std::string> parameters;  ///< run parameters as text
};

enum class WriteMode {
  /// Write to a temporary file beside the target; commit() renames it into
  /// place, so a failed or killed run leaves no partial output file.
  atomic,
  /// Create the file, or append to an existing jamode file (ensembles and
  /// resume): every record is flushed as soon as it is written. An existing
  /// file keeps its root attributes; the header given is used only when the
  /// file is created.
  append,
};

class PackingWriter {
 public:
  /// Opens `path` for writing. Throws OutputError if it cannot be created,
  /// InputError if append mode finds a file that is not a jamode file.
  PackingWriter(const std::string& path, const FileHeader& header, WriteMode mode);
  ~PackingWriter();  // without commit() in atomic mode, removes the temporary
  PackingWriter(const PackingWriter&) = delete;
  PackingWriter& operator=(const PackingWriter&) = delete;

  /// Writes one packing group and its /summary row, then flushes the file.
  /// The forces, torques and measurements are computed here from the state.
  /// An empty record.id gets the next free 6-digit index ("000000",
  /// "000001", ...: the number of packings already in the file, or the next
  /// unused one). Throws OutputError if the id already exists, is not a valid
  /// name (empty, "/", "." or longer than 63 bytes), if a scalar or label
  /// name collides with a schema attribute, or if the packing is invalid; a
  /// failed write leaves no partial group behind.
  void write(const PackingRecord& record, const ModelParams& model = {});

  /// Ids already present (for resume), in increasing name order.
  std::vector<std::string> ids() const;

  /// Closes the file; in atomic mode moves it into place (rename onto the
  /// target, replacing an existing file). Calling it again does nothing;
  /// write() after commit() throws OutputError. If the rename fails, the
  /// temporary is kept and the OutputError names it.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads the root attributes. Throws InputError (missing, unreadable, not
/// HDF5, not a jamode file, unsupported format_version).
FileHeader read_header(const std::string& path);

/// Reads every packing of a file, in id order. Throws InputError on any
/// missing or inconsistent dataset, naming the file, the packing and the field;
/// each packing also passes validate_packing.
/// Numeric attributes of a packing group that are not part of the schema go
/// into PackingRecord::scalars, string ones into ::labels; the recomputed
/// measurements (U, z, P, ...) and units are not returned, so a record read
/// back can be written again unchanged.
std::vector<PackingRecord> read_packings(const std::string& path);

/// True if `path` is an HDF5 file whose root attribute format is "jamode".
/// Never throws (a missing or unreadable file gives false).
bool is_jamode_file(const std::string& path);

}  // namespace jamode
