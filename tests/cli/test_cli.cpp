// The command line: help, the generate/info/draw round trip, and every kind of
// bad input giving a message that names the problem, exit code 2 and no
// partial output file.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <cmath>
#include <cstdlib>
#include <map>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/random.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/io/record_bytes.hpp"

#include "support.hpp"
#include "jamode/cli/cli.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

using Run = test::CliRun;
using test::jamode_cli;

bool exists(const std::string& path) { return std::filesystem::exists(path); }

bool leftovers_beside(const std::string& path) {
  const auto folder = std::filesystem::path(path).parent_path();
  const auto stem = std::filesystem::path(path).filename().string();
  for (const auto& e : std::filesystem::directory_iterator(folder))
    if (e.path().filename().string().rfind(stem + ".partial", 0) == 0) return true;
  return false;
}

}  // namespace

TEST_CASE("help documents the commands and the exit codes", "[cli]") {
  const Run r = jamode_cli({"--help"});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("generate") && Contains("info") && Contains("draw"));
  CHECK_THAT(r.out, Contains("Exit codes"));
  const Run g = jamode_cli({"generate", "--help"});
  CHECK(g.code == 0);
  CHECK_THAT(g.out, Contains("--placement") && Contains("--phi") && Contains("--seed"));
}

TEST_CASE("generate - info and draw work together", "[cli]") {
  const std::string h5 = test::temp_path("cli_ok.h5");
  const std::string svg = test::temp_path("cli_ok.svg");
  Run r = jamode_cli({"generate", "--N", "32", "--phi", "0.86", "--seed", "4", "--out", h5});
  REQUIRE(r.code == 0);
  REQUIRE(exists(h5));
  r = jamode_cli({"info", h5});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("phi") && Contains("0.86") && Contains("sigma_hat_xy"));
  r = jamode_cli({"info", "--json", h5});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("\"z\": ") && Contains("\"seed\": 4"));
  r = jamode_cli({"draw", h5, "--out", svg});
  CHECK(r.code == 0);
  CHECK(exists(svg));
  // Refuses to clobber without --overwrite; accepts with it.
  r = jamode_cli({"generate", "--N", "32", "--phi", "0.86", "--seed", "4", "--out", h5});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("already exists"));
  r = jamode_cli(
      {"generate", "--N", "32", "--phi", "0.86", "--seed", "4", "--out", h5, "--overwrite"});
  CHECK(r.code == 0);
}

TEST_CASE("bad generate options exit 2 - name the problem and write nothing", "[cli]") {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"--N", "7", "--phi", "0.5", "--seed", "1"}, "N must be even"},
      {{"--N", "-8", "--phi", "0.5", "--seed", "1"}, "N must be at least 2"},
      {{"--N", "abc", "--phi", "0.5", "--seed", "1"}, "--N"},
      {{"--N", "16", "--phi", "1.5", "--seed", "1"}, "phi must lie in (0, 1)"},
      {{"--N", "16", "--phi", "0", "--seed", "1"}, "phi must lie in (0, 1)"},
      {{"--N", "16", "--phi", "nan", "--seed", "1"}, "phi"},
      {{"--N", "16", "--phi", "0.5", "--seed", "1", "--mu", "-1"}, "mu must be finite and >= 0"},
      {{"--N", "16", "--phi", "0.5", "--seed", "1", "--placement", "grid"}, "--placement"},
      {{"--N", "16", "--phi", "0.9", "--seed", "1", "--placement", "rsa"},
       "random sequential addition"},
      {{"--phi", "0.5", "--seed", "1"}, "--N"},
  };
  for (const auto& c : cases) {
    const std::string h5 = test::temp_path("cli_bad.h5");
    auto args = c.args;
    args.insert(args.begin(), "generate");
    args.push_back("--out");
    args.push_back(h5);
    const Run r = jamode_cli(args);
    INFO("args: " << Catch::rangeToString(args) << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(c.message));
    CHECK_FALSE(exists(h5));
    CHECK_FALSE(leftovers_beside(h5));
  }
}

TEST_CASE("an unwritable output path exits 2 and names the path", "[cli]") {
  const std::string missing_dir = std::string(JAMODE_TEST_TMP) + "/no/such/dir/out.h5";
  Run r = jamode_cli({"generate", "--N", "16", "--phi", "0.5", "--seed", "1", "--out",
                      missing_dir});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("no/such/dir"));
  r = jamode_cli({"generate", "--N", "16", "--phi", "0.5", "--seed", "1", "--out",
                  std::string(JAMODE_TEST_TMP)});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("is a directory"));
}

TEST_CASE("a file locked by a running writer is reported as such - exit 2", "[cli]") {
  // HDF5 1.10 locks a file while a writer has it open (a protocol run in
  // progress); a reader then fails to open it. The message must say so
  // rather than call the file damaged. The lock is taken here with flock(),
  // as HDF5's own writer takes it.
  const std::string h5 = test::temp_path("cli_locked.h5");
  std::filesystem::remove(h5);
  REQUIRE(jamode_cli({"generate", "--N", "8", "--phi", "0.5", "--seed", "1", "--placement", "rsa",
                      "--out", h5})
              .code == 0);
  const int fd = ::open(h5.c_str(), O_RDWR);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  const Run locked = jamode_cli({"info", h5});
  CHECK(locked.code == 2);
  CHECK_THAT(locked.err, Contains("open for writing by another process"));
  CHECK_THAT(locked.err, Contains("HDF5_USE_FILE_LOCKING"));
  ::flock(fd, LOCK_UN);
  ::close(fd);
  CHECK(jamode_cli({"info", h5}).code == 0);  // readable once released
}

TEST_CASE("missing - empty - truncated and foreign input files exit 2", "[cli]") {
  const std::string good = test::temp_path("cli_good.h5");
  REQUIRE(jamode_cli({"generate", "--N", "16", "--phi", "0.86", "--seed", "2", "--out", good})
              .code == 0);
  const std::string empty = test::temp_path("cli_empty.h5");
  std::ofstream(empty).close();
  const std::string text = test::temp_path("cli_text.h5");
  std::ofstream(text) << "positions 1 2 3\n";
  const std::string truncated = test::temp_path("cli_truncated.h5");
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string missing = test::temp_path("cli_missing.h5");
  for (const std::string& f : {missing, empty, text, truncated}) {
    for (const auto& cmd : std::vector<std::vector<std::string>>{
             {"info", f}, {"draw", f, "--out", test::temp_path("cli_bad.svg")}}) {
      const Run r = jamode_cli(cmd);
      INFO("command: " << Catch::rangeToString(cmd) << "\nstderr: " << r.err);
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Contains(f));
      CHECK(r.out.empty());
    }
    CHECK_FALSE(exists(test::temp_path("cli_bad.svg")));
  }
}

TEST_CASE("unknown subcommands and options exit 2", "[cli]") {
  CHECK(jamode_cli({"frobnicate"}).code == 2);
  CHECK(jamode_cli({"info", "--bogus", "x.h5"}).code == 2);
  CHECK(jamode_cli({}).code == 2);
}

// ---- jamode --protocol ------------------------------------------------------

namespace {

/// A small protocol run: N = 16, dense start and coarse steps (seconds each).
std::vector<std::string> small_run(const std::string& protocol, const std::string& out) {
  return {"--protocol", protocol, "--phi0", "0.5", "--dphi", "1e-3", "--dgamma", "1e-3",
          "--out",      out,      "--quiet"};
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// Records by id, as read back (state and every stored scalar but wall time).
std::map<std::string, PackingRecord> records_of(const std::string& path) {
  std::map<std::string, PackingRecord> m;
  for (PackingRecord& r : read_packings(path)) m[r.id] = std::move(r);
  return m;
}

void check_same_results(const std::string& a, const std::string& b) {
  const auto ra = records_of(a), rb = records_of(b);
  REQUIRE(ra.size() == rb.size());
  for (const auto& [id, x] : ra) {
    INFO("packing " << id);
    REQUIRE(rb.count(id));
    const PackingRecord& y = rb.at(id);
    CHECK(x.status == y.status);
    REQUIRE(x.packing.positions.size() == y.packing.positions.size());
    for (std::size_t i = 0; i < x.packing.positions.size(); ++i) {
      CHECK(x.packing.positions[i].x == y.packing.positions[i].x);
      CHECK(x.packing.positions[i].y == y.packing.positions[i].y);
    }
    CHECK(x.packing.angles == y.packing.angles);
    CHECK(x.packing.box.L == y.packing.box.L);
    CHECK(x.packing.box.gamma == y.packing.box.gamma);
    REQUIRE(x.packing.contacts.size() == y.packing.contacts.size());
    for (std::size_t c = 0; c < x.packing.contacts.size(); ++c) {
      CHECK(x.packing.contacts[c].xi == y.packing.contacts[c].xi);
      CHECK(x.packing.contacts[c].sliding == y.packing.contacts[c].sliding);
    }
    for (const auto& [name, v] : x.scalars) {
      if (name.find("wall") != std::string::npos) continue;
      INFO(name);
      REQUIRE(y.scalars.count(name));
      CHECK((v == y.scalars.at(name) || (std::isnan(v) && std::isnan(y.scalars.at(name)))));
    }
  }
}

}  // namespace

TEST_CASE("protocol compress writes one record per seed with its status and statistics",
          "[cli][protocol]") {
  const std::string out = test::temp_path("cli_compress.h5");
  const Run r = jamode_cli(plus(small_run("compress", out), {"--seed", "2", "--count", "2",
                                                              "--jobs", "2"}));
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto records = records_of(out);
  REQUIRE(records.size() == 2);
  REQUIRE(records.count("000002"));
  REQUIRE(records.count("000003"));
  for (const auto& [id, rec] : records) {
    INFO(id << ": " << rec.status);
    CHECK(rec.protocol == "compress");
    CHECK(rec.status != "failed");
    CHECK(rec.labels.at("stop_rule") == "strict");
    CHECK(rec.labels.at("integrator") == "erk-bdf");
    CHECK(rec.scalars.at("minimizations") > 0);
    CHECK(rec.scalars.at("solver_rhs_evals") > 0);
    CHECK(rec.scalars.at("wall_seconds") > 0);
    CHECK(rec.scalars.at("certification_done") == 1.0);
    CHECK(rec.scalars.at("phi_J") == Approx(packing_fraction(rec.packing)).epsilon(1e-15));
  }
  const FileHeader h = read_header(out);
  CHECK(h.parameters.at("protocol") == "compress");
  CHECK(h.parameters.at("dphi") == "0.001");
  CHECK_FALSE(h.parameters.count("step_rule"));  // SPEC's: only ever halved

  // --regrow-step is another run, named in the header, which a SPEC-rule rerun
  // does not resume.
  const std::string regrow = test::temp_path("cli_compress_regrow.h5");
  REQUIRE(jamode_cli(plus(small_run("compress", regrow), {"--seed", "2", "--regrow-step"})).code ==
          0);
  CHECK(read_header(regrow).parameters.at("step_rule") == "regrow");
  const Run spec_rule = jamode_cli(plus(small_run("compress", regrow), {"--seed", "2"}));
  CHECK(spec_rule.code == 2);
  CHECK_THAT(spec_rule.err, Contains("step_rule"));

  // --jobs 1 gives the same results as --jobs 2.
  const std::string one = test::temp_path("cli_compress_jobs1.h5");
  REQUIRE(jamode_cli(plus(small_run("compress", one), {"--seed", "2", "--count", "2"})).code ==
          0);
  check_same_results(out, one);

  // `info` keeps every name apart from its value, the longest ones too
  // (certification_energy_ratio, events_neighbour_rebuilds).
  const Run info = jamode_cli({"info", out});
  REQUIRE(info.code == 0);
  std::size_t longest = 0;
  for (const auto& [id, rec] : records) {
    for (const auto& [k, v] : rec.scalars) {
      INFO("scalar " << k);
      CHECK_THAT(info.out, Contains("\n  " + k + " "));
      longest = std::max(longest, k.size());
    }
    for (const auto& [k, v] : rec.labels) {
      INFO("label " << k);
      CHECK_THAT(info.out, Contains("\n  " + k + " "));
    }
  }
  CHECK(longest > 22);  // the names that ran into their values before

  // Protocol B on that file: one record per jammed source, with the comparison.
  const std::string b = test::temp_path("cli_b.h5");
  const Run rb = jamode_cli(
      {"--protocol", "B", "--input", out, "--out", b, "--delta-gamma", "1e-9", "--B-max-strain", "3e-7", "--quiet"});
  INFO(rb.err);
  REQUIRE(rb.code == 0);
  for (const auto& [id, rec] : records_of(b)) {
    INFO(id << ": " << rec.status << " " << rec.labels.at("reason"));
    CHECK(rec.protocol == "B");
    CHECK(rec.labels.at("source_id") == id);
    if (rec.status != "failed") {
      CHECK(rec.scalars.count("same_network"));
      CHECK(rec.scalars.count("delta_r"));
      CHECK(rec.scalars.count("delta_sigma_hat_xy"));
    }
  }
  // A needs shear-jammed packings: a compression file has none.
  const Run ra = jamode_cli({"--protocol", "A", "--input", out, "--out",
                             test::temp_path("cli_a.h5"), "--quiet"});
  CHECK(ra.code == 2);
  CHECK_THAT(ra.err, Contains("no shear-jammed packing"));
  CHECK_FALSE(exists(test::temp_path("cli_a.h5")));
}

TEST_CASE("failed minimizations are recorded - the ensemble goes on and the summary counts them by reason",
          "[cli][protocol]") {
  // A step cap of 5 fails every packing at its first minimization with
  // contacts; the run itself succeeds and keeps every failure as a record.
  const std::string out = test::temp_path("cli_failures.h5");
  const Run r = jamode_cli({"--protocol", "compress", "--N", "16", "--count", "3", "--max-steps",
                            "5", "--out", out});
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto records = records_of(out);
  REQUIRE(records.size() == 3);
  for (const auto& [id, rec] : records) {
    INFO(id);
    CHECK(rec.status == "failed");
    CHECK_THAT(rec.labels.at("reason"), StartsWith("step_cap: step cap of 5 reached"));
  }
  CHECK_THAT(r.out, Contains("3 packings: 3 failed;"));
  CHECK_THAT(r.out, Contains("failed by reason: 3 step_cap;"));
}

TEST_CASE("a seed whose RSA start cannot be made is a failed record - the ensemble goes on",
          "[cli][protocol]") {
  // phi0 = 0.7 is allowed (RSA up to 0.7) but above where RSA jams (about
  // 0.55): no seed's start is placed within the cap of 10^6 attempts per disk.
  for (const std::string protocol : {"compress", "shear"}) {
    const std::string out = test::temp_path("cli_rsa_" + protocol + ".h5");
    const Run r = jamode_cli(
        {"--protocol", protocol, "--phi0", "0.7", "--count", "2", "--seed", "4", "--out", out});
    INFO(protocol << ": " << r.err);
    REQUIRE(r.code == 0);
    const auto records = records_of(out);
    REQUIRE(records.size() == 2);
    for (const auto& [id, rec] : records) {
      INFO(id);
      CHECK(rec.protocol == protocol);
      CHECK(rec.status == "failed");
      CHECK_THAT(rec.labels.at("reason"),
                 StartsWith("rsa_cap: random sequential addition could not place disk") &&
                     Contains("within its cap of 1000000 attempts per disk"));
      CHECK(rec.packing.size() == 16);  // the start as far as RSA got
    }
    CHECK_THAT(r.out, Contains("2 packings: 2 failed;"));
    CHECK_THAT(r.out, Contains("failed by reason: 2 rsa_cap;"));
  }
}

TEST_CASE("a rerun resumes - and a killed run keeps its finished packings", "[cli][protocol]") {
  const std::string out = test::temp_path("cli_resume.h5");
  // The first run is killed (SIGINT) after a packing or two (each takes ~1-2 s).
  const std::string command = std::string("timeout -s INT 3 ") + JAMODE_BINARY +
                              " --protocol compress --phi0 0.5 --dphi 1e-3 --count 6 --seed 2"
                              " --quiet --out " + out;
  const int status = std::system(command.c_str());
  CHECK(status != 0);  // interrupted
  std::size_t kept = 0;
  if (exists(out)) kept = read_packings(out).size();  // readable: no half-written record
  CHECK(kept < 6);
  const Run r = jamode_cli({"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                            "--count", "6", "--seed", "2", "--out", out});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  if (kept > 0) CHECK_THAT(r.out, Contains("resuming, " + std::to_string(kept) + " of 6"));
  CHECK(read_packings(out).size() == 6);
  // Nothing left to do: the file is unchanged by a third run.
  const Run again = jamode_cli({"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                                "--count", "6", "--seed", "2", "--out", out});
  CHECK(again.code == 0);
  CHECK_THAT(again.out, Contains("resuming, 6 of 6"));
  // --quiet prints nothing but errors, the resume line included.
  const Run hushed = jamode_cli({"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                                 "--count", "6", "--seed", "2", "--out", out, "--quiet"});
  CHECK(hushed.code == 0);
  CHECK(hushed.out.empty());
  // Other parameters are refused, naming the one that differs.
  const Run other = jamode_cli({"--protocol", "compress", "--phi0", "0.5", "--dphi", "2e-3",
                                "--count", "6", "--seed", "2", "--out", out});
  CHECK(other.code == 2);
  CHECK_THAT(other.err, Contains("dphi"));
}

TEST_CASE("shear with phi_J from a compress file (--phi-J-from): the plain run's packings without the compression past phi_t",
          "[cli][protocol]") {
  const std::string cj = test::temp_path("cli_phi_j_from_cj.h5");
  const std::string plain = test::temp_path("cli_phi_j_from_plain.h5");
  const std::string fast = test::temp_path("cli_phi_j_from_fast.h5");
  // Seeds 2-3 compressed; the shear runs take seeds 2-4, so seed 4 has no
  // phi_J in the file and runs its own compression.
  REQUIRE(jamode_cli(plus(small_run("compress", cj), {"--seed", "2", "--count", "2"})).code == 0);
  const std::vector<std::string> sj = {"--seed", "2", "--count", "3", "--phi-t-offset", "0.005",
                                       "--gamma-max", "0.05"};
  REQUIRE(jamode_cli(plus(small_run("shear", plain), sj)).code == 0);
  std::vector<std::string> loud = small_run("shear", fast);
  loud.pop_back();  // not --quiet: the line on what the file gives
  const Run r = jamode_cli(plus(loud, plus(sj, {"--phi-J-from", cj})));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("the phi_J of 2 of 3 seeds"));
  const auto a = records_of(plain), b = records_of(fast);
  REQUIRE(a.size() == 3);
  REQUIRE(b.size() == 3);
  for (const auto& [id, x] : a) {
    INFO("packing " << id << ": " << x.status);
    const PackingRecord& y = b.at(id);
    CHECK(x.status == y.status);
    PackingRecord px, py;  // the packings alone, every double to the bit
    px.packing = x.packing;
    py.packing = y.packing;
    CHECK(record_to_bytes(px) == record_to_bytes(py));
    // Every stored number but the cost of the run (its counts, solver
    // statistics and wall time).
    int compared = 0;
    for (const auto& [name, u] : x.scalars) {
      const bool cost = name.rfind("solver_", 0) == 0 || name.rfind("events_", 0) == 0 ||
                        name == "minimizations" || name == "accepted_steps" ||
                        name == "bisection_halvings" || name.find("wall") != std::string::npos;
      if (cost) continue;
      INFO(name);
      REQUIRE(y.scalars.count(name));
      const double v = y.scalars.at(name);
      CHECK((u == v || (std::isnan(u) && std::isnan(v))));
      ++compared;
    }
    CHECK(compared >= 5);
    const bool from_file = id != "000004";
    CHECK(y.labels.count("phi_J_compression_from") == (from_file ? 1u : 0u));
    if (from_file) CHECK(y.scalars.at("minimizations") < x.scalars.at("minimizations"));
  }
  // --phi-J-only: the seeds the file has no compression of are left for a
  // later run of the same command, which makes them once the file has them.
  const std::string cj_more = test::temp_path("cli_phi_j_only_cj.h5");
  const std::string only = test::temp_path("cli_phi_j_only.h5");
  REQUIRE(jamode_cli(plus(small_run("compress", cj_more), {"--seed", "2", "--count", "2"})).code ==
          0);
  std::vector<std::string> loud_only = small_run("shear", only);
  loud_only.pop_back();  // not --quiet
  const std::vector<std::string> only_args =
      plus(loud_only, plus(sj, {"--phi-J-from", cj_more, "--phi-J-only"}));
  const Run o = jamode_cli(only_args);
  INFO(o.err);
  REQUIRE(o.code == 0);
  CHECK_THAT(o.out, Contains("the phi_J of 2 of 3 seeds"));
  CHECK_THAT(o.out, Contains("the other 1 are left for a later run"));
  auto same_packing = [](const PackingRecord& x, const PackingRecord& y) {
    PackingRecord px, py;
    px.packing = x.packing;
    py.packing = y.packing;
    return record_to_bytes(px) == record_to_bytes(py);
  };
  {
    const auto c = records_of(only);
    REQUIRE(c.size() == 2);
    CHECK(c.count("000004") == 0);
    for (const auto& [id, y] : c) CHECK(same_packing(b.at(id), y));
  }
  // The compress run makes seed 4; the same shear command then adds it.
  REQUIRE(jamode_cli(plus(small_run("compress", cj_more), {"--seed", "2", "--count", "3"})).code ==
          0);
  const Run o2 = jamode_cli(only_args);
  INFO(o2.err);
  REQUIRE(o2.code == 0);
  CHECK_THAT(o2.out, Contains("resuming, 2 of 3 packings already done"));
  {
    const auto c = records_of(only);
    REQUIRE(c.size() == 3);
    CHECK(c.at("000004").labels.count("phi_J_compression_from") == 1);
    CHECK(same_packing(a.at("000004"), c.at("000004")));
  }

  // A compression that failed in a minimization fails the same way in the
  // shear run: its record is made from the file's, the same as the plain run's.
  const std::string cj_failed = test::temp_path("cli_phi_j_from_cj_failed.h5");
  const std::string plain_failed = test::temp_path("cli_phi_j_from_plain_failed.h5");
  const std::string fast_failed = test::temp_path("cli_phi_j_from_fast_failed.h5");
  const std::vector<std::string> cap = {"--seed", "2", "--count", "2", "--max-steps", "300"};
  REQUIRE(jamode_cli(plus(small_run("compress", cj_failed), cap)).code == 0);
  REQUIRE(jamode_cli(plus(small_run("shear", plain_failed), cap)).code == 0);
  std::vector<std::string> loud_failed = small_run("shear", fast_failed);
  loud_failed.pop_back();  // not --quiet
  const Run rf = jamode_cli(plus(loud_failed, plus(cap, {"--phi-J-from", cj_failed})));
  INFO(rf.err);
  REQUIRE(rf.code == 0);
  CHECK_THAT(rf.out, Contains("the failed compression of 2"));
  const auto plain_records = records_of(plain_failed), fast_records = records_of(fast_failed);
  REQUIRE(plain_records.size() == 2);
  for (const auto& [id, x] : plain_records) {
    INFO("packing " << id);
    const PackingRecord& y = fast_records.at(id);
    REQUIRE(x.status == "failed");
    CHECK(y.status == "failed");
    CHECK(y.labels.at("reason") == x.labels.at("reason"));
    CHECK_THAT(y.labels.at("reason"), Contains("compression to phi_J: step_cap"));
    PackingRecord px, py;
    px.packing = x.packing;
    py.packing = y.packing;
    CHECK(record_to_bytes(px) == record_to_bytes(py));
  }

  // The file must be a compress run of the same compression.
  const std::string out = test::temp_path("cli_phi_j_from_bad.h5");
  struct Case {
    std::vector<std::string> args;
    const char* names;
  };
  const std::vector<Case> cases = {
      {plus(small_run("shear", out), {"--phi-max", "0.9", "--phi-J-from", cj}),
       "its compression differs from this run's (phi_max"},
      {plus(small_run("shear", out), {"--mu", "0.3", "--phi-J-from", cj}), "mu"},
      {plus(small_run("shear", out), {"--phi-J-from", plain}), "not a compress run"},
      {plus(small_run("shear", out), {"--phi-t", "0.7", "--phi-J-from", cj}), "--phi-t-offset"},
      {plus(small_run("compress", out), {"--phi-J-from", cj}), "--phi-J-from is for"},
      {plus(small_run("shear", out), {"--phi-J-only"}), "--phi-J-only needs --phi-J-from"},
      {plus(small_run("shear", out), {"--seed", "10", "--count", "2", "--phi-J-from", cj,
                                      "--phi-J-only"}),
       "of any of seeds 10-11, so there is nothing to run"},
  };
  for (const Case& c : cases) {
    const Run bad = jamode_cli(c.args);
    INFO(bad.err);
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Contains(c.names));
    CHECK_FALSE(exists(out));
  }
}

TEST_CASE("shear's default target is 0.002 below each seed's own phi_J - --phi-t makes it absolute",
          "[cli][protocol]") {
  // No target given: the offset, recorded as such, so every seed is sheared
  // from below its own jamming point.
  const std::string offset = test::temp_path("cli_shear_default_target.h5");
  const Run r = jamode_cli(plus(small_run("shear", offset), {"--seed", "3"}));
  INFO(r.err);
  REQUIRE(r.code == 0);
  const FileHeader h = read_header(offset);
  CHECK(std::stod(h.parameters.at("phi_t_offset")) == 0.002);
  CHECK_FALSE(h.parameters.count("phi_t"));
  const auto records = records_of(offset);
  REQUIRE(records.size() == 1);
  const PackingRecord& rec = records.begin()->second;
  INFO(rec.status);
  REQUIRE(rec.status != "failed");
  CHECK(rec.scalars.at("phi_t") ==
        Approx(rec.scalars.at("phi_J_compression") - 0.002).margin(1e-12));
  CHECK(rec.scalars.at("phi_t") < rec.scalars.at("phi_J_compression"));

  // --phi-t: the absolute target, and no offset.
  const std::string absolute = test::temp_path("cli_shear_absolute_target.h5");
  const Run ra = jamode_cli(plus(small_run("shear", absolute),
                                 {"--seed", "3", "--phi-t", "0.7", "--gamma-max", "0.01"}));
  INFO(ra.err);
  REQUIRE(ra.code == 0);
  const FileHeader ha = read_header(absolute);
  CHECK(std::stod(ha.parameters.at("phi_t")) == 0.7);
  CHECK_FALSE(ha.parameters.count("phi_t_offset"));
  for (const auto& [id, rec_a] : records_of(absolute)) CHECK(rec_a.scalars.at("phi_t") == 0.7);
}

TEST_CASE("protocol runs refuse bad options and bad input with exit 2 and no output",
          "[cli][protocol]") {
  const std::string out = test::temp_path("cli_bad.h5");
  struct Case {
    std::vector<std::string> args;
    const char* names;
  };
  const std::vector<Case> cases = {
      {{"--protocol", "stretch"}, "--protocol"},
      {{"--protocol", "compress", "--N", "15"}, "N"},
      // At phi_max = 0.95 the box of 8 disks is too small for the neighbour
      // search: refused before any packing runs, with the N that works.
      {{"--protocol", "compress", "--N", "8"}, "--N 8 is too small"},
      {{"--protocol", "shear", "--N", "8"}, "use --N 10 or more"},
      {{"--protocol", "compress", "--N", "8", "--phi-max", "0.9"}, "or a lower --phi-max"},
      {{"--protocol", "compress", "--mu", "-1"}, "--mu"},
      {{"--protocol", "compress", "--count", "0"}, "--count"},
      {{"--protocol", "compress", "--jobs", "0"}, "--jobs"},
      {{"--protocol", "compress", "--checkpoint-every", "-1"}, "--checkpoint-every"},
      {{"--protocol", "compress", "--defer-after", "-1"}, "--defer-after"},
      {{"--protocol", "compress", "--defer-after", "inf"}, "--defer-after"},
      {{"--protocol", "compress", "--dphi", "0"}, "dphi"},
      {{"--protocol", "compress", "--phi0", "1"}, "phi must lie in (0, 1)"},
      {{"--protocol", "compress", "--phi0", "0.71"}, "random sequential addition"},
      {{"--protocol", "shear", "--phi-t", "1.2"}, "phi_t"},
      {{"--protocol", "shear", "--phi-t", "nan"}, "give exactly one of phi_t and phi_t_offset"},
      {{"--protocol", "shear", "--phi-t", "0.8", "--phi-t-offset", "0.01"}, "--phi-t"},
      {{"--protocol", "shear", "--phi-t-offset", "0"}, "phi_t_offset must lie in (0, 0.5)"},
      {{"--protocol", "shear", "--gamma-max", "-1"}, "gamma_max"},
      {{"--protocol", "compress", "--u-tol", "0"}, "u_tol"},
      {{"--protocol", "compress", "--stop", "soon"}, "--stop"},
      {{"--protocol", "compress", "--integrator", "rk4"}, "--integrator"},
      {{"--protocol", "compress", "--atol", "-1"}, "atol"},
      {{"--protocol", "compress", "--return-events", "-1"}, "--return-events"},
      {{"--protocol", "compress", "--stiff-fraction", "0"}, "--stiff-fraction"},
      {{"--protocol", "A"}, "--input"},
      {{"--protocol", "B", "--input", "/nonexistent/file.h5"}, "file.h5"},
      {{"--protocol", "compress", "--input", "x.h5"}, "--input"},
      {{"--protocol", "B", "--input", "x.h5", "--regrow-step"}, "--regrow-step is for"},
      {{"--protocol", "compress", "generate"}, ""},
  };
  for (const Case& c : cases) {
    const Run r = jamode_cli(plus(c.args, {"--out", out}));
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(c.names));
    CHECK_FALSE(exists(out));
  }
  // A file that is not HDF5.
  const std::string junk = test::temp_path("cli_junk.h5");
  { std::ofstream(junk) << "not a packing file\n"; }
  const Run r = jamode_cli({"--protocol", "B", "--input", junk, "--out", out});
  CHECK(r.code == 2);
  CHECK_FALSE(exists(out));
}

TEST_CASE("SIGKILL at 20 random moments loses at most the packings in progress - resume completes the ensemble bit for bit",
          "[cli][protocol][kill]") {
  const std::vector<std::string> run = {"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                                        "--count", "8", "--seed", "2", "--quiet"};
  const std::string reference = test::temp_path("cli_kill_reference.h5");
  REQUIRE(jamode_cli(plus(run, {"--out", reference})).code == 0);

  const std::string out = test::temp_path("cli_kill.h5");
  std::string command = std::string(JAMODE_BINARY);
  for (const auto& a : run) command += " " + a;
  command += " --out " + out + " > /dev/null 2>&1";
  // Kill delays from a fixed generator, so the test is the same every time:
  // from 0.05 s (often before the file exists) to 1.5 s (a packing takes
  // about 1 s here, so most kills land mid-packing and the ensemble is not
  // finished by the 20th). Every kill restarts the same command, which resumes.
  Random rng(20261215);
  std::size_t kept = 0;
  int interrupted = 0;
  for (int kill = 0; kill < 20; ++kill) {
    const double delay = 0.05 + 1.45 * rng.uniform();
    const int status =
        std::system(("timeout -s KILL " + std::to_string(delay) + " " + command).c_str());
    INFO("kill " << kill << " after " << delay << " s, status " << status);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 137) ++interrupted;
    if (!exists(out)) continue;
    // The file always opens, holds only whole packings, and never loses one.
    std::vector<PackingRecord> records;
    REQUIRE_NOTHROW(records = read_packings(out));
    CHECK(records.size() >= kept);
    kept = records.size();
  }
  // Printed on every run (not only on failure): the figures of the kill test.
  WARN(interrupted << " of 20 runs killed mid-run (SIGKILL), no finished packing lost, " << kept
                   << " of 8 packings done before the resuming run");
  CHECK(interrupted >= 12);
  const Run r = jamode_cli(plus(run, {"--out", out}));
  INFO(r.err);
  REQUIRE(r.code == 0);
  check_same_results(out, reference);
}

TEST_CASE("SIGKILL mid-packing with checkpoints: reruns go on from the last accepted step - same bits as a run never stopped",
          "[cli][protocol][kill][checkpoint]") {
  // Two shear packings (phi_t 0.005 below each seed's own phi_J) on two
  // threads, about 4 s each here, checkpointed after every accepted step.
  const std::vector<std::string> run = {"--protocol", "shear", "--phi0", "0.5", "--dphi", "1e-3",
                                        "--dgamma", "1e-3", "--phi-t-offset", "0.005",
                                        "--count", "2", "--seed", "3", "--jobs", "2"};
  const std::string reference = test::temp_path("cli_ckpt_reference.h5");
  REQUIRE(jamode_cli(plus(run, {"--out", reference, "--no-checkpoints", "--quiet"})).code == 0);
  CHECK_FALSE(exists(reference + ".checkpoints"));

  const std::string out = test::temp_path("cli_ckpt.h5");
  const std::string log = test::temp_path("cli_ckpt.log");
  std::string command = std::string(JAMODE_BINARY);
  for (const auto& a : run) command += " " + a;
  command += " --checkpoint-every 0 --out " + out + " >> " + log + " 2>&1";
  Random rng(20261224);
  int interrupted = 0;
  for (int kill = 0; kill < 8; ++kill) {
    const double delay = 0.2 + 0.7 * rng.uniform();
    const int status =
        std::system(("timeout -s KILL " + std::to_string(delay) + " " + command).c_str());
    if (WIFEXITED(status) && WEXITSTATUS(status) == 137) ++interrupted;
  }
  const Run r = jamode_cli(plus(run, {"--checkpoint-every", "0", "--out", out}));
  INFO(r.err);
  REQUIRE(r.code == 0);
  check_same_results(out, reference);
  // Every checkpoint is gone with its packing, and so is the folder.
  CHECK_FALSE(exists(out + ".checkpoints"));

  std::ifstream in(log);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str() + r.out;
  std::map<std::string, int> resumed;  // by stage
  for (std::size_t at = text.find("resuming from its checkpoint (stage "); at != std::string::npos;
       at = text.find("resuming from its checkpoint (stage ", at + 1)) {
    const std::size_t from = at + std::string("resuming from its checkpoint (stage ").size();
    ++resumed[text.substr(from, text.find(',', from) - from)];
  }
  int n_resumed = 0;
  std::ostringstream stages;
  for (const auto& [stage, n] : resumed) {
    n_resumed += n;
    stages << " " << stage << " " << n;
  }
  WARN(interrupted << " of 8 runs killed mid-run (SIGKILL); packings resumed from a checkpoint:"
                   << stages.str());
  CHECK(interrupted >= 3);
  CHECK(n_resumed >= 1);
  CHECK_THAT(text, !Catch::Matchers::Contains("is not used"));
}

TEST_CASE("a checkpoint of another run, or a damaged one, is not used - the packing starts afresh",
          "[cli][protocol][checkpoint]") {
  const std::vector<std::string> run = {"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                                        "--seed", "2"};
  const std::string reference = test::temp_path("cli_ckpt_other_reference.h5");
  REQUIRE(jamode_cli(plus(run, {"--out", reference, "--quiet"})).code == 0);
  const std::string out = test::temp_path("cli_ckpt_other.h5");
  std::filesystem::create_directories(out + ".checkpoints");
  const std::string ckpt = out + ".checkpoints/000002.ckpt";
  SECTION("damaged") {
    std::ofstream(ckpt) << "JMCF and then nothing of use";
    const Run info = jamode_cli({"info", ckpt});
    CHECK(info.code == 2);
    CHECK_THAT(info.err, Contains("checkpoint " + ckpt + ": "));
  }
  SECTION("of another run") {
    // Made by a run of other parameters (SPEC's phi0 and dphi, mu = 0.3: a
    // packing of many seconds), killed early, and moved beside this output.
    const std::string other = test::temp_path("cli_ckpt_other_mu.h5");
    const std::string command = std::string(JAMODE_BINARY) +
                                " --protocol compress --seed 2 --mu 0.3 --checkpoint-every 0 --out " +
                                other + " > /dev/null 2>&1";
    std::system(("timeout -s KILL 0.7 " + command).c_str());
    REQUIRE(exists(other + ".checkpoints/000002.ckpt"));
    // `jamode info` shows where the packing stood.
    const Run info = jamode_cli({"info", other + ".checkpoints/000002.ckpt"});
    INFO(info.err);
    CHECK(info.code == 0);
    CHECK_THAT(info.out, Contains("packing 000002  (seed 2, protocol compress, status in_progress)") &&
                             Contains("stage                 compress") &&
                             Contains("minimizations") && Contains("next_step"));
    std::filesystem::rename(other + ".checkpoints/000002.ckpt", ckpt);
  }
  const Run r = jamode_cli(plus(run, {"--out", out}));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("packing 000002: its checkpoint") && Contains("is not used") &&
                        Contains("the packing starts afresh"));
  check_same_results(out, reference);
  CHECK_FALSE(exists(ckpt));
}

TEST_CASE("packings past --defer-after step aside for those not yet started - same bits",
          "[cli][protocol][checkpoint]") {
  // Two packings on one thread, each stepping aside (checkpoint, then the
  // back of the queue) at its first accepted step while a packing has not yet
  // started: packing 1 does, packing 2 cannot (none waits behind it). So the
  // records come 2, 1, and each is the bits of a run that never stepped
  // aside. Shear steps aside in stage to_phi_J (its window made again).
  const std::string protocol = GENERATE(as<std::string>{}, "compress", "shear");
  INFO("protocol " << protocol);
  std::vector<std::string> run = {"--protocol", protocol, "--phi0", "0.5", "--dphi", "1e-3",
                                  "--count", "2", "--seed", "1", "--jobs", "1"};
  if (protocol == "shear")
    run = plus(run, {"--dgamma", "1e-3", "--phi-t-offset", "0.005"});
  const std::string reference = test::temp_path("cli_defer_reference_" + protocol + ".h5");
  REQUIRE(jamode_cli(plus(run, {"--out", reference, "--defer-after", "0", "--quiet"})).code == 0);
  const std::string out = test::temp_path("cli_defer_" + protocol + ".h5");
  const Run r = jamode_cli(plus(run, {"--out", out, "--overwrite", "--checkpoint-every", "0",
                                      "--defer-after", "1e-9"}));
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  check_same_results(out, reference);
  CHECK_FALSE(exists(out + ".checkpoints"));
  CHECK_THAT(r.out, Contains("packing 000001: steps aside after") &&
                        Contains("packing 000001: resuming from its checkpoint (stage " +
                                 std::string(protocol == "shear" ? "to_phi_J" : "compress")));
  CHECK_THAT(r.out, !Contains("packing 000002: steps aside"));
  const std::size_t first = r.out.find("packing 000001: " + protocol + " ");
  const std::size_t second = r.out.find("packing 000002: " + protocol + " ");
  REQUIRE(first != std::string::npos);
  REQUIRE(second != std::string::npos);
  CHECK(second < first);
}

TEST_CASE("a checkpoint that cannot be written stops that packing's checkpoints, not the packing",
          "[cli][protocol][checkpoint]") {
  const std::string out = test::temp_path("cli_ckpt_unwritable.h5");
  const std::string reference = test::temp_path("cli_ckpt_unwritable_reference.h5");
  const std::vector<std::string> run = {"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                                        "--seed", "2", "--quiet"};
  REQUIRE(jamode_cli(plus(run, {"--out", reference, "--no-checkpoints"})).code == 0);
  // A regular file where the checkpoint folder would go.
  std::filesystem::remove_all(out + ".checkpoints");
  { std::ofstream(out + ".checkpoints") << "in the way\n"; }
  const Run r = jamode_cli(plus(run, {"--out", out, "--checkpoint-every", "0"}));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Contains("warning: packing 000002: checkpoints stopped (cannot make the folder"));
  check_same_results(out, reference);
  CHECK(std::filesystem::is_regular_file(out + ".checkpoints"));  // left as it was
  std::filesystem::remove(out + ".checkpoints");
}
