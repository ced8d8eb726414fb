// Resuming one packing part way (a protocol checkpoint).
//
// A compression or shear packing is a chain of bisection runs (compression.hpp,
// shear.hpp), and each trial of a run is computed from the accepted state, the
// control value and the step alone: every minimization starts a fresh
// integrator from the packing (positions, angles, every xi and stick/slip
// flag), with nothing carried over from the last one. So the run's state after
// an accepted trial is all it needs to go on: resumed from there, it makes the
// same trials and ends with the same packing, counts and solver statistics,
// to the bit, as the run that was never stopped. (Only wall times differ.)
//
// A ProtocolCheckpoint is that state plus what the stages already finished
// contributed. A protocol run given a Checkpointer offers it one after each
// accepted trial when due() says so, and starts from resume() when that holds
// one. Protocols A and B take none (a packing of either is one or a few
// minimizations long).
//
// Bytes (checkpoint_to_bytes) use the layout of io/record_bytes.hpp; a reader
// meeting anything unexpected throws InputError naming the offset.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "jamode/protocols/protocol.hpp"

namespace jamode {

struct ProtocolCheckpoint {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::string protocol;  ///< "compress" or "shear"
  /// The bisection run in progress: "compress" (CJ), or for shear
  /// "to_phi_J" (the seed's own CJ, phi_t_offset only), "to_phi_t", "shear".
  std::string stage;
  /// Its accepted state, control value, U/N, counts so far and next step.
  BisectionResult<Packing> run;
  /// The run's limit: phi_max, phi_t, or gamma_max above the shear's start.
  double limit = nan;
  /// Stage to_phi_J: the accepted states kept to restart from at phi_t
  /// (their state, control phi, step and counts; U/N is recomputed when
  /// used), thinned to Checkpointer::max_window() evenly spaced ones.
  std::vector<BisectionResult<Packing>> window;
  ProtocolCounts counts_before;  ///< of the stages already finished
  SolverStats stats_before;      ///< of the stages already finished
  SolverStats stats;             ///< of the stage in progress, to its last accepted trial
  double phi_t = nan;
  double phi_J_compression = nan;
  double wall_seconds = 0.0;     ///< spent on the packing up to the checkpoint
};

std::string checkpoint_to_bytes(const ProtocolCheckpoint& c);
/// Throws InputError on malformed bytes or an invalid packing.
ProtocolCheckpoint checkpoint_from_bytes(std::string_view bytes);

/// Where a protocol run keeps its checkpoints (one packing's).
class Checkpointer {
 public:
  virtual ~Checkpointer() = default;
  /// The checkpoint to go on from, if there is one (read once, at the start).
  virtual std::optional<ProtocolCheckpoint> resume() = 0;
  /// Asked after every accepted trial: is a checkpoint wanted now? (Building
  /// one copies the packing, so it is built only when wanted.)
  virtual bool due() = 0;
  /// May throw once the checkpoint is kept, to stop the run there (the CLI's
  /// checkpointer throws TaskDeferred for --defer-after, protocols/ensemble.hpp);
  /// a protocol run holds nothing that such an exception would lose.
  virtual void save(const ProtocolCheckpoint& checkpoint) = 0;
  /// The most states of a window a checkpoint keeps; the others are made
  /// again from the one before them if the run needs them.
  virtual std::size_t max_window() const { return 64; }
};

/// `checkpoints`' resume(), checked to be a checkpoint of `protocol` at one
/// of `stages` (an Error naming both otherwise); none without `checkpoints`.
std::optional<ProtocolCheckpoint> checkpoint_to_resume(
    Checkpointer* checkpoints, const std::string& protocol,
    std::initializer_list<const char*> stages);

}  // namespace jamode
