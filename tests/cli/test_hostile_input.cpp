// Hostile input files and output paths given to every command that reads a
// packing file (info, analyze, compare, nullspace, draw, relax, --protocol A
// and B): missing, a directory, empty, text, random bytes, truncated at
// several lengths, corrupted metadata, foreign HDF5, wrong schema (missing
// groups and datasets, wrong type or shape), other format versions, NaN and
// Inf in the state, absurd sizes. Each must end with exit status 2 and a
// message naming the file and the problem, within a time bound, leaving no
// output file. docs/ROBUSTNESS.md lists the cases and what jamode says.
//
// The commands run as child processes of the real binary (not in-process
// like the other CLI tests), so that a crash or a hang fails this test
// instead of taking the test runner down, and the time bound is enforced
// by killing the child.
#include <fcntl.h>
#include <hdf5.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "analysis/jammed_fixtures.hpp"
#include "jamode/core/random.hpp"
#include "jamode/io/packing_file.hpp"
#include "support.hpp"

extern char** environ;

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

namespace fs = std::filesystem;

/// Seconds a command on a bad file may take. Each of them fails in
/// milliseconds; the bound is loose for sanitizer builds and a loaded
/// machine, and tight enough to catch a hang or a run that starts working on
/// garbage.
constexpr double k_time_bound_seconds = 60.0;

struct Child {
  int code = -1;   ///< exit status, or -1 if killed by a signal
  int signal = 0;  ///< the signal that ended it
  bool timed_out = false;
  double seconds = 0;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs the jamode binary with `args` in a child process, killed after
/// k_time_bound_seconds.
Child run_jamode(const std::vector<std::string>& args) {
  // Per process: ctest runs this file's test cases as separate processes,
  // in parallel under -j, and a shared name let one read the other's stderr.
  const std::string tag = std::to_string(getpid());
  const std::string out_path = test::temp_path("hostile_child_" + tag + ".out");
  const std::string err_path = test::temp_path("hostile_child_" + tag + ".err");
  std::vector<std::string> all = {JAMODE_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  pid_t pid = 0;
  const auto start = std::chrono::steady_clock::now();
  const int spawned = posix_spawn(&pid, JAMODE_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(spawned == 0);
  Child c;
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    // FAIL, not REQUIRE: an assertion inside this polling loop was counted
    // once per 5 ms poll, so the test's assertion count varied with timing.
    if (done < 0) FAIL("waitpid failed: " << std::strerror(errno));
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (done == pid) break;
    if (c.seconds > k_time_bound_seconds) {
      c.timed_out = true;
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(status)) c.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) c.signal = WTERMSIG(status);
  c.out = slurp(out_path);
  c.err = slurp(err_path);
  return c;
}

/// True if a `<path>.partial-*` temporary was left beside `path`.
bool leftovers_beside(const std::string& path) {
  const fs::path folder = fs::path(path).parent_path();
  const std::string stem = fs::path(path).filename().string() + ".partial";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().filename().string().rfind(stem, 0) == 0) return true;
  return false;
}

// ---- making files ------------------------------------------------------------

/// Minimal owner for ids the test opens itself.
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

/// A file of one jammed packing (N = 16, mu = 0.1; real contacts, some
/// sliding), labelled as written by `protocol`, so that protocol A (shear)
/// or B (compress) accepts it as a source.
std::string jammed_file(const std::string& name, const std::string& protocol) {
  const std::string path = test::temp_path(name);
  FileHeader header;
  header.command_line = "test";
  header.parameters = {{"protocol", protocol}};
  PackingWriter w(path, header, WriteMode::atomic);
  PackingRecord r;
  r.id = "000001";
  r.seed = 1;
  r.packing = test::jammed_frictional_n16();
  r.protocol = protocol;
  r.status = "jammed_certified";
  w.write(r);
  w.commit();
  return path;
}

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  REQUIRE(out);
}

/// A copy of `good` changed with the HDF5 C API, as another tool would.
void modified_copy(const std::string& good, const std::string& path,
                   const std::function<void(hid_t)>& change) {
  fs::copy_file(good, path, fs::copy_options::overwrite_existing);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Id file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  change(file);
}

const char* const k_packing = "packings/000001";

/// Deletes and re-creates an attribute. (Rewriting one in place with H5Awrite
/// fails in HDF5 1.10.8 once a group keeps its attributes in dense storage,
/// as packing groups do: "unable to modify record in v2 B-tree".)
void replace_attribute(hid_t file, const char* object, const char* name, hid_t type,
                       const void* value) {
  Id group(H5Oopen(file, object, H5P_DEFAULT), H5Oclose);
  H5Adelete(group, name);
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attribute(H5Acreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  REQUIRE(H5Awrite(attribute, type, value) >= 0);
}

void set_double_attribute(hid_t file, const char* object, const char* name, double value) {
  replace_attribute(file, object, name, H5T_NATIVE_DOUBLE, &value);
}

void replace_string_attribute(hid_t file, const char* object, const char* name,
                              const std::string& value) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, value.size() + 1);
  replace_attribute(file, object, name, type, value.c_str());
}

/// Sets element `index` of a floating-point dataset (flat index).
void set_element(hid_t file, const std::string& dataset_path, hsize_t index, double value) {
  Id dataset(H5Dopen2(file, dataset_path.c_str(), H5P_DEFAULT), H5Dclose);
  Id space(H5Dget_space(dataset), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  REQUIRE(n > static_cast<hssize_t>(index));
  std::vector<double> values(static_cast<std::size_t>(n));
  REQUIRE(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
  values[index] = value;
  REQUIRE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
}

/// Replaces a dataset by one of another type and shape, written from
/// `data` (nullptr: never written, so HDF5 allocates nothing).
void replace_dataset(hid_t file, const std::string& name, hid_t type,
                     const std::vector<hsize_t>& dims, const void* data) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0)
    REQUIRE(H5Ldelete(file, name.c_str(), H5P_DEFAULT) >= 0);
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id dataset(H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (data) REQUIRE(H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0);
}

/// Offsets of every occurrence of `tag` in `bytes`.
std::vector<std::size_t> find_all(const std::vector<char>& bytes, const std::string& tag) {
  std::vector<std::size_t> at;
  for (auto it = bytes.begin();
       (it = std::search(it, bytes.end(), tag.begin(), tag.end())) != bytes.end(); ++it)
    at.push_back(static_cast<std::size_t>(it - bytes.begin()));
  return at;
}

struct Hostile {
  std::string what;  ///< description, for the failure message and the doc table
  std::string path;
  std::string problem;  ///< what the message must say besides the path
  /// Run as a child process of the real binary: inputs that hung or
  /// exhausted memory before they were guarded against, and one of each
  /// kind of damage. The rest run in-process (test::jamode_cli), a
  /// millisecond each instead of 50 ms for a process start.
  bool child = false;
};

/// Every hostile input file, made from `good` (one packing, id 000001, with
/// contacts; labelled as `protocol` wrote it).
std::vector<Hostile> hostile_files(const std::string& good, const std::string& tag) {
  std::vector<Hostile> h;
  auto path = [&](const std::string& name) {
    return test::temp_path("hostile_" + tag + "_" + name);
  };
  const std::vector<char> bytes = bytes_of(good);

  h.push_back({"nonexistent path", path("missing.h5"), "no such file"});
  {
    const std::string dir = path("dir.h5");
    fs::remove_all(dir);
    fs::create_directory(dir);
    h.push_back({"a directory", dir, "is a directory"});
  }
  {
    const std::string p = path("empty.h5");
    write_bytes(p, {});
    h.push_back({"empty file (0 bytes)", p, "empty"});
  }
  {
    const std::string p = path("text.h5");
    std::ofstream(p) << "positions\n0.5 0.5\n1.5 2.5\n";
    h.push_back({"text file", p, "not an HDF5 file"});
  }
  {
    const std::string p = path("random.h5");
    Random rng(7);
    std::vector<char> junk(4096);
    // Through unsigned char: a double of 128 or more converted straight to
    // (signed) char is undefined (UBSan float-cast-overflow found it here).
    for (auto& b : junk) b = static_cast<char>(static_cast<unsigned char>(rng.uniform() * 256));
    write_bytes(p, junk);
    h.push_back({"4096 random bytes", p, "not an HDF5 file"});
  }
  {
    // The signature, then garbage where the superblock belongs.
    const std::string p = path("signature_only.h5");
    std::vector<char> b(bytes.begin(), bytes.begin() + 8);
    b.resize(2048, '\x5a');
    write_bytes(p, b);
    h.push_back({"HDF5 signature followed by garbage", p, "truncated or damaged"});
  }
  for (const std::size_t keep :
       {std::size_t{4}, std::size_t{8}, std::size_t{100}, std::size_t{1024}, bytes.size() / 4,
        bytes.size() / 2, bytes.size() - 1}) {
    const std::string p = path("cut_" + std::to_string(keep) + ".h5");
    write_bytes(p, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(keep)));
    h.push_back(
        {"truncated to " + std::to_string(keep) + " of " + std::to_string(bytes.size()) + " bytes",
         p, keep < 8 ? "not an HDF5 file" : "truncated or damaged", keep == bytes.size() / 2});
  }
  {
    const std::string p = path("bad_superblock.h5");
    std::vector<char> b = bytes;
    for (std::size_t k = 8; k < 24; ++k) b[k] = static_cast<char>(~b[k]);
    write_bytes(p, b);
    h.push_back({"superblock bytes 8-23 inverted", p, "truncated or damaged"});
  }
  {
    // Every object header of the 1.8 format starts with "OHDR" and ends in a
    // checksum; one byte changed inside each must be caught.
    const std::string p = path("bad_headers.h5");
    std::vector<char> b = bytes;
    const auto headers = find_all(b, "OHDR");
    REQUIRE(headers.size() > 5);
    for (std::size_t at : headers) b[at + 6] = static_cast<char>(b[at + 6] ^ 0x10);
    write_bytes(p, b);
    h.push_back(
        {"one byte changed in each object header (" + std::to_string(headers.size()) + " headers)",
         p, "damaged", true});
  }
  {
    // The same data in HDF5's original format, as h5repack writes it by
    // default: no metadata checksums, so refused before HDF5 parses it.
    const std::string p = path("original_format.h5");
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    {
      Id in(H5Fopen(good.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
      Id out(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      for (const char* name : {"parameters", "packings", "summary"})
        REQUIRE(H5Ocopy(in, name, out, name, H5P_DEFAULT, H5P_DEFAULT) >= 0);
    }
    h.push_back({"the same data in HDF5's original format (superblock version 0)", p,
                 "original file format"});
  }
  // A damaged file of that format that the fuzzer found, on which HDF5
  // 1.10.8 itself crashed (tests/fuzz/findings/README.md).
  h.push_back({"the fuzzer's damaged file in the original format (HDF5 crashed on it)",
               std::string(JAMODE_FUZZ_FINDINGS) + "/original-format-H5A__close.h5",
               "original file format", true});

  auto modified = [&](const std::string& what, const std::string& name, const std::string& problem,
                      const std::function<void(hid_t)>& change, bool child = false) {
    const std::string p = path(name);
    INFO("making " << what);
    modified_copy(good, p, change);
    h.push_back({what, p, problem, child});
  };
  modified("HDF5 file of another program (no 'format' attribute)", "foreign.h5",
           "not a jamode file", [](hid_t f) { REQUIRE(H5Adelete(f, "format") >= 0); });
  modified("format = \"other\"", "format_other.h5", "not a jamode file",
           [](hid_t f) { replace_string_attribute(f, "/", "format", "other"); });
  modified("format_version = 2 (newer)", "version_2.h5", "format_version", [](hid_t f) {
    const int v = 2;
    replace_attribute(f, "/", "format_version", H5T_NATIVE_INT, &v);
  });
  modified("format_version = 0", "version_0.h5", "format_version", [](hid_t f) {
    const int v = 0;
    replace_attribute(f, "/", "format_version", H5T_NATIVE_INT, &v);
  });
  modified("format_version = -1", "version_neg.h5", "format_version", [](hid_t f) {
    const int v = -1;
    replace_attribute(f, "/", "format_version", H5T_NATIVE_INT, &v);
  });
  modified("format_version a string \"1\"", "version_text.h5", "format_version",
           [](hid_t f) { replace_string_attribute(f, "/", "format_version", "1"); });
  modified("format_version a float 1.0", "version_float.h5", "format_version", [](hid_t f) {
    const double v = 1.0;
    replace_attribute(f, "/", "format_version", H5T_NATIVE_DOUBLE, &v);
  });
  modified("no /parameters group", "no_parameters.h5", "'/parameters'",
           [](hid_t f) { REQUIRE(H5Ldelete(f, "parameters", H5P_DEFAULT) >= 0); });
  modified("no /packings group", "no_packings.h5", "'/packings'",
           [](hid_t f) { REQUIRE(H5Ldelete(f, "packings", H5P_DEFAULT) >= 0); });
  modified("/packings a dataset, not a group", "packings_dataset.h5", "'/packings'", [](hid_t f) {
    REQUIRE(H5Ldelete(f, "packings", H5P_DEFAULT) >= 0);
    const double v[2] = {1, 2};
    replace_dataset(f, "stand_in", H5T_NATIVE_DOUBLE, {2}, v);
    REQUIRE(H5Lmove(f, "stand_in", f, "packings", H5P_DEFAULT, H5P_DEFAULT) >= 0);
  });
  modified("a packing that is a dataset, not a group", "packing_dataset.h5", "000001", [](hid_t f) {
    REQUIRE(H5Ldelete(f, k_packing, H5P_DEFAULT) >= 0);
    const double v[2] = {1, 2};
    replace_dataset(f, k_packing, H5T_NATIVE_DOUBLE, {2}, v);
  });
  modified("a packing link that dangles (soft link)", "packing_dangling.h5", "000001", [](hid_t f) {
    REQUIRE(H5Ldelete(f, k_packing, H5P_DEFAULT) >= 0);
    REQUIRE(H5Lcreate_soft("/nowhere", f, k_packing, H5P_DEFAULT, H5P_DEFAULT) >= 0);
  });
  modified("dataset 'positions' missing", "no_positions.h5", "'positions'",
           [](hid_t f) { REQUIRE(H5Ldelete(f, "packings/000001/positions", H5P_DEFAULT) >= 0); });
  modified("group 'contacts' missing", "no_contacts.h5", "'contacts/pairs'",
           [](hid_t f) { REQUIRE(H5Ldelete(f, "packings/000001/contacts", H5P_DEFAULT) >= 0); });
  modified("attribute 'L' missing", "no_L.h5", "'L'", [](hid_t f) {
    Id g(H5Gopen2(f, k_packing, H5P_DEFAULT), H5Gclose);
    REQUIRE(H5Adelete(g, "L") >= 0);
  });
  modified("'positions' of shape [16, 3]", "positions_shape.h5", "shape [16, 3]", [](hid_t f) {
    std::vector<double> v(48, 0.5);
    replace_dataset(f, "packings/000001/positions", H5T_NATIVE_DOUBLE, {16, 3}, v.data());
  });
  modified("'positions' of shape [32] (flattened)", "positions_flat.h5", "shape [32]", [](hid_t f) {
    std::vector<double> v(32, 0.5);
    replace_dataset(f, "packings/000001/positions", H5T_NATIVE_DOUBLE, {32}, v.data());
  });
  modified("'positions' of integers", "positions_int.h5", "type integer", [](hid_t f) {
    std::vector<int> v(32, 1);
    replace_dataset(f, "packings/000001/positions", H5T_NATIVE_INT, {16, 2}, v.data());
  });
  modified("'diameters' of strings", "diameters_text.h5", "type string", [](hid_t f) {
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type, 4);
    std::vector<char> v(16 * 4, 'x');
    replace_dataset(f, "packings/000001/diameters", type, {16}, v.data());
  });
  modified("'diameters' with 15 entries but N = 16", "diameters_short.h5", "'N'", [](hid_t f) {
    std::vector<double> v(15, 1.0);
    replace_dataset(f, "packings/000001/diameters", H5T_NATIVE_DOUBLE, {15}, v.data());
  });
  modified("'contacts/pairs' of floats", "pairs_float.h5", "type float", [](hid_t f) {
    Id d(H5Dopen2(f, "packings/000001/contacts/pairs", H5P_DEFAULT), H5Dclose);
    Id s(H5Dget_space(d), H5Sclose);
    hsize_t dims[2];
    H5Sget_simple_extent_dims(s, dims, nullptr);
    std::vector<double> v(dims[0] * 2, 0.0);
    replace_dataset(f, "packings/000001/contacts/pairs", H5T_NATIVE_DOUBLE, {dims[0], 2}, v.data());
  });
  modified("'contacts/pairs' index 99 with N = 16", "pairs_range.h5", "outside [0, N)",
           [](hid_t f) {
             Id d(H5Dopen2(f, "packings/000001/contacts/pairs", H5P_DEFAULT), H5Dclose);
             Id s(H5Dget_space(d), H5Sclose);
             hsize_t dims[2];
             H5Sget_simple_extent_dims(s, dims, nullptr);
             std::vector<int> v(dims[0] * 2);
             H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
             v[1] = 99;
             REQUIRE(H5Dwrite(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
           });
  modified("'contacts/sliding' holding 7", "sliding_7.h5", "'contacts/sliding'", [](hid_t f) {
    Id d(H5Dopen2(f, "packings/000001/contacts/sliding", H5P_DEFAULT), H5Dclose);
    Id s(H5Dget_space(d), H5Sclose);
    std::vector<unsigned char> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)), 7);
    REQUIRE(H5Dwrite(d, H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  modified(
      "NaN in 'positions'", "nan_position.h5", "non-finite",
      [&](hid_t f) { set_element(f, "packings/000001/positions", 7, nan); }, true);
  modified("+Inf in 'positions'", "inf_position.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/positions", 4, inf); });
  modified("NaN in 'diameters' (a radius)", "nan_diameter.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/diameters", 3, nan); });
  modified("-Inf in 'diameters'", "inf_diameter.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/diameters", 3, -inf); });
  modified("negative diameter", "negative_diameter.h5", "diameter 3",
           [&](hid_t f) { set_element(f, "packings/000001/diameters", 3, -1.0); });
  modified("NaN in 'angles'", "nan_angle.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/angles", 0, nan); });
  modified("NaN in 'contacts/xi'", "nan_xi.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/contacts/xi", 0, nan); });
  modified("Inf in 'contacts/xi'", "inf_xi.h5", "non-finite",
           [&](hid_t f) { set_element(f, "packings/000001/contacts/xi", 1, inf); });
  modified("box side L = NaN", "nan_L.h5", "'L'",
           [&](hid_t f) { set_double_attribute(f, k_packing, "L", nan); });
  modified("box side L = +Inf", "inf_L.h5", "'L'",
           [&](hid_t f) { set_double_attribute(f, k_packing, "L", inf); });
  modified("box side L = 0", "zero_L.h5", "box side L",
           [&](hid_t f) { set_double_attribute(f, k_packing, "L", 0.0); });
  modified("box side L = -4.7", "negative_L.h5", "box side L",
           [&](hid_t f) { set_double_attribute(f, k_packing, "L", -4.7); });
  modified("shear strain gamma = NaN", "nan_gamma.h5", "'gamma'",
           [&](hid_t f) { set_double_attribute(f, k_packing, "gamma", nan); });
  modified("shear strain gamma = -Inf", "inf_gamma.h5", "'gamma'",
           [&](hid_t f) { set_double_attribute(f, k_packing, "gamma", -inf); });
  modified("mu = NaN", "nan_mu.h5", "'mu'",
           [&](hid_t f) { set_double_attribute(f, k_packing, "mu", nan); });
  modified("mu = -0.1", "negative_mu.h5", "mu must be finite and >= 0",
           [&](hid_t f) { set_double_attribute(f, k_packing, "mu", -0.1); });
  modified("box side L = 1e300 (finite)", "huge_L.h5", "double precision cannot resolve",
           [&](hid_t f) { set_double_attribute(f, k_packing, "L", 1e300); });
  modified("every diameter 1e-300 (finite)", "tiny_diameters.h5", "double precision cannot resolve",
           [&](hid_t f) {
             for (hsize_t i = 0; i < 16; ++i)
               set_element(f, "packings/000001/diameters", i, 1e-300);
           });
  modified("shear strain gamma = 1e300 (finite)", "huge_gamma.h5",
           "double precision cannot resolve",
           [&](hid_t f) { set_double_attribute(f, k_packing, "gamma", 1e300); });
  modified(
      "'diameters' declaring 2^31 - 1 entries it does not store", "huge_declared.h5", "'diameters'",
      [](hid_t f) {
        replace_dataset(f, "packings/000001/diameters", H5T_IEEE_F64LE, {2147483647u}, nullptr);
        const std::int64_t n = 2147483647;
        replace_attribute(f, k_packing, "N", H5T_NATIVE_INT64, &n);
      },
      true);
  {
    // A named pipe (and a link to one): opening it to look for the HDF5
    // signature would wait for a writer that never comes.
    const std::string fifo = path("fifo.h5");
    fs::remove(fifo);
    REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
    h.push_back({"a named pipe", fifo, "not a regular file", true});
    const std::string link = path("link_to_fifo.h5");
    fs::remove(link);
    fs::create_symlink(fifo, link);
    h.push_back({"a symbolic link to a named pipe", link, "not a regular file", true});
  }
  const std::string pipe = h.back().path;  // temp_path() would remove the pipe
  modified("/packings an external link into another file", "external_link.h5", "external link",
           [&](hid_t f) {
             REQUIRE(H5Ldelete(f, "packings", H5P_DEFAULT) >= 0);
             REQUIRE(H5Lcreate_external(good.c_str(), "/packings", f, "packings", H5P_DEFAULT,
                                        H5P_DEFAULT) >= 0);
           });
  modified(
      "a packing a soft link to an external link into a named pipe", "external_fifo.h5",
      "external link",
      [&](hid_t f) {
        REQUIRE(H5Lcreate_external(pipe.c_str(), "/packings/000001", f, "elsewhere", H5P_DEFAULT,
                                   H5P_DEFAULT) >= 0);
        REQUIRE(H5Ldelete(f, k_packing, H5P_DEFAULT) >= 0);
        REQUIRE(H5Lcreate_soft("/elsewhere", f, k_packing, H5P_DEFAULT, H5P_DEFAULT) >= 0);
      },
      true);
  modified(
      "'angles' stored in an external raw file (a named pipe)", "external_storage.h5",
      "external raw files",
      [&](hid_t f) {
        REQUIRE(H5Ldelete(f, "packings/000001/angles", H5P_DEFAULT) >= 0);
        Id create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
        REQUIRE(H5Pset_external(create, pipe.c_str(), 0, 16 * 8) >= 0);
        const hsize_t n = 16;
        Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
        Id d(H5Dcreate2(f, "packings/000001/angles", H5T_IEEE_F64LE, space, H5P_DEFAULT, create,
                        H5P_DEFAULT),
             H5Dclose);
      },
      true);
  modified("'positions' a virtual dataset mapped from another file", "virtual.h5",
           "virtual dataset", [&](hid_t f) {
             REQUIRE(H5Ldelete(f, "packings/000001/positions", H5P_DEFAULT) >= 0);
             const hsize_t dims[2] = {16, 2};
             Id space(H5Screate_simple(2, dims, nullptr), H5Sclose);
             Id create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
             REQUIRE(H5Pset_virtual(create, space, good.c_str(), "/packings/000001/positions",
                                    space) >= 0);
             Id d(H5Dcreate2(f, "packings/000001/positions", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                             create, H5P_DEFAULT),
                  H5Dclose);
           });
  return h;
}

/// Every command that reads a packing file, with `file` as its input (and
/// `good`, a valid file, where a second one is needed); outputs go to `out`.
std::vector<std::vector<std::string>> readers_of(const std::string& file, const std::string& good,
                                                 const std::string& out) {
  return {
      {"info", file},
      {"analyze", file},
      {"compare", file, good},
      {"compare", good, file},
      {"nullspace", file, "--samples", "20"},
      {"draw", file, "--out", out + ".svg"},
      {"relax", "--input", file, "--out", out + ".h5"},
      {"--protocol", "A", "--input", file, "--out", out + ".h5", "--quiet"},
      {"--protocol", "B", "--input", file, "--out", out + ".h5", "--quiet"},
  };
}

/// Runs a command in-process, timed like a child (a hang would hold up the
/// test until ctest's timeout instead of the bound; the inputs that hung
/// before they were guarded against run as children).
Child run_in_process(const std::vector<std::string>& args) {
  const auto start = std::chrono::steady_clock::now();
  const test::CliRun r = test::jamode_cli(args);
  Child c;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.timed_out = c.seconds > k_time_bound_seconds;
  c.code = r.code;
  c.out = r.out;
  c.err = r.err;
  // Every HDF5 object jamode opened on the way to the error was closed
  // (LeakSanitizer cannot see an id left open: HDF5 frees it at exit).
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  return c;
}

void check_refused(const std::vector<std::string>& command, bool child, const std::string& names,
                   const std::string& problem, const std::vector<std::string>& outputs) {
  const Child c = child ? run_jamode(command) : run_in_process(command);
  INFO("command: jamode " << Catch::rangeToString(command) << "\nexit " << c.code << ", signal "
                          << c.signal << ", " << c.seconds << " s\nstderr: " << c.err);
  CHECK_FALSE(c.timed_out);
  CHECK(c.signal == 0);
  CHECK(c.code == 2);
  CHECK_THAT(c.err, Contains(names));
  CHECK_THAT(c.err, Contains(problem));
  CHECK(c.out.empty());
  for (const auto& o : outputs) {
    CHECK_FALSE(fs::exists(o));
    CHECK_FALSE(leftovers_beside(o));
  }
}

}  // namespace

TEST_CASE(
    "every reading command refuses every hostile input file with exit 2 - in bounded time - "
    "writing nothing",
    "[cli][hostile]") {
  // One good source per protocol that reads files: A starts from shear-jammed
  // packings, B from compression-jammed ones, so each hostile file is made
  // from a source its command would otherwise accept.
  for (const std::string protocol : {"shear", "compress"}) {
    const std::string good = jammed_file("hostile_good_" + protocol + ".h5", protocol);
    const std::string out = test::temp_path("hostile_out_" + protocol);
    for (const Hostile& h : hostile_files(good, protocol)) {
      INFO("input: " << h.what);
      for (const auto& command : readers_of(h.path, good, out)) {
        // A reads only shear files and B only compression files: the other
        // protocol's pass covers the other one.
        if (command[0] == "--protocol" && (command[1] == "A") != (protocol == "shear")) continue;
        if (command[0] != "--protocol" && protocol != "shear") continue;
        check_refused(command, h.child, h.path, h.problem, {out + ".svg", out + ".h5"});
      }
    }
  }
}

TEST_CASE("unwritable output paths exit 2 naming the path - nothing is written", "[cli][hostile]") {
  const std::string shear = jammed_file("hostile_src_shear.h5", "shear");
  const std::string compress = jammed_file("hostile_src_compress.h5", "compress");
  const std::string folder = test::temp_path("hostile_outputs");
  fs::remove_all(folder);
  fs::create_directory(folder);
  const std::string a_file = test::temp_path("hostile_plain_file");
  { std::ofstream(a_file) << "a file, not a folder\n"; }

  struct Target {
    std::string what;
    std::string path;
    std::string problem;
  };
  std::vector<Target> targets = {
      {"in a folder that does not exist", folder + "/no/such/folder/out", "does not exist"},
      {"an existing directory", folder, "is a directory"},
      {"below a regular file", a_file + "/out", "not a directory"},
  };
  // A named pipe in place of the output: with --overwrite an atomic write
  // used to rename its result over the pipe (and --protocol removed it
  // first); a device (as root) would have been replaced the same way.
  const std::string pipe = test::temp_path("hostile_output_pipe");
  REQUIRE(mkfifo(pipe.c_str(), 0600) == 0);
  targets.push_back({"a named pipe", pipe, "not a regular file"});
  const bool root = geteuid() == 0;  // root writes into read-only folders anyway
  const std::string locked = folder + "/read_only";
  if (!root) {
    fs::create_directory(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
    targets.push_back({"in a read-only folder", locked + "/out", "not writable"});
  }
  for (const Target& t : targets) {
    INFO("output " << t.what << ": " << t.path);
    const bool exact = t.path == folder || t.path == pipe;  // the path itself, no suffix
    const std::string h5 = exact ? t.path : t.path + ".h5";
    const std::string svg = exact ? t.path : t.path + ".svg";
    const std::vector<std::vector<std::string>> commands = {
        // --overwrite everywhere: it must not make any of these writable.
        {"draw", shear, "--out", svg, "--overwrite"},
        {"relax", "--input", shear, "--out", h5, "--overwrite"},
        {"--protocol", "A", "--input", shear, "--out", h5, "--quiet", "--overwrite"},
        {"--protocol", "B", "--input", compress, "--out", h5, "--quiet", "--overwrite"},
        {"--protocol", "compress", "--N", "16", "--out", h5, "--quiet", "--overwrite"},
        {"generate", "--N", "8", "--phi", "0.5", "--seed", "1", "--out", h5, "--overwrite"},
    };
    for (const auto& command : commands) {
      const Child c = run_jamode(command);
      INFO("command: jamode " << Catch::rangeToString(command) << "\nexit " << c.code << ", "
                              << c.seconds << " s\nstderr: " << c.err);
      CHECK_FALSE(c.timed_out);
      CHECK(c.code == 2);
      CHECK_THAT(c.err, Contains(t.path));
      CHECK_THAT(c.err, Contains(t.problem));
      if (!exact) {
        CHECK_FALSE(fs::exists(h5));
        CHECK_FALSE(fs::exists(svg));
      }
    }
  }
  for (const auto& e : fs::directory_iterator(folder)) CHECK(e.path() == fs::path(locked));
  if (!root) CHECK(fs::is_empty(locked));
  // --csv folders of analyze, compare and nullspace: one below a regular file
  // cannot be created, and a regular file is not a folder.
  for (const std::string& csv : {a_file + "/csv", a_file}) {
    for (const auto& command : std::vector<std::vector<std::string>>{
             {"analyze", shear, "--csv", csv},
             {"compare", shear, shear, "--csv", csv},
             {"nullspace", shear, "--samples", "20", "--csv", csv}}) {
      const Child c = run_jamode(command);
      INFO("command: jamode " << Catch::rangeToString(command) << "\nstderr: " << c.err);
      CHECK_FALSE(c.timed_out);
      CHECK(c.code == 2);
      CHECK_THAT(c.err, Contains(csv));
      CHECK(c.out.empty());
    }
  }
  CHECK(slurp(a_file) == "a file, not a folder\n");
  CHECK(fs::is_fifo(pipe));  // still the pipe
  if (!root) fs::permissions(locked, fs::perms::owner_all);
}

TEST_CASE("an existing output of another run is refused unless --overwrite - and left unchanged",
          "[cli][hostile]") {
  // Quick runs: N = 16 with the fire backend (a tenth of a second each).
  auto compress = [](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"--protocol", "compress", "--N",    "16",           "--phi0",
                                     "0.5",        "--dphi",   "1e-3",   "--integrator", "fire",
                                     "--out",      out,        "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::jamode_cli(args);
  };
  const std::string run = test::temp_path("hostile_run.h5");
  REQUIRE(compress(run, {}).code == 0);
  const std::vector<char> before = bytes_of(run);

  struct Other {
    std::vector<std::string> args;
    std::string names;
  };
  for (const Other& other : std::vector<Other>{{{"--mu", "0.2"}, "mu = 0.1"},
                                               {{"--force-tol", "1e-7"}, "force_tol = "},
                                               {{"--stop", "paper"}, "stop = strict"}}) {
    const test::CliRun r = compress(run, other.args);
    INFO(Catch::rangeToString(other.args) << ": " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(run) && Contains("other parameters") && Contains(other.names) &&
                          Contains("--overwrite"));
    CHECK(bytes_of(run) == before);
    CHECK_FALSE(leftovers_beside(run));
  }
  // A file of another kind (generate's) at --out is refused the same way.
  const std::string generated = test::temp_path("hostile_generated.h5");
  REQUIRE(
      test::jamode_cli({"generate", "--N", "16", "--phi", "0.5", "--seed", "1", "--out", generated})
          .code == 0);
  const std::vector<char> generated_bytes = bytes_of(generated);
  const test::CliRun foreign = compress(generated, {});
  CHECK(foreign.code == 2);
  CHECK_THAT(foreign.err, Contains(generated) && Contains("(absent)"));
  CHECK(bytes_of(generated) == generated_bytes);

  // --overwrite replaces the run with the new one.
  REQUIRE(compress(run, {"--mu", "0.2", "--overwrite"}).code == 0);
  CHECK(std::stod(read_header(run).parameters.at("mu")) == 0.2);
  CHECK(bytes_of(run) != before);

  // Protocol B: a run from another --input is refused, then replaced.
  const std::string source_copy = test::temp_path("hostile_run_copy.h5");
  fs::copy_file(run, source_copy);
  const std::string b = test::temp_path("hostile_b.h5");
  auto protocol_b = [&](const std::string& input, std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "--protocol",     "B",    "--input", input, "--integrator", "fire", "--delta-gamma", "1e-9",
        "--B-max-strain", "3e-7", "--out",   b,     "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::jamode_cli(args);
  };
  REQUIRE(protocol_b(run, {}).code == 0);
  const std::vector<char> b_before = bytes_of(b);
  const test::CliRun other_input = protocol_b(source_copy, {});
  CHECK(other_input.code == 2);
  CHECK_THAT(other_input.err, Contains("input = " + run));
  CHECK(bytes_of(b) == b_before);
  REQUIRE(protocol_b(source_copy, {"--overwrite"}).code == 0);
  CHECK(read_header(b).parameters.at("input") == source_copy);

  // relax and draw refuse any existing output without --overwrite.
  const std::string relaxed = test::temp_path("hostile_relaxed.h5");
  const std::string svg = test::temp_path("hostile_drawn.svg");
  REQUIRE(
      test::jamode_cli({"relax", "--input", run, "--out", relaxed, "--integrator", "fire"}).code ==
      0);
  REQUIRE(test::jamode_cli({"draw", run, "--out", svg}).code == 0);
  const std::vector<char> relaxed_bytes = bytes_of(relaxed), svg_bytes = bytes_of(svg);
  for (const auto& command : std::vector<std::vector<std::string>>{
           {"relax", "--input", generated, "--out", relaxed, "--integrator", "fire"},
           {"draw", generated, "--out", svg}}) {
    const test::CliRun r = test::jamode_cli(command);
    INFO(Catch::rangeToString(command) << ": " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("already exists") && Contains("--overwrite"));
  }
  CHECK(bytes_of(relaxed) == relaxed_bytes);
  CHECK(bytes_of(svg) == svg_bytes);
  CHECK(test::jamode_cli({"relax", "--input", generated, "--out", relaxed, "--integrator", "fire",
                          "--overwrite"})
            .code == 0);
  CHECK(test::jamode_cli({"draw", generated, "--out", svg, "--overwrite"}).code == 0);
  CHECK(read_header(relaxed).parameters.at("input") == generated);
}
