// jamode-mpi under the MPI launcher (parallel/mpi_ensemble.hpp): an ensemble
// on 2 and on 3 ranks writes the packings of one jamode process bit for bit,
// every rank computing some of them; a rerun under MPI resumes, computing only
// what is missing; bad options and a refused output path give rank 0's
// message once and exit 2, with every rank ending (a launcher timeout turns a
// hang into a failure). Skipped, with a message, when jamode-mpi was not
// built (no MPI at configure time, or JAMODE_MPI=OFF).
#include <catch2/catch.hpp>

#ifndef JAMODE_MPI_BINARY

TEST_CASE("jamode-mpi ensembles (skipped)", "[cli][mpi]") {
  WARN("jamode-mpi not built (configured without MPI or with JAMODE_MPI=OFF): MPI tests skipped");
}

#else

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/io/packing_file.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

struct Launch {
  int code;
  std::string output;  ///< stdout and stderr of every rank and of the launcher
};

/// Runs a shell command, its output captured in `log` (a scratch file).
Launch shell(const std::string& command, const std::string& log) {
  const std::string path = test::temp_path(log);
  const int status = std::system((command + " > " + path + " 2>&1").c_str());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

std::string joined(const std::vector<std::string>& args) {
  std::string s;
  for (const std::string& a : args) s += " " + a;
  return s;
}

/// `jamode-mpi ARGS` on `ranks` ranks. Open MPI refuses to run as root
/// unless told (containers, CI). `timeout` ends a hung launch (exit 124).
Launch mpi_run(int ranks, const std::vector<std::string>& args, const std::string& log) {
  std::string command;
  if (geteuid() == 0) command += "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
  command += "timeout 120 " + std::string(JAMODE_MPIEXEC) + " -n " + std::to_string(ranks) + " " +
             JAMODE_MPI_BINARY + joined(args);
  return shell(command, log);
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

std::map<std::string, PackingRecord> records_of(const std::string& path) {
  std::map<std::string, PackingRecord> m;
  for (PackingRecord& r : read_packings(path)) m[r.id] = std::move(r);
  return m;
}

/// Every packing of `path` is the reference's packing of the same id, bit for
/// bit: the state, the status and labels, and every stored scalar (the
/// solver's counts, phi_J, the certification ...) but the wall time. The
/// forces and measurements in the file are computed from that state.
void check_same_as(const std::string& path, const std::map<std::string, PackingRecord>& reference,
                   const std::vector<std::string>& ids) {
  const auto got = records_of(path);
  std::vector<std::string> got_ids;
  for (const auto& [id, r] : got) got_ids.push_back(id);
  REQUIRE(got_ids == ids);
  for (const auto& [id, x] : got) {
    INFO("packing " << id << " of " << path);
    REQUIRE(reference.count(id));
    const PackingRecord& y = reference.at(id);
    CHECK(x.protocol == y.protocol);
    CHECK(x.seed == y.seed);
    CHECK(x.status == y.status);
    CHECK(x.labels == y.labels);
    const Packing &p = x.packing, &q = y.packing;
    REQUIRE(p.size() == q.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      CHECK(bits(p.diameters[i]) == bits(q.diameters[i]));
      CHECK(bits(p.positions[i].x) == bits(q.positions[i].x));
      CHECK(bits(p.positions[i].y) == bits(q.positions[i].y));
      CHECK(bits(p.angles[i]) == bits(q.angles[i]));
    }
    CHECK(bits(p.box.L) == bits(q.box.L));
    CHECK(bits(p.box.gamma) == bits(q.box.gamma));
    CHECK(bits(p.mu) == bits(q.mu));
    REQUIRE(p.contacts.size() == q.contacts.size());
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      CHECK(p.contacts[c].i == q.contacts[c].i);
      CHECK(p.contacts[c].j == q.contacts[c].j);
      CHECK(bits(p.contacts[c].xi) == bits(q.contacts[c].xi));
      CHECK(p.contacts[c].sliding == q.contacts[c].sliding);
    }
    std::size_t compared = 0;
    for (const auto& [name, v] : y.scalars) {
      if (name == "wall_seconds") continue;
      INFO(name);
      REQUIRE(x.scalars.count(name));
      CHECK(bits(x.scalars.at(name)) == bits(v));
      ++compared;
    }
    CHECK(x.scalars.size() == y.scalars.size());
    CHECK(compared > 20);  // phi_J, the counts, the solver statistics, the certification
  }
}

/// How many packings rank `rank` computed, from the line the writer prints
/// ("4 packings computed on 2 MPI ranks x 1 thread: 2 on rank 0, 2 on rank 1").
int computed_on(const std::string& output, int rank) {
  const std::regex line("(\\d+) on rank " + std::to_string(rank) + "\\b");
  std::smatch m;
  if (!std::regex_search(output, m, line)) return -1;
  return std::stoi(m[1]);
}

/// Small and quick: about 2 s a packing here (coarse steps: more halvings,
/// fewer minimizations, the same code).
const std::vector<std::string> k_ensemble = {"--protocol", "compress", "--N",  "16",     "--phi0",
                                             "0.5",        "--dphi",   "5e-3", "--seed", "2"};

}  // namespace

TEST_CASE(
    "jamode-mpi on 2 and 3 ranks writes the packings of one jamode process bit for bit - and "
    "resumes",
    "[cli][mpi]") {
  // The reference: one jamode process (two threads, the same records as one:
  // test_cli.cpp), seeds 2 ... 5.
  const std::string serial = test::temp_path("mpi_reference.h5");
  const Launch ref = shell(
      std::string(JAMODE_BINARY) +
          joined(plus(k_ensemble, {"--count", "4", "--jobs", "2", "--quiet", "--out", serial})),
      "mpi_reference.log");
  INFO(ref.output);
  REQUIRE(ref.code == 0);
  const auto reference = records_of(serial);
  const std::vector<std::string> all = {"000002", "000003", "000004", "000005"};
  REQUIRE(reference.size() == all.size());

  // Two ranks, two packings each on average: dispatch as slots free up.
  const std::string two = test::temp_path("mpi_two_ranks.h5");
  const Launch r2 = mpi_run(2, plus(k_ensemble, {"--count", "4", "--out", two}), "mpi_two.log");
  INFO(r2.output);
  REQUIRE(r2.code == 0);
  check_same_as(two, reference, all);
  CHECK(read_header(two).parameters == read_header(serial).parameters);
  CHECK_THAT(r2.output, Contains("4 packings computed on 2 MPI ranks x 1 thread:"));
  CHECK(computed_on(r2.output, 0) >= 1);
  CHECK(computed_on(r2.output, 1) >= 1);
  CHECK(computed_on(r2.output, 0) + computed_on(r2.output, 1) == 4);
  // Only rank 0 prints: each packing's line once, and the summary once.
  for (const std::string& id : all) CHECK(occurrences(r2.output, "packing " + id + ":") == 1);
  CHECK(occurrences(r2.output, "jammed: ") == 1);

  // Three ranks, one packing each (rank r is handed task r first).
  const std::string three = test::temp_path("mpi_three_ranks.h5");
  const Launch r3 = mpi_run(3, plus(k_ensemble, {"--count", "3", "--out", three}), "mpi_three.log");
  INFO(r3.output);
  REQUIRE(r3.code == 0);
  check_same_as(three, reference, {"000002", "000003", "000004"});
  for (int rank = 0; rank < 3; ++rank) CHECK(computed_on(r3.output, rank) == 1);

  // Resume under MPI: the three packings made on 3 ranks are kept, the
  // fourth is computed, and the file is the reference.
  const Launch resumed =
      mpi_run(2, plus(k_ensemble, {"--count", "4", "--out", three}), "mpi_resume.log");
  INFO(resumed.output);
  REQUIRE(resumed.code == 0);
  CHECK_THAT(resumed.output, Contains("resuming, 3 of 4 packings already done"));
  CHECK_THAT(resumed.output, Contains("1 packings computed on 2 MPI ranks"));
  CHECK(occurrences(resumed.output, "packing 000005:") == 1);
  CHECK(occurrences(resumed.output, "packing 000002:") == 0);
  check_same_as(three, reference, all);
  const Launch again =
      mpi_run(3, plus(k_ensemble, {"--count", "4", "--out", three}), "mpi_again.log");
  INFO(again.output);
  CHECK(again.code == 0);
  CHECK_THAT(again.output, Contains("resuming, 4 of 4 packings already done"));
  CHECK_THAT(again.output, Contains("0 packings computed on 3 MPI ranks"));
}

TEST_CASE("jamode-mpi refuses bad options and an unwritable output once - exit 2 on every rank",
          "[cli][mpi]") {
  const std::string out = test::temp_path("mpi_bad.h5");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {plus(k_ensemble, {"--count", "0", "--out", out}), "jamode: --count must be >= 1 (got 0)"},
      {plus(k_ensemble, {"--count", "2", "--out", test::temp_path("no_such_folder") + "/x.h5"}),
       "does not exist"},
  };
  for (const Case& c : cases) {
    const Launch r = mpi_run(2, c.args, "mpi_bad.log");
    INFO(r.output);
    CHECK(r.code == 2);  // not 124: no rank was left waiting
    CHECK(occurrences(r.output, c.message) == 1);
    CHECK(occurrences(r.output, "jamode: ") == 1);
    CHECK_FALSE(std::filesystem::exists(out));
  }
}

#endif
