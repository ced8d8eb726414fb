// jamode analyze and jamode compare on small hand-made files: the groups and
// counts they report are those the test wrote, the pairing finds what the
// test paired, and bad input exits 2 naming the file.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/cli/cli.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

using Run = test::CliRun;
using test::jamode_cli;

/// A CSV file as rows of column -> text (no quoted fields in these tables'
/// numeric and simple-text columns).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  };
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    REQUIRE(cells.size() == header.size());
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size(); ++k) row[header[k]] = cells[k];
    rows.push_back(row);
  }
  return rows;
}

std::string fresh_dir(const std::string& name) {
  const std::string dir = test::temp_path(name);
  std::filesystem::remove_all(dir);
  return dir;
}

PackingRecord record(const std::string& protocol, const std::string& status, std::uint64_t seed,
                     int n_disks, double mu) {
  PackingRecord r;
  r.id = "";
  r.seed = seed;
  r.protocol = protocol;
  r.status = status;
  r.packing = test::random_packing(n_disks, 0.86, seed, mu);
  return r;
}

void write_file(const std::string& path, const std::map<std::string, std::string>& parameters,
                const std::vector<PackingRecord>& records) {
  FileHeader h;
  h.command_line = "test";
  h.parameters = parameters;
  PackingWriter w(path, h, WriteMode::atomic);
  for (const auto& r : records) w.write(r);
  w.commit();
}

double number(const std::map<std::string, std::string>& row, const std::string& column) {
  return std::stod(row.at(column));
}

}  // namespace

TEST_CASE("analyze groups by protocol, N, mu and phi_t and counts statuses", "[cli][analyze]") {
  // Two shear files at phi_t 0.80 and 0.82 and a compression file at another mu.
  const std::string s80 = test::temp_path("an_s80.h5"), s82 = test::temp_path("an_s82.h5"),
                    cj = test::temp_path("an_cj.h5");
  const std::vector<double> gamma80 = {0.10, 0.25, 0.40};
  std::vector<PackingRecord> shear80;
  for (int k = 0; k < 3; ++k) {
    PackingRecord r = record("shear", "jammed_certified", 10 + k, 16, 0.1);
    r.id = "00001" + std::to_string(k);
    r.scalars["phi_t"] = 0.80;
    r.scalars["phi_J"] = 0.80;
    r.scalars["gamma_J"] = gamma80[k];
    shear80.push_back(r);
  }
  PackingRecord unjammed = record("shear", "unjammed", 13, 16, 0.1);
  unjammed.scalars["phi_t"] = 0.80;
  unjammed.scalars["gamma_J"] = NAN;
  shear80.push_back(unjammed);
  PackingRecord false_jam = record("shear", "false_jam", 14, 16, 0.1);
  false_jam.scalars["phi_t"] = 0.80;
  false_jam.scalars["gamma_J"] = 0.9;  // not jammed: must not enter <gamma_J>
  shear80.push_back(false_jam);
  write_file(s80, {{"protocol", "shear"}, {"phi_t", "0.8"}}, shear80);

  std::vector<PackingRecord> shear82;
  for (int k = 0; k < 2; ++k) {
    PackingRecord r = record("shear", "jammed_certified", 20 + k, 16, 0.1);
    r.scalars["phi_t"] = 0.82;
    r.scalars["gamma_J"] = 0.05 * (k + 1);
    shear82.push_back(r);
  }
  write_file(s82, {{"protocol", "shear"}, {"phi_t", "0.82"}}, shear82);

  // Compression at mu = 0.5; mark two load-bearing non-rattler contacts sliding.
  std::vector<PackingRecord> compress;
  std::size_t marked = 0;
  for (int k = 0; k < 2; ++k) {
    PackingRecord r = record("compress", "jammed_certified", 30 + k, 24, 0.5);
    r.scalars["phi_J"] = 0.84 + 0.01 * k;
    r.scalars["gamma_J"] = 0.0;
    const Measurements m = measure(r.packing);
    const ForceEvaluation e = evaluate_forces(r.packing, ModelParams{});
    for (std::size_t c = 0; c < r.packing.contacts.size() && marked < static_cast<std::size_t>(2 * (k + 1)); ++c) {
      const Contact& ct = r.packing.contacts[c];
      if (e.contacts[c].force.fn > 0.0 && !m.rattler[ct.i] && !m.rattler[ct.j]) {
        r.packing.contacts[c].sliding = true;
        ++marked;
      }
    }
    compress.push_back(r);
  }
  REQUIRE(marked == 4);
  write_file(cj, {{"protocol", "compress"}}, compress);

  const std::string dir = fresh_dir("an_csv");
  const Run r = jamode_cli({"analyze", s80, s82, cj, "--csv", dir});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);

  // Groups, in (protocol, N, mu, phi_t) order.
  const auto groups = read_csv(dir + "/groups.csv");
  REQUIRE(groups.size() == 3);
  CHECK(groups[0].at("protocol") == "compress");
  CHECK(groups[0].at("N") == "24");
  CHECK_THAT(number(groups[0], "mu"), WithinRel(0.5, 1e-15));
  CHECK(groups[0].at("packings") == "2");
  CHECK(groups[1].at("protocol") == "shear");
  CHECK(groups[1].at("phi_t") == "0.8");
  CHECK(groups[1].at("packings") == "5");
  CHECK(groups[1].at("included") == "3");
  CHECK(groups[2].at("phi_t") == "0.82");
  CHECK(groups[2].at("included") == "2");

  std::map<std::string, std::string> statuses_of_group2;
  for (const auto& row : read_csv(dir + "/status_counts.csv"))
    if (row.at("group") == "2") statuses_of_group2[row.at("status")] = row.at("count");
  CHECK(statuses_of_group2 == std::map<std::string, std::string>{
                                  {"jammed_certified", "3"}, {"unjammed", "1"}, {"false_jam", "1"}});

  // Means over the jammed packings only, against the values written above.
  for (const auto& row : read_csv(dir + "/quantities.csv")) {
    if (row.at("group") == "2" && row.at("quantity") == "gamma_J") {
      CHECK(row.at("n") == "3");
      CHECK_THAT(number(row, "mean"), WithinRel(0.25, 1e-12));
      CHECK_THAT(number(row, "sd"), WithinRel(0.15, 1e-12));  // deviations -0.15, 0, 0.15
    }
    if (row.at("group") == "1" && row.at("quantity") == "phi_J")
      CHECK_THAT(number(row, "mean"), WithinRel(0.845, 1e-12));
  }

  // <gamma_J> against phi_t: the two shear groups.
  const auto gamma = read_csv(dir + "/gamma_J_vs_phi_t.csv");
  REQUIRE(gamma.size() == 2);
  CHECK_THAT(number(gamma[0], "mean_gamma_J"), WithinRel(0.25, 1e-12));
  CHECK_THAT(number(gamma[1], "mean_gamma_J"), WithinRel(0.075, 1e-12));
  CHECK_THAT(number(gamma[1], "mean_phi_t"), WithinRel(0.82, 1e-12));

  // Histograms count every included packing / contact once; sliding apart.
  std::map<std::string, long> sigma_total;
  for (const auto& row : read_csv(dir + "/sigma_hat_xy_histogram.csv"))
    sigma_total[row.at("group")] += std::stol(row.at("count"));
  CHECK(sigma_total == std::map<std::string, long>{{"1", 2}, {"2", 3}, {"3", 2}});
  const auto mobility = read_csv(dir + "/mobility.csv");
  REQUIRE(mobility.size() == 3);
  CHECK(mobility[0].at("sliding") == "4");
  for (const auto& row : mobility)
    CHECK(std::stol(row.at("sliding")) + std::stol(row.at("sticking")) == std::stol(row.at("contacts")));
  std::map<std::string, long> binned;
  for (const auto& row : read_csv(dir + "/mobility_histogram.csv"))
    binned[row.at("group")] += std::stol(row.at("count"));
  for (const auto& row : mobility)
    CHECK(binned[row.at("group")] + std::stol(row.at("sticking_zero")) == std::stol(row.at("sticking")));

  // Weibull over positive values only: excluded + n = all.
  for (const auto& row : read_csv(dir + "/sigma_hat_xy_fits.csv"))
    if (row.at("fit") == "weibull")
      CHECK(std::stol(row.at("n")) + std::stol(row.at("excluded")) ==
            sigma_total[row.at("group")]);

  // Text and JSON name the same things; an existing CSV is not replaced.
  const Run text = jamode_cli({"analyze", s80, s82, cj});
  CHECK(text.code == 0);
  CHECK_THAT(text.out, Contains("jammed_certified") && Contains("Weibull") && Contains("gamma_J"));
  const Run json = jamode_cli({"analyze", "--json", s80});
  CHECK(json.code == 0);
  CHECK_THAT(json.out, Contains("\"groups\": [") && Contains("\"protocol\": \"shear\""));
  CHECK(jamode_cli({"analyze", s80, "--csv", dir}).code == 2);
  CHECK(jamode_cli({"analyze", s80, "--csv", dir, "--overwrite"}).code == 0);
  CHECK(jamode_cli({"analyze", s80, "--bins", "0"}).code == 2);

  // --status chooses what enters the statistics; the file after it stays a file.
  const std::string only = fresh_dir("an_csv_status");
  REQUIRE(jamode_cli({"analyze", "--status", "unjammed,false_jam", s80, "--csv", only}).code == 0);
  const auto chosen = read_csv(only + "/groups.csv");
  REQUIRE(chosen.size() == 1);
  CHECK(chosen[0].at("included") == "2");
}

TEST_CASE("analyze and compare refuse missing - empty - foreign files with exit 2", "[cli][analyze]") {
  const std::string good = test::temp_path("an_good.h5");
  write_file(good, {}, {record("compress", "jammed_certified", 1, 16, 0.1)});
  const std::string missing = test::temp_path("an_missing.h5");
  const std::string empty = test::temp_path("an_empty.h5");
  std::ofstream(empty).close();
  const std::string text = test::temp_path("an_text.h5");
  std::ofstream(text) << "not hdf5\n";
  const std::string no_packings = test::temp_path("an_none.h5");
  write_file(no_packings, {}, {});
  for (const std::string& bad : {missing, empty, text, no_packings}) {
    for (const auto& cmd : std::vector<std::vector<std::string>>{
             {"analyze", good, bad}, {"compare", good, bad}, {"compare", bad, good}}) {
      const Run r = jamode_cli(cmd);
      INFO("command: " << Catch::rangeToString(cmd) << "\nstderr: " << r.err);
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Contains(bad));
      CHECK(r.out.empty());
    }
  }
}

TEST_CASE("compare pairs by source id: same network - different network - unjammed",
          "[cli][compare]") {
  const std::string source = test::temp_path("cmp_source.h5"), rejam = test::temp_path("cmp_A.h5");
  std::vector<PackingRecord> sources, results;
  for (int k = 0; k < 4; ++k) {
    PackingRecord s = record("shear", "jammed_certified", 40 + k, 32, 0.3);
    s.id = "00004" + std::to_string(k);
    sources.push_back(s);
  }
  // Three results: identical to 000040, 000041 with a load-bearing disk moved
  // away, 000042 unjammed; 000043 has none.
  auto result = [&](int k, const std::string& status) {
    PackingRecord r = sources[static_cast<std::size_t>(k)];
    r.protocol = "A";
    r.status = status;
    r.labels["source_id"] = r.id;
    return r;
  };
  results.push_back(result(0, "jammed_certified"));
  PackingRecord moved = result(1, "jammed_certified");
  const Measurements m = measure(moved.packing);
  int i = 0;
  while (m.rattler[static_cast<std::size_t>(i)]) ++i;
  Packing& p = moved.packing;
  p.positions[i] = p.box.wrap(p.positions[i] + Vec2{0.5 * p.box.L, 0.5 * p.box.L});
  sync_contacts(p);
  results.push_back(moved);
  results.push_back(result(2, "unjammed"));
  write_file(source, {{"protocol", "shear"}}, sources);
  write_file(rejam, {{"protocol", "A"}}, results);

  const std::string dir = fresh_dir("cmp_csv");
  const Run r = jamode_cli({"compare", source, rejam, "--csv", dir});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::string> table1;
  for (const auto& row : read_csv(dir + "/table1.csv")) table1[row.at("category")] = row.at("count");
  CHECK(table1 == std::map<std::string, std::string>{
                      {"same_network", "1"}, {"different_network", "1"}, {"unjammed", "1"}});
  const auto pairs = read_csv(dir + "/pairs.csv");
  REQUIRE(pairs.size() == 3);
  CHECK(pairs[0].at("a_id") == "000040");
  CHECK(pairs[0].at("category") == "same_network");
  CHECK(number(pairs[0], "delta_r") == 0.0);
  CHECK(number(pairs[0], "delta_sigma_hat_xy") == 0.0);
  CHECK(pairs[1].at("category") == "different_network");
  // One of 32 disks moved by |(L/2, L/2)| folded into the box: Delta r =
  // |d| / sqrt(32) with |d| the minimum-image length of the shift, L/sqrt(2).
  CHECK_THAT(number(pairs[1], "delta_r"), WithinRel(p.box.L / std::sqrt(2.0) / std::sqrt(32.0), 1e-9));
  CHECK(pairs[2].at("category") == "unjammed");
  CHECK(pairs[2].at("delta_r") == "nan");

  const Run text = jamode_cli({"compare", source, rejam});
  CHECK(text.code == 0);
  CHECK_THAT(text.out, Contains("by source id") && Contains("1 of A and 0 of B unpaired"));
  // Reversed order pairs the same way.
  const Run reversed = jamode_cli({"compare", rejam, source, "--json"});
  CHECK(reversed.code == 0);
  CHECK_THAT(reversed.out, Contains("{\"category\": \"same_network\", \"count\": 1"));
}

TEST_CASE("compare falls back to seeds - and files that do not pair exit 2", "[cli][compare]") {
  const std::string a = test::temp_path("cmp_seed_a.h5"), b = test::temp_path("cmp_seed_b.h5"),
                    c = test::temp_path("cmp_seed_c.h5");
  std::vector<PackingRecord> ra, rb, rc;
  for (int k = 0; k < 3; ++k) {
    ra.push_back(record("compress", "jammed_certified", 50 + k, 16, 0.1));
    // Same seeds, written in another order under other ids.
    rb.push_back(record("compress", "jammed_certified", 52 - k, 16, 0.1));
    rc.push_back(record("compress", "jammed_certified", 60 + k, 16, 0.1));
  }
  write_file(a, {}, ra);
  write_file(b, {}, rb);
  write_file(c, {}, rc);
  const std::string dir = fresh_dir("cmp_seed_csv");
  const Run r = jamode_cli({"compare", a, b, "--csv", dir});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::string> table1;
  for (const auto& row : read_csv(dir + "/table1.csv")) table1[row.at("category")] = row.at("count");
  CHECK(table1.at("same_network") == "3");
  for (const auto& row : read_csv(dir + "/pairs.csv")) CHECK(number(row, "delta_r") == 0.0);

  const Run none = jamode_cli({"compare", a, c});
  CHECK(none.code == 2);
  CHECK_THAT(none.err, Contains(a) && Contains(c) && Contains("do not pair"));
  CHECK(none.out.empty());
  CHECK(jamode_cli({"compare", a, b, "--resolution", "1"}).code == 2);
}

TEST_CASE("analyze keeps files of two methods apart - named by integrator and the parameters off the default",
          "[cli][analyze]") {
  // Real runs: the method names exactly what was set on the command line
  // (parameters in the order of their names).
  const std::string erk = test::temp_path("an_m_default.h5"), fire = test::temp_path("an_m_fire.h5");
  for (const auto& [out, integrator] : {std::pair{erk, "erk-bdf"}, std::pair{fire, "fire"}}) {
    std::filesystem::remove(out);
    const Run r = jamode_cli({"--protocol", "compress", "--phi0", "0.5", "--dphi", "1e-3",
                              "--seed", "2", "--quiet", "--integrator", integrator, "--out", out});
    INFO(r.err);
    REQUIRE(r.code == 0);
  }
  // Hand-made headers: a file lacking keys (older than the options) reads as
  // the defaults; a set key is named; equal methods pool.
  const std::string bare = test::temp_path("an_m_bare.h5"), bare2 = test::temp_path("an_m_bare2.h5"),
                    regrow = test::temp_path("an_m_regrow.h5"), paper = test::temp_path("an_m_paper.h5");
  auto one = [](std::uint64_t seed) {
    PackingRecord r = record("compress", "jammed_certified", seed, 16, 0.1);
    r.scalars["phi_J"] = 0.8;
    return std::vector<PackingRecord>{r};
  };
  write_file(bare, {{"protocol", "compress"}, {"integrator", "fire"}}, one(1));
  write_file(bare2, {{"protocol", "compress"}, {"integrator", "fire"}, {"mu", "0.1"}}, one(2));
  write_file(regrow, {{"protocol", "compress"}, {"integrator", "fire"}, {"step_rule", "regrow"}},
             one(3));
  write_file(paper, {{"protocol", "compress"}, {"integrator", "erk-bdf"}, {"stop", "paper"}}, one(4));
  // --dt sets both fixed-step backends' steps; Euler's file names its own only.
  const std::string euler = test::temp_path("an_m_euler.h5");
  write_file(euler, {{"protocol", "compress"}, {"integrator", "euler"}, {"euler_dt", "0.01"},
                     {"verlet_dt", "0.01"}, {"atol", "1e-08"}}, one(5));

  const std::string dir = fresh_dir("an_m_csv");
  const Run r = jamode_cli({"analyze", erk, fire, bare, bare2, regrow, paper, euler, "--csv", dir});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::string> packings_by_method;
  for (const auto& row : read_csv(dir + "/groups.csv")) {
    CHECK(row.at("protocol") == "compress");
    packings_by_method[row.at("method")] = row.at("packings");
  }
  CHECK(packings_by_method == std::map<std::string, std::string>{
                                  {"erk-bdf dphi=0.001 phi0=0.5", "1"},
                                  {"fire dphi=0.001 phi0=0.5", "1"},
                                  {"fire", "2"},
                                  {"fire step_rule=regrow", "1"},
                                  {"erk-bdf stop=paper", "1"},
                                  {"euler euler_dt=0.01", "1"}});
}

TEST_CASE("analyze's z_resolved counts the contacts above --resolution <f_n> - z counts every overlap",
          "[cli][analyze]") {
  // The lattice of resolved_contacts' test: disk 5 touches its four
  // neighbours with about 1e-6 <f_n>.
  PackingRecord r;
  r.id = "000001";
  r.seed = 1;
  r.protocol = "compress";
  r.status = "jammed_certified";
  r.packing = test::lattice_with_weak_disk();
  const std::string file = test::temp_path("an_z_resolved.h5");
  write_file(file, {{"protocol", "compress"}}, {r});
  auto z_of = [&](const std::vector<std::string>& extra) {
    const std::string dir = fresh_dir("an_z_resolved_csv");
    std::vector<std::string> args = {"analyze", file, "--csv", dir};
    args.insert(args.end(), extra.begin(), extra.end());
    const Run run = jamode_cli(args);
    INFO(run.out << run.err);
    REQUIRE(run.code == 0);
    std::map<std::string, double> z;
    for (const auto& row : read_csv(dir + "/quantities.csv"))
      if (row.at("quantity") == "z" || row.at("quantity") == "z_resolved")
        z[row.at("quantity")] = number(row, "mean");
    return z;
  };
  const auto by_default = z_of({});
  CHECK_THAT(by_default.at("z"), WithinRel(4.0, 1e-15));
  CHECK_THAT(by_default.at("z_resolved"), WithinRel(2.0 * 28 / 15, 1e-15));
  const auto at_zero = z_of({"--resolution", "0"});
  CHECK_THAT(at_zero.at("z_resolved"), WithinRel(4.0, 1e-15));
  const auto fine = z_of({"--resolution", "1e-8"});  // below disk 5's contacts
  CHECK_THAT(fine.at("z_resolved"), WithinRel(4.0, 1e-15));
  CHECK(jamode_cli({"analyze", file, "--resolution", "1"}).code == 2);
  // jamode info shows the same, at the default resolution.
  const Run info = jamode_cli({"info", file, "--json"});
  REQUIRE(info.code == 0);
  const std::string key = "\"z_resolved\": ";
  const std::size_t at = info.out.find(key);
  REQUIRE(at != std::string::npos);
  CHECK_THAT(std::stod(info.out.substr(at + key.size())), WithinRel(2.0 * 28 / 15, 1e-15));
}
