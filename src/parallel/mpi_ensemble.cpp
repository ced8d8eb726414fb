#include "jamode/parallel/mpi_ensemble.hpp"

#include <mpi.h>

#include <chrono>
#include <climits>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <exception>
#include <iostream>
#include <list>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/io/record_bytes.hpp"

namespace jamode {

namespace {

enum Tag : int { k_task = 1, k_result = 2, k_error = 3, k_stop = 4, k_exit = 5 };

/// How long a rank with nothing to do sleeps before it looks for messages
/// again: far below a packing's seconds, far above the cost of one look.
constexpr std::chrono::milliseconds k_poll{1};

/// The end of the job when jamode's own ranks break the message protocol.
[[noreturn]] void abort_world(int rank, const std::string& why) {
  std::cerr << "jamode-mpi: rank " << rank << ": " << why << " (aborting every rank)\n"
            << std::flush;
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();  // MPI_Abort does not return
}

std::string frame(std::uint64_t k, const std::string& payload) {
  ByteWriter w;
  w.u64(k);
  w.str(payload);
  return w.take();
}

struct Message {
  int source = 0;
  int tag = 0;
  std::string bytes;
};

/// A task's index and payload read from a task, result or error message.
struct Framed {
  std::size_t k = 0;
  std::string payload;
};

Framed unframe(int rank, const Message& m) {
  try {
    ByteReader in(m.bytes);
    Framed f;
    f.k = static_cast<std::size_t>(in.u64());
    f.payload = in.str();
    in.expect_end();
    return f;
  } catch (const std::exception& e) {
    abort_world(rank, "malformed message (tag " + std::to_string(m.tag) + ") from rank " +
                          std::to_string(m.source) + ": " + e.what());
  }
}

int exit_code_of(int rank, const Message& m) {
  try {
    ByteReader in(m.bytes);
    const auto code = static_cast<std::int64_t>(in.u64());
    in.expect_end();
    return static_cast<int>(code);
  } catch (const std::exception& e) {
    abort_world(rank, std::string("malformed exit message from rank 0: ") + e.what());
  }
}

/// `jobs` threads computing the tasks submitted to them; the MPI thread
/// collects what they finish.
class SlotPool {
 public:
  struct Done {
    std::size_t k = 0;
    bool failed = false;  ///< compute threw; `bytes` is its message
    std::string bytes;
  };

  SlotPool(int jobs, const ByteTask& compute) : compute_(compute) {
    for (int j = 0; j < jobs; ++j) threads_.emplace_back([this] { work(); });
  }
  ~SlotPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    task_ready_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  SlotPool(const SlotPool&) = delete;
  SlotPool& operator=(const SlotPool&) = delete;

  void submit(std::size_t k, std::string bytes) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.emplace_back(k, std::move(bytes));
    }
    task_ready_.notify_one();
  }

  /// What finished since the last call, after waiting up to `wait` for
  /// something if nothing had.
  std::vector<Done> collect(std::chrono::milliseconds wait) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (done_.empty() && wait.count() > 0)
      done_ready_.wait_for(lock, wait, [&] { return !done_.empty(); });
    return std::exchange(done_, {});
  }

 private:
  void work() {
    for (;;) {
      std::pair<std::size_t, std::string> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        task_ready_.wait(lock, [&] { return closed_ || !queue_.empty(); });
        if (closed_) return;
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      Done d;
      d.k = task.first;
      try {
        d.bytes = compute_(task.second);
      } catch (const std::exception& e) {
        d.failed = true;
        d.bytes = e.what();
      } catch (...) {
        d.failed = true;
        d.bytes = "unknown exception";
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        done_.push_back(std::move(d));
      }
      done_ready_.notify_one();
    }
  }

  const ByteTask& compute_;
  std::mutex mutex_;
  std::condition_variable task_ready_, done_ready_;
  std::deque<std::pair<std::size_t, std::string>> queue_;
  std::vector<Done> done_;
  bool closed_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace

/// Non-blocking sends whose buffers live until MPI is done with them, and
/// polling receives.
struct MpiEnsemble::Comm {
  struct Pending {
    MPI_Request request;
    std::string bytes;
  };
  std::list<Pending> pending;  // a list: a node's buffer never moves
  int rank = 0;

  void send(int dest, Tag tag, std::string bytes) {
    if (bytes.size() > static_cast<std::size_t>(INT_MAX))
      throw Error("a message of " + std::to_string(bytes.size()) +
                  " bytes is too long for one MPI send");
    pending.push_back(Pending{MPI_REQUEST_NULL, std::move(bytes)});
    Pending& p = pending.back();
    MPI_Isend(p.bytes.data(), static_cast<int>(p.bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD,
              &p.request);
  }
  /// Forgets the sends that have completed.
  void progress() {
    for (auto it = pending.begin(); it != pending.end();) {
      int done = 0;
      MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
      it = done ? pending.erase(it) : std::next(it);
    }
  }
  /// Waits until every send has completed (its receiver has taken it).
  void flush() {
    for (Pending& p : pending) MPI_Wait(&p.request, MPI_STATUS_IGNORE);
    pending.clear();
  }
  /// The next message from `source` (or any rank), if one has arrived.
  std::optional<Message> poll(int source) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return std::nullopt;
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    Message m;
    m.source = status.MPI_SOURCE;
    m.tag = status.MPI_TAG;
    m.bytes.resize(static_cast<std::size_t>(count));
    MPI_Recv(m.bytes.data(), count, MPI_BYTE, m.source, m.tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return m;
  }
};

MpiEnsemble::MpiEnsemble(int* argc, char*** argv) : comm_(std::make_unique<Comm>()) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  comm_->rank = rank_;
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw Error("the MPI library does not provide MPI_THREAD_FUNNELED (got thread level " +
                std::to_string(provided) + "); jamode-mpi computes on threads beside MPI");
  }
}

MpiEnsemble::~MpiEnsemble() {
  comm_->flush();
  MPI_Finalize();
}

void MpiEnsemble::run(std::size_t n_tasks, int jobs, const TaskEncoder& encode,
                      const ByteTask& compute, const ByteSink& sink) {
  if (!is_writer()) throw Error("MpiEnsemble::run is for rank 0");
  if (jobs < 1) throw ConfigError("jobs must be >= 1 (got " + std::to_string(jobs) + ")");
  Comm& comm = *comm_;
  SlotPool local(jobs, compute);
  jobs_ = jobs;
  computed_.assign(static_cast<std::size_t>(size_), 0);
  std::vector<std::size_t> outstanding(static_cast<std::size_t>(size_), 0);
  std::size_t n_outstanding = 0;
  std::size_t next = 0;
  std::exception_ptr error;  // the first one; after it no task is handed out
  auto fail = [&](std::exception_ptr e) {
    if (!error) error = e;
  };
  auto compute_failed = [&](int rank, std::size_t k, const std::string& what) {
    fail(std::make_exception_ptr(
        Error("rank " + std::to_string(rank) + ", task " + std::to_string(k) + ": " + what)));
  };
  // Hands the next task to a slot of `rank`.
  auto give = [&](int rank) {
    if (error || next >= n_tasks) return;
    try {
      const std::size_t k = next;
      std::string bytes = encode(k);
      ++next;
      if (rank == 0)
        local.submit(k, std::move(bytes));
      else
        comm.send(rank, k_task, frame(k, bytes));
      ++outstanding[static_cast<std::size_t>(rank)];
      ++n_outstanding;
    } catch (...) {
      fail(std::current_exception());
    }
  };
  auto finished = [&](int rank, std::size_t k, const std::string& bytes) {
    --outstanding[static_cast<std::size_t>(rank)];
    --n_outstanding;
    if (error) return;  // stopping: running tasks finish, their results are dropped
    ++computed_[static_cast<std::size_t>(rank)];
    try {
      sink(k, bytes);
    } catch (...) {
      fail(std::current_exception());
      return;
    }
    give(rank);
  };

  // First the slots in rank order (task 0 to rank 0, task 1 to rank 1, ...),
  // then whichever slot frees up.
  for (int slot = 0; slot < jobs; ++slot)
    for (int rank = 0; rank < size_; ++rank) give(rank);
  while (n_outstanding > 0) {
    bool handled = false;
    while (std::optional<Message> m = comm.poll(MPI_ANY_SOURCE)) {
      handled = true;
      if ((m->tag != k_result && m->tag != k_error) || m->source == 0)
        abort_world(rank_, "unexpected message (tag " + std::to_string(m->tag) + ") from rank " +
                               std::to_string(m->source) + " during an ensemble");
      const Framed f = unframe(rank_, *m);
      if (outstanding[static_cast<std::size_t>(m->source)] == 0)
        abort_world(rank_,
                    "a result from rank " + std::to_string(m->source) + ", which holds no task");
      if (m->tag == k_error) {
        --outstanding[static_cast<std::size_t>(m->source)];
        --n_outstanding;
        compute_failed(m->source, f.k, f.payload);
      } else {
        finished(m->source, f.k, f.payload);
      }
    }
    for (SlotPool::Done& d : local.collect(handled ? std::chrono::milliseconds(0) : k_poll)) {
      if (d.failed) {
        --outstanding[0];
        --n_outstanding;
        compute_failed(0, d.k, d.bytes);
      } else {
        finished(0, d.k, d.bytes);
      }
    }
    comm.progress();
  }
  for (int rank = 1; rank < size_; ++rank) comm.send(rank, k_stop, std::string());
  comm.flush();
  if (error) std::rethrow_exception(error);
}

std::string MpiEnsemble::report() const {
  std::size_t total = 0;
  for (std::size_t n : computed_) total += n;
  std::string s = std::to_string(total) + " packings computed on " + std::to_string(size_) +
                  " MPI ranks x " + std::to_string(jobs_) + (jobs_ == 1 ? " thread" : " threads");
  if (computed_.empty()) return s;
  if (computed_.size() <= 8) {
    s += ":";
    for (std::size_t r = 0; r < computed_.size(); ++r)
      s += std::string(r ? "," : "") + " " + std::to_string(computed_[r]) + " on rank " +
           std::to_string(r);
    return s;
  }
  std::size_t lo = 0, hi = 0;
  for (std::size_t r = 0; r < computed_.size(); ++r) {
    if (computed_[r] < computed_[lo]) lo = r;
    if (computed_[r] > computed_[hi]) hi = r;
  }
  return s + ": fewest " + std::to_string(computed_[lo]) + " (rank " + std::to_string(lo) +
         "), most " + std::to_string(computed_[hi]) + " (rank " + std::to_string(hi) + ")";
}

void MpiEnsemble::serve(int jobs, const ByteTask& compute) {
  if (is_writer()) throw Error("MpiEnsemble::serve is for ranks other than 0");
  if (jobs < 1) throw ConfigError("jobs must be >= 1 (got " + std::to_string(jobs) + ")");
  Comm& comm = *comm_;
  SlotPool local(jobs, compute);
  std::size_t outstanding = 0;
  bool over = false;
  while (!over || outstanding > 0) {
    bool handled = false;
    while (!over) {
      std::optional<Message> m = comm.poll(0);
      if (!m) break;
      handled = true;
      if (m->tag == k_task) {
        Framed f = unframe(rank_, *m);
        local.submit(f.k, std::move(f.payload));
        ++outstanding;
      } else if (m->tag == k_stop) {
        over = true;
      } else if (m->tag == k_exit) {
        exit_code_ = exit_code_of(rank_, *m);
        over = true;
      } else {
        abort_world(rank_, "unexpected message (tag " + std::to_string(m->tag) + ") from rank 0");
      }
    }
    for (SlotPool::Done& d : local.collect(handled ? std::chrono::milliseconds(0) : k_poll)) {
      --outstanding;
      comm.send(0, d.failed ? k_error : k_result, frame(d.k, d.bytes));
    }
    comm.progress();
  }
  comm.flush();
}

void MpiEnsemble::announce_exit(int code) {
  if (!is_writer()) throw Error("MpiEnsemble::announce_exit is for rank 0");
  for (int rank = 1; rank < size_; ++rank) {
    ByteWriter w;
    w.u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(code)));
    comm_->send(rank, k_exit, w.take());
  }
  comm_->flush();
}

int MpiEnsemble::await_exit(const std::string& why) {
  if (is_writer()) throw Error("MpiEnsemble::await_exit is for ranks other than 0");
  Comm& comm = *comm_;
  while (!exit_code_) {
    std::optional<Message> m = comm.poll(0);
    if (!m) {
      comm.progress();
      std::this_thread::sleep_for(k_poll);
      continue;
    }
    if (m->tag == k_exit) {
      exit_code_ = exit_code_of(rank_, *m);
    } else if (m->tag == k_task) {
      const Framed f = unframe(rank_, *m);
      comm.send(0, k_error,
                frame(f.k, "not computing: " +
                               (why.empty() ? std::string("its command did not start") : why)));
    } else if (m->tag != k_stop) {
      abort_world(rank_, "unexpected message (tag " + std::to_string(m->tag) + ") from rank 0");
    }
  }
  comm.flush();
  return *exit_code_;
}

}  // namespace jamode
