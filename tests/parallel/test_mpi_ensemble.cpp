// The MPI distributor (parallel/mpi_ensemble.hpp) on synthetic tasks, run
// under the MPI launcher on 3 ranks (tests/CMakeLists.txt): every test case
// is collective, rank 0 calling run() while the others serve(). It checks
// what the jamode-mpi CLI tests cannot see from the records: every task is
// computed and sunk exactly once, all ranks take part, messages of megabytes
// cross both ways without deadlock, and a failing task or sink stops the run
// the way run_tasks does, leaving the ranks ready for the next run.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <set>
#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/io/record_bytes.hpp"
#include "jamode/parallel/mpi_ensemble.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

MpiEnsemble* g_world = nullptr;

/// Task k as bytes: k, then `pad` bytes (to make large messages).
std::string task_of(std::size_t k, std::size_t pad = 0) {
  ByteWriter w;
  w.u64(k);
  w.str(std::string(pad, static_cast<char>('a' + k % 26)));
  return w.take();
}

/// The result of a task: its k squared, and its padding reversed, so that a
/// result cannot be mistaken for its task.
std::string square(const std::string& task) {
  ByteReader in(task);
  const std::uint64_t k = in.u64();
  std::string pad = in.str();
  in.expect_end();
  ByteWriter w;
  w.u64(k * k);
  w.str(std::string(pad.rbegin(), pad.rend()));
  return w.take();
}

/// Runs one ensemble: run() on rank 0 with `sink`, serve() elsewhere.
void ensemble(std::size_t n, int jobs, std::size_t pad, const ByteTask& compute,
              const ByteSink& sink) {
  if (g_world->is_writer())
    g_world->run(
        n, jobs, [&](std::size_t k) { return task_of(k, pad); }, compute, sink);
  else
    g_world->serve(jobs, compute);
}

}  // namespace

TEST_CASE("every task is computed and sunk once, on every rank", "[parallel][mpi]") {
  REQUIRE(g_world->size() >= 2);
  const int jobs = GENERATE(1, 2);
  const std::size_t n = 40;
  std::vector<int> sunk(n, 0);
  bool all_right = true;
  ensemble(n, jobs, 0, square, [&](std::size_t k, const std::string& bytes) {
    ++sunk.at(k);
    ByteReader in(bytes);
    all_right = all_right && in.u64() == k * k;
  });
  if (!g_world->is_writer()) return;
  CHECK(all_right);
  for (std::size_t k = 0; k < n; ++k) CHECK(sunk[k] == 1);
  const std::string report = g_world->report();
  INFO(report);
  CHECK_THAT(report, Contains("40 packings computed on " + std::to_string(g_world->size()) +
                              " MPI ranks x " + std::to_string(jobs)));
  // Rank r gets task r first (tests/cli/test_mpi.cpp relies on it too), so
  // every rank computes at least one task.
  for (int r = 0; r < g_world->size(); ++r)
    CHECK_THAT(report, !Contains(" 0 on rank " + std::to_string(r)));
}

TEST_CASE("messages of megabytes cross both ways without deadlock", "[parallel][mpi]") {
  // Two slots per rank, so a rank sends a result while rank 0 sends it the
  // next task: with blocking sends of this size (far above any eager limit)
  // both would wait for the other.
  const std::size_t pad = 4u << 20;
  std::size_t n_sunk = 0;
  bool all_right = true;
  ensemble(12, 2, pad, square, [&](std::size_t k, const std::string& bytes) {
    ++n_sunk;
    ByteReader in(bytes);
    all_right = all_right && in.u64() == k * k && in.str() == std::string(pad, char('a' + k % 26));
  });
  if (g_world->is_writer()) {
    CHECK(all_right);
    CHECK(n_sunk == 12);
  }
}

TEST_CASE("no tasks: run and serve return at once", "[parallel][mpi]") {
  std::size_t n_sunk = 0;
  ensemble(0, 1, 0, square, [&](std::size_t, const std::string&) { ++n_sunk; });
  CHECK(n_sunk == 0);
}

TEST_CASE("a task that throws fails the run with an Error naming its rank and task",
          "[parallel][mpi]") {
  auto compute = [](const std::string& task) {
    ByteReader in(task);
    if (in.u64() == 5) throw IntegrationError("task five diverged");
    return square(task);
  };
  std::set<std::size_t> sunk;
  auto sink = [&](std::size_t k, const std::string&) { sunk.insert(k); };
  if (g_world->is_writer()) {
    try {
      g_world->run(
          20, 1, [](std::size_t k) { return task_of(k); }, compute, sink);
      FAIL("run did not throw");
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Contains("task 5: task five diverged"));
      CHECK_THAT(e.what(), Contains("rank "));
    }
    CHECK_FALSE(sunk.count(5));
    CHECK(sunk.size() < 20);  // nothing was handed out after the failure
  } else {
    g_world->serve(1, compute);
  }
  // The ranks are ready for the next ensemble.
  std::size_t n_sunk = 0;
  ensemble(6, 1, 0, square, [&](std::size_t, const std::string&) { ++n_sunk; });
  if (g_world->is_writer()) CHECK(n_sunk == 6);
}

TEST_CASE("a sink that throws stops the run and its exception comes out as it was",
          "[parallel][mpi]") {
  std::size_t n_sunk = 0;
  auto sink = [&](std::size_t, const std::string&) {
    if (++n_sunk == 3) throw OutputError("disk full");
  };
  if (g_world->is_writer()) {
    CHECK_THROWS_AS(g_world->run(
                        30, 1, [](std::size_t k) { return task_of(k); }, square, sink),
                    OutputError);
    CHECK(n_sunk == 3);  // no result is sunk after the failure
  } else {
    g_world->serve(1, square);
  }
}

int main(int argc, char** argv) {
  MpiEnsemble world(&argc, &argv);
  g_world = &world;
  const int failed = Catch::Session().run(argc, argv);
  // Each rank's own result becomes its exit code; the launcher fails the test
  // if any rank fails.
  return failed == 0 ? 0 : 1;
}
