// Running many independent packings on a few threads, or on many processes.
//
// Each task is computed from its index alone (its seed, or its source
// packing), so the result of a task does not depend on the number of threads
// or on which thread ran it: `--jobs K` gives the same records as `--jobs 1`.
// Results are handed to `sink` one at a time, in completion order, under a
// lock, so the sink may write to a file that is not thread-safe (HDF5).
//
// A TaskDistributor spreads the same tasks over processes (jamode-mpi,
// parallel/mpi_ensemble.hpp): one process, the writer, owns the output and
// hands out task indices; every process computes. Tasks and results cross
// between processes as bytes (io/record_bytes.hpp), and a task is still
// computed from its own bytes alone, so the records do not depend on the
// number of processes either.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "jamode/protocols/protocol.hpp"

namespace jamode {

/// Runs `task(k)` for k in [0, n_tasks) on `jobs` threads (jobs >= 1) and
/// calls `sink(k, result)` for each, serialized. An exception thrown by a task
/// becomes a failed result whose reason is the exception's message; one
/// thrown by the sink stops the run (tasks not yet started are not started,
/// running ones finish) and is rethrown here.
void run_tasks(std::size_t n_tasks, int jobs,
               const std::function<ProtocolResult(std::size_t)>& task,
               const std::function<void(std::size_t, ProtocolResult&)>& sink);

/// Thrown by a task of run_deferrable_tasks to step aside: it is run again (from the
/// start of its function: a task that steps aside saves what it needs to go
/// on, a checkpoint) after every task not yet started. Not a std::exception,
/// so that no handler of a task's own failures takes it for one.
struct TaskDeferred {};

/// Asked by a running task: may it step aside now? True while some task has
/// not yet started and this one has not stepped aside before, so a task
/// steps aside at most once and never for tasks that stepped aside.
using MayDefer = std::function<bool()>;

/// run_tasks for tasks that may step aside (throw TaskDeferred when
/// may_defer() holds), so that a few long tasks do not hold every thread
/// while short ones wait: those go first. A TaskDeferred thrown when
/// may_defer() is false is an error (a failed result). Tasks are still
/// computed from their index alone; only the order of the results changes.
void run_deferrable_tasks(
    std::size_t n_tasks, int jobs,
    const std::function<ProtocolResult(std::size_t, const MayDefer&)>& task,
    const std::function<void(std::size_t, ProtocolResult&)>& sink);

/// task(), or, if it throws a std::exception, a failed result whose reason is
/// the exception's message: what run_tasks makes of each task.
ProtocolResult run_guarded(const std::function<ProtocolResult()>& task);

/// The bytes that define task k (for the process that will compute it).
using TaskEncoder = std::function<std::string(std::size_t)>;
/// A task's bytes -> its result's bytes. Runs on any process, on any thread.
using ByteTask = std::function<std::string(const std::string&)>;
/// Task k's result bytes, on the writer.
using ByteSink = std::function<void(std::size_t, const std::string&)>;

/// An ensemble spread over processes. The writer process calls run(); every
/// other process calls serve() with the same `jobs` and an equivalent
/// `compute` (built from the same command line).
class TaskDistributor {
 public:
  virtual ~TaskDistributor() = default;
  /// True on the process that owns the output (MPI rank 0).
  virtual bool is_writer() const = 0;
  /// Writer: computes tasks [0, n_tasks) on `jobs` threads here and on `jobs`
  /// threads of each other process, each task given to whichever slot is
  /// free; calls sink(k, result) on the calling thread as results arrive. An
  /// exception from `sink` (or `encode`) stops the run as in run_tasks: no
  /// task is started after it, the running ones finish (their results
  /// dropped), and it is rethrown. An exception from `compute` anywhere is
  /// rethrown as an Error naming the process (`compute` is expected to turn a
  /// task's own failure into a failed result, as run_guarded does).
  virtual void run(std::size_t n_tasks, int jobs, const TaskEncoder& encode,
                   const ByteTask& compute, const ByteSink& sink) = 0;
  /// Other processes: computes the tasks the writer sends on `jobs` threads
  /// and returns when it says the ensemble is over (or that the command
  /// ended before it started).
  virtual void serve(int jobs, const ByteTask& compute) = 0;
  /// Writer: one line for the user on where the last run()'s tasks were
  /// computed (results are the same wherever that was).
  virtual std::string report() const = 0;
};

}  // namespace jamode
