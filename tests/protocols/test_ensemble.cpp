// run_tasks and run_guarded (protocols/ensemble.hpp) on synthetic tasks: a
// task that throws becomes a failed result carrying its message (what every
// rank of jamode-mpi does too), every other task still runs, results reach
// the sink one at a time, and a sink that throws stops the run and comes out
// unchanged.
#include <atomic>
#include <catch2/catch.hpp>
#include <map>
#include <string>

#include "jamode/core/error.hpp"
#include "jamode/protocols/ensemble.hpp"

using namespace jamode;

namespace {

ProtocolResult numbered(std::size_t k) {
  if (k == 3) throw IntegrationError("task 3 diverged");
  ProtocolResult r;
  r.status = ProtocolStatus::jammed_certified;
  r.phi_J = static_cast<double>(k);
  return r;
}

}  // namespace

TEST_CASE("run_guarded turns an exception into a failed result with its message",
          "[protocols][ensemble]") {
  const ProtocolResult ok = run_guarded([] { return numbered(1); });
  CHECK(ok.status == ProtocolStatus::jammed_certified);
  CHECK(ok.phi_J == 1.0);
  const ProtocolResult failed = run_guarded([] { return numbered(3); });
  CHECK(failed.status == ProtocolStatus::failed);
  CHECK(failed.reason == "task 3 diverged");
  CHECK(failed.packing.size() == 0);
}

TEST_CASE("run_tasks runs every task once - a throwing task is a failed result",
          "[protocols][ensemble]") {
  const int jobs = GENERATE(1, 3);
  // Collected under the sink's lock and checked here: Catch's assertions are
  // not for other threads.
  std::map<std::size_t, ProtocolResult> results;
  int repeats = 0;
  std::atomic<int> in_sink{0};
  bool overlapped = false;
  run_tasks(10, jobs, numbered, [&](std::size_t k, ProtocolResult& r) {
    overlapped = overlapped || in_sink.fetch_add(1) != 0;
    if (!results.emplace(k, r).second) ++repeats;
    in_sink.fetch_sub(1);
  });
  CHECK(results.size() == 10);
  CHECK(repeats == 0);
  CHECK_FALSE(overlapped);
  for (const auto& [k, r] : results) {
    INFO("task " << k);
    if (k == 3) {
      CHECK(r.status == ProtocolStatus::failed);
      CHECK(r.reason == "task 3 diverged");
    } else {
      CHECK(r.status == ProtocolStatus::jammed_certified);
      CHECK(r.phi_J == static_cast<double>(k));
    }
  }
}

TEST_CASE("a sink that throws stops run_tasks and its exception comes out unchanged",
          "[protocols][ensemble]") {
  int sunk = 0;
  CHECK_THROWS_AS(run_tasks(50, 1, numbered,
                            [&](std::size_t, ProtocolResult&) {
                              if (++sunk == 2) throw OutputError("disk full");
                            }),
                  OutputError);
  CHECK(sunk == 2);
}
