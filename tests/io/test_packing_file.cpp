// Tests of the HDF5 packing file (docs/FORMAT.md): bit-exact round trips,
// the derived data written beside the state, the /summary table, append and
// atomic modes, and every kind of bad input becoming an InputError that names
// the file, packing and field.
//
// The bad files are made with the HDF5 C API directly, the way another tool
// (or a damaged disk) would produce them, so jamode's reader is not trusted
// to check its own writer.
#include <catch2/catch.hpp>

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/version.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

namespace {

using namespace jamode;
using Catch::Matchers::Contains;

std::uint64_t bits(double x) {
  std::uint64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Minimal owner for ids opened by the tests themselves.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) { REQUIRE(id_ >= 0); }
  ~Id() { close_(id_); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

FileHeader test_header() {
  FileHeader h;
  h.command_line = "jamode test --seed 7";
  h.parameters = {{"N", "24"}, {"mu", "0.5"}, {"protocol", "compress"}};
  return h;
}

/// A random packing with some contacts sliding exactly on the Coulomb cone.
PackingRecord test_record(std::uint64_t seed, int n_disks = 24, double mu = 0.5,
                          double gamma = 0.137) {
  PackingRecord r;
  r.packing = test::random_packing(n_disks, 0.86, seed, mu, gamma);
  const ModelParams model;
  const ForceEvaluation e = evaluate_forces(r.packing, model);
  for (std::size_t c = 0; c < r.packing.contacts.size(); c += 3) {
    Contact& k = r.packing.contacts[c];
    k.sliding = true;
    k.xi = std::copysign(mu * e.contacts[c].force.fn / model.k_tangential, k.xi);
  }
  r.seed = seed * 1000003u + 0xfedcba9876543210ull;  // exercises all 64 bits
  r.protocol = "compress";
  r.status = "certified";
  r.scalars = {{"phi_J", 0.8412345678901234},
               {"dphi", 1e-300},
               {"negative_zero", -0.0},
               {"not_a_number", std::numeric_limits<double>::quiet_NaN()}};
  r.labels = {{"stop_rule", "strict"}, {"note", "\xCF\x86_J (UTF-8)"}};
  return r;
}

void write_file(const std::string& path, const std::vector<PackingRecord>& records) {
  PackingWriter writer(path, test_header(), WriteMode::atomic);
  for (const auto& r : records) writer.write(r);
  writer.commit();
}

void require_same_state(const PackingRecord& a, const PackingRecord& b) {
  const Packing& p = a.packing;
  const Packing& q = b.packing;
  REQUIRE(p.size() == q.size());
  CHECK(bits(p.box.L) == bits(q.box.L));
  CHECK(bits(p.box.gamma) == bits(q.box.gamma));
  CHECK(bits(p.mu) == bits(q.mu));
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(bits(p.positions[i].x) == bits(q.positions[i].x));
    CHECK(bits(p.positions[i].y) == bits(q.positions[i].y));
    CHECK(bits(p.diameters[i]) == bits(q.diameters[i]));
    CHECK(bits(p.angles[i]) == bits(q.angles[i]));
  }
  REQUIRE(p.contacts.size() == q.contacts.size());
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    CHECK(p.contacts[c].i == q.contacts[c].i);
    CHECK(p.contacts[c].j == q.contacts[c].j);
    CHECK(bits(p.contacts[c].xi) == bits(q.contacts[c].xi));
    CHECK(p.contacts[c].sliding == q.contacts[c].sliding);
  }
  CHECK(a.seed == b.seed);
  CHECK(a.protocol == b.protocol);
  CHECK(a.status == b.status);
  REQUIRE(a.scalars.size() == b.scalars.size());
  for (const auto& [name, value] : a.scalars) {
    REQUIRE(b.scalars.count(name) == 1);
    CHECK(bits(value) == bits(b.scalars.at(name)));
  }
  CHECK(a.labels == b.labels);
}

std::vector<double> read_dataset(hid_t file, const std::string& name,
                                 std::vector<hsize_t>* dims = nullptr) {
  Id dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Id space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> shape(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, shape.data(), nullptr);
  std::size_t count = 1;
  for (hsize_t d : shape) count *= d;
  std::vector<double> values(count);
  if (count > 0)
    REQUIRE(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
  if (dims) *dims = shape;
  return values;
}

double read_double_attribute(hid_t object, const char* name) {
  Id attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  double value = 0;
  REQUIRE(H5Aread(attribute, H5T_NATIVE_DOUBLE, &value) >= 0);
  return value;
}

/// Opens a file with the C API for a test to damage it.
void modify(const std::string& path, const std::function<void(hid_t)>& change) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Id file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  change(file);
}

void replace_dataset(hid_t file, const char* name, hid_t type, std::vector<hsize_t> dims,
                     const void* data) {
  REQUIRE(H5Ldelete(file, name, H5P_DEFAULT) >= 0);
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id dataset(H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  REQUIRE(H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0);
}

/// The message of the InputError `read` throws; fails the test if it throws
/// nothing or something else.
std::string input_error(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("expected InputError, got another exception: " << e.what());
  }
  FAIL("expected InputError, nothing was thrown");
  return {};
}

bool temporaries_left(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string stem = fs::path(path).filename().string() + ".partial-";
  for (const auto& entry : fs::directory_iterator(fs::path(path).parent_path()))
    if (entry.path().filename().string().rfind(stem, 0) == 0) return true;
  return false;
}

}  // namespace

TEST_CASE("a packing written and read back is identical bit for bit", "[io]") {
  const std::string path = test::temp_path("io_round_trip.h5");
  PackingRecord record = test_record(11);
  REQUIRE(record.packing.contacts.size() > 5);
  write_file(path, {record});

  const FileHeader header = read_header(path);
  CHECK(header.format == "jamode");
  CHECK(header.format_version == jamode::format_version);
  CHECK(header.jamode_version == jamode::version);
  CHECK(header.command_line == test_header().command_line);
  CHECK(header.parameters == test_header().parameters);

  const auto records = read_packings(path);
  REQUIRE(records.size() == 1);
  CHECK(records[0].id == "000000");
  require_same_state(record, records[0]);
  CHECK(is_jamode_file(path));

  SECTION("a record read back can be written again unchanged") {
    const std::string copy = test::temp_path("io_round_trip_copy.h5");
    write_file(copy, records);
    const auto again = read_packings(copy);
    REQUIRE(again.size() == 1);
    require_same_state(record, again[0]);
  }
}

TEST_CASE("derived data are the force field's and measure()'s values", "[io]") {
  const std::string path = test::temp_path("io_derived.h5");
  const PackingRecord record = test_record(12);
  write_file(path, {record});
  const ModelParams model;
  const ForceEvaluation e = evaluate_forces(record.packing, model);
  const Measurements m = measure(record.packing, model);

  Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Id group(H5Gopen2(file, "packings/000000", H5P_DEFAULT), H5Gclose);
  const std::size_t n = record.packing.size();
  const std::size_t nc = record.packing.contacts.size();
  std::vector<hsize_t> dims;
  const auto forces = read_dataset(group, "forces", &dims);
  CHECK(dims == std::vector<hsize_t>{n, 2});
  const auto torques = read_dataset(group, "torques");
  for (std::size_t i = 0; i < n; ++i) {
    CHECK(bits(forces[2 * i]) == bits(e.forces[i].x));
    CHECK(bits(forces[2 * i + 1]) == bits(e.forces[i].y));
    CHECK(bits(torques[i]) == bits(e.torques[i]));
  }
  const auto fn = read_dataset(group, "contacts/fn");
  const auto ft = read_dataset(group, "contacts/ft");
  const auto mobility = read_dataset(group, "contacts/mobility");
  for (std::size_t c = 0; c < nc; ++c) {
    CHECK(bits(fn[c]) == bits(e.contacts[c].force.fn));
    // ft is the tangential force on i along t, -Kt xi (exact: one multiplication).
    CHECK(bits(ft[c]) == bits(-model.k_tangential * record.packing.contacts[c].xi));
    CHECK(bits(mobility[c]) == bits(m.mobility[c]));
  }
  const auto stress = read_dataset(group, "stress", &dims);
  CHECK(dims == std::vector<hsize_t>{2, 2});
  CHECK(bits(stress[0]) == bits(m.stress.xx));
  CHECK(bits(stress[1]) == bits(m.stress.xy));  // row a = x, column b = y
  CHECK(bits(stress[2]) == bits(m.stress.yx));
  CHECK(bits(stress[3]) == bits(m.stress.yy));
  CHECK(bits(read_double_attribute(group, "P")) == bits(m.pressure));
  CHECK(bits(read_double_attribute(group, "z")) == bits(m.z));
  CHECK(bits(read_double_attribute(group, "U_per_N")) == bits(m.energy_per_disk));
  CHECK(read_double_attribute(group, "N_prime") == m.n_nonrattlers);
  CHECK(read_double_attribute(group, "n_sliding") == m.n_sliding);
  CHECK(m.n_sliding > 0);
  const auto rattler = read_dataset(group, "rattler");
  for (std::size_t i = 0; i < n; ++i) CHECK((rattler[i] == 1.0) == m.rattler[i]);
}

TEST_CASE("a packing without contacts round-trips with empty contact datasets", "[io]") {
  const std::string path = test::temp_path("io_no_contacts.h5");
  PackingRecord record = test_record(13, 8);
  record.packing.contacts.clear();
  write_file(path, {record});

  const auto records = read_packings(path);
  REQUIRE(records.size() == 1);
  require_same_state(record, records[0]);
  CHECK(records[0].packing.contacts.empty());

  Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  std::vector<hsize_t> dims;
  read_dataset(file, "packings/000000/contacts/xi", &dims);
  CHECK(dims == std::vector<hsize_t>{0});
  Id pairs(H5Dopen2(file, "packings/000000/contacts/pairs", H5P_DEFAULT), H5Dclose);
  Id space(H5Dget_space(pairs), H5Sclose);
  hsize_t pair_dims[2] = {9, 9};
  REQUIRE(H5Sget_simple_extent_ndims(space) == 2);
  H5Sget_simple_extent_dims(space, pair_dims, nullptr);
  CHECK(pair_dims[0] == 0);
  CHECK(pair_dims[1] == 2);
}

namespace {

struct SummaryCheck {
  char id[64];
  std::int32_t N;
  double z;
  double pressure;
};

std::vector<SummaryCheck> read_summary(const std::string& path) {
  Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Id summary(H5Dopen2(file, "summary", H5P_DEFAULT), H5Dclose);
  Id space(H5Dget_space(summary), H5Sclose);
  hsize_t rows = 0;
  REQUIRE(H5Sget_simple_extent_ndims(space) == 1);
  H5Sget_simple_extent_dims(space, &rows, nullptr);
  // A memory type with only some of the fields: HDF5 matches them by name.
  Id text(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(text, 64);
  H5Tset_cset(text, H5T_CSET_UTF8);  // HDF5 does not convert between ASCII and UTF-8
  Id type(H5Tcreate(H5T_COMPOUND, sizeof(SummaryCheck)), H5Tclose);
  H5Tinsert(type, "id", offsetof(SummaryCheck, id), text);
  H5Tinsert(type, "N", offsetof(SummaryCheck, N), H5T_NATIVE_INT32);
  H5Tinsert(type, "z", offsetof(SummaryCheck, z), H5T_NATIVE_DOUBLE);
  H5Tinsert(type, "pressure", offsetof(SummaryCheck, pressure), H5T_NATIVE_DOUBLE);
  std::vector<SummaryCheck> table(rows);
  if (rows > 0) REQUIRE(H5Dread(summary, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, table.data()) >= 0);
  return table;
}

}  // namespace

TEST_CASE("several packings in one file, each with a /summary row", "[io]") {
  const std::string path = test::temp_path("io_several.h5");
  std::vector<PackingRecord> records = {test_record(21, 16), test_record(22, 24),
                                        test_record(23, 32)};
  records[1].id = "custom-id";
  write_file(path, records);

  const auto back = read_packings(path);
  REQUIRE(back.size() == 3);
  // Name order: the auto ids are the record's index when it was written.
  CHECK(back[0].id == "000000");
  CHECK(back[1].id == "000002");
  CHECK(back[2].id == "custom-id");
  require_same_state(records[0], back[0]);
  require_same_state(records[2], back[1]);
  require_same_state(records[1], back[2]);

  const auto table = read_summary(path);
  REQUIRE(table.size() == 3);
  const char* expected_ids[] = {"000000", "custom-id", "000002"};
  for (std::size_t k = 0; k < 3; ++k) {
    const Measurements m = measure(records[k].packing);
    CHECK(std::string(table[k].id) == expected_ids[k]);
    CHECK(table[k].N == static_cast<std::int32_t>(records[k].packing.size()));
    CHECK(bits(table[k].z) == bits(m.z));
    CHECK(bits(table[k].pressure) == bits(m.pressure));
  }
}

TEST_CASE("append mode adds packings to an existing file across writers", "[io]") {
  const std::string path = test::temp_path("io_append.h5");
  {
    PackingWriter writer(path, test_header(), WriteMode::append);
    writer.write(test_record(31));
    writer.write(test_record(32));
    // Flushed after each record: readable while the writer is still open.
    CHECK(read_packings(path).size() == 2);
    writer.commit();
  }
  FileHeader other = test_header();
  other.command_line = "a second run";
  PackingWriter writer(path, other, WriteMode::append);
  CHECK(writer.ids() == std::vector<std::string>{"000000", "000001"});
  writer.write(test_record(33));
  CHECK(writer.ids() == std::vector<std::string>{"000000", "000001", "000002"});

  PackingRecord duplicate = test_record(34);
  duplicate.id = "000001";
  CHECK_THROWS_AS(writer.write(duplicate), Error);
  CHECK_THROWS_WITH(writer.write(duplicate), Contains("000001") && Contains("already exists"));
  writer.commit();
  CHECK_THROWS_AS(writer.write(test_record(35)), OutputError);

  const auto records = read_packings(path);
  REQUIRE(records.size() == 3);
  require_same_state(test_record(33), records[2]);
  CHECK(read_header(path).command_line == test_header().command_line);  // the file's own
  CHECK(read_summary(path).size() == 3);
}

TEST_CASE("atomic mode leaves a file only after commit", "[io]") {
  namespace fs = std::filesystem;
  const std::string path = test::temp_path("io_atomic.h5");
  {
    PackingWriter writer(path, test_header(), WriteMode::atomic);
    writer.write(test_record(41));
    CHECK_FALSE(fs::exists(path));
    CHECK(temporaries_left(path));
  }
  CHECK_FALSE(fs::exists(path));
  CHECK_FALSE(temporaries_left(path));

  {
    PackingWriter writer(path, test_header(), WriteMode::atomic);
    writer.write(test_record(42));
    writer.commit();
    writer.commit();  // a second commit does nothing
  }
  CHECK(fs::exists(path));
  CHECK_FALSE(temporaries_left(path));
  CHECK(read_packings(path).size() == 1);

  SECTION("a committed atomic file replaces the old one") {
    PackingWriter writer(path, test_header(), WriteMode::atomic);
    writer.write(test_record(43));
    writer.write(test_record(44));
    CHECK(read_packings(path).size() == 1);
    writer.commit();
    CHECK(read_packings(path).size() == 2);
  }
}

TEST_CASE("the writer rejects bad ids, reserved names and invalid packings", "[io]") {
  const std::string path = test::temp_path("io_reject.h5");
  PackingWriter writer(path, test_header(), WriteMode::atomic);
  PackingRecord r = test_record(51);
  r.id = "a/b";
  CHECK_THROWS_AS(writer.write(r), OutputError);
  r.id = "";
  r.scalars["U"] = 1.0;
  CHECK_THROWS_WITH(writer.write(r), Contains("'U'") && Contains("schema attribute"));
  r.scalars.erase("U");
  r.packing.positions[3].x = std::nan("");
  CHECK_THROWS_WITH(writer.write(r), Contains("position 3"));
  // Nothing half-written stayed behind: the next record gets id 000000.
  writer.write(test_record(52));
  CHECK(writer.ids() == std::vector<std::string>{"000000"});
}

TEST_CASE("attributes written by other tools (h5py defaults) are read", "[io]") {
  const std::string path = test::temp_path("io_foreign.h5");
  write_file(path, {test_record(55)});
  modify(path, [](hid_t file) {
    Id group(H5Gopen2(file, "packings/000000", H5P_DEFAULT), H5Gclose);
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    // A variable-length ASCII string, as h5py writes a Python str.
    Id vlen(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(vlen, H5T_VARIABLE);
    REQUIRE(H5Adelete(group, "protocol") >= 0);
    const char* protocol = "shear";
    Id a(H5Acreate2(group, "protocol", vlen, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    REQUIRE(H5Awrite(a, vlen, &protocol) >= 0);
    // A 64-bit integer, as h5py writes a Python int.
    const std::int64_t steps = 123456789;
    Id b(H5Acreate2(group, "n_steps", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    REQUIRE(H5Awrite(b, H5T_NATIVE_INT64, &steps) >= 0);
  });
  const auto records = read_packings(path);
  REQUIRE(records.size() == 1);
  CHECK(records[0].protocol == "shear");
  CHECK(records[0].scalars.at("n_steps") == 123456789.0);
  CHECK(records[0].labels.at("stop_rule") == "strict");
}

TEST_CASE("bad input files throw InputError naming the problem", "[io]") {
  namespace fs = std::filesystem;
  const std::string good = test::temp_path("io_good.h5");
  write_file(good, {test_record(61)});

  SECTION("missing file") {
    const std::string path = test::temp_path("io_missing.h5");
    const std::string what = input_error([&] { read_packings(path); });
    CHECK_THAT(what, Contains(path) && Contains("no such file"));
    CHECK_FALSE(is_jamode_file(path));
  }
  SECTION("empty file") {
    const std::string path = test::temp_path("io_empty.h5");
    std::ofstream(path).close();
    CHECK_THAT(input_error([&] { read_header(path); }), Contains(path) && Contains("empty"));
    CHECK_FALSE(is_jamode_file(path));
  }
  SECTION("truncated copy of a good file") {
    const std::string path = test::temp_path("io_truncated.h5");
    fs::copy_file(good, path);
    fs::resize_file(path, fs::file_size(good) / 2);
    CHECK_THAT(input_error([&] { read_packings(path); }), Contains(path) && Contains("truncated"));
    CHECK_FALSE(is_jamode_file(path));
  }
  SECTION("text file") {
    const std::string path = test::temp_path("io_text.h5");
    std::ofstream(path) << "positions: 1 2 3\n";
    CHECK_THAT(input_error([&] { read_packings(path); }),
               Contains(path) && Contains("not an HDF5 file"));
    CHECK_FALSE(is_jamode_file(path));
    // Append mode refuses to touch it.
    try {
      PackingWriter writer(path, test_header(), WriteMode::append);
      FAIL("append mode accepted a text file");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Contains("not an HDF5 file"));
    }
  }
  SECTION("HDF5 file without the format attribute") {
    const std::string path = test::temp_path("io_no_format.h5");
    {
      // In the 1.8 format, as jamode writes (the default is the original one).
      Id access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
      REQUIRE(H5Pset_libver_bounds(access, H5F_LIBVER_V18, H5F_LIBVER_LATEST) >= 0);
      Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access), H5Fclose);
    }
    CHECK_THAT(input_error([&] { read_header(path); }),
               Contains("not a jamode file") && Contains("'format'"));
    CHECK_FALSE(is_jamode_file(path));
    CHECK_THROWS_AS(PackingWriter(path, test_header(), WriteMode::append), InputError);
  }
  SECTION("HDF5's original file format (no metadata checksums)") {
    // HDF5's default for a new file: superblock version 0.
    const std::string path = test::temp_path("io_original_format.h5");
    { Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose); }
    CHECK_THAT(input_error([&] { read_packings(path); }),
               Contains(path) && Contains("original file format (superblock version 0)") &&
                   Contains("h5repack --low=1"));
    CHECK_FALSE(is_jamode_file(path));
    CHECK_THROWS_AS(PackingWriter(path, test_header(), WriteMode::append), InputError);
  }
  SECTION("format attribute of another program") {
    modify(good, [](hid_t file) {
      H5Adelete(file, "format");
      Id type(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(type, 6);
      Id space(H5Screate(H5S_SCALAR), H5Sclose);
      Id attribute(H5Acreate2(file, "format", type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
      REQUIRE(H5Awrite(attribute, type, "other") >= 0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("not a jamode file") && Contains("'other'"));
  }
  SECTION("format_version newer than this build") {
    modify(good, [](hid_t file) {
      const int newer = jamode::format_version + 1;
      Id attribute(H5Aopen(file, "format_version", H5P_DEFAULT), H5Aclose);
      REQUIRE(H5Awrite(attribute, H5T_NATIVE_INT, &newer) >= 0);
    });
    CHECK_THAT(input_error([&] { read_header(good); }),
               Contains(good) && Contains("format_version") && Contains("unsupported"));
  }
  SECTION("dataset of the wrong shape") {
    modify(good, [](hid_t file) {
      std::vector<double> wide(24 * 3, 0.5);
      replace_dataset(file, "packings/000000/positions", H5T_NATIVE_DOUBLE, {24, 3}, wide.data());
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("packing '000000'") && Contains("'positions'") &&
                   Contains("shape [24, 3], expected [24, 2]"));
  }
  SECTION("dataset of the wrong type") {
    modify(good, [](hid_t file) {
      std::vector<hsize_t> dims(1);
      read_dataset(file, "packings/000000/contacts/sliding", &dims);
      std::vector<double> values(dims[0], 0.0);
      replace_dataset(file, "packings/000000/contacts/sliding", H5T_NATIVE_DOUBLE, dims,
                      values.data());
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("'contacts/sliding'") && Contains("type float"));
  }
  SECTION("missing dataset") {
    modify(good, [](hid_t file) {
      REQUIRE(H5Ldelete(file, "packings/000000/contacts/xi", H5P_DEFAULT) >= 0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("packing '000000'") && Contains("'contacts/xi'") && Contains("missing"));
  }
  SECTION("missing contacts group") {
    modify(good, [](hid_t file) {
      REQUIRE(H5Ldelete(file, "packings/000000/contacts", H5P_DEFAULT) >= 0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("'contacts/pairs'") && Contains("missing"));
  }
  SECTION("NaN in positions") {
    modify(good, [](hid_t file) {
      std::vector<hsize_t> dims;
      auto positions = read_dataset(file, "packings/000000/positions", &dims);
      positions[2 * 5 + 1] = std::numeric_limits<double>::quiet_NaN();
      Id dataset(H5Dopen2(file, "packings/000000/positions", H5P_DEFAULT), H5Dclose);
      REQUIRE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                       positions.data()) >= 0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains(good) && Contains("packing '000000'") && Contains("'positions'") &&
                   Contains("non-finite") && Contains("[5, 1]"));
  }
  SECTION("position outside the box") {
    modify(good, [](hid_t file) {
      Id group(H5Gopen2(file, "packings/000000", H5P_DEFAULT), H5Gclose);
      Id attribute(H5Aopen(group, "L", H5P_DEFAULT), H5Aclose);
      const double tiny = 0.5;
      REQUIRE(H5Awrite(attribute, H5T_NATIVE_DOUBLE, &tiny) >= 0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("packing '000000'") && Contains("outside [0, L)"));
  }
  SECTION("contact index out of range") {
    modify(good, [](hid_t file) {
      Id dataset(H5Dopen2(file, "packings/000000/contacts/pairs", H5P_DEFAULT), H5Dclose);
      Id space(H5Dget_space(dataset), H5Sclose);
      hsize_t dims[2];
      H5Sget_simple_extent_dims(space, dims, nullptr);
      std::vector<std::int32_t> pairs(dims[0] * 2);
      H5Dread(dataset, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, pairs.data());
      pairs[1] = 1000;
      REQUIRE(H5Dwrite(dataset, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, pairs.data()) >=
              0);
    });
    CHECK_THAT(input_error([&] { read_packings(good); }),
               Contains("'contacts/pairs'") && Contains("1000"));
  }
}
