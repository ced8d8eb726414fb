#include "jamode/protocols/ensemble.hpp"

#include <atomic>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "jamode/core/error.hpp"

namespace jamode {

ProtocolResult run_guarded(const std::function<ProtocolResult()>& task) {
  try {
    return task();
  } catch (const std::exception& e) {
    ProtocolResult r;
    r.status = ProtocolStatus::failed;
    r.reason = e.what();
    return r;
  }
}

void run_tasks(std::size_t n_tasks, int jobs,
               const std::function<ProtocolResult(std::size_t)>& task,
               const std::function<void(std::size_t, ProtocolResult&)>& sink) {
  run_deferrable_tasks(
      n_tasks, jobs, [&](std::size_t k, const MayDefer&) { return task(k); }, sink);
}

void run_deferrable_tasks(
    std::size_t n_tasks, int jobs,
    const std::function<ProtocolResult(std::size_t, const MayDefer&)>& task,
    const std::function<void(std::size_t, ProtocolResult&)>& sink) {
  if (jobs < 1) throw ConfigError("jobs must be >= 1 (got " + std::to_string(jobs) + ")");
  // Tasks not yet started are next, next + 1, ...; those that stepped aside
  // wait in `deferred` (under queue_mutex) and are taken once none is left.
  std::atomic<std::size_t> next{0};
  std::mutex queue_mutex;
  std::deque<std::size_t> deferred;
  std::atomic<bool> stop{false};
  std::mutex sink_mutex;
  std::exception_ptr sink_error;

  // The next task to run and whether it may step aside; false when none is left.
  auto take = [&](std::size_t& k, bool& may_step_aside) {
    k = next.fetch_add(1);
    if (k < n_tasks) {
      may_step_aside = true;
      return true;
    }
    std::lock_guard<std::mutex> lock(queue_mutex);
    if (deferred.empty()) return false;
    k = deferred.front();
    deferred.pop_front();
    may_step_aside = false;
    return true;
  };

  auto worker = [&] {
    std::size_t k = 0;
    bool may_step_aside = false;
    while (!stop.load() && take(k, may_step_aside)) {
      const MayDefer may_defer = [&] { return may_step_aside && next.load() < n_tasks; };
      ProtocolResult r;
      try {
        r = run_guarded([&] { return task(k, may_defer); });
      } catch (const TaskDeferred&) {
        // (may_defer() held when it stepped aside; the last task not yet
        // started may have been taken since, and then this one is simply
        // taken again.)
        if (may_step_aside) {
          std::lock_guard<std::mutex> lock(queue_mutex);
          deferred.push_back(k);
          continue;
        }
        r.status = ProtocolStatus::failed;
        r.reason = "the task stepped aside when it was not allowed to";
      }
      std::lock_guard<std::mutex> lock(sink_mutex);
      if (stop.load()) return;
      try {
        sink(k, r);
      } catch (...) {
        sink_error = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };

  const std::size_t n_threads =
      std::min<std::size_t>(static_cast<std::size_t>(jobs), std::max<std::size_t>(n_tasks, 1));
  if (n_threads <= 1) {
    worker();
  } else {
    std::vector<std::thread> threads;
    threads.reserve(n_threads);
    for (std::size_t t = 0; t < n_threads; ++t) threads.emplace_back(worker);
    for (std::thread& t : threads) t.join();
  }
  if (sink_error) std::rethrow_exception(sink_error);
}

}  // namespace jamode
