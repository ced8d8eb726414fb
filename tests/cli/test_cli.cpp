// The command line: help, the generate/info/draw round trip, and every kind of
// bad input giving a message that names the problem, exit code 2 and no
// partial output file.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support.hpp"
#include "jamode/cli/cli.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

struct Run {
  int code;
  std::string out;
  std::string err;
};

Run jamode_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "jamode");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = run_cli(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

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

TEST_CASE("generate, info and draw work together", "[cli]") {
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

TEST_CASE("bad generate options exit 2, name the problem and write nothing", "[cli]") {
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

TEST_CASE("missing, empty, truncated and foreign input files exit 2", "[cli]") {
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
