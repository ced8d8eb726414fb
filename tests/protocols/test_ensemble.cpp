// run_tasks and run_guarded (protocols/ensemble.hpp) on synthetic tasks: a
// task that throws becomes a failed result carrying its message (what every
// rank of jamode-mpi does too), every other task still runs, results reach
// the sink one at a time, and a sink that throws stops the run and comes out
// unchanged.
#include <atomic>
#include <catch2/catch.hpp>
#include <map>
#include <mutex>
#include <string>
#include <vector>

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

TEST_CASE("run_deferrable_tasks: a task that steps aside runs again after every task not yet started",
          "[protocols][ensemble]") {
  // Tasks 0 and 2 step aside on their first run (while may_defer() holds);
  // on the second they finish. Every task's result reaches the sink once.
  const int jobs = GENERATE(1, 2);
  std::mutex mutex;  // the tasks' own bookkeeping, from several threads
  std::map<std::size_t, int> runs;
  std::vector<bool> allowed_on_second_run;
  std::vector<std::size_t> order;
  run_deferrable_tasks(
      8, jobs,
      [&](std::size_t k, const MayDefer& may_defer) {
        int run = 0;
        {
          std::lock_guard<std::mutex> lock(mutex);
          run = ++runs[k];
          if (run == 2) allowed_on_second_run.push_back(may_defer());
        }
        if ((k == 0 || k == 2) && may_defer()) throw TaskDeferred{};
        return numbered(k);
      },
      [&](std::size_t k, ProtocolResult&) { order.push_back(k); });
  REQUIRE(order.size() == 8);
  std::map<std::size_t, int> sunk;
  for (std::size_t k : order) ++sunk[k];
  for (std::size_t k = 0; k < 8; ++k) {
    INFO("task " << k);
    CHECK(sunk[k] == 1);
    CHECK(runs[k] == (k == 0 || k == 2 ? 2 : 1));
  }
  // A task on its second run may not step aside again.
  CHECK(allowed_on_second_run == std::vector<bool>{false, false});
  // One thread: the tasks that stepped aside come last, in the order they
  // did. (On two, which thread ends first is up to the scheduler.)
  if (jobs == 1) CHECK(order == std::vector<std::size_t>{1, 3, 4, 5, 6, 7, 0, 2});
}

TEST_CASE("run_deferrable_tasks: the last task not yet started is not stepped aside for",
          "[protocols][ensemble]") {
  // The last task cannot step aside (none waits behind it); a task that
  // throws TaskDeferred all the same on its second run becomes a failed result.
  std::vector<bool> allowed;
  std::vector<std::size_t> order;
  std::map<std::size_t, ProtocolResult> results;
  int run_of_0 = 0;
  run_deferrable_tasks(
      3, 1,
      [&](std::size_t k, const MayDefer& may_defer) -> ProtocolResult {
        allowed.push_back(may_defer());
        if (k == 0 && ++run_of_0 <= 2) throw TaskDeferred{};
        return numbered(k);
      },
      [&](std::size_t k, ProtocolResult& r) {
        order.push_back(k);
        results.emplace(k, r);
      });
  CHECK(allowed == std::vector<bool>{true, true, false, false});
  CHECK(order == std::vector<std::size_t>{1, 2, 0});
  CHECK(results.at(0).status == ProtocolStatus::failed);
  CHECK_THAT(results.at(0).reason, Catch::Matchers::Contains("stepped aside"));
  CHECK(results.at(1).status == ProtocolStatus::jammed_certified);
}
