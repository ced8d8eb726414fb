// An ensemble over MPI ranks with one writer (jamode-mpi).
//
// Rank 0 is the writer: it alone reads the input, checks, resumes and writes
// the output file (serial HDF5, the same PackingWriter as the threaded run),
// and it hands out task indices. Every rank, rank 0 included, computes tasks
// on `jobs` threads ("slots"); a slot that finishes sends its result to rank 0
// and gets the next index (dynamic dispatch: no rank waits while another
// has a backlog). Rank 0 writes each record as it arrives, so a killed run
// loses at most the packings in progress, as with threads. A task is computed
// from its own bytes alone, so the records are the same whatever the number
// of ranks or threads (protocols/ensemble.hpp).
//
// Messages (MPI_COMM_WORLD, MPI_BYTE payloads framed with io/record_bytes):
//   0 -> r  task    u64:k str:task bytes      compute task k
//   r -> 0  result  u64:k str:result bytes    task k is done; r's slot is free
//   r -> 0  error   u64:k str:message         compute threw (the run fails)
//   0 -> r  stop                              the ensemble is over
//   0 -> r  exit    u64:exit code             the command ended: return this
// Rank 0 sends `stop` only when every task it handed out has come back, so
// no result is ever left unreceived; and `exit` after the command, which is
// how every rank ends with rank 0's exit code (an error before any task gives
// rank 0's message once, exit 2 everywhere, and no rank waits forever).
//
// Only the thread that constructed MpiEnsemble calls MPI (MPI_THREAD_FUNNELED);
// compute threads never do. Waiting ranks poll with short sleeps (about 1 ms)
// rather than block in MPI, whose blocking calls spin a core at 100%, so an
// idle rank does not slow a computing one sharing its core. Sends are
// non-blocking, so two ranks sending each other large messages cannot
// deadlock. A message that breaks this protocol (a wrong tag or frame from
// jamode's own ranks) ends the job with MPI_Abort: nothing could recover it.
// MPI headers appear only in the .cpp file.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "jamode/protocols/ensemble.hpp"

namespace jamode {

class MpiEnsemble final : public TaskDistributor {
 public:
  /// MPI_Init_thread with MPI_THREAD_FUNNELED (throws Error if the library
  /// cannot give it); MPI may remove its own arguments from argc/argv.
  MpiEnsemble(int* argc, char*** argv);
  ~MpiEnsemble() override;  ///< MPI_Finalize
  MpiEnsemble(const MpiEnsemble&) = delete;
  MpiEnsemble& operator=(const MpiEnsemble&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

  bool is_writer() const override { return rank_ == 0; }
  void run(std::size_t n_tasks, int jobs, const TaskEncoder& encode, const ByteTask& compute,
           const ByteSink& sink) override;
  void serve(int jobs, const ByteTask& compute) override;
  /// "N packings computed on K ranks x J threads: a on rank 0, b on rank 1, ..."
  std::string report() const override;

  /// Rank 0, after its command: tells every other rank to end with `code`.
  void announce_exit(int code);
  /// Other ranks, after their command: rank 0's exit code. Until it comes,
  /// any task received is answered with an error `why` (a rank whose command
  /// did not reach serve(), so rank 0 fails instead of waiting for it).
  int await_exit(const std::string& why);

 private:
  struct Comm;
  std::unique_ptr<Comm> comm_;
  int rank_ = 0;
  int size_ = 1;
  std::optional<int> exit_code_;       ///< rank 0's exit code, once received
  std::vector<std::size_t> computed_;  ///< rank 0: results of the last run() by rank
  int jobs_ = 1;                       ///< rank 0: threads per rank of the last run()
};

}  // namespace jamode
