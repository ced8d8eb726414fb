// jamode nullspace: the report on a real jammed packing, --id, --json,
// --csv, and bad input (missing or foreign file, unknown id, bad option)
// giving a message that names the problem and exit code 2.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/jammed_fixtures.hpp"
#include "jamode/cli/cli.hpp"
#include "jamode/io/packing_file.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

using Run = test::CliRun;
using test::jamode_cli;

/// A file with the two jammed fixtures, ids "000000" (mu = 0.1) and "000001" (mu = 0).
std::string jammed_file(const std::string& name) {
  const std::string path = test::temp_path(name);
  PackingWriter w(path, FileHeader{}, WriteMode::atomic);
  PackingRecord a;
  a.packing = test::jammed_frictional_n16();
  a.protocol = "compress";
  a.status = "jammed_certified";
  w.write(a);
  PackingRecord b = a;
  b.packing = test::jammed_frictionless_n16();
  w.write(b);
  w.commit();
  return path;
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

}  // namespace

TEST_CASE("nullspace reports the network, the rank and the ensemble", "[cli][nullspace]") {
  const std::string h5 = jammed_file("ns_report.h5");
  const Run r = jamode_cli({"nullspace", h5, "--samples", "800"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out,
             Contains("2 packings") && Contains("packing 000000") && Contains("packing 000001"));
  for (const char* field : {"N_prime", "N_c", "rows", "unknowns", "rank", "nullity", "dimension",
                            "dem_residual", "samples", "split_rhat", "ess", "mean_sigma_hat_xy",
                            "sd_sigma_hat_xy", "dem_sigma_hat_xy", "dem_percentile", "histogram"})
    CHECK_THAT(r.out, Contains(field));
  // The frictionless fixture is isostatic: one point.
  CHECK_THAT(r.out, Contains("point"));
  CHECK_THAT(r.out, Contains("sampled"));
}

TEST_CASE("nullspace --id --json --csv", "[cli][nullspace]") {
  const std::string h5 = jammed_file("ns_csv.h5");
  const std::string dir = test::temp_path("ns_csv_out");
  std::filesystem::remove_all(dir);
  Run r = jamode_cli({"nullspace", h5, "--id", "000000", "--samples", "400", "--chains", "2",
                      "--histogram-bins", "7", "--json", "--csv", dir});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("\"id\": \"000000\"") && Contains("\"dimension\": ") &&
                        Contains("\"sd_sigma_hat_xy\": ") && Contains("\"counts\": ["));
  CHECK_THAT(r.out, !Contains("\"id\": \"000001\""));
  const auto results = lines_of(dir + "/nullspace.csv");
  REQUIRE(results.size() == 2);  // header + one packing
  CHECK_THAT(results[0], Contains("rank") && Contains("dem_percentile"));
  const auto samples = lines_of(dir + "/nullspace_samples.csv");
  CHECK(samples.size() == 401);
  CHECK(samples[0] == "id,chain,index,sigma_hat_xy");
  // Existing CSV files are kept unless --overwrite.
  r = jamode_cli({"nullspace", h5, "--id", "000000", "--samples", "40", "--csv", dir});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("already exists"));
  r = jamode_cli(
      {"nullspace", h5, "--id", "000000", "--samples", "40", "--csv", dir, "--overwrite"});
  CHECK(r.code == 0);
  CHECK(lines_of(dir + "/nullspace_samples.csv").size() == 41);
}

TEST_CASE("nullspace on bad input names the file and exits with 2", "[cli][nullspace]") {
  const std::string missing = test::temp_path("ns_missing.h5");
  Run r = jamode_cli({"nullspace", missing});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("ns_missing.h5"));

  const std::string text = test::temp_path("ns_not_hdf5.h5");
  std::ofstream(text) << "not a packing file\n";
  r = jamode_cli({"nullspace", text});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("ns_not_hdf5.h5"));

  const std::string h5 = jammed_file("ns_bad_id.h5");
  r = jamode_cli({"nullspace", h5, "--id", "424242"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("424242") && Contains("ns_bad_id.h5"));

  r = jamode_cli({"nullspace", h5, "--samples", "0"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("samples") && Contains("got 0"));
  CHECK(r.out.empty());
}
