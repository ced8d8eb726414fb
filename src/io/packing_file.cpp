// HDF5 packing files: the schema of docs/FORMAT.md, written and read with
// the HDF5 C API through the owners of hdf5_handle.hpp.
//
// Doubles are stored as IEEE 754 binary64 little-endian and read into native
// doubles, so on the (little-endian) machines jamode runs on neither write nor
// read converts anything and every bit, NaN payloads included, comes back.
//
// Reading treats the file as untrusted: each attribute and dataset is checked
// for presence, type class, shape and finite values before it is used, and
// every problem becomes an InputError naming the file, the packing and the
// field. Only the state is read (positions, diameters, angles, box, mu,
// contacts with xi and stick/slip); forces, stress and measurements in the
// file are derived data for other tools, recomputed on every write.
#include "jamode/io/packing_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <thread>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "hdf5_handle.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/version.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {
namespace {

namespace h5 = hdf5;

// ------------------------------------------------------------------ schema

constexpr const char* k_format_name = "jamode";

/// Bytes of the fixed-length strings in /summary, terminator included. Ids
/// must fit (so a summary row always names its group exactly); protocol and
/// status are truncated at a UTF-8 character boundary if longer.
constexpr std::size_t k_id_bytes = 64;
constexpr std::size_t k_text_bytes = 32;

/// Rows per chunk of /summary: a few kilobytes, so appending one row rewrites
/// little and an ensemble of thousands of packings needs few chunks.
constexpr hsize_t k_summary_chunk_rows = 64;

struct Unit {
  const char* name;
  const char* value;
};

/// Written on the root group and on every packing group, so a packing group
/// copied out of its file (h5copy) still says what its numbers mean.
constexpr Unit k_units[] = {
    {"length_unit", "small disk diameter sigma_s"},
    {"energy_unit", "K sigma_s"},
    {"force_unit", "K"},
    {"stress_unit", "K / sigma_s"},
    {"time_unit", "b_n sigma_s / K"},
};

struct MeasuredDouble {
  const char* name;
  double Measurements::*field;
};

struct MeasuredInt {
  const char* name;
  int Measurements::*field;
};

/// The measurements of jamode::measure() stored as packing attributes.
constexpr MeasuredDouble k_measured_doubles[] = {
    {"U", &Measurements::energy},
    {"U_n", &Measurements::energy_normal},
    {"U_t", &Measurements::energy_tangential},
    {"U_per_N", &Measurements::energy_per_disk},
    {"z", &Measurements::z},
    {"P", &Measurements::pressure},
    {"sigma_hat_xy", &Measurements::sigma_hat_xy},
    {"mean_fn", &Measurements::mean_normal_force},
    {"max_force_residual", &Measurements::max_force_residual},
    {"max_torque_residual", &Measurements::max_torque_residual},
    {"rel_force_residual", &Measurements::rel_force_residual},
    {"rel_torque_residual", &Measurements::rel_torque_residual},
    {"max_coulomb_excess", &Measurements::max_coulomb_excess},
    {"K_max", &Measurements::max_kinetic},
};

constexpr MeasuredInt k_measured_ints[] = {
    {"N_prime", &Measurements::n_nonrattlers},
    {"N_c", &Measurements::n_contacts},
    {"N_c_total", &Measurements::n_contacts_total},
    {"n_sliding", &Measurements::n_sliding},
};

/// The model constants the derived data were computed with.
struct ModelConstant {
  const char* name;
  double ModelParams::*field;
};

constexpr ModelConstant k_model_constants[] = {
    {"k_normal", &ModelParams::k_normal},
    {"k_tangential", &ModelParams::k_tangential},
    {"drag", &ModelParams::drag},
    {"mass", &ModelParams::mass},
};

/// Attribute names of a packing group that the schema owns. They are neither
/// returned as scalars/labels by the reader nor accepted from the caller, so
/// a record read back can be written again without collisions.
const std::set<std::string>& reserved_packing_attributes() {
  static const std::set<std::string> names = [] {
    std::set<std::string> s = {"L", "gamma", "mu", "N", "seed", "protocol", "status", "phi"};
    for (const auto& u : k_units) s.insert(u.name);
    for (const auto& m : k_measured_doubles) s.insert(m.name);
    for (const auto& m : k_measured_ints) s.insert(m.name);
    for (const auto& c : k_model_constants) s.insert(c.name);
    return s;
  }();
  return names;
}

/// One row of /summary in memory. The file type is the same fields packed
/// and little-endian (summary_type(true)).
struct SummaryRow {
  char id[k_id_bytes];
  std::uint64_t seed;
  char protocol[k_text_bytes];
  char status[k_text_bytes];
  std::int32_t N;
  double mu;
  double phi;
  double gamma;
  double L;
  double z;
  std::int32_t N_prime;
  std::int32_t N_c;
  double pressure;
  double sigma_hat_xy;
  double U_per_N;
  std::int32_t n_sliding;
  double rel_force_residual;
  double rel_torque_residual;
};

enum class FieldKind { id_text, text, u64, i32, f64 };

struct SummaryField {
  const char* name;
  std::size_t offset;
  FieldKind kind;
};

const SummaryField k_summary_fields[] = {
    {"id", offsetof(SummaryRow, id), FieldKind::id_text},
    {"seed", offsetof(SummaryRow, seed), FieldKind::u64},
    {"protocol", offsetof(SummaryRow, protocol), FieldKind::text},
    {"status", offsetof(SummaryRow, status), FieldKind::text},
    {"N", offsetof(SummaryRow, N), FieldKind::i32},
    {"mu", offsetof(SummaryRow, mu), FieldKind::f64},
    {"phi", offsetof(SummaryRow, phi), FieldKind::f64},
    {"gamma", offsetof(SummaryRow, gamma), FieldKind::f64},
    {"L", offsetof(SummaryRow, L), FieldKind::f64},
    {"z", offsetof(SummaryRow, z), FieldKind::f64},
    {"N_prime", offsetof(SummaryRow, N_prime), FieldKind::i32},
    {"N_c", offsetof(SummaryRow, N_c), FieldKind::i32},
    {"pressure", offsetof(SummaryRow, pressure), FieldKind::f64},
    {"sigma_hat_xy", offsetof(SummaryRow, sigma_hat_xy), FieldKind::f64},
    {"U_per_N", offsetof(SummaryRow, U_per_N), FieldKind::f64},
    {"n_sliding", offsetof(SummaryRow, n_sliding), FieldKind::i32},
    {"rel_force_residual", offsetof(SummaryRow, rel_force_residual), FieldKind::f64},
    {"rel_torque_residual", offsetof(SummaryRow, rel_torque_residual), FieldKind::f64},
};

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::ostringstream s;
  s << '[';
  for (std::size_t k = 0; k < dims.size(); ++k) s << (k ? ", " : "") << dims[k];
  s << ']';
  return s.str();
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

/// Copies `text` into a fixed, null-terminated field of `size` bytes, cutting
/// at a UTF-8 character boundary so a truncated value is still valid UTF-8.
void copy_text(char* field, std::size_t size, const std::string& text) {
  std::memset(field, 0, size);
  std::size_t n = std::min(text.size(), size - 1);
  while (n > 0 && n < text.size() && (static_cast<unsigned char>(text[n]) & 0xC0u) == 0x80u) --n;
  std::memcpy(field, text.data(), n);
}

/// The compound type of /summary: packed little-endian for the file, at the
/// offsets of SummaryRow for memory. Returns an empty owner on failure.
h5::Datatype summary_type(bool in_file) {
  std::size_t packed_size = 0;
  std::vector<std::size_t> packed_offsets;
  for (const auto& f : k_summary_fields) {
    packed_offsets.push_back(packed_size);
    switch (f.kind) {
      case FieldKind::id_text:
        packed_size += k_id_bytes;
        break;
      case FieldKind::text:
        packed_size += k_text_bytes;
        break;
      case FieldKind::u64:
      case FieldKind::f64:
        packed_size += 8;
        break;
      case FieldKind::i32:
        packed_size += 4;
        break;
    }
  }
  h5::Datatype type(H5Tcreate(H5T_COMPOUND, in_file ? packed_size : sizeof(SummaryRow)));
  if (!type) return type;
  for (std::size_t k = 0; k < std::size(k_summary_fields); ++k) {
    const SummaryField& f = k_summary_fields[k];
    const std::size_t offset = in_file ? packed_offsets[k] : f.offset;
    h5::Datatype text;  // owns a string member type until H5Tinsert has copied it
    hid_t member = H5I_INVALID_HID;
    switch (f.kind) {
      case FieldKind::id_text:
      case FieldKind::text:
        text = h5::utf8_string_type(f.kind == FieldKind::id_text ? k_id_bytes : k_text_bytes);
        member = text.get();
        break;
      case FieldKind::u64:
        member = in_file ? H5T_STD_U64LE : H5T_NATIVE_UINT64;
        break;
      case FieldKind::i32:
        member = in_file ? H5T_STD_I32LE : H5T_NATIVE_INT32;
        break;
      case FieldKind::f64:
        member = in_file ? H5T_IEEE_F64LE : H5T_NATIVE_DOUBLE;
        break;
    }
    if (member < 0 || H5Tinsert(type.get(), f.name, offset, member) < 0) {
      type.reset();
      return type;
    }
  }
  return type;
}

// ----------------------------------------------------------------- writing

/// Error policy of the writer: every failure is an OutputError naming the
/// target file (not the temporary, which the user never asked for) and the
/// object, with HDF5's own reason appended.
class Output {
 public:
  explicit Output(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    std::string message = path_ + ": cannot write " + what;
    const std::string reason = h5::error_stack_text();
    if (!reason.empty()) message += " (HDF5: " + reason + ")";
    throw OutputError(message);
  }

  [[noreturn]] void reject(const std::string& what) const {
    throw OutputError(path_ + ": " + what);
  }

 private:
  std::string path_;
};

void write_attribute(const Output& out, hid_t object, const std::string& where,
                     const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const h5::Dataspace space(H5Screate(H5S_SCALAR));
  const h5::Attribute attribute(
      space ? H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT)
            : H5I_INVALID_HID);
  if (!attribute || H5Awrite(attribute.get(), memory_type, value) < 0)
    out.fail("attribute " + quoted(name) + " of " + where);
}

void write_double_attribute(const Output& out, hid_t object, const std::string& where,
                            const std::string& name, double value) {
  write_attribute(out, object, where, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void write_int_attribute(const Output& out, hid_t object, const std::string& where,
                         const std::string& name, std::int32_t value) {
  write_attribute(out, object, where, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &value);
}

void write_u64_attribute(const Output& out, hid_t object, const std::string& where,
                         const std::string& name, std::uint64_t value) {
  write_attribute(out, object, where, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

/// Fixed-length UTF-8 of exactly the value's bytes plus the terminator.
/// Fixed rather than variable-length on purpose: a fixed string lives inside
/// the attribute itself, while a variable-length one points into HDF5's
/// global heap, which HDF5 1.10 reads without bounds checks, so a damaged
/// file could crash the reader instead of failing cleanly. (h5py returns
/// these as bytes: `f.attrs["format"].decode()`.)
void write_string_attribute(const Output& out, hid_t object, const std::string& where,
                            const std::string& name, const std::string& value) {
  const h5::Datatype type = h5::utf8_string_type(value.size() + 1);
  if (!type) out.fail("attribute " + quoted(name) + " of " + where);
  write_attribute(out, object, where, name, type.get(), type.get(), value.c_str());
}

/// A contiguous dataset of shape `dims`; a zero dimension gives an empty
/// dataset (HDF5 allocates no storage and nothing is written).
void write_dataset(const Output& out, hid_t parent, const std::string& where,
                   const std::string& name, hid_t file_type, hid_t memory_type,
                   const std::vector<hsize_t>& dims, const void* data) {
  const h5::Dataspace space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  const h5::Dataset dataset(space ? H5Dcreate2(parent, name.c_str(), file_type, space.get(),
                                               H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)
                                  : H5I_INVALID_HID);
  if (!dataset) out.fail("dataset " + where + "/" + name);
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  if (count > 0 && H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    out.fail("dataset " + where + "/" + name);
}

void write_doubles(const Output& out, hid_t parent, const std::string& where,
                   const std::string& name, const std::vector<double>& values,
                   const std::vector<hsize_t>& dims) {
  write_dataset(out, parent, where, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, values.data());
}

std::vector<double> flatten(const std::vector<Vec2>& vectors) {
  std::vector<double> flat;
  flat.reserve(2 * vectors.size());
  for (const Vec2& v : vectors) {
    flat.push_back(v.x);
    flat.push_back(v.y);
  }
  return flat;
}

void write_root(const Output& out, hid_t file, const FileHeader& header) {
  write_string_attribute(out, file, "/", "format", k_format_name);
  write_int_attribute(out, file, "/", "format_version", format_version);
  write_string_attribute(out, file, "/", "jamode_version", version);
  write_string_attribute(out, file, "/", "command_line", header.command_line);
  for (const auto& u : k_units) write_string_attribute(out, file, "/", u.name, u.value);

  const h5::Group parameters(H5Gcreate2(file, "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!parameters) out.fail("group /parameters");
  for (const auto& [name, value] : header.parameters) {
    if (name.empty()) out.reject("a run parameter has an empty name");
    write_string_attribute(out, parameters.get(), "/parameters", name, value);
  }

  const h5::Group packings(H5Gcreate2(file, "packings", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!packings) out.fail("group /packings");

  const hsize_t rows = 0;
  const hsize_t max_rows = H5S_UNLIMITED;
  const h5::Dataspace space(H5Screate_simple(1, &rows, &max_rows));
  const h5::PropertyList chunking(H5Pcreate(H5P_DATASET_CREATE));
  const h5::Datatype row_type = summary_type(true);
  if (!space || !chunking || !row_type ||
      H5Pset_chunk(chunking.get(), 1, &k_summary_chunk_rows) < 0)
    out.fail("dataset /summary");
  const h5::Dataset summary(H5Dcreate2(file, "summary", row_type.get(), space.get(), H5P_DEFAULT,
                                       chunking.get(), H5P_DEFAULT));
  if (!summary) out.fail("dataset /summary");
}

void write_packing_group(const Output& out, hid_t group, const std::string& where,
                         const PackingRecord& record, const ModelParams& model,
                         const ForceEvaluation& forces, const Measurements& m) {
  const Packing& p = record.packing;
  const hsize_t n = p.size();
  const hsize_t n_contacts = p.contacts.size();

  write_double_attribute(out, group, where, "L", p.box.L);
  write_double_attribute(out, group, where, "gamma", p.box.gamma);
  write_double_attribute(out, group, where, "mu", p.mu);
  write_int_attribute(out, group, where, "N", static_cast<std::int32_t>(n));
  write_u64_attribute(out, group, where, "seed", record.seed);
  write_string_attribute(out, group, where, "protocol", record.protocol);
  write_string_attribute(out, group, where, "status", record.status);
  write_double_attribute(out, group, where, "phi", m.phi);
  for (const auto& d : k_measured_doubles)
    write_double_attribute(out, group, where, d.name, m.*(d.field));
  for (const auto& i : k_measured_ints)
    write_int_attribute(out, group, where, i.name, m.*(i.field));
  for (const auto& c : k_model_constants)
    write_double_attribute(out, group, where, c.name, model.*(c.field));
  for (const auto& u : k_units) write_string_attribute(out, group, where, u.name, u.value);
  for (const auto& [name, value] : record.scalars)
    write_double_attribute(out, group, where, name, value);
  for (const auto& [name, value] : record.labels)
    write_string_attribute(out, group, where, name, value);

  write_doubles(out, group, where, "positions", flatten(p.positions), {n, 2});
  write_doubles(out, group, where, "diameters", p.diameters, {n});
  write_doubles(out, group, where, "angles", p.angles, {n});
  write_doubles(out, group, where, "forces", flatten(forces.forces), {n, 2});
  write_doubles(out, group, where, "torques", forces.torques, {n});
  std::vector<std::uint8_t> rattler(m.rattler.begin(), m.rattler.end());
  write_dataset(out, group, where, "rattler", H5T_STD_U8LE, H5T_NATIVE_UINT8, {n}, rattler.data());
  const std::vector<double> stress = {m.stress.xx, m.stress.xy, m.stress.yx, m.stress.yy};
  write_doubles(out, group, where, "stress", stress, {2, 2});

  const h5::Group contacts(H5Gcreate2(group, "contacts", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!contacts) out.fail("group " + where + "/contacts");
  const std::string cwhere = where + "/contacts";
  std::vector<std::int32_t> pairs;
  std::vector<double> xi, fn, ft;
  std::vector<std::uint8_t> sliding;
  pairs.reserve(2 * n_contacts);
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    pairs.push_back(p.contacts[c].i);
    pairs.push_back(p.contacts[c].j);
    xi.push_back(p.contacts[c].xi);
    fn.push_back(forces.contacts[c].force.fn);
    ft.push_back(forces.contacts[c].force.ft);
    sliding.push_back(p.contacts[c].sliding ? 1 : 0);
  }
  write_dataset(out, contacts.get(), cwhere, "pairs", H5T_STD_I32LE, H5T_NATIVE_INT32,
                {n_contacts, 2}, pairs.data());
  write_doubles(out, contacts.get(), cwhere, "xi", xi, {n_contacts});
  write_doubles(out, contacts.get(), cwhere, "fn", fn, {n_contacts});
  write_doubles(out, contacts.get(), cwhere, "ft", ft, {n_contacts});
  write_dataset(out, contacts.get(), cwhere, "sliding", H5T_STD_U8LE, H5T_NATIVE_UINT8,
                {n_contacts}, sliding.data());
  write_doubles(out, contacts.get(), cwhere, "mobility", m.mobility, {n_contacts});
}

SummaryRow summary_row(const std::string& id, const PackingRecord& record, const Measurements& m) {
  SummaryRow row{};
  copy_text(row.id, sizeof row.id, id);
  row.seed = record.seed;
  copy_text(row.protocol, sizeof row.protocol, record.protocol);
  copy_text(row.status, sizeof row.status, record.status);
  row.N = static_cast<std::int32_t>(record.packing.size());
  row.mu = record.packing.mu;
  row.phi = m.phi;
  row.gamma = record.packing.box.gamma;
  row.L = record.packing.box.L;
  row.z = m.z;
  row.N_prime = m.n_nonrattlers;
  row.N_c = m.n_contacts;
  row.pressure = m.pressure;
  row.sigma_hat_xy = m.sigma_hat_xy;
  row.U_per_N = m.energy_per_disk;
  row.n_sliding = m.n_sliding;
  row.rel_force_residual = m.rel_force_residual;
  row.rel_torque_residual = m.rel_torque_residual;
  return row;
}

/// Grows /summary by one row and writes it; on failure the extent is put
/// back so the table never holds a row of garbage.
void append_summary_row(const Output& out, hid_t summary, const SummaryRow& row) {
  const h5::Dataspace current(H5Dget_space(summary));
  const auto dims = current ? h5::extent(current.get()) : std::nullopt;
  if (!dims || dims->size() != 1) out.fail("a row of /summary");
  const hsize_t rows = (*dims)[0];
  const hsize_t grown = rows + 1;
  const hsize_t one = 1;
  if (H5Dset_extent(summary, &grown) < 0) out.fail("a row of /summary");
  const h5::Dataspace file_space(H5Dget_space(summary));
  const h5::Dataspace memory_space(H5Screate_simple(1, &one, nullptr));
  const h5::Datatype memory_type = summary_type(false);
  const bool written =
      file_space && memory_space && memory_type &&
      H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &rows, nullptr, &one, nullptr) >= 0 &&
      H5Dwrite(summary, memory_type.get(), memory_space.get(), file_space.get(), H5P_DEFAULT,
               &row) >= 0;
  if (!written) {
    const std::string reason = h5::error_stack_text();
    H5Dset_extent(summary, &rows);
    out.reject("cannot write a row of /summary" +
               (reason.empty() ? std::string() : " (HDF5: " + reason + ")"));
  }
}

void check_id(const Output& out, const std::string& id) {
  if (id.empty() || id == "." || id.find('/') != std::string::npos)
    out.reject("invalid packing id " + quoted(id) +
               " (it must be non-empty, not '.', without '/')");
  if (id.size() >= k_id_bytes)
    out.reject("packing id " + quoted(id) + " is longer than " + std::to_string(k_id_bytes - 1) +
               " bytes (the /summary id field)");
}

void check_extra_names(const Output& out, const std::string& id, const PackingRecord& record) {
  const auto& reserved = reserved_packing_attributes();
  auto check = [&](const std::string& name, const char* kind) {
    if (name.empty()) out.reject("packing " + quoted(id) + ": a " + kind + " has an empty name");
    if (reserved.count(name))
      out.reject("packing " + quoted(id) + ": " + kind + " " + quoted(name) +
                 " collides with a schema attribute of the same name");
  };
  for (const auto& entry : record.scalars) check(entry.first, "scalar");
  for (const auto& entry : record.labels) {
    check(entry.first, "label");
    if (record.scalars.count(entry.first))
      out.reject("packing " + quoted(id) + ": " + quoted(entry.first) +
                 " is both a scalar and a label");
  }
}

// ----------------------------------------------------------------- reading

/// Error policy of the reader: every problem is an InputError
/// "<file>: packing '<id>': <field>: <problem>" (no packing part for root
/// fields), so a user can find the bad value without reading the source.
class Input {
 public:
  Input(std::string path, std::string object)
      : path_(std::move(path)), object_(std::move(object)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(prefix() + field + ": " + problem);
  }

  /// As fail(), with HDF5's reason for the failed call appended; an open
  /// that failed because it met an external link says so instead.
  [[noreturn]] void fail_hdf5(const std::string& field, const std::string& problem) const {
    const std::string reason = h5::error_stack_text();
    const std::string link = h5::take_refused_external_link();
    if (!link.empty())
      fail(field, "leads through an external link to " + link +
                      ", which jamode does not follow (it reads only the file it is given)");
    fail(field, problem + (reason.empty() ? std::string() : " (HDF5: " + reason + ")"));
  }

  std::string prefix() const { return path_ + ": " + (object_.empty() ? "" : object_ + ": "); }

 private:
  std::string path_;
  std::string object_;
};

std::string attribute_field(const std::string& name) { return "attribute " + quoted(name); }
std::string dataset_field(const std::string& name) { return "dataset " + quoted(name); }

H5T_class_t type_class(hid_t type) { return type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS; }

/// Access properties of every group and dataset jamode opens in a file:
/// external links are not followed (hdf5_handle.hpp), so a file can never
/// make jamode open another one.
hid_t group_access() {
  static const h5::PropertyList access = h5::no_external_links(H5P_GROUP_ACCESS);
  return access.get();
}

hid_t dataset_access() {
  static const h5::PropertyList access = h5::no_external_links(H5P_DATASET_ACCESS);
  return access.get();
}

h5::Attribute open_attribute(const Input& in, hid_t object, const std::string& name) {
  const std::string field = attribute_field(name);
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) in.fail_hdf5(field, "cannot be looked up");
  if (exists == 0) in.fail(field, "is missing");
  h5::Attribute attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!attribute) in.fail_hdf5(field, "cannot be opened");
  return attribute;
}

/// Attributes hold one value: a scalar dataspace (or a simple one of one element).
void require_single_value(const Input& in, hid_t attribute, const std::string& field) {
  const h5::Dataspace space(H5Aget_space(attribute));
  const hssize_t count = space ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (count != 1)
    in.fail(field, "holds " + std::to_string(count) + " values, expected a single value");
}

std::string read_string_value(const Input& in, hid_t attribute, const std::string& field) {
  const h5::Datatype type(H5Aget_type(attribute));
  const H5T_class_t cls = type_class(type.get());
  if (cls != H5T_STRING)
    in.fail(field, "has type " + h5::type_class_name(cls) + ", expected a string");
  require_single_value(in, attribute, field);
  const htri_t variable = H5Tis_variable_str(type.get());
  const H5T_cset_t cset = H5Tget_cset(type.get());
  const H5T_str_t pad = H5Tget_strpad(type.get());
  const std::size_t size = H5Tget_size(type.get());
  if (variable < 0 || cset < 0 || pad < 0 || size == 0)
    in.fail_hdf5(field, "has an unreadable string type");
  // A memory type like the file's (same encoding and padding, so HDF5 only
  // copies bytes), either variable-length or of the file's fixed size.
  h5::Datatype memory(H5Tcopy(H5T_C_S1));
  if (!memory || H5Tset_size(memory.get(), variable > 0 ? H5T_VARIABLE : size) < 0 ||
      H5Tset_cset(memory.get(), cset) < 0 || H5Tset_strpad(memory.get(), pad) < 0)
    in.fail_hdf5(field, "has an unreadable string type");
  if (variable > 0) {
    char* value = nullptr;
    if (H5Aread(attribute, memory.get(), &value) < 0) in.fail_hdf5(field, "cannot be read");
    std::string text = value != nullptr ? value : "";
    H5free_memory(value);
    return text;
  }
  std::vector<char> buffer(size + 1, '\0');
  if (H5Aread(attribute, memory.get(), buffer.data()) < 0) in.fail_hdf5(field, "cannot be read");
  std::string text(buffer.data(), std::strlen(buffer.data()));
  if (pad == H5T_STR_SPACEPAD)
    while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

std::string read_string_attribute(const Input& in, hid_t object, const std::string& name) {
  const h5::Attribute attribute = open_attribute(in, object, name);
  return read_string_value(in, attribute.get(), attribute_field(name));
}

/// Any integer or floating-point attribute, converted to double.
double read_number_value(const Input& in, hid_t attribute, const std::string& field) {
  const h5::Datatype type(H5Aget_type(attribute));
  const H5T_class_t cls = type_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT)
    in.fail(field, "has type " + h5::type_class_name(cls) + ", expected a number");
  require_single_value(in, attribute, field);
  double value = 0.0;
  if (H5Aread(attribute, H5T_NATIVE_DOUBLE, &value) < 0) in.fail_hdf5(field, "cannot be read");
  return value;
}

double read_finite_attribute(const Input& in, hid_t object, const std::string& name) {
  const h5::Attribute attribute = open_attribute(in, object, name);
  const double value = read_number_value(in, attribute.get(), attribute_field(name));
  if (!std::isfinite(value))
    in.fail(attribute_field(name), "is not finite (" + std::to_string(value) + ")");
  return value;
}

/// An integer attribute. Signed and unsigned file types are read through the
/// matching 64-bit type, so no value is silently clamped.
struct IntegerValue {
  bool negative = false;
  std::uint64_t magnitude = 0;
};

IntegerValue read_integer_attribute(const Input& in, hid_t object, const std::string& name) {
  const std::string field = attribute_field(name);
  const h5::Attribute attribute = open_attribute(in, object, name);
  const h5::Datatype type(H5Aget_type(attribute.get()));
  const H5T_class_t cls = type_class(type.get());
  if (cls != H5T_INTEGER)
    in.fail(field, "has type " + h5::type_class_name(cls) + ", expected an integer");
  require_single_value(in, attribute.get(), field);
  IntegerValue v;
  if (H5Tget_sign(type.get()) == H5T_SGN_2) {
    std::int64_t value = 0;
    if (H5Aread(attribute.get(), H5T_NATIVE_INT64, &value) < 0)
      in.fail_hdf5(field, "cannot be read");
    v.negative = value < 0;
    v.magnitude =
        v.negative ? 0u - static_cast<std::uint64_t>(value) : static_cast<std::uint64_t>(value);
  } else {
    if (H5Aread(attribute.get(), H5T_NATIVE_UINT64, &v.magnitude) < 0)
      in.fail_hdf5(field, "cannot be read");
  }
  return v;
}

std::string integer_text(const IntegerValue& v) {
  return (v.negative ? "-" : "") + std::to_string(v.magnitude);
}

constexpr hsize_t k_any = std::numeric_limits<hsize_t>::max();

/// The data of a dataset must be in this file, and all of it there, before
/// jamode allocates memory for it. HDF5 allocates a dataset's storage only
/// when it is written, and reading unwritten elements gives fill values, so
/// without this check a file of a few kilobytes declaring 2^31 - 1 diameters
/// made jamode allocate and fill 16 GB (measured: `info` still running at
/// 8.6 GB after 60 s). Data in external raw files or mapped from other files
/// (virtual datasets) are refused outright: such a file could make jamode
/// read anything, a pipe that never answers included. Compressed chunks
/// cannot be checked against their uncompressed size; they must at least
/// exist.
void check_storage(const Input& in, hid_t dataset, hid_t type, const std::string& field,
                   const std::vector<hsize_t>& dims) {
  const h5::PropertyList create(H5Dget_create_plist(dataset));
  const H5D_layout_t layout = create ? H5Pget_layout(create.get()) : H5D_LAYOUT_ERROR;
  if (layout == H5D_LAYOUT_ERROR) in.fail_hdf5(field, "has an unreadable storage layout");
  if (layout == H5D_VIRTUAL)
    in.fail(field, "is a virtual dataset (its data are mapped from other files), which jamode "
                   "does not read");
  if (H5Pget_external_count(create.get()) != 0)
    in.fail(field, "keeps its data in external raw files, which jamode does not read");
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;  // at most (2^31)^2: no overflow for rank <= 2
  if (count == 0) return;
  const hsize_t needed = count * H5Tget_size(type);
  const hsize_t stored = H5Dget_storage_size(dataset);
  const bool filtered = layout == H5D_CHUNKED && H5Pget_nfilters(create.get()) > 0;
  if (filtered ? stored == 0 : stored < needed)
    in.fail(field, "has shape " + shape_text(dims) + " but stores " + std::to_string(stored) +
                       " of its " + std::to_string(needed) +
                       " bytes (never written, or damaged)");
}

/// Opens a dataset and checks its type class and shape (k_any matches any
/// length); returns it with its actual extent.
std::pair<h5::Dataset, std::vector<hsize_t>> open_dataset(const Input& in, hid_t group,
                                                          const std::string& name,
                                                          H5T_class_t expected_class,
                                                          const std::vector<hsize_t>& expected) {
  const std::string field = dataset_field(name);
  if (!h5::link_exists(group, name)) in.fail(field, "is missing");
  h5::Dataset dataset(H5Dopen2(group, name.c_str(), dataset_access()));
  if (!dataset) in.fail_hdf5(field, "cannot be opened as a dataset");
  const h5::Datatype type(H5Dget_type(dataset.get()));
  const H5T_class_t cls = type_class(type.get());
  if (cls != expected_class)
    in.fail(field, "has type " + h5::type_class_name(cls) + ", expected " +
                       h5::type_class_name(expected_class));
  const h5::Dataspace space(H5Dget_space(dataset.get()));
  const auto dims = space ? h5::extent(space.get()) : std::nullopt;
  if (!dims) in.fail_hdf5(field, "has an unreadable shape");
  bool matches = dims->size() == expected.size();
  for (std::size_t k = 0; matches && k < expected.size(); ++k)
    matches = expected[k] == k_any || expected[k] == (*dims)[k];
  if (!matches) {
    std::ostringstream want;
    want << '[';
    for (std::size_t k = 0; k < expected.size(); ++k)
      want << (k ? ", " : "")
           << (expected[k] == k_any ? std::string("any") : std::to_string(expected[k]));
    want << ']';
    in.fail(field, "has shape " + shape_text(*dims) + ", expected " + want.str());
  }
  // Disk and contact indices are int32, so no valid dataset is longer.
  for (hsize_t d : *dims)
    if (d > static_cast<hsize_t>(std::numeric_limits<std::int32_t>::max()))
      in.fail(field, "has shape " + shape_text(*dims) + ", too large for a packing");
  check_storage(in, dataset.get(), type.get(), field, *dims);
  return {std::move(dataset), *dims};
}

std::size_t element_count(const std::vector<hsize_t>& dims) {
  std::size_t count = 1;
  for (hsize_t d : dims) count *= static_cast<std::size_t>(d);
  return count;
}

std::string index_text(std::size_t flat, const std::vector<hsize_t>& dims) {
  if (dims.size() == 2)
    return "[" + std::to_string(flat / dims[1]) + ", " + std::to_string(flat % dims[1]) + "]";
  return "[" + std::to_string(flat) + "]";
}

/// A floating-point dataset read as native doubles; every value must be finite.
std::vector<double> read_doubles(const Input& in, hid_t group, const std::string& name,
                                 const std::vector<hsize_t>& expected,
                                 std::vector<hsize_t>* shape = nullptr) {
  auto [dataset, dims] = open_dataset(in, group, name, H5T_FLOAT, expected);
  std::vector<double> values(element_count(dims));
  if (!values.empty() &&
      H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    in.fail_hdf5(dataset_field(name), "cannot be read");
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k]))
      in.fail(dataset_field(name), "holds a non-finite value (" + std::to_string(values[k]) +
                                       ") at " + index_text(k, dims));
  if (shape) *shape = dims;
  return values;
}

/// An integer dataset read as int64 (no clamping for any stored integer width
/// up to 63 bits; unsigned 64-bit values beyond that clamp and fail the
/// caller's range check).
std::vector<std::int64_t> read_integers(const Input& in, hid_t group, const std::string& name,
                                        const std::vector<hsize_t>& expected,
                                        std::vector<hsize_t>* shape = nullptr) {
  auto [dataset, dims] = open_dataset(in, group, name, H5T_INTEGER, expected);
  std::vector<std::int64_t> values(element_count(dims));
  if (!values.empty() &&
      H5Dread(dataset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    in.fail_hdf5(dataset_field(name), "cannot be read");
  if (shape) *shape = dims;
  return values;
}

PackingRecord read_packing(const std::string& path, hid_t group, const std::string& id) {
  const Input in(path, "packing " + quoted(id));
  PackingRecord record;
  record.id = id;
  Packing& p = record.packing;

  p.box.L = read_finite_attribute(in, group, "L");
  p.box.gamma = read_finite_attribute(in, group, "gamma");
  p.mu = read_finite_attribute(in, group, "mu");
  const IntegerValue seed = read_integer_attribute(in, group, "seed");
  if (seed.negative) in.fail(attribute_field("seed"), "is negative (" + integer_text(seed) + ")");
  record.seed = seed.magnitude;
  record.protocol = read_string_attribute(in, group, "protocol");
  record.status = read_string_attribute(in, group, "status");

  std::vector<hsize_t> shape;
  p.diameters = read_doubles(in, group, "diameters", {k_any}, &shape);
  const hsize_t n = shape[0];
  const IntegerValue n_attribute = read_integer_attribute(in, group, "N");
  if (n_attribute.negative || n_attribute.magnitude != n)
    in.fail(attribute_field("N"), "is " + integer_text(n_attribute) +
                                      " but dataset 'diameters' has " + std::to_string(n) +
                                      " entries");

  const std::vector<double> positions = read_doubles(in, group, "positions", {n, 2});
  p.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i) p.positions[i] = {positions[2 * i], positions[2 * i + 1]};
  p.angles = read_doubles(in, group, "angles", {n});

  const std::vector<std::int64_t> pairs =
      read_integers(in, group, "contacts/pairs", {k_any, 2}, &shape);
  const hsize_t n_contacts = shape[0];
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (pairs[k] < 0 || static_cast<hsize_t>(pairs[k]) >= n)
      in.fail(dataset_field("contacts/pairs"),
              "disk index " + std::to_string(pairs[k]) + " at " + index_text(k, {n_contacts, 2}) +
                  " is outside [0, N) with N = " + std::to_string(n));
  const std::vector<double> xi = read_doubles(in, group, "contacts/xi", {n_contacts});
  const std::vector<std::int64_t> sliding =
      read_integers(in, group, "contacts/sliding", {n_contacts});
  p.contacts.resize(n_contacts);
  for (std::size_t c = 0; c < n_contacts; ++c) {
    if (sliding[c] != 0 && sliding[c] != 1)
      in.fail(dataset_field("contacts/sliding"), "holds " + std::to_string(sliding[c]) + " at [" +
                                                     std::to_string(c) +
                                                     "], expected 0 (sticking) or 1 (sliding)");
    p.contacts[c] = Contact{static_cast<std::int32_t>(pairs[2 * c]),
                            static_cast<std::int32_t>(pairs[2 * c + 1]), xi[c], sliding[c] == 1};
  }

  try {
    validate_packing(p);
  } catch (const InputError& e) {
    throw InputError(in.prefix() + e.what());
  }

  // Every other attribute: numbers become scalars, strings labels; anything
  // else (arrays, compounds) is left alone, so newer writers can add fields.
  const auto names = h5::attribute_names(group);
  if (!names) in.fail_hdf5("attributes", "cannot be listed");
  const auto& reserved = reserved_packing_attributes();
  for (const std::string& name : *names) {
    if (reserved.count(name)) continue;
    const h5::Attribute attribute = open_attribute(in, group, name);
    const h5::Datatype type(H5Aget_type(attribute.get()));
    const h5::Dataspace space(H5Aget_space(attribute.get()));
    const H5T_class_t cls = type_class(type.get());
    if (!space || H5Sget_simple_extent_npoints(space.get()) != 1) continue;
    if (cls == H5T_INTEGER || cls == H5T_FLOAT)
      record.scalars[name] = read_number_value(in, attribute.get(), attribute_field(name));
    else if (cls == H5T_STRING)
      record.labels[name] = read_string_value(in, attribute.get(), attribute_field(name));
  }
  return record;
}

/// The version of the superblock at the first HDF5 signature (offset 0, or
/// 512, 1024, ... after a user block), or -1 if there is none to read.
int superblock_version(const std::string& path, std::uintmax_t size) {
  static const char signature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return -1;
  int version = -1;
  for (std::uintmax_t at = 0; version < 0 && at + 9 <= size; at = at == 0 ? 512 : 2 * at) {
    char head[9];
    if (std::fseek(file, static_cast<long>(at), SEEK_SET) != 0 ||
        std::fread(head, 1, sizeof head, file) != sizeof head)
      break;
    if (std::memcmp(head, signature, sizeof signature) == 0)
      version = static_cast<unsigned char>(head[8]);
  }
  std::fclose(file);
  return version;
}

/// Opens a file for reading, turning each way it can fail to open into an
/// InputError that says which: the checks before H5Fopen exist only to give
/// a clearer message than HDF5's, except the superblock version's.
h5::File open_for_reading(const std::string& path, unsigned flags = H5F_ACC_RDONLY) {
  h5::disable_error_printing();
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw InputError(path + ": no such file");
  if (fs::is_directory(status)) throw InputError(path + ": is a directory, not a jamode file");
  // A pipe or a device would make the signature check below wait for data
  // that may never come (measured: `jamode info` on a named pipe hung).
  if (!fs::is_regular_file(status))
    throw InputError(path + ": is not a regular file (a pipe, socket or device), not a jamode file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size == 0) throw InputError(path + ": is empty (0 bytes), not a jamode file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 == 0) throw InputError(path + ": not an HDF5 file (no HDF5 signature)");
  if (is_hdf5 < 0) {
    const std::string reason = h5::error_stack_text();
    throw InputError(path + ": cannot be read" + (reason.empty() ? "" : " (HDF5: " + reason + ")"));
  }
  // HDF5's original file format (superblock versions 0 and 1) has no
  // metadata checksums, so damage in it reaches HDF5's own parsers, which
  // crash on some of it (docs/ROBUSTNESS.md: the fuzzer found such a file
  // within seconds). jamode writes the 1.8 format (version 2), in which HDF5
  // checks every object header and index before it decodes it.
  const int superblock = superblock_version(path, ec ? 0 : size);
  if (superblock == 0 || superblock == 1)
    throw InputError(path + ": is in HDF5's original file format (superblock version " +
                     std::to_string(superblock) +
                     "), whose metadata have no checksums, so damage in it cannot be told from "
                     "data; jamode reads the 1.8 format or newer, which it writes (h5repack "
                     "--low=1 converts a file)");
  const h5::PropertyList access = h5::file_access_properties();
  h5::File file(access ? H5Fopen(path.c_str(), flags, access.get()) : H5I_INVALID_HID);
  // A writer killed by SIGKILL can leave its lock for a moment after its
  // parent has reaped it (Linux may release the last reference to a dying
  // process's file from a work queue): measured, a read right after
  // `timeout -s KILL` returned failed on the lock in 2 of 2 runs. So a lock
  // conflict is retried for up to a second before it is reported.
  for (int attempt = 0; !file && attempt < 40; ++attempt) {
    if (h5::error_stack_text().find("unable to lock file") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    file = h5::File(H5Fopen(path.c_str(), flags, access.get()));
  }
  if (!file) {
    const std::string reason = h5::error_stack_text();
    // HDF5 1.10 locks a file while a writer has it open: a run in progress.
    if (reason.find("unable to lock file") != std::string::npos)
      throw InputError(path + ": is open for writing by another process (a run in progress?); "
                              "it can be read when that run ends, or now with the environment "
                              "variable HDF5_USE_FILE_LOCKING=FALSE (HDF5: " + reason + ")");
    throw InputError(path + ": cannot be opened as HDF5 (truncated or damaged?)" +
                     (reason.empty() ? "" : " (HDF5: " + reason + ")"));
  }
  return file;
}

/// Checks and reads the root attributes.
FileHeader read_root(const std::string& path, hid_t file) {
  const Input in(path, "root group");
  const htri_t has_format = H5Aexists(file, "format");
  // An error is not an absence: a root object header that fails its checksum
  // was reported as "not a jamode file" before.
  if (has_format < 0)
    in.fail_hdf5(attribute_field("format"), "cannot be looked up (damaged file?)");
  if (has_format == 0)
    throw InputError(path + ": not a jamode file (root attribute 'format' is missing)");
  FileHeader header;
  header.format = read_string_attribute(in, file, "format");
  if (header.format != k_format_name)
    throw InputError(path + ": not a jamode file (root attribute 'format' is '" + header.format +
                     "', expected 'jamode')");
  const IntegerValue v = read_integer_attribute(in, file, "format_version");
  if (v.negative || v.magnitude < 1 || v.magnitude > static_cast<std::uint64_t>(format_version))
    in.fail(attribute_field("format_version"),
            "unsupported value " + integer_text(v) + " (jamode " + version +
                " reads format versions 1 to " + std::to_string(format_version) + ")");
  header.format_version = static_cast<int>(v.magnitude);
  header.jamode_version = read_string_attribute(in, file, "jamode_version");
  header.command_line = read_string_attribute(in, file, "command_line");

  const Input top(path, "");
  if (!h5::link_exists(file, "parameters")) top.fail("group '/parameters'", "is missing");
  const h5::Group parameters(H5Gopen2(file, "parameters", group_access()));
  if (!parameters) top.fail_hdf5("group '/parameters'", "cannot be opened");
  const Input pin(path, "group '/parameters'");
  const auto names = h5::attribute_names(parameters.get());
  if (!names) pin.fail_hdf5("attributes", "cannot be listed");
  for (const std::string& name : *names)
    header.parameters[name] = read_string_attribute(pin, parameters.get(), name);
  return header;
}

}  // namespace

// ------------------------------------------------------------------ writer

struct PackingWriter::Impl {
  std::string target;     ///< the path the user asked for
  std::string file_path;  ///< where HDF5 writes: target, or the temporary in atomic mode
  WriteMode mode = WriteMode::atomic;
  // Declared before the objects in it, so it is destroyed after them.
  h5::File file;
  h5::Group packings;
  h5::Dataset summary;
  std::set<std::string> ids;
  /// Removed when Impl goes away: the temporary until commit() succeeds, or
  /// a file created by a constructor that then failed.
  std::string remove_on_destruction;

  ~Impl() {
    summary.reset();
    packings.reset();
    file.reset();
    if (!remove_on_destruction.empty()) std::remove(remove_on_destruction.c_str());
  }

  std::string next_id() const {
    for (std::size_t index = ids.size();; ++index) {
      char name[32];
      std::snprintf(name, sizeof name, "%06zu", index);
      if (!ids.count(name)) return name;
    }
  }

  void create(const FileHeader& header, unsigned flags) {
    const Output out(target);
    const h5::PropertyList access = h5::file_access_properties();
    if (!access) out.fail("(file access properties)");
    file = h5::File(H5Fcreate(file_path.c_str(), flags, H5P_DEFAULT, access.get()));
    if (!file) out.fail(file_path == target ? "the file" : "the temporary file " + file_path);
    remove_on_destruction = file_path;
    write_root(out, file.get(), header);
    open_groups(Input(target, ""));
    // On disk complete from the start: a run killed before its first record
    // leaves a valid file with no packings (append mode resumes from it).
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) out.fail("(flush after creation)");
  }

  void open_existing() {
    file = open_for_reading(target, H5F_ACC_RDWR);
    read_root(target, file.get());
    const Input in(target, "");
    open_groups(in);
    const auto names = h5::link_names(packings.get());
    if (!names) in.fail_hdf5("group '/packings'", "cannot be listed");
    ids.insert(names->begin(), names->end());
  }

  void open_groups(const Input& in) {
    if (!h5::link_exists(file.get(), "packings")) in.fail("group '/packings'", "is missing");
    packings = h5::Group(H5Gopen2(file.get(), "packings", group_access()));
    if (!packings) in.fail_hdf5("group '/packings'", "cannot be opened");
    if (!h5::link_exists(file.get(), "summary")) in.fail("dataset '/summary'", "is missing");
    summary = h5::Dataset(H5Dopen2(file.get(), "summary", dataset_access()));
    if (!summary) in.fail_hdf5("dataset '/summary'", "cannot be opened");
    const h5::Datatype type(H5Dget_type(summary.get()));
    if (type_class(type.get()) != H5T_COMPOUND)
      in.fail("dataset '/summary'", "is not a compound table");
  }
};

PackingWriter::PackingWriter(const std::string& path, const FileHeader& header, WriteMode mode)
    : impl_(std::make_unique<Impl>()) {
  h5::disable_error_printing();
  Impl& w = *impl_;
  w.target = path;
  w.mode = mode;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status)) throw OutputError(path + ": is a directory");
  if (fs::exists(status) && !fs::is_regular_file(status))
    throw OutputError(path + ": is not a regular file (a pipe, socket or device)");

  if (mode == WriteMode::atomic) {
    w.file_path = path + ".partial-" + std::to_string(static_cast<long>(getpid()));
    w.create(header, H5F_ACC_TRUNC);  // the temporary stays marked for removal until commit()
  } else if (fs::exists(status)) {
    w.file_path = path;
    w.open_existing();
  } else {
    w.file_path = path;
    w.create(header, H5F_ACC_EXCL);
    w.remove_on_destruction.clear();  // fully created: from here on it is the user's file
  }
}

PackingWriter::~PackingWriter() = default;

void PackingWriter::write(const PackingRecord& record, const ModelParams& model) {
  Impl& w = *impl_;
  const Output out(w.target);
  if (!w.file) out.reject("cannot write a packing: the writer was already committed");
  const std::string id = record.id.empty() ? w.next_id() : record.id;
  check_id(out, id);
  if (w.ids.count(id)) out.reject("packing " + quoted(id) + " already exists in the file");
  check_extra_names(out, id, record);
  try {
    validate_packing(record.packing);
  } catch (const InputError& e) {
    out.reject("packing " + quoted(id) + ": cannot write an " + e.what());
  }

  const ForceEvaluation forces = evaluate_forces(record.packing, model);
  const Measurements m = measure(record.packing, model);
  const std::string where = "/packings/" + id;
  h5::Group group(H5Gcreate2(w.packings.get(), id.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!group) out.fail("group " + where);
  try {
    write_packing_group(out, group.get(), where, record, model, forces, m);
    group.reset();
    append_summary_row(out, w.summary.get(), summary_row(id, record, m));
  } catch (...) {
    group.reset();
    H5Ldelete(w.packings.get(), id.c_str(), H5P_DEFAULT);  // best effort: no partial group
    throw;
  }
  w.ids.insert(id);
  if (H5Fflush(w.file.get(), H5F_SCOPE_GLOBAL) < 0) out.fail("(flush after packing " + id + ")");
}

std::vector<std::string> PackingWriter::ids() const {
  return {impl_->ids.begin(), impl_->ids.end()};
}

void PackingWriter::commit() {
  Impl& w = *impl_;
  if (!w.file) return;
  const Output out(w.target);
  w.summary.reset();
  w.packings.reset();
  if (w.file.close() < 0) out.fail("the file (closing it)");
  if (w.mode != WriteMode::atomic) return;
  if (std::rename(w.file_path.c_str(), w.target.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    w.remove_on_destruction.clear();  // keep the data the run produced
    out.reject("cannot move the finished file into place (" + reason + "); its data are in " +
               w.file_path);
  }
  w.remove_on_destruction.clear();
}

// ------------------------------------------------------------------ reader

FileHeader read_header(const std::string& path) {
  const h5::File file = open_for_reading(path);
  return read_root(path, file.get());
}

std::vector<PackingRecord> read_packings(const std::string& path) {
  const h5::File file = open_for_reading(path);
  read_root(path, file.get());
  const Input in(path, "");
  if (!h5::link_exists(file.get(), "packings")) in.fail("group '/packings'", "is missing");
  const h5::Group packings(H5Gopen2(file.get(), "packings", group_access()));
  if (!packings) in.fail_hdf5("group '/packings'", "cannot be opened");
  const auto names = h5::link_names(packings.get());
  if (!names) in.fail_hdf5("group '/packings'", "cannot be listed");
  std::vector<PackingRecord> records;
  records.reserve(names->size());
  for (const std::string& id : *names) {
    const h5::Group group(H5Gopen2(packings.get(), id.c_str(), group_access()));
    if (!group) Input(path, "packing " + quoted(id)).fail_hdf5("/packings/" + id, "is not a group");
    records.push_back(read_packing(path, group.get(), id));
  }
  return records;
}

bool is_jamode_file(const std::string& path) {
  try {
    const h5::File file = open_for_reading(path);
    return H5Aexists(file.get(), "format") > 0 &&
           read_string_attribute(Input(path, ""), file.get(), "format") == k_format_name;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace jamode
