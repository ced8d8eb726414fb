#include "jamode/protocols/ensemble.hpp"

#include <atomic>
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
  if (jobs < 1) throw ConfigError("jobs must be >= 1 (got " + std::to_string(jobs) + ")");
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex sink_mutex;
  std::exception_ptr sink_error;

  auto worker = [&] {
    for (;;) {
      if (stop.load()) return;
      const std::size_t k = next.fetch_add(1);
      if (k >= n_tasks) return;
      ProtocolResult r = run_guarded([&] { return task(k); });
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
