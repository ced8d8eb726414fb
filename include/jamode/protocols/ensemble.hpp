// Running many independent packings on a few threads.
//
// Each task is computed from its index alone (its seed, or its source
// packing), so the result of a task does not depend on the number of threads
// or on which thread ran it: `--jobs K` gives the same records as `--jobs 1`.
// Results are handed to `sink` one at a time, in completion order, under a
// lock, so the sink may write to a file that is not thread-safe (HDF5).
#pragma once

#include <cstddef>
#include <functional>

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

}  // namespace jamode
